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
