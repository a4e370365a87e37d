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
    for sensor in model.sensors.iter().filter(|s| s.joint.is_none()) {
        let _ = writeln!(
            out,
            "sensor {} {} finger {:?} axis {:?} noise {} bias {}",
            sensor.name,
            sensor.kind.word(),
            sensor.finger,
            sensor.axis,
            sensor.noise_in_reading_unit,
            sensor.bias_in_reading_unit
        );
    }
    if let Some(gripper) = &model.gripper {
        let _ = writeln!(
            out,
            "gripper {} {} grasp pinch {} ozf beam {} in",
            model.links[gripper.left_finger].name,
            model.links[gripper.right_finger].name,
            gripper.grasp_pinch_ozf,
            gripper.beam_height_in
        );
    }
    let _ = writeln!(out, "safety force {} ozf", model.safety_force_ozf);
    let _ = writeln!(out, "tool link {}", model.links[model.tool_link].name);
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
    assert!(model.gripper.is_some());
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
        kinematics::solve(&model, &frame, &[20.0, 15.0, 12.0, 0.0, 0.0, 0.0, 1.0]).unwrap_or_else(|e| panic!("{e}"));
    let rounded: Vec<f64> = joints.iter().map(|q| (q * 1e6).round() / 1e6 + 0.0).collect();
    assert_eq!(rounded, [35.0, 0.0, 15.0, 0.0, 0.0, 0.0]);
    assert_eq!(kinematics::tool_joint_count(&model), 6);
}
