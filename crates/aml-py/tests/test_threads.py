"""Shells in threads: they run at once (the GIL is released) and give the same results."""

from __future__ import annotations

import io
import threading

import aml
from conftest import SCRIPTS


def insertion() -> tuple[tuple[float, float, float], float]:
    with aml.Shell(output=io.StringIO()) as shell:
        shell.run_file(SCRIPTS / "insert.aml")
        return shell.objects()["bolt"].position, shell.time


def test_threads_give_the_serial_results() -> None:
    serial = insertion()
    results: list[object] = [None, None]

    def work(slot: int) -> None:
        results[slot] = insertion()

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results == [serial, serial]


def test_one_shell_shared_by_threads_runs_one_program_at_a_time() -> None:
    with aml.Shell(output=io.StringIO()) as shell:
        shell.run("N = 0; BUMP: SUBR; N = N + 1; END;")

        def work() -> None:
            for _ in range(50):
                shell.run("BUMP();")

        threads = [threading.Thread(target=work) for _ in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert shell["N"] == 200
