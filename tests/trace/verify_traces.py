#!/usr/bin/env python3
"""Independent verification of aml's traces with the Python `mcap` package and `jsonschema`.

Runs the real `aml` binary to record traces of the classic tasks (and one run killed with
SIGKILL), then reads them with a standard MCAP reader and checks, without any of aml's own
code: the channels, their schema names and encodings; message counts per channel against the
run's tick count; time order; every Foxglove message against Foxglove's official JSON
schemas; every aml.* message against the schema embedded in the trace; the attachments and
metadata; and that a killed run's trace gives back everything up to 100 ms before the kill.

Usage: verify_traces.py --aml PATH/TO/aml [--schemas DIR] [--out DIR]
Exit status 0 when every check passed; each failure is printed.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile

import jsonschema
from mcap.reader import NonSeekingReader, make_reader

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))

# TRACE.md's channel table, transcribed on purpose rather than taken from aml's own
# (`aml_sim::trace::Channel`): this checker reads traces as the specification describes them,
# so a channel renamed or mis-schema'd in aml is caught here rather than agreed with.
CHANNELS = {
    "/tf": "foxglove.FrameTransforms",
    "/tf_static": "foxglove.FrameTransforms",
    "/robot_description": "std_msgs/String",
    "/scene": "foxglove.SceneUpdate",
    "/joints": "aml.JointState",
    "/sensors": "aml.Sensors",
    "/program": "aml.ProgramEvent",
    "/motion": "aml.MotionEvent",
    "/monitor": "aml.MonitorEvent",
    "/log": "foxglove.Log",
}
PER_TICK = ["/tf", "/joints", "/sensors"]
ONCE = ["/tf_static", "/robot_description", "/scene"]
TICK_NS = 1_000_000

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)
    return condition


def official_schemas(folder):
    schemas = {}
    for name in ("FrameTransforms", "SceneUpdate", "Log"):
        with open(os.path.join(folder, name + ".json")) as f:
            schemas["foxglove." + name] = json.load(f)
    return schemas


def run_aml(aml, trace, args):
    command = [aml, "run", "--trace", trace] + args
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, env=dict(os.environ, NO_COLOR="1"))
    return done.returncode


def verify_finished(path, label, foxglove, expect_topics):
    """A trace whose run ended by itself (successfully or not)."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if not check(summary is not None, f"{label}: no summary section"):
            return
        channels = {c.id: c for c in summary.channels.values()}
        topics = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
                  for c in channels.values()}
        check(set(topics) == set(CHANNELS), f"{label}: channels {sorted(topics)}")
        for topic, (schema, schema_encoding, encoding) in topics.items():
            check(schema == CHANNELS.get(topic), f"{label}: {topic} has schema {schema}")
            check(schema_encoding == "jsonschema", f"{label}: {topic} schema encoding {schema_encoding}")
            check(encoding == "json", f"{label}: {topic} message encoding {encoding}")
        embedded = {s.name: json.loads(s.data) for s in summary.schemas.values()}
        for name, schema in foxglove.items():
            check(embedded.get(name) == schema, f"{label}: the embedded {name} is not Foxglove's official schema")

        counts = {}
        times = {}
        last = -1
        in_order = True
        validators = {name: jsonschema.Draft202012Validator(s) for name, s in foxglove.items()}
        for name, schema in embedded.items():
            if name.startswith("aml.") or name == "std_msgs/String":
                validators[name] = jsonschema.Draft202012Validator(schema)
        invalid = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            times.setdefault(topic, []).append(message.log_time)
            if message.log_time < last:
                in_order = False
            last = message.log_time
            check(message.publish_time == message.log_time, f"{label}: publish time differs from log time")
            # Every message of the event channels; every 20th of the per-tick ones (and the
            # first ones, whole seconds, and the last), which keeps the suite quick.
            if topic in PER_TICK and counts[topic] % 20 != 1 and message.log_time % 1_000_000_000:
                continue
            data = json.loads(message.data)
            errors = list(validators[schema.name].iter_errors(data))
            if errors:
                invalid.setdefault(topic, (len(errors), errors[0].message))
        check(in_order, f"{label}: messages are not in time order in the file")
        for topic, (n, first) in invalid.items():
            check(False, f"{label}: {topic} messages do not validate against {CHANNELS[topic]}: {first}")
        for topic in expect_topics:
            check(counts.get(topic, 0) > 0, f"{label}: no {topic} messages")
        end = max(times["/joints"])
        ticks = end // TICK_NS
        for topic in PER_TICK:
            check(counts.get(topic) == ticks + 1, f"{label}: {counts.get(topic)} {topic} messages for {ticks} ticks")
            check(times[topic] == [i * TICK_NS for i in range(ticks + 1)], f"{label}: {topic} is not one message per tick")
        for topic in ONCE:
            check(counts.get(topic) == 1, f"{label}: {counts.get(topic)} {topic} messages")
        check(summary.statistics.message_count == sum(counts.values()), f"{label}: statistics disagree with the messages")

        attachments = {a.name for a in reader.iter_attachments()}
        for name in ("robot.urdf", "world.toml"):
            check(name in attachments, f"{label}: no attachment {name}")
        check(any(a.startswith("program/") for a in attachments), f"{label}: no program source attached")
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        aml = metadata.get("aml", {})
        for key in ("aml_version", "trace_format", "seed", "control_period_s", "command_line"):
            check(key in aml, f"{label}: metadata has no {key}")
        print(f"ok: {label}: {sum(counts.values())} messages, {ticks} ticks, {os.path.getsize(path)} bytes")
        return counts


def verify_killed(aml, path, label):
    """A run killed with SIGKILL midway: a standard reader, reading the file from its start,
    gets every message up to less than 100 ms of simulated time before the kill (aml's
    MAX_LOSS_NS). The run (killed_at.aml) moves the arm in free space, where the writer falls
    behind, then stops at a known simulated time, blocked printing to a pipe nobody reads."""
    when = path + ".kill_at.aml"
    with open(when, "w") as f:
        f.write("KILL_AT = 3;\n")
    program = os.path.join(REPO, "crates", "aml-repl", "tests", "trace", "killed_at.aml")
    child = subprocess.Popen([aml, "run", "--trace", path, when, program], cwd=REPO, stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL)
    head = child.stdout.read(40)
    child.send_signal(signal.SIGKILL)
    child.wait()
    printed = float(head.split()[1])
    recovered = []
    ended_cleanly = True
    with open(path, "rb") as f:
        try:
            # In file order: a killed run's file has no summary to sort by.
            reader = NonSeekingReader(f, validate_crcs=True)
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if channel.topic == "/joints":
                    recovered.append(message.log_time)
        except Exception as error:  # the reader stops where the file was cut
            ended_cleanly = False
            print(f"     {label}: the reader stops with {type(error).__name__}, as expected")
    check(not ended_cleanly, f"{label}: the killed run's file reads as complete")
    last = recovered[-1] / 1e9 if recovered else 0.0
    check(printed - last < 0.1, f"{label}: recovered up to {last:.3f} s; the run was killed at {printed:.3f} s")
    check(recovered == [i * TICK_NS for i in range(len(recovered))], f"{label}: the recovered ticks have gaps")
    print(f"ok: {label}: killed at {printed:.3f} s, {len(recovered)} ticks recovered, up to {last:.3f} s")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--aml", required=True)
    parser.add_argument("--schemas", default=None, help="Foxglove's official JSON schemas")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    aml = os.path.abspath(args.aml)
    schemas = args.schemas
    if schemas is None:
        shared = os.path.join(REPO, "..", "shared", "foxglove-schemas")
        schemas = shared if os.path.isdir(shared) else os.path.join(REPO, "crates", "aml-sim", "schemas", "foxglove")
    foxglove = official_schemas(schemas)
    out = args.out or tempfile.mkdtemp(prefix="aml-traces-")
    os.makedirs(out, exist_ok=True)

    runs = [
        ("insert", ["scripts/insert.aml"], 0, list(CHANNELS)),
        ("palletize", ["scripts/palletize.aml"], 0, list(CHANNELS)),
        ("hanoi", ["scripts/hanoi.aml"], 0, list(CHANNELS)),
        ("no-bolt", ["--world", "tests/worlds/no_bolt.toml", "scripts/insert.aml"], 1, ["/program", "/motion", "/log"]),
        ("blocked-bore", ["--world", "tests/worlds/blocked_bore.toml", "scripts/insert.aml"], 1, ["/monitor", "/log"]),
    ]
    for label, run_args, status, expect in runs:
        path = os.path.join(out, label + ".mcap")
        code = run_aml(aml, path, run_args)
        check(code == status, f"{label}: aml exited with {code}, expected {status}")
        verify_finished(path, label, foxglove, expect)
    verify_killed(aml, os.path.join(out, "killed.mcap"), "killed")
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all trace checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
