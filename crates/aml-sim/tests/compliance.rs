//! Compliant moves (`FORCE`) on the simulated RS-1: the admittance controller reaches its
//! set-point quickly and holds it without ringing, keeps the normal force while sliding,
//! honours a force frame, and never takes a joint past its travel. Every tick's wrist
//! readings are recorded by an observer of the test's own.

use aml_core::eval::DiscardOutput;
use aml_sim::observe::{SimEvent, SimObserver, SimState};
use aml_sim::session::Role;
use aml_sim::{RobotModel, Session, SimOptions, SimRobot, World};
use std::sync::{Arc, Mutex};

/// One tick as the test sees it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: f64,
    /// FX, FY, FZ (ozf, tool frame).
    force: [f64; 3],
    /// JX, JY, JZ (in).
    xyz: [f64; 3],
}

#[derive(Clone, Default)]
struct Samples(Arc<Mutex<Vec<Sample>>>);

impl Samples {
    fn take(&self) -> Vec<Sample> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

struct Recorder {
    samples: Samples,
    /// FX, FY, FZ's indices among the readings.
    force: [usize; 3],
}

impl SimObserver for Recorder {
    fn tick(&mut self, state: &SimState<'_>) {
        let sample = Sample {
            t: state.time_s(),
            force: self.force.map(|i| state.readings[i]),
            xyz: [state.positions[0], state.positions[1], state.positions[2]],
        };
        self.samples.0.lock().unwrap_or_else(|p| p.into_inner()).push(sample);
    }

    fn event(&mut self, _: &SimState<'_>, _: &SimEvent<'_>) {}
}

fn session() -> (Session, Samples) {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let sensor = |name: &str| model.sensors.iter().position(|s| s.name == name).unwrap_or_else(|| panic!("{name}"));
    let force = [sensor("FX"), sensor("FY"), sensor("FZ")];
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut session = Session::new(robot, Box::new(DiscardOutput)).unwrap_or_else(|e| panic!("{e}"));
    let samples = Samples::default();
    session.host().observe(Box::new(Recorder { samples: samples.clone(), force }));
    (session, samples)
}

fn run(session: &mut Session, text: &str) -> Result<(), String> {
    let unit = session.compile("test", text, Role::Program).map_err(|e| format!("{e:?}"))?;
    session.run(&unit).map(|_| ()).map_err(|e| format!("[{}] {}", e.kind.code(), e.message))
}

/// Open space above the table, clear of the beam, the pallet, the feeder and the tray: the
/// fingertips 0.05 in above it.
const OVER_TABLE: &str = "MOVE(ARM, <14, 18, 5.05, 0, 0, 0>);";

/// The extremes of FZ over the samples after `from` (s).
fn fz_range(seen: &[Sample], from: f64) -> (f64, f64) {
    seen.iter()
        .filter(|s| s.t >= from)
        .map(|s| s.force[2])
        .fold((f64::MAX, f64::MIN), |(lo, hi), f| (lo.min(f), hi.max(f)))
}

fn first_touch(seen: &[Sample]) -> f64 {
    seen.iter().find(|s| s.force[2] > 0.5).unwrap_or_else(|| panic!("the tool never touched")).t
}

#[test]
fn pressing_on_the_table_reaches_the_set_point_within_a_third_of_a_second_and_holds_it() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    run(&mut session, "DMOVE(JZ, 0, FORCE(FZ, 10), 2);").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let (start, end) = (seen[0].t, seen[seen.len() - 1].t);
    // The move lasts its duration (and the few ticks the axis takes to come to rest).
    assert!((end - start - 2.0).abs() < 0.01, "{start} to {end}");
    let touch = first_touch(&seen);
    let reached = seen.iter().find(|s| s.t > touch && (s.force[2] - 10.0).abs() <= 1.0).map(|s| s.t - touch);
    assert!(reached.is_some_and(|r| r < 0.3), "10 +- 1 ozf reached {reached:?} s after the touch");
    let (lo, hi) = fz_range(&seen, touch + 0.3);
    assert!(lo >= 9.0 && hi <= 11.0 && hi - lo <= 1.0, "FZ between {lo} and {hi} once there");
    // Never pressed through the set-point on the way.
    let (_, peak) = fz_range(&seen, start);
    assert!(peak <= 11.0, "FZ peaked at {peak}");
}

#[test]
fn without_a_duration_the_move_ends_once_the_force_has_settled() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    run(&mut session, "DMOVE(JZ, 0, FORCE(FZ, 10));").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let touch = first_touch(&seen);
    let end = seen[seen.len() - 1].t;
    // Settled: within 0.5 ozf for 0.1 s (the RS-1's [compliance]).
    assert!(end > touch + 0.1 && end < touch + 0.3, "touched at {touch}, ended at {end}");
    assert!((seen[seen.len() - 1].force[2] - 10.0).abs() <= 0.5);
}

#[test]
fn sliding_along_the_table_keeps_the_normal_force() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    run(&mut session, "DMOVE(JZ, 0, FORCE(FZ, 10));").unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    // X stays position-controlled: 6 in along the table at 1 in/s while Z presses.
    run(&mut session, "DMOVE(JX, -6, <1, 10, 10>, FORCE(FZ, 10));").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let last = seen[seen.len() - 1];
    assert!((last.xyz[0] - 8.0).abs() < 1e-9, "JX at {}", last.xyz[0]);
    let (lo, hi) = fz_range(&seen, seen[0].t);
    assert!(lo >= 8.0 && hi <= 12.0, "FZ between {lo} and {hi} while sliding");
}

#[test]
fn sliding_along_the_top_of_the_beam_keeps_the_normal_force() {
    let (mut session, samples) = session();
    // The beam's top is Z = 3, from X = 16 to 20 and Y = 9 to 21, its bore at Y = 15; the
    // fingertips are 1.5 in either side of the tool in Y.
    run(&mut session, "MOVE(ARM, <18, 11, 8.05, 0, 0, 0>); DMOVE(JZ, 0, FORCE(FZ, 10));")
        .unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    run(&mut session, "MOVE(JY, 13, <1, 10, 10>, FORCE(FZ, 10));").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let (lo, hi) = fz_range(&seen, seen[0].t);
    assert!(lo >= 8.0 && hi <= 12.0, "FZ between {lo} and {hi} while sliding");
    assert!((seen[seen.len() - 1].xyz[1] - 13.0).abs() < 1e-9);
}

#[test]
fn a_force_frame_names_its_own_axes() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    // The world frame: its Z is up, so pressing down is -10 along it.
    let world = "<<0, 0, 0>, EULERROT(<0, 0, 0>)>";
    run(&mut session, &format!("DMOVE(JZ, 0, FORCE(FZ, -10, {world}));")).unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    assert!((seen[seen.len() - 1].force[2] - 10.0).abs() <= 0.5, "{:?}", seen[seen.len() - 1]);

    // A frame tilted 30 degrees about X: its Z axis runs down and towards -Y, so the tool
    // moves that way, and presses until the force along that axis is 10 ozf, which is a
    // normal force of 10 / cos 30.
    run(&mut session, "DMOVE(JZ, 0.05);").unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    let tilted = "<<0, 0, 0>, EULERROT(<150, 0, 0>)>";
    run(&mut session, &format!("DMOVE(JZ, 0, FORCE(FZ, 10, {tilted}));")).unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let (first, last) = (seen[0], seen[seen.len() - 1]);
    let expected = 10.0 / 30f64.to_radians().cos();
    assert!((last.force[2] - expected).abs() <= 0.5, "FZ {} for {expected}", last.force[2]);
    let (dy, dz) = (last.xyz[1] - first.xyz[1], last.xyz[2] - first.xyz[2]);
    assert!(dz < -0.04, "the tool went down {dz}");
    assert!((dy / dz - 30f64.to_radians().tan()).abs() < 0.01, "along the tilted axis: dy {dy} dz {dz}");
}

#[test]
fn a_compliant_move_never_takes_a_joint_past_its_travel() {
    let (mut session, samples) = session();
    // JX's travel ends at 40 in; pushing along the tool's X (world X with the wrist at 0)
    // in open air seeks contact until the joint's travel stops it.
    run(&mut session, "MOVE(ARM, <39.95, 22, 15, 0, 0, 0>);").unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    run(&mut session, "DMOVE(JZ, 0, FORCE(FX, 10), 1);").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let furthest = seen.iter().map(|s| s.xyz[0]).fold(f64::MIN, f64::max);
    assert!(furthest <= 40.0, "JX went to {furthest}");
    assert!(furthest > 39.99, "JX stopped at {furthest}, short of its travel");
}

#[test]
fn a_move_can_give_its_own_compliance() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    // Seeking at 0.05 in/s instead of 0.1: the table is touched after 1 s instead of 0.5.
    run(&mut session, "DMOVE(JZ, 0, FORCE(FZ, 10, <0, 200, 0.05>));").unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    let touch = first_touch(&seen) - seen[0].t;
    assert!((touch - 1.0).abs() < 0.02, "touched after {touch} s");
    // A spring of 10 ozf/in towards a path 0.1 in below the table presses 1 ozf harder.
    run(&mut session, "DMOVE(JZ, 0.1); DMOVE(JZ, -0.2, FORCE(FZ, 10, <10, 200>));").unwrap_or_else(|e| panic!("{e}"));
    let last = samples.take().pop().unwrap_or_else(|| panic!("no ticks"));
    assert!((last.force[2] - 11.0).abs() <= 0.5, "FZ {}", last.force[2]);
}

#[test]
fn a_monitor_ends_a_compliant_move() {
    let (mut session, samples) = session();
    run(&mut session, OVER_TABLE).unwrap_or_else(|e| panic!("{e}"));
    samples.take();
    let program = "M = MONITOR(FZ, OUTSIDE, -1000, 5); DMOVE(JZ, 0, FORCE(FZ, 10), M, 2); T = QMONITOR(M);";
    run(&mut session, program).unwrap_or_else(|e| panic!("{e}"));
    let seen = samples.take();
    assert!(seen[seen.len() - 1].t - seen[0].t < 1.0, "the move ran on");
    let tripped = session.interp().global("T").and_then(|v| v.as_f64());
    assert_eq!(tripped, Some(1.0));
}

/// The tool pointing down but tilted 2 degrees about its X axis, so that one fingertip (they
/// are 1.5 in either side of the tool point along its Y) is 0.1 in lower than the other.
const TILTED: &str = "MOVEF(DOT(<<14, 18, 0.2>, EULERROT(<180, 0, 0>)>, <<0, 0, 0>, EULERROT(<2, 0, 0>)>));";

#[test]
fn a_torque_axis_levels_the_tool_on_the_table() {
    let (mut session, _) = session();
    run(&mut session, TILTED).unwrap_or_else(|e| panic!("{e}"));
    // Press 10 ozf while TX yields to zero torque: the tool turns about its point until both
    // fingertips bear alike.
    let program = "MOVE(ARM, QPOSITION(ARM), FORCE(<FZ, TX>, <10, 0>)); F = QFRAME(); S = SENSOR(<SLT, SRT, TX, FZ>);";
    run(&mut session, program).unwrap_or_else(|e| panic!("{e}"));
    let value = |name: &str| session.interp().global(name).unwrap_or_else(|| panic!("no {name}"));
    let numbers = |v: &aml_core::value::Value| -> Vec<f64> {
        fn flat(v: &aml_core::value::Value, out: &mut Vec<f64>) {
            match v.as_agg() {
                Some(items) => items.iter().for_each(|i| flat(i, out)),
                None => out.extend(v.as_f64()),
            }
        }
        let mut out = Vec::new();
        flat(v, &mut out);
        out
    };
    let (frame, sensors) = (numbers(&value("F")), numbers(&value("S")));
    // The tool's Z axis (the rotation's third column) points straight down again.
    let tilt = frame[11].abs().min(1.0).acos().to_degrees();
    assert!(tilt < 0.05, "still tilted {tilt} degrees: {frame:?}");
    let [left, right, tx, fz] = [sensors[0], sensors[1], sensors[2], sensors[3]];
    assert!(tx.abs() <= 0.5 && (fz - 10.0).abs() <= 0.5, "TX {tx}, FZ {fz}");
    assert!((left - right).abs() < 1.0 && left > 3.0, "the fingertips bear {left} and {right} ozf");
}

#[test]
fn without_the_torque_axis_the_tool_stays_tilted() {
    let (mut session, _) = session();
    run(&mut session, TILTED).unwrap_or_else(|e| panic!("{e}"));
    run(&mut session, "MOVE(ARM, QPOSITION(ARM), FORCE(FZ, 10)); F = QFRAME(); S = SENSOR(<SLT, SRT>);")
        .unwrap_or_else(|e| panic!("{e}"));
    let sensors = session.interp().global("S").unwrap_or_else(|| panic!("no S"));
    let tips: Vec<f64> = sensors.as_agg().map(|a| a.iter().filter_map(|v| v.as_f64()).collect()).unwrap_or_default();
    // One fingertip bears it all.
    assert!(tips.len() == 2 && (tips[0] - tips[1]).abs() > 8.0, "the fingertips bear {tips:?}");
}

#[test]
fn a_set_point_beyond_the_safety_force_is_refused() {
    let (mut session, _) = session();
    let error = run(&mut session, "DMOVE(JZ, 0, FORCE(FZ, 100));").err();
    assert_eq!(
        error.as_deref(),
        Some("[ROBOT] FORCE's set-point 100.0 ozf on FZ is beyond the safety force of 80.0 ozf")
    );
}
