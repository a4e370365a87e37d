#!/usr/bin/env python3
"""The Python bindings' benchmark (run by scripts/bench with a release wheel): shells in
threads against one thread, and the insertion task from Python against `aml run`.

Prints one JSON object: medians over --runs of one insertion in one thread, two insertions
in two threads at once (each thread its own Shell), and the per-call cost of a Python
function called from AML.
"""

from __future__ import annotations

import argparse
import io
import json
import statistics
import threading
import time
from pathlib import Path

import aml

SCRIPTS = Path(__file__).resolve().parent


def insertion() -> None:
    with aml.Shell(output=io.StringIO()) as shell:
        shell.run_file(SCRIPTS / "insert.aml")
        bolt = shell.objects()["bolt"]
        if abs(bolt.position[2] - 1.5) > 0.05:
            raise SystemExit(f"the insertion failed: bolt at {bolt.position}")


def in_threads(count: int) -> float:
    threads = [threading.Thread(target=insertion) for _ in range(count)]
    start = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return time.perf_counter() - start


def callback_cost(calls: int) -> float:
    """Seconds per call of a Python function from an AML loop, less the loop itself."""
    with aml.Shell(output=io.StringIO()) as shell:
        shell.define("F", lambda x: x + 1)
        shell.run("ZERO: SUBR(X); RETURN(X + 1); END;")
        loop = f"I = 0; WHILE I LT {calls} DO I = {{}}(I);"
        start = time.perf_counter()
        shell.run(loop.format("F"))
        with_python = time.perf_counter() - start
        start = time.perf_counter()
        shell.run(loop.format("ZERO"))
        with_aml = time.perf_counter() - start
    return (with_python - with_aml) / calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    insertion()  # warm up
    one = statistics.median(in_threads(1) for _ in range(args.runs))
    two = statistics.median(in_threads(2) for _ in range(args.runs))
    per_call = statistics.median(callback_cost(20000) for _ in range(args.runs))
    print(json.dumps({"one_thread_s": one, "two_threads_s": two, "callback_s": per_call}))


if __name__ == "__main__":
    main()
