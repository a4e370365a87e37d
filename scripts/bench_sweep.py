#!/usr/bin/env python3
"""The sweep benchmark (run by scripts/bench with a release wheel and Ray installed): runs per
second of an insertion sweep on the process backend and on Ray with 1 and 2 workers, and
each backend's overhead per run against `aml run` of the same program (and against the run's
own time in the engine, the rows' wall_time); and, for scale, how much faster two `aml run`s
at once get through two runs than one after the other (the machine's own ceiling).

Prints one JSON object. The workload is the compliant insertion with the feeder and bolt jittered by up
to 0.05 in (every run seats the bolt), --runs runs per measurement.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

import aml

SCRIPTS = Path(__file__).resolve().parent
PROGRAM = SCRIPTS / "insert_compliant.aml"


def timed(runs: int, **backend: object) -> tuple[float, float]:
    """(wall seconds of the sweep, the median run's own wall time)."""
    start = time.perf_counter()
    rows = aml.sweep(PROGRAM, jitter=("feeder,bolt", 0.05, runs), progress=False, **backend)  # type: ignore[arg-type]
    took = time.perf_counter() - start
    if len(rows) != runs or any(r["outcome"] != "ok" for r in rows):
        raise SystemExit(f"the benchmark's sweep failed: {rows.summary()}")
    return took, statistics.median(r["wall_time"] for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=60)
    parser.add_argument("--aml", required=True)
    args = parser.parse_args()
    n = args.runs
    figures: dict[str, float] = {}
    cli = []
    for _ in range(7):
        start = time.perf_counter()
        subprocess.run([args.aml, "run", str(PROGRAM)], check=True, capture_output=True)
        cli.append(time.perf_counter() - start)
    figures["aml_run_s"] = statistics.median(cli)
    # The machine's own ceiling for two at once: two `aml run`s started together.
    pairs = []
    for _ in range(7):
        start = time.perf_counter()
        both = [subprocess.Popen([args.aml, "run", str(PROGRAM)], stdout=subprocess.DEVNULL) for _ in range(2)]
        for child in both:
            child.wait()
        pairs.append(time.perf_counter() - start)
    figures["two_aml_runs_speedup"] = 2 * figures["aml_run_s"] / statistics.median(pairs)
    for workers in (1, 2):
        took, engine = timed(n, backend="process", workers=workers)
        figures[f"process_{workers}_runs_per_s"] = n / took
        if workers == 1:
            figures["process_overhead_s"] = took / n - figures["aml_run_s"]
            figures["process_over_engine_s"] = took / n - engine
    import ray  # type: ignore[import-not-found, import-untyped, unused-ignore]

    for workers in (1, 2):
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, configure_logging=False)
        timed(2 * workers, backend="ray")  # the workers start and import aml
        took, engine = timed(n, backend="ray")
        ray.shutdown()
        figures[f"ray_{workers}_runs_per_s"] = n / took
        if workers == 1:
            figures["ray_overhead_s"] = took / n - figures["aml_run_s"]
            figures["ray_over_engine_s"] = took / n - engine
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
