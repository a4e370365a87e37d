"""Every error a Python user can meet: a clear exception, never a crash."""

from __future__ import annotations

import io
import time
from pathlib import Path

import pytest

import aml
from conftest import SCRIPTS, WORLDS


def test_syntax_errors_say_where(shell: aml.Shell) -> None:
    with pytest.raises(aml.AmlSyntaxError) as info:
        shell.run("X = 1;\nY = (2 + ;\nZ = ];", name="broken.aml")
    error = info.value
    assert isinstance(error, aml.AmlError)
    assert (error.file, error.line, error.column) == ("broken.aml", 2, 10)
    assert len(error.problems) == 2
    assert error.problems[1].line == 3
    assert "broken.aml:2:10" in str(error)
    # Nothing of a source that does not parse runs.
    with pytest.raises(aml.AmlRuntimeError):
        shell.eval("X")


def test_runtime_errors_carry_kind_place_and_stack(shell: aml.Shell) -> None:
    shell.run("INNER: SUBR(A);\n  RETURN(A + 'x');\nEND;\nOUTER: SUBR; RETURN(INNER(1)); END;", name="lib.aml")
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.run("Y = OUTER();", name="main.aml")
    error = info.value
    assert error.kind == "TYPE"
    assert (error.file, error.line) == ("lib.aml", 2)
    assert [entry.subr for entry in error.stack][:2] == ["INNER", "OUTER"]
    assert "found a string 'x'" in error.message
    assert "lib.aml:2" in str(error)


def test_abort_is_a_runtime_error_of_its_kind(shell: aml.Shell) -> None:
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.run("ABORT('stop here');")
    assert info.value.kind == "ABORT"


def test_protective_stop(out: io.StringIO) -> None:
    with aml.Shell(output=out) as shell:
        with pytest.raises(aml.ProtectiveStop) as info:
            # Straight down onto the table, unguarded.
            shell.run("MOVE(<JZ>, <2>);")
        assert info.value.kind == "COLLISION"
        assert isinstance(info.value, aml.AmlRuntimeError)


def test_limit_error_moves_nothing(shell: aml.Shell) -> None:
    before = shell.qposition()
    with pytest.raises(aml.LimitError) as info:
        shell.run("MOVE(<JX>, <500>);")
    assert info.value.kind == "LIMIT"
    assert shell.qposition() == before


def test_the_classic_failure_path_from_a_world_file(out: io.StringIO) -> None:
    with aml.Shell(world=WORLDS / "no_bolt.toml", output=out) as shell:
        with pytest.raises(aml.AmlRuntimeError) as info:
            shell.run_file(SCRIPTS / "insert.aml")
        assert info.value.kind == "ABORT"
        assert "no bolt in the feeder after 3 tries" in out.getvalue()


def test_files_that_do_not_exist(shell: aml.Shell, tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError) as info:
        shell.run_file(tmp_path / "missing.aml")
    assert info.value.filename == str(tmp_path / "missing.aml")
    with pytest.raises(FileNotFoundError):
        aml.Shell(world=tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError):
        aml.Shell(robot=tmp_path / "missing.urdf")
    with pytest.raises(FileNotFoundError):
        aml.read_trace(tmp_path / "missing.mcap")


def test_unusable_robot_and_world_files(tmp_path: Path) -> None:
    world = tmp_path / "bad.toml"
    world.write_text('name = "bad"\n[[objects]]\nname = "x"\nshapes = [{ kind = "sphere" }]\n')
    with pytest.raises(aml.SetupError, match="bad.toml is not usable"):
        aml.Shell(world=world)
    robot = tmp_path / "bad.urdf"
    robot.write_text("<robot name='r'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(aml.SetupError, match="bad.urdf is not usable"):
        aml.Shell(robot=robot)
    with pytest.raises(aml.SetupError, match="cannot record the trace"):
        aml.Shell(trace=tmp_path / "no-such-dir" / "t.mcap")


def test_wrong_argument_types_are_type_errors(shell: aml.Shell) -> None:
    with pytest.raises(TypeError):
        shell.run(42)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        shell.eval(None)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        shell.step("1")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        aml.Shell(seed="x")  # type: ignore[arg-type]
    with pytest.raises(OverflowError):
        aml.Shell(seed=-1)
    with pytest.raises(TypeError):
        aml.Shell(world=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        aml.read_trace(3.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        shell.run("X = 1;", timeout=-1)


def test_a_run_that_takes_too_long_stops(shell: aml.Shell) -> None:
    started = time.monotonic()
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.run("WHILE 1 DO X = 1;", timeout=0.2)
    assert info.value.kind == "TIMEOUT"
    assert time.monotonic() - started < 30
    # The shell is usable afterwards.
    assert shell.eval("1 + 1") == 2


def test_aml_errors_are_one_family() -> None:
    for cls in (
        aml.AmlSyntaxError,
        aml.AmlRuntimeError,
        aml.ProtectiveStop,
        aml.LimitError,
        aml.SetupError,
        aml.ShellClosedError,
        aml.ShellBusyError,
        aml.TraceError,
    ):
        assert issubclass(cls, aml.AmlError)
    assert issubclass(aml.ProtectiveStop, aml.AmlRuntimeError)
    assert issubclass(aml.LimitError, aml.AmlRuntimeError)


def test_ctrl_c_stops_the_program_and_raises_keyboard_interrupt(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys

    trace = tmp_path / "interrupted.mcap"
    # Python's own SIGINT handler, even when started where SIGINT is ignored (a background job).
    program = f"""
import aml, io, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
shell = aml.Shell(trace={str(trace)!r}, output=io.StringIO())
print("ready", flush=True)
try:
    shell.run("WHILE 1 DO BEGIN MOVE(<JX>, <10>); MOVE(<JX>, <30>); END;")
except KeyboardInterrupt:
    print("interrupted at", round(shell.time, 3), flush=True)
    print("still usable:", shell.eval("1 + 1"), flush=True)
    shell.close()
    sys.exit(0)
sys.exit(5)
"""
    proc = subprocess.Popen([sys.executable, "-c", program], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline() == "ready\n"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, out
    assert "interrupted at" in out and "still usable: 2" in out
    recorded = aml.read_trace(trace)
    assert recorded.cut_short is None
    assert any("interrupt" in line["message"].lower() for line in recorded.log if line["level"] == 4)
