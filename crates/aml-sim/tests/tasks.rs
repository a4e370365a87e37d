//! The classic tasks of `scripts/` on the simulated RS-1, judged by the simulator's world
//! state rather than by what the programs print; their failure paths on the worlds in
//! `tests/worlds/`; the LANGUAGE.md section 1 statements on the arm; determinism.

use aml_core::diagnostics::ErrorKind;
use aml_core::eval::{Interpreter, Output};
use aml_sim::description::M_PER_IN;
use aml_sim::{RobotModel, SimOptions, SimRobot, World};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Captures DISPLAY output.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<String>>);

impl Output for Captured {
    fn write(&mut self, text: &str) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).push_str(text);
    }
}

struct Run {
    robot: SimRobot,
    result: Result<(), ErrorKind>,
    output: String,
}

fn run(script: &str, world: Option<&str>) -> Run {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = match world {
        Some(file) => World::load_file(&repo().join(file)),
        None => World::workcell(),
    }
    .unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut interp = Interpreter::new();
    interp.attach_robot(Box::new(robot.clone()));
    interp.load_prelude().unwrap_or_else(|e| panic!("prelude: {e:?}"));
    let captured = Captured::default();
    interp.set_output(Box::new(captured.clone()));
    let path = repo().join(script);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let unit = interp.compile(script, &text).unwrap_or_else(|e| panic!("{script} does not compile: {e:?}"));
    let result = interp.run(&unit).map(|_| ()).map_err(|e| e.kind);
    let output = captured.0.lock().unwrap_or_else(|p| p.into_inner()).clone();
    Run { robot, result, output }
}

/// An object's position (in) and how far its Z axis leans from vertical (deg).
fn where_is(robot: &SimRobot, name: &str) -> (Vector3<f64>, f64) {
    let sim = robot.lock();
    let pose = sim.object_pose(name).unwrap_or_else(|| panic!("no object {name}"));
    let up = pose.rotation * Vector3::z();
    (pose.translation.vector / M_PER_IN, up.z.clamp(-1.0, 1.0).acos().to_degrees())
}

#[test]
fn the_bolt_ends_seated_in_the_bore() {
    let run = run("scripts/insert.aml", None);
    assert_eq!(run.result, Ok(()), "{}", run.output);
    let (tip, lean) = where_is(&run.robot, "bolt");
    // The bore is at <18, 15> and 3 in deep; the head rests on the beam's top face (Z = 3)
    // with the 1.5 in shaft down the bore.
    assert!((tip.x - 18.0).abs() < 0.02 && (tip.y - 15.0).abs() < 0.02, "bolt tip at {tip:?}");
    assert!((tip.z - 1.5).abs() < 0.02, "bolt tip at height {:.4}", tip.z);
    assert!(lean < 2.0, "the bolt leans {lean:.2} deg");
    assert!(run.robot.lock().held_object().is_none(), "the hand let go of the bolt");
}

#[test]
fn with_no_bolt_the_grasp_retries_then_aborts() {
    let run = run("scripts/insert.aml", Some("tests/worlds/no_bolt.toml"));
    assert_eq!(run.result, Err(ErrorKind::Abort), "{}", run.output);
    assert_eq!(run.output.matches("nothing between the fingers").count(), 3, "{}", run.output);
    let sim = run.robot.lock();
    assert!(sim.held_object().is_none());
    // Each miss closed on nothing (GRASP said so three times) and opened again to 1.2 in.
    let gripper = sim.positions()[6];
    assert!((gripper - 1.2).abs() < 1e-9, "gripper at {gripper}");
}

#[test]
fn with_the_bore_blocked_the_descent_trips_and_reports_no_hole() {
    let run = run("scripts/insert.aml", Some("tests/worlds/blocked_bore.toml"));
    assert_eq!(run.result, Err(ErrorKind::Abort), "{}", run.output);
    assert!(run.output.contains("no hole"), "{}", run.output);
    // The bolt is still in the hand, above the plug, not in the bore.
    let (tip, _) = where_is(&run.robot, "bolt");
    assert_eq!(run.robot.lock().held_object(), Some("bolt"));
    assert!(tip.z > 3.0, "bolt tip at height {:.4}", tip.z);
}

#[test]
fn runs_are_bit_identical() {
    let fingerprint = || {
        let run = run("scripts/insert.aml", None);
        let sim = run.robot.lock();
        let mut bits: Vec<u64> = sim.positions().iter().chain(sim.readings()).map(|v| v.to_bits()).collect();
        for (_, pose) in sim.object_poses() {
            let t = pose.translation.vector;
            let q = pose.rotation.quaternion().coords;
            bits.extend([t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits));
        }
        bits.push(sim.ticks());
        bits
    };
    assert_eq!(fingerprint(), fingerprint());
}

/// A guarded descent onto the bare table at several speeds: the arm starts decelerating at
/// the trip tick and stops within v²/(2·a) plus one tick of travel beyond the trip point.
#[test]
fn guarded_moves_stop_within_the_deceleration_distance() {
    use aml_core::robot::{MonitorSpec, MonitorTest, MoveOutcome, MoveRequest, Profile, StopFlag};
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let fz = model.sensors.iter().position(|s| s.name == "FZ").unwrap_or_else(|| panic!("no FZ"));
    let decel = 40.0;
    let mut report = Vec::new();
    for speed in [0.5, 1.0, 2.0, 5.0, 10.0] {
        let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = robot.lock();
        let stop = StopFlag::default();
        // Over an empty corner of the table, fingers 2 in above it.
        let over = MoveRequest {
            joints: vec![0, 1, 2],
            targets: vec![38.0, 28.0, 7.0],
            profile: None,
            speed: 1.0,
            monitors: Vec::new(),
        };
        sim.execute_move(&over, &stop).unwrap_or_else(|e| panic!("{e}"));
        let feel = MonitorSpec { sensors: vec![fz], test: MonitorTest::Outside, low: -1000.0, high: 8.0 };
        let down = MoveRequest {
            joints: vec![2],
            targets: vec![4.0],
            profile: Some(Profile { speed, accel: 40.0, decel }),
            speed: 1.0,
            monitors: vec![feel],
        };
        let outcome = sim.execute_move(&down, &stop).unwrap_or_else(|e| panic!("at {speed} in/s: {e}"));
        let MoveOutcome::Tripped(trip) = outcome else { panic!("at {speed} in/s the monitor never tripped") };
        let overshoot = trip.positions[2] - sim.positions()[2];
        let bound = speed * speed / (2.0 * decel) + speed * 0.001;
        report.push(format!(
            "{speed} in/s: trip at JZ {:.4} ({:.1} ozf), stopped {overshoot:.5} in later (bound {bound:.5})",
            trip.positions[2], trip.value
        ));
        assert!(overshoot <= bound + 1e-9, "{}", report.join("\n"));
        // The fingertips touch the table (Z = 0) at JZ = 5.
        assert!((trip.positions[2] - 5.0).abs() < 0.02, "{}", report.join("\n"));
    }
    eprintln!("{}", report.join("\n"));
}
