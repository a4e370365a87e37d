"""aml.sweep on a real Ray cluster (local, 2 CPUs, started here): the insertion over 200
jittered worlds gives the process backend's rows, and a Ray worker killed mid-run has its
run retried with no row lost or doubled."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import psutil  # type: ignore[import-untyped, unused-ignore]
import pytest
import ray  # type: ignore[import-not-found, import-untyped, unused-ignore]

import aml
from conftest import REPORT, SCRIPTS


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def same(rows: aml.SweepResult) -> list[dict[str, Any]]:
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


def test_ray_gives_the_process_backend_s_rows(cluster: None) -> None:
    # Displacements of up to 0.03 in: the taught points seat the bolt within about 0.02 in.
    args: dict[str, Any] = {"jitter": ("feeder,bolt", 0.03, 100), "seeds": range(2), "timeout": 120}
    started = time.monotonic()
    on_ray = aml.sweep(SCRIPTS / "insert.aml", backend="ray", **args)
    took = time.monotonic() - started
    local = aml.sweep(SCRIPTS / "insert.aml", backend="process", workers=2, **args)
    assert len(on_ray) == 200 and not on_ray.interrupted
    assert same(on_ray) == same(local)
    summary = on_ray.summary()
    REPORT.append(f"ray sweep: the insertion over 200 jittered worlds in {took:.0f} s; {summary.ok}/200 ok")
    # Seated near where the feeder was taught, not far from it (README, Sweeps).
    assert 0 < summary.ok < 200 and {r["outcome"] for r in on_ray} <= {"ok", "abort", "error"}


def test_a_killed_ray_worker_s_run_is_retried(cluster: None, tmp_path: Path) -> None:
    program = tmp_path / "slow.aml"
    # Long enough (about a second a run) that a worker is found while it runs one; 16 runs on
    # 2 CPUs go two to a task, so the task killed is retried with both its runs.
    program.write_text("DELAY(600);\nRESULT('t', TIME());\n")
    result: list[aml.SweepResult] = []
    thread = threading.Thread(target=lambda: result.append(aml.sweep(program, seeds=range(16), backend="ray")))
    thread.start()
    deadline = time.monotonic() + 120
    victim = None
    while victim is None and time.monotonic() < deadline:
        time.sleep(0.3)
        for process in psutil.Process().children(recursive=True):
            try:
                if "_ray_task" in " ".join(process.cmdline()) or "_ray_task" in process.name():
                    victim = process
                    break
            except psutil.Error:
                continue
    assert victim is not None, "no Ray worker ran a sweep task"
    os.kill(victim.pid, signal.SIGKILL)
    thread.join(timeout=600)
    rows = result[0]
    assert [r["run"] for r in rows] == list(range(16)) and not rows.interrupted
    assert [r["outcome"] for r in rows] == ["ok"] * 16


def test_ctrl_c_stops_a_ray_sweep_with_the_rows_done(cluster: None, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib

    program = tmp_path / "slow.aml"
    program.write_text("DELAY(100);\nRESULT('t', TIME());\n")
    engine = importlib.import_module("aml.sweep")  # the module (aml.sweep is its function)
    step = engine._Progress.step
    first = threading.Event()

    def stepped(self: Any, n: int = 1) -> None:
        step(self, n)
        if not first.is_set():
            first.set()
            threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()

    monkeypatch.setattr(engine._Progress, "step", stepped)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        started = time.monotonic()
        rows = aml.sweep(program, seeds=range(400), backend="ray")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert first.is_set() and rows.interrupted
    assert 0 < len(rows) < 400 and all(r["outcome"] == "ok" for r in rows)
    assert time.monotonic() - started < 120
    # The cluster goes on working for the next sweep.
    assert [r["outcome"] for r in aml.sweep(program, seeds=range(2), backend="ray")] == ["ok", "ok"]
