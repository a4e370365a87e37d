"""Scenario sweeps: one program run over every combination of worlds, seeds and jitter offsets,
each run on a fresh cell, the outcomes and what the programs reported as a table.

>>> import aml
>>> table = aml.sweep("scripts/insert.aml", jitter=("feeder", 0.3, 200), workers=2)
>>> print(table.summary())

Every run is independent and deterministic (its row depends only on its world, seed and
offset, wall time aside), so the backends give the same rows: ``"serial"`` (in this
process), ``"process"`` (a pool of worker processes on this machine, the default) and
``"ray"`` (tasks of a few runs on a Ray cluster, each worker importing ``aml`` itself). A worker
that dies has its run retried (at most 3 times); a run that fails or hangs is a row saying
why, never the sweep's failure; Ctrl-C stops scheduling and returns the rows done.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import math
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Union, cast

from ._aml import _interrupt_runs, _jitter_offset, _run_sweep_case

_Path = Union[str, "os.PathLike[str]"]

#: How many times a run whose worker died is tried again before its row says so.
RETRIES = 3

#: The columns every row has, before those of what the program reported.
COLUMNS = (
    "run", "world", "seed", "jitter", "dx", "dy", "outcome", "kind", "message", "sim_time", "wall_time", "trace",
)


def _sources(program: _Path | Sequence[_Path]) -> list[tuple[str, str]]:
    paths = [program] if isinstance(program, (str, os.PathLike)) else list(program)
    if not paths:
        raise ValueError("sweep needs a program: a path, or a list of paths run in order")
    sources = []
    for path in paths:
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"a program is a path (str or os.PathLike), found {type(path).__name__}")
        try:
            sources.append((os.fspath(path), Path(path).read_text(encoding="utf-8")))
        except OSError as error:
            raise FileNotFoundError(f"cannot read the program {os.fspath(path)}: {error.strerror}") from None
    return sources


def _jitter(jitter: Any) -> tuple[list[str], float, int] | None:
    if jitter is None:
        return None
    try:
        objects, amount, count = jitter
    except (TypeError, ValueError):
        raise TypeError("jitter is (objects, amount_in, count), like ('feeder', 0.3, 100)") from None
    names = [n.strip() for n in objects.split(",")] if isinstance(objects, str) else [str(n) for n in objects]
    if not names or not all(names):
        raise ValueError("jitter names at least one object")
    if isinstance(amount, bool) or not isinstance(amount, (int, float)) or not math.isfinite(amount) or amount < 0:
        raise ValueError(f"jitter's amount is a distance in inches of 0 or more, found {amount!r}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"jitter's count is a whole number of offsets, 1 or more, found {count!r}")
    return names, float(amount), count


class SweepResult:
    """The rows of a sweep, one per run in the order of the runs (worlds, then seeds, then
    jitter offsets), each a dict: :data:`COLUMNS`, then one column per name the programs
    reported with ``RESULT`` or ``metrics`` gave."""

    def __init__(self, rows: list[dict[str, Any]], interrupted: bool, amount: float | None) -> None:
        self.rows = rows
        #: Whether Ctrl-C stopped the sweep before every run had run.
        self.interrupted = interrupted
        self._amount = amount

    @property
    def columns(self) -> list[str]:
        """Every column: :data:`COLUMNS`, then the reported ones in the order first seen."""
        extra: dict[str, None] = {}
        for row in self.rows:
            for key in row:
                if key not in COLUMNS:
                    extra.setdefault(key)
        return list(COLUMNS) + list(extra)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.rows)

    def __getitem__(self, index: int) -> dict[str, Any]:
        return self.rows[index]

    def __repr__(self) -> str:
        ok = sum(r["outcome"] == "ok" for r in self.rows)
        return f"<SweepResult: {len(self.rows)} runs, {ok} ok{', interrupted' if self.interrupted else ''}>"

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (pandas must be installed)."""
        import pandas  # type: ignore[import-not-found, import-untyped, unused-ignore]

        return pandas.DataFrame(self.rows, columns=self.columns)

    def to_arrow(self) -> Any:
        """The rows as a pyarrow Table (pyarrow must be installed)."""
        import pyarrow  # type: ignore[import-not-found, import-untyped, unused-ignore]

        columns = self.columns
        return pyarrow.table({c: [row.get(c) for row in self.rows] for c in columns})

    def to_csv(self, path: _Path) -> None:
        """Writes the rows as CSV (an aggregate a program reported as its AML text)."""
        with open(path, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns)
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: _cell(v) for k, v in row.items()})

    def summary(self) -> SweepSummary:
        """Success rates: overall, by world and by jitter distance (in bins)."""
        return SweepSummary(self.rows, self._amount)

    def plot(self, path: _Path, *, bins: int = 6) -> None:
        """Draws the success rate against the jitter distance, a line per world, with the runs
        counted in each bin, to a PNG (matplotlib must be installed)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        summary = self.summary()
        figure, axes = plt.subplots(figsize=(7, 4.2), dpi=120)
        worlds = sorted({r["world"] for r in self.rows}, key=str)
        for world in worlds:
            rows = [r for r in self.rows if r["world"] == world]
            SweepSummary(rows, self._amount).draw(axes, label=str(world), bins=bins)
        axes.set_xlabel("jitter distance (in)")
        axes.set_ylabel("runs that ended ok (%)")
        axes.set_ylim(-5, 110)
        axes.set_title(f"{summary.ok} of {summary.runs} runs ok ({100 * summary.success_rate:.1f} %)")
        axes.grid(True, alpha=0.3)
        if len(worlds) > 1:
            axes.legend(title="world")
        figure.tight_layout()
        figure.savefig(path)
        plt.close(figure)


def _cell(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return "<" + ", ".join(str(_cell(v)) for v in value) + ">"
    return value


class SweepSummary:
    """Success rates of a sweep's rows: :attr:`success_rate`, :meth:`by_world`,
    :meth:`jitter_bins`; ``str()`` of it is a small table."""

    def __init__(self, rows: list[dict[str, Any]], amount: float | None) -> None:
        self._rows = rows
        self._amount = amount
        self.runs = len(rows)
        self.ok = sum(r["outcome"] == "ok" for r in rows)
        #: The fraction of runs that ended ``ok`` (0 with no runs).
        self.success_rate = self.ok / self.runs if self.runs else 0.0
        #: How many runs ended each way.
        self.outcomes = {o: sum(r["outcome"] == o for r in rows) for o in ("ok", "abort", "error", "timeout")}

    def by_world(self) -> dict[str, tuple[int, int]]:
        """(ok, runs) for each world."""
        out: dict[str, tuple[int, int]] = {}
        for row in self._rows:
            ok, n = out.get(row["world"], (0, 0))
            out[row["world"]] = (ok + (row["outcome"] == "ok"), n + 1)
        return out

    def jitter_bins(self, bins: int = 6) -> list[tuple[float, float, int, int]]:
        """(from, to, ok, runs) for equal bins of the jitter distance, up to its amount."""
        top = self._amount or max((math.hypot(r["dx"], r["dy"]) for r in self._rows), default=0.0)
        if top <= 0:
            return [(0.0, 0.0, self.ok, self.runs)]
        edges = [top * i / bins for i in range(bins + 1)]
        counts = [[0, 0] for _ in range(bins)]
        for row in self._rows:
            at = min(int(math.hypot(row["dx"], row["dy"]) / top * bins), bins - 1)
            counts[at][0] += row["outcome"] == "ok"
            counts[at][1] += 1
        return [(edges[i], edges[i + 1], ok, n) for i, (ok, n) in enumerate(counts)]

    def draw(self, axes: Any, *, label: str | None = None, bins: int = 6) -> None:
        """Draws the success rate (%) against the jitter distance on matplotlib ``axes``, a
        point per bin with runs in it, each marked with its count of runs ok."""
        points = [b for b in self.jitter_bins(bins) if b[3]]
        xs = [(lo + hi) / 2 for lo, hi, _, _ in points]
        ys = [100 * ok / n for _, _, ok, n in points]
        axes.plot(xs, ys, marker="o", label=label)
        for x, y, (_, _, ok, n) in zip(xs, ys, points):
            axes.annotate(f"{ok}/{n}", (x, y), textcoords="offset points", xytext=(0, 6), ha="center", fontsize=8)

    def __str__(self) -> str:
        others = ", ".join(f"{n} {o}" for o, n in self.outcomes.items() if n and o != "ok")
        lines = [f"{self.ok} of {self.runs} runs ok ({100 * self.success_rate:.1f} %)" + (f"; {others}" if others else "")]
        worlds = self.by_world()
        if len(worlds) > 1:
            lines.append("by world:")
            lines += [f"  {w:<32} {ok:>6} / {n:<6} {100 * ok / n:5.1f} %" for w, (ok, n) in worlds.items()]
        if self._amount:
            lines.append("by jitter distance (in):")
            lines += [f"  {lo:6.3f} - {hi:6.3f}  {ok:>6} / {n:<6} " + (f"{100 * ok / n:5.1f} %" if n else "    -")
                      for lo, hi, ok, n in self.jitter_bins()]
        return "\n".join(lines)


def _runs(sources: list[tuple[str, str]], worlds: Sequence[_Path | None], seeds: Sequence[int],
          jitter: tuple[list[str], float, int] | None, robot: _Path | None, metrics: list[tuple[str, str]],
          timeout: float | None, trace_failures: _Path | None) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Every run as (its spec for the engine, the row's first columns)."""
    offsets: list[tuple[int | None, float, float]] = [(None, 0.0, 0.0)]
    if jitter is not None:
        names, amount, count = jitter
        key = ",".join(n.lower() for n in names)
        offsets = [(n + 1, *_jitter_offset(key, n, amount)) for n in range(count)]
    runs = []
    for index, (world, seed, (n, dx, dy)) in enumerate(itertools.product(worlds, seeds, offsets)):
        spec: dict[str, Any] = {
            "sources": sources,
            "robot": os.fspath(robot) if robot is not None else None,
            "world": os.fspath(world) if world is not None else None,
            "seed": seed,
            "shift": (jitter[0], dx, dy) if jitter is not None else None,
            "timeout": timeout,
            "metrics": metrics,
            "trace": os.path.join(os.fspath(trace_failures), f"run-{index:05d}.mcap") if trace_failures else None,
        }
        head = {"run": index, "world": os.fspath(world) if world is not None else "workcell", "seed": seed,
                "jitter": n, "dx": dx, "dy": dy}
        runs.append((spec, head))
    return runs


def _row(head: dict[str, Any], ran: dict[str, Any]) -> dict[str, Any]:
    row = dict(head)
    for key in ("outcome", "kind", "message", "sim_time", "wall_time", "trace"):
        row[key] = ran.get(key)
    for name, value in ran.get("results", {}).items():
        if name in COLUMNS:
            name = "result_" + name
        row[name] = value
    return row


def _failed_row(head: dict[str, Any], kind: str, message: str) -> dict[str, Any]:
    return _row(head, {"outcome": "error", "kind": kind, "message": message, "sim_time": 0.0, "wall_time": 0.0})


class _Progress:
    """A line on standard error: runs done, the rate, the time left."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.start = total, 0, time.monotonic()
        self.enabled = enabled and sys.stderr.isatty()
        self.last = 0.0

    def step(self, n: int = 1) -> None:
        self.done += n
        now = time.monotonic()
        if not self.enabled or (now - self.last < 0.1 and self.done < self.total):
            return
        self.last = now
        rate = self.done / max(now - self.start, 1e-9)
        left = (self.total - self.done) / rate if rate > 0 else float("inf")
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs, "
                         f"{rate:.1f}/s, {left:.0f} s left ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _serial(runs: list[tuple[dict[str, Any], dict[str, Any]]], progress: _Progress,
            rows: dict[int, dict[str, Any]]) -> None:
    """The runs one after the other on a thread of this process, so that Ctrl-C reaches the
    caller's thread at once (and stops the run in progress, whose row is then left out)."""
    stopped = threading.Event()
    failure: list[BaseException] = []

    def work() -> None:
        try:
            for spec, head in runs:
                ran = _run_sweep_case(spec)
                if stopped.is_set():
                    return
                rows[head["run"]] = _row(head, ran)
                progress.step()
        except BaseException as error:  # handed to the caller's thread
            failure.append(error)

    thread = threading.Thread(target=work, name="aml-sweep", daemon=True)
    thread.start()
    try:
        while thread.is_alive():
            thread.join(0.2)
    except KeyboardInterrupt:
        stopped.set()
        _interrupt_runs()
        thread.join()
        raise
    if failure:
        raise failure[0]


def _worker(connection: multiprocessing.connection.Connection) -> None:
    """A pool worker: runs the specs it is sent until it is sent None. Ctrl-C is the sweep's
    to handle (it kills the workers it needs to)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        spec = connection.recv()
        if spec is None:
            return
        connection.send(_run_sweep_case(spec))


@contextlib.contextmanager
def _main_not_imported() -> Iterator[None]:
    """While a worker starts: a spawned process imports its parent's main script again unless
    the parent has none, and a main that is not a file (``python - < script.py``, whose
    ``__file__`` is ``<stdin>``) cannot be, so every worker died at its start. The workers
    need nothing of it (they run aml), so such a main is hidden from them."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not isinstance(path, str) or os.path.isfile(path):
        yield
        return
    del main.__file__
    try:
        yield
    finally:
        main.__file__ = path


def _processes(runs: list[tuple[dict[str, Any], dict[str, Any]]], workers: int, timeout: float | None,
               progress: _Progress, rows: dict[int, dict[str, Any]]) -> None:
    """A pool of worker processes, each given one run at a time: a worker that dies (or, past
    its run's time limit and a grace, hangs) is replaced and its run tried again."""
    context = multiprocessing.get_context("spawn")
    queue = list(reversed(runs))
    attempts: dict[int, int] = {}
    busy: dict[Any, tuple[Any, dict[str, Any], dict[str, Any], float]] = {}  # connection -> (process, spec, head, since)
    idle: list[tuple[Any, Any]] = []
    grace = None if timeout is None else timeout + 30.0

    def spawn() -> tuple[Any, Any]:
        parent, child = context.Pipe()
        process = context.Process(target=_worker, args=(child,), daemon=True)
        with _main_not_imported():
            process.start()
        child.close()
        return process, parent

    try:
        while queue or busy:
            while queue and len(busy) < workers:
                process, connection = idle.pop() if idle else spawn()
                spec, head = queue.pop()
                connection.send(spec)
                busy[connection] = (process, spec, head, time.monotonic())
            ready = multiprocessing.connection.wait(list(busy), timeout=0.5)
            for ready_one in ready:
                connection = cast(multiprocessing.connection.Connection, ready_one)
                process, spec, head, _ = busy.pop(connection)
                try:
                    rows[head["run"]] = _row(head, connection.recv())
                    idle.append((process, connection))
                    progress.step()
                except (EOFError, OSError):
                    _lost(process, spec, head, attempts, queue, rows, progress, "died")
            if grace is not None:
                now = time.monotonic()
                for connection, (process, spec, head, since) in list(busy.items()):
                    if now - since > grace:
                        busy.pop(connection)
                        process.kill()
                        _lost(process, spec, head, attempts, queue, rows, progress, "hung past its time limit")
    finally:
        for connection, (process, *_rest) in busy.items():
            process.kill()
        for process, connection in idle:
            try:
                connection.send(None)
            except OSError:
                pass
        for process, connection in idle:
            process.join(timeout=5)
            if process.is_alive():
                process.kill()


def _lost(process: Any, spec: dict[str, Any], head: dict[str, Any], attempts: dict[int, int], queue: list[Any],
          rows: dict[int, dict[str, Any]], progress: _Progress, how: str) -> None:
    process.join(timeout=5)
    n = attempts.get(head["run"], 0) + 1
    attempts[head["run"]] = n
    if n <= RETRIES:
        queue.append((spec, head))
    else:
        rows[head["run"]] = _failed_row(head, "WORKER", f"its worker {how} {n} times (exit code {process.exitcode})")
        progress.step()


#: Ray tasks submitted at a time: enough to keep a large cluster busy, few enough that
#: waiting on them is quick.
RAY_IN_FLIGHT = 512
#: Runs in one Ray task at most. A task costs about 16 ms besides its runs on a 2-core
#: machine (scheduling, the worker's round trip), as much as a tenth of a run; a few runs a
#: task make that a few ms a run, and a sweep still has four tasks for every CPU.
RAY_BATCH = 8


def _ray_task(specs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    from aml._aml import _run_sweep_case as run

    return [run(spec) for spec in specs]


def _ray(runs: list[tuple[dict[str, Any], dict[str, Any]]], address: str | None, progress: _Progress,
         rows: dict[int, dict[str, Any]]) -> None:
    """Ray tasks of up to ``RAY_BATCH`` runs each: Ray retries a task whose worker died
    (``max_retries``), and its rows come back together, so none is lost or twice. At most
    ``RAY_IN_FLIGHT`` tasks are submitted at a time, topped up as they finish, and each
    task's rows are taken as soon as it is done."""
    import ray  # type: ignore[import-not-found, import-untyped, unused-ignore]

    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False)
    task = ray.remote(max_retries=RETRIES, retry_exceptions=False)(_ray_task)
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    size = max(1, min(RAY_BATCH, len(runs) // (4 * cpus)))
    todo = [runs[at:at + size] for at in range(0, len(runs), size)][::-1]
    pending: dict[Any, list[tuple[dict[str, Any], dict[str, Any]]]] = {}
    try:
        while todo or pending:
            while todo and len(pending) < RAY_IN_FLIGHT:
                batch = todo.pop()
                pending[task.remote([spec for spec, _ in batch])] = batch
            done, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            if done:
                done, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0)
            for ref in done:
                batch = pending.pop(ref)
                try:
                    results = ray.get(ref)
                    for (_, head), result in zip(batch, results):
                        rows[head["run"]] = _row(head, result)
                except Exception as error:  # a worker that died more than RETRIES times
                    for _, head in batch:
                        rows[head["run"]] = _failed_row(head, "WORKER", f"{type(error).__name__}: {error}")
                progress.step(len(batch))
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def sweep(
    program: _Path | Sequence[_Path],
    *,
    worlds: Iterable[_Path | None] | None = None,
    seeds: Iterable[int] = range(1),
    jitter: tuple[str | Sequence[str], float, int] | None = None,
    robot: _Path | None = None,
    metrics: Mapping[str, str] | None = None,
    backend: str = "process",
    address: str | None = None,
    workers: int | None = None,
    trace_failures: _Path | None = None,
    timeout: float | None = None,
    progress: bool = True,
) -> SweepResult:
    """Runs ``program`` (a path, or a list of paths run in order in one session) once for every
    combination of ``worlds`` (world files; ``None`` is the built-in workcell, the default),
    ``seeds`` and ``jitter`` offsets, each on a fresh cell, and returns the rows.

    ``jitter=(objects, amount, count)`` moves the named objects (a name, comma-separated
    names or a list) by ``count`` offsets drawn uniformly over the disc of ``amount`` inches,
    the same offsets for every world and seed and on every machine. ``metrics`` maps column
    names to AML expressions worked out after each run (``{"bolt_z": "WHERE('bolt')(3)"}``);
    the values a program reports with ``RESULT(name, value)`` are columns too. ``timeout``
    is each run's wall-time limit (s; the row says ``timeout``). ``trace_failures`` is a
    folder that keeps the MCAP trace of every run that does not end ``ok``.

    ``backend`` is ``"serial"``, ``"process"`` (``workers`` processes, default one per core)
    or ``"ray"`` (``ray.init(address)`` unless Ray is initialised already; the program,
    robot and world files must be readable at the same paths on every worker).
    ``progress`` draws a progress line on standard error when it is a terminal."""
    sources = _sources(program)
    world_list: list[_Path | None] = [None] if worlds is None else list(worlds)
    for world in world_list:
        if world is not None and not isinstance(world, (str, os.PathLike)):
            raise TypeError(f"a world is a path or None (the built-in workcell), found {type(world).__name__}")
    try:
        seed_list = [int(s) for s in seeds]
    except (TypeError, ValueError):
        raise TypeError("seeds are whole numbers, like range(100)") from None
    if not world_list or not seed_list:
        raise ValueError("a sweep needs at least one world and one seed")
    shift = _jitter(jitter)
    metric_list = [(str(k), str(v)) for k, v in (metrics or {}).items()]
    if timeout is not None and not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"timeout is a number of seconds above 0, found {timeout!r}")
    if backend not in ("serial", "process", "ray"):
        raise ValueError(f"backend is 'serial', 'process' or 'ray', found {backend!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers is a whole number, 1 or more, found {workers!r}")
    if trace_failures is not None:
        os.makedirs(trace_failures, exist_ok=True)
    runs = _runs(sources, world_list, seed_list, shift, robot, metric_list, timeout, trace_failures)
    rows: dict[int, dict[str, Any]] = {}
    bar = _Progress(len(runs), progress)
    interrupted = False
    _interrupt_runs(clear=True)
    try:
        if backend == "serial":
            _serial(runs, bar, rows)
        elif backend == "process":
            _processes(runs, workers or os.cpu_count() or 1, timeout, bar, rows)
        else:
            _ray(runs, address, bar, rows)
    except KeyboardInterrupt:
        interrupted = True
        _interrupt_runs()
    finally:
        bar.close()
    ordered = [rows[i] for i in sorted(rows)]
    return SweepResult(ordered, interrupted or len(ordered) < len(runs), shift[1] if shift else None)


def _seeds(text: str) -> list[int]:
    """`1..1000`, `1,2,5..8`: as `aml test` and `aml sweep` take seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        low, dots, high = part.strip().partition("..")
        try:
            seeds += list(range(int(low), int(high) + 1)) if dots else [int(low)]
        except ValueError:
            raise ValueError(f"'{part}' is not a seed or a range of seeds like 1..5") from None
    return seeds


def _main(argv: list[str] | None = None) -> int:
    """``python -m aml sweep``: what ``aml sweep`` hands over for the Ray backend, ``--plot``
    and Parquet (the same options)."""
    import argparse
    import json

    parser = argparse.ArgumentParser(prog="aml sweep", description="A program over worlds, seeds and jitter offsets.")
    parser.add_argument("files", nargs="+")
    parser.add_argument("--robot")
    parser.add_argument("--world", action="append", default=[], help="a world file (repeat); workcell: the built-in")
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--jitter", nargs=3, metavar=("OBJ[,OBJ]", "AMOUNT", "COUNT"))
    parser.add_argument("--backend", default="process", choices=["serial", "process", "ray"])
    parser.add_argument("--address")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--out")
    parser.add_argument("--plot")
    parser.add_argument("--trace-failures")
    parser.add_argument("--timeout", type=float)
    parser.add_argument("--metric", action="append", default=[], metavar="NAME=EXPR")
    args = parser.parse_args(argv)
    try:
        jitter = None
        if args.jitter:
            jitter = (args.jitter[0], float(args.jitter[1]), int(args.jitter[2]))
        worlds = [None if w == "workcell" else w for w in args.world] or None
        metrics = {}
        for metric in args.metric:
            name, equals, expression = metric.partition("=")
            if not (equals and name.strip() and expression.strip()):
                raise ValueError(f"--metric is NAME=AML expression, found {metric!r}")
            metrics[name.strip()] = expression.strip()
        table = sweep(args.files, worlds=worlds, seeds=_seeds(args.seeds), jitter=jitter, robot=args.robot,
                      backend=args.backend, address=args.address, workers=args.workers,
                      trace_failures=args.trace_failures, timeout=args.timeout, metrics=metrics)
    except (ValueError, TypeError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.out:
        if args.out.endswith(".parquet"):
            import pyarrow.parquet  # type: ignore[import-not-found, import-untyped, unused-ignore]

            pyarrow.parquet.write_table(table.to_arrow(), args.out)
        elif args.out.endswith(".json"):
            with open(args.out, "w", encoding="utf-8") as f:
                json.dump(table.rows, f, indent=2, default=str)
        else:
            table.to_csv(args.out)
    if args.plot:
        table.plot(args.plot)
    print(table.summary())
    if table.interrupted:
        print(f"interrupted: {len(table)} runs done")
        return 130
    return 0


__all__ = ["COLUMNS", "RETRIES", "SweepResult", "SweepSummary", "sweep"]
