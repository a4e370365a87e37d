"""COBEGIN from Python: branches at once in simulated time, events, errors, traces."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

import aml


def test_branches_run_at_once(shell: aml.Shell) -> None:
    start = shell.time
    shell.run("COBEGIN MOVE(<JX, JY>, <10, 10>); MOVE(GRIPPER, 1); COEND;")
    together = shell.time - start
    start = shell.time
    shell.run("MOVE(<JX, JY>, <20, 15>); MOVE(GRIPPER, 3);")
    assert together < shell.time - start - 0.1
    assert shell.qposition() == pytest.approx((20, 15, 20, 0, 0, 0, 3))


def test_a_python_function_in_a_branch_sees_the_shared_state(shell: aml.Shell, out: io.StringIO) -> None:
    calls: list[float] = []
    shell.define("note", lambda t: calls.append(t))
    shell.run(
        "EVENT('GO');"
        "COBEGIN"
        "  BEGIN MOVE(GRIPPER, 1.5); NOTE(TIME()); SIGNAL('GO'); END;"
        "  BEGIN WAIT('GO'); NOTE(TIME()); DISPLAY('after', ROUND(1000 * TIME())); END;"
        "COEND;"
    )
    assert len(calls) == 2 and calls[0] == calls[1] > 0
    assert "after" in out.getvalue()


def test_a_deadlock_is_an_error(shell: aml.Shell) -> None:
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.run("EVENT('A'); COBEGIN WAIT('A'); MOVE(JX, 12); COEND;")
    assert info.value.kind == "DEADLOCK"
    assert "branch 1" in info.value.message
    # The shell goes on, the arm where the other branch's move left it.
    assert shell.qposition()[0] == pytest.approx(12)
    assert shell.eval("1 + 1") == 2


def test_the_trace_records_each_statements_branch(tmp_path: Path) -> None:
    path = tmp_path / "cobegin.mcap"
    with aml.Shell(trace=path, output=io.StringIO()) as shell:
        shell.run("COBEGIN MOVE(JX, 12); BEGIN MOVE(GRIPPER, 2); DELAY(0.1); END; COEND;")
    trace = aml.read_trace(path)
    branches = {(s["branch"], s["text"]) for s in trace.program if s["event"] == "statement_start"}
    assert (1, "MOVE(JX, 12);") in branches
    assert (2, "DELAY(0.1);") in branches
    assert any(b == 0 for b, _ in branches)
