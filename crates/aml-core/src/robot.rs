//! The interface through which AML drives a robot.
//!
//! The language checks and converts every robot call once, here and in
//! `builtins::robot`: joint lists, goal shapes, profiles and monitors are validated, relative
//! moves made absolute, and targets compared with each joint's travel (a `'LIMIT'` error
//! before anything moves). A [`Robot`] then only carries out well-formed requests: a
//! [`MoveRequest`] with absolute targets, a sensor read, a frame to solve.
//!
//! Units at this boundary are AML's: inches for prismatic joints and positions, degrees for
//! revolute joints, seconds, ounces-force. A simulator converts to SI on its own side.

use crate::diagnostics::{ErrorKind, RuntimeError};
use nalgebra::{Matrix3, Vector3};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

/// What a robot is made of, as the language needs to know it. The interpreter binds every
/// joint, group and sensor name here as a constant when the robot is attached.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotInfo {
    /// The robot's name, for messages.
    pub name: String,
    /// Joints in AML numbering: `joints[0]` is joint 1.
    pub joints: Vec<JointInfo>,
    /// Named groups of joint numbers (`XYZ`, `ARM`, ...).
    pub groups: Vec<(String, Vec<usize>)>,
    /// Sensors in the order [`Robot::read_sensor`] indexes them.
    pub sensors: Vec<SensorInfo>,
    /// The arms, in order (arm 1 first); a robot with one arm has one.
    pub arms: Vec<ArmInfo>,
}

/// One arm, as the language needs to know it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArmInfo {
    /// The joints (0-based) that place the arm's tool frame, in joint order: what
    /// `JOINTS(frame, arm)` gives values for and `ARMJOINTS(arm)` numbers.
    pub tool_joints: Vec<usize>,
}

/// Whether a joint moves along a line (inches) or turns (degrees).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Prismatic, or a gripper opening: inches.
    Linear,
    /// Revolute: degrees.
    Angular,
}

impl JointKind {
    /// The unit of positions: `in` or `deg`.
    pub fn unit(self) -> &'static str {
        match self {
            JointKind::Linear => "in",
            JointKind::Angular => "deg",
        }
    }
}

/// One joint: its name, kind, travel and default motion limits, in joint units.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    /// The name bound as a constant (`JX`, `GRIPPER`).
    pub name: String,
    /// Linear or angular.
    pub kind: JointKind,
    /// Lowest position (in or deg).
    pub min: f64,
    /// Highest position (in or deg).
    pub max: f64,
    /// Default top speed (in/s or deg/s).
    pub max_speed: f64,
    /// Default acceleration and deceleration (in/s² or deg/s²).
    pub max_accel: f64,
}

/// One sensor channel.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorInfo {
    /// The name bound as a constant (`SLP`, `FZ`, `J3`).
    pub name: String,
    /// Its unit, for display (`ozf`, `in`).
    pub unit: String,
    /// The wrist's axis it reads, when it is one of the wrist's force or torque channels:
    /// what `FORCE` may control.
    pub wrist: Option<WristAxis>,
    /// The arm (0-based) whose hand the sensor is on (0 for a joint's position sensor).
    pub arm: usize,
}

/// An axis of the wrist's force/torque sensor, in the tool frame: 0, 1, 2 for X, Y, Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WristAxis {
    /// The force along the axis (ozf).
    Force(usize),
    /// The torque about the axis (ozf*in).
    Torque(usize),
}

/// How one force-controlled axis of a compliant move yields, in the axis' units: ozf and
/// inches for a force axis, ozf*in and degrees for a torque axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compliance {
    /// The spring (ozf/in) pulling the axis back towards the move's path; 0 lets it go
    /// wherever the force takes it.
    pub stiffness: f64,
    /// The damping (ozf*s/in): the axis moves at (set-point - force) / damping.
    pub damping: f64,
    /// The axis' top speed (in/s), and its speed while it seeks contact.
    pub speed: Option<f64>,
}

/// A compliant move's force control (`FORCE`): these wrist axes of the force frame are held
/// at their set-points while the move's other axes follow its path.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceControl {
    /// Indices into [`RobotInfo::sensors`], each a wrist force or torque axis, no duplicates.
    pub sensors: Vec<usize>,
    /// The force (ozf) or torque (ozf*in) the hand is to apply along or about each axis, as
    /// its sensor reads it.
    pub setpoints: Vec<f64>,
    /// The force frame, whose axes the sensors name; `None`: the tool frame.
    pub frame: Option<Frame>,
    /// None (the robot's own), one for every axis, or one per axis.
    pub compliance: Vec<Compliance>,
}

impl ForceControl {
    /// The compliance the move gives the `i`th axis, when it gives one.
    pub fn compliance_of(&self, i: usize) -> Option<Compliance> {
        one_or_each(&self.compliance, i)
    }
}

/// The `i`th of settings given for none, for all at once (one), or for each.
fn one_or_each<T: Copy>(items: &[T], i: usize) -> Option<T> {
    match items {
        [] => None,
        [one] => Some(*one),
        each => each.get(i).copied(),
    }
}

/// A `FORCE` value: the control and the sensor names, for display.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceValue {
    /// What the move is to do.
    pub control: ForceControl,
    /// The axes' sensor names.
    pub names: Vec<String>,
}

impl ForceValue {
    /// How it displays: `FORCE(<'FZ', 'FX'>, <10, 0>)`, with its frame and compliance when
    /// it has them.
    pub fn describe(&self) -> String {
        use crate::value::format_real;
        let list = |items: Vec<String>| format!("<{}>", items.join(", "));
        let control = &self.control;
        let mut out = format!(
            "FORCE({}, {}",
            list(self.names.iter().map(|n| format!("'{n}'")).collect()),
            list(control.setpoints.iter().map(|v| format_real(*v)).collect())
        );
        if let Some(frame) = &control.frame {
            out.push_str(", ");
            out.push_str(&crate::builtins::frames::frame_value(frame).repr());
        }
        let one = |c: &Compliance| {
            let mut numbers = vec![format_real(c.stiffness), format_real(c.damping)];
            numbers.extend(c.speed.map(format_real));
            list(numbers)
        };
        match control.compliance.as_slice() {
            [] => {}
            [c] => out.push_str(&format!(", {}", one(c))),
            each => out.push_str(&format!(", {}", list(each.iter().map(one).collect()))),
        }
        out.push(')');
        out
    }
}

/// A tool frame: position (in) and rotation matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Position of the frame's origin in world coordinates (in).
    pub position: Vector3<f64>,
    /// Rotation matrix; columns are the frame's axes in world coordinates.
    pub rotation: Matrix3<f64>,
}

/// A way for a hand to hold an object (`GRASPS`): where its tool frame goes (the fingertips'
/// centre between the two faces, Z along the approach, Y along the jaw axis), how far apart
/// the fingers are there, and how good it is (0 to 1, higher better).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grasp {
    /// The tool frame at the grasp.
    pub frame: Frame,
    /// The faces' distance apart along the jaw axis (in): the opening the fingers close to.
    pub opening: f64,
    /// The grasp's score.
    pub score: f64,
    /// How far back along the approach (in) the fingertips are clear of the object, and an
    /// inch more: where a move onto the grasp starts.
    pub approach: f64,
}

/// A move's speed profile, in joint units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// Top speed (in/s or deg/s).
    pub speed: f64,
    /// Acceleration (in/s² or deg/s²).
    pub accel: f64,
    /// Deceleration (in/s² or deg/s²).
    pub decel: f64,
}

/// How a monitor tests its sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MonitorTest {
    /// Test 1: trips when a value leaves `[low, high]`.
    Outside,
    /// Test 2: trips when a value enters `[low, high]`.
    Inside,
}

/// What a monitor watches: sensor indices, the test and its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorSpec {
    /// Indices into [`RobotInfo::sensors`].
    pub sensors: Vec<usize>,
    /// The test.
    pub test: MonitorTest,
    /// Lower limit, in the sensors' unit.
    pub low: f64,
    /// Upper limit, in the sensors' unit.
    pub high: f64,
}

impl MonitorSpec {
    /// Whether a reading trips this monitor.
    pub fn trips(&self, value: f64) -> bool {
        let inside = value >= self.low && value <= self.high;
        match self.test {
            MonitorTest::Outside => !inside,
            MonitorTest::Inside => inside,
        }
    }
}

/// A validated move: absolute targets for some joints.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MoveRequest {
    /// Joint indices (0-based: joint 1 is 0), no duplicates.
    pub joints: Vec<usize>,
    /// Absolute targets, one per joint, within travel (in or deg).
    pub targets: Vec<f64>,
    /// Positions of the same joints the move passes through first, in order (a planned
    /// path's corners, `FREEMOVE`'s): the arm goes straight from each to the next in joint
    /// space, coming to rest at each, all joints synchronised on every segment.
    pub via: Vec<Vec<f64>>,
    /// The move's own profiles: none (the joints' own limits, scaled by `speed`), one for
    /// every joint (each in its own units), or one per joint of `joints`.
    pub profiles: Vec<Profile>,
    /// AL's duration: every joint synchronised to arrive this long after the start (s).
    pub duration: Option<f64>,
    /// The global `SPEED` fraction, 0 < speed ≤ 1.
    pub speed: f64,
    /// Monitors to check at every control tick; the first to trip stops the move.
    pub monitors: Vec<MonitorSpec>,
    /// Force control: a compliant move (`FORCE`).
    pub force: Option<ForceControl>,
}

impl MoveRequest {
    /// The profile of the `i`th joint of the move, when the move has its own.
    pub fn profile_of(&self, i: usize) -> Option<Profile> {
        one_or_each(&self.profiles, i)
    }
}

/// A monitor trip: which monitor, which sensor, and what it read when.
#[derive(Clone, Debug, PartialEq)]
pub struct Trip {
    /// Index into [`MoveRequest::monitors`].
    pub monitor: usize,
    /// Index into [`RobotInfo::sensors`].
    pub sensor: usize,
    /// The reading that tripped it.
    pub value: f64,
    /// Simulated time of the trip (s).
    pub time: f64,
    /// All joint positions at the trip (in or deg).
    pub positions: Vec<f64>,
}

/// How a move ended when it did not fail.
#[derive(Clone, Debug, PartialEq)]
pub enum MoveOutcome {
    /// The joints reached their targets.
    Done,
    /// A monitor tripped and the arm decelerated to a stop.
    Tripped(Trip),
}

/// A fault a robot reports for a request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotFault {
    /// A target outside travel (the core checks first; a robot may refine).
    #[error("joint {joint} target {target} is outside its travel {min} to {max}")]
    Limit {
        /// 1-based joint number.
        joint: usize,
        /// The refused target.
        target: f64,
        /// Lowest allowed.
        min: f64,
        /// Highest allowed.
        max: f64,
    },
    /// A protective stop: contact above the safety force during an unguarded move.
    #[error("the arm touched {} with {force:.1} ozf", bodies.join(" and "))]
    Collision {
        /// The links or objects involved.
        bodies: Vec<String>,
        /// The contact force that stopped it (ozf).
        force: f64,
    },
    /// No joint solution for the frame.
    #[error("no joint solution reaches the frame: {reason}")]
    Reach {
        /// Why not.
        reason: String,
    },
    /// A move asked to take less time than its joints' limits allow.
    #[error(
        "the move cannot be made in {} s: at its joints' limits it takes at least {} s ({slowest} is the slowest)",
        crate::value::format_real(*asked),
        crate::value::format_real(*least_ms as f64 / 1000.0)
    )]
    Duration {
        /// The duration asked for (s).
        asked: f64,
        /// The least it can take, in whole milliseconds up.
        least_ms: u64,
        /// The joint that alone takes longest.
        slowest: String,
    },
    /// No collision-free path (`FREEMOVE`): the start or the goal is not clear, or the
    /// planner found none within its limit.
    #[error("{0}")]
    NoPath(String),
    /// The stop flag was raised during the motion; the arm has decelerated to a stop.
    #[error("the motion was stopped")]
    Stopped,
    /// Anything else.
    #[error("{0}")]
    Other(String),
}

impl RobotFault {
    /// The runtime error AML code sees for this fault.
    pub fn into_runtime_error(self, stop: &StopFlag) -> RuntimeError {
        let kind = match &self {
            RobotFault::Limit { .. } | RobotFault::Duration { .. } => ErrorKind::Limit,
            RobotFault::Collision { .. } => ErrorKind::Collision,
            RobotFault::Reach { .. } => ErrorKind::Reach,
            RobotFault::NoPath(_) => ErrorKind::NoPath,
            RobotFault::Stopped => return stop.error(),
            RobotFault::Other(_) => ErrorKind::Robot,
        };
        RuntimeError::new(kind, self.to_string())
    }
}

/// A robot the language can drive: the simulator, or a test double.
///
/// Every call is synchronous. Long calls ([`Robot::execute_move`], [`Robot::delay`]) must
/// poll `stop` at least every control tick and, when it is set, bring the arm to a
/// controlled stop and return [`RobotFault::Stopped`].
pub trait Robot: Send {
    /// The joints, groups and sensors.
    fn info(&self) -> &RobotInfo;
    /// All joint positions (in or deg), in joint order.
    fn positions(&self) -> Vec<f64>;
    /// The current reading of sensor `index`.
    fn read_sensor(&self, index: usize) -> f64;
    /// The tool frame of arm `arm` (0-based, one of [`RobotInfo::arms`]) in world coordinates.
    fn tool_frame(&self, arm: usize) -> Frame;
    /// Values for arm `arm`'s tool joints ([`ArmInfo::tool_joints`]) that put its tool at
    /// `frame`, or a `Reach` fault.
    fn solve(&self, arm: usize, frame: &Frame) -> Result<Vec<f64>, RobotFault>;
    /// Carries out a validated move.
    fn execute_move(&mut self, request: &MoveRequest, stop: &StopFlag) -> Result<MoveOutcome, RobotFault>;
    /// A path for `joints` from where they are now to `targets` (within travel), keeping the
    /// robot, its gripper and what it holds clear of the world as it is now by a margin (the
    /// robot's own): the corners a move passes through on the way ([`MoveRequest::via`]),
    /// none when the straight move is clear, or a `NoPath` fault. It polls `stop`.
    fn plan_path(&mut self, joints: &[usize], targets: &[f64], stop: &StopFlag) -> Result<Vec<Vec<f64>>, RobotFault> {
        let _ = (joints, targets, stop);
        Err(RobotFault::Other(format!("{} has no model of its world to plan a path in", self.info().name)))
    }
    /// The ways arm `arm`'s hand can grasp the object `name` where it stands, best first.
    fn grasps(&self, arm: usize, name: &str) -> Result<Vec<Grasp>, RobotFault> {
        let _ = arm;
        Err(RobotFault::Other(format!("{} has no model of its world to plan a grasp of '{name}' in", self.info().name)))
    }
    /// The world's objects in order: each name, and whether it is fixed to the world.
    fn objects(&self) -> Vec<(String, bool)> {
        Vec::new()
    }
    /// The box round the object `name` where it stands now: its least and greatest corners
    /// (in, world coordinates).
    fn bounds(&self, name: &str) -> Result<(Vector3<f64>, Vector3<f64>), RobotFault> {
        Err(RobotFault::Other(format!("{} has no model of its world to find '{name}' in", self.info().name)))
    }
    /// Lets `seconds` of simulated time pass with the arm holding still.
    fn delay(&mut self, seconds: f64, stop: &StopFlag) -> Result<(), RobotFault>;
    /// Simulated seconds since the start.
    fn time(&self) -> f64;
    /// Where a named object of the world is: a simulated vision sensor (`LOCATE`).
    fn locate(&self, name: &str) -> Result<Frame, RobotFault> {
        Err(RobotFault::Other(format!("{} has no vision sensor to locate '{name}'", self.info().name)))
    }
    /// Attaches the frame `name` to `to` (an object of the world, `'HAND'` or `'TOOL'`) at
    /// `offset` in its frame, replacing any frame of that name (AL's `AFFIX ... RIGIDLY`).
    fn affix(&mut self, name: &str, to: &str, offset: &Frame) -> Result<(), RobotFault> {
        let _ = (name, to, offset);
        Err(RobotFault::Other(format!("{} has no affixed frames", self.info().name)))
    }
    /// Detaches the frame `name` (AL's `UNFIX`).
    fn unfix(&mut self, name: &str) -> Result<(), RobotFault> {
        Err(RobotFault::Other(format!("there is no affixed frame '{name}'")))
    }
    /// Where the affixed frame `name` is now, and what it is attached to.
    fn where_frame(&self, name: &str) -> Result<Affixed, RobotFault> {
        Err(RobotFault::Other(format!("there is no affixed frame '{name}'")))
    }
    /// A move to `goals` (as given, absolute or relative) of `joints` was refused before any
    /// motion (`'LIMIT'`), with this message. For a recorder; nothing to do by default.
    fn move_refused(&mut self, joints: &[usize], goals: &[f64], message: &str) {
        let _ = (joints, goals, message);
    }
    /// Starts a validated move that runs beside others (a `COBEGIN` branch's): it is
    /// checked and started now, and runs a tick at each [`Robot::advance`]. Its joints are
    /// none another running move commands (the interpreter sees to that).
    fn start_move(&mut self, request: &MoveRequest) -> Result<Started, RobotFault> {
        let _ = request;
        Err(RobotFault::Other(format!("{} runs one move at a time: it cannot move in COBEGIN", self.info().name)))
    }
    /// One control tick ([`Robot::tick_seconds`]) of every move started with
    /// [`Robot::start_move`] and not yet ended, or of the arm holding still when there are
    /// none: the moves that ended in it, in the order they started, with their outcomes.
    /// It polls `stop` as a move does (every running move then stops).
    fn advance(&mut self, stop: &StopFlag) -> Vec<(usize, Result<MoveOutcome, RobotFault>)> {
        let _ = self.delay(self.tick_seconds(), stop);
        Vec::new()
    }
    /// Brings the running move `id` to a stop at its deceleration limit: it ends with
    /// [`RobotFault::Stopped`] at a later [`Robot::advance`].
    fn halt_move(&mut self, id: usize) {
        let _ = id;
    }
    /// The simulated seconds one [`Robot::advance`] lets pass.
    fn tick_seconds(&self) -> f64 {
        0.001
    }
}

/// What [`Robot::start_move`] did with a move.
#[derive(Clone, Debug, PartialEq)]
pub enum Started {
    /// It runs, with this number, at each [`Robot::advance`] until it ends.
    Running(usize),
    /// It needed no tick (it was there already) and is over.
    Ended(MoveOutcome),
}

/// An affixed frame as it is now.
#[derive(Clone, Debug, PartialEq)]
pub struct Affixed {
    /// Where it is (world, in).
    pub frame: Frame,
    /// What it is attached to: an object's name, `HAND` or `TOOL`.
    pub to: String,
    /// Whether it moves with a hand: attached to a hand, a tool or a part held.
    pub with_hand: bool,
    /// The arm (0-based) whose hand it moves with, when it does.
    pub arm: usize,
}

/// Why a run is being stopped from outside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The user pressed Ctrl-C.
    Interrupt,
    /// The wall-time limit passed.
    Timeout,
    /// The process was told to end (SIGTERM, SIGHUP): stopped like an interrupt.
    Terminate,
}

/// A flag another thread (a Ctrl-C handler, a timer) raises to stop a running program.
/// The evaluator polls it in every loop and call; robots poll it every control tick.
#[derive(Clone, Debug, Default)]
pub struct StopFlag(Arc<AtomicU8>);

impl StopFlag {
    /// Asks the run to stop for `reason` (the first reason given wins).
    pub fn request(&self, reason: StopReason) {
        let code = match reason {
            StopReason::Interrupt => 1,
            StopReason::Timeout => 2,
            StopReason::Terminate => 3,
        };
        let _ = self.0.compare_exchange(0, code, Ordering::SeqCst, Ordering::SeqCst);
    }

    /// Whether a stop was requested.
    #[inline]
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed) != 0
    }

    /// The reason, if a stop was requested.
    pub fn reason(&self) -> Option<StopReason> {
        match self.0.load(Ordering::SeqCst) {
            1 => Some(StopReason::Interrupt),
            2 => Some(StopReason::Timeout),
            3 => Some(StopReason::Terminate),
            _ => None,
        }
    }

    /// Clears the flag (the REPL does this before running the next statement).
    pub fn clear(&self) {
        self.0.store(0, Ordering::SeqCst);
    }

    /// The (uncatchable) error for the requested stop.
    pub fn error(&self) -> RuntimeError {
        match self.reason() {
            Some(StopReason::Timeout) => RuntimeError::new(ErrorKind::Timeout, "the run passed its time limit"),
            Some(StopReason::Terminate) => RuntimeError::new(ErrorKind::Interrupt, "the process was told to end"),
            _ => RuntimeError::new(ErrorKind::Interrupt, "stopped by the user"),
        }
    }
}

/// The state of a monitor value: what it watches and its last trip.
#[derive(Debug)]
struct MonitorState {
    spec: MonitorSpec,
    /// Sensor names, for display.
    sensor_names: Vec<String>,
    tripped: bool,
    last_trip: Option<Trip>,
}

/// A monitor as an AML value: shared, so every copy of the value sees its trips.
#[derive(Clone, Debug)]
pub struct MonitorHandle(Arc<Mutex<MonitorState>>);

impl MonitorHandle {
    /// A new, untripped monitor.
    pub fn new(spec: MonitorSpec, sensor_names: Vec<String>) -> MonitorHandle {
        MonitorHandle(Arc::new(Mutex::new(MonitorState { spec, sensor_names, tripped: false, last_trip: None })))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, MonitorState> {
        // A poisoned lock only means another thread panicked mid-update of plain data.
        self.0.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// What it watches.
    pub fn spec(&self) -> MonitorSpec {
        self.lock().spec.clone()
    }

    /// Whether it tripped during the latest move that used it.
    pub fn tripped(&self) -> bool {
        self.lock().tripped
    }

    /// Its trip during the latest move that used it, if it tripped then.
    pub fn last_trip(&self) -> Option<Trip> {
        self.lock().last_trip.clone()
    }

    /// The sensor names it watches.
    pub fn sensor_names(&self) -> Vec<String> {
        self.lock().sensor_names.clone()
    }

    /// Called when a move it guards starts: what it says from now on is about this move
    /// ([`MonitorHandle::tripped`] and [`MonitorHandle::last_trip`] agree).
    pub(crate) fn arm(&self) {
        let mut state = self.lock();
        state.tripped = false;
        state.last_trip = None;
    }

    /// Called when it tripped.
    pub(crate) fn record_trip(&self, trip: Trip) {
        let mut state = self.lock();
        state.tripped = true;
        state.last_trip = Some(trip);
    }

    /// Identity comparison.
    pub fn same(&self, other: &MonitorHandle) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// How it displays: `MONITOR(<'SLP', 'SRP'>, 1, 0, 16)`.
    pub fn describe(&self) -> String {
        let state = self.lock();
        let names: Vec<String> = state.sensor_names.iter().map(|n| format!("'{n}'")).collect();
        let test = match state.spec.test {
            MonitorTest::Outside => 1,
            MonitorTest::Inside => 2,
        };
        format!(
            "MONITOR(<{}>, {}, {}, {})",
            names.join(", "),
            test,
            crate::value::format_real(state.spec.low),
            crate::value::format_real(state.spec.high)
        )
    }
}
