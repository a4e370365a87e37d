//! Sensor noise and bias from the robot's companion file, and the camera's noise from the
//! world file: seeded, reproducible run after run, different from seed to seed, with the
//! spread and offset the files ask for, and independent of each other.

use aml_core::robot::StopFlag;
use aml_sim::description::{M_PER_IN, RS1_TOML, RS1_URDF};
use aml_sim::{RobotModel, SimOptions, SimRobot, World};
use std::path::Path;

/// The RS-1 with noise (standard deviation, ozf) and bias (ozf) on FZ.
fn noisy_rs1(noise: f64, bias: f64) -> RobotModel {
    let plain = "name = \"FZ\"\nkind = \"wrist_force\"\naxis = \"z\"\n";
    assert!(RS1_TOML.contains(plain), "the RS-1 companion changed; update this test");
    let companion = RS1_TOML.replace(plain, &format!("{plain}noise_ozf = {noise}\nbias_ozf = {bias}\n"));
    RobotModel::load(RS1_URDF, Some(&companion), Path::new("robots")).unwrap_or_else(|e| panic!("{e}"))
}

fn sensor(model: &RobotModel, name: &str) -> usize {
    model.sensors.iter().position(|s| s.name == name).unwrap_or_else(|| panic!("no sensor {name}"))
}

/// FZ and FX at each of `ticks` ticks with the arm still at home, touching nothing;
/// `look` calls LOCATE on the bolt every tick as well.
fn readings(model: &RobotModel, world: &World, seed: u64, ticks: usize, look: bool) -> (Vec<f64>, Vec<f64>) {
    let robot =
        SimRobot::new(model, world, &SimOptions { seed, ..SimOptions::default() }).unwrap_or_else(|e| panic!("{e}"));
    let (fz, fx) = (sensor(model, "FZ"), sensor(model, "FX"));
    let mut sim = robot.lock();
    let stop = StopFlag::default();
    let (mut zs, mut xs) = (Vec::new(), Vec::new());
    for _ in 0..ticks {
        sim.delay(0.001, &stop).unwrap_or_else(|e| panic!("{e}"));
        if look {
            let _ = sim.locate("bolt");
        }
        zs.push(sim.readings()[fz]);
        xs.push(sim.readings()[fx]);
    }
    (zs, xs)
}

fn mean_and_deviation(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, variance.sqrt())
}

#[test]
fn sensor_noise_and_bias_are_seeded_and_as_specified() {
    let model = noisy_rs1(0.5, 2.0);
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let (fz, fx) = readings(&model, &world, 7, 4000, false);
    let (mean, deviation) = mean_and_deviation(&fz);
    // 4000 samples: the mean is within 4 standard errors (0.03 ozf) of the bias, the spread
    // within 5 % of the noise.
    assert!((mean - 2.0).abs() < 0.04, "FZ mean {mean}");
    assert!((deviation - 0.5).abs() < 0.025, "FZ deviation {deviation}");
    // A sensor without noise reads exactly what the contacts say: nothing.
    assert!(fx.iter().all(|&v| v == 0.0), "FX moved: {:?}", &fx[..5]);
    // The same seed gives the same readings bit for bit; another seed others.
    assert_eq!(readings(&model, &world, 7, 4000, false).0, fz);
    let other = readings(&model, &world, 8, 4000, false).0;
    assert!(other.iter().zip(&fz).filter(|(a, b)| a == b).count() < 10);
}

#[test]
fn the_camera_is_noisy_as_the_world_says_and_leaves_the_sensors_alone() {
    let text = "base = \"workcell\"\n[vision]\nposition_noise_in = 0.01\nrotation_noise_deg = 0.5\n";
    let world = World::load(text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
    let model = noisy_rs1(0.5, 0.0);
    let robot = SimRobot::new(&model, &world, &SimOptions { seed: 3, ..SimOptions::default() })
        .unwrap_or_else(|e| panic!("{e}"));
    let (xs, angles): (Vec<f64>, Vec<f64>) = {
        let mut sim = robot.lock();
        let truth = sim.object_pose("bolt").unwrap_or_else(|| panic!("no bolt"));
        (0..2000)
            .map(|_| {
                let seen = sim.locate("bolt").unwrap_or_else(|| panic!("no bolt"));
                let off = (seen.translation.vector - truth.translation.vector) / M_PER_IN;
                (off.x, seen.rotation.angle_to(&truth.rotation).to_degrees())
            })
            .unzip()
    };
    let (mean, deviation) = mean_and_deviation(&xs);
    assert!(mean.abs() < 0.001 && (deviation - 0.01).abs() < 0.001, "x off by {mean} +- {deviation} in");
    // Three independent 0.5 degree angles: the rotation's size averages 0.5 * sqrt(8 / pi).
    let (mean_angle, _) = mean_and_deviation(&angles);
    assert!((mean_angle - 0.5 * (8.0 / std::f64::consts::PI).sqrt()).abs() < 0.05, "turned {mean_angle} deg");
    // Looking does not change what the sensors read.
    let blind = readings(&model, &world, 3, 500, false).0;
    let looking = readings(&model, &world, 3, 500, true).0;
    assert_eq!(blind, looking);
    // Without [vision], LOCATE is exact.
    let exact = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &exact, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = robot.lock();
    assert_eq!(sim.locate("bolt"), sim.object_pose("bolt"));
}
