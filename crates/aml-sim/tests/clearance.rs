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
    let space = Space { lower: vec![0.0, 0.0, 0.0], upper: vec![40.0, 30.0, 24.0], weights: vec![1.0, 1.0, 1.0] };
    let (start, goal) = ([13.0, 15.0, 6.5], [24.0, 15.0, 6.5]);
    let mut clear = |q: &[f64]| clearance.clear(&model, &to_joints(q));
    assert!(clear(&start) && clear(&goal));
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
    let mut clear = |q: &[f64]| clearance.clear(&model, &to_joints(q));
    let again = plan(&space, &start, &goal, &limits, 1, &mut clear, &|| false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(again.waypoints, path.waypoints);
}
