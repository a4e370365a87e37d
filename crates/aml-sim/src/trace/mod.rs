//! Traces: every run recorded to one MCAP file (`TRACE.md`), and read back for replay.
//!
//! [`Recorder`] writes as the run goes: the channels of TRACE.md, JSON-encoded with JSON
//! schemas (Foxglove's well-known ones by their exact names, our `aml.*` ones from
//! `crates/aml-sim/schemas/`), in zstd-compressed chunks flushed every [`FLUSH_EVERY_NS`] of
//! simulated time so that a killed process loses less than 900 ms of it, and the summary
//! section when it finishes. `/tf` carries, each tick, the frames that moved since the tick
//! before (and every frame at least once a second), its poses rounded to 0.1 µm. Message times are simulated nanoseconds from the start of the run, so
//! two runs of the same program, world and seed give identical messages.
//!
//! [`TraceFile`] reads a trace back (also one cut short) for `aml replay` and `aml plot`.

mod hooks;
mod read;
pub(crate) mod record;

pub use hooks::{ProgramTracer, TracedOutput, record};
pub use read::{JointSample, LogLine, MonitorTrip, Motion, ProgramStep, SensorSample, TraceError, TraceFile};
pub use record::{RecordError, Recorder, TraceInfo, TraceSummary};

/// The version of our trace layout (channels, schemas, metadata). A reader refuses a trace
/// with a newer one.
pub const FORMAT_VERSION: u32 = 1;

/// How often the recorder finishes a chunk and flushes the file (simulated ns): a process
/// killed outright loses at most this much of the run (and the writer's queue). Every chunk
/// costs the mcap writer an index entry kept until the summary (about 250 bytes), so this
/// sets how a long run's memory grows: 7,200 chunks, under 2 MB, per simulated hour (at
/// 40 ms it was 20 MB an hour).
pub const FLUSH_EVERY_NS: u64 = 500_000_000;

/// The `aml.*` schemas, by name.
pub const AML_SCHEMAS: [(&str, &str); 5] = [
    ("aml.JointState", include_str!("../../schemas/aml.JointState.json")),
    ("aml.Sensors", include_str!("../../schemas/aml.Sensors.json")),
    ("aml.ProgramEvent", include_str!("../../schemas/aml.ProgramEvent.json")),
    ("aml.MotionEvent", include_str!("../../schemas/aml.MotionEvent.json")),
    ("aml.MonitorEvent", include_str!("../../schemas/aml.MonitorEvent.json")),
];

/// The schema of `/robot_description`.
pub const STRING_SCHEMA: (&str, &str) = ("std_msgs/String", include_str!("../../schemas/std_msgs.String.json"));

/// Foxglove's well-known schemas we write, by their exact names (the official JSON schemas,
/// embedded in every trace).
pub const FOXGLOVE_SCHEMAS: [(&str, &str); 3] = [
    ("foxglove.FrameTransforms", include_str!("../../schemas/foxglove/FrameTransforms.json")),
    ("foxglove.SceneUpdate", include_str!("../../schemas/foxglove/SceneUpdate.json")),
    ("foxglove.Log", include_str!("../../schemas/foxglove/Log.json")),
];

/// The channels of a trace: topic and schema name.
pub const CHANNELS: [(&str, &str); 10] = [
    ("/tf", "foxglove.FrameTransforms"),
    ("/tf_static", "foxglove.FrameTransforms"),
    ("/robot_description", "std_msgs/String"),
    ("/scene", "foxglove.SceneUpdate"),
    ("/joints", "aml.JointState"),
    ("/sensors", "aml.Sensors"),
    ("/program", "aml.ProgramEvent"),
    ("/motion", "aml.MotionEvent"),
    ("/monitor", "aml.MonitorEvent"),
    ("/log", "foxglove.Log"),
];
