//! Compliant moves (`FORCE`): hybrid force/position control by admittance on the servo
//! set-point, at the control tick.
//!
//! The move's joints follow their planned profile as any move's do; that is the *path*, a
//! tool pose at every tick. Along each force-controlled axis of the force frame (the tool
//! frame, or the frame `FORCE` gave) the commanded tool position is instead moved by the
//! wrist sensor: at (set-point - force - stiffness * distance from the path) / damping, at
//! most at the compliance's speed, and at that speed towards the set-point while the axis
//! feels less than half of it (seeking contact), its speed changing no faster than the
//! joints may accelerate. A torque axis turns the tool the same way about the force frame's
//! axis through its origin (the tool point, for the tool frame), in degrees. The tool's pose
//! along the other axes stays on the path. Every tick the commanded pose is solved into
//! joint positions; a tick that would take a joint past its travel (or out of reach) is not
//! taken: the axes hold there.
//!
//! The force is what the sensor reads, the force the hand applies (pressing the tool onto
//! the table reads positive FZ), so a set-point is written as the monitors read it; torques
//! are about the force frame's origin.

use super::{Sim, Source};
use crate::description::ComplianceParams;
use crate::kinematics;
use aml_core::robot::{ForceControl, Frame, JointKind, RobotFault};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// One force-controlled axis, in its own units: a force axis in ozf and inches, a torque
/// axis in ozf*in and degrees.
#[derive(Clone, Debug)]
struct Axis {
    /// 0, 1, 2: the force along X, Y, Z of the force frame; 3, 4, 5: the torque about them.
    index: usize,
    setpoint: f64,
    stiffness: f64,
    damping: f64,
    speed: f64,
    /// How far the command is from the path along (or about) the axis.
    offset: f64,
    /// Its speed now.
    speed_now: f64,
    /// Since when it has been within the settling band (s into the move).
    settled_since: Option<f64>,
}

impl Axis {
    fn turns(&self) -> bool {
        self.index >= 3
    }
}

/// The force control of one compliant move.
#[derive(Debug)]
pub(super) struct ForceLoop {
    axes: Vec<Axis>,
    /// The force frame in the world (in); `None`: the tool frame.
    frame: Option<Frame>,
    /// The wrist's force and torque sensors by axis (FX, FY, FZ, TX, TY, TZ), as indices
    /// into the readings.
    sensors: [Option<usize>; 6],
    /// How fast an axis' speed may change: the slowest of the arm's linear joints (in/s²),
    /// and of its wrist (deg/s²).
    accel: [f64; 2],
    /// The settling band of a force axis (ozf) and of a torque axis (ozf*in).
    settle: [f64; 2],
    settle_s: f64,
    /// When the move ends unless it ended before (s into the move).
    time_limit_s: f64,
    /// Whether the axes are coming to rest (a monitor tripped, a stop, the time limit).
    stopping: bool,
    /// The arm whose wrist the move controls (its sensors').
    arm: usize,
    /// The arm's tool joints, which the commanded pose is solved for.
    tool_joints: Vec<usize>,
    /// The path's tool frame at the last tick: the force axes do not follow it.
    last_path: Option<Frame>,
}

/// The rotation that turns `from` into `to`, as a rotation vector (rad).
fn turn_between(from: &Matrix3<f64>, to: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix_unchecked(to * from.transpose()).scaled_axis()
}

impl ForceLoop {
    /// Checks a move's force control against the robot and sets it up.
    pub(super) fn new(sim: &Sim, control: &ForceControl, duration: Option<f64>) -> Result<ForceLoop, RobotFault> {
        let params: &ComplianceParams = &sim.model.compliance;
        // The arm: the first axis' (the language checked there is one); every axis on it.
        let arm_of = |sensor: usize| match sim.sources.get(sensor) {
            Some(&Source::Force(_, arm) | &Source::Torque(_, arm)) => Some(arm),
            _ => None,
        };
        let arm = control.sensors.first().and_then(|&s| arm_of(s)).unwrap_or(0);
        if let Some(&other) = control.sensors.iter().find(|&&s| arm_of(s).is_some_and(|a| a != arm)) {
            let name = |s: usize| sim.info.sensors.get(s).map_or("?", |s| s.name.as_str());
            return Err(RobotFault::Other(format!(
                "FORCE controls one arm's wrist: {} is on arm {}, {} on arm {}",
                name(control.sensors[0]),
                arm + 1,
                name(other),
                arm_of(other).map_or(0, |a| a + 1)
            )));
        }
        let mut sensors = [None; 6];
        for (idx, source) in sim.sources.iter().enumerate() {
            match *source {
                Source::Force(axis, a) if a == arm => sensors[axis] = Some(idx),
                Source::Torque(axis, a) if a == arm => sensors[3 + axis] = Some(idx),
                _ => {}
            }
        }
        let mut axes = Vec::with_capacity(control.sensors.len());
        for (i, (&sensor, &setpoint)) in control.sensors.iter().zip(&control.setpoints).enumerate() {
            let name = sim.info.sensors.get(sensor).map_or("?", |s| s.name.as_str());
            let index = match sim.sources.get(sensor) {
                Some(&Source::Force(axis, _)) => axis,
                Some(&Source::Torque(axis, _)) => 3 + axis,
                _ => return Err(RobotFault::Other(format!("{name} is not an axis of the wrist's force sensor"))),
            };
            if index < 3 && setpoint.abs() > sim.safety_force_ozf {
                return Err(RobotFault::Other(format!(
                    "FORCE's set-point {} ozf on {name} is beyond the safety force of {} ozf",
                    aml_core::value::format_real(setpoint),
                    aml_core::value::format_real(sim.safety_force_ozf),
                )));
            }
            let own = control.compliance_of(i);
            let (stiffness, damping, speed) = if index < 3 {
                (params.stiffness_ozf_per_in, params.damping_ozf_s_per_in, params.speed_in_s)
            } else {
                (
                    params.rotational_stiffness_ozf_in_per_deg,
                    params.rotational_damping_ozf_in_s_per_deg,
                    params.rotational_speed_deg_s,
                )
            };
            axes.push(Axis {
                index,
                setpoint,
                stiffness: own.map_or(stiffness, |c| c.stiffness),
                damping: own.map_or(damping, |c| c.damping),
                speed: own.and_then(|c| c.speed).unwrap_or(speed),
                offset: 0.0,
                speed_now: 0.0,
                settled_since: None,
            });
        }
        // In a frame other than the tool's, a force axis reads all three forces, and a torque
        // axis all six channels (a torque about another point takes the forces too).
        let needed = match (&control.frame, axes.iter().any(Axis::turns)) {
            (None, _) => 0,
            (Some(_), false) => 3,
            (Some(_), true) => 6,
        };
        if let Some(axis) = sensors[..needed].iter().position(Option::is_none) {
            return Err(RobotFault::Other(format!(
                "a force frame other than the tool's needs the wrist's {} along all three axes; {} has none {} {}",
                if axis < 3 { "force" } else { "torque" },
                sim.info.name,
                if axis < 3 { "along" } else { "about" },
                ["X", "Y", "Z"][axis % 3]
            )));
        }
        let tool_joints = sim.model.arms[arm].tool_joints.clone();
        let slowest = |kind: JointKind, fallback: f64| {
            let least = tool_joints
                .iter()
                .map(|&j| &sim.info.joints[j])
                .filter(|j| j.kind == kind)
                .map(|j| j.max_accel)
                .fold(f64::INFINITY, f64::min);
            if least.is_finite() { least } else { fallback }
        };
        Ok(ForceLoop {
            axes,
            frame: control.frame,
            sensors,
            accel: [slowest(JointKind::Linear, 40.0), slowest(JointKind::Angular, 360.0)],
            settle: [params.settle_ozf, params.settle_ozf_in],
            settle_s: params.settle_s,
            time_limit_s: duration.unwrap_or(params.time_limit_s),
            stopping: false,
            arm,
            tool_joints,
            last_path: None,
        })
    }

    /// Brings the force axes to rest (at the arm's acceleration).
    pub(super) fn stop(&mut self) {
        self.stopping = true;
    }

    /// Whether the move is over once its path is: stopped and at rest, or every axis settled
    /// long enough.
    pub(super) fn finished(&self, t: f64) -> bool {
        if self.stopping {
            return self.axes.iter().all(|a| a.speed_now == 0.0);
        }
        self.axes.iter().all(|a| a.settled_since.is_some_and(|since| t - since >= self.settle_s - 1e-9))
    }

    /// Whether the time limit has come (the caller then stops the move).
    pub(super) fn out_of_time(&self, t: f64) -> bool {
        t >= self.time_limit_s - 1e-9
    }

    /// The force frame's axes in the world now, and the point its torques are about (in).
    fn frame_now(&self, sim: &Sim) -> (Matrix3<f64>, Vector3<f64>) {
        match self.frame {
            Some(frame) => (frame.rotation, frame.position),
            None => {
                let tool = kinematics::frame_of_pose(&sim.link_poses[sim.model.arms[self.arm].tool_link]);
                (tool.rotation, tool.position)
            }
        }
    }

    /// What the hand applies along and about each axis of the force frame, as the wrist
    /// reads it now: forces (ozf), then torques about the frame's origin (ozf*in).
    fn wrench(&self, sim: &Sim, axes: &Matrix3<f64>, centre: &Vector3<f64>) -> [f64; 6] {
        let read = |axis: usize| self.sensors[axis].map_or(0.0, |s| sim.readings[s]);
        let force = Vector3::new(read(0), read(1), read(2));
        let torque = Vector3::new(read(3), read(4), read(5));
        let (force, torque) = match self.frame {
            None => (force, torque),
            Some(_) => {
                let tool = kinematics::frame_of_pose(&sim.link_poses[sim.model.arms[self.arm].tool_link]);
                let (force, torque) = (tool.rotation * force, tool.rotation * torque);
                let about_centre = torque + (tool.position - centre).cross(&force);
                (axes.transpose() * force, axes.transpose() * about_centre)
            }
        };
        [force.x, force.y, force.z, torque.x, torque.y, torque.z]
    }

    /// The joint positions to command at `t` for the path's positions `nominal` (every
    /// joint, AML units), from what the wrist felt at the last tick.
    pub(super) fn command(&mut self, sim: &Sim, nominal: &[f64], t: f64, dt: f64) -> Result<Vec<f64>, RobotFault> {
        let (axes, centre) = self.frame_now(sim);
        let wrench = self.wrench(sim, &axes, &centre);
        let path = kinematics::tool_frame(&sim.model, self.arm, nominal);
        // The path's own motion along (and about) a force axis is not followed: the axis'
        // distance from the path changes by it.
        let last = self.last_path.unwrap_or(path);
        let moved = axes.transpose() * (path.position - last.position);
        let turned = axes.transpose() * turn_between(&last.rotation, &path.rotation).map(f64::to_degrees);
        self.last_path = Some(path);
        let previous: Vec<f64> = self.axes.iter().map(|a| a.offset).collect();
        let along_path = |axis: &Axis| if axis.turns() { turned[axis.index - 3] } else { moved[axis.index] };
        for axis in &mut self.axes {
            axis.offset -= along_path(axis);
            let kind = usize::from(axis.turns());
            let measured = wrench[axis.index];
            let error = axis.setpoint - measured - axis.stiffness * axis.offset;
            let seeking = axis.setpoint != 0.0 && measured * axis.setpoint.signum() < axis.setpoint.abs() / 2.0;
            let wanted = if self.stopping {
                0.0
            } else if seeking {
                axis.setpoint.signum() * axis.speed
            } else {
                (error / axis.damping).clamp(-axis.speed, axis.speed)
            };
            let dv = self.accel[kind] * dt;
            axis.speed_now += (wanted - axis.speed_now).clamp(-dv, dv);
            axis.offset += axis.speed_now * dt;
            let settled = !seeking && error.abs() <= self.settle[kind];
            axis.settled_since = match (settled, axis.settled_since) {
                (true, Some(since)) => Some(since),
                (true, None) => Some(t),
                (false, _) => None,
            };
        }
        match self.solve(sim, nominal, &path, &axes) {
            Ok(q) => Ok(q),
            Err(_) => {
                // Not past travel: this tick's step is not taken, and the axes stand where
                // they were (off the path by what it moved).
                for (axis, offset) in self.axes.iter_mut().zip(previous) {
                    axis.offset = offset - along_path(axis);
                    axis.speed_now = 0.0;
                }
                self.solve(sim, nominal, &path, &axes)
            }
        }
    }

    /// The joints that put the tool on the path moved (and turned) by the axes' offsets.
    fn solve(&self, sim: &Sim, nominal: &[f64], path: &Frame, axes: &Matrix3<f64>) -> Result<Vec<f64>, RobotFault> {
        let mut q = nominal.to_vec();
        if self.axes.iter().all(|a| a.offset == 0.0) {
            return Ok(q);
        }
        let mut shift = Vector3::zeros();
        let mut turn = Vector3::zeros();
        for axis in &self.axes {
            if axis.turns() {
                turn += axes.column(axis.index - 3) * axis.offset.to_radians();
            } else {
                shift += axes.column(axis.index) * axis.offset;
            }
        }
        let position = path.position + shift;
        // A turn about the force frame's origin: the tool point for the tool frame.
        let centre = self.frame.map_or(position, |f| f.position);
        let rotation = Rotation3::from_scaled_axis(turn);
        let frame =
            Frame { position: centre + rotation * (position - centre), rotation: rotation.matrix() * path.rotation };
        let solved = kinematics::solve(&sim.model, self.arm, &frame, &sim.positions)?;
        for (&joint, value) in self.tool_joints.iter().zip(solved) {
            q[joint] = value;
        }
        Ok(q)
    }
}
