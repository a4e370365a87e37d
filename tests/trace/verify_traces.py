#!/usr/bin/env python3
"""Independent verification of aml's traces with the Python `mcap` package, `jsonschema`,
`mcap-protobuf-support` and protoc (from `grpcio-tools`).

Runs the real `aml` binary to record traces of the classic tasks in protobuf (the default)
and some in JSON too (and one run killed with SIGKILL), then reads them with a standard MCAP
reader and checks, without any of aml's own code: the channels, their schema names and
encodings; message counts per channel against the run's tick count; time order; every
Foxglove message against Foxglove's official JSON schemas; every aml.* message against its
JSON schema (embedded in a JSON trace; the repository's for a protobuf one); the attachments
and metadata; and that a killed run's trace gives back everything up to 100 ms before the
kill. A protobuf trace's messages are decoded by mcap-protobuf-support with the descriptors
embedded in the file and put in their JSON shape (below) before they are validated; its
aml.* descriptors must be what protoc makes of the repository's .proto files (and so must the
committed .bin files), with the same fields as the JSON schemas, and its Foxglove ones must
have the fields of Foxglove's official JSON schemas. The insertion recorded both ways must
give the same messages.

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

import base64
import glob

import jsonschema
from google.protobuf import descriptor_pb2
from google.protobuf.message import Message
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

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
PROTO_DIR = os.path.join(REPO, "crates", "aml-sim", "schemas", "proto")
JSON_DIR = os.path.join(REPO, "crates", "aml-sim", "schemas")
PER_TICK = ["/joints", "/sensors"]
# Sampled when validated (every 20th message): the per-tick channels and /tf.
SAMPLED = PER_TICK + ["/tf"]
EVENTS = ["/program", "/motion", "/monitor", "/log"]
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


class JsonDecoderFactory(McapDecoderFactory):
    """Decodes the messages of `json` channels."""

    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


def shape(message):
    """A decoded protobuf message in the JSON shape Foxglove's JSON schemas (and aml's) give:
    fields by their .proto names, every field without presence, those with presence when set;
    `google.protobuf.Timestamp`/`Duration` as `{sec, nsec}`; enums as numbers; bytes base64."""
    if message.DESCRIPTOR.full_name in ("google.protobuf.Timestamp", "google.protobuf.Duration"):
        return {"sec": message.seconds, "nsec": message.nanos}

    def one(field, value):
        if field.message_type is not None:
            return shape(value)
        if field.type == field.TYPE_BYTES:
            return base64.b64encode(value).decode()
        return value

    out = {}
    for field in message.DESCRIPTOR.fields:
        value = getattr(message, field.name)
        if field.message_type is not None and field.message_type.GetOptions().map_entry:
            value_field = field.message_type.fields_by_name["value"]
            out[field.name] = {key: one(value_field, v) for key, v in value.items()}
        elif field.is_repeated:
            out[field.name] = [one(field, v) for v in value]
        elif field.has_presence and not message.HasField(field.name):
            continue
        else:
            out[field.name] = one(field, value)
    return out


def compiled_protos(out):
    """Each aml.* .proto compiled by protoc: {message name: FileDescriptorSet}."""
    from grpc_tools import protoc

    sets = {}
    for proto in sorted(glob.glob(os.path.join(PROTO_DIR, "aml.*.proto"))):
        name = os.path.basename(proto)[: -len(".proto")]
        target = os.path.join(out, name + ".bin")
        code = protoc.main(["protoc", f"--proto_path={PROTO_DIR}", "--include_imports",
                            f"--descriptor_set_out={target}", proto])
        if not check(code == 0, f"protoc cannot compile {proto}"):
            continue
        with open(target, "rb") as f:
            sets[name] = descriptor_pb2.FileDescriptorSet.FromString(f.read())
        with open(os.path.join(PROTO_DIR, name + ".bin"), "rb") as f:
            committed = descriptor_pb2.FileDescriptorSet.FromString(f.read())
        check(committed == sets[name], f"{name}.bin is not what protoc makes of {name}.proto: run scripts/protos")
    return sets


def message_fields(descriptor_set, name):
    """The field names of the message `name` (package.Message) in a FileDescriptorSet."""
    package, _, message = name.rpartition(".")
    for file in descriptor_set.file:
        if file.package == package:
            for m in file.message_type:
                if m.name == message:
                    return {f.name for f in m.field}
    return None


def aml_json_schemas():
    schemas = {}
    for path in glob.glob(os.path.join(JSON_DIR, "aml.*.json")):
        with open(path) as f:
            schemas[os.path.basename(path)[: -len(".json")]] = json.load(f)
    return schemas


def run_aml(aml, trace, args):
    command = [aml, "run", "--trace", trace] + args
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, env=dict(os.environ, NO_COLOR="1"))
    return done.returncode


def verify_finished(path, label, foxglove, expect_topics, encoding, protos):
    """A trace whose run ended by itself (successfully or not), in `encoding`. Returns its
    messages in their JSON shape, by topic."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        if not check(summary is not None, f"{label}: no summary section"):
            return
        channels = {c.id: c for c in summary.channels.values()}
        topics = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
                  for c in channels.values()}
        check(set(topics) == set(CHANNELS), f"{label}: channels {sorted(topics)}")
        for topic, (schema, schema_encoding, message_encoding) in topics.items():
            # The URDF is JSON in either (std_msgs/String has no official protobuf schema).
            expected = "json" if topic == "/robot_description" else encoding
            check(schema == CHANNELS.get(topic), f"{label}: {topic} has schema {schema}")
            check(schema_encoding == {"json": "jsonschema", "protobuf": "protobuf"}[expected],
                  f"{label}: {topic} schema encoding {schema_encoding}")
            check(message_encoding == expected, f"{label}: {topic} message encoding {message_encoding}")
        validators = {name: jsonschema.Draft202012Validator(s) for name, s in foxglove.items()}
        if encoding == "json":
            embedded = {s.name: json.loads(s.data) for s in summary.schemas.values()}
            for name, schema in foxglove.items():
                check(embedded.get(name) == schema, f"{label}: the embedded {name} is not Foxglove's official schema")
            for name, schema in embedded.items():
                if name.startswith("aml.") or name == "std_msgs/String":
                    validators[name] = jsonschema.Draft202012Validator(schema)
        else:
            for s in summary.schemas.values():
                if s.encoding != "protobuf":
                    validators[s.name] = jsonschema.Draft202012Validator(json.loads(s.data))
                    continue
                embedded = descriptor_pb2.FileDescriptorSet.FromString(s.data)
                fields = message_fields(embedded, s.name)
                if s.name.startswith("aml."):
                    check(embedded == protos.get(s.name), f"{label}: the embedded {s.name} is not protoc's of its .proto")
                    schema = aml_json_schemas()[s.name]
                    validators[s.name] = jsonschema.Draft202012Validator(schema)
                else:
                    schema = foxglove[s.name]
                check(fields == set(schema["properties"]),
                      f"{label}: {s.name}'s protobuf fields {sorted(fields or [])} are not its JSON schema's")

        counts = {}
        times = {}
        last = -1
        in_order = True
        invalid = {}
        shaped = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            times.setdefault(topic, []).append(message.log_time)
            if message.log_time < last:
                in_order = False
            last = message.log_time
            check(message.publish_time == message.log_time, f"{label}: publish time differs from log time")
            # Every message of the event channels; every 20th of the per-tick ones (and the
            # first ones, whole seconds, and the last), which keeps the suite quick.
            if topic in SAMPLED and counts[topic] % 20 != 1 and message.log_time % 1_000_000_000:
                continue
            data = shape(decoded) if isinstance(decoded, Message) else decoded
            shaped.setdefault(topic, []).append((message.log_time, data))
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
        # /tf: at the ticks of its schedule (every tf_every_ticks from the start), and before
        # an event's message (the poses of the tick it happened after) and at the end.
        aml_metadata = {m.name: m.metadata for m in reader.iter_metadata()}.get("aml", {})
        every = int(aml_metadata.get("tf_every_ticks", "1"))
        event_ticks = {t // TICK_NS * TICK_NS for topic in EVENTS for t in times.get(topic, [])}
        off_schedule = [t for t in times.get("/tf", []) if (t // TICK_NS) % every and t not in event_ticks and t != end]
        check(not off_schedule, f"{label}: /tf at {off_schedule[:5]} (ns), off its schedule of every {every} ticks")
        check(all(t % TICK_NS == 0 for t in times.get("/tf", [])), f"{label}: /tf between ticks")
        check(len(times.get("/tf", [])) == len(set(times.get("/tf", []))), f"{label}: two /tf at one time")
        # Where a move ended (after moving), /tf has the poses it ended at.
        tf_times = set(times.get("/tf", []))
        ends = [t for t, m in shaped.get("/motion", []) if m.get("event") == "end" and (m.get("duration_s") or 0) > 0]
        missing = [t for t in ends if t not in tf_times]
        check(not missing, f"{label}: no /tf where moves ended, at {missing[:5]} (ns)")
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
        print(f"ok: {label} ({encoding}): {sum(counts.values())} messages, {ticks} ticks, "
              f"{os.path.getsize(path)} bytes")
        return shaped


def without_empty(value):
    """A message's JSON shape without empty lists (protobuf cannot tell one from none)."""
    if isinstance(value, dict):
        return {k: without_empty(v) for k, v in value.items() if v != []}
    if isinstance(value, list):
        return [without_empty(v) for v in value]
    return value


def close(a, b):
    """Equal, numbers within 1e-7 (`/tf` poses are rounded: to decimals in JSON, to a binary
    grid in protobuf)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return abs(a - b) <= 1e-7
    return a == b


def compare_encodings(label, proto, json_messages):
    """The same run's messages in protobuf and in JSON, each in its JSON shape."""
    check(proto.keys() == json_messages.keys(), f"{label}: the two encodings have different channels")
    for topic in proto:
        a = [(t, without_empty(m)) for t, m in proto[topic]]
        b = [(t, without_empty(m)) for t, m in json_messages.get(topic, [])]
        exact = topic not in ("/tf", "/tf_static", "/scene")
        same = a == b if exact else close(a, b)
        if not check(same, f"{label}: {topic} differs between protobuf and JSON"):
            first = next(((x, y) for x, y in zip(a, b) if x != y), None)
            print("     first difference:", str(first)[:600])
    print(f"ok: {label}: protobuf and JSON hold the same messages "
          f"({sum(len(v) for v in proto.values())} compared)")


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


def verify_free_moves(path, label, planned):
    """FREEMOVE's moves (a /motion start with `via`, the path's corners) touched nothing: at
    every tick of each, the hand's and the fingers' force sensors read within 1.5 ozf of what
    they read as it started (a part held weighs on the wrist, and its grip on the fingers, all
    along; a touch would add to them). `planned` such moves are expected."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        running, first, worst, moves, ticks = {}, None, 0.0, 0, 0
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=["/motion", "/sensors"],
                                                                          log_time_order=True):
            data = shape(decoded) if isinstance(decoded, Message) else decoded
            if channel.topic == "/motion":
                if data.get("event") == "start" and data.get("via"):
                    joints = len(data["joints"])
                    check(len(data["via"]) % joints == 0, f"{label}: move {data['move']}'s via is not whole corners")
                    running[data["move"]] = None
                    moves += 1
                elif data.get("event") == "end" and data.get("move") in running:
                    check(data.get("reason") == "done", f"{label}: free move {data['move']} ended {data.get('reason')}")
                    del running[data["move"]]
            elif running:
                values = data["values"]
                forces = {k: values[k] for k in ("FX", "FY", "FZ", "SLP", "SRP")}
                for number, start in running.items():
                    if start is None:
                        running[number] = forces
                        continue
                    ticks += 1
                    for k, v in forces.items():
                        if abs(v - start[k]) > worst:
                            worst, first = abs(v - start[k]), (number, k, message.log_time / 1e9)
    check(moves == planned, f"{label}: {moves} free moves (with via), expected {planned}")
    check(worst <= 1.5, f"{label}: a free move touched something: {worst:.2f} ozf change at {first}")
    print(f"ok: {label}: {moves} free moves, {ticks} ticks, forces within {worst:.3f} ozf of their start")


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

    protos = compiled_protos(out)
    # (label, arguments, exit status, channels that must have messages, encodings)
    runs = [
        ("insert", ["scripts/insert.aml"], 0, list(CHANNELS), ["protobuf", "json"]),
        ("palletize", ["scripts/palletize.aml"], 0, list(CHANNELS), ["protobuf"]),
        ("hanoi", ["scripts/hanoi.aml"], 0, list(CHANNELS), ["protobuf"]),
        # COBEGIN's branches: /program's branch field, and moves that overlap on /motion.
        ("cobegin", ["scripts/cobegin.aml"], 0, ["/program", "/motion", "/log"], ["protobuf", "json"]),
        # Two arms (robots/dual): fourteen joints, both arms' sensors, the hand-over's branches.
        ("handover", ["--robot", "robots/dual/dual.toml", "--world", "robots/dual/workcell.toml", "scripts/handover.aml"], 0,
         list(CHANNELS), ["protobuf"]),
        ("no-bolt", ["--world", "tests/worlds/no_bolt.toml", "scripts/insert.aml"], 1, ["/program", "/motion", "/log"],
         ["protobuf"]),
        ("blocked-bore", ["--world", "tests/worlds/blocked_bore.toml", "scripts/insert.aml"], 1, ["/monitor", "/log"],
         ["protobuf", "json"]),
        # AL: Table 9.7 as printed (it prints nothing: no /log).
        ("table-9-7", ["--world", "robots/al_insertion.toml", "scripts/table_9_7.al"], 0,
         [c for c in CHANNELS if c != "/log"], ["protobuf"]),
        # FREEMOVE over a wall, empty and carrying the bolt: /motion's via (its corners).
        ("freemove", ["--world", "tests/worlds/wall.toml", "scripts/freemove.aml"], 0,
         [c for c in CHANNELS if c != "/monitor"], ["protobuf", "json"]),
    ]
    for label, run_args, status, expect, encodings in runs:
        shaped = {}
        for encoding in encodings:
            path = os.path.join(out, f"{label}.{encoding}.mcap")
            code = run_aml(aml, path, ["--trace-encoding", encoding] + run_args)
            check(code == status, f"{label}: aml exited with {code}, expected {status}")
            shaped[encoding] = verify_finished(path, label, foxglove, expect, encoding, protos)
        if len(shaped) == 2 and all(shaped.values()):
            compare_encodings(label, shaped["protobuf"], shaped["json"])
        if label == "freemove":
            for encoding in encodings:
                verify_free_moves(os.path.join(out, f"{label}.{encoding}.mcap"), f"{label} ({encoding})", 2)
    verify_killed(aml, os.path.join(out, "killed.mcap"), "killed")
    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all trace checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
