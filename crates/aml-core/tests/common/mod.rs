//! A small kinematic robot for the language tests: RS-1 joint names and travel, motion that
//! interpolates joint positions at the 1 ms tick, and sensors computed from positions so
//! that guarded moves and monitors can be exercised without a simulator.
//!
//! Its world: a table whose top the fingertips touch when JZ is at 2 in (pressing lower
//! raises FZ by 100 ozf per inch; above 80 ozf an unguarded move is a protective stop), and a part 1 in wide between the fingers (closing the
//! gripper below 1 in raises SLP and SRP by 50 ozf per inch).

#![allow(dead_code)]

use aml_core::robot::{
    ArmInfo, Frame, JointInfo, JointKind, MoveOutcome, MoveRequest, Robot, RobotFault, RobotInfo, SensorInfo, Started,
    StopFlag, Trip, WristAxis,
};
use nalgebra::{Matrix3, Vector3};

pub const TICK_S: f64 = 0.001;
pub const TABLE_Z_IN: f64 = 2.0;
pub const PART_WIDTH_IN: f64 = 1.0;

pub struct TestRobot {
    info: RobotInfo,
    positions: Vec<f64>,
    time_s: f64,
    /// The width of the part between the fingers, if there is one.
    part_width_in: Option<f64>,
    /// Moves running beside each other (a COBEGIN's), and the number of the last started.
    running: Vec<TestMove>,
    started: usize,
}

/// A move of the test robot's that runs a tick at each `advance`.
struct TestMove {
    id: usize,
    request: MoveRequest,
    start: Vec<f64>,
    n_ticks: u64,
    ticks: u64,
    halted: bool,
}

const SENSORS: [&str; 20] = [
    "SLP", "SRP", "SLT", "SRT", "SLS", "SRS", "LED", "FX", "FY", "FZ", "TX", "TY", "TZ", "J1", "J2", "J3", "J4", "J5",
    "J6", "J7",
];

impl TestRobot {
    pub fn new() -> TestRobot {
        let joint = |name: &str, kind, min, max, max_speed, max_accel| JointInfo {
            name: name.to_string(),
            kind,
            min,
            max,
            max_speed,
            max_accel,
        };
        let info = RobotInfo {
            name: "test RS-1".to_string(),
            joints: vec![
                joint("JX", JointKind::Linear, 0.0, 40.0, 20.0, 40.0),
                joint("JY", JointKind::Linear, 0.0, 30.0, 20.0, 40.0),
                joint("JZ", JointKind::Linear, 0.0, 24.0, 20.0, 40.0),
                joint("JYAW", JointKind::Angular, -180.0, 180.0, 180.0, 360.0),
                joint("JPITCH", JointKind::Angular, -90.0, 90.0, 180.0, 360.0),
                joint("JROLL", JointKind::Angular, -180.0, 180.0, 180.0, 360.0),
                joint("GRIPPER", JointKind::Linear, 0.0, 3.0, 2.0, 10.0),
            ],
            groups: vec![
                ("XYZ".to_string(), vec![1, 2, 3]),
                ("WRIST".to_string(), vec![4, 5, 6]),
                ("ARM".to_string(), vec![1, 2, 3, 4, 5, 6]),
            ],
            sensors: SENSORS
                .iter()
                .map(|name| SensorInfo {
                    name: name.to_string(),
                    unit: "ozf".to_string(),
                    wrist: match *name {
                        "FX" => Some(WristAxis::Force(0)),
                        "FY" => Some(WristAxis::Force(1)),
                        "FZ" => Some(WristAxis::Force(2)),
                        "TX" => Some(WristAxis::Torque(0)),
                        "TY" => Some(WristAxis::Torque(1)),
                        "TZ" => Some(WristAxis::Torque(2)),
                        _ => None,
                    },
                    arm: 0,
                })
                .collect(),
            arms: vec![ArmInfo { tool_joints: (0..6).collect() }],
        };
        TestRobot {
            info,
            positions: vec![10.0, 10.0, 10.0, 0.0, 0.0, 0.0, 2.0],
            time_s: 0.0,
            running: Vec::new(),
            started: 0,
            part_width_in: Some(PART_WIDTH_IN),
        }
    }

    /// The same robot with nothing between its fingers.
    pub fn without_part() -> TestRobot {
        TestRobot { part_width_in: None, ..TestRobot::new() }
    }

    fn sensor_at(&self, positions: &[f64], index: usize) -> f64 {
        match SENSORS[index] {
            "SLP" | "SRP" => self.part_width_in.map_or(0.0, |width| ((width - positions[6]) * 50.0).max(0.0)),
            "FZ" => ((TABLE_Z_IN - positions[2]) * 100.0).max(0.0),
            "LED" => f64::from(self.part_width_in.is_some_and(|w| positions[6] >= w && positions[6] <= w + 0.5)),
            name if name.starts_with('J') => positions[name[1..].parse::<usize>().unwrap_or(1) - 1],
            _ => 0.0,
        }
    }

    /// How many ticks a move takes (its slowest joint's travel, or the duration asked).
    fn ticks_of(&self, request: &MoveRequest) -> Result<u64, RobotFault> {
        if request.force.is_some() {
            return Err(RobotFault::Other("the test robot has no force control".to_string()));
        }
        let mut duration: f64 = 0.0;
        for (i, (&joint, &target)) in request.joints.iter().zip(&request.targets).enumerate() {
            let spec = &self.info.joints[joint];
            let (speed, accel) = match request.profile_of(i) {
                Some(profile) => (profile.speed, profile.accel),
                None => (spec.max_speed * request.speed, spec.max_accel * request.speed),
            };
            duration = duration.max(Self::travel_time(target - self.positions[joint], speed, accel));
        }
        if let Some(asked) = request.duration {
            if asked < duration {
                let least_ms = (duration * 1000.0).ceil() as u64;
                return Err(RobotFault::Duration { asked, least_ms, slowest: "some joint".to_string() });
            }
            duration = asked;
        }
        // As with its delays, so that a fuzzed program's move ends in reasonable time.
        if duration > 3600.0 {
            return Err(RobotFault::Other("the test robot will not move for more than an hour".to_string()));
        }
        Ok((duration / TICK_S).ceil().max(1.0) as u64)
    }

    /// Time for one joint to travel `distance` with a trapezoidal profile.
    fn travel_time(distance: f64, speed: f64, accel: f64) -> f64 {
        let distance = distance.abs();
        if distance == 0.0 {
            return 0.0;
        }
        let ramp = speed * speed / accel;
        if distance >= ramp { distance / speed + speed / accel } else { 2.0 * (distance / accel).sqrt() }
    }
}

impl Robot for TestRobot {
    fn info(&self) -> &RobotInfo {
        &self.info
    }

    fn positions(&self) -> Vec<f64> {
        self.positions.clone()
    }

    fn read_sensor(&self, index: usize) -> f64 {
        self.sensor_at(&self.positions, index)
    }

    fn tool_frame(&self, _arm: usize) -> Frame {
        let p = &self.positions;
        let yaw = p[3].to_radians();
        let rotation = Matrix3::new(yaw.cos(), -yaw.sin(), 0.0, yaw.sin(), yaw.cos(), 0.0, 0.0, 0.0, 1.0)
            * Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        Frame { position: Vector3::new(p[0], p[1], p[2] - 5.0), rotation }
    }

    fn solve(&self, _arm: usize, frame: &Frame) -> Result<Vec<f64>, RobotFault> {
        let z = frame.position.z + 5.0;
        let yaw = frame.rotation[(1, 0)].atan2(frame.rotation[(0, 0)]).to_degrees();
        let solution = vec![frame.position.x, frame.position.y, z, yaw, 0.0, 0.0];
        for (idx, value) in solution.iter().enumerate() {
            let joint = &self.info.joints[idx];
            if *value < joint.min - 1e-9 || *value > joint.max + 1e-9 {
                return Err(RobotFault::Reach { reason: format!("joint {} would be at {value:.3}", idx + 1) });
            }
        }
        Ok(solution)
    }

    fn start_move(&mut self, request: &MoveRequest) -> Result<Started, RobotFault> {
        let n_ticks = self.ticks_of(request)?;
        self.started += 1;
        let start = self.positions.clone();
        self.running.push(TestMove {
            id: self.started,
            request: request.clone(),
            start,
            n_ticks,
            ticks: 0,
            halted: false,
        });
        Ok(Started::Running(self.started))
    }

    fn advance(&mut self, stop: &StopFlag) -> Vec<(usize, Result<MoveOutcome, RobotFault>)> {
        self.time_s += TICK_S;
        let mut ended = Vec::new();
        let mut kept = Vec::new();
        for mut m in std::mem::take(&mut self.running) {
            if stop.is_set() || m.halted {
                ended.push((m.id, Err(RobotFault::Stopped)));
                continue;
            }
            m.ticks += 1;
            let fraction = m.ticks as f64 / m.n_ticks as f64;
            for (&joint, &target) in m.request.joints.iter().zip(&m.request.targets) {
                self.positions[joint] = m.start[joint] + (target - m.start[joint]) * fraction;
            }
            let positions = self.positions.clone();
            let time = self.time_s;
            let trip = m.request.monitors.iter().enumerate().find_map(|(monitor, spec)| {
                spec.sensors.iter().find_map(|&sensor| {
                    let value = self.sensor_at(&positions, sensor);
                    spec.trips(value).then(|| Trip { monitor, sensor, value, time, positions: positions.clone() })
                })
            });
            match trip {
                Some(trip) => ended.push((m.id, Ok(MoveOutcome::Tripped(trip)))),
                None if m.ticks >= m.n_ticks => ended.push((m.id, Ok(MoveOutcome::Done))),
                None => kept.push(m),
            }
        }
        self.running = kept;
        ended
    }

    fn halt_move(&mut self, id: usize) {
        if let Some(m) = self.running.iter_mut().find(|m| m.id == id) {
            m.halted = true;
        }
    }

    fn execute_move(&mut self, request: &MoveRequest, stop: &StopFlag) -> Result<MoveOutcome, RobotFault> {
        let start = self.positions.clone();
        let n_ticks = self.ticks_of(request)?;
        for tick in 1..=n_ticks {
            if stop.is_set() {
                return Err(RobotFault::Stopped);
            }
            let fraction = tick as f64 / n_ticks as f64;
            let mut positions = start.clone();
            for (&joint, &target) in request.joints.iter().zip(&request.targets) {
                positions[joint] = start[joint] + (target - start[joint]) * fraction;
            }
            self.time_s += TICK_S;
            let table_force = self.sensor_at(&positions, 9);
            if request.monitors.is_empty() && table_force > 80.0 {
                self.positions = positions;
                return Err(RobotFault::Collision {
                    bodies: vec!["fingers".to_string(), "table".to_string()],
                    force: table_force,
                });
            }
            for (monitor_idx, monitor) in request.monitors.iter().enumerate() {
                for &sensor in &monitor.sensors {
                    let value = self.sensor_at(&positions, sensor);
                    if monitor.trips(value) {
                        self.positions = positions.clone();
                        return Ok(MoveOutcome::Tripped(Trip {
                            monitor: monitor_idx,
                            sensor,
                            value,
                            time: self.time_s,
                            positions,
                        }));
                    }
                }
            }
            self.positions = positions;
        }
        Ok(MoveOutcome::Done)
    }

    fn delay(&mut self, seconds: f64, stop: &StopFlag) -> Result<(), RobotFault> {
        if stop.is_set() {
            return Err(RobotFault::Stopped);
        }
        // A fault of no particular kind, so the 'ROBOT' error kind is exercised too.
        if seconds > 3600.0 {
            return Err(RobotFault::Other("the test robot will not wait more than an hour".to_string()));
        }
        self.time_s += seconds;
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time_s
    }
}
