"""Traces recorded from Python and read back with aml.read_trace."""

from __future__ import annotations

import io
import subprocess
from pathlib import Path

import numpy as np
import pytest

import aml
from conftest import SCRIPTS


@pytest.fixture(scope="module")
def insertion_trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("trace") / "insert.mcap"
    with aml.Shell(trace=path, output=io.StringIO()) as shell:
        assert shell.trace == str(path)
        shell.run_file(SCRIPTS / "insert.aml")
    return path


def test_numeric_channels_are_numpy_arrays(insertion_trace: Path) -> None:
    trace = aml.read_trace(insertion_trace)
    assert trace.cut_short is None
    joints = trace.joints
    assert joints.values.shape == (len(joints.t), len(trace.joint_names))
    assert joints.velocity is not None and joints.velocity.shape == joints.values.shape
    assert trace.joint_names[:3] == ["JX", "JY", "JZ"]
    # One sample per 1 ms tick, in time order, to the end of the run (11.7 s).
    assert np.all(np.diff(joints.t) > 0)
    assert np.allclose(np.diff(joints.t)[1:], 0.001)
    assert trace.end_time == pytest.approx(joints.t[-1])
    assert 11 < trace.end_time < 13
    assert len(trace.sensors) == len(joints)
    # The fingers squeezed the bolt; FZ pressed when it seated.
    assert trace.sensor("SLP").max() > 1
    assert trace.sensor("FZ").max() > 8
    assert trace["/joints"] is trace.joints
    # Every channel of the recorder's table is in the trace, and nothing else.
    assert set(trace.counts) == {topic for topic, _schema in aml.CHANNELS}
    with pytest.raises(KeyError, match="no column"):
        trace.sensor("NOPE")
    with pytest.raises(KeyError, match="no channel"):
        trace["/nope"]


def test_a_json_trace_reads_back_the_same(insertion_trace: Path, tmp_path: Path) -> None:
    path = tmp_path / "insert-json.mcap"
    with aml.Shell(trace=path, output=io.StringIO(), trace_encoding="json") as shell:
        shell.run_file(SCRIPTS / "insert.aml")
    proto, text = aml.read_trace(insertion_trace), aml.read_trace(path)
    assert (proto.encoding, text.encoding) == ("protobuf", "json")
    assert np.array_equal(proto.joints.values, text.joints.values)
    assert np.array_equal(proto.sensors.values, text.sensors.values)
    assert proto.program == text.program and proto.motion == text.motion and proto.log == text.log
    assert path.stat().st_size > insertion_trace.stat().st_size
    with pytest.raises(ValueError, match="'protobuf' or 'json'"):
        aml.Shell(trace_encoding="xml")  # type: ignore[arg-type]


def test_tf_rate_sets_how_often_tf_is_written(tmp_path: Path) -> None:
    counts = {}
    for rate in (1000.0, 100.0):
        path = tmp_path / f"tf-{rate:.0f}.mcap"
        with aml.Shell(trace=path, output=io.StringIO(), tf_rate=rate) as shell:
            shell.run("DMOVE(<JX, JY>, <3, 2>);")
        counts[rate] = aml.read_trace(path).counts["/tf"]
    assert counts[1000.0] > 9 * counts[100.0] > 0
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="tf_rate"):
            aml.Shell(tf_rate=bad)
    with pytest.raises(TypeError):
        aml.Shell(tf_rate="fast")  # type: ignore[arg-type]


def test_events_are_records(insertion_trace: Path) -> None:
    trace = aml.read_trace(insertion_trace)
    starts = [e for e in trace.program if e["event"] == "statement_start"]
    assert starts and starts[0]["file"].endswith("insert.aml")
    calls = [e["subr"] for e in trace.program if e["event"] == "call"]
    assert "PICK" in calls and "INSERT" in calls
    assert any(m["event"] == "start" for m in trace.motion)
    assert trace.monitor, "the grasp and the descent tripped monitors"
    assert {t["sensor"] for t in trace.monitor} >= {"FZ"}
    messages = [line["message"] for line in trace.log]
    assert any("seated" in m for m in messages)
    assert list(trace.sources) == [str(SCRIPTS / "insert.aml")]
    assert "PICK: SUBR" in trace.sources[str(SCRIPTS / "insert.aml")]
    assert trace.metadata["seed"] == "0"


def test_errors_end_up_in_the_trace(tmp_path: Path) -> None:
    path = tmp_path / "limit.mcap"
    shell = aml.Shell(trace=path, output=io.StringIO())
    with pytest.raises(aml.LimitError):
        shell.run("MOVE(<JX>, <500>);")
    shell.close()
    trace = aml.read_trace(path)
    assert [m["event"] for m in trace.motion] == ["refused"]
    assert any(line["level"] == 4 and "LIMIT" in line["message"] for line in trace.log)


def test_a_trace_cut_off_mid_write_reads_up_to_the_cut(insertion_trace: Path, tmp_path: Path) -> None:
    whole = insertion_trace.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: len(whole) // 2])
    trace = aml.read_trace(cut)
    assert trace.cut_short
    assert 0 < len(trace.joints) < len(aml.read_trace(insertion_trace).joints)
    assert "cut short" in repr(trace)


def test_files_that_are_not_traces(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(aml.TraceError, match="not an MCAP file"):
        aml.read_trace(junk)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(aml.TraceError):
        aml.read_trace(empty)


def test_traces_of_unclosed_shells_are_finished_at_exit(tmp_path: Path) -> None:
    path = tmp_path / "exit.mcap"
    program = f"import aml, io; s = aml.Shell(trace={str(path)!r}, output=io.StringIO()); s.run('MOVE(<JX>, <10>);')"
    subprocess.run([__import__("sys").executable, "-c", program], check=True, timeout=120)
    trace = aml.read_trace(path)
    assert trace.cut_short is None
    assert trace.joint("JX")[-1] == pytest.approx(10)


def test_a_session_of_several_sources_is_one_trace(tmp_path: Path) -> None:
    path = tmp_path / "session.mcap"
    with aml.Shell(trace=path, output=io.StringIO()) as shell:
        shell.run("UP: SUBR(D); DMOVE(<JZ>, <D>); END;", name="lib.aml")
        shell.run("UP(1); DISPLAY('up');")
        with pytest.raises(aml.AmlSyntaxError):
            shell.run("UP(;")
        shell.step(0.25)
        shell.reset()
        shell.run("UP(2);")
    trace = aml.read_trace(path)
    assert sorted(trace.sources) == ["<python 2>", "<python 3>", "<python 4>", "lib.aml"]
    assert [line["message"] for line in trace.log if line["level"] == 2] == ["up"]
    assert any("syntax errors in <python 3>" in line["message"] for line in trace.log)
    # The clock goes on across the reset.
    assert np.all(np.diff(trace.joints.t) > 0)
    assert trace.joint("JZ")[-1] == pytest.approx(trace.joint("JZ")[0] + 2)


def test_the_compliant_insertion_presses_a_plateau_of_ten_ounces(tmp_path: Path) -> None:
    # scripts/insert_compliant.aml seats the bolt holding FZ at 10 ozf; nothing in the run
    # presses harder than that (the guarded insertion lands the head with about 44 ozf).
    path = tmp_path / "compliant.mcap"
    with aml.Shell(trace=path, output=io.StringIO()) as shell:
        shell.run_file(SCRIPTS / "insert_compliant.aml")
    trace = aml.read_trace(path)
    t, fz = trace.sensors.t, trace.sensor("FZ")
    assert fz.max() < 10.5
    # The plateau: the last 0.1 s of the seating move within 0.5 ozf of 10, after which the
    # hand opens and the force drops to nothing.
    on = np.flatnonzero(np.abs(fz - 10) <= 0.5)
    assert on.size >= 100
    plateau = t[on]
    assert plateau[-1] - plateau[0] >= 0.099
    assert np.all(np.diff(plateau) < 0.0015), "one unbroken plateau"
    # It is reached within 0.1 s of the head landing (FZ rising above its carrying -1.8 ozf).
    landing = t[np.flatnonzero((fz > 0) & (t > t[np.argmin(fz)]))[0]]
    assert plateau[0] - landing < 0.1
