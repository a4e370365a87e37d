//! World files: the default workcell holds what ROBOT.md says, and every kind of bad world
//! file is rejected with a clear error (`test_data/worlds/err/NAME.toml` against
//! `NAME.golden`; regenerate with `UPDATE_GOLDEN=1`).

use aml_sim::World;
use aml_sim::description::{M_PER_IN, Shape};
use nalgebra::Point3;
use std::path::Path;

#[test]
fn bad_world_files_are_rejected_clearly() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-sim --test worlds");
    for path in aml_golden::cases(&Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/worlds/err"), "toml") {
        match World::load_file(&path) {
            Ok(_) => golden.fail(format!("{}: loaded, but should have been rejected", path.display())),
            Err(error) => golden.check(&path.with_extension("golden"), &format!("{error}\n")),
        }
    }
    golden.finish(10);
}

/// Whether a world point (m) is inside any box of the object.
fn inside_object(world: &World, name: &str, point_in: [f64; 3]) -> bool {
    let object = world.object(name).unwrap_or_else(|| panic!("no object {name}"));
    let point = Point3::from(nalgebra::Vector3::from(point_in) * M_PER_IN);
    object.shapes.iter().any(|(local_pose, shape)| {
        let local = (object.world_pose * local_pose).inverse_transform_point(&point);
        match shape {
            Shape::Box { size } => (0..3).all(|i| local[i].abs() <= size[i] / 2.0),
            _ => false,
        }
    })
}

#[test]
fn the_default_workcell_holds_the_classic_tasks() {
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    // table, feeder, bolt, beam, pallet, tray, nine parts, three pegs, three disks
    assert_eq!(world.objects.len(), 21);
    for name in
        ["table", "feeder", "bolt", "beam", "pallet", "tray", "part1", "part9", "peg1", "peg3", "disk1", "disk3"]
    {
        assert!(world.object(name).is_some(), "no {name}");
    }
    // The bore opens at <18, 15, 3> (LANGUAGE.md section 1) and goes down through the beam.
    assert!(!inside_object(&world, "beam", [18.0, 15.0, 2.9]));
    assert!(!inside_object(&world, "beam", [18.0, 15.0, 0.1]));
    assert!(inside_object(&world, "beam", [18.4, 15.0, 2.9]));
    assert!(inside_object(&world, "beam", [18.0, 15.4, 2.9]));
    assert!(!inside_object(&world, "beam", [18.0, 15.0, 3.1]));
    // The bolt stands in the feeder with its tip on the table.
    let bolt = world.object("bolt").unwrap_or_else(|| panic!("no bolt"));
    assert!(!bolt.fixed && bolt.mass_kg > 0.0);
    assert!((bolt.world_pose.translation.vector - nalgebra::Vector3::new(25.0, 20.0, 0.0) * M_PER_IN).norm() < 1e-12);
    // Fixed objects have no mass; free ones do.
    for object in &world.objects {
        assert_eq!(object.fixed, object.mass_kg == 0.0, "{}", object.name);
    }
}
