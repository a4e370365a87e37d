#!/usr/bin/env python3
"""The motion-planning benchmark (issue 21): FREEMOVE's planner beside OMPL's RRT-Connect
(PyPI `ompl`, with its path simplification) on the same geometry, in the same run.

The world is tests/worlds/obstacles.toml (the workcell with an arch, a column and a fence
added); the queries are 20 pairs of the arm's six joints (X, Y, Z and the wrist), drawn with a
fixed seed among configurations clear of the world whose straight move is not. Both planners
test configurations with the same clearance test, `aml.FreeSpace.clear` (the arm more than
0.1 in from everything, parry's distances on the simulator's own shapes), and measure paths in
the same metric (each joint weighted by how far a unit of it can move a point of the arm;
OMPL plans in those weighted coordinates, so its Euclidean length is ours).

A planner that checks a segment at points `r` apart in that metric keeps every point between
within sqrt(6) r / 2 of a checked one; OMPL is given the resolution (a fraction of its space's
extent) at which that is half the margin, the guarantee ours has by construction (its checks
stride by the distance to the world). OMPL with its default resolution (1 % of the extent) is
run too, and its paths checked afterwards.

    python3 scripts/bench_motion.py [--queries 20] [--seed 1] [--limit SECONDS]

Prints one JSON object (run from scripts/bench, which puts the figures in its table). Needs
the `aml` wheel and `ompl` in the same Python.
"""
from __future__ import annotations

import argparse
import io
import json
import math
import random
import statistics
import sys
import time
from pathlib import Path

import aml
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

REPO = Path(__file__).resolve().parents[1]
WORLD = REPO / "tests" / "worlds" / "obstacles.toml"
JOINTS = [1, 2, 3, 4, 5, 6]


def length(weights, path):
    return sum(math.sqrt(sum((w * (y - x)) ** 2 for w, x, y in zip(weights, a, b))) for a, b in zip(path, path[1:]))


def segment_clear(space, a, b, steps=200, at_least=None):
    """Whether the segment is clear at `steps` points (or farther than `at_least` inches)."""
    for i in range(steps + 1):
        q = [x + (y - x) * i / steps for x, y in zip(a, b)]
        if (space.distance(q) <= at_least) if at_least is not None else not space.clear(q):
            return False
    return True


def queries(space, count, seed):
    """`count` start/goal pairs, clear, far apart, their straight segment blocked."""
    rng = random.Random(seed)
    spans = [(space.lower[0], space.upper[0]), (space.lower[1], space.upper[1]), (5.0, space.upper[2]),
             (-90.0, 90.0), (-45.0, 45.0), (-90.0, 90.0)]

    def clear_sample():
        while True:
            q = [lo + (hi - lo) * rng.random() for lo, hi in spans]
            if space.clear(q):
                return q

    out = []
    while len(out) < count:
        a, b = clear_sample(), clear_sample()
        if length(space.weights, [a, b]) > 15 and not segment_clear(space, a, b):
            out.append((a, b))
    return out


def ours(space, start, goal):
    clock = time.perf_counter()
    try:
        planned = space.plan(goal, start=start)
    except aml.NoPathError:
        return None
    return time.perf_counter() - clock, [list(q) for q in planned["path"]], planned["checks"]


def ompl(space, start, goal, fraction, limit, seed):
    """OMPL's RRT-Connect and simplification in weighted coordinates: (seconds, path, checks)."""
    w = space.weights
    n = len(w)
    state_space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, w[i] * space.lower[i])
        bounds.setHigh(i, w[i] * space.upper[i])
    state_space.setBounds(bounds)
    setup = og.SimpleSetup(state_space)
    checks = [0]

    def valid(state):
        checks[0] += 1
        return space.clear([state[i] / w[i] for i in range(n)])

    setup.setStateValidityChecker(valid)
    ends = []
    for q in (start, goal):
        state = state_space.allocState()
        for i in range(n):
            state[i] = w[i] * q[i]
        ends.append(state)
    setup.setStartAndGoalStates(ends[0], ends[1])
    setup.getSpaceInformation().setStateValidityCheckingResolution(fraction)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    ou.RNG.setSeed(seed)
    status = setup.solve(limit)
    if not setup.haveExactSolutionPath():
        return None
    setup.simplifySolution()
    seconds = setup.getLastPlanComputationTime() + setup.getLastSimplificationTime()
    path = setup.getSolutionPath()
    corners = [[path.getState(k)[i] / w[i] for i in range(n)] for k in range(path.getStateCount())]
    del status
    return seconds, corners, checks[0]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--queries", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--limit", type=float, default=20.0, help="OMPL's time per query (s)")
    args = parser.parse_args()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    with aml.Shell(world=WORLD, output=io.StringIO()) as shell:
        space = aml.FreeSpace(shell, JOINTS)
        w = space.weights
        extent = math.sqrt(sum((wi * (hi - lo)) ** 2 for wi, lo, hi in zip(w, space.lower, space.upper)))
        # Checks r apart leave no point more than sqrt(n) r / 2 from a checked one: half the margin.
        equal = (space.margin / math.sqrt(len(w))) / extent
        tests = queries(space, args.queries, args.seed)
        per_call = time.perf_counter()
        for _ in range(2000):
            space.clear(tests[0][0])
        per_call = (time.perf_counter() - per_call) / 2000
        rows = []
        for k, (start, goal) in enumerate(tests):
            row = {"query": k + 1, "straight": length(w, [start, goal])}
            for name, run in (("ours", lambda: ours(space, start, goal)),
                              ("ompl", lambda: ompl(space, start, goal, equal, args.limit, args.seed + k)),
                              ("ompl_default", lambda: ompl(space, start, goal, 0.01, args.limit, args.seed + k))):
                result = run()
                if result is None:
                    row[name] = None
                    continue
                seconds, path, checks = result
                # Every segment checked densely: touching (distance 0) or inside half the margin.
                touches = not all(segment_clear(space, a, b, 400, 0.0) for a, b in zip(path, path[1:]))
                close = not all(segment_clear(space, a, b, 400, space.margin / 2 - 1e-6) for a, b in zip(path, path[1:]))
                row[name] = {"s": seconds, "length": length(w, path), "corners": len(path), "checks": checks,
                             "touches": touches, "inside_half_margin": close}
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)

    def summary(name):
        solved = [r for r in rows if r[name]]
        return {
            "solved": len(solved),
            "median_s": statistics.median(r[name]["s"] for r in solved) if solved else None,
            "median_length": statistics.median(r[name]["length"] for r in solved) if solved else None,
            "median_checks": statistics.median(r[name]["checks"] for r in solved) if solved else None,
            "touching": sum(r[name]["touches"] for r in solved),
            "inside_half_margin": sum(r[name]["inside_half_margin"] for r in solved),
        }

    both = [r for r in rows if r["ours"] and r["ompl"]]
    ratios = [r["ours"]["length"] / r["ompl"]["length"] for r in both]
    result = {
        "queries": len(rows),
        "ours": summary("ours"),
        "ompl": summary("ompl"),
        "ompl_default": summary("ompl_default"),
        "ompl_resolution": equal,
        "solved_by_ompl_not_ours": sum(1 for r in rows if r["ompl"] and not r["ours"]),
        "median_length_ratio": statistics.median(ratios) if ratios else None,
        "clear_call_us": per_call * 1e6,
        "ompl_version": getattr(__import__("ompl"), "__version__", "?"),
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
