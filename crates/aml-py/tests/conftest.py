"""Shared fixtures of the aml Python tests: the repository's files and quiet shells."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Iterator

import pytest

import aml

REPO = Path(__file__).resolve().parents[3]
SCRIPTS = REPO / "scripts"
WORLDS = REPO / "tests" / "worlds"

# Figures the tests report at the end of the run (the feeder sweep's success rate).
REPORT: list[str] = []


@pytest.fixture
def out() -> io.StringIO:
    """Where a shell's DISPLAY output goes, to be looked at."""
    return io.StringIO()


@pytest.fixture
def shell(out: io.StringIO) -> Iterator[aml.Shell]:
    """The RS-1 in its workcell, its output captured."""
    with aml.Shell(output=out) as s:
        yield s


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    if REPORT:
        terminalreporter.section("aml figures")
        for line in REPORT:
            terminalreporter.write_line(line)
