//! Moves, tick by tick: one at a time ([`Sim::execute_move`]), or several beside each other
//! on joints of their own ([`Sim::start_move`] and [`Sim::advance`]: a `COBEGIN`'s branches),
//! each with its monitors, its force control and the protective stop.
//!
//! A move alone runs exactly as it always has: every tick its path's positions (or its
//! force loop's) are what the arm is commanded to. Moves side by side are commanded together:
//! each sets the joints it claims (its own, and for a compliant move every joint the tool
//! pose depends on), the others stay where they are; the physics steps once for all of them.
//! A single branch's move in `COBEGIN` runs the same ticks as the move alone.
//! A protective stop halts the arm, so it ends every move running with the same fault.

use super::{ForceLoop, Sim};
use crate::observe::{MoveEnd, SimEvent};
use crate::physics::Body;
use crate::trajectory::{JointMove, Path, Profile};
use aml_core::robot::{MoveOutcome, MoveRequest, RobotFault, Started, StopFlag, Trip};

/// A move that has started and not yet ended.
#[derive(Debug)]
pub(super) struct Running {
    /// Its number among the moves started beside others (0 for a move alone).
    id: usize,
    request: MoveRequest,
    profile: Path,
    force: Option<ForceLoop>,
    trip: Option<Trip>,
    /// Stopped by the stop flag or halted (`Sim::halt_move`): it ends `Stopped`.
    interrupted: bool,
    /// The joints it commands.
    claimed: Vec<usize>,
    /// Forces already there when it started (a grip, a contact left pressed by a guarded
    /// move) are not a collision; a pair pressing harder than that is.
    baseline: Vec<(Body, Body, f64)>,
    /// Ticks run.
    k: u64,
    /// Where its path puts every joint.
    nominal: Vec<f64>,
}

impl Sim {
    /// Carries out a validated move, tick by tick.
    pub fn execute_move(&mut self, request: &MoveRequest, stop: &StopFlag) -> Result<MoveOutcome, RobotFault> {
        let mut running = self.begin_move(request, 0)?;
        let result = loop {
            if self.move_finished(&running) {
                break Ok(());
            }
            let targets = match self.plan_tick(&mut running) {
                Ok(targets) => targets,
                Err(fault) => break Err(fault),
            };
            self.tick(&targets);
            self.check_monitors(&mut running);
            if let Some(fault) = self.protective_stop(&running.baseline) {
                break Err(fault);
            }
            check_stop(&mut running, stop, self.options.physics.dt_s);
        };
        self.end_move(running, result)
    }

    /// Starts a move to run beside the others started this way (none may command a joint
    /// another running one does): it has its checks and its first event now, and its ticks
    /// at each [`Sim::advance`].
    pub fn start_move(&mut self, request: &MoveRequest) -> Result<Started, RobotFault> {
        let claimed = self.claimed_joints(request);
        for other in &self.running {
            if let Some(&joint) = claimed.iter().find(|j| other.claimed.contains(j)) {
                return Err(RobotFault::Other(format!(
                    "joint {} ({}) is moved by another move running beside this one",
                    joint + 1,
                    self.info.joints[joint].name
                )));
            }
        }
        self.next_move += 1;
        let running = self.begin_move(request, self.next_move)?;
        if self.move_finished(&running) {
            return self.end_move(running, Ok(())).map(Started::Ended);
        }
        let id = running.id;
        self.running.push(running);
        Ok(Started::Running(id))
    }

    /// One tick of every move started with [`Sim::start_move`] and not yet ended (with none,
    /// a tick of the arm holding still): the moves that ended in it, in the order they
    /// started, with their outcomes.
    pub fn advance(&mut self, stop: &StopFlag) -> Vec<(usize, Result<MoveOutcome, RobotFault>)> {
        if self.running.is_empty() {
            self.hold_still();
            return Vec::new();
        }
        // The moves stay where they are in their list (a move is big: moving it costs more
        // than the tick's bookkeeping); only those that end leave it.
        let mut moves = std::mem::take(&mut self.running);
        let mut results: Vec<Option<Result<(), RobotFault>>> = vec![None; moves.len()];
        // Each move sets the joints it claims; the others stay where they are (a joint a
        // move ended on keeps its end, whatever the moves still running started from).
        let mut targets = self.positions.clone();
        for (running, result) in moves.iter_mut().zip(&mut results) {
            match self.plan_tick(running) {
                Ok(full) => {
                    for &joint in &running.claimed {
                        targets[joint] = full[joint];
                    }
                }
                Err(fault) => *result = Some(Err(fault)),
            }
        }
        self.tick(&targets);
        let dt = self.options.physics.dt_s;
        for (running, _) in moves.iter_mut().zip(&results).filter(|(_, r)| r.is_none()) {
            self.check_monitors(running);
        }
        let collision = moves
            .iter()
            .zip(&results)
            .filter(|(_, r)| r.is_none())
            .find_map(|(m, _)| self.protective_stop(&m.baseline));
        for (running, result) in moves.iter_mut().zip(&mut results).filter(|(_, r)| r.is_none()) {
            match &collision {
                Some(fault) => *result = Some(Err(fault.clone())),
                None => {
                    check_stop(running, stop, dt);
                    if self.move_finished(running) {
                        *result = Some(Ok(()));
                    }
                }
            }
        }
        if results.iter().all(Option::is_none) {
            self.running = moves;
            return Vec::new();
        }
        // In the order they started (the list's order).
        let mut ended = Vec::new();
        for (running, result) in moves.into_iter().zip(results) {
            match result {
                Some(result) => {
                    let id = running.id;
                    ended.push((id, self.end_move(running, result)));
                }
                None => self.running.push(running),
            }
        }
        ended
    }

    /// Brings the running move `id` to a stop at its joints' deceleration limit; it ends
    /// `Stopped` at a later [`Sim::advance`].
    pub fn halt_move(&mut self, id: usize) {
        let dt = self.options.physics.dt_s;
        if let Some(running) = self.running.iter_mut().find(|r| r.id == id) {
            running.interrupted = true;
            running.profile.stop_from(running.k as f64 * dt);
            if let Some(force) = &mut running.force {
                force.stop();
            }
        }
    }

    /// Ends every running move where it is, with no further tick (the physics failed under
    /// them): their numbers.
    pub fn abandon_moves(&mut self) -> Vec<usize> {
        let fault = RobotFault::Other("the physics failed during the move".to_string());
        let moves = std::mem::take(&mut self.running);
        moves
            .into_iter()
            .map(|running| {
                self.notify_move_ended(&running.request.joints, &Err(fault.clone()));
                running.id
            })
            .collect()
    }

    /// The joints a move commands: its own, and a compliant move's every joint the tool
    /// pose depends on (its force loop solves them).
    fn claimed_joints(&self, request: &MoveRequest) -> Vec<usize> {
        let mut claimed = request.joints.clone();
        if let Some(force) = &request.force {
            let arm = force.sensors.first().and_then(|&s| self.info.sensors.get(s)).map_or(0, |s| s.arm);
            for &joint in &self.model.arms[arm].tool_joints {
                if !claimed.contains(&joint) {
                    claimed.push(joint);
                }
            }
        }
        claimed
    }

    /// A validated move's profile (refused when its duration cannot be kept), its first
    /// event and its force loop.
    fn begin_move(&mut self, request: &MoveRequest, id: usize) -> Result<Running, RobotFault> {
        let limits: Vec<(f64, f64, f64, f64)> = request
            .joints
            .iter()
            .enumerate()
            .map(|(i, &joint)| {
                let limits = &self.info.joints[joint];
                let (speed, accel, decel) = match request.profile_of(i) {
                    Some(p) => {
                        (p.speed.min(limits.max_speed), p.accel.min(limits.max_accel), p.decel.min(limits.max_accel))
                    }
                    None => (limits.max_speed * request.speed, limits.max_accel, limits.max_accel),
                };
                (speed, accel, decel, limits.max_accel)
            })
            .collect();
        let segment = |from: &[f64], to: &[f64]| -> Vec<JointMove> {
            from.iter()
                .zip(to)
                .zip(&limits)
                .map(|((&start, &target), &(max_speed, max_accel, max_decel, stop_decel))| JointMove {
                    start,
                    target,
                    max_speed,
                    max_accel,
                    max_decel,
                    stop_decel,
                })
                .collect()
        };
        let start: Vec<f64> = request.joints.iter().map(|&j| self.positions[j]).collect();
        let mut corners = vec![start];
        corners.extend(request.via.iter().cloned());
        corners.push(request.targets.clone());
        if corners.iter().any(|c| c.len() != request.joints.len()) {
            return Err(RobotFault::Other("a via point of the move does not give every joint of it".into()));
        }
        if request.duration.is_some() && !request.via.is_empty() {
            return Err(RobotFault::Other("a move through via points cannot be given a duration".into()));
        }
        let moves = segment(&corners[0], &corners[1]);
        let mut first = Profile::new(&moves);
        if let Some(seconds) = request.duration
            && let Err(least) = first.stretch_to(seconds)
        {
            // The joint that alone takes longest at its limits.
            let alone = |m: &JointMove| Profile::new(std::slice::from_ref(m)).duration();
            let slowest = moves.iter().zip(&request.joints).max_by(|a, b| alone(a.0).total_cmp(&alone(b.0)));
            let slowest = slowest.map_or(String::new(), |(_, &j)| self.info.joints[j].name.clone());
            let fault =
                RobotFault::Duration { asked: seconds, least_ms: (least * 1000.0 - 1e-6).ceil() as u64, slowest };
            self.notify(&SimEvent::MoveRefused {
                joints: &request.joints,
                goals: &request.targets,
                message: &fault.to_string(),
            });
            return Err(fault);
        }
        let mut segments = vec![first];
        segments.extend(corners.windows(2).skip(1).map(|w| Profile::new(&segment(&w[0], &w[1]))));
        let profile = Path::new(segments);
        self.notify(&SimEvent::MoveStarted(request));
        let force = match &request.force {
            Some(control) => match ForceLoop::new(self, control, request.duration) {
                Ok(force) => Some(force),
                Err(fault) => {
                    self.notify_move_ended(&request.joints, &Err(fault.clone()));
                    return Err(fault);
                }
            },
            None => None,
        };
        Ok(Running {
            id,
            claimed: self.claimed_joints(request),
            request: request.clone(),
            profile,
            force,
            trip: None,
            interrupted: false,
            baseline: self.pair_forces(),
            k: 0,
            nominal: self.positions.clone(),
        })
    }

    /// Whether a move is over: its path run, and its force loop (if any) finished.
    fn move_finished(&self, running: &Running) -> bool {
        let t = running.k as f64 * self.options.physics.dt_s;
        t >= running.profile.duration() - 1e-9 && running.force.as_ref().is_none_or(|f| f.finished(t))
    }

    /// The positions of every joint a move commands at its next tick (the others as its
    /// path left them).
    fn plan_tick(&mut self, running: &mut Running) -> Result<Vec<f64>, RobotFault> {
        let dt = self.options.physics.dt_s;
        running.k += 1;
        let t = running.k as f64 * dt;
        let finishing = t >= running.profile.duration() - 1e-9;
        let sample = running.profile.positions(t);
        for (i, &joint) in running.request.joints.iter().enumerate() {
            running.nominal[joint] =
                if finishing && !running.profile.was_stopped() { running.request.targets[i] } else { sample[i] };
        }
        match &mut running.force {
            Some(force) => force.command(self, &running.nominal, t, dt),
            None => Ok(running.nominal.clone()),
        }
    }

    /// After a tick: the first of a move's monitors to trip, if none has yet; the move then
    /// stops.
    fn check_monitors(&mut self, running: &mut Running) {
        if running.trip.is_some() {
            return;
        }
        let t = running.k as f64 * self.options.physics.dt_s;
        for (m, monitor) in running.request.monitors.iter().enumerate() {
            for &sensor in &monitor.sensors {
                let value = self.readings.get(sensor).copied().unwrap_or(0.0);
                if monitor.trips(value) {
                    let tripped =
                        Trip { monitor: m, sensor, value, time: self.time(), positions: self.positions.clone() };
                    self.notify(&SimEvent::MonitorTripped { request: &running.request, trip: &tripped });
                    running.trip = Some(tripped);
                    running.profile.stop_from(t);
                    if let Some(force) = &mut running.force {
                        force.stop();
                    }
                    return;
                }
            }
        }
    }

    /// The cell's safety function, after a tick: a pair of bodies pressing on each other
    /// beyond the safety force and harder than when the move started halts the arm. It
    /// watches while the arm stops after a trip too: a stop from speed into fixed geometry
    /// presses as hard as any collision.
    fn protective_stop(&mut self, baseline: &[(Body, Body, f64)]) -> Option<RobotFault> {
        for (robot, other, force) in self.pair_forces() {
            let before = baseline.iter().find(|(r, o, _)| *r == robot && *o == other).map_or(0.0, |(_, _, f)| *f);
            // Arms never mean to touch each other: any press between two of them is a collision.
            let arm_on_arm = matches!((robot, other), (Body::Link(_), Body::Link(_)));
            let limit = if arm_on_arm { 0.0 } else { self.safety_force_ozf };
            if force > limit && force > before + self.options.safety.pressing_harder_ozf {
                let name = |body: Body| match body {
                    Body::Link(link) if arm_on_arm => {
                        let arm = self.model.arms.iter().position(|a| a.links[link]).map_or(0, |a| a + 1);
                        format!("{} (arm {arm})", self.body_name(body))
                    }
                    _ => self.body_name(body).to_string(),
                };
                let bodies = [name(robot), name(other)];
                self.notify(&SimEvent::ProtectiveStop { bodies: [&bodies[0], &bodies[1]], force_ozf: force });
                return Some(RobotFault::Collision { bodies: bodies.to_vec(), force });
            }
        }
        None
    }

    /// How a move ended, told to the observers.
    fn end_move(&mut self, running: Running, result: Result<(), RobotFault>) -> Result<MoveOutcome, RobotFault> {
        let result = result.and_then(|()| {
            if running.interrupted {
                Err(RobotFault::Stopped)
            } else {
                Ok(running.trip.map_or(MoveOutcome::Done, MoveOutcome::Tripped))
            }
        });
        self.notify_move_ended(&running.request.joints, &result);
        result
    }

    fn notify_move_ended(&mut self, joints: &[usize], result: &Result<MoveOutcome, RobotFault>) {
        if self.observers.is_empty() {
            return;
        }
        let (end, message) = match result {
            Ok(MoveOutcome::Done) => (MoveEnd::Done, None),
            Ok(MoveOutcome::Tripped(_)) => (MoveEnd::Monitor, None),
            Err(RobotFault::Stopped) => (MoveEnd::Interrupt, None),
            Err(fault @ RobotFault::Collision { .. }) => (MoveEnd::Collision, Some(fault.to_string())),
            Err(fault) => (MoveEnd::Error, Some(fault.to_string())),
        };
        self.notify(&SimEvent::MoveEnded { end, message: message.as_deref(), joints });
    }
}

/// After a tick: a move stops at its deceleration limit when the stop flag is set (it then
/// ends `Stopped`) or its force control's time is up.
fn check_stop(running: &mut Running, stop: &StopFlag, dt: f64) {
    let t = running.k as f64 * dt;
    let out_of_time = running.force.as_ref().is_some_and(|f| f.out_of_time(t));
    if (!running.interrupted && stop.is_set()) || out_of_time {
        running.interrupted |= stop.is_set();
        running.profile.stop_from(t);
        if let Some(force) = &mut running.force {
            force.stop();
        }
    }
}
