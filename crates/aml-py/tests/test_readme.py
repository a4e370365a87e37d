"""The README's Python example runs as written."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import aml
from conftest import REPO


def test_readme_python_example(tmp_path: Path) -> None:
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Python") :]
    example = re.search(r"```python\n(.*?)```", section, re.S)
    assert example is not None
    (tmp_path / "scripts").symlink_to(REPO / "scripts")
    with aml.Shell(trace=tmp_path / "run.mcap", output=io.StringIO()) as shell:
        shell.run("MOVE(<JX>, <10>);")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            exec(compile(example.group(1), "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert "seated" in printed.getvalue()
    assert "(18.0" in printed.getvalue()
