//! The physics of the arm and workcell: objects left alone stay put, free objects fall and
//! settle, the arm touches what it drives into, and runs are bit-for-bit repeatable.

use aml_sim::physics::{Body, Physics, PhysicsParams};
use aml_sim::trajectory::{JointMove, Profile};
use aml_sim::{RobotModel, World};
use nalgebra::Vector3;
use std::path::Path;

const IN: f64 = 0.0254;

/// One move of every joint from `start` to `target`, at 10 (in or deg)/s and 40 /s².
fn profile_between(start: &[f64], target: &[f64]) -> Profile {
    let moves: Vec<JointMove> = start
        .iter()
        .zip(target)
        .map(|(&s, &t)| JointMove {
            start: s,
            target: t,
            max_speed: 10.0,
            max_accel: 40.0,
            max_decel: 40.0,
            stop_decel: 40.0,
        })
        .collect();
    Profile::new(&moves)
}

fn rs1() -> RobotModel {
    RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"))
}

/// Home: above everything, fingers open.
const HOME: [f64; 7] = [20.0, 15.0, 20.0, 0.0, 0.0, 0.0, 3.0];

#[test]
fn objects_left_alone_keep_their_poses() {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let mut physics = Physics::new(&rs1(), &world, &HOME, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2000 {
        physics.command(&HOME);
        physics.step();
    }
    for (idx, object) in world.objects.iter().enumerate() {
        let pose = physics.object_pose(idx).unwrap_or_else(|| panic!("no pose for {}", object.name));
        let moved = (pose.translation.vector - object.world_pose.translation.vector).norm() / IN;
        let turned = (pose.rotation.inverse() * object.world_pose.rotation).angle().to_degrees();
        assert!(moved < 0.01, "{} moved {moved:.4} in", object.name);
        assert!(turned < 0.5, "{} turned {turned:.3} deg", object.name);
    }
    assert!(physics.contacts().iter().all(|c| !matches!(c.first, Body::Link(_))), "the arm at home touches nothing");
}

/// A table, and a 1 in cube let go of with its bottom 2.5 in above it.
const CUBE_OVER_TABLE: &str = "[[objects]]\nname = \"table\"\nfixed = true\nposition_in = [20, 15, -0.5]\n\
    shapes = [{ kind = \"box\", size_in = [60, 40, 1] }]\n\
    [[objects]]\nname = \"cube\"\nmass_kg = 0.1\nposition_in = [10, 10, 3]\n\
    shapes = [{ kind = \"box\", size_in = [1, 1, 1] }]\n";

#[test]
fn a_dropped_part_falls_and_settles_on_the_table() {
    let world = World::load(CUBE_OVER_TABLE, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    let mut physics = Physics::new(&rs1(), &world, &HOME, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..1500 {
        physics.command(&HOME);
        physics.step();
    }
    let pose = physics.object_pose(1).unwrap_or_else(|| panic!("no cube"));
    let height_in = pose.translation.vector.z / IN;
    assert!((height_in - 0.5).abs() < 0.02, "the cube rests at {height_in:.4} in");
    let resting = physics.contacts().into_iter().find(|c| c.second == Body::Object(1) || c.first == Body::Object(1));
    let force = resting.map(|c| c.world_force_n.norm()).unwrap_or(0.0);
    // The table carries the cube's weight, about 0.98 N.
    assert!((force - 0.981).abs() < 0.1, "contact force {force:.3} N");
}

/// A part let go of in mid-air falls (it starts at rest, but not for long), lands and then
/// sleeps within a few tenths of a second (`PhysicsParams::sleep_after_s`), where it landed;
/// with rapier's own half second it sleeps 0.3 s later, within 0.1 mm of the same place.
#[test]
fn a_dropped_part_sleeps_soon_after_it_lands() {
    let world = World::load(CUBE_OVER_TABLE, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    let drop = |sleep_after_s: f64| {
        let params = PhysicsParams { sleep_after_s, ..PhysicsParams::default() };
        let mut physics = Physics::new(&rs1(), &world, &HOME, &params).unwrap_or_else(|e| panic!("{e}"));
        let mut landed = None;
        for tick in 1..=3000 {
            physics.command(&HOME);
            physics.step();
            let z = physics.object_pose(1).map_or(f64::NAN, |p| p.translation.vector.z / IN);
            if landed.is_none() && z < 0.51 {
                landed = Some(tick);
            }
            if physics.object_asleep(1) {
                return (landed, tick, z);
            }
        }
        panic!("the cube never slept (sleeping after {sleep_after_s} s)");
    };
    let (landed, slept, z) = drop(0.2);
    // 2.5 in (64 mm) down from rest takes 0.114 s.
    let landed = landed.unwrap_or_else(|| panic!("asleep at {z:.4} in before it landed"));
    assert!((105..125).contains(&landed), "landed at tick {landed}");
    assert!(slept > landed + 100 && slept < landed + 600, "landed at tick {landed}, slept at {slept}");
    assert!((z - 0.5).abs() < 0.02, "asleep at {z:.4} in");
    let (_, slept_later, z_later) = drop(0.5);
    assert!(slept_later > slept + 200, "slept at tick {slept_later} with 0.5 s, {slept} with 0.2 s");
    assert!((z_later - z).abs() < 0.004, "rests at {z_later:.5} in with 0.5 s, {z:.5} in with 0.2 s");
}

#[test]
fn the_arm_touches_what_it_is_driven_into() {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let model = rs1();
    let mut physics = Physics::new(&model, &world, &HOME, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
    // Down over an empty part of the table until the fingertips are 0.1 in into it.
    let mut start = HOME;
    start[0] = 30.0;
    start[1] = 25.0;
    let mut target = start;
    target[2] = 4.9;
    let profile = profile_between(&start, &target);
    let n_ticks = (profile.duration() / 0.001).ceil() as usize + 10;
    let mut touched = None;
    for tick in 1..=n_ticks {
        physics.command(&profile.positions(tick as f64 * 0.001));
        physics.step();
        if let Some(contact) = physics.contacts().into_iter().find(|c| matches!(c.first, Body::Link(_))) {
            touched = Some((tick, contact));
            break;
        }
    }
    let (_, contact) = touched.unwrap_or_else(|| panic!("the fingers never touched the table"));
    let names = (physics.body_name(contact.first).to_string(), physics.body_name(contact.second).to_string());
    assert!(names.0.ends_with("finger"), "{names:?}");
    assert_eq!(names.1, "table");
}

#[test]
fn runs_are_bit_identical() {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let model = rs1();
    let run = || {
        let mut physics =
            Physics::new(&model, &world, &HOME, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
        // Sweep the open fingers through the nine parts on the tray, knocking them about.
        let start = [26.0, 6.0, 5.6, 0.0, 0.0, 0.0, 3.0];
        let target = [38.0, 6.0, 5.6, 30.0, 0.0, 0.0, 3.0];
        let profile = profile_between(&start, &target);
        for tick in 0..1500 {
            physics.command(&profile.positions(tick as f64 * 0.001));
            physics.step();
        }
        (0..world.objects.len())
            .filter_map(|idx| physics.object_pose(idx))
            .flat_map(|pose| {
                let t: Vector3<f64> = pose.translation.vector;
                let q = pose.rotation.quaternion().coords;
                [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
            })
            .collect::<Vec<u64>>()
    };
    let first = run();
    assert_eq!(first, run());
}

fn meshes() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/meshes")
}

/// A fixed object's mesh collides as the triangles themselves (a concave tray holds what is
/// dropped into its pocket); a free object's as its convex hull (a mesh cube lands flat).
#[test]
fn a_mesh_part_dropped_into_a_mesh_tray_settles_in_the_pocket() {
    let text = "[[objects]]\nname = \"table\"\nfixed = true\nposition_in = [20, 15, -0.5]\n\
                shapes = [{ kind = \"box\", size_in = [60, 40, 1] }]\n\
                [[objects]]\nname = \"tray\"\nfixed = true\nposition_in = [10, 10, 0]\n\
                shapes = [{ kind = \"mesh\", file = \"tray.obj\" }]\n\
                [[objects]]\nname = \"cube\"\nmass_kg = 0.1\nposition_in = [10.2, 9.9, 2]\n\
                shapes = [{ kind = \"mesh\", file = \"cube.stl\" }]\n";
    let world = World::load(text, &meshes()).unwrap_or_else(|e| panic!("{e}"));
    let mut physics = Physics::new(&rs1(), &world, &HOME, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2000 {
        physics.command(&HOME);
        physics.step();
    }
    let pose = physics.object_pose(2).unwrap_or_else(|| panic!("no cube"));
    let at = pose.translation.vector / IN;
    // The pocket's floor is 0.25 in up and 2.5 in across: the 1 in cube's centre rests at
    // 0.75 in, inside the walls, upright.
    assert!((at.z - 0.75).abs() < 0.02, "the cube rests at {at:?}");
    assert!((at.x - 10.0).abs() < 0.75 && (at.y - 10.0).abs() < 0.75, "the cube left the pocket: {at:?}");
    let tilt = (pose.rotation * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees();
    assert!(tilt < 1.0 || (tilt - 90.0).abs() < 1.0 || (tilt - 180.0).abs() < 1.0, "tilted {tilt:.2} deg");
}

/// What one tick left.
struct TickRecord {
    /// Whether rapier's step was skipped.
    free: bool,
    /// The bits of every link and object pose, of the robot's contacts and of whether a line
    /// through the held part meets it.
    bits: Vec<u64>,
    /// Whether the held part touched the table.
    on_table: bool,
    /// Whether a line through part1 meets it (the fingers' light beam would).
    beam: bool,
}

fn pose_bits(pose: &nalgebra::Isometry3<f64>) -> [u64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion().coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
}

/// Settles the workcell, takes hold of part1 on the tray, lifts it, carries it over open
/// table, presses it 0.05 in into the table and lifts it again.
fn carry_a_part_into_the_table(free_ticks: bool) -> Vec<TickRecord> {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let model = rs1();
    let params = PhysicsParams { free_ticks, ..PhysicsParams::default() };
    let mut physics = Physics::new(&model, &world, &HOME, &params).unwrap_or_else(|e| panic!("{e}"));
    let part = world.objects.iter().position(|o| o.name == "part1").unwrap_or_else(|| panic!("no part1"));
    let mut records = Vec::new();
    let mut record = |physics: &mut Physics| {
        let mut bits = Vec::new();
        let mut on_table = false;
        for link in 0..model.links.len() {
            bits.extend(physics.link_pose(link).map(|p| pose_bits(&p)).unwrap_or_default());
        }
        for object in 0..world.objects.len() {
            bits.extend(physics.object_pose(object).map(|p| pose_bits(&p)).unwrap_or_default());
        }
        for contact in physics.robot_contacts(1.0e5) {
            let side = |b: Body| match b {
                Body::Link(i) => i as u64,
                Body::Object(i) => 1000 + i as u64,
            };
            on_table |= contact.robot == Body::Object(part) && contact.other == Body::Object(0);
            bits.extend([side(contact.robot), side(contact.other), contact.depth_m.to_bits()]);
            bits.extend(contact.force_n.iter().chain(contact.point_m.iter()).map(|v| v.to_bits()));
        }
        let beam = physics.object_pose(part).is_some_and(|at| {
            let centre = at.translation.vector + Vector3::new(0.0, 0.0, 0.5 * IN);
            let across = Vector3::new(2.0 * IN, 0.0, 0.0);
            physics.segment_hits(&(centre - across), &(centre + across)) == Some(Body::Object(part))
        });
        records.push(TickRecord { free: physics.last_tick_free(), bits, on_table, beam });
    };
    let mut at = HOME;
    for _ in 0..1500 {
        physics.command(&at);
        physics.step();
        record(&mut physics);
    }
    let tool = |poses: &[nalgebra::Isometry3<f64>]| poses[model.arms[0].tool_link];
    let start_tool = tool(&physics.command(&at));
    let part_pose = physics.object_pose(part).unwrap_or_else(|| panic!("no part pose"));
    let in_tool = start_tool.inverse() * part_pose;
    physics.hold(part);
    // The part starts 0.25 in up, on the tray: joint 3 at 19.7 puts it 0.05 in into the table.
    let legs = [[20.0, 15.0, 25.0], [30.0, 25.0, 25.0], [30.0, 25.0, 19.7], [30.0, 25.0, 25.0]];
    for leg in legs {
        let mut target = at;
        target[..3].copy_from_slice(&leg);
        let profile = profile_between(&at, &target);
        let ticks = (profile.duration() / 0.001).ceil() as usize + 20;
        for tick in 1..=ticks {
            let poses = physics.command(&profile.positions(tick as f64 * 0.001));
            physics.move_held(part, &(tool(&poses) * in_tool));
            physics.step();
            record(&mut physics);
        }
        at = target;
    }
    records
}

/// A tick clear of everything skips rapier's step (see `Physics::step`) and must leave
/// exactly what the full step leaves: the same poses, contacts and beam, to the bit, on the
/// way through free space, into contact with the table and out again.
#[test]
fn free_ticks_leave_what_full_steps_leave() {
    let free = carry_a_part_into_the_table(true);
    let full = carry_a_part_into_the_table(false);
    assert_eq!(free.len(), full.len());
    let skipped = free.iter().filter(|r| r.free).count();
    assert!(full.iter().all(|r| !r.free), "free ticks were taken with them turned off");
    // The lift, the carry and most of the way down and up are clear of everything.
    assert!(skipped > free.len() / 2, "only {skipped} of {} ticks were free", free.len());
    for (tick, (a, b)) in free.iter().zip(&full).enumerate() {
        assert!(a.bits == b.bits, "tick {tick} differs");
        assert!(a.beam, "tick {tick}: a line through the part misses it");
    }
    // The press into the table was felt (a contact on the held part), and not on a free tick.
    let pressed: Vec<usize> = free.iter().enumerate().filter(|(_, r)| r.on_table).map(|(i, _)| i).collect();
    assert!(!pressed.is_empty(), "the part never touched the table");
    // Full steps begin 2 mm out (FREE_MARGIN_M): at 10 in/s, 7 ticks before the touch.
    assert!(
        pressed.iter().all(|&i| free[i.saturating_sub(5)..=i].iter().all(|r| !r.free)),
        "a free tick within 5 ticks of a contact"
    );
}

/// Straight down from home into the table at 10 in/s, with and without free ticks: the same
/// contacts tick by tick, and full steps from before the fingertips get there (the arm is
/// looked at again for clearance after every 10 mm it moves, see `Physics::step`).
#[test]
fn free_ticks_stop_before_the_arm_meets_the_table() {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let model = rs1();
    let run = |free_ticks: bool| {
        let params = PhysicsParams { free_ticks, ..PhysicsParams::default() };
        let mut physics = Physics::new(&model, &world, &HOME, &params).unwrap_or_else(|e| panic!("{e}"));
        let mut start = HOME;
        start[0] = 30.0;
        start[1] = 25.0;
        for _ in 0..1500 {
            physics.command(&start);
            physics.step();
        }
        let mut target = start;
        target[2] = 4.9;
        let profile = profile_between(&start, &target);
        let ticks = (profile.duration() / 0.001).ceil() as usize + 10;
        (1..=ticks)
            .map(|tick| {
                physics.command(&profile.positions(tick as f64 * 0.001));
                physics.step();
                let contacts: Vec<u64> = physics
                    .robot_contacts(1.0e5)
                    .iter()
                    .flat_map(|c| [c.depth_m.to_bits(), c.force_n.x.to_bits(), c.force_n.z.to_bits()])
                    .collect();
                (physics.last_tick_free(), contacts)
            })
            .collect::<Vec<_>>()
    };
    let (free, full) = (run(true), run(false));
    let first = free.iter().position(|(_, c)| !c.is_empty()).unwrap_or_else(|| panic!("never touched the table"));
    assert!(free[..first].iter().filter(|(f, _)| *f).count() > first / 2, "few free ticks on the way down");
    assert!(free[first.saturating_sub(5)..].iter().all(|(f, _)| !f), "a free tick near the table");
    for (tick, (a, b)) in free.iter().zip(&full).enumerate() {
        assert_eq!(a.1, b.1, "tick {tick}");
    }
}

/// How a 1 in cube dropped 2.5 in onto the table lands: the tick it reaches its rest (within
/// 0.005 in), the last tick it is further than that from it, and how deep it sank (in).
fn drop_cube(params: &PhysicsParams) -> (u32, u32, f64) {
    let world = World::load(CUBE_OVER_TABLE, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    let mut physics = Physics::new(&rs1(), &world, &HOME, params).unwrap_or_else(|e| panic!("{e}"));
    let (mut landed, mut unsettled, mut sank) = (0, 0, 0.0f64);
    for tick in 1..=1000 {
        physics.command(&HOME);
        physics.step();
        let above_rest = physics.object_pose(1).map_or(f64::NAN, |p| p.translation.vector.z / IN) - 0.5;
        sank = sank.max(-above_rest);
        if landed == 0 && above_rest < 0.005 {
            landed = tick;
        }
        if above_rest.abs() > 0.005 {
            unsettled = tick;
        }
    }
    (landed, unsettled, sank)
}

/// A dropped part comes to rest on what holds it, not in it, within 0.1 s of landing: with
/// rapier's default contacts (30 Hz, 60 against fixed bodies, damping 10) it took 0.15 s.
#[test]
fn a_dropped_part_settles_within_a_tenth_of_a_second() {
    let (landed, unsettled, sank) = drop_cube(&PhysicsParams::default());
    assert!((105..125).contains(&landed), "landed at tick {landed}");
    assert!(unsettled < landed + 100, "landed at tick {landed}, still 0.005 in off its rest at {unsettled}");
    // One tick of its fall (1.1 m/s at the table) is 0.044 in.
    assert!(sank < 0.02, "sank {sank:.4} in");
}

/// The two-arm robot and its two-cube world (tests/worlds/dual_two_cubes.toml).
fn dual_with_two_cubes() -> (RobotModel, World) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = RobotModel::load_file(&repo.join("robots/dual/dual.toml")).unwrap_or_else(|e| panic!("{e}"));
    let world = World::load_file(&repo.join("tests/worlds/dual_two_cubes.toml")).unwrap_or_else(|e| panic!("{e}"));
    (model, world)
}

/// Two parts in two hands pressed into each other: each is a stiff contact on the other, equal
/// and opposite, as the arms' links are on each other; apart, none.
#[test]
fn two_held_parts_touch_each_other() {
    let (model, world) = dual_with_two_cubes();
    let mut physics =
        Physics::new(&model, &world, &model.home, &PhysicsParams::default()).unwrap_or_else(|e| panic!("{e}"));
    let (one, two) = (0..world.objects.len()).fold((0, 0), |(a, b), i| match world.objects[i].name.as_str() {
        "cube1" => (i, b),
        "cube2" => (a, i),
        _ => (a, b),
    });
    physics.hold(one);
    physics.hold(two);
    assert!(physics.is_held(one) && physics.is_held(two));
    let at = |x_in: f64| nalgebra::Isometry3::translation(x_in * IN, 15.0 * IN, 5.0 * IN);
    for (gap_in, touching) in [(0.1, false), (-0.01, true)] {
        physics.command(&model.home);
        physics.move_held(one, &at(20.0));
        physics.move_held(two, &at(21.0 + gap_in));
        physics.step();
        let contacts = physics.robot_contacts(1e4 * 0.278 / IN);
        let between: Vec<_> = contacts
            .iter()
            .filter(|c| matches!((c.robot, c.other), (Body::Object(a), Body::Object(b)) if a != b))
            .collect();
        assert_eq!(!between.is_empty(), touching, "gap {gap_in} in: {between:?}");
        if touching {
            let on = |body: usize| {
                between.iter().filter(|c| c.robot == Body::Object(body)).map(|c| c.force_n).sum::<Vector3<f64>>()
            };
            assert!(on(one).x < 0.0 && on(two).x > 0.0, "pushed apart: {:?} {:?}", on(one), on(two));
            assert!((on(one) + on(two)).norm() < 1e-9, "equal and opposite");
        }
    }
    physics.release(two, &Vector3::zeros());
    assert!(physics.is_held(one) && !physics.is_held(two));
}
