"""The shell from Python: values both ways, the world, time, reset, close."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

import aml
from conftest import SCRIPTS


def test_values_come_back_as_python_values(shell: aml.Shell) -> None:
    assert shell.eval("1 + 2") == 3
    assert isinstance(shell.eval("7"), int)
    assert shell.eval("1 / 4") == 0.25
    assert shell.eval("'bolt'") == "bolt"
    assert shell.eval("<1, <2.5, 'x'>, <>>") == (1, (2.5, "x"), ())
    assert shell.eval("<1, 2, 3> * 2") == (2, 4, 6)
    assert shell.eval("2 * 3 -- a comment") == 6
    assert shell.eval("X = 4; X + 1;") == 5
    # A statement without a value, and a subroutine as a value.
    assert shell.eval("DISPLAY('hi')") is None
    dot = shell.eval("$DOT")
    assert isinstance(dot, aml.AmlObject) and "DOT" in repr(dot)


def test_python_values_go_into_aml(shell: aml.Shell) -> None:
    shell["A"] = [1, 2.5, "x", (True, False)]
    assert shell.eval("A") == (1, 2.5, "x", (1, 0))
    shell["V"] = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert shell.eval("V(2)(1)") == 3.0
    shell["N"] = np.int64(5)
    assert shell.eval("N + 1") == 6
    assert shell["n"] == 5
    with pytest.raises(KeyError):
        shell["NOT_DEFINED_ANYWHERE"]


def test_values_python_cannot_give_aml_are_refused(shell: aml.Shell) -> None:
    with pytest.raises(TypeError, match="a dict"):
        shell["A"] = {"x": 1}
    with pytest.raises(TypeError, match=r"a set .*at element 2 of element 3"):
        shell["A"] = [1, 2, [3, {4}]]
    with pytest.raises(TypeError, match="64-bit"):
        shell["A"] = 2**70
    loop: list[object] = []
    loop.append(loop)
    with pytest.raises(TypeError, match="contain itself"):
        shell["A"] = loop
    with pytest.raises(ValueError, match="not a variable"):
        shell["JX"] = 3


def test_frames_are_numpy_matrices(shell: aml.Shell) -> None:
    tool = shell.frame()
    assert isinstance(tool, aml.Frame)
    matrix = np.asarray(tool)
    assert matrix.shape == (4, 4)
    np.testing.assert_allclose(matrix[3], [0, 0, 0, 1])
    # The same frame as AML's QFRAME(), which Python can hand back to AML.
    same = aml.Frame.from_value(shell.eval("QFRAME()"))
    assert same.isclose(tool)
    shell["F"] = tool
    assert shell.eval("F(1)") == tool.position
    composed = shell.eval("DOT(F, <<1, 2, 3>, EULERROT(<0, 0, 90>)>)")
    step = aml.Frame((1, 2, 3), shell.eval("EULERROT(<0, 0, 90>)"))
    assert aml.Frame.from_value(composed).isclose(tool @ step)
    assert (tool @ tool.inverse()).isclose(aml.Frame())


def test_jogging_and_teaching_from_python(shell: aml.Shell) -> None:
    """Shell.jog steps as :jog does (a joint, the tool along or about a world axis), keeping
    the shell's speed; Shell.teach stores the pose as an AML variable and returns it."""
    shell.run("MOVE(<JX, JY, JZ>, <10, 15, 18>); SPEED(0.8);")
    shell.jog("jx", 1.5)
    shell.jog("JX", -0.5, speed=1.0)
    assert shell.qposition()[0] == pytest.approx(11.0)
    start = shell.frame().position
    shell.jog("Z", -0.25)
    assert shell.frame().position[2] == pytest.approx(start[2] - 0.25, abs=1e-6)
    # About the world's Z through the tool's point: the tool turns, its point stays.
    before = shell.frame()
    shell.jog("RZ", 30)
    turn = aml.Frame((0, 0, 0), shell.eval("EULERROT(<0, 0, 30>)"))
    after = shell.frame()
    assert after.position == pytest.approx(before.position, abs=1e-6)
    assert np.allclose(np.asarray(after)[:3, :3], np.asarray(turn @ before)[:3, :3], atol=1e-6)
    assert shell.eval("SPEED()") == pytest.approx(0.8)
    taught = shell.teach("pick")
    assert isinstance(taught, aml.Frame) and taught.isclose(shell.frame())
    assert aml.Frame.from_value(shell.eval("PICK")).isclose(taught)
    joints = shell.teach("home", joints=True)
    assert joints == shell.qposition() and shell.eval("HOME") == joints
    for bad, message in (("1P", "not a name"), ("WHILE", "word of the language"), ("MOVE", "cannot teach MOVE")):
        with pytest.raises(ValueError, match=message):
            shell.teach(bad)
    with pytest.raises(ValueError, match="neither a joint"):
        shell.jog("W", 1)
    with pytest.raises(ValueError, match="finite"):
        shell.jog("JX", math.nan)
    with pytest.raises(ValueError, match="fraction"):
        shell.jog("JX", 1, speed=0)
    with pytest.raises(TypeError):
        shell.jog("JX", "far")  # type: ignore[arg-type]
    # A step past a joint's travel is the robot's error, as in a program; the speed is kept.
    with pytest.raises(aml.LimitError):
        shell.jog("JX", 1000)
    assert shell.eval("SPEED()") == pytest.approx(0.8)


def test_the_world_is_visible(shell: aml.Shell) -> None:
    assert shell.joint_names[:3] == ["JX", "JY", "JZ"]
    assert len(shell.qposition()) == len(shell.joint_names)
    assert shell.qposition() == shell.eval("QPOSITION()")
    sensors = shell.sensors()
    assert list(sensors) == shell.sensor_names
    assert sensors["FZ"] == 0.0
    objects = shell.objects()
    assert {"table", "feeder", "bolt", "beam"} <= set(objects)
    bolt = objects["bolt"]
    assert bolt.position[0] == pytest.approx(25, abs=0.01)
    assert bolt.position[1] == pytest.approx(20, abs=0.01)
    assert shell.held is None
    assert shell.time == 0.0


def test_insertion_task_seats_the_bolt(out: io.StringIO) -> None:
    with aml.Shell(output=out) as shell:
        shell.run_file(SCRIPTS / "insert.aml")
        bolt = shell.objects()["bolt"]
        assert "grasped the bolt on try 1" in out.getvalue()
        assert "seated" in out.getvalue()
        # In the bore at <18, 15, 3> of the beam's top face, 1.5 in down, upright.
        assert bolt.position == pytest.approx((18.0, 15.0, 1.5), abs=0.02)
        tilt = math.degrees(math.acos(min(1.0, bolt.rotation[2][2])))
        assert tilt < 1.0
        assert shell.held is None
        assert shell.time > 5


def test_moves_and_time(shell: aml.Shell) -> None:
    shell.run("MOVE(<JX, JY>, <10, 12>);")
    assert shell.qposition()[:2] == pytest.approx((10, 12))
    before = shell.time
    shell.step(0.5)
    assert shell.time == pytest.approx(before + 0.5, abs=1e-9)
    with pytest.raises(ValueError):
        shell.step(-1)
    with pytest.raises(ValueError):
        shell.step(math.nan)
    shell.reset()
    assert shell.time == 0.0
    assert shell.qposition()[:2] != pytest.approx((10, 12))


def test_reset_puts_the_world_back_and_keeps_the_program(out: io.StringIO) -> None:
    with aml.Shell(output=out) as shell:
        shell.run("K = 42; UP: SUBR(D); DMOVE(<JZ>, <D>); END;")
        shell.run_file(SCRIPTS / "insert.aml")
        shell.reset()
        assert shell.objects()["bolt"].position == pytest.approx((25, 20, 0), abs=0.01)
        assert shell.eval("K") == 42
        shell.call("UP", 1)


def test_call_runs_subroutines_with_python_arguments(shell: aml.Shell) -> None:
    shell.run("ADD: SUBR(A, B); RETURN(A + B); END;")
    assert shell.call("ADD", 1, 2) == 3
    assert shell.call("add", [1, 2], 10) == (11, 12)
    assert shell.call("DOT", [1, 2, 3], [4, 5, 6]) == 32
    assert shell.call(shell.eval("$ADD"), 2.5, 1) == 3.5
    with pytest.raises(ValueError, match="no subroutine"):
        shell.call("NOPE")
    with pytest.raises(TypeError, match="not a subroutine"):
        shell.call("JX")
    with pytest.raises(TypeError, match="argument 2: a dict"):
        shell.call("ADD", 1, {})
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.call("ADD", 1)
    assert info.value.kind == "ARITY"


def test_output_goes_to_the_given_file_or_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    with aml.Shell() as shell:
        shell.run("DISPLAY('to stdout', 1 + 1);")
    assert capsys.readouterr().out == "to stdout 2\n"
    with pytest.raises(TypeError, match="write"):
        aml.Shell(output=42)  # type: ignore[arg-type]


def test_closed_shell_refuses_everything() -> None:
    shell = aml.Shell()
    shell.close()
    shell.close()  # twice is harmless
    assert shell.closed
    for call in (
        lambda: shell.run("X = 1;"),
        lambda: shell.eval("1"),
        lambda: shell.qposition(),
        lambda: shell.sensors(),
        lambda: shell.objects(),
        lambda: shell.frame(),
        lambda: shell.step(1),
        lambda: shell.reset(),
        lambda: shell.define("F", lambda: 1),
        lambda: shell["X"],
        lambda: shell.teach("P"),
        lambda: shell.jog("JX", 1),
    ):
        with pytest.raises(aml.ShellClosedError):
            call()
    assert "closed" in repr(shell)


def test_each_shell_is_its_own_world() -> None:
    with aml.Shell(output=io.StringIO()) as a, aml.Shell(output=io.StringIO()) as b:
        a.run("X = 1; MOVE(<JX>, <5>);")
        with pytest.raises(aml.AmlRuntimeError) as info:
            b.eval("X")
        assert info.value.kind == "NAME"
        assert b.qposition()[0] != pytest.approx(5)
