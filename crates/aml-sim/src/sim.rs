//! The simulated robot: a [`RobotModel`] in a [`World`] on the [`Physics`], driven tick by
//! tick through [`aml_core::robot::Robot`].
//!
//! Every control tick (1 ms of simulated time) the arm's links are put where the move's
//! trajectory says (the arm is an industrial servo, held rigidly on its path), the physics
//! steps, and every sensor is computed from what the robot side touches:
//!
//! - finger sensors from the contacts on each finger link: pinch along the finger's opening
//!   direction (positive when something squeezes the finger outwards), tip along the tool
//!   axis (positive when the fingertip is pressed onto something), side across both;
//! - the wrist force and torque from every contact on the hand, its fingers and the part it
//!   holds (the part's weight included), as the force the hand applies to the outside, in the
//!   tool frame, torques about the tool point: pressing the tool down onto the table reads
//!   positive `FZ`;
//! - the LED beam by a ray between the fingertips, 0.2 in up from their ends;
//! - joint positions from the commanded positions (the servo follows exactly).
//!
//! Against fixed geometry (or the held part) a contact's force is its overlap depth times
//! the robot's contact stiffness; against a free object it is the solver's impulse.
//!
//! **Grasping.** When both fingers squeeze the same free object, the hand holds it: the
//! object then moves rigidly with the tool. It stays held while both fingers press on it
//! and their friction can carry its weight and inertia (μ·(pinch left + pinch right) ≥
//! m·|a − g|); when the fingers open, or the grip is too weak for the motion, it becomes free
//! again with the hand's velocity, and falls and settles.
//!
//! **Stopping.** A monitor trip or an interrupt stops the arm along its path at each joint's
//! maximum deceleration (the companion file's), whatever the move's profile said.
//!
//! **Protective stop.** During a move, and while it stops after one of its monitors tripped,
//! a contact force above the safety force that is still growing halts the arm where it is and
//! the move fails with `'COLLISION'` naming the two bodies. (A guarded move fast enough that
//! its stop presses beyond the safety force is a collision: the stop cannot be shorter.)
//!
//! **Observers.** Whoever watches the run (a trace, a live view) is a [`SimObserver`] the
//! simulation calls at the end of every tick and at every [`SimEvent`]; the simulation knows
//! none of their types.

use crate::description::{Axis, Finger, M_PER_IN, RobotModel, SensorKind};
use crate::kinematics;
use crate::observe::{HostEvent, Observers, SimEvent, SimObserver, SimState};
use crate::physics::{Body, Physics, PhysicsError, PhysicsParams, RobotContact};
use crate::world::World;
use aml_core::robot::{Frame, RobotFault, RobotInfo, StopFlag};
use nalgebra::{Isometry3, Vector3};

mod compliance;
mod faults;
mod frames;
mod grasps;
mod motion;
mod planning;
mod robot;
use compliance::ForceLoop;
pub use planning::{FreeSpace, Planned};
pub use robot::{SimRobot, panic_message};

/// Newtons in one ounce-force.
pub const N_PER_OZF: f64 = 0.278_013_850_953_781_2;

/// How a simulation is set up.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SimOptions {
    /// Seeds the sensor noise (only used when the robot's companion file sets noise).
    pub seed: u64,
    /// The physics step and gravity.
    pub physics: PhysicsParams,
    /// The protective stop's tuning.
    pub safety: SafetyParams,
}

/// How the protective stop tells a collision from a contact the program meant.
#[derive(Clone, Debug, PartialEq)]
pub struct SafetyParams {
    /// How much harder than at the start of a move a contact must press to count as a
    /// collision once it is above the robot's safety force (ozf). Forces already there when
    /// a move starts (a grip, a contact a guarded move left pressed) are not a collision; one
    /// ounce more than that is well above the contact's tick-to-tick jitter. Default 1.0.
    pub pressing_harder_ozf: f64,
}

impl Default for SafetyParams {
    fn default() -> SafetyParams {
        SafetyParams { pressing_harder_ozf: 1.0 }
    }
}

/// What a sensor channel is computed from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    /// A finger link's.
    Pinch(usize),
    /// A finger link's, on an arm.
    Tip(usize, usize),
    Side(usize, usize),
    /// An arm's.
    Beam(usize),
    /// An axis of an arm's wrist.
    Force(usize, usize),
    Torque(usize, usize),
    Joint(usize),
}

/// Mixed into the seed for the camera's noise stream.
const VISION_STREAM: u64 = 0x5649_5349_4F4E_0001;

/// A small, seeded, portable random generator (SplitMix64) with Gaussian samples.
#[derive(Clone, Debug)]
struct Noise(u64);

impl Noise {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform sample in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// A standard normal sample (Box–Muller).
    fn gaussian(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The state as observers see it, built from the fields themselves, so that the observers (a
/// field too) can be borrowed mutably beside it.
macro_rules! observed_state {
    ($sim:expr) => {
        SimState {
            ticks: $sim.ticks,
            dt_s: $sim.options.physics.dt_s,
            positions: &$sim.positions,
            readings: &$sim.readings,
            link_poses: &$sim.link_poses,
            physics: &$sim.physics,
            held: &$sim.held,
        }
    };
}

/// An arm's wrist at a tick: its tool's Z axis (world), and the force (ozf) and the torque
/// about the tool point (ozf*in) it feels, in its tool frame.
#[derive(Clone, Copy, Debug, Default)]
struct Wrist {
    tool_z: Vector3<f64>,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// A part a hand holds: which object, its pose in the tool frame, and whose hand.
#[derive(Clone, Debug)]
pub(crate) struct Held {
    pub(crate) object: usize,
    in_tool: Isometry3<f64>,
    pub(crate) arm: usize,
}

/// The whole simulated cell. Use it through [`SimRobot`].
#[derive(Debug)]
pub struct Sim {
    model: RobotModel,
    world: World,
    options: SimOptions,
    info: RobotInfo,
    physics: Physics,
    sources: Vec<Source>,
    /// Each arm's wrist at the last tick (a buffer `sense` refills).
    wrists: Vec<Wrist>,
    stiffness_n_per_m: f64,
    safety_force_ozf: f64,
    positions: Vec<f64>,
    readings: Vec<f64>,
    contacts: Vec<RobotContact>,
    /// The parts the hands hold, at most one per hand, in the order taken.
    held: Vec<Held>,
    /// Each arm's tool position at the last three ticks (m), oldest first, for its velocity
    /// and acceleration.
    tool_history: Vec<[Vector3<f64>; 3]>,
    noise: Noise,
    /// The camera's noise, a stream of its own.
    vision_noise: Noise,
    ticks: u64,
    /// Every link's world pose at this tick (m).
    link_poses: Vec<Isometry3<f64>>,
    /// Whoever watches the run.
    observers: Observers,
    /// The affixed frames.
    frames: Vec<frames::AffixedFrame>,
    /// Grasps made in the run so far.
    grasps: u32,
    /// Where each of the world's faults stands.
    fault_states: Vec<faults::FaultState>,
    /// The moves started to run beside each other (`Robot::start_move`), in the order they
    /// were started.
    running: Vec<motion::Running>,
    /// The number the next move started that way takes.
    next_move: usize,
}

impl Sim {
    /// Builds the cell with the arm at its home position.
    pub fn new(model: &RobotModel, world: &World, options: &SimOptions) -> Result<Sim, PhysicsError> {
        let physics = Physics::new(model, world, &model.home, &options.physics)?;
        let sources = model
            .sensors
            .iter()
            .map(|spec| {
                // The description checked that finger sensors have a finger and a gripper, and
                // wrist sensors an axis.
                let arm = spec.arm;
                let finger = || match (spec.finger, &model.arms[arm].gripper) {
                    (Some(Finger::Right), Some(g)) => g.right_finger,
                    (_, Some(g)) => g.left_finger,
                    (_, None) => model.arms[arm].tool_link,
                };
                let axis = spec.axis.map_or(0, Axis::index);
                match spec.kind {
                    SensorKind::Pinch => Source::Pinch(finger()),
                    SensorKind::Tip => Source::Tip(finger(), arm),
                    SensorKind::Side => Source::Side(finger(), arm),
                    SensorKind::Beam => Source::Beam(arm),
                    SensorKind::WristForce => Source::Force(axis, arm),
                    SensorKind::WristTorque => Source::Torque(axis, arm),
                    SensorKind::Joint => Source::Joint(spec.joint.unwrap_or(0)),
                }
            })
            .collect();
        let link_poses = kinematics::link_poses(model, &model.urdf_positions(&model.home));
        let tool_history = model
            .arms
            .iter()
            .map(|arm| {
                let tool = link_poses[arm.tool_link].translation.vector;
                [tool, tool, tool]
            })
            .collect();
        let mut sim = Sim {
            model: model.clone(),
            world: world.clone(),
            options: options.clone(),
            info: model.info(),
            physics,
            sources,
            wrists: Vec::new(),
            stiffness_n_per_m: model.contact_stiffness_ozf_per_in * N_PER_OZF / M_PER_IN,
            safety_force_ozf: model.safety_force_ozf,
            positions: model.home.clone(),
            readings: vec![0.0; model.sensors.len()],
            contacts: Vec::new(),
            held: Vec::new(),
            tool_history,
            noise: Noise(options.seed),
            vision_noise: Noise(options.seed ^ VISION_STREAM),
            ticks: 0,
            link_poses,
            observers: Observers::default(),
            frames: frames::world_frames(world),
            grasps: 0,
            fault_states: vec![faults::FaultState::default(); world.faults.len()],
            running: Vec::new(),
            next_move: 0,
        };
        sim.sense();
        Ok(sim)
    }

    /// Puts the robot and every object back where they started, time back to 0. The
    /// observers stay and are told ([`SimEvent::Restarted`]).
    pub fn reset(&mut self) -> Result<(), PhysicsError> {
        let mut fresh = Sim::new(&self.model, &self.world, &self.options)?;
        fresh.observers = std::mem::take(&mut self.observers);
        *self = fresh;
        self.notify(&SimEvent::Restarted);
        Ok(())
    }

    /// The state now, as observers see it.
    pub fn state(&self) -> SimState<'_> {
        observed_state!(self)
    }

    /// Adds an observer; it is called after those already there.
    pub fn add_observer(&mut self, observer: Box<dyn SimObserver>) {
        self.observers.0.push(observer);
    }

    /// Takes out the first observer of type `T`.
    pub fn remove_observer<T: SimObserver>(&mut self) -> Option<Box<T>> {
        self.observers.remove::<T>()
    }

    /// Whether anyone is watching.
    pub fn is_observed(&self) -> bool {
        !self.observers.is_empty()
    }

    /// Tells every observer what the host reports (a statement, output, an error, a source).
    pub fn host_event(&mut self, event: HostEvent<'_>) {
        self.notify(&SimEvent::Host(event));
    }

    /// Tells every observer of `event`, with the state now.
    fn notify(&mut self, event: &SimEvent<'_>) {
        if self.observers.is_empty() {
            return;
        }
        let state = observed_state!(self);
        self.observers.event(&state, event);
    }

    /// How the simulation was set up.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// Every link's world pose at this tick (m), in [`RobotModel::links`] order.
    pub fn link_poses(&self) -> &[Isometry3<f64>] {
        &self.link_poses
    }

    /// An object's pose by its index in the world (m).
    pub fn object_pose_at(&self, index: usize) -> Option<Isometry3<f64>> {
        self.physics.object_pose(index)
    }

    /// The robot description.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The world as loaded.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The language's view of the robot.
    pub fn info(&self) -> &RobotInfo {
        &self.info
    }

    /// Joint positions (in, deg).
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The latest reading of every sensor, in [`RobotInfo::sensors`] order.
    pub fn readings(&self) -> &[f64] {
        &self.readings
    }

    /// Control ticks since the start.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Simulated seconds since the start.
    pub fn time(&self) -> f64 {
        self.physics.time_s()
    }

    /// The contacts on the robot side at the last tick.
    pub fn contacts(&self) -> &[RobotContact] {
        &self.contacts
    }

    /// The name of a body.
    pub fn body_name(&self, body: Body) -> &str {
        self.physics.body_name(body)
    }

    /// The object a hand holds, by name (of several, the lowest-numbered arm's).
    pub fn held_object(&self) -> Option<&str> {
        self.holding_arm().and_then(|arm| self.held_by(arm))
    }

    /// The arm (0-based) whose hand holds a part, if one does (of several, the lowest).
    pub fn holding_arm(&self) -> Option<usize> {
        self.held.iter().map(|h| h.arm).min()
    }

    /// The object arm `arm`'s hand holds, by name.
    pub fn held_by(&self, arm: usize) -> Option<&str> {
        self.held.iter().find(|h| h.arm == arm).map(|h| self.physics.body_name(Body::Object(h.object)))
    }

    /// Every object's name and current pose (m).
    pub fn object_poses(&self) -> Vec<(String, Isometry3<f64>)> {
        self.world
            .objects
            .iter()
            .enumerate()
            .filter_map(|(idx, o)| self.physics.object_pose(idx).map(|pose| (o.name.clone(), pose)))
            .collect()
    }

    /// One object's current pose (m).
    pub fn object_pose(&self, name: &str) -> Option<Isometry3<f64>> {
        let idx = self.world.objects.iter().position(|o| o.name.eq_ignore_ascii_case(name))?;
        self.physics.object_pose(idx)
    }

    /// One object's pose as the world's camera sees it (`LOCATE`): the true pose with the
    /// world's vision noise, drawn from its own seeded stream so that looking does not
    /// change what the sensors read.
    pub fn locate(&mut self, name: &str) -> Option<Isometry3<f64>> {
        let pose = self.object_pose(name)?;
        let vision = self.world.vision;
        if vision.position_noise == 0.0 && vision.rotation_noise == 0.0 {
            return Some(pose);
        }
        let mut draw = |sigma: f64| Vector3::new(0.0, 0.0, 0.0).map(|_| sigma * self.vision_noise.gaussian());
        let shift = draw(vision.position_noise);
        let turn = draw(vision.rotation_noise);
        let rotation = nalgebra::UnitQuaternion::from_scaled_axis(turn) * pose.rotation;
        Some(Isometry3::from_parts((pose.translation.vector + shift).into(), rotation))
    }

    /// Arm `arm`'s tool frame (in).
    pub fn tool_frame(&self, arm: usize) -> Frame {
        kinematics::tool_frame(&self.model, arm, &self.positions)
    }

    /// Advances one control tick with the joints commanded to `targets`.
    pub fn tick(&mut self, targets: &[f64]) {
        self.positions.copy_from_slice(targets);
        let poses = self.physics.command(&self.positions);
        for held in &self.held {
            self.physics.move_held(held.object, &(poses[self.model.arms[held.arm].tool_link] * held.in_tool));
        }
        self.physics.step();
        self.ticks += 1;
        for (arm, history) in self.model.arms.iter().zip(&mut self.tool_history) {
            *history = [history[1], history[2], poses[arm.tool_link].translation.vector];
        }
        self.link_poses = poses;
        self.sense();
        self.update_grasp();
        self.inject_faults();
        if !self.observers.is_empty() {
            let state = observed_state!(self);
            self.observers.tick(&state);
        }
    }

    /// Lets time pass with the arm still.
    pub fn hold_still(&mut self) {
        let positions = self.positions.clone();
        self.tick(&positions);
    }

    fn sense(&mut self) {
        self.contacts = self.physics.robot_contacts(self.stiffness_n_per_m);
        let poses = std::mem::take(&mut self.link_poses);
        // Each arm's tool axis and wrist, in a buffer kept from tick to tick.
        let mut wrists = std::mem::take(&mut self.wrists);
        wrists.clear();
        wrists.extend((0..self.model.arms.len()).map(|arm| self.wrist(arm, &poses)));
        for (idx, source) in self.sources.iter().enumerate() {
            let value = match *source {
                Source::Pinch(link) => self.finger_force(link, &poses, None),
                Source::Tip(link, arm) => self.finger_force(link, &poses, Some((wrists[arm].tool_z, true))),
                Source::Side(link, arm) => self.finger_force(link, &poses, Some((wrists[arm].tool_z, false))),
                Source::Beam(arm) => f64::from(self.beam_broken(arm, &poses)),
                Source::Force(axis, arm) => wrists[arm].force[axis],
                Source::Torque(axis, arm) => wrists[arm].torque[axis],
                Source::Joint(joint) => self.positions.get(joint).copied().unwrap_or(0.0),
            };
            let spec = &self.model.sensors[idx];
            let sigma = spec.noise_in_reading_unit;
            let noisy = if sigma > 0.0 { value + sigma * self.noise.gaussian() } else { value };
            self.readings[idx] = noisy + spec.bias_in_reading_unit;
        }
        self.wrists = wrists;
        self.link_poses = poses;
    }

    /// What arm `arm`'s hand and the part it holds feel from outside, as the hand applies it.
    #[inline]
    fn wrist(&self, arm: usize, poses: &[Isometry3<f64>]) -> Wrist {
        let tool = poses[self.model.arms[arm].tool_link];
        let hand = &self.model.arms[arm].hand;
        let held = self.held.iter().find(|h| h.arm == arm).map(|h| h.object);
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let origin = tool.translation.vector;
        for contact in &self.contacts {
            let on_hand = match contact.robot {
                Body::Link(i) => hand.get(i).copied().unwrap_or(false),
                Body::Object(i) => Some(i) == held,
            };
            let on_held = matches!(contact.other, Body::Object(i) if Some(i) == held);
            let other_arm = matches!(contact.robot, Body::Link(i) if !self.model.arms[arm].links[i]);
            if on_hand && !on_held {
                force -= contact.force_n;
                torque -= (contact.point_m - origin).cross(&contact.force_n);
            } else if on_held && other_arm {
                // Another arm's fingers on the part this hand holds: what they feel, the part
                // (and so this hand) feels the other way.
                force += contact.force_n;
                torque += (contact.point_m - origin).cross(&contact.force_n);
            }
        }
        if let Some(idx) = held {
            let weight = Vector3::new(0.0, 0.0, -self.options.physics.gravity_m_s2 * self.physics.object_mass(idx));
            let at = self.physics.object_pose(idx).map_or(origin, |p| p.translation.vector);
            force -= weight;
            torque -= (at - origin).cross(&weight);
        }
        Wrist {
            tool_z: tool.rotation * Vector3::z(),
            force: tool.rotation.inverse() * force / N_PER_OZF,
            torque: tool.rotation.inverse() * torque / N_PER_OZF / M_PER_IN,
        }
    }

    /// What a finger feels (ozf): its pinch, or with `Some((tool_z, tip))` its tip or side
    /// force by its arm's tool axis.
    #[inline]
    fn finger_force(&self, link: usize, poses: &[Isometry3<f64>], along: Option<(Vector3<f64>, bool)>) -> f64 {
        let outward = self.finger_outward(link, poses);
        let direction = match along {
            None => outward,
            Some((tool_z, true)) => -tool_z,
            Some((tool_z, false)) => tool_z.cross(&outward),
        };
        let total: Vector3<f64> = self.contacts.iter().filter(|c| c.robot == Body::Link(link)).map(|c| c.force_n).sum();
        total.dot(&direction) / N_PER_OZF
    }

    /// The direction a finger moves as the gripper opens (world).
    fn finger_outward(&self, link: usize, poses: &[Isometry3<f64>]) -> Vector3<f64> {
        match self.model.joints.iter().find(|j| j.child == link) {
            Some(joint) => {
                let sign = joint.mimic.map_or(1.0, |(_, multiplier, _)| multiplier.signum());
                poses[link].rotation * joint.axis.into_inner() * sign
            }
            None => Vector3::zeros(),
        }
    }

    fn beam_broken(&self, arm: usize, poses: &[Isometry3<f64>]) -> bool {
        let Some(gripper) = &self.model.arms[arm].gripper else { return false };
        let tool = poses[self.model.arms[arm].tool_link];
        let tool_z = tool.rotation * Vector3::z();
        let origin = tool.translation.vector;
        let tip = |link: usize| {
            let offset = poses[link].translation.vector - origin;
            origin + offset - tool_z * offset.dot(&tool_z) - tool_z * (gripper.beam_height_in * M_PER_IN)
        };
        let (left, right) = (tip(gripper.left_finger), tip(gripper.right_finger));
        self.physics.segment_hits(&left, &right).is_some()
    }

    /// The pinch each finger of arm `arm` feels from an object (N, positive when squeezing).
    fn pinch_on(&self, arm: usize, object: usize) -> (f64, f64) {
        let Some(gripper) = &self.model.arms[arm].gripper else { return (0.0, 0.0) };
        let squeeze = |link: usize| {
            let outward = self.finger_outward(link, &self.link_poses);
            self.contacts
                .iter()
                .filter(|c| c.robot == Body::Link(link) && c.other == Body::Object(object))
                .map(|c| c.force_n.dot(&outward))
                .sum::<f64>()
        };
        (squeeze(gripper.left_finger), squeeze(gripper.right_finger))
    }

    /// Lets go of a part its hand no longer holds, hands a part over, and takes hold of a part
    /// a free hand squeezes. When the arm holding a part lets go while another arm's hand,
    /// holding nothing, squeezes it as a grasp does, that hand holds it from then on (it never
    /// falls between); while both squeeze it, it moves with the hand that took it first.
    fn update_grasp(&mut self) {
        let dt = self.options.physics.dt_s;
        let tool = |sim: &Sim, arm: usize| sim.link_poses[sim.model.arms[arm].tool_link];
        // A hand that lets go takes hold of nothing until the next tick.
        let mut let_go = Vec::new();
        let mut index = 0;
        while index < self.held.len() {
            let (object, arm) = (self.held[index].object, self.held[index].arm);
            let (left, right) = self.pinch_on(arm, object);
            let [a, b, c] = self.tool_history[arm];
            let velocity = (c - b) / dt;
            let accel = (c - 2.0 * b + a) / (dt * dt);
            let friction = self.physics.object_friction(object);
            // What the fingers must carry: the part's weight and its acceleration with the
            // hand (from the tool's last three positions).
            let gravity = Vector3::new(0.0, 0.0, -self.options.physics.gravity_m_s2);
            let needed = self.physics.object_mass(object) * (accel - gravity).norm();
            if left > 0.0 && right > 0.0 && friction * (left + right) >= needed {
                index += 1;
                continue;
            }
            let free_hand = |sim: &Sim, other: usize| other != arm && sim.held.iter().all(|h| h.arm != other);
            let taker =
                (0..self.model.arms.len()).find(|&other| free_hand(self, other) && self.grasps_it(other, object));
            match (taker, self.physics.object_pose(object)) {
                (Some(taker), Some(pose)) => {
                    let in_tool = tool(self, taker).inverse() * pose;
                    self.held[index] = Held { object, in_tool, arm: taker };
                    index += 1;
                }
                _ => {
                    self.physics.release(object, &velocity);
                    self.held.remove(index);
                    let_go.push(arm);
                    self.fault_grasp_ended();
                }
            }
        }
        for arm in 0..self.model.arms.len() {
            if let_go.contains(&arm) || self.held.iter().any(|h| h.arm == arm) {
                continue;
            }
            let candidates: Vec<usize> = self
                .contacts
                .iter()
                .filter_map(|c| match c.other {
                    Body::Object(i)
                        if self.physics.is_free(i) && !self.physics.is_held(i) && !self.physics.is_slipping(i) =>
                    {
                        Some(i)
                    }
                    _ => None,
                })
                .collect();
            for object in candidates {
                if self.grasps_it(arm, object) {
                    if let Some(pose) = self.physics.object_pose(object) {
                        self.physics.hold(object);
                        self.held.push(Held { object, in_tool: tool(self, arm).inverse() * pose, arm });
                        self.grasps += 1;
                        self.fault_grasp_made(self.grasps);
                    }
                    break;
                }
            }
        }
    }

    /// Whether both fingers of arm `arm` squeeze `object` as hard as taking hold needs.
    fn grasps_it(&self, arm: usize, object: usize) -> bool {
        let Some(grasp_pinch_ozf) = self.model.arms[arm].gripper.as_ref().map(|g| g.grasp_pinch_ozf) else {
            return false;
        };
        let (left, right) = self.pinch_on(arm, object);
        left / N_PER_OZF >= grasp_pinch_ozf && right / N_PER_OZF >= grasp_pinch_ozf
    }

    /// The contact force between each touching pair of bodies on the robot side (ozf).
    fn pair_forces(&self) -> Vec<(Body, Body, f64)> {
        let mut pairs: Vec<(Body, Body, Vector3<f64>)> = Vec::new();
        for contact in &self.contacts {
            match pairs.iter_mut().find(|(r, o, _)| *r == contact.robot && *o == contact.other) {
                Some(pair) => pair.2 += contact.force_n,
                None => pairs.push((contact.robot, contact.other, contact.force_n)),
            }
        }
        pairs.into_iter().map(|(r, o, f)| (r, o, f.norm() / N_PER_OZF)).collect()
    }

    /// Lets `seconds` pass with the arm still.
    pub fn delay(&mut self, seconds: f64, stop: &StopFlag) -> Result<(), RobotFault> {
        let ticks = (seconds / self.options.physics.dt_s).round().max(0.0) as u64;
        for _ in 0..ticks {
            if stop.is_set() {
                return Err(RobotFault::Stopped);
            }
            self.hold_still();
        }
        Ok(())
    }
}
