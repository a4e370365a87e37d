//! Writing a trace as the run goes.

use super::{AML_SCHEMAS, CHANNELS, FLUSH_EVERY_NS, FORMAT_VERSION, FOXGLOVE_SCHEMAS, STRING_SCHEMA};
use crate::description::Shape;
use crate::sim::Sim;
use aml_core::eval::ProgramEvent;
use aml_core::robot::{MonitorTest, MoveRequest, Trip};
use mcap::records::MessageHeader;
use nalgebra::Isometry3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// What a trace records about the run besides what the simulation knows.
#[derive(Clone, Debug, Default)]
pub struct TraceInfo {
    /// The program's source files, as (name, text), in the order they ran.
    pub sources: Vec<(String, String)>,
    /// The command line, for the metadata (it differs between machines; no message has it).
    pub command_line: String,
    /// The version of the program recording (`aml --version`).
    pub aml_version: String,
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

struct Channels {
    tf: u16,
    tf_static: u16,
    robot_description: u16,
    scene: u16,
    joints: u16,
    sensors: u16,
    program: u16,
    motion: u16,
    monitor: u16,
    log: u16,
}

/// A frame the trace moves every tick: a robot link or a free object.
enum Moving {
    Link(usize),
    Object(usize),
}

/// Writes one run's trace. The simulation calls [`Recorder::tick`] every control tick; the
/// host reports program events, output and errors. Writing errors do not stop the run: the
/// first one is kept, recording stops, and [`Recorder::finish`] reports it.
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: Channels,
    sequence: u32,
    messages: u64,
    ticks: u64,
    /// Added to the simulation's time (a reset starts it again from 0).
    offset_ns: u64,
    now_ns: u64,
    last_flush_ns: u64,
    joint_names: Vec<String>,
    joint_units: Vec<&'static str>,
    sensor_names: Vec<String>,
    frame_names: Vec<String>,
    moving: Vec<(Moving, usize)>,
    previous: Vec<f64>,
    moves: u32,
    current_move: Option<(u32, u64, Vec<usize>)>,
    /// Where the statement running now is, for log lines.
    statement: (String, u32),
    partial_line: String,
    buffer: Vec<u8>,
    error: Option<String>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("path", &self.path).field("messages", &self.messages).finish_non_exhaustive()
    }
}

// ---- message shapes (serialised with serde_json) ----

#[derive(Serialize)]
struct Time {
    sec: u64,
    nsec: u64,
}

fn time(ns: u64) -> Time {
    Time { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 }
}

#[derive(Serialize)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Serialize)]
struct Xyzw {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct Transform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Xyz,
    rotation: Xyzw,
}

fn transform<'a>(ns: u64, child: &'a str, pose: &Isometry3<f64>) -> Transform<'a> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion().coords;
    Transform {
        timestamp: time(ns),
        parent_frame_id: "world",
        child_frame_id: child,
        translation: Xyz { x: t.x, y: t.y, z: t.z },
        rotation: Xyzw { x: q.x, y: q.y, z: q.z, w: q.w },
    }
}

#[derive(Serialize)]
struct Transforms<'a> {
    transforms: Vec<Transform<'a>>,
}

#[derive(Serialize)]
struct JointState<'a> {
    names: &'a [String],
    units: &'a [&'static str],
    position: &'a [f64],
    velocity: &'a [f64],
    commanded: &'a [f64],
}

#[derive(Serialize)]
struct Sensors<'a> {
    values: BTreeMap<&'a str, f64>,
}

#[derive(Serialize)]
struct Program<'a> {
    event: &'static str,
    file: &'a str,
    line: u32,
    column: u32,
    text: &'a str,
    depth: usize,
    subr: &'a str,
}

#[derive(Serialize)]
struct ProfileJson {
    speed: f64,
    accel: f64,
    decel: f64,
}

#[derive(Serialize)]
struct MonitorJson<'a> {
    sensors: Vec<&'a str>,
    test: &'static str,
    low: f64,
    high: f64,
}

#[derive(Serialize, Default)]
struct MotionJson<'a> {
    event: &'static str,
    #[serde(rename = "move")]
    number: u32,
    joints: Vec<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    goals: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    start: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    profile: Option<Option<ProfileJson>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    speed_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    monitors: Option<Vec<MonitorJson<'a>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    duration_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    end: Option<Vec<f64>>,
}

#[derive(Serialize)]
struct MonitorTripJson<'a> {
    #[serde(rename = "move")]
    number: u32,
    monitor: usize,
    sensor: &'a str,
    value: f64,
    test: &'static str,
    low: f64,
    high: f64,
    time_s: f64,
    positions: &'a [f64],
}

#[derive(Serialize)]
struct LogJson<'a> {
    timestamp: Time,
    level: u8,
    message: &'a str,
    name: &'static str,
    file: &'a str,
    line: u32,
}

#[derive(Serialize)]
struct StringJson<'a> {
    data: &'a str,
}

fn test_name(test: MonitorTest) -> &'static str {
    match test {
        MonitorTest::Outside => "outside",
        MonitorTest::Inside => "inside",
    }
}

/// Foxglove log levels.
pub(crate) const LOG_INFO: u8 = 2;
/// Foxglove log levels.
pub(crate) const LOG_ERROR: u8 = 4;

/// The longest statement text a program event carries (characters).
const MAX_TEXT: usize = 400;

/// How a move ended, for `/motion`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum MoveEnd {
    Done,
    Monitor,
    Collision,
    Interrupt,
}

impl Recorder {
    /// Creates the trace file and writes what does not change during the run: schemas,
    /// channels, the attachments (program sources, robot description, world), the metadata,
    /// and at time 0 the static frames, the URDF, the scene and the starting state.
    pub fn create(path: &Path, sim: &Sim, info: &TraceInfo) -> Result<Recorder, RecordError> {
        let fail = |reason: String| RecordError { path: path.display().to_string(), reason };
        let file = File::create(path).map_err(|e| fail(e.to_string()))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .chunk_size(Some(1 << 20))
            .profile("")
            .library(format!("aml {}", info.aml_version));
        let mut writer = options.create(BufWriter::new(file)).map_err(|e| fail(e.to_string()))?;
        let channels = register(&mut writer).map_err(|e| fail(e.to_string()))?;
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
            attach(&format!("program/{name}"), "text/x-aml", text).map_err(|e| fail(e.to_string()))?;
        }
        attach("robot.urdf", "application/xml", &model.urdf_text).map_err(|e| fail(e.to_string()))?;
        if let Some(companion) = &model.companion_text {
            attach("robot.toml", "application/toml", companion).map_err(|e| fail(e.to_string()))?;
        }
        attach("world.toml", "application/toml", &world.source).map_err(|e| fail(e.to_string()))?;
        let metadata = BTreeMap::from([
            ("trace_format".to_string(), FORMAT_VERSION.to_string()),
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
        writer
            .write_metadata(&mcap::records::Metadata { name: "aml".to_string(), metadata })
            .map_err(|e| fail(e.to_string()))?;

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
        let n_links = model.links.len();
        let mut moving = Vec::new();
        for (idx, moves) in moves_with_joints.iter().enumerate() {
            if *moves {
                moving.push((Moving::Link(idx), idx));
            }
        }
        for (idx, object) in world.objects.iter().enumerate() {
            if !object.fixed {
                moving.push((Moving::Object(idx), n_links + idx));
            }
        }
        let info_joints = &sim.info().joints;
        let mut recorder = Recorder {
            path: path.to_path_buf(),
            writer: Some(writer),
            channels,
            sequence: 0,
            messages: 0,
            ticks: 0,
            offset_ns: 0,
            now_ns: 0,
            last_flush_ns: 0,
            joint_names: info_joints.iter().map(|j| j.name.clone()).collect(),
            joint_units: info_joints.iter().map(|j| j.kind.unit()).collect(),
            sensor_names: sim.info().sensors.iter().map(|s| s.name.clone()).collect(),
            frame_names,
            moving,
            previous: sim.positions().to_vec(),
            moves: 0,
            current_move: None,
            statement: (String::new(), 0),
            partial_line: String::new(),
            buffer: Vec::with_capacity(4096),
            error: None,
        };
        recorder.write_static(sim);
        recorder.write_state(sim, 0);
        recorder.flush();
        Ok(recorder)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write<T: Serialize>(&mut self, channel: u16, message: &T) {
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, message);
        self.write_buffered(channel, result);
    }

    /// Finishes the chunk and flushes it to the file.
    fn flush(&mut self) {
        if self.error.is_some() {
            return;
        }
        if let Some(writer) = self.writer.as_mut()
            && let Err(e) = writer.flush()
        {
            self.error = Some(e.to_string());
        }
        self.last_flush_ns = self.now_ns;
    }

    fn write_static(&mut self, sim: &Sim) {
        let model = sim.model();
        let world = sim.world();
        let poses = sim.link_poses();
        let moving_links: Vec<usize> =
            self.moving.iter().filter_map(|(m, _)| if let Moving::Link(i) = m { Some(*i) } else { None }).collect();
        let names = std::mem::take(&mut self.frame_names);
        let mut transforms: Vec<Transform<'_>> = (0..model.links.len())
            .filter(|idx| !moving_links.contains(idx))
            .map(|idx| transform(0, &names[idx], &poses[idx]))
            .collect();
        for (idx, object) in world.objects.iter().enumerate() {
            if object.fixed {
                transforms.push(transform(0, &names[model.links.len() + idx], &object.world_pose));
            }
        }
        self.write(self.channels.tf_static, &Transforms { transforms });
        self.write(self.channels.robot_description, &StringJson { data: &model.urdf_text });
        let scene = scene_update(world, &names[model.links.len()..]);
        self.write(self.channels.scene, &scene);
        self.frame_names = names;
    }

    /// Records the state at the end of a tick: `/joints`, `/sensors`, `/tf`.
    fn write_state(&mut self, sim: &Sim, ns: u64) {
        self.now_ns = ns;
        let positions = sim.positions();
        let dt = sim.options().physics.dt_s;
        let velocity: Vec<f64> = if ns == 0 {
            vec![0.0; positions.len()]
        } else {
            positions.iter().zip(&self.previous).map(|(p, q)| (p - q) / dt).collect()
        };
        let joints = JointState {
            names: &self.joint_names,
            units: &self.joint_units,
            position: positions,
            velocity: &velocity,
            commanded: positions,
        };
        let channel = self.channels.joints;
        // `write` borrows self mutably; the message borrows fields: serialise first.
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &joints);
        self.write_buffered(channel, result);
        let values: BTreeMap<&str, f64> =
            self.sensor_names.iter().map(String::as_str).zip(sim.readings().iter().copied()).collect();
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &Sensors { values });
        self.write_buffered(self.channels.sensors, result);
        let poses = sim.link_poses();
        let transforms: Vec<Transform<'_>> = self
            .moving
            .iter()
            .filter_map(|(which, frame)| {
                let pose = match which {
                    Moving::Link(idx) => poses.get(*idx).copied(),
                    Moving::Object(idx) => sim.object_pose_at(*idx),
                }?;
                Some(transform(ns, &self.frame_names[*frame], &pose))
            })
            .collect();
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &Transforms { transforms });
        self.write_buffered(self.channels.tf, result);
        self.previous.clear();
        self.previous.extend_from_slice(positions);
    }

    /// Writes what is in the buffer (serialised by the caller) to `channel`.
    fn write_buffered(&mut self, channel: u16, serialised: serde_json::Result<()>) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = serialised {
            self.error = Some(e.to_string());
            return;
        }
        let Some(writer) = self.writer.as_mut() else { return };
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: self.now_ns,
            publish_time: self.now_ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        match writer.write_to_known_channel(&header, &self.buffer) {
            Ok(()) => self.messages += 1,
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The simulation's time now, as the trace counts it (ns).
    fn time_of(&self, sim: &Sim) -> u64 {
        let dt_ns = (sim.options().physics.dt_s * 1e9).round() as u64;
        self.offset_ns + sim.ticks() * dt_ns
    }

    /// Records the tick that just ended. Flushes the file every [`FLUSH_EVERY_NS`].
    pub fn tick(&mut self, sim: &Sim) {
        let ns = self.time_of(sim);
        self.ticks += 1;
        self.write_state(sim, ns);
        if ns.saturating_sub(self.last_flush_ns) >= FLUSH_EVERY_NS {
            self.flush();
        }
    }

    /// The simulation started again from time 0 (`:reset`): the trace's clock goes on from
    /// where it was, and the new starting state is recorded.
    pub fn restarted(&mut self, sim: &Sim) {
        self.offset_ns = self.now_ns + (sim.options().physics.dt_s * 1e9).round() as u64;
        self.previous = sim.positions().to_vec();
        let ns = self.time_of(sim);
        self.write_state(sim, ns);
    }

    /// A program event, at the simulation's time now.
    pub fn program_event(&mut self, event: &ProgramEvent<'_>) {
        if event.kind == aml_core::eval::ProgramEventKind::StatementStart {
            self.statement.0.clear();
            self.statement.0.push_str(event.file);
            self.statement.1 = event.at.line;
        }
        let text = match event.text.char_indices().nth(MAX_TEXT) {
            Some((cut, _)) => &event.text[..cut],
            None => event.text,
        };
        let message = Program {
            event: event.kind.name(),
            file: event.file,
            line: event.at.line,
            column: event.at.column,
            text,
            depth: event.depth,
            subr: event.subr,
        };
        self.write(self.channels.program, &message);
    }

    /// Program output (`DISPLAY`): one `/log` line per line of text, at level INFO.
    pub fn output(&mut self, text: &str) {
        self.partial_line.push_str(text);
        while let Some(end) = self.partial_line.find('\n') {
            let line: String = self.partial_line.drain(..=end).collect();
            self.log_line(LOG_INFO, line.trim_end_matches('\n'));
        }
    }

    /// A line of `/log` at `level` (2 INFO, 3 WARNING, 4 ERROR), placed at the statement
    /// running now.
    pub fn log_line(&mut self, level: u8, message: &str) {
        let (file, line) = std::mem::take(&mut self.statement);
        let log = LogJson { timestamp: time(self.now_ns), level, message, name: "aml", file: &file, line };
        self.write(self.channels.log, &log);
        self.statement = (file, line);
    }

    /// An error that ended the run (or anything else worth an ERROR line).
    pub fn error(&mut self, message: &str) {
        if !self.partial_line.is_empty() {
            let rest = std::mem::take(&mut self.partial_line);
            self.log_line(LOG_INFO, &rest);
        }
        self.log_line(LOG_ERROR, message);
    }

    pub(crate) fn move_started(&mut self, sim: &Sim, request: &MoveRequest) {
        self.moves += 1;
        let number = self.moves;
        self.now_ns = self.time_of(sim);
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
            start: Some(request.joints.iter().map(|&j| sim.positions()[j]).collect()),
            profile: Some(request.profile.map(|p| ProfileJson { speed: p.speed, accel: p.accel, decel: p.decel })),
            speed_fraction: Some(request.speed),
            monitors: Some(monitors),
            ..MotionJson::default()
        };
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &message);
        self.write_buffered(self.channels.motion, result);
        self.current_move = Some((number, self.now_ns, request.joints.clone()));
    }

    pub(crate) fn move_ended(&mut self, sim: &Sim, end: MoveEnd, message: Option<&str>) {
        let Some((number, started, joints)) = self.current_move.take() else { return };
        self.now_ns = self.time_of(sim);
        let reason = match end {
            MoveEnd::Done => "done",
            MoveEnd::Monitor => "monitor",
            MoveEnd::Collision => "collision",
            MoveEnd::Interrupt => "interrupt",
        };
        let names: Vec<&str> = joints.iter().map(|&j| self.joint_names[j].as_str()).collect();
        let json = MotionJson {
            event: "end",
            number,
            joints: names,
            reason: Some(reason),
            message,
            duration_s: Some((self.now_ns - started) as f64 * 1e-9),
            end: Some(joints.iter().map(|&j| sim.positions()[j]).collect()),
            ..MotionJson::default()
        };
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &json);
        self.write_buffered(self.channels.motion, result);
    }

    /// A move refused before it started (`'LIMIT'`).
    pub(crate) fn move_refused(&mut self, sim: &Sim, joints: &[usize], goals: &[f64], message: &str) {
        self.now_ns = self.time_of(sim);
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
        self.buffer.clear();
        let result = serde_json::to_writer(&mut self.buffer, &json);
        self.write_buffered(self.channels.motion, result);
    }

    pub(crate) fn monitor_tripped(&mut self, request: &MoveRequest, trip: &Trip) {
        let Some(spec) = request.monitors.get(trip.monitor) else { return };
        let number = self.current_move.as_ref().map_or(0, |(n, _, _)| *n);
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
        self.write(self.channels.monitor, &json);
    }

    /// Writes the summary and closes the file; also what dropping a recorder does.
    pub fn finish(&mut self) -> Result<TraceSummary, RecordError> {
        if !self.partial_line.is_empty() {
            let rest = std::mem::take(&mut self.partial_line);
            self.log_line(LOG_INFO, &rest);
        }
        if let Some(mut writer) = self.writer.take()
            && let Err(e) = writer.finish()
            && self.error.is_none()
        {
            self.error = Some(e.to_string());
        }
        match &self.error {
            Some(reason) => Err(RecordError { path: self.path.display().to_string(), reason: reason.clone() }),
            None => Ok(TraceSummary {
                path: self.path.clone(),
                messages: self.messages,
                ticks: self.ticks,
                end_ns: self.now_ns,
            }),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Adds every schema and channel.
fn register(writer: &mut mcap::Writer<BufWriter<File>>) -> mcap::McapResult<Channels> {
    let mut ids = BTreeMap::new();
    for (name, schema) in AML_SCHEMAS.iter().chain(&FOXGLOVE_SCHEMAS).chain(std::iter::once(&STRING_SCHEMA)) {
        ids.insert(*name, writer.add_schema(name, "jsonschema", schema.as_bytes())?);
    }
    let mut channel = |topic: &str| -> mcap::McapResult<u16> {
        let schema = CHANNELS.iter().find(|(t, _)| *t == topic).map_or("", |(_, s)| s);
        let id = ids.get(schema).copied().unwrap_or(0);
        writer.add_channel(id, topic, "json", &BTreeMap::new())
    };
    Ok(Channels {
        tf: channel("/tf")?,
        tf_static: channel("/tf_static")?,
        robot_description: channel("/robot_description")?,
        scene: channel("/scene")?,
        joints: channel("/joints")?,
        sensors: channel("/sensors")?,
        program: channel("/program")?,
        motion: channel("/motion")?,
        monitor: channel("/monitor")?,
        log: channel("/log")?,
    })
}

/// The workcell as Foxglove primitives, one entity per object in its own frame.
fn scene_update(world: &crate::world::World, frames: &[String]) -> serde_json::Value {
    use serde_json::json;
    let entities: Vec<serde_json::Value> = world
        .objects
        .iter()
        .zip(frames)
        .map(|(object, frame)| {
            let color = if object.fixed {
                json!({"r": 0.62, "g": 0.64, "b": 0.68, "a": 1.0})
            } else {
                json!({"r": 0.95, "g": 0.55, "b": 0.15, "a": 1.0})
            };
            let (mut cubes, mut cylinders, mut spheres, mut triangles) = (vec![], vec![], vec![], vec![]);
            for (local, shape) in &object.shapes {
                let t = local.translation.vector;
                let q = local.rotation.quaternion().coords;
                let pose = json!({
                    "position": {"x": t.x, "y": t.y, "z": t.z},
                    "orientation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w},
                });
                match shape {
                    Shape::Box { size } => cubes.push(json!({
                        "pose": pose, "size": {"x": size.x, "y": size.y, "z": size.z}, "color": color,
                    })),
                    Shape::Cylinder { radius, length } => cylinders.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length},
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": color,
                    })),
                    Shape::Capsule { radius, length } => cylinders.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length + 2.0 * radius},
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": color,
                    })),
                    Shape::Sphere { radius } => spheres.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 2.0 * radius}, "color": color,
                    })),
                    Shape::Mesh { mesh, .. } => {
                        let points: Vec<serde_json::Value> = mesh
                            .triangles
                            .iter()
                            .flat_map(|t| t.iter().map(|&i| mesh.vertices[i as usize]))
                            .map(|p| json!({"x": p.x, "y": p.y, "z": p.z}))
                            .collect();
                        triangles.push(json!({
                            "pose": pose, "points": points, "color": color, "colors": [], "indices": [],
                        }));
                    }
                }
            }
            json!({
                "timestamp": {"sec": 0, "nsec": 0},
                "frame_id": frame,
                "id": object.name,
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": true,
                "metadata": [
                    {"key": "fixed", "value": object.fixed.to_string()},
                    {"key": "mass_kg", "value": object.mass_kg.to_string()},
                ],
                "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": cylinders,
                "lines": [], "triangles": triangles, "texts": [], "models": [],
            })
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}
