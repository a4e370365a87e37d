"""The example script runs the insertion task, reads its trace and plots the forces."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from conftest import SCRIPTS


def test_insert_forces_script(tmp_path: Path) -> None:
    png = tmp_path / "forces.png"
    trace = tmp_path / "insert.mcap"
    done = subprocess.run(
        [sys.executable, str(SCRIPTS / "insert_forces.py"), "--out", str(png), "--trace", str(trace)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "seated" in done.stdout
    assert "bolt at (18.0" in done.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 20_000
    assert trace.stat().st_size > 100_000
