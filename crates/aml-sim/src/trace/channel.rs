//! The channels of a trace and their schemas, declared once: the recorder registers them from
//! here, the reader dispatches on them, and `aml replay`, `aml plot`, Python and the tests
//! take their topic names from here. A new channel is a variant here plus its schema files
//! (a JSON schema and a .proto, compiled by `scripts/protos`).

use std::borrow::Cow;

/// How a trace's messages are encoded (TRACE.md allows either; the README gives the figures
/// that chose the default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// Protobuf, with each schema's FileDescriptorSet embedded: Foxglove's official ones for
    /// the `foxglove.*` channels, `schemas/proto/` for the `aml.*` ones.
    #[default]
    Protobuf,
    /// JSON, with JSON schemas.
    Json,
}

impl Encoding {
    /// Its name, as `--trace-encoding` and a trace's metadata give it.
    pub const fn name(self) -> &'static str {
        match self {
            Encoding::Protobuf => "protobuf",
            Encoding::Json => "json",
        }
    }

    /// The encoding with this name.
    pub fn from_name(name: &str) -> Option<Encoding> {
        [Encoding::Protobuf, Encoding::Json].into_iter().find(|e| e.name() == name)
    }
}

/// How a trace or a live view writes its messages: the encoding, and how often `/tf` carries
/// the moving frames' poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Format {
    pub encoding: Encoding,
    /// `/tf`'s rate in Hz (`--tf-rate`): the poses at every tick whose number since the start
    /// is a multiple of the control rate over this (rounded, at least every tick), and at
    /// every event (a move's start and end, a statement, a trip, a log line) and at the end,
    /// so that the last pose before anything happens is exact. `/joints` and `/sensors` are
    /// every tick whatever this is.
    pub tf_rate_hz: f64,
}

impl Format {
    /// `/tf`'s default rate: ten ticks of the 1 kHz control period, more than a display shows.
    pub const DEFAULT_TF_RATE_HZ: f64 = 100.0;

    /// This format with `/tf` at `hz`, which must be a positive number of Hz.
    pub fn with_tf_rate(self, hz: f64) -> Result<Format, String> {
        if hz.is_finite() && hz > 0.0 {
            Ok(Format { tf_rate_hz: hz, ..self })
        } else {
            Err(format!("the /tf rate is a number of Hz more than 0, found {hz}"))
        }
    }

    /// `/tf` at every how many ticks of `dt_s`.
    pub fn tf_every(self, dt_s: f64) -> u32 {
        let ticks = (1.0 / (self.tf_rate_hz * dt_s)).round();
        if ticks.is_finite() && ticks >= 1.0 { ticks.min(f64::from(u32::MAX)) as u32 } else { 1 }
    }
}

impl Default for Format {
    fn default() -> Format {
        Format { encoding: Encoding::default(), tf_rate_hz: Format::DEFAULT_TF_RATE_HZ }
    }
}

/// A channel of a trace (TRACE.md), in the order a trace registers them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// Every moving frame's pose, at the [`Format`]'s rate when it moved (and at least once a
    /// second).
    Tf,
    /// The frames that never move, once at the start.
    TfStatic,
    /// The URDF, once at the start.
    RobotDescription,
    /// The workcell's objects as Foxglove primitives, once at the start.
    Scene,
    /// Joint positions and velocities, every tick.
    Joints,
    /// Every sensor's reading, every tick.
    Sensors,
    /// Statements, calls and returns of the program.
    Program,
    /// Moves started, ended and refused.
    Motion,
    /// Monitor trips.
    Monitor,
    /// Program output and errors.
    Log,
}

impl Channel {
    /// Every channel, in the order a trace registers them.
    pub const ALL: [Channel; 10] = [
        Channel::Tf,
        Channel::TfStatic,
        Channel::RobotDescription,
        Channel::Scene,
        Channel::Joints,
        Channel::Sensors,
        Channel::Program,
        Channel::Motion,
        Channel::Monitor,
        Channel::Log,
    ];

    /// Its topic.
    pub const fn topic(self) -> &'static str {
        match self {
            Channel::Tf => "/tf",
            Channel::TfStatic => "/tf_static",
            Channel::RobotDescription => "/robot_description",
            Channel::Scene => "/scene",
            Channel::Joints => "/joints",
            Channel::Sensors => "/sensors",
            Channel::Program => "/program",
            Channel::Motion => "/motion",
            Channel::Monitor => "/monitor",
            Channel::Log => "/log",
        }
    }

    /// The schema of its messages.
    pub const fn schema(self) -> Schema {
        match self {
            Channel::Tf | Channel::TfStatic => Schema::FrameTransforms,
            Channel::RobotDescription => Schema::String,
            Channel::Scene => Schema::SceneUpdate,
            Channel::Joints => Schema::JointState,
            Channel::Sensors => Schema::Sensors,
            Channel::Program => Schema::ProgramEvent,
            Channel::Motion => Schema::MotionEvent,
            Channel::Monitor => Schema::MonitorEvent,
            Channel::Log => Schema::Log,
        }
    }

    /// How its messages are encoded in a trace of `encoding`. `/robot_description` is JSON
    /// in either: one message, and the `std_msgs/String` that Foxglove's URDF layer reads
    /// from a topic has no official protobuf schema.
    pub const fn message_encoding(self, encoding: Encoding) -> &'static str {
        match (self, encoding) {
            (Channel::RobotDescription, _) | (_, Encoding::Json) => "json",
            (_, Encoding::Protobuf) => "protobuf",
        }
    }

    /// Whether it has a message at every tick (and at the start): `/joints` and `/sensors`
    /// (`/tf` is at its [`Format`]'s rate).
    pub const fn per_tick(self) -> bool {
        matches!(self, Channel::Joints | Channel::Sensors)
    }

    /// Whether it has exactly one message, at the start.
    pub const fn once(self) -> bool {
        matches!(self, Channel::TfStatic | Channel::RobotDescription | Channel::Scene)
    }

    /// The channel with this topic.
    pub fn from_topic(topic: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|channel| channel.topic() == topic)
    }

    /// Its place in [`Channel::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// A message schema of a trace: Foxglove's well-known ones by their exact names (the official
/// JSON schemas), ours (`aml.*`, from `crates/aml-sim/schemas/`), and `std_msgs/String`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Schema {
    /// `aml.JointState`.
    JointState,
    /// `aml.Sensors`.
    Sensors,
    /// `aml.ProgramEvent`.
    ProgramEvent,
    /// `aml.MotionEvent`.
    MotionEvent,
    /// `aml.MonitorEvent`.
    MonitorEvent,
    /// `foxglove.FrameTransforms`.
    FrameTransforms,
    /// `foxglove.SceneUpdate`.
    SceneUpdate,
    /// `foxglove.Log`.
    Log,
    /// `std_msgs/String`.
    String,
}

impl Schema {
    /// Every schema, in the order a trace registers them.
    pub const ALL: [Schema; 9] = [
        Schema::JointState,
        Schema::Sensors,
        Schema::ProgramEvent,
        Schema::MotionEvent,
        Schema::MonitorEvent,
        Schema::FrameTransforms,
        Schema::SceneUpdate,
        Schema::Log,
        Schema::String,
    ];

    /// Its name, as a trace and Foxglove know it.
    pub const fn name(self) -> &'static str {
        match self {
            Schema::JointState => "aml.JointState",
            Schema::Sensors => "aml.Sensors",
            Schema::ProgramEvent => "aml.ProgramEvent",
            Schema::MotionEvent => "aml.MotionEvent",
            Schema::MonitorEvent => "aml.MonitorEvent",
            Schema::FrameTransforms => "foxglove.FrameTransforms",
            Schema::SceneUpdate => "foxglove.SceneUpdate",
            Schema::Log => "foxglove.Log",
            Schema::String => "std_msgs/String",
        }
    }

    /// The JSON schema itself (embedded in every trace).
    pub const fn text(self) -> &'static str {
        match self {
            Schema::JointState => include_str!("../../schemas/aml.JointState.json"),
            Schema::Sensors => include_str!("../../schemas/aml.Sensors.json"),
            Schema::ProgramEvent => include_str!("../../schemas/aml.ProgramEvent.json"),
            Schema::MotionEvent => include_str!("../../schemas/aml.MotionEvent.json"),
            Schema::MonitorEvent => include_str!("../../schemas/aml.MonitorEvent.json"),
            Schema::FrameTransforms => include_str!("../../schemas/foxglove/FrameTransforms.json"),
            Schema::SceneUpdate => include_str!("../../schemas/foxglove/SceneUpdate.json"),
            Schema::Log => include_str!("../../schemas/foxglove/Log.json"),
            Schema::String => include_str!("../../schemas/std_msgs.String.json"),
        }
    }

    /// How the schema itself is written in a trace of `encoding`.
    pub const fn encoding(self, encoding: Encoding) -> &'static str {
        match (self, encoding) {
            (Schema::String, _) | (_, Encoding::Json) => "jsonschema",
            (_, Encoding::Protobuf) => "protobuf",
        }
    }

    /// The schema as a trace of `encoding` embeds it: the JSON schema's text, or the
    /// FileDescriptorSet of the message and what it imports.
    pub fn data(self, encoding: Encoding) -> Cow<'static, [u8]> {
        fn foxglove<T: foxglove::Encode>() -> Cow<'static, [u8]> {
            T::get_schema().map_or(Cow::Borrowed(&[]), |schema| schema.data)
        }
        match (self, encoding) {
            (Schema::String, _) | (_, Encoding::Json) => Cow::Borrowed(self.text().as_bytes()),
            (Schema::JointState, _) => Cow::Borrowed(include_bytes!("../../schemas/proto/aml.JointState.bin")),
            (Schema::Sensors, _) => Cow::Borrowed(include_bytes!("../../schemas/proto/aml.Sensors.bin")),
            (Schema::ProgramEvent, _) => Cow::Borrowed(include_bytes!("../../schemas/proto/aml.ProgramEvent.bin")),
            (Schema::MotionEvent, _) => Cow::Borrowed(include_bytes!("../../schemas/proto/aml.MotionEvent.bin")),
            (Schema::MonitorEvent, _) => Cow::Borrowed(include_bytes!("../../schemas/proto/aml.MonitorEvent.bin")),
            (Schema::FrameTransforms, _) => foxglove::<foxglove::schemas::FrameTransforms>(),
            (Schema::SceneUpdate, _) => foxglove::<foxglove::schemas::SceneUpdate>(),
            (Schema::Log, _) => foxglove::<foxglove::schemas::Log>(),
        }
    }

    /// Its place in [`Schema::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::{Channel, Encoding, Schema};

    #[test]
    fn the_tables_are_in_declaration_order() {
        for (index, channel) in Channel::ALL.iter().enumerate() {
            assert_eq!(channel.index(), index);
            assert_eq!(Channel::from_topic(channel.topic()), Some(*channel));
        }
        for (index, schema) in Schema::ALL.iter().enumerate() {
            assert_eq!(schema.index(), index);
            assert!(schema.text().contains('{'), "{} is not a JSON schema", schema.name());
            assert!(!schema.data(Encoding::Protobuf).is_empty(), "{} has no protobuf schema", schema.name());
        }
    }

    #[test]
    fn every_schema_is_used_by_a_channel() {
        for schema in Schema::ALL {
            assert!(Channel::ALL.iter().any(|c| c.schema() == schema), "{} is used by no channel", schema.name());
        }
    }
}
