//! The per-tick messages (`/joints`, `/sensors`, `/tf`), formatted on the writer thread from
//! the states the recorder queues: as JSON (`json.rs`) or as protobuf, here. Both write the
//! same fields; the protobuf `/joints` and `/sensors` are copies of a whole message made once
//! (the names, each sensor's map key, the keys and lengths) with the tick's numbers written in
//! place, and `/tf`'s transforms are encoded by hand (`proto::frame_transform`, held by a test
//! to prost's bytes of the foxglove crate's message). A state carries the moving frames' poses
//! only when `/tf` is due at it ([`TfSchedule`], kept by the recorder), and the last state's
//! come after it when the writer is to settle.

use super::json::{Layout, StateJson};
use super::{Channel, Encoding};
use prost::encoding::{self, WireType};

/// Every frame is in `/tf` at least this often (ns), moved or not, so that a viewer that
/// seeks into the middle of a trace finds every frame within a second before.
const TF_KEYFRAME_NS: u64 = 1_000_000_000;

/// What the per-tick messages name: the joints (with their units), the sensors and the
/// moving frames, and the control period (for velocities).
#[derive(Clone, Debug)]
pub(super) struct Names {
    pub(super) joint_names: Vec<String>,
    pub(super) units: Vec<String>,
    pub(super) sensor_names: Vec<String>,
    pub(super) frames: Vec<String>,
    pub(super) dt_s: f64,
}

impl Names {
    /// Values per state: joint positions, sensor readings, then each moving frame's pose
    /// (x, y, z, qx, qy, qz, qw).
    pub(super) fn stride(&self) -> usize {
        self.joint_names.len() + self.sensor_names.len() + 7 * self.frames.len()
    }
}

/// Which states `/tf` is written at: every `every`-th since the last that started afresh, and
/// that one. The recorder keeps it, and sends the poses with those states only (the others'
/// poses, every moving frame's at every tick, were most of what recording cost the run's
/// thread).
pub(super) struct TfSchedule {
    every: u32,
    /// States since the last `/tf` on the schedule.
    since: u32,
}

impl TfSchedule {
    pub(super) fn new(every: u32) -> TfSchedule {
        TfSchedule { every: every.max(1), since: 0 }
    }

    /// Whether `/tf` is due at the next state (`fresh` when it starts afresh).
    pub(super) fn due(&mut self, fresh: bool) -> bool {
        self.since = if fresh { 0 } else { self.since + 1 };
        if self.since >= self.every {
            self.since = 0;
        }
        self.since == 0
    }
}

/// Which frames `/tf` carries: at a state on the [`TfSchedule`], the frames that moved since
/// they were last written, and every one at least once a [`TF_KEYFRAME_NS`]; and when the
/// writer settles (before an event's message and at the end), the last state's frames that
/// moved since, so that every move's end, statement and trip finds the poses exact. A state
/// off the schedule comes without poses: the recorder sends them after it, when an event
/// comes or the trace ends ([`Keyframes::poses`]).
pub(super) struct Keyframes {
    /// Each moving frame's pose as last written, and when.
    frames: Vec<(Vec<f64>, Option<u64>)>,
    /// The time of the last state when `/tf` did not carry it, and whether its poses came.
    unsettled: Option<u64>,
    latest: Vec<f64>,
    latest_came: bool,
}

impl Keyframes {
    pub(super) fn new(frames: usize) -> Keyframes {
        Keyframes { frames: vec![(Vec::new(), None); frames], unsettled: None, latest: Vec::new(), latest_came: false }
    }

    /// A state at `ns`, `due` when `/tf` is written at it.
    pub(super) fn state(&mut self, ns: u64, due: bool) {
        self.unsettled = (!due).then_some(ns);
        self.latest_came = false;
    }

    /// The poses of the last state, which came without them.
    pub(super) fn poses(&mut self, poses: &[f64]) {
        if self.unsettled.is_some() {
            self.latest.clear();
            self.latest.extend_from_slice(poses);
            self.latest_came = true;
        }
    }

    /// The last state, if `/tf` has not carried it: its time and poses (to be given back with
    /// [`Keyframes::settled`]).
    pub(super) fn settle(&mut self) -> Option<(u64, Vec<f64>)> {
        let ns = self.unsettled.take()?;
        // A recorder dropped without the simulation sends no last poses: the last `/tf`
        // stands.
        if !std::mem::take(&mut self.latest_came) {
            return None;
        }
        Some((ns, std::mem::take(&mut self.latest)))
    }

    /// The poses [`Keyframes::settle`] lent, back for the next state.
    pub(super) fn settled(&mut self, poses: Vec<f64>) {
        self.latest = poses;
    }

    /// Whether `frame`, at `pose` at `ns`, is written now; if so, it is remembered as written.
    pub(super) fn due(&mut self, frame: usize, ns: u64, fresh: bool, pose: &[f64]) -> bool {
        let (last_pose, last_ns) = &mut self.frames[frame];
        let due = fresh || last_ns.is_none_or(|t| ns >= t + TF_KEYFRAME_NS);
        if !due && last_pose.as_slice() == pose {
            return false;
        }
        last_pose.clear();
        last_pose.extend_from_slice(pose);
        *last_ns = Some(ns);
        true
    }
}

/// A `/tf` pose's numbers on a binary grid, as the JSON ones are rounded to decimals:
/// positions to 2^-24 m (0.06 µm; JSON's 0.1 µm) and quaternions to 2^-30 (1e-9 in JSON). A
/// number on the grid has its low mantissa bits zero, which zstd takes in little space: the
/// trace's `/tf` is a third smaller, with nothing lost a viewer could show.
fn on_grid(value: f64, bits: i32) -> f64 {
    let unit = 2f64.powi(bits);
    let scaled = (value * unit).round();
    if scaled.is_finite() { scaled / unit } else { value }
}

/// The per-tick messages' formatter of a trace's encoding.
pub(super) enum StateFormat {
    Json(Box<StateJson>),
    Protobuf(Box<StateProto>),
}

impl StateFormat {
    /// The formatter of `encoding`.
    pub(super) fn new(names: &Names, encoding: Encoding) -> StateFormat {
        let keyframes = Keyframes::new(names.frames.len());
        match encoding {
            Encoding::Json => StateFormat::Json(Box::new(StateJson::new(Layout::new(names), keyframes))),
            Encoding::Protobuf => StateFormat::Protobuf(Box::new(StateProto::new(names, keyframes))),
        }
    }

    /// Formats one state (its values at `ns`: joint positions, sensor readings and, when
    /// `/tf` is `due` at it, every moving frame's pose; `fresh` when it has no state before it
    /// to take velocities from) and hands `/joints`, `/sensors` and, when due, `/tf` to `put`
    /// in turn.
    pub(super) fn format<E>(
        &mut self,
        ns: u64,
        fresh: bool,
        due: bool,
        state: &[f64],
        put: impl FnMut(Channel, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        match self {
            StateFormat::Json(json) => {
                json.keyframes.state(ns, due);
                json.format(ns, fresh, due, state, put)
            }
            StateFormat::Protobuf(proto) => {
                proto.keyframes.state(ns, due);
                proto.format(ns, fresh, due, state, put)
            }
        }
    }

    /// The poses of the last state, which came without them (its `/tf` was not due), for
    /// settling.
    pub(super) fn poses(&mut self, poses: &[f64]) {
        match self {
            StateFormat::Json(json) => json.keyframes.poses(poses),
            StateFormat::Protobuf(proto) => proto.keyframes.poses(poses),
        }
    }

    /// Hands `put` a `/tf` of the frames that moved since the last one, at the last state's
    /// time (given with it), if `/tf` did not carry that state.
    pub(super) fn settle<E>(&mut self, mut put: impl FnMut(Channel, u64, &[u8]) -> Result<(), E>) -> Result<(), E> {
        let keyframes = match self {
            StateFormat::Json(json) => &mut json.keyframes,
            StateFormat::Protobuf(proto) => &mut proto.keyframes,
        };
        let Some((ns, poses)) = keyframes.settle() else { return Ok(()) };
        let result = match self {
            StateFormat::Json(json) => json.tf(ns, false, &poses, |channel, data| put(channel, ns, data)),
            StateFormat::Protobuf(proto) => proto.tf(ns, false, &poses, |channel, data| put(channel, ns, data)),
        };
        match self {
            StateFormat::Json(json) => json.keyframes.settled(poses),
            StateFormat::Protobuf(proto) => proto.keyframes.settled(poses),
        }
        result
    }
}

/// The protobuf formatter: `aml.JointState` and `aml.Sensors` from their parts,
/// `foxglove.FrameTransforms` by hand ([`proto::frame_transform`](super::proto::frame_transform)).
pub(super) struct StateProto {
    joints: usize,
    sensors: usize,
    dt_s: f64,
    /// A whole `aml.JointState` with its numbers 0 (`names`, `units`, then the three packed
    /// fields, position, velocity and commanded, their keys and lengths made once), and where
    /// each packed field's doubles start: a tick copies it and writes its numbers in place.
    joints_message: Vec<u8>,
    joints_at: [usize; 3],
    /// A whole `aml.Sensors` likewise (each sensor's map entry: the entry's key and length,
    /// the name's field, the value's key and 8 bytes), and where each value is.
    sensors_message: Vec<u8>,
    sensors_at: Vec<usize>,
    /// The moving frames' names, each `/tf` transform's child (its parent is `world`).
    frames: Vec<String>,
    pub(super) keyframes: Keyframes,
    previous: Vec<f64>,
    velocity: Vec<f64>,
    buffer: Vec<u8>,
}

impl StateProto {
    fn new(names: &Names, keyframes: Keyframes) -> StateProto {
        let joints = names.joint_names.len();
        let mut joints_message = Vec::new();
        encoding::string::encode_repeated(1, &names.joint_names, &mut joints_message);
        encoding::string::encode_repeated(2, &names.units, &mut joints_message);
        let joints_at = [3, 4, 5].map(|tag| {
            // prost's `encode_packed`: nothing for no joints.
            if joints > 0 {
                encoding::encode_key(tag, WireType::LengthDelimited, &mut joints_message);
                encoding::encode_varint(8 * joints as u64, &mut joints_message);
            }
            let at = joints_message.len();
            joints_message.resize(at + 8 * joints, 0);
            at
        });
        let mut sensors_message = Vec::new();
        let sensors_at = names
            .sensor_names
            .iter()
            .map(|name| {
                let mut key = Vec::new();
                encoding::string::encode(1, name, &mut key);
                encoding::encode_key(1, WireType::LengthDelimited, &mut sensors_message);
                encoding::encode_varint((key.len() + 9) as u64, &mut sensors_message);
                sensors_message.extend_from_slice(&key);
                encoding::encode_key(2, WireType::SixtyFourBit, &mut sensors_message);
                let at = sensors_message.len();
                sensors_message.extend_from_slice(&[0; 8]);
                at
            })
            .collect();
        StateProto {
            joints,
            sensors: names.sensor_names.len(),
            dt_s: names.dt_s,
            joints_message,
            joints_at,
            sensors_message,
            sensors_at,
            frames: names.frames.clone(),
            keyframes,
            previous: Vec::new(),
            velocity: Vec::new(),
            buffer: Vec::with_capacity(4096),
        }
    }

    fn format<E>(
        &mut self,
        ns: u64,
        fresh: bool,
        due: bool,
        state: &[f64],
        mut put: impl FnMut(Channel, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let (positions, rest) = state.split_at(self.joints.min(state.len()));
        let (readings, poses) = rest.split_at(self.sensors.min(rest.len()));
        self.velocity.clear();
        if fresh || self.previous.len() != positions.len() {
            self.velocity.resize(positions.len(), 0.0);
        } else {
            self.velocity.extend(positions.iter().zip(&self.previous).map(|(p, q)| (p - q) / self.dt_s));
        }
        let buffer = &mut self.buffer;
        buffer.clear();
        buffer.extend_from_slice(&self.joints_message);
        // The servo follows its command exactly: the commanded positions are the same numbers.
        for (&at, values) in self.joints_at.iter().zip([positions, &self.velocity, positions]) {
            for (slot, value) in buffer[at..at + 8 * values.len()].chunks_exact_mut(8).zip(values) {
                slot.copy_from_slice(&value.to_le_bytes());
            }
        }
        put(Channel::Joints, buffer)?;
        self.previous.clear();
        self.previous.extend_from_slice(positions);

        buffer.clear();
        buffer.extend_from_slice(&self.sensors_message);
        for (&at, value) in self.sensors_at.iter().zip(readings) {
            buffer[at..at + 8].copy_from_slice(&value.to_le_bytes());
        }
        put(Channel::Sensors, buffer)?;
        if due { self.tf(ns, fresh, poses, put) } else { Ok(()) }
    }

    /// `/tf` of the frames due at `ns`, if any is.
    fn tf<E>(
        &mut self,
        ns: u64,
        fresh: bool,
        poses: &[f64],
        mut put: impl FnMut(Channel, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let buffer = &mut self.buffer;
        buffer.clear();
        // foxglove.Timestamp's seconds are a u32: the largest time past that.
        let time =
            u32::try_from(ns / 1_000_000_000).map_or((u32::MAX, 999_999_999), |sec| (sec, (ns % 1_000_000_000) as u32));
        for (frame, (child, pose)) in self.frames.iter().zip(poses.chunks_exact(7)).enumerate() {
            if !self.keyframes.due(frame, ns, fresh, pose) {
                continue;
            }
            let &[x, y, z, qx, qy, qz, qw] = pose else { continue };
            let (p, q) = (|v| on_grid(v, 24), |v| on_grid(v, 30));
            super::proto::frame_transform(
                time,
                "world",
                child,
                [p(x), p(y), p(z)],
                [q(qx), q(qy), q(qz), q(qw)],
                buffer,
            );
        }
        // No frame moved: no message.
        if buffer.is_empty() { Ok(()) } else { put(Channel::Tf, buffer) }
    }
}

#[cfg(test)]
mod tests {
    use super::{Names, StateFormat, TfSchedule};
    use crate::trace::{Channel, Encoding, Schema, proto};
    use std::collections::BTreeMap;

    fn names() -> Names {
        Names {
            joint_names: vec!["JX".into(), "JR".into()],
            units: vec!["in".into(), "deg".into()],
            sensor_names: vec!["FX".into(), "LT".into(), "GRIPPER".into()],
            frames: vec!["gripper".into()],
            dt_s: 0.001,
        }
    }

    /// Both encodings' messages of two ticks, each as a JSON value (protobuf's decoded).
    fn messages(encoding: Encoding) -> Vec<(Channel, serde_json::Value)> {
        let mut format = StateFormat::new(&names(), encoding);
        let mut out = Vec::new();
        let ticks = [
            (0, true, [1.0, -2.0, 0.5, 0.0, 3.25, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0]),
            (1_000_000, false, [1.5, -2.0, -0.5, 1e-300, 3.25, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0]),
            (2_000_000, false, [1.5, -2.0, -0.5, 1e-300, 3.25, 0.1, 0.2, 0.3125, 0.0, 0.0, 0.6, 0.8]),
        ];
        for (ns, fresh, state) in ticks {
            let result: Result<(), String> = format.format(ns, fresh, true, &state, |channel, data| {
                let value = match encoding {
                    Encoding::Json => serde_json::from_slice(data).map_err(|e| e.to_string())?,
                    Encoding::Protobuf => proto::to_json(channel.schema(), data)?,
                };
                out.push((channel, value));
                Ok(())
            });
            result.unwrap_or_else(|e| panic!("{e}"));
        }
        out
    }

    /// The two encodings carry the same joints and sensors, and the same frames at the same
    /// ticks (the poses rounded, JSON's to decimals, protobuf's to a binary grid).
    #[test]
    fn protobuf_and_json_carry_the_same() {
        let json = messages(Encoding::Json);
        let proto = messages(Encoding::Protobuf);
        assert_eq!(json.len(), proto.len());
        for ((channel, a), (other, b)) in json.iter().zip(&proto) {
            assert_eq!(channel, other);
            match channel {
                Channel::Joints | Channel::Sensors => assert_eq!(a, b, "{}", channel.topic()),
                _ => {
                    let frames = |v: &serde_json::Value| {
                        v["transforms"]
                            .as_array()
                            .map(|t| {
                                t.iter()
                                    .map(|t| (t["child_frame_id"].clone(), t["translation"]["z"].as_f64()))
                                    .collect::<Vec<_>>()
                            })
                            .unwrap_or_default()
                    };
                    let (a, b) = (frames(a), frames(b));
                    assert_eq!(a.len(), b.len());
                    for ((frame, z), (other, w)) in a.iter().zip(&b) {
                        assert_eq!(frame, other);
                        assert!((z.unwrap_or(f64::NAN) - w.unwrap_or(f64::NAN)).abs() < 1e-7, "{z:?} {w:?}");
                    }
                }
            }
        }
        // The second tick moved no frame: no /tf.
        assert_eq!(proto.iter().filter(|(channel, _)| *channel == Channel::Tf).count(), 2);
        let sensors: BTreeMap<String, f64> =
            serde_json::from_value(proto[4].1["values"].clone()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sensors["LT"], 1e-300);
        assert_eq!(proto[3].1["velocity"], serde_json::json!([500.0, 0.0]));
        assert_eq!(Channel::Tf.schema(), Schema::FrameTransforms);
    }

    /// With `/tf` every second state: the states between come without poses and have no
    /// `/tf`; settling after the last state's poses came writes its frames that moved since,
    /// at its time, once; a state whose poses never came (a recorder dropped without the
    /// simulation) is not settled.
    #[test]
    fn tf_on_its_schedule_and_settled() {
        for encoding in [Encoding::Protobuf, Encoding::Json] {
            let mut format = StateFormat::new(&names(), encoding);
            let mut out = Vec::new();
            let mut put = |channel: Channel, ns: u64, data: &[u8]| -> Result<(), String> {
                let value = match encoding {
                    Encoding::Json => serde_json::from_slice(data).map_err(|e| e.to_string())?,
                    Encoding::Protobuf => proto::to_json(channel.schema(), data)?,
                };
                out.push((channel, ns, value["transforms"].as_array().map_or(0, Vec::len)));
                Ok(())
            };
            let state = |z: f64| [1.0, -2.0, 0.5, 0.0, 3.25, 0.1, 0.2, z, 0.0, 0.0, 0.0, 1.0];
            let mut schedule = TfSchedule::new(2);
            for (tick, z) in [0.3, 0.4, 0.5, 0.6, 0.7].into_iter().enumerate() {
                let ns = tick as u64 * 1_000_000;
                let due = schedule.due(tick == 0);
                assert_eq!(due, tick % 2 == 0);
                let values = state(z);
                let values = if due { &values[..] } else { &values[..5] };
                format
                    .format(ns, tick == 0, due, values, |channel, data| put(channel, ns, data))
                    .unwrap_or_else(|e| panic!("{e}"));
                if tick == 3 {
                    format.poses(&state(z)[5..]);
                    format.settle(&mut put).unwrap_or_else(|e| panic!("{e}"));
                    format.settle(&mut put).unwrap_or_else(|e| panic!("{e}"));
                }
            }
            // Tick 4 was due; a fifth, off the schedule, whose poses never come.
            let values = state(0.8);
            format
                .format(5_000_000, false, false, &values[..5], |channel, data| put(channel, 5_000_000, data))
                .unwrap_or_else(|e| panic!("{e}"));
            format.settle(&mut put).unwrap_or_else(|e| panic!("{e}"));
            let tf: Vec<(u64, usize)> =
                out.iter().filter(|(channel, ..)| *channel == Channel::Tf).map(|&(_, ns, n)| (ns, n)).collect();
            assert_eq!(tf, [(0, 1), (2_000_000, 1), (3_000_000, 1), (4_000_000, 1)], "{encoding:?}");
            assert_eq!(out.iter().filter(|(channel, ..)| *channel == Channel::Joints).count(), 6);
        }
    }
}
