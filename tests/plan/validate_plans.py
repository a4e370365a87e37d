#!/usr/bin/env python3
"""An independent check of `aml plan`: every plan it prints, for every task named here and
every search, applied to the task's initial state by a PDDL reader and simulator of this
file's own (it shares no code with crates/aml-plan), must keep each action's preconditions
and types and reach the goal; the optimal searches must agree on the length, and give the
known optimum where it is known. Exit 0 when all hold.

    python3 tests/plan/validate_plans.py --aml target/debug/aml
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "crates" / "aml-plan" / "test_data"

# (domain, problem, optimum or None)
TASKS = [
    (DATA / "blocks/domain.pddl", DATA / "blocks/sussman.pddl", 6),
    (DATA / "blocks/domain.pddl", DATA / "blocks/task01.pddl", 6),
    (DATA / "blocks/domain.pddl", DATA / "blocks/task04.pddl", 12),
    (DATA / "blocks/domain.pddl", DATA / "blocks/task06.pddl", 16),
    (DATA / "gripper/domain.pddl", DATA / "gripper/task01.pddl", 11),
    (DATA / "gripper/domain.pddl", DATA / "gripper/task02.pddl", 17),
]
OPTIMAL = [["--search", "astar"], ["--search", "astar", "--heuristic", "hmax"]]
SATISFICING = [["--search", "gbfs"], ["--search", "gbfs", "--heuristic", "hadd"], ["--search", "gps"]]


def sexps(text: str) -> list:
    """The S-expressions of a PDDL text, names lower-cased."""
    tokens = re.findall(r"\(|\)|[^\s()]+", re.sub(r";[^\n]*", "", text))
    stack: list[list] = [[]]
    for token in tokens:
        if token == "(":
            stack.append([])
        elif token == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token.lower())
    return stack[0]


def typed(items: list) -> list[tuple[str, str]]:
    out, pending, i = [], [], 0
    while i < len(items):
        if items[i] == "-":
            out += [(name, items[i + 1]) for name in pending]
            pending, i = [], i + 2
        else:
            pending.append(items[i])
            i += 1
    return out + [(name, "object") for name in pending]


def literals(formula: list) -> list[tuple[bool, tuple]]:
    if not formula:
        return []
    if formula[0] == "and":
        return [lit for part in formula[1:] for lit in literals(part)]
    if formula[0] == "not":
        return [(False, tuple(formula[1]))]
    return [(True, tuple(formula))]


def read_domain(path: Path) -> tuple[dict, dict, dict]:
    (define,) = sexps(path.read_text())
    types: dict[str, str] = {}
    constants: dict[str, str] = {}
    actions: dict[str, dict] = {}
    for part in define[2:]:
        if part[0] == ":types":
            types.update(dict(typed(part[1:])))
        elif part[0] == ":constants":
            constants.update(dict(typed(part[1:])))
        elif part[0] == ":action":
            keys = dict(zip(part[2::2], part[3::2]))
            actions[part[1]] = {
                "params": typed(keys.get(":parameters", [])),
                "pre": literals(keys.get(":precondition", [])),
                "eff": literals(keys.get(":effect", [])),
            }
    return types, constants, actions


def read_problem(path: Path) -> tuple[dict, set, list]:
    (define,) = sexps(path.read_text())
    objects: dict[str, str] = {}
    init: set = set()
    goal: list = []
    for part in define[2:]:
        if part[0] == ":objects":
            objects.update(dict(typed(part[1:])))
        elif part[0] == ":init":
            init = {tuple(atom) for atom in part[1:]}
        elif part[0] == ":goal":
            goal = literals(part[1])
    return objects, init, goal


def is_a(types: dict, kind: str, ancestor: str) -> bool:
    while True:
        if kind == ancestor or ancestor == "object":
            return True
        if kind not in types:
            return False
        kind = types[kind]


def validate(domain: Path, problem: Path, plan: list[tuple[str, ...]]) -> str | None:
    """None when the plan is valid, else why not."""
    types, constants, actions = read_domain(domain)
    objects, state, goal = read_problem(problem)
    objects = {**constants, **objects}

    def holds(positive: bool, atom: tuple, bind: dict) -> bool:
        ground = tuple(bind.get(a, a) for a in atom)
        truth = ground[1] == ground[2] if ground[0] == "=" else ground in state
        return truth == positive

    for n, (name, *args) in enumerate(plan, 1):
        schema = actions.get(name)
        if schema is None or len(schema["params"]) != len(args):
            return f"step {n}: ({name} {' '.join(args)}) is no action of the domain"
        bind = {}
        for (param, kind), arg in zip(schema["params"], args):
            if arg not in objects or not is_a(types, objects[arg], kind):
                return f"step {n}: {arg} is not a {kind}"
            bind[param] = arg
        for positive, atom in schema["pre"]:
            if not holds(positive, atom, bind):
                return f"step {n}: ({name} {' '.join(args)}) needs {'' if positive else 'not '}{atom}"
        ground = lambda atom: tuple(bind.get(a, a) for a in atom)  # noqa: E731
        state -= {ground(atom) for positive, atom in schema["eff"] if not positive}
        state |= {ground(atom) for positive, atom in schema["eff"] if positive}
    for positive, atom in goal:
        if not holds(positive, atom, {}):
            return f"the goal {atom} does not hold at the end"
    return None


def plan_of(aml: str, options: list[str], domain: Path, problem: Path) -> list[tuple[str, ...]]:
    run = subprocess.run([aml, "plan", *options, str(domain), str(problem)], capture_output=True, text=True)
    if run.returncode != 0:
        raise SystemExit(f"aml plan {' '.join(options)} {problem}: exit {run.returncode}\n{run.stderr}")
    lines = [l.strip() for l in run.stdout.splitlines() if l.strip()]
    steps = [tuple(l[1:-1].split()) for l in lines if l.startswith("(")]
    cost = [l for l in lines if l.startswith("; cost = ")]
    if not cost or int(cost[0].split()[3]) != len(steps):
        raise SystemExit(f"{problem}: the cost line {cost} does not count the {len(steps)} steps")
    return steps


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--aml", required=True)
    aml = parser.parse_args().aml
    # The wrong plans this validator must refuse, or it proves nothing.
    sussman = (DATA / "blocks/domain.pddl", DATA / "blocks/sussman.pddl")
    assert validate(*sussman, [("pick-up", "b"), ("stack", "b", "c")]) is not None
    assert validate(*sussman, [("unstack", "c", "a"), ("put-down", "c")]) is not None
    assert validate(*sussman, [("unstack", "a", "c")]) is not None
    failures = 0
    for domain, problem, optimum in TASKS:
        lengths = {}
        for options in OPTIMAL + SATISFICING:
            steps = plan_of(aml, options, domain, problem)
            why = validate(domain, problem, steps)
            if why:
                print(f"FAIL {problem.name} {' '.join(options)}: {why}")
                failures += 1
            lengths[" ".join(options)] = len(steps)
        optimal = {lengths[" ".join(o)] for o in OPTIMAL}
        if len(optimal) != 1 or (optimum is not None and optimal != {optimum}):
            print(f"FAIL {problem.name}: optimal searches gave {sorted(optimal)}, the optimum is {optimum}")
            failures += 1
        if min(lengths.values()) < min(optimal):
            print(f"FAIL {problem.name}: a plan shorter than the optimum: {lengths}")
            failures += 1
        print(f"ok: {domain.parent.name}/{problem.name}: {lengths}")
    if failures:
        sys.exit(f"{failures} plan check(s) failed")
    print("all plans valid")


if __name__ == "__main__":
    main()
