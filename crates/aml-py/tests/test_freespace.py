"""Collision-free paths from Python: ``aml.FreeSpace`` tests configurations of some joints in
the shell's world as it stands, and plans FREEMOVE's path without moving."""

import io
import pathlib
from typing import Iterator

import pytest

import aml

ROOT = pathlib.Path(__file__).resolve().parents[3]
WALL = ROOT / "tests" / "worlds" / "wall.toml"
# The tool 3 in above the table on either side of the wall (12 in tall at X = 13).
NEAR = [10.0, 16.0, 8.0, 0.0, 0.0, 0.0]
FAR = [24.0, 8.0, 8.0, 0.0, 0.0, 0.0]


@pytest.fixture
def shell() -> Iterator[aml.Shell]:
    with aml.Shell(world=WALL, output=io.StringIO()) as shell:
        shell.run("MOVE(JZ, 24); MOVE(<JX, JY>, <10, 16>); MOVE(ARMJOINTS(), <10, 16, 8, 0, 0, 0>);")
        yield shell


def test_clearance_distance_and_the_nearest_pair(shell: aml.Shell) -> None:
    space = aml.FreeSpace(shell, ["JX", "JY", "JZ", 4, 5, 6])
    assert space.joints == ["JX", "JY", "JZ", "JYAW", "JPITCH", "JROLL"]
    assert space.start == NEAR
    assert space.margin == pytest.approx(0.1)
    assert space.lower[:3] == [0, 0, 0] and space.upper[:3] == pytest.approx([40, 30, 24])
    assert space.weights[:3] == [1, 1, 1] and all(0.05 < w < 0.5 for w in space.weights[3:])
    assert space.clear(NEAR) and space.nearest(NEAR) is None
    # The hand is nearest the wall (X = 12.5), 2.5 in from the tool point less the fingers'
    # reach: an inch farther from it, an inch more.
    near = space.distance(NEAR)
    assert 0.5 < near < 2.5
    assert space.distance([9.0] + NEAR[1:]) == pytest.approx(near + 1, abs=1e-3)
    # Into the wall.
    inside = [13.0, 16.0, 8.0, 0.0, 0.0, 0.0]
    assert not space.clear(inside) and space.distance(inside) == 0
    nearest = space.nearest(inside)
    assert nearest is not None
    distance, moving, still = nearest
    assert distance == 0 and still == "wall", (moving, still)


def test_a_path_over_the_wall_without_moving(shell: aml.Shell) -> None:
    space = aml.FreeSpace(shell, [1, 2, 3, 4, 5, 6])
    planned = space.plan(FAR)
    path = planned["path"]
    assert list(path[0]) == NEAR and list(path[-1]) == FAR and len(path) >= 3
    assert planned["samples"] > 0 and planned["checks"] > 0
    assert any(q[2] - 5 > 12 or q[1] > 22 for q in path), path
    # Densely clear, checked from Python.
    for a, b in zip(path, path[1:]):
        for i in range(51):
            t = i / 50
            assert space.distance([x + (y - x) * t for x, y in zip(a, b)]) > 0.05
    assert shell.qposition()[:6] == tuple(NEAR)
    # The same as FREEPATH's, and FREEMOVE follows it.
    assert shell.eval("FREEPATH(ARMJOINTS(), <24, 8, 8, 0, 0, 0>)") == tuple(tuple(q) for q in path)
    assert space.plan(FAR) == planned


def test_no_path_and_bad_input_are_clear_errors(shell: aml.Shell) -> None:
    space = aml.FreeSpace(shell, [1, 2, 3])
    with pytest.raises(aml.NoPathError, match="at the goal z_ram touches wall"):
        space.plan([13.0, 16.0, 8.0])
    with pytest.raises(ValueError, match="2 joint values for 3 joints"):
        space.clear([1.0, 2.0])
    with pytest.raises(TypeError):
        space.clear("abc")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="there is no joint 99"):
        aml.FreeSpace(shell, [99])
    with pytest.raises(ValueError, match="no joint named"):
        aml.FreeSpace(shell, ["ELBOW"])
    with pytest.raises(TypeError, match="a joint is a number from 1 or a name"):
        aml.FreeSpace(shell, [1.5])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="each named once"):
        aml.FreeSpace(shell, [1, 1])
    with pytest.raises(aml.NoPathError, match="outside its travel"):
        space.plan([50.0, 16.0, 8.0])
    shell.close()
    with pytest.raises(aml.ShellClosedError):
        aml.FreeSpace(shell, [1])
