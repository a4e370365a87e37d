"""The two-arm cell (robots/dual) from Python: its joints, each arm's frame, the hand-over."""

from __future__ import annotations

import io
from typing import Iterator

import pytest

import aml

from conftest import REPO, SCRIPTS

DUAL = REPO / "robots" / "dual"


@pytest.fixture
def dual(out: io.StringIO) -> Iterator[aml.Shell]:
    with aml.Shell(robot=DUAL / "dual.toml", world=DUAL / "workcell.toml", output=out) as s:
        yield s


def test_the_dual_robot_has_two_arms_of_seven_joints(dual: aml.Shell) -> None:
    assert dual.arms == 2
    assert dual.joint_names[7:] == ["JX2", "JY2", "JZ2", "JYAW2", "JPITCH2", "JROLL2", "GRIPPER2"]
    assert {"SLP2", "FZ2", "J14"} <= set(dual.sensor_names)
    assert dual.frame(1).position == pytest.approx((6, 15, 15))
    assert dual.frame(2).position == pytest.approx((34, 15, 15))
    assert dual.frame().position == pytest.approx(dual.frame(1).position)


def test_an_arm_the_robot_lacks_is_a_value_error(dual: aml.Shell, shell: aml.Shell) -> None:
    with pytest.raises(ValueError, match="arms 1 to 2"):
        dual.frame(3)
    with pytest.raises(ValueError, match="one arm, arm 1"):
        shell.frame(2)
    with pytest.raises(TypeError):
        dual.frame("2")  # type: ignore[arg-type]
    assert shell.arms == 1


def test_the_handover_seats_the_bolt(dual: aml.Shell, out: io.StringIO) -> None:
    dual.run_file(SCRIPTS / "handover.aml")
    assert "arm 2 took the bolt" in out.getvalue()
    assert dual.objects()["bolt"].position == pytest.approx((28, 15, 1.5), abs=0.02)
    assert dual.held is None and dual.held_by is None


def test_held_by_says_which_hand_has_the_part(dual: aml.Shell) -> None:
    dual.run_file(SCRIPTS / "handover.aml")  # defines PICK, SIDE_AT, HEAD_AT, meet, and runs
    dual.reset()
    dual.call("PICK")
    assert (dual.held, dual.held_by) == ("bolt", 1)
    dual.run("MOVEF(SIDE_AT(meet)); RELEASE2(1.2); MOVEF2(HEAD_AT(meet + <0, 0, 3>)); MOVEF2(HEAD_AT(meet));")
    assert dual.call("GRASP2") == "PART"
    assert dual.held_by == 1
    dual.run("RELEASE(1.2);")
    assert (dual.held, dual.held_by) == ("bolt", 2)
    taught = dual.teach("AT2", arm=2)
    assert taught.position == pytest.approx(dual.frame(2).position)


def test_jogging_arm_2s_tool(dual: aml.Shell) -> None:
    x, y, z = dual.frame(2).position
    dual.jog("Z2", -2.0)
    assert dual.frame(2).position == pytest.approx((x, y, z - 2))
    assert dual.frame(1).position == pytest.approx((6, 15, 15))
    with pytest.raises(ValueError, match="arm's number 2 to 2"):
        dual.jog("X3")
