"""aml.sweep: a program over worlds, seeds and jitter offsets, on each backend, with the
guarantees: the same rows whatever the backend and workers, a failing or hanging run is a
row, a killed worker's run is retried, Ctrl-C returns the rows done."""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import pytest

import aml
from conftest import REPO, WORLDS

REACH = REPO / "tests" / "sweep" / "reach.aml"
JITTER = ("feeder", 0.3, 12)


def same(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows without their wall times (the one column that differs between runs)."""
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


@pytest.fixture(scope="module")
def serial() -> aml.SweepResult:
    return aml.sweep(REACH, jitter=JITTER, seeds=range(2), backend="serial", metrics={"z": "QPOSITION(JZ)"})


def test_rows_say_how_each_run_ended_and_what_it_reported(serial: aml.SweepResult) -> None:
    assert len(serial) == 24 and not serial.interrupted
    assert [r["run"] for r in serial] == list(range(24))
    assert [(r["seed"], r["jitter"]) for r in serial][:13] == [(0, n) for n in range(1, 13)] + [(1, 1)]
    for row in serial:
        distance = math.hypot(row["dx"], row["dy"])
        assert distance <= 0.3
        # LOCATE sees the feeder where the jitter moved it (its noise is below a micro-inch).
        assert row["offset"] == pytest.approx(distance, abs=1e-5)
        if distance > 0.2 + 1e-5:
            assert (row["outcome"], row["kind"]) == ("abort", "ABORT")
            assert "out of reach" in row["message"] and "reach.aml:5:" in row["message"]
            assert row["z"] != 18
        elif distance < 0.2 - 1e-5:
            assert (row["outcome"], row["kind"], row["message"]) == ("ok", None, None)
            assert row["z"] == pytest.approx(18) and row["sim_time"] > 0.1
    assert {r["outcome"] for r in serial} == {"ok", "abort"}
    assert serial.columns[-2:] == ["offset", "z"]


def test_the_process_backend_gives_the_same_rows(serial: aml.SweepResult) -> None:
    for workers in (1, 2):
        rows = aml.sweep(REACH, jitter=JITTER, seeds=range(2), workers=workers, metrics={"z": "QPOSITION(JZ)"})
        assert same(rows.rows) == same(serial.rows), f"{workers} workers"


def test_summary_table_csv_and_plot(serial: aml.SweepResult, tmp_path: Path) -> None:
    summary = serial.summary()
    ok = sum(r["outcome"] == "ok" for r in serial)
    assert (summary.runs, summary.ok, summary.success_rate) == (24, ok, ok / 24)
    assert summary.outcomes["abort"] == 24 - ok
    bins = summary.jitter_bins(3)
    assert [b[:2] for b in bins] == [pytest.approx((0.0, 0.1)), pytest.approx((0.1, 0.2)), pytest.approx((0.2, 0.3))]
    assert sum(n for *_, n in bins) == 24 and bins[0][2] == bins[0][3] and bins[2][2] == 0
    assert summary.by_world() == {"workcell": (ok, 24)}
    assert f"{ok} of 24 runs ok" in str(summary) and "by jitter distance" in str(summary)
    csv = tmp_path / "rows.csv"
    serial.to_csv(csv)
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("run,world,seed,jitter,dx,dy,outcome") and len(lines) == 25
    png = tmp_path / "success.png"
    serial.plot(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    frame = serial.to_pandas()
    assert list(frame.columns) == serial.columns and len(frame) == 24
    assert frame["outcome"].tolist() == [r["outcome"] for r in serial]
    table = serial.to_arrow()
    assert table.column_names == serial.columns and table.num_rows == 24
    assert table.column("offset").to_pylist() == [r["offset"] for r in serial]


def test_worlds_and_failing_runs_are_rows(tmp_path: Path) -> None:
    loop = tmp_path / "loop.aml"
    loop.write_text("RESULT('started', 1);\nWHILE 1 DO X = 1;\n")
    rows = aml.sweep(loop, seeds=range(2), timeout=0.3, workers=2, trace_failures=tmp_path / "kept")
    assert [(r["outcome"], r["kind"], r["started"]) for r in rows] == [("timeout", "TIMEOUT", 1)] * 2
    assert all(r["trace"] and Path(r["trace"]).exists() for r in rows)
    broken = tmp_path / "broken.aml"
    broken.write_text("X = ;\n")
    assert [(r["outcome"], r["kind"]) for r in aml.sweep(broken, backend="serial")] == [("error", "SYNTAX")]
    worlds = [None, WORLDS / "no_bolt.toml", tmp_path / "missing.toml"]
    rows = aml.sweep(REACH, worlds=worlds, backend="serial")
    assert [r["world"] for r in rows] == ["workcell", str(WORLDS / "no_bolt.toml"), str(tmp_path / "missing.toml")]
    assert [r["outcome"] for r in rows] == ["ok", "ok", "error"] and rows[2]["kind"] == "SETUP"
    assert set(rows.summary().by_world().values()) == {(1, 1), (0, 1)}


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="cannot read the program"):
        aml.sweep(tmp_path / "nope.aml")
    with pytest.raises(ValueError, match="backend"):
        aml.sweep(REACH, backend="gpu")
    with pytest.raises(TypeError, match="jitter is"):
        aml.sweep(REACH, jitter=("feeder", 0.3))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="count"):
        aml.sweep(REACH, jitter=("feeder", 0.3, 0))
    with pytest.raises(ValueError, match="amount"):
        aml.sweep(REACH, jitter=("feeder", -1, 3))
    with pytest.raises(ValueError, match="workers"):
        aml.sweep(REACH, workers=0)
    with pytest.raises(ValueError, match="timeout"):
        aml.sweep(REACH, timeout=float("nan"))
    with pytest.raises(TypeError, match="seeds"):
        aml.sweep(REACH, seeds=["a"])  # type: ignore[list-item]
    with pytest.raises(TypeError, match="a program is a path"):
        aml.sweep([REACH, 3])  # type: ignore[list-item]
    rows = aml.sweep(REACH, jitter=("no_such_object", 0.1, 1), backend="serial")
    assert (rows[0]["outcome"], rows[0]["kind"]) == ("error", "SETUP") and "no object" in rows[0]["message"]


def slow_program(tmp_path: Path) -> Path:
    program = tmp_path / "slow.aml"
    program.write_text("T0 = TIME();\nDELAY(40);\nRESULT('t', TIME() - T0);\n")
    return program


def test_a_killed_worker_s_run_is_retried_and_no_row_is_lost(tmp_path: Path) -> None:
    program = slow_program(tmp_path)
    result: list[aml.SweepResult] = []
    thread = threading.Thread(target=lambda: result.append(aml.sweep(program, seeds=range(6), workers=2)))
    thread.start()
    # Kill one of the pool's workers while it runs.
    deadline = time.monotonic() + 60
    victims: list[Any] = []
    while not victims and time.monotonic() < deadline:
        time.sleep(0.2)
        victims = multiprocessing.active_children()
    assert victims, "the pool started no worker"
    time.sleep(0.3)
    os.kill(victims[0].pid, signal.SIGKILL)
    thread.join(timeout=300)
    victims[0].join(timeout=5)
    assert victims[0].exitcode == -signal.SIGKILL
    rows = result[0]
    assert [r["run"] for r in rows] == list(range(6)) and not rows.interrupted
    assert [r["outcome"] for r in rows] == ["ok"] * 6
    assert all(r["t"] == pytest.approx(40) for r in rows)


def test_ctrl_c_returns_the_rows_done(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    program = slow_program(tmp_path)
    # Ctrl-C as Python takes it in a terminal, whatever this process was started with (a
    # shell's background job starts with SIGINT ignored, and Python then keeps it so).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        interrupt_both(program, monkeypatch)
    finally:
        signal.signal(signal.SIGINT, previous)


def interrupt_both(program: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib

    engine = importlib.import_module("aml.sweep")  # the module (aml.sweep is its function)
    step = engine._Progress.step
    for backend in ("serial", "process"):
        # Ctrl-C half a second after the first row is done, however long the pool took to
        # start (a loaded machine took more than 4 s).
        first = threading.Event()

        def stepped(self: Any, n: int = 1, first: threading.Event = first) -> None:
            step(self, n)
            if not first.is_set():
                first.set()
                threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()

        monkeypatch.setattr(engine._Progress, "step", stepped)
        started = time.monotonic()
        rows = aml.sweep(program, seeds=range(200), backend=backend, workers=2)
        assert first.is_set() and rows.interrupted, backend
        assert 0 < len(rows) < 200 and all(r["outcome"] == "ok" for r in rows), backend
        assert [r["run"] for r in rows] == sorted(r["run"] for r in rows)
        assert time.monotonic() - started < 60, backend


def test_the_process_backend_works_from_a_script_on_standard_input() -> None:
    import subprocess
    import sys

    script = f"import aml\nrows = aml.sweep({str(REACH)!r}, seeds=range(3), progress=False)\n" \
             "print([r['outcome'] for r in rows])\n"
    done = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    assert done.stdout.strip() == "['ok', 'ok', 'ok']", done.stdout


def test_the_module_cli_writes_parquet_and_the_plot(tmp_path: Path, serial: aml.SweepResult) -> None:
    import subprocess
    import sys

    import pyarrow.parquet  # type: ignore[import-not-found, import-untyped, unused-ignore]

    out, png = tmp_path / "rows.parquet", tmp_path / "success.png"
    done = subprocess.run(
        [sys.executable, "-m", "aml", "sweep", str(REACH), "--jitter", "feeder", "0.3", "12", "--seeds", "0..1",
         "--out", str(out), "--plot", str(png), "--backend", "serial"],
        capture_output=True, text=True, timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(str(serial.summary()).splitlines()[0])
    table = pyarrow.parquet.read_table(out)
    assert table.column("outcome").to_pylist() == [r["outcome"] for r in serial]
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = subprocess.run([sys.executable, "-m", "aml", "sweep", str(REACH), "--seeds", "x"], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "not a seed" in bad.stderr
