//! Compliant moves (`FORCE`): hybrid force/position control by admittance on the servo
//! set-point, at the control tick.
//!
//! The move's joints follow their planned profile as any move's do; that is the *path*, a
//! tool pose at every tick. Along each force-controlled axis of the force frame (the tool
//! frame, or the frame `FORCE` gave) the commanded tool position is instead moved by the
//! wrist sensor: at (set-point - force - stiffness * distance from the path) / damping, at
//! most at the compliance's speed, and at that speed towards the set-point while the axis
//! feels less than half of it (seeking contact), its speed changing no faster than the
//! joints may accelerate. The tool's orientation and its position along the other axes stay
//! on the path. Every tick the commanded pose is solved into joint positions; a tick that
//! would take a joint past its travel (or out of reach) is not taken: the axis holds there.
//!
//! The force is what the sensor reads, the force the hand applies (pressing the tool onto
//! the table reads positive FZ), so a set-point is written as the monitors read it.

use super::{Sim, Source};
use crate::description::ComplianceParams;
use crate::kinematics;
use aml_core::robot::{ForceControl, RobotFault};
use nalgebra::{Matrix3, Vector3};

/// One force-controlled axis.
#[derive(Clone, Debug)]
struct Axis {
    /// 0, 1, 2: X, Y, Z of the force frame.
    index: usize,
    setpoint_ozf: f64,
    stiffness_ozf_per_in: f64,
    damping_ozf_s_per_in: f64,
    speed_in_s: f64,
    /// How far the command is from the path along the axis (in).
    offset_in: f64,
    /// Its speed now (in/s).
    speed_now: f64,
    /// Since when it has been within the settling band (s into the move).
    settled_since: Option<f64>,
}

/// The force control of one compliant move.
#[derive(Debug)]
pub(super) struct ForceLoop {
    axes: Vec<Axis>,
    /// The force frame's rotation in the world; `None`: the tool frame.
    frame: Option<Matrix3<f64>>,
    /// The wrist force sensors by axis (X, Y, Z), as indices into the readings.
    sensors: [Option<usize>; 3],
    /// How fast an axis' speed may change (in/s²): the slowest of the arm's linear joints.
    accel_in_s2: f64,
    settle_ozf: f64,
    settle_s: f64,
    /// When the move ends unless it ended before (s into the move).
    time_limit_s: f64,
    /// Whether the axes are coming to rest (a monitor tripped, a stop, the time limit).
    stopping: bool,
    /// How many of the tool's joints the commanded pose is solved for.
    tool_joints: usize,
    /// Where the path put the tool at the last tick (in): the force axes do not follow it.
    last_path: Option<Vector3<f64>>,
}

impl ForceLoop {
    /// Checks a move's force control against the robot and sets it up.
    pub(super) fn new(sim: &Sim, control: &ForceControl, duration: Option<f64>) -> Result<ForceLoop, RobotFault> {
        let params: &ComplianceParams = &sim.model.compliance;
        let mut sensors = [None; 3];
        for (idx, source) in sim.sources.iter().enumerate() {
            if let Source::Force(axis) = *source {
                sensors[axis] = Some(idx);
            }
        }
        let mut axes = Vec::with_capacity(control.sensors.len());
        for (i, (&sensor, &setpoint)) in control.sensors.iter().zip(&control.setpoints).enumerate() {
            let Some(&Source::Force(index)) = sim.sources.get(sensor) else {
                let name = sim.info.sensors.get(sensor).map_or("?", |s| s.name.as_str());
                return Err(RobotFault::Other(format!("{name} is not a wrist force axis")));
            };
            if setpoint.abs() > sim.safety_force_ozf {
                return Err(RobotFault::Other(format!(
                    "FORCE's set-point {} ozf on {} is beyond the safety force of {} ozf",
                    aml_core::value::format_real(setpoint),
                    sim.info.sensors[sensor].name,
                    aml_core::value::format_real(sim.safety_force_ozf),
                )));
            }
            let own = control.compliance_of(i);
            axes.push(Axis {
                index,
                setpoint_ozf: setpoint,
                stiffness_ozf_per_in: own.map_or(params.stiffness_ozf_per_in, |c| c.stiffness),
                damping_ozf_s_per_in: own.map_or(params.damping_ozf_s_per_in, |c| c.damping),
                speed_in_s: own.and_then(|c| c.speed).unwrap_or(params.speed_in_s),
                offset_in: 0.0,
                speed_now: 0.0,
                settled_since: None,
            });
        }
        if control.frame.is_some()
            && let Some(axis) = sensors.iter().position(Option::is_none)
        {
            return Err(RobotFault::Other(format!(
                "a force frame other than the tool's needs the wrist's force along all three axes; {} has none along {}",
                sim.info.name,
                ["X", "Y", "Z"][axis]
            )));
        }
        let tool_joints = kinematics::tool_joint_count(&sim.model);
        let accel_in_s2 = sim.info.joints[..tool_joints.min(3)]
            .iter()
            .filter(|j| j.kind == aml_core::robot::JointKind::Linear)
            .map(|j| j.max_accel)
            .fold(f64::INFINITY, f64::min);
        Ok(ForceLoop {
            axes,
            frame: control.frame.map(|f| f.rotation),
            sensors,
            accel_in_s2: if accel_in_s2.is_finite() { accel_in_s2 } else { 40.0 },
            settle_ozf: params.settle_ozf,
            settle_s: params.settle_s,
            time_limit_s: duration.unwrap_or(params.time_limit_s),
            stopping: false,
            tool_joints,
            last_path: None,
        })
    }

    /// Brings the force axes to rest (at the arm's acceleration).
    pub(super) fn stop(&mut self) {
        self.stopping = true;
    }

    /// Whether the axes have come to rest after [`ForceLoop::stop`].
    fn at_rest(&self) -> bool {
        self.axes.iter().all(|a| a.speed_now == 0.0)
    }

    /// Whether the move is over once its path is: stopped and at rest, or every axis settled
    /// long enough.
    pub(super) fn finished(&self, t: f64) -> bool {
        if self.stopping {
            return self.at_rest();
        }
        self.axes.iter().all(|a| a.settled_since.is_some_and(|since| t - since >= self.settle_s - 1e-9))
    }

    /// Whether the time limit has come (the caller then stops the move).
    pub(super) fn out_of_time(&self, t: f64) -> bool {
        t >= self.time_limit_s - 1e-9
    }

    /// The force frame's axes in the world now.
    fn axes_now(&self, sim: &Sim) -> Matrix3<f64> {
        match self.frame {
            Some(rotation) => rotation,
            None => *sim.link_poses[sim.model.tool_link].rotation.to_rotation_matrix().matrix(),
        }
    }

    /// The force the hand applies along each axis of the force frame, as the wrist reads it
    /// now (ozf).
    fn forces(&self, sim: &Sim, axes: &Matrix3<f64>) -> Vector3<f64> {
        let read = |axis: usize| self.sensors[axis].map_or(0.0, |s| sim.readings[s]);
        let in_tool = Vector3::new(read(0), read(1), read(2));
        match self.frame {
            None => in_tool,
            Some(_) => {
                let tool = sim.link_poses[sim.model.tool_link].rotation;
                axes.transpose() * (tool * in_tool)
            }
        }
    }

    /// The joint positions to command at `t` for the path's positions `nominal` (every
    /// joint, AML units), from what the wrist felt at the last tick.
    pub(super) fn command(&mut self, sim: &Sim, nominal: &[f64], t: f64, dt: f64) -> Result<Vec<f64>, RobotFault> {
        let axes = self.axes_now(sim);
        let forces = self.forces(sim, &axes);
        let dv = self.accel_in_s2 * dt;
        let path = kinematics::tool_frame(&sim.model, nominal);
        // The path's own motion along a force axis is not followed: the axis' distance from
        // the path changes by it.
        let along_path = axes.transpose() * (path.position - self.last_path.unwrap_or(path.position));
        self.last_path = Some(path.position);
        let previous: Vec<(f64, f64)> = self.axes.iter().map(|a| (a.offset_in, a.speed_now)).collect();
        for axis in &mut self.axes {
            axis.offset_in -= along_path[axis.index];
            let force = forces[axis.index];
            let error = axis.setpoint_ozf - force - axis.stiffness_ozf_per_in * axis.offset_in;
            let seeking =
                axis.setpoint_ozf != 0.0 && force * axis.setpoint_ozf.signum() < axis.setpoint_ozf.abs() / 2.0;
            let wanted = if self.stopping {
                0.0
            } else if seeking {
                axis.setpoint_ozf.signum() * axis.speed_in_s
            } else {
                (error / axis.damping_ozf_s_per_in).clamp(-axis.speed_in_s, axis.speed_in_s)
            };
            axis.speed_now += (wanted - axis.speed_now).clamp(-dv, dv);
            axis.offset_in += axis.speed_now * dt;
            let settled = !seeking && error.abs() <= self.settle_ozf;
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
                for (axis, (offset, _)) in self.axes.iter_mut().zip(previous) {
                    axis.offset_in = offset - along_path[axis.index];
                    axis.speed_now = 0.0;
                }
                self.solve(sim, nominal, &path, &axes)
            }
        }
    }

    /// The joints that put the tool on the path moved by the axes' offsets.
    fn solve(
        &self,
        sim: &Sim,
        nominal: &[f64],
        path: &aml_core::robot::Frame,
        axes: &Matrix3<f64>,
    ) -> Result<Vec<f64>, RobotFault> {
        let shift: Vector3<f64> = self.axes.iter().map(|a| axes.column(a.index) * a.offset_in).sum();
        let frame = aml_core::robot::Frame { position: path.position + shift, rotation: path.rotation };
        let mut q = nominal.to_vec();
        if self.axes.iter().all(|a| a.offset_in == 0.0) {
            return Ok(q);
        }
        let solved = kinematics::solve(&sim.model, &frame, &sim.positions)?;
        q[..self.tool_joints].copy_from_slice(&solved[..self.tool_joints]);
        Ok(q)
    }
}
