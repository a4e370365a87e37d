//! Protobuf traces: every message but the per-tick ones is made in its JSON shape (the
//! structs of `messages.rs`, the scene's value) and encoded through its schema's descriptor
//! with prost-reflect's dynamic messages, so the two encodings of a trace carry the same
//! fields by construction; the reader decodes the same way back to that shape. The
//! descriptors are the ones a trace embeds ([`Schema::data`]): Foxglove's official ones (from
//! the foxglove crate) and ours (`schemas/proto/`). The per-tick messages are written by hand
//! in `state.rs`, as the JSON ones are; the two a program sends at every statement (a
//! `/program` event, a `/log` line) by hand here ([`program_event`], [`log_line`]), which
//! tests hold byte for byte to what the descriptor makes of their JSON shape.
//!
//! The one place the shapes differ is time: Foxglove's JSON schemas have `{sec, nsec}` where
//! its protobuf ones have `google.protobuf.Timestamp`/`Duration`, which protobuf's JSON
//! mapping writes as RFC 3339 text; [`from_json`] converts them on the way.

use super::messages::{LogJson, Program};
use super::{Channel, Encoding, Schema};
use prost::Message as _;
use prost::encoding::WireType;
use prost_reflect::prost_types::FileDescriptorSet;
use prost_reflect::{DescriptorPool, DeserializeOptions, DynamicMessage, Kind, MessageDescriptor, SerializeOptions};
use serde_json::Value;
use std::sync::OnceLock;

/// The descriptor of each schema's message, made when first asked for (a run without a
/// trace needs none). The files' own options (`java_package`, `go_package` and the like, in
/// google/protobuf's timestamp.proto and duration.proto) are left out: they change nothing
/// of the encoding, and reading them made prost-reflect build its pool of every well-known
/// type first, 3 million instructions, more than the schemas themselves took.
fn descriptor(schema: Schema) -> Result<&'static MessageDescriptor, String> {
    static DESCRIPTORS: [OnceLock<Result<MessageDescriptor, String>>; Schema::ALL.len()] =
        [const { OnceLock::new() }; Schema::ALL.len()];
    let made = DESCRIPTORS[schema.index()].get_or_init(|| {
        let broken = |e: &dyn std::fmt::Display| format!("the protobuf schema {} is broken: {e}", schema.name());
        let mut files = FileDescriptorSet::decode(schema.data(Encoding::Protobuf).as_ref()).map_err(|e| broken(&e))?;
        for file in &mut files.file {
            file.options = None;
        }
        let pool = DescriptorPool::from_file_descriptor_set(files).map_err(|e| broken(&e))?;
        pool.get_message_by_name(schema.name())
            .ok_or_else(|| format!("the protobuf schema {} does not define its message", schema.name()))
    });
    made.as_ref().map_err(Clone::clone)
}

/// Starts building, on a thread of its own, the descriptors a protobuf trace's writer needs
/// first (the messages it encodes from their JSON shape: `/tf_static`, `/scene`, `/motion`,
/// `/monitor`), for a process that will start a trace: 1.6 million instructions that the
/// writer's first messages, and so the run, waited for, done while the process reads its
/// robot, world and program instead. A writer that gets there first builds what it needs
/// itself; one asking for a descriptor being built waits for it (never built twice).
pub fn prepare(encoding: Encoding) {
    if encoding != Encoding::Protobuf {
        return;
    }
    let build = || {
        for schema in [Schema::FrameTransforms, Schema::SceneUpdate, Schema::MotionEvent, Schema::MonitorEvent] {
            // An error is the writer's to report, when it asks.
            let _ = descriptor(schema);
        }
    };
    // Without a thread, the writer builds them when it needs them, as before.
    let _ = std::thread::Builder::new().name("aml-schemas".to_string()).spawn(build);
}

/// A message of `schema`, given in its JSON shape, encoded as protobuf. Unknown fields are
/// an error: a field added to the JSON and not to the .proto is caught by the first test.
pub(super) fn from_json(schema: Schema, mut value: Value) -> Result<Vec<u8>, String> {
    let descriptor = descriptor(schema)?;
    times_to_rfc3339(&mut value, descriptor);
    let options = DeserializeOptions::new().deny_unknown_fields(true);
    let message = DynamicMessage::deserialize_with_options(descriptor.clone(), value, &options)
        .map_err(|e| format!("a {} message does not fit its protobuf schema: {e}", schema.name()))?;
    Ok(prost::Message::encode_to_vec(&message))
}

/// A protobuf message of `schema` in its JSON shape (field names as in the .proto, every
/// field present, enums as numbers). Timestamps stay in protobuf's JSON mapping (RFC 3339).
pub(super) fn to_json(schema: Schema, data: &[u8]) -> Result<Value, String> {
    let descriptor = descriptor(schema)?;
    let message = DynamicMessage::decode(descriptor.clone(), data).map_err(|e| e.to_string())?;
    let options = SerializeOptions::new()
        .use_proto_field_name(true)
        .skip_default_fields(false)
        .use_enum_numbers(true)
        .stringify_64_bit_integers(false);
    message.serialize_with_options(serde_json::value::Serializer, &options).map_err(|e| e.to_string())
}

/// A message of `channel` given as JSON text, as the channel has it in `encoding`: the text
/// itself, or protobuf through its schema.
pub(super) fn from_json_text(encoding: Encoding, channel: Channel, text: Vec<u8>) -> Result<Vec<u8>, String> {
    if channel.message_encoding(encoding) == "json" {
        return Ok(text);
    }
    let value = serde_json::from_slice(&text).map_err(|e| format!("a {} message is not JSON: {e}", channel.topic()))?;
    from_json(channel.schema(), value)
}

/// A `/program` event (`aml.ProgramEvent`), encoded by hand: the same bytes as [`from_json`]
/// makes of its JSON shape (fields in order, proto3's defaults left out, `branch` only when
/// there is one; a test holds the two to it), without the JSON and the dynamic message,
/// which took 7 us an event on the writer thread, two events a statement.
pub(super) fn program_event(event: &Program<'_>) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 + event.file.len() + event.text.len() + event.subr.len());
    put_str(1, event.event, &mut out);
    put_str(2, event.file, &mut out);
    put_u32(3, event.line, &mut out);
    put_u32(4, event.column, &mut out);
    put_str(5, event.text, &mut out);
    put_u32(6, u32::try_from(event.depth).unwrap_or(u32::MAX), &mut out);
    put_str(7, event.subr, &mut out);
    // Optional, and absent outside COBEGIN (0), as `put_u32` leaves it.
    put_u32(11, event.branch, &mut out);
    out
}

/// A `/log` line (`foxglove.Log`) encoded by hand, as [`program_event`]: a program that
/// displays in a loop sends one a statement.
pub(super) fn log_line(log: &LogJson<'_>) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 + log.message.len() + log.file.len());
    // google.protobuf.Timestamp: seconds (int64), nanos (int32); the field is there even
    // when both are 0, as a message given is.
    let mut time = Vec::with_capacity(16);
    for (tag, value) in [(1, log.timestamp.sec), (2, log.timestamp.nsec)] {
        if value != 0 {
            key(tag, WireType::Varint, &mut time);
            varint(value, &mut time);
        }
    }
    key(1, WireType::LengthDelimited, &mut out);
    varint(time.len() as u64, &mut out);
    out.extend_from_slice(&time);
    put_u32(2, u32::from(log.level), &mut out);
    put_str(3, log.message, &mut out);
    put_str(4, log.name, &mut out);
    put_str(5, log.file, &mut out);
    if log.line != 0 {
        key(6, WireType::ThirtyTwoBit, &mut out);
        out.extend_from_slice(&log.line.to_le_bytes());
    }
    out
}

/// One `foxglove.FrameTransform`, as field 1 of a `foxglove.FrameTransforms`, encoded by hand:
/// the bytes prost makes of the foxglove crate's message (a test holds the two to it), at a
/// `/tf` of every moving frame 100 times a second, where prost's nested lengths and varints
/// were a twentieth of the writer thread's work. `time` is the timestamp's seconds and
/// nanoseconds; `p` the translation, `q` the rotation (x, y, z, w).
pub(super) fn frame_transform(
    time: (u32, u32),
    parent: &str,
    child: &str,
    p: [f64; 3],
    q: [f64; 4],
    out: &mut Vec<u8>,
) {
    // Each part's length: the timestamp's two varints, the vector's and quaternion's doubles
    // (a key and 8 bytes each; proto3 leaves out a 0, and -0 with it, as prost does).
    let field_len = |v: u32| if v == 0 { 0 } else { 1 + varint_len(u64::from(v)) };
    let time_len = field_len(time.0) + field_len(time.1);
    let doubles = |values: &[f64]| 9 * values.iter().filter(|v| **v != 0.0).count();
    let (p_len, q_len) = (doubles(&p), doubles(&q));
    let text = |s: &str| if s.is_empty() { 0 } else { 1 + varint_len(s.len() as u64) + s.len() };
    let len = 2 + time_len + text(parent) + text(child) + 2 + p_len + 2 + q_len;
    key(1, WireType::LengthDelimited, out);
    varint(len as u64, out);
    key(1, WireType::LengthDelimited, out);
    varint(time_len as u64, out);
    put_u32(1, time.0, out);
    put_u32(2, time.1, out);
    put_str(2, parent, out);
    put_str(3, child, out);
    for (tag, values, len) in [(4, &p[..], p_len), (5, &q[..], q_len)] {
        key(tag, WireType::LengthDelimited, out);
        varint(len as u64, out);
        for (field, value) in (1..).zip(values) {
            if *value != 0.0 {
                key(field, WireType::SixtyFourBit, out);
                out.extend_from_slice(&value.to_le_bytes());
            }
        }
    }
}

/// How many bytes `value` takes as a varint.
fn varint_len(value: u64) -> usize {
    1 + (63 - (value | 1).leading_zeros() as usize) / 7
}

/// A proto3 string field (nothing when empty, its default).
fn put_str(tag: u32, value: &str, out: &mut Vec<u8>) {
    if !value.is_empty() {
        key(tag, WireType::LengthDelimited, out);
        varint(value.len() as u64, out);
        out.extend_from_slice(value.as_bytes());
    }
}

/// A proto3 `uint32` field (nothing when 0, its default).
fn put_u32(tag: u32, value: u32, out: &mut Vec<u8>) {
    if value != 0 {
        key(tag, WireType::Varint, out);
        varint(u64::from(value), out);
    }
}

/// A field's key (prost's `encode_key`, without the buffer trait's checks a byte).
fn key(tag: u32, wire: WireType, out: &mut Vec<u8>) {
    varint(u64::from(tag) << 3 | wire as u64, out);
}

/// A varint (prost's `encode_varint`, as [`key`]).
fn varint(mut value: u64, out: &mut Vec<u8>) {
    while value >= 0x80 {
        out.push((value as u8) | 0x80);
        value >>= 7;
    }
    out.push(value as u8);
}

/// Rewrites, in place, every `{sec, nsec}` in `value` where `descriptor` has a
/// `google.protobuf.Timestamp` or `Duration` as protobuf's JSON mapping writes them.
fn times_to_rfc3339(value: &mut Value, descriptor: &MessageDescriptor) {
    let Value::Object(fields) = value else { return };
    for field in descriptor.fields() {
        let Kind::Message(inner) = field.kind() else { continue };
        let Some(value) = fields.get_mut(field.name()) else { continue };
        let convert = |value: &mut Value| match inner.full_name() {
            "google.protobuf.Timestamp" => {
                if let Some((sec, nsec)) = sec_nsec(value) {
                    *value = Value::String(rfc3339(sec, nsec));
                }
            }
            "google.protobuf.Duration" => {
                if let Some((sec, nsec)) = sec_nsec(value) {
                    *value = Value::String(format!("{sec}.{nsec:09}s"));
                }
            }
            _ => times_to_rfc3339(value, &inner),
        };
        match value {
            Value::Array(items) if field.is_list() => items.iter_mut().for_each(convert),
            value => convert(value),
        }
    }
}

fn sec_nsec(value: &Value) -> Option<(u64, u32)> {
    let sec = value.get("sec")?.as_u64()?;
    let nsec = u32::try_from(value.get("nsec")?.as_u64()?).ok().filter(|n| *n < 1_000_000_000)?;
    Some((sec, nsec))
}

/// `sec` seconds and `nsec` nanoseconds after the Unix epoch, in RFC 3339 (UTC).
fn rfc3339(sec: u64, nsec: u32) -> String {
    let crate::calendar::Civil { year, month, day, hour, minute, second } = crate::calendar::civil(sec);
    format!("{year:04}-{month:02}-{day:02}T{hour:02}:{minute:02}:{second:02}.{nsec:09}Z")
}

#[cfg(test)]
mod tests {
    use super::super::messages::{LogJson, time};
    use super::{Program, Schema, from_json, log_line, program_event, rfc3339, to_json};
    use prost::Message as _;
    use serde_json::json;

    #[test]
    fn times_in_rfc3339() {
        assert_eq!(rfc3339(0, 0), "1970-01-01T00:00:00.000000000Z");
        assert_eq!(rfc3339(1_548_054_420, 76_657_283), "2019-01-21T07:07:00.076657283Z");
        assert_eq!(rfc3339(951_782_400, 1), "2000-02-29T00:00:00.000000001Z");
    }

    #[test]
    fn a_log_line_goes_through_foxglove_s_schema() {
        let line = json!({"timestamp": {"sec": 3, "nsec": 500}, "level": 3, "message": "slip", "name": "aml",
            "file": "p.aml", "line": 7});
        let data = from_json(Schema::Log, line).unwrap_or_else(|e| panic!("{e}"));
        let decoded: foxglove::schemas::Log = prost::Message::decode(data.as_slice()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((decoded.level, decoded.message.as_str(), decoded.line), (3, "slip", 7));
        assert_eq!(decoded.timestamp, Some(foxglove::schemas::Timestamp::new(3, 500)));
    }

    /// The hand-made `/program` events are the bytes the schema's descriptor makes of their
    /// JSON shape: every field set and unset (empty, 0), a branch and none, text past one
    /// byte of length (a two-byte varint), characters past ASCII.
    #[test]
    fn a_program_event_by_hand_is_the_descriptor_s() {
        let long = "X = X + 1; ".repeat(30);
        let events = [
            Program {
                event: "statement_start",
                file: "p.aml",
                line: 3,
                column: 5,
                text: "X = 1;",
                depth: 0,
                subr: "<top level>",
                branch: 0,
            },
            Program { event: "call", file: "", line: 0, column: 0, text: "", depth: 2, subr: "F", branch: 2 },
            Program {
                event: "statement_end",
                file: "é/ü.aml",
                line: 300,
                column: 129,
                text: &long,
                depth: 70_000,
                subr: "",
                branch: 1,
            },
        ];
        for event in &events {
            let json = serde_json::to_value(event).unwrap_or_else(|e| panic!("{e}"));
            let through = from_json(Schema::ProgramEvent, json.clone()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(program_event(event), through, "{json}");
        }
    }

    /// The hand-made `/log` lines are the descriptor's bytes too: at time 0 and later, with
    /// and without a file and line, a message of one and of several hundred bytes.
    #[test]
    fn a_log_line_by_hand_is_the_descriptor_s() {
        let long = "a rather long line of output ".repeat(20);
        let lines = [
            LogJson { timestamp: time(0), level: 2, message: "1", name: "aml", file: "p.aml", line: 1 },
            LogJson { timestamp: time(1_500_000_000), level: 4, message: &long, name: "aml", file: "", line: 0 },
            LogJson { timestamp: time(7), level: 3, message: "", name: "aml", file: "ü.aml", line: 70_000 },
        ];
        for line in &lines {
            let json = serde_json::to_value(line).unwrap_or_else(|e| panic!("{e}"));
            let through = from_json(Schema::Log, json.clone()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(log_line(line), through, "{json}");
        }
    }

    /// The hand-made `FrameTransform`s are prost's bytes of the foxglove crate's message:
    /// zeros (and -0) left out, NaN and infinities kept, timestamps at 0, at the varints'
    /// byte boundaries and at the largest, names empty, short and past 127 bytes.
    #[test]
    fn a_frame_transform_by_hand_is_prost_s() {
        use foxglove::schemas::{FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3};
        let long = "link/".repeat(40);
        type Case<'a> = ((u32, u32), &'a str, &'a str, [f64; 3], [f64; 4]);
        let cases: [Case<'_>; 6] = [
            ((0, 0), "world", "gripper", [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]),
            ((1, 1_000_000), "world", "JX", [1.5, -0.0, 2e-300], [0.1, -0.2, 0.3, 0.9]),
            ((127, 128), "", &long, [f64::NAN, f64::INFINITY, -1.0], [0.0, 0.0, 0.0, 0.0]),
            ((16_383, 16_384), "w", "", [1.0, 2.0, 3.0], [-0.0, 1.0, -0.0, 0.0]),
            ((u32::MAX, 999_999_999), "world", "box", [0.25, 0.0, -7.0], [0.5, 0.5, 0.5, 0.5]),
            ((2_097_152, 268_435_456), &long, "é", [0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0]),
        ];
        let mut by_hand = Vec::new();
        let mut transforms = Vec::new();
        for (time, parent, child, p, q) in cases {
            let mut one = Vec::new();
            super::frame_transform(time, parent, child, p, q, &mut one);
            let transform = FrameTransform {
                timestamp: Some(Timestamp::new(time.0, time.1)),
                parent_frame_id: parent.to_string(),
                child_frame_id: child.to_string(),
                translation: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
                rotation: Some(Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] }),
            };
            let prost = FrameTransforms { transforms: vec![transform.clone()] }.encode_to_vec();
            assert_eq!(one, prost, "{time:?} {parent} {child} {p:?} {q:?}");
            by_hand.extend_from_slice(&one);
            transforms.push(transform);
        }
        assert_eq!(by_hand, FrameTransforms { transforms }.encode_to_vec());
    }

    #[test]
    fn an_aml_message_round_trips_and_unknown_fields_are_refused() {
        let trip = json!({"move": 4, "monitor": 1, "sensor": "FX", "value": 2.5, "test": "outside", "low": -1.0,
            "high": 1.0, "time_s": 0.25, "positions": [1.0, 2.0]});
        let data = from_json(Schema::MonitorEvent, trip.clone()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(to_json(Schema::MonitorEvent, &data), Ok(trip));
        let error = from_json(Schema::MonitorEvent, json!({"move": 1, "extra": 2})).err().unwrap_or_default();
        assert!(error.contains("aml.MonitorEvent") && error.contains("extra"), "{error}");
    }
}
