//! The recorder: a [`SimObserver`] that writes a trace as the run goes. On the simulation's
//! thread it only copies each tick's numbers into a batch and queues it, and serialises the
//! rare event messages; the writer thread (`writer.rs`) does the rest.

use super::mcap_file::McapFile;
use super::messages::{
    LOG_INFO, LOG_WARNING, MonitorJson, MonitorTripJson, MotionJson, ProfileJson, StringJson, Transform, Transforms,
    scene_update, test_name, transform,
};
use super::state::{Names, StateFormat, TfSchedule};
use super::writer::{self, Batch, Entry, Event, FileOutput, Lengths, Output};
use super::{Channel, Encoding, FLUSH_EVERY_NS, FORMAT_VERSION, Format, MAX_LOSS_NS};
use crate::observe::{FrameParent, HostEvent, MoveEnd, SimEvent, SimObserver, SimState};
use crate::sim::Sim;
use aml_core::robot::{MoveRequest, Trip};
use nalgebra::Isometry3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::thread::JoinHandle;

mod program;

/// What a trace records about the run besides what the simulation knows.
#[derive(Clone, Debug, Default)]
pub struct TraceInfo {
    /// The program's source files, as (name, text), in the order they ran.
    pub sources: Vec<(String, String)>,
    /// The command line, for the metadata (it differs between machines; no message has it).
    pub command_line: String,
    /// The version of the program recording (`aml --version`).
    pub aml_version: String,
    /// How its messages are encoded, and `/tf`'s rate.
    pub format: Format,
}

impl TraceInfo {
    /// The sources known at the start and the command line, from this version of aml.
    pub fn new(sources: Vec<(String, String)>, command_line: String) -> TraceInfo {
        TraceInfo {
            sources,
            command_line,
            aml_version: env!("CARGO_PKG_VERSION").to_string(),
            format: Format::default(),
        }
    }
}

/// What a finished trace holds.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages written.
    pub messages: u64,
    /// Control ticks recorded (the state at the start excluded).
    pub ticks: u64,
    /// Simulated time of the last message (ns).
    pub end_ns: u64,
}

/// Where a trace's writing went wrong.
#[derive(Debug, thiserror::Error)]
#[error("the trace {path} could not be written: {reason}")]
pub struct RecordError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub reason: String,
}

/// A frame the trace moves every tick: a robot link or a free object.
enum Moving {
    Link(usize),
    Object(usize),
}

/// Writes one run's trace: a [`SimObserver`] the simulation calls every control tick and at
/// every event, the host's reports (program events, output, errors) among them; [`start`]
/// attaches one to a simulation and [`finish`] takes it off. The simulation's side only copies the
/// tick's numbers and queues them; a writer thread formats, compresses and writes, so a
/// trace costs the run little on a machine with a second core. Writing errors do not stop
/// the run: recording stops, and [`Recorder::finish`] reports the error.
pub struct Recorder {
    path: PathBuf,
    sender: Option<SyncSender<Event>>,
    thread: Option<JoinHandle<Result<u64, String>>>,
    /// Values per state with its poses (a new batch's room).
    stride: usize,
    dt_ns: u64,
    ticks: u64,
    /// Added to the simulation's time (a reset starts it again from 0).
    offset_ns: u64,
    now_ns: u64,
    last_flush_ns: u64,
    joint_names: Vec<String>,
    sensor_names: Vec<String>,
    /// The frames of `/tf`: the links', then the objects'.
    frame_names: Vec<String>,
    links: usize,
    moving: Vec<Moving>,
    moves: u32,
    /// The moves running (one, or several beside each other): number, start, joints.
    current_moves: Vec<(u32, u64, Vec<usize>)>,
    /// Where the statement running now is, for log lines.
    statement: (String, u32),
    partial_line: String,
    /// The next state has no previous one to take velocities from.
    fresh: bool,
    /// States gathered for the writer, sent every [`BATCH`] ticks or before any other message.
    pending: Vec<Entry>,
    /// Which states `/tf` is written at: the others go without poses.
    schedule: TfSchedule,
    /// The last state went without its poses, which the writer has not had since.
    poses_owed: bool,
    pending_values: Vec<f64>,
    /// Batches the writer has finished with, handed back for reuse: the simulation's thread
    /// then allocates nothing per batch, and no memory goes back and forth between the two
    /// threads' allocations (whose shared allocator lock, contended, cost a system call each
    /// time: most of what recording cost job A).
    recycled: Receiver<Batch>,
    /// The times the writer has flushed the file up to, as it does so.
    written: Receiver<u64>,
    /// The latest of them: what a process killed now would leave.
    written_ns: u64,
    failed: Option<String>,
    /// Whether it drops what its writer cannot take rather than wait (the live view).
    lossy: bool,
    /// What a lossy recorder dropped: events (a batch of ticks' states is one).
    dropped: u64,
    /// The sources attached at the start; compiling one of them attaches it no more.
    initial_sources: Vec<(String, String)>,
    /// The messages' encoding (the `/program` events a program sends two a statement are
    /// encoded here, the rest on the writer thread).
    encoding: Encoding,
}

/// How many events may wait for the writer, and how many ticks' states go in one. What waits
/// is bounded by simulated time rather than by this ([`MAX_LOSS_NS`]: the run waits for the
/// writer when it is that far ahead of the file), so the queue only has to be longer than
/// that: 100 ms is 10 batches at the 1 kHz tick, and the event messages between them. A full
/// queue would be 256 batches of a stride of doubles a tick, 3.7 MB for the RS-1 workcell.
const QUEUE: usize = 256;
const BATCH: usize = 10;

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("path", &self.path).field("ticks", &self.ticks).finish_non_exhaustive()
    }
}

impl Recorder {
    /// Creates the trace file and writes what does not change during the run: schemas,
    /// channels, the attachments (program sources, robot description, world), the metadata,
    /// and at time 0 the static frames, the URDF, the scene and the starting state.
    pub fn create(path: &Path, sim: &Sim, info: &TraceInfo) -> Result<Recorder, RecordError> {
        let fail = |reason: String| RecordError { path: path.display().to_string(), reason };
        let mut writer =
            McapFile::create(path, format!("aml {}", info.aml_version), info.format.encoding).map_err(fail)?;
        let channels = writer.channels();
        let model = sim.model();
        let world = sim.world();
        let mut attach = |name: &str, media_type: &str, data: &str| {
            writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.to_string(),
                media_type: media_type.to_string(),
                data: std::borrow::Cow::Borrowed(data.as_bytes()),
            })
        };
        for (name, text) in &info.sources {
            attach(&format!("program/{name}"), "text/x-aml", text).map_err(fail)?;
        }
        attach("robot.urdf", "application/xml", &model.urdf_text).map_err(fail)?;
        if let Some(companion) = &model.companion_text {
            attach("robot.toml", "application/toml", companion).map_err(fail)?;
        }
        attach("world.toml", "application/toml", &world.source).map_err(fail)?;
        let metadata = BTreeMap::from([
            ("trace_format".to_string(), FORMAT_VERSION.to_string()),
            ("message_encoding".to_string(), info.format.encoding.name().to_string()),
            ("tf_every_ticks".to_string(), info.format.tf_every(sim.options().physics.dt_s).to_string()),
            ("aml_version".to_string(), info.aml_version.clone()),
            ("seed".to_string(), sim.options().seed.to_string()),
            ("control_period_s".to_string(), sim.options().physics.dt_s.to_string()),
            ("command_line".to_string(), info.command_line.clone()),
            ("robot".to_string(), model.name.clone()),
            ("world".to_string(), world.name.clone()),
            (
                "sensor_names".to_string(),
                sim.info().sensors.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join("\n"),
            ),
            ("sources".to_string(), info.sources.iter().map(|(name, _)| name.as_str()).collect::<Vec<_>>().join("\n")),
        ]);
        writer.write_metadata(&mcap::records::Metadata { name: "aml".to_string(), metadata }).map_err(fail)?;
        let output = FileOutput { file: writer, channels };
        Recorder::begin(output, sim, info.sources.clone(), path.to_path_buf(), false, info.format).map_err(fail)
    }

    /// A recorder writing to `output` what does not change during the run (at time 0: the
    /// static frames, the URDF, the scene) and then the run, in messages of `format`. A
    /// `lossy` one never holds the run back: what its writer cannot take is dropped and
    /// counted (the live view).
    pub(super) fn begin<O: Output>(
        output: O,
        sim: &Sim,
        sources: Vec<(String, String)>,
        path: PathBuf,
        lossy: bool,
        format: Format,
    ) -> Result<Recorder, String> {
        let encoding = format.encoding;
        let model = sim.model();
        let world = sim.world();
        // Frames: a link moves with the joints unless no movable joint lies between it and
        // the root; objects move unless fixed. Object frames are the objects' names, unless a
        // link has the name.
        let link_names: Vec<String> = model.links.iter().map(|l| l.name.clone()).collect();
        let mut frame_names = link_names.clone();
        for object in &world.objects {
            let name =
                if link_names.contains(&object.name) { format!("object/{}", object.name) } else { object.name.clone() };
            frame_names.push(name);
        }
        let mut moves_with_joints = vec![false; model.links.len()];
        for joint in &model.joints {
            moves_with_joints[joint.child] =
                moves_with_joints[joint.parent] || joint.kind != crate::description::UrdfJointKind::Fixed;
        }
        let mut moving: Vec<Moving> =
            (0..model.links.len()).filter(|&i| moves_with_joints[i]).map(Moving::Link).collect();
        moving.extend(world.objects.iter().enumerate().filter(|(_, o)| !o.fixed).map(|(i, _)| Moving::Object(i)));
        let moving_names: Vec<&str> = moving
            .iter()
            .map(|m| match m {
                Moving::Link(i) => frame_names[*i].as_str(),
                Moving::Object(i) => frame_names[model.links.len() + i].as_str(),
            })
            .collect();

        // What does not change, at time 0.
        let poses = sim.link_poses();
        let mut statics: Vec<Transform<'_>> = (0..model.links.len())
            .filter(|&i| !moves_with_joints[i])
            .map(|i| transform(0, &frame_names[i], &poses[i]))
            .collect();
        for (idx, object) in world.objects.iter().enumerate() {
            if object.fixed {
                statics.push(transform(0, &frame_names[model.links.len() + idx], &object.world_pose));
            }
        }
        // Affixed frames hang from their link or object, where they stay.
        let affixed = sim.affixed_frames();
        let parent_name = |parent: FrameParent| match parent {
            FrameParent::Link(i) => frame_names[i].clone(),
            FrameParent::Object(i) => frame_names[model.links.len() + i].clone(),
        };
        let affixed_parents: Vec<String> = affixed.iter().map(|(_, parent, _)| parent_name(*parent)).collect();
        for ((name, _, offset), parent) in affixed.iter().zip(&affixed_parents) {
            statics.push(Transform { parent_frame_id: parent, ..transform(0, name, offset) });
        }
        let scene = scene_update(world, &frame_names[model.links.len()..]);
        // In their JSON shape: the writer thread encodes them for the trace, as it does the
        // events' messages (the first protobuf message builds the schemas' descriptors, 8
        // million instructions, which the run's thread no longer waits for).
        let first = [
            (Channel::TfStatic, json_bytes(&Transforms { transforms: statics })?),
            (Channel::RobotDescription, json_bytes(&StringJson { data: &model.urdf_text })?),
            (Channel::Scene, json_bytes(&scene)?),
        ];

        let info_joints = &sim.info().joints;
        let names = Names {
            joint_names: info_joints.iter().map(|j| j.name.clone()).collect(),
            units: info_joints.iter().map(|j| j.kind.unit().to_string()).collect(),
            sensor_names: sim.info().sensors.iter().map(|s| s.name.clone()).collect(),
            frames: moving_names.iter().map(|n| n.to_string()).collect(),
            dt_s: sim.options().physics.dt_s,
        };
        let (sender, receiver) = std::sync::mpsc::sync_channel(QUEUE);
        let (give_back, recycled) = std::sync::mpsc::sync_channel(QUEUE + 2);
        let stride = names.stride();
        let lengths =
            Lengths { state: names.joint_names.len() + names.sensor_names.len(), poses: 7 * names.frames.len() };
        let (tell_written, written) = std::sync::mpsc::channel();
        let states = StateFormat::new(&names, encoding);
        let thread = writer::spawn(output, states, encoding, lengths, receiver, give_back, tell_written)
            .map_err(|e| format!("cannot start the trace writer: {e}"))?;
        let mut recorder = Recorder {
            path,
            lossy,
            dropped: 0,
            sender: Some(sender),
            thread: Some(thread),
            stride,
            dt_ns: (sim.options().physics.dt_s * 1e9).round() as u64,
            ticks: 0,
            offset_ns: 0,
            now_ns: 0,
            last_flush_ns: 0,
            joint_names: names.joint_names,
            sensor_names: names.sensor_names,
            links: model.links.len(),
            frame_names: frame_names.clone(),
            moving,
            moves: 0,
            current_moves: Vec::new(),
            statement: (String::new(), 0),
            partial_line: String::new(),
            fresh: true,
            pending: Vec::with_capacity(BATCH),
            schedule: TfSchedule::new(format.tf_every(names.dt_s)),
            poses_owed: false,
            pending_values: Vec::new(),
            recycled,
            written,
            written_ns: 0,
            failed: None,
            initial_sources: sources,
            encoding,
        };
        for (channel, data) in first {
            recorder.send_now(Event::Message { channel, ns: 0, data, encoded: false });
        }
        // The state when recording starts: time 0 for `aml run`, later for `:trace` at the REPL.
        let state = sim.state();
        let start = recorder.time_of(&state);
        recorder.last_flush_ns = start;
        recorder.written_ns = start;
        recorder.write_state(&state, start);
        recorder.send(Event::Flush { ns: start });
        Ok(recorder)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn send(&mut self, event: Event) {
        if !self.pending.is_empty() {
            self.send_states();
        }
        self.send_now(event);
    }

    fn send_states(&mut self) {
        let (next_ticks, next_values) = match self.recycled.try_recv() {
            Ok((mut ticks, mut values)) => {
                ticks.clear();
                values.clear();
                (ticks, values)
            }
            Err(_) => (Vec::with_capacity(BATCH), Vec::with_capacity(self.stride * BATCH)),
        };
        let ticks = std::mem::replace(&mut self.pending, next_ticks);
        let values = std::mem::replace(&mut self.pending_values, next_values);
        self.send_now(Event::States { ticks, values });
    }

    fn send_now(&mut self, event: Event) {
        let Some(sender) = &self.sender else { return };
        let stopped = if self.lossy {
            match sender.try_send(event) {
                Ok(()) => false,
                Err(std::sync::mpsc::TrySendError::Full(_)) => {
                    self.dropped += 1;
                    false
                }
                Err(std::sync::mpsc::TrySendError::Disconnected(_)) => true,
            }
        } else {
            sender.send(event).is_err()
        };
        if stopped {
            // The writer stopped (a write failed): `finish` says why.
            self.sender = None;
        }
    }

    /// What a lossy recorder dropped so far (events; a batch of ten ticks is one).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Queues a message, in its JSON shape: the writer encodes it for the trace (serialising
    /// is all the run's thread does; encoding protobuf through a descriptor takes ten times
    /// as long, and the writer thread has the time).
    fn write<T: Serialize>(&mut self, channel: Channel, message: &T) {
        if self.sender.is_some() {
            let data = serde_json::to_vec(message).map_err(|e| e.to_string());
            self.write_serialised(channel, data);
        }
    }

    /// Queues the state at the end of a tick: `/joints`, `/sensors`, and the poses for `/tf`
    /// when it is due.
    fn write_state(&mut self, state: &SimState<'_>, ns: u64) {
        self.now_ns = ns;
        if self.sender.is_none() {
            return;
        }
        self.pending_values.extend_from_slice(state.positions);
        self.pending_values.extend_from_slice(state.readings);
        let fresh = std::mem::replace(&mut self.fresh, false);
        let due = self.schedule.due(fresh);
        if due {
            self.push_poses(state);
        }
        self.poses_owed = !due && !self.moving.is_empty();
        self.pending.push(Entry::State { ns, fresh, due });
        if self.pending.len() >= BATCH {
            self.send_states();
        }
    }

    /// Every moving frame's pose now, into the batch.
    fn push_poses(&mut self, state: &SimState<'_>) {
        let values = &mut self.pending_values;
        let poses = state.link_poses;
        for which in &self.moving {
            let pose = match which {
                Moving::Link(idx) => poses.get(*idx).copied(),
                Moving::Object(idx) => state.object_pose(*idx),
            }
            .unwrap_or_else(Isometry3::identity);
            let t = pose.translation.vector;
            let q = pose.rotation.quaternion().coords;
            values.extend_from_slice(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
        }
    }

    /// Sends the last state's poses if it went without them, for the writer to settle `/tf`
    /// with before what comes next: an event's message, or the end. `state` is the
    /// simulation's now, which is the last tick's (nothing moves between ticks).
    pub(super) fn settle(&mut self, state: &SimState<'_>) {
        if !std::mem::take(&mut self.poses_owed) || self.sender.is_none() {
            return;
        }
        self.push_poses(state);
        self.pending.push(Entry::Poses);
    }

    /// The simulation's time now, as the trace counts it (ns).
    fn time_of(&self, state: &SimState<'_>) -> u64 {
        self.offset_ns + state.ticks * self.dt_ns
    }

    /// Records the tick that just ended. Flushes the file every [`FLUSH_EVERY_NS`], and
    /// holds the run back while it is [`MAX_LOSS_NS`] ahead of what the file holds.
    fn record_tick(&mut self, state: &SimState<'_>) {
        let ns = self.time_of(state);
        self.ticks += 1;
        self.write_state(state, ns);
        if ns.saturating_sub(self.last_flush_ns) >= FLUSH_EVERY_NS {
            self.last_flush_ns = ns;
            self.send(Event::Flush { ns });
        }
        self.keep_within_reach(ns);
    }

    /// Waits until the file holds the run up to less than [`MAX_LOSS_NS`] before `ns`, so
    /// that a process killed at any moment loses less than that, however far behind the
    /// writer had fallen. The flush that gets it there was sent already (a flush goes every
    /// [`FLUSH_EVERY_NS`], and at this tick if it was due), so the wait ends; and it ends at
    /// once when the writer has stopped (recording stopped; `finish` says why).
    fn keep_within_reach(&mut self, ns: u64) {
        if self.lossy {
            return;
        }
        while ns.saturating_sub(self.written_ns) >= MAX_LOSS_NS {
            let next = match self.written.try_recv() {
                Ok(written) => Ok(written),
                Err(TryRecvError::Empty) if self.sender.is_some() => self.written.recv().map_err(|_| ()),
                Err(_) => Err(()),
            };
            match next {
                Ok(written) => self.written_ns = written,
                Err(()) => {
                    self.written_ns = u64::MAX;
                    return;
                }
            }
        }
    }

    /// The simulation started again from time 0 (`:reset`): the trace's clock goes on from
    /// where it was, and the new starting state is recorded.
    /// A frame affixed during the run, on `/tf_static` from now on.
    fn frame_affixed(&mut self, state: &SimState<'_>, name: &str, parent: FrameParent, offset: &Isometry3<f64>) {
        let parent = match parent {
            FrameParent::Link(i) => self.frame_names.get(i),
            FrameParent::Object(i) => self.frame_names.get(self.links + i),
        };
        let Some(parent) = parent.cloned() else { return };
        let ns = self.time_of(state);
        let message =
            Transforms { transforms: vec![Transform { parent_frame_id: &parent, ..transform(ns, name, offset) }] };
        self.write(Channel::TfStatic, &message);
    }

    fn restarted(&mut self, state: &SimState<'_>) {
        self.offset_ns = self.now_ns + self.dt_ns;
        self.fresh = true;
        let ns = self.time_of(state);
        self.write_state(state, ns);
    }

    /// Attaches a source that the run met after the trace began (a REPL entry, a file loaded
    /// with `:load`), so that replay can show it.
    fn attach_source(&mut self, name: &str, text: &str) {
        if self.initial_sources.iter().any(|(n, t)| n == name && t == text) {
            return;
        }
        self.send(Event::Attach { name: name.to_string(), text: text.to_string(), ns: self.now_ns });
    }

    /// Queues a message serialised by the caller (who may borrow the recorder to build it).
    fn write_serialised(&mut self, channel: Channel, data: Result<Vec<u8>, String>) {
        match data {
            Ok(data) => self.send(Event::Message { channel, ns: self.now_ns, data, encoded: false }),
            Err(e) => self.failed = Some(e),
        }
    }

    fn move_started(&mut self, state: &SimState<'_>, request: &MoveRequest) {
        self.moves += 1;
        let number = self.moves;
        self.now_ns = self.time_of(state);
        let joints: Vec<&str> = request.joints.iter().map(|&j| self.joint_names[j].as_str()).collect();
        let monitors = request
            .monitors
            .iter()
            .map(|m| MonitorJson {
                sensors: m.sensors.iter().map(|&s| self.sensor_names[s].as_str()).collect(),
                test: test_name(m.test),
                low: m.low,
                high: m.high,
            })
            .collect();
        let message = MotionJson {
            event: "start",
            number,
            joints,
            goals: Some(&request.targets),
            start: Some(request.joints.iter().map(|&j| state.positions[j]).collect()),
            profile: profiles_json(&request.profiles),
            duration_asked_s: request.duration,
            speed_fraction: Some(request.speed),
            monitors: Some(monitors),
            via: (!request.via.is_empty()).then(|| request.via.concat()),
            ..MotionJson::default()
        };
        let data = serde_json::to_vec(&message).map_err(|e| e.to_string());
        self.write_serialised(Channel::Motion, data);
        self.current_moves.push((number, self.now_ns, request.joints.clone()));
    }

    fn move_ended(&mut self, state: &SimState<'_>, end: MoveEnd, message: Option<&str>, ended: &[usize]) {
        let Some(at) = self.current_moves.iter().rposition(|(_, _, joints)| joints == ended) else { return };
        let (number, started, joints) = self.current_moves.remove(at);
        self.now_ns = self.time_of(state);
        let reason = end.name();
        let names: Vec<&str> = joints.iter().map(|&j| self.joint_names[j].as_str()).collect();
        let json = MotionJson {
            event: "end",
            number,
            joints: names,
            reason: Some(reason),
            message,
            duration_s: Some((self.now_ns - started) as f64 * 1e-9),
            end: Some(joints.iter().map(|&j| state.positions[j]).collect()),
            ..MotionJson::default()
        };
        let data = serde_json::to_vec(&json).map_err(|e| e.to_string());
        self.write_serialised(Channel::Motion, data);
    }

    /// A move refused before it started (`'LIMIT'`).
    fn move_refused(&mut self, state: &SimState<'_>, joints: &[usize], goals: &[f64], message: &str) {
        self.now_ns = self.time_of(state);
        let names: Vec<&str> = joints.iter().filter_map(|&j| self.joint_names.get(j)).map(String::as_str).collect();
        let json = MotionJson {
            event: "refused",
            number: 0,
            joints: names,
            goals: Some(goals),
            reason: Some("limit"),
            message: Some(message),
            ..MotionJson::default()
        };
        let data = serde_json::to_vec(&json).map_err(|e| e.to_string());
        self.write_serialised(Channel::Motion, data);
    }

    fn monitor_tripped(&mut self, request: &MoveRequest, trip: &Trip) {
        let Some(spec) = request.monitors.get(trip.monitor) else { return };
        let number = self.current_moves.iter().rev().find(|(_, _, j)| *j == request.joints).map_or(0, |(n, _, _)| *n);
        let sensor = self.sensor_names.get(trip.sensor).cloned().unwrap_or_default();
        let json = MonitorTripJson {
            number,
            monitor: trip.monitor + 1,
            sensor: &sensor,
            value: trip.value,
            test: test_name(spec.test),
            low: spec.low,
            high: spec.high,
            time_s: trip.time,
            positions: &trip.positions,
        };
        self.write(Channel::Monitor, &json);
    }

    /// Writes the summary and closes the file; also what dropping a recorder does.
    pub fn finish(&mut self) -> Result<TraceSummary, RecordError> {
        if !self.partial_line.is_empty() {
            let rest = std::mem::take(&mut self.partial_line);
            self.log_line(LOG_INFO, &rest);
        }
        if !self.pending.is_empty() {
            self.send_states();
        }
        self.sender = None;
        let written = match self.thread.take() {
            Some(thread) => match thread.join() {
                Ok(result) => result,
                Err(_) => Err("the trace writer failed".to_string()),
            },
            None => Err("the trace was finished already".to_string()),
        };
        let fail = |reason: String| RecordError { path: self.path.display().to_string(), reason };
        if let Some(reason) = self.failed.clone() {
            return Err(fail(reason));
        }
        let messages = written.map_err(fail)?;
        Ok(TraceSummary { path: self.path.clone(), messages, ticks: self.ticks, end_ns: self.now_ns })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.finish();
        }
    }
}

impl SimObserver for Recorder {
    fn tick(&mut self, state: &SimState<'_>) {
        self.record_tick(state);
    }

    fn event(&mut self, state: &SimState<'_>, event: &SimEvent<'_>) {
        // The poses as they are when it happens (a restart's state is the new one, with its
        // own poses).
        if !matches!(event, SimEvent::Restarted) {
            self.settle(state);
        }
        match *event {
            SimEvent::MoveStarted(request) => self.move_started(state, request),
            SimEvent::MoveEnded { end, message, joints } => self.move_ended(state, end, message, joints),
            SimEvent::MoveRefused { joints, goals, message } => self.move_refused(state, joints, goals, message),
            SimEvent::MonitorTripped { request, trip } => self.monitor_tripped(request, trip),
            // The move's end says so, with the fault's message.
            SimEvent::ProtectiveStop { .. } => {}
            SimEvent::Restarted => self.restarted(state),
            SimEvent::FrameAffixed { name, parent, offset } => self.frame_affixed(state, name, parent, offset),
            // A viewer keeps a frame it was told of; replay reads the program's UNFIX.
            SimEvent::FrameUnfixed { .. } => {}
            SimEvent::Fault { message } => self.log_line(LOG_WARNING, message),
            SimEvent::Host(HostEvent::Program(program)) => self.program_event(program),
            SimEvent::Host(HostEvent::Output(text)) => self.output(text),
            SimEvent::Host(HostEvent::Error(message)) => self.error(message),
            SimEvent::Host(HostEvent::Uncaught { rendered, error, sources }) => {
                self.uncaught(error, sources);
                self.error(rendered);
            }
            SimEvent::Host(HostEvent::Source { name, text }) => self.attach_source(name, text),
        }
    }
}

/// Starts recording `sim`'s run to `path`, finishing any trace it was recording already.
pub fn start(sim: &mut Sim, path: &Path, info: &TraceInfo) -> Result<(), RecordError> {
    if let Some(mut previous) = sim.remove_observer::<Recorder>() {
        previous.settle(&sim.state());
        let _ = previous.finish();
    }
    let recorder = Recorder::create(path, sim, info)?;
    sim.add_observer(Box::new(recorder));
    Ok(())
}

/// Finishes the trace `sim` is recording, if any.
pub fn finish(sim: &mut Sim) -> Option<Result<TraceSummary, RecordError>> {
    let mut recorder = sim.remove_observer::<Recorder>()?;
    // The poses at the end.
    recorder.settle(&sim.state());
    Some(recorder.finish())
}

/// A message in its JSON shape, serialised.
fn json_bytes<T: Serialize>(message: &T) -> Result<Vec<u8>, String> {
    serde_json::to_vec(message).map_err(|e| e.to_string())
}

/// A move's own profiles as the trace has them: none for the joints' defaults, one profile
/// for every joint, or one per joint.
fn profiles_json(profiles: &[aml_core::robot::Profile]) -> Option<Vec<ProfileJson>> {
    let json = |p: &aml_core::robot::Profile| ProfileJson { speed: p.speed, accel: p.accel, decel: p.decel };
    (!profiles.is_empty()).then(|| profiles.iter().map(json).collect())
}
