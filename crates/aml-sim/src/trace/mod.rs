//! Traces: every run recorded to one MCAP file (`TRACE.md`), and read back for replay.
//!
//! - [`channel`]: the channels and schemas, declared once;
//! - [`record`]: the [`Recorder`], a [`SimObserver`](crate::observe::SimObserver) that queues
//!   each tick's numbers and the run's events for the writer thread;
//! - `writer.rs`: that thread, writing zstd-compressed chunks with the mcap crate, flushed
//!   every [`FLUSH_EVERY_NS`] of simulated time, and the summary when it finishes;
//! - `json.rs`: the per-tick messages written by hand; `messages.rs`: the others' shapes;
//! - [`read`]: [`TraceFile`], which reads a trace back (also one cut short) for `aml replay`,
//!   `aml plot` and Python.
//!
//! Messages are JSON with JSON schemas (Foxglove's well-known ones by their exact names, our
//! `aml.*` ones from `crates/aml-sim/schemas/`). Message times are simulated nanoseconds from
//! the start of the run, so two runs of the same program, world and seed give identical
//! messages.
//!
//! Architecture invariant: `trace` depends on `sim` and `observe`; nothing in them depends on
//! `trace`.

pub mod channel;
mod json;
mod messages;
pub mod read;
pub mod record;
mod writer;

pub use channel::{Channel, Schema};
pub use read::{JointSample, LogLine, MonitorTrip, Motion, ProgramStep, SensorSample, TraceError, TraceFile};
pub use record::{RecordError, Recorder, TraceInfo, TraceSummary, finish, start};

/// The version of our trace layout (channels, schemas, metadata). A reader refuses a trace
/// with a newer one.
pub const FORMAT_VERSION: u32 = 1;

/// How often the recorder finishes a chunk and flushes the file (simulated ns): a process
/// killed outright loses at most this much of the run (and the writer's queue). Every chunk
/// costs the mcap writer an index entry kept until the summary (about 250 bytes), so this
/// sets how a long run's memory grows: 7,200 chunks, under 2 MB, per simulated hour (at
/// 40 ms it was 20 MB an hour).
pub const FLUSH_EVERY_NS: u64 = 500_000_000;
