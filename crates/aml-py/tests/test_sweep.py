"""The insertion task over 20 worlds with the feeder (and its bolt) moved at random."""

from __future__ import annotations

import io
import math
import random
from pathlib import Path

import pytest

import aml
from conftest import REPORT, SCRIPTS

WORLD = """
name = "workcell, feeder at {x:.3f}, {y:.3f}"
base = "workcell"
without = ["feeder", "bolt"]

[[objects]]
name = "feeder"
fixed = true
position_in = [{x}, {y}, 0]
shapes = [
  {{ kind = "box", size_in = [0.25, 1.5, 0.5], offset_in = [-0.625, 0, 0.25] }},
  {{ kind = "box", size_in = [0.25, 1.5, 0.5], offset_in = [0.625, 0, 0.25] }},
  {{ kind = "box", size_in = [1, 0.25, 0.5], offset_in = [0, -0.625, 0.25] }},
  {{ kind = "box", size_in = [1, 0.25, 0.5], offset_in = [0, 0.625, 0.25] }},
]

[[objects]]
name = "bolt"
mass_kg = 0.05
friction = 0.6
position_in = [{x}, {y}, 0]
shapes = [
  {{ kind = "cylinder", radius_in = 0.25, length_in = 1.5, offset_in = [0, 0, 0.75] }},
  {{ kind = "cylinder", radius_in = 0.4, length_in = 0.25, offset_in = [0, 0, 1.625] }},
]
"""

TAUGHT = "feeder    = <<25, 20, 0>, EULERROT(<0, 0, 0>)>;"


def seated(bolt: aml.Frame) -> bool:
    """The bolt in the bore (<18, 15>), 1.5 in down, upright."""
    x, y, z = bolt.position
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, bolt.rotation[2][2]))))
    return abs(x - 18) < 0.05 and abs(y - 15) < 0.05 and abs(z - 1.5) < 0.05 and tilt < 2


def test_feeder_sweep(tmp_path: Path) -> None:
    source = (SCRIPTS / "insert.aml").read_text()
    assert source.count(TAUGHT) == 1
    # The program finds the feeder with the camera instead of the taught point.
    program = source.replace(TAUGHT, "feeder = LOCATE('bolt');")
    rng = random.Random(20261214)
    outcomes: list[tuple[float, float, str]] = []
    for world_no in range(20):
        x = 25 + rng.uniform(-4, 4)
        y = 20 + rng.uniform(-3, 3)
        world = tmp_path / f"world{world_no}.toml"
        world.write_text(WORLD.format(x=x, y=y))
        with aml.Shell(world=world, seed=world_no, output=io.StringIO()) as shell:
            assert shell.objects()["bolt"].position[:2] == pytest.approx((x, y), abs=0.01)
            try:
                shell.run(program, name="insert-located.aml", timeout=120)
                outcome = "seated" if seated(shell.objects()["bolt"]) else "not seated"
            except aml.AmlRuntimeError as error:
                outcome = f"{error.kind}: {error.message}"
        outcomes.append((x, y, outcome))
    successes = sum(outcome == "seated" for _, _, outcome in outcomes)
    REPORT.append(f"feeder sweep: {successes}/20 worlds seated the bolt ({100 * successes / 20:.0f} %)")
    for x, y, outcome in outcomes:
        if outcome != "seated":
            REPORT.append(f"  feeder at ({x:.2f}, {y:.2f}): {outcome}")
    # Every feeder position in the sweep is within the arm's reach and clear of the beam.
    assert successes == 20, outcomes

