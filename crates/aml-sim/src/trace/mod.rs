//! Traces: every run recorded to one MCAP file (`TRACE.md`), and read back for replay.
//!
//! - [`channel`]: the channels and schemas, declared once;
//! - [`record`]: the [`Recorder`], a [`SimObserver`](crate::observe::SimObserver) that queues
//!   each tick's numbers and the run's events for the writer thread;
//! - `writer.rs`: that thread, writing zstd-compressed chunks with the mcap crate, flushed
//!   every [`FLUSH_EVERY_NS`] of simulated time, and the summary when it finishes;
//! - `json.rs`: the per-tick messages written by hand; `messages.rs`: the others' shapes;
//! - [`live`]: the live view, a recorder whose writer serves the channels over Foxglove's
//!   WebSocket protocol instead of writing a file;
//! - [`read`]: [`TraceFile`], which reads a trace back (also one cut short) for `aml replay`,
//!   `aml plot` and Python.
//!
//! Messages are protobuf (the default) or JSON ([`Encoding`]), with the schemas of that
//! encoding embedded: Foxglove's well-known ones by their exact names, our `aml.*` ones from
//! `crates/aml-sim/schemas/` (a JSON schema and a .proto each, with the same fields); the
//! per-tick messages are written by hand (`state.rs`, `json.rs`), every other message is made
//! in its JSON shape (`messages.rs`) and encoded through its schema (`proto.rs`). Message times are simulated nanoseconds from
//! the start of the run, so two runs of the same program, world and seed give identical
//! messages.
//!
//! Architecture invariant: `trace` depends on `sim` and `observe`; nothing in them depends on
//! `trace`.

pub mod channel;
mod json;
pub mod live;
mod mcap_file;
mod messages;
mod proto;
pub mod read;
pub mod record;
mod state;
mod writer;

pub use channel::{Channel, Encoding, Format, Schema};
pub use proto::prepare;
pub use read::{
    JointSample, LogLine, MonitorTrip, Motion, ProgramStep, RawMessage, SensorSample, TraceError, TraceFile,
};
pub use record::{RecordError, Recorder, TraceInfo, TraceSummary, finish, start};

/// The version of our trace layout (channels, schemas, metadata). A reader refuses a trace
/// with a newer one.
/// Version 2: messages in protobuf (the default) or JSON, a move's `profile` always a list.
pub const FORMAT_VERSION: u32 = 2;

/// How often the recorder finishes a chunk and flushes the file (simulated ns). A chunk
/// finished hands everything before it to the system: a process killed outright keeps it.
/// Every chunk costs an index entry until the summary; `mcap_file.rs` keeps them on disk, so
/// memory does not grow with the run's length. A trace of 50 ms chunks is 12 % larger than
/// one of 500 ms chunks (the classic tasks: zstd starts afresh at every chunk).
pub const FLUSH_EVERY_NS: u64 = 50_000_000;

/// What a process killed outright may lose of a traced run, in simulated time (ns): the run
/// waits for the writer when it gets this far ahead of what the file holds. It must be more
/// than [`FLUSH_EVERY_NS`], so that the writer can be a flush behind without the run
/// waiting; twice that lets the writer overlap the next 50 ms with the last.
pub const MAX_LOSS_NS: u64 = 100_000_000;
