//! The classic tasks of `scripts/` on the simulated RS-1 from the library side: the insertion
//! task's failure paths on the worlds in `tests/worlds/` (the state they leave: the
//! gripper reopened, the bolt still held), determinism, guarded-move overshoot, mesh
//! fingers, and another arm. The classic tasks' outcomes themselves (the bolt seated, the
//! pallet filled, the tower moved) are AML tests in `tests/aml/`, run by `aml test`.

use aml_core::diagnostics::ErrorKind;
use aml_core::eval::{Interpreter, Output};
use aml_core::robot::{MonitorSpec, MonitorTest, MoveOutcome, MoveRequest, Profile, StopFlag, Trip};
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
    run_on(None, world, &[script])
}

/// Runs `scripts` in order in one session on `robot` (a companion file; the RS-1 when
/// `None`) in `world` (the workcell when `None`), all paths relative to the repository.
fn run_on(robot: Option<&str>, world: Option<&str>, scripts: &[&str]) -> Run {
    let model = match robot {
        Some(file) => RobotModel::load_file(&repo().join(file)),
        None => RobotModel::rs1(),
    }
    .unwrap_or_else(|e| panic!("{e}"));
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
    let mut result = Ok(());
    for script in scripts {
        let path = repo().join(script);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let unit = interp.compile(script, &text).unwrap_or_else(|e| panic!("{script} does not compile: {e:?}"));
        result = interp.run(&unit).map(|_| ()).map_err(|e| e.kind);
        if result.is_err() {
            break;
        }
    }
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

/// Over an empty corner of the table (fingertips 2 in above it), a guarded descent of JZ
/// at `speed` in/s (decelerating at `decel`) with a monitor tripping when `sensor` reads more
/// than `high`: the trip, and where JZ stopped.
fn guarded_descent(
    model: &RobotModel,
    sensor: &str,
    high: f64,
    speed: f64,
    decel: f64,
) -> Result<(Trip, f64), aml_core::robot::RobotFault> {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let sensor = model.sensors.iter().position(|s| s.name == sensor).unwrap_or_else(|| panic!("no {sensor}"));
    let robot = SimRobot::new(model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = robot.lock();
    let stop = StopFlag::default();
    let over = MoveRequest {
        joints: vec![0, 1, 2],
        targets: vec![38.0, 28.0, 7.0],
        via: vec![],
        profiles: vec![],
        duration: None,
        speed: 1.0,
        monitors: vec![],
        force: None,
    };
    sim.execute_move(&over, &stop).unwrap_or_else(|e| panic!("{e}"));
    let feel = MonitorSpec { sensors: vec![sensor], test: MonitorTest::Outside, low: -1000.0, high };
    let down = MoveRequest {
        joints: vec![2],
        targets: vec![4.0],
        via: vec![],
        profiles: vec![Profile { speed, accel: 40.0, decel }],
        duration: None,
        speed: 1.0,
        monitors: vec![feel],
        force: None,
    };
    match sim.execute_move(&down, &stop)? {
        MoveOutcome::Tripped(trip) => Ok((trip, sim.positions()[2])),
        MoveOutcome::Done => panic!("at {speed} in/s the monitor never tripped"),
    }
}

/// A guarded descent onto the bare table at speeds slow enough to stop below the safety
/// force: the arm starts decelerating at the trip tick, at JZ's maximum (40 in/s²) whatever
/// the move's own deceleration, and stops within v²/(2·a_max) plus one tick of travel beyond
/// the trip point.
#[test]
fn guarded_moves_stop_within_the_deceleration_distance() {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let max_decel = model.info().joints[2].max_accel;
    assert_eq!(max_decel, 40.0);
    let mut report = Vec::new();
    for (speed, programmed_decel) in [(0.25, 40.0), (0.5, 40.0), (0.5, 4.0), (0.5, 0.5)] {
        let (trip, stopped) = match guarded_descent(&model, "FZ", 8.0, speed, programmed_decel) {
            Ok(stop) => stop,
            Err(fault) => panic!("at {speed} in/s decelerating at {programmed_decel}: {fault}"),
        };
        let overshoot = trip.positions[2] - stopped;
        let bound = speed * speed / (2.0 * max_decel) + speed * 0.001;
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

/// A guarded descent too fast to stop below the safety force (80 ozf on the RS-1) is a
/// protective stop while it stops after the trip, as it would be before one: at 10 in/s
/// (the issue's `DMOVE(3, -4, <10, 40, 40>, FM)` from JZ 8) it ended 1 in inside the table at
/// 20,000 ozf, at 1 in/s the fingertips pressed 130 ozf each. Both now halt at the safety
/// force, a tick of travel beyond it at most, with `'COLLISION'` naming a finger and the table.
#[test]
fn a_guarded_move_that_cannot_stop_in_time_is_a_protective_stop() {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    for speed in [10.0, 1.0] {
        match guarded_descent(&model, "FZ", 10.0, speed, 40.0) {
            Err(aml_core::robot::RobotFault::Collision { bodies, force }) => {
                assert!(bodies[0].ends_with("finger") && bodies[1] == "table", "{speed} in/s: {bodies:?}");
                // One tick at 10 in/s is 0.01 in, 100 ozf at 10000 ozf/in.
                assert!(force > 80.0 && force < 80.0 + speed * 10.0 + 1.0, "{speed} in/s: {force} ozf");
            }
            Err(fault) => panic!("at {speed} in/s: {fault}"),
            Ok((trip, stopped)) => {
                panic!("at {speed} in/s tripped at JZ {} and stopped at {stopped}", trip.positions[2])
            }
        }
    }
}

/// An arm whose finger is a mesh feels the table with it as the box finger does: the RS-1
/// with its left finger's box replaced by the unit-cube mesh (test_data/meshes/cube.stl)
/// scaled to the same size.
#[test]
fn a_mesh_finger_touches_the_table_where_the_box_finger_does() {
    use aml_sim::description::{RS1_TOML, RS1_URDF};
    let finger = "<geometry><box size=\"0.02 0.01 0.087\"/></geometry>\n    </collision>";
    assert!(RS1_URDF.contains(finger), "the RS-1's finger changed; update this test");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/meshes/cube.stl");
    let mesh = format!(
        "<geometry><mesh filename=\"{}\" scale=\"0.02 0.01 0.087\"/></geometry>\n    </collision>",
        cube.display()
    );
    let urdf = RS1_URDF.replacen(finger, &mesh, 1);
    let trips: Vec<f64> = [RS1_URDF, urdf.as_str()]
        .iter()
        .map(|text| {
            let model = RobotModel::load(text, Some(RS1_TOML), Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
            guarded_descent(&model, "SLT", 4.0, 0.5, 40.0).unwrap_or_else(|e| panic!("{e}")).0.positions[2]
        })
        .collect();
    // The fingertips are at the table (Z = 0) when JZ is 5.
    assert!((trips[0] - 5.0).abs() < 0.01 && (trips[1] - trips[0]).abs() < 0.002, "tripped at {trips:?}");
}

/// Another arm: the peer benchmark's gantry (robots/bench/), in its own joint numbering
/// (JZ is a downward stroke, in metres in its URDF), runs the benchmark's grasp-and-carry job:
/// part0 is lifted 0.30 m, carried to (0.75, 0.15) m while the wrist yaws 90 degrees, and
/// let go there.
#[test]
fn the_gantry_arm_carries_a_part_in_the_benchmark_job() {
    let run = run_on(
        Some("robots/bench/gantry.toml"),
        Some("robots/bench/world.toml"),
        &["scripts/sim-jobs/keyframes.aml", "scripts/sim-jobs/grasp_carry.aml"],
    );
    assert_eq!(run.result, Ok(()), "{}", run.output);
    let sim = run.robot.lock();
    assert_eq!(sim.ticks(), 20_000, "{}", run.output);
    assert!(sim.held_object().is_none(), "{}", run.output);
    let part = sim.object_pose("part0").unwrap_or_else(|| panic!("no part0"));
    let at = part.translation.vector;
    // Released 3 mm above the table, it lies on it (its centre 6.5 mm up), turned 90 degrees
    // about Z with the wrist.
    assert!((at.x - 0.75).abs() < 0.005 && (at.y - 0.15).abs() < 0.005, "part0 at {at:?}\n{}", run.output);
    assert!((at.z - 0.0065).abs() < 0.001, "part0 at {at:?}\n{}", run.output);
    let long_axis = part.rotation * Vector3::x();
    assert!(long_axis.y.abs() > 0.999, "part0's long axis is {long_axis:?}\n{}", run.output);
    assert!(run.output.contains("job B: held"), "{}", run.output);
}
