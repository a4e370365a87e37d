//! The arm's clearance from the world (`physics::clearance`) on the RS-1 in its workcell,
//! and a collision-free path planned with it (`aml_plan::motion`) over the beam.

use aml_plan::motion::{Limits, Space, plan};
use aml_sim::cell;
use aml_sim::description::RobotModel;
use aml_sim::physics::clearance::Clearance;

fn setup(margin_in: f64) -> (RobotModel, Clearance) {
    let model = cell::robot_model(None).unwrap_or_else(|e| panic!("{e}"));
    let world = cell::world(None).unwrap_or_else(|e| panic!("{e}"));
    let objects: Vec<_> = world.objects.iter().map(|o| (o.world_pose, o)).collect();
    let clearance = Clearance::new(&model, 0, &objects, margin_in).unwrap_or_else(|e| panic!("{e}"));
    (model, clearance)
}

/// The RS-1's joints with the tool (wrist at zero, pointing down) at `x, y, z` inches and the
/// fingers `opening` apart: the tool point is 5 in below the ram's JZ.
fn tool_at(x: f64, y: f64, z: f64, opening: f64) -> Vec<f64> {
    vec![x, y, z + 5.0, 0.0, 0.0, 0.0, opening]
}

#[test]
fn the_arm_up_high_is_clear_and_near_the_table_is_not() {
    let (model, clearance) = setup(0.1);
    assert!(clearance.clear(&model, &tool_at(20.0, 15.0, 15.0, 1.0)));
    // The fingertips 0.05 in above the table, away from everything else.
    let low = tool_at(15.0, 5.0, 0.05, 0.0);
    let (distance, link, object) = clearance.nearest(&model, &low).unwrap_or_else(|| panic!("nothing near"));
    assert!(distance > 0.0 && distance < 0.1 * 0.0254, "{distance}");
    assert!(link.contains("finger") && object == "table", "{link} {object}");
    let (model, tight) = setup(0.01);
    assert!(tight.clear(&model, &low));
    // Into the beam (its top face is 3 in up): not clear, at any margin.
    let (model, none) = setup(0.0);
    assert!(!none.clear(&model, &tool_at(18.0, 15.0, 2.0, 0.0)));
}

/// From beside the beam to the other side of it, low: the straight move would go through
/// the beam; the planner goes over it, and every segment is clear when checked ten times as
/// finely as it checked, against the world with no margin at all.
#[test]
fn a_path_over_the_beam_is_clear_all_the_way() {
    let (model, clearance) = setup(0.1);
    let (_, exact) = setup(0.0);
    let to_joints = |q: &[f64]| tool_at(q[0], q[1], q[2] - 5.0, 1.0);
    // X, Y, Z of the ram (in): the RS-1's travel.
    let space = Space {
        lower: vec![0.0, 0.0, 0.0],
        upper: vec![40.0, 30.0, 24.0],
        weights: vec![1.0, 1.0, 1.0],
        orthogonal: vec![vec![0, 1, 2]],
    };
    let (start, goal) = ([13.0, 15.0, 6.5], [24.0, 15.0, 6.5]);
    let mut clear = |q: &[f64]| clearance.clear(&model, &to_joints(q)).then_some(0.0);
    assert!(clear(&start).is_some() && clear(&goal).is_some());
    let limits = Limits { resolution: 0.05, step: 3.0, ..Limits::default() };
    let path = plan(&space, &start, &goal, &limits, 1, &mut clear, &|| false).unwrap_or_else(|e| panic!("{e}"));
    assert!(path.waypoints.len() > 2, "{:?}", path.waypoints);
    for w in path.waypoints.windows(2) {
        for i in 0..=200 {
            let t = f64::from(i) / 200.0;
            let q: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect();
            assert!(exact.clear(&model, &to_joints(&q)), "{q:?} touches: {:?}", exact.nearest(&model, &to_joints(&q)));
        }
    }
    // It went over (the ram above the beam's top with the fingers' 3.4 in below the tool).
    assert!(path.waypoints.iter().any(|q| q[2] - 5.0 > 3.0), "{:?}", path.waypoints);
    // The same seed, the same path.
    let mut clear = |q: &[f64]| clearance.clear(&model, &to_joints(q)).then_some(0.0);
    let again = plan(&space, &start, &goal, &limits, 1, &mut clear, &|| false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.waypoints, path.waypoints);
}

/// The simulator's own planning (`Sim::plan_path`, FREEMOVE's) across the wall of
/// `tests/worlds/wall.toml` (and past the beam) with all six tool joints: the corners it
/// returns make a path whose every segment, checked 400 times, keeps the arm clear of the
/// world with no margin, and that goes over the wall or round its end. The same seed plans
/// the same path, and the move through its corners arrives.
#[test]
fn the_simulator_plans_over_the_wall_in_six_joints() {
    use aml_core::robot::{MoveOutcome, MoveRequest, StopFlag};
    use aml_sim::{SimOptions, SimRobot, World};
    let model = cell::robot_model(None).unwrap_or_else(|e| panic!("{e}"));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/worlds");
    let world = World::load_file(&dir.join("wall.toml")).unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = robot.lock();
    let stop = StopFlag::default();
    let joints: Vec<usize> = (0..6).collect();
    let to = |targets: Vec<f64>| MoveRequest { joints: joints.clone(), targets, speed: 1.0, ..MoveRequest::default() };
    // Up, over the wall (12 in tall at X = 13) and down on its near side.
    let start = vec![10.0, 16.0, 8.0, 0.0, 0.0, 0.0];
    for high in [vec![20.0, 15.0, 24.0, 0.0, 0.0, 0.0], vec![10.0, 16.0, 24.0, 0.0, 0.0, 0.0], start.clone()] {
        assert_eq!(sim.execute_move(&to(high), &stop), Ok(MoveOutcome::Done));
    }
    let goal = vec![24.0, 8.0, 8.0, 0.0, 0.0, 0.0];
    let planned = sim.plan_path(&joints, &goal, &stop).unwrap_or_else(|e| panic!("{e}"));
    assert!(!planned.via.is_empty(), "{planned:?}");
    let objects: Vec<_> = world.objects.iter().map(|o| (o.world_pose, o)).collect();
    let exact = Clearance::new(&model, 0, &objects, 0.0).unwrap_or_else(|e| panic!("{e}"));
    let opening = sim.positions()[6];
    let mut corners = vec![start.clone()];
    corners.extend(planned.via.iter().cloned());
    corners.push(goal.clone());
    for w in corners.windows(2) {
        for i in 0..=400 {
            let t = f64::from(i) / 400.0;
            let mut q: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| a + (b - a) * t).collect();
            q.push(opening);
            assert!(exact.clear(&model, &q), "{q:?} touches: {:?}", exact.nearest(&model, &q));
        }
    }
    // Over the wall (the tool point, at the fingertips 5 in below the ram's JZ, above its
    // top) or round its back end (Y beyond 22).
    assert!(corners.iter().any(|q| q[2] - 5.0 > 12.0 || q[1] > 22.0), "{corners:?}");
    let again = sim.plan_path(&joints, &goal, &stop).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again, planned);
    // Run through the corners as one move: it arrives, touching nothing on the way.
    let mut request = to(goal.clone());
    request.via = planned.via.clone();
    assert_eq!(sim.execute_move(&request, &stop), Ok(MoveOutcome::Done));
    let at: Vec<f64> = sim.positions()[..6].to_vec();
    assert_eq!(at, goal);
}
