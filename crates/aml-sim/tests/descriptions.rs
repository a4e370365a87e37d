//! Robot descriptions: the default RS-1 as the language sees it, other arms without a
//! companion file, and every kind of bad file rejected with a clear error.
//!
//! `test_data/robots/err/NAME.urdf` (with `NAME.toml` beside it when the companion is what is
//! wrong) must fail to load; the error is compared with `NAME.golden`. Files in `ok/` must
//! load; their AML view is compared with `NAME.golden`. Regenerate with `UPDATE_GOLDEN=1`.

use aml_sim::RobotModel;
use aml_sim::kinematics;
use std::fmt::Write;
use std::path::Path;

fn describe(model: &RobotModel) -> String {
    let info = model.info();
    let mut out = format!("robot {}\n", info.name);
    for (idx, joint) in info.joints.iter().enumerate() {
        let _ = writeln!(
            out,
            "joint {} {} {:?} travel {:.4} to {:.4} {} speed {:.4} accel {:.4}",
            idx + 1,
            joint.name,
            joint.kind,
            joint.min,
            joint.max,
            joint.kind.unit(),
            joint.max_speed,
            joint.max_accel
        );
    }
    for (name, joints) in &info.groups {
        let _ = writeln!(out, "group {name} {joints:?}");
    }
    let sensors: Vec<&str> = info.sensors.iter().map(|s| s.name.as_str()).collect();
    let _ = writeln!(out, "sensors {}", sensors.join(" "));
    let several = model.arms.len() > 1;
    for sensor in model.sensors.iter().filter(|s| s.joint.is_none()) {
        let _ = writeln!(
            out,
            "sensor {} {} finger {:?} axis {:?} noise {} bias {}{}",
            sensor.name,
            sensor.kind.word(),
            sensor.finger,
            sensor.axis,
            sensor.noise_in_reading_unit,
            sensor.bias_in_reading_unit,
            if several { format!(" arm {}", sensor.arm + 1) } else { String::new() }
        );
    }
    for (index, arm) in model.arms.iter().enumerate() {
        let which = if several { format!("arm {} ", index + 1) } else { String::new() };
        if let Some(gripper) = &arm.gripper {
            let _ = writeln!(
                out,
                "{which}gripper {} {} grasp pinch {} ozf beam {} in",
                model.links[gripper.left_finger].name,
                model.links[gripper.right_finger].name,
                gripper.grasp_pinch_ozf,
                gripper.beam_height_in
            );
        }
        if several {
            let links: Vec<&str> =
                (0..model.links.len()).filter(|&l| arm.links[l]).map(|l| model.links[l].name.as_str()).collect();
            let _ = writeln!(out, "{which}tool joints {:?} links {}", arm.tool_joints, links.join(" "));
        }
    }
    let _ = writeln!(out, "safety force {} ozf", model.safety_force_ozf);
    for (index, arm) in model.arms.iter().enumerate() {
        let which = if several { format!("arm {} ", index + 1) } else { String::new() };
        let _ = writeln!(out, "{which}tool link {}", model.links[arm.tool_link].name);
    }
    out
}

#[test]
fn golden_robot_files() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-sim --test descriptions");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/robots");
    for (dir, expect_error) in [("ok", false), ("err", true)] {
        for path in aml_golden::cases(&root.join(dir), "urdf") {
            match (RobotModel::load_file(&path), expect_error) {
                (Ok(model), false) => golden.check(&path.with_extension("golden"), &describe(&model)),
                (Err(error), true) => golden.check(&path.with_extension("golden"), &format!("{error}\n")),
                (Ok(_), true) => golden.fail(format!("{}: loaded, but should have been rejected", path.display())),
                (Err(error), false) => golden.fail(format!("{}: {error}", path.display())),
            }
        }
    }
    golden.finish(30);
}

#[test]
fn the_default_rs1_matches_robot_md() {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let info = model.info();
    let names: Vec<&str> = info.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["JX", "JY", "JZ", "JYAW", "JPITCH", "JROLL", "GRIPPER"]);
    let travel: Vec<(f64, f64)> =
        info.joints.iter().map(|j| ((j.min * 1e6).round() / 1e6, (j.max * 1e6).round() / 1e6)).collect();
    assert_eq!(
        travel,
        [(0.0, 40.0), (0.0, 30.0), (0.0, 24.0), (-180.0, 180.0), (-90.0, 90.0), (-180.0, 180.0), (0.0, 3.0)]
    );
    let speeds: Vec<f64> = info.joints.iter().map(|j| (j.max_speed * 1e6).round() / 1e6).collect();
    assert_eq!(speeds, [20.0, 20.0, 20.0, 180.0, 180.0, 180.0, 2.0]);
    let accels: Vec<f64> = info.joints.iter().map(|j| j.max_accel).collect();
    assert_eq!(accels, [40.0, 40.0, 40.0, 360.0, 360.0, 360.0, 10.0]);
    let sensors: Vec<&str> = info.sensors.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        sensors,
        [
            "SLP", "SRP", "SLT", "SRT", "SLS", "SRS", "LED", "FX", "FY", "FZ", "TX", "TY", "TZ", "J1", "J2", "J3",
            "J4", "J5", "J6", "J7"
        ]
    );
    assert!(model.arms.len() == 1 && model.arms[0].gripper.is_some());
    // The fingers open symmetrically: half the opening each.
    let positions = model.urdf_positions(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
    let finger = |name: &str| model.joints.iter().position(|j| j.name == name).map(|i| positions[i]);
    assert_eq!(finger("finger_left"), Some(0.0254));
    assert_eq!(finger("finger_right"), Some(0.0254));
}

#[test]
fn the_section1_feature_frame_e_is_reachable() {
    // E of LANGUAGE.md section 1: at <35, 0, 10> with its Z axis down.
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let frame = aml_core::robot::Frame {
        position: nalgebra::Vector3::new(35.0, 0.0, 10.0),
        rotation: kinematics::rotation_deg(180.0, 0.0, 0.0),
    };
    let joints =
        kinematics::solve(&model, 0, &frame, &[20.0, 15.0, 12.0, 0.0, 0.0, 0.0, 1.0]).unwrap_or_else(|e| panic!("{e}"));
    let rounded: Vec<f64> = joints.iter().map(|q| (q * 1e6).round() / 1e6 + 0.0).collect();
    assert_eq!(rounded, [35.0, 0.0, 15.0, 0.0, 0.0, 0.0]);
    assert_eq!(model.arms[0].tool_joints, [0, 1, 2, 3, 4, 5]);
}

#[test]
fn the_dual_robot_is_two_rs1_arms_on_one_gantry() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/dual/dual.toml");
    let model = RobotModel::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let info = model.info();
    let names: Vec<&str> = info.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "JX", "JY", "JZ", "JYAW", "JPITCH", "JROLL", "GRIPPER", "JX2", "JY2", "JZ2", "JYAW2", "JPITCH2", "JROLL2",
            "GRIPPER2"
        ]
    );
    let rs1 = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}")).info();
    for (i, joint) in rs1.joints.iter().enumerate() {
        // Each arm's joints travel, run and accelerate as the RS-1's.
        for dual in [&info.joints[i], &info.joints[i + 7]] {
            assert_eq!(
                (dual.kind, dual.min, dual.max, dual.max_speed, dual.max_accel),
                (joint.kind, joint.min, joint.max, joint.max_speed, joint.max_accel)
            );
        }
    }
    let arm_sensors: Vec<(&str, usize)> =
        info.sensors.iter().filter(|s| !s.name.starts_with('J')).map(|s| (s.name.as_str(), s.arm)).collect();
    for (name, arm) in &arm_sensors {
        assert_eq!(*arm, usize::from(name.ends_with('2')), "{name}");
    }
    assert_eq!(arm_sensors.len(), 26);
    assert_eq!(info.sensors.iter().filter(|s| s.name.starts_with('J')).count(), 14);
    assert_eq!(model.arms.len(), 2);
    assert_eq!(info.arms[0].tool_joints, [0, 1, 2, 3, 4, 5]);
    assert_eq!(info.arms[1].tool_joints, [7, 8, 9, 10, 11, 12]);
    // The rails are neither arm's; every other link is one arm's.
    let rails = model.links.iter().position(|l| l.name == "base_link").unwrap_or(usize::MAX);
    for (link, model_link) in model.links.iter().enumerate() {
        let arms: Vec<usize> = (0..2).filter(|&a| model.arms[a].links[link]).collect();
        let expected: Vec<usize> =
            if link == rails { vec![] } else { vec![usize::from(model_link.name.ends_with('2'))] };
        assert_eq!(arms, expected, "{}", model_link.name);
    }
    // Arm 2's tool frame at home is arm 1's, 28 in along X.
    let one = kinematics::tool_frame(&model, 0, &model.home);
    let two = kinematics::tool_frame(&model, 1, &model.home);
    assert!((two.position - one.position - nalgebra::Vector3::new(28.0, 0.0, 0.0)).norm() < 1e-9);
    assert_eq!(one.rotation, two.rotation);
}
