#!/usr/bin/env python3
"""The planning benchmark (issue 20): `aml plan` beside pyperplan (PyPI, pure Python) on the
IPC blocks-world and gripper tasks of ../shared/bench/planning, in the same run with the same
limits (a wall time per task, a 4 GiB address-space cap, one process each), in two
configurations: optimal (A* with LM-cut against pyperplan's astar/lmcut) and satisficing
(greedy best-first with h_FF against gbf/hff). Every plan counts only once the independent
validator of tests/plan/validate_plans.py has checked it.

    python3 scripts/bench_plan.py --aml target/release/aml [--limit SECONDS] [--tasks N]

Prints, per configuration: coverage, median and total time over the tasks both solved, the
plan lengths, and the speed ratio. Run from scripts/bench (which passes its own figures on).
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
import venv
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO.parent / "shared" / "bench" / "planning"
sys.path.insert(0, str(REPO / "tests" / "plan"))
from validate_plans import validate  # noqa: E402

PYPERPLAN = "pyperplan==2.1"
CONFIGS = {
    "optimal": (["--search", "astar", "--heuristic", "lmcut"], ["-s", "astar", "-H", "lmcut"]),
    "satisficing": (["--search", "gbfs", "--heuristic", "hff"], ["-s", "gbf", "-H", "hff"]),
}


def peer_python(target: Path) -> Path:
    env = target / "bench-plan-venv"
    python = env / "bin" / "python"
    if not python.exists() or subprocess.run([python, "-c", "import pyperplan"], capture_output=True).returncode:
        venv.create(env, with_pip=True, clear=True)
        subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", PYPERPLAN], check=True)
    return python


def capped() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


def timed(command: list, limit: float, cwd: Path | None = None) -> tuple[float | None, str]:
    """Wall seconds (None on the limit or a failure) and standard output."""
    start = time.perf_counter()
    try:
        run = subprocess.run(command, capture_output=True, text=True, timeout=limit, preexec_fn=capped, cwd=cwd)
    except subprocess.TimeoutExpired:
        return None, ""
    wall = time.perf_counter() - start
    return (wall if run.returncode == 0 else None), run.stdout


def steps_of(text: str) -> list[tuple[str, ...]]:
    return [tuple(l.strip()[1:-1].lower().split()) for l in text.splitlines() if l.strip().startswith("(")]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--aml", required=True)
    parser.add_argument("--limit", type=float, default=float(os.environ.get("AML_PLAN_LIMIT", "30")))
    parser.add_argument("--tasks", type=int, default=int(os.environ.get("AML_PLAN_TASKS", "0")), help="per domain; 0: all")
    args = parser.parse_args()
    python = peer_python(Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")))
    work = Path(os.environ.get("TMPDIR", "/tmp")) / "aml-bench-plan"
    work.mkdir(exist_ok=True)
    tasks = []
    for domain in ["blocks", "gripper"]:
        problems = sorted((BENCH / domain).glob("task*.pddl"))
        tasks += [(BENCH / domain / "domain.pddl", p) for p in (problems[: args.tasks] if args.tasks else problems)]
    for config, (ours_options, peer_options) in CONFIGS.items():
        solved = {"aml": {}, "pyperplan": {}}
        for domain, problem in tasks:
            name = f"{domain.parent.name}/{problem.stem}"
            wall, out = timed([args.aml, "plan", *ours_options, str(domain), str(problem)], args.limit)
            if wall is not None:
                steps = steps_of(out)
                why = validate(domain, problem, steps)
                if why:
                    sys.exit(f"aml's plan for {name} ({config}) is invalid: {why}")
                solved["aml"][name] = (wall, len(steps))
            plan_file = work / f"{problem.stem}.soln"
            plan_file.unlink(missing_ok=True)
            copy = work / f"{domain.parent.name}-{problem.name}"
            copy.write_text(problem.read_text())
            (work / f"{domain.parent.name}-domain.pddl").write_text(domain.read_text())
            wall, _ = timed([str(python), "-m", "pyperplan", *peer_options, str(work / f"{domain.parent.name}-domain.pddl"), str(copy)], args.limit)
            soln = Path(str(copy) + ".soln")
            if wall is not None and soln.exists():
                steps = steps_of(soln.read_text())
                why = validate(domain, problem, steps)
                if why:
                    sys.exit(f"pyperplan's plan for {name} ({config}) is invalid: {why}")
                solved["pyperplan"][name] = (wall, len(steps))
                soln.unlink()
            ours, peer = solved["aml"].get(name), solved["pyperplan"].get(name)
            print(f"{config:11} {name:16} aml {ours[0] if ours else 'limit':>8.8} pyperplan {peer[0] if peer else 'limit':>8.8}"
                  f"  lengths {ours[1] if ours else '-'} {peer[1] if peer else '-'}", flush=True)
        both = sorted(set(solved["aml"]) & set(solved["pyperplan"]))
        ours_t = [solved["aml"][n][0] for n in both]
        peer_t = [solved["pyperplan"][n][0] for n in both]
        longer = sum(1 for n in both if solved["aml"][n][1] > solved["pyperplan"][n][1])
        shorter = sum(1 for n in both if solved["aml"][n][1] < solved["pyperplan"][n][1])
        print(f"RESULT {config}: coverage aml {len(solved['aml'])}/{len(tasks)} pyperplan {len(solved['pyperplan'])}/{len(tasks)}; "
              f"both {len(both)}: median aml {statistics.median(ours_t) if both else 0:.3f} s pyperplan "
              f"{statistics.median(peer_t) if both else 0:.3f} s; total aml {sum(ours_t):.2f} s pyperplan {sum(peer_t):.2f} s "
              f"({sum(peer_t) / max(sum(ours_t), 1e-9):.1f}x); plans longer {longer}, shorter {shorter}; limit {args.limit:g} s",
              flush=True)


if __name__ == "__main__":
    main()
