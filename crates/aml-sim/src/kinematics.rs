//! Forward and inverse kinematics on a [`RobotModel`].
//!
//! Forward kinematics walks the URDF tree from the root. Inverse kinematics solves for the
//! AML joints that put the tool link at a frame: for a cartesian arm with a yaw / pitch /
//! roll wrist (the RS-1) a closed-form solution comes first, and a damped least-squares
//! iteration on the forward kinematics refines it (or, for any other arm, finds a solution
//! from the current position). A solution is only returned when the forward kinematics of it
//! reaches the frame and every joint is within its travel; otherwise the result is `'REACH'`.

use crate::description::{M_PER_IN, RobotModel, UrdfJointKind};
use aml_core::robot::{Frame, JointKind, RobotFault};
use aml_core::value::format_real;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector6};

/// How close a solution must bring the tool: position (m) and rotation (rad).
const POSITION_TOLERANCE_M: f64 = 1e-7;
const ROTATION_TOLERANCE_RAD: f64 = 1e-7;

/// The world pose of every link for the given URDF joint positions (m, rad).
pub fn link_poses(model: &RobotModel, urdf_positions: &[f64]) -> Vec<Isometry3<f64>> {
    let mut poses = vec![Isometry3::identity(); model.links.len()];
    for (idx, joint) in model.joints.iter().enumerate() {
        let q = urdf_positions.get(idx).copied().unwrap_or(0.0);
        let motion = match joint.kind {
            UrdfJointKind::Revolute | UrdfJointKind::Continuous => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&joint.axis, q))
            }
            UrdfJointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(joint.axis.into_inner() * q), UnitQuaternion::identity())
            }
            UrdfJointKind::Fixed => Isometry3::identity(),
        };
        poses[joint.child] = poses[joint.parent] * joint.origin * motion;
    }
    poses
}

/// Arm `arm`'s tool link's world pose for AML joint positions (in, deg).
pub fn tool_pose(model: &RobotModel, arm: usize, aml_positions: &[f64]) -> Isometry3<f64> {
    link_poses(model, &model.urdf_positions(aml_positions))[model.arms[arm].tool_link]
}

/// A world pose (m) as an AML frame (in).
pub fn frame_of_pose(pose: &Isometry3<f64>) -> Frame {
    let rotation = pose.rotation.to_rotation_matrix().matrix().map(exact_where_right_angled);
    Frame { position: pose.translation.vector / M_PER_IN, rotation }
}

/// A rotation entry within this of 0, 1 or -1 is that number exactly: a pose composed of
/// right-angle turns (the RS-1's tool pointing down is a turn of π) carries residues of about
/// 1e-16 from π's rounding, which AML would show as `-1.22464679915E-16`; a real rotation
/// is never this close to a right angle without being one.
const RIGHT_ANGLE_EPS: f64 = 1e-12;

fn exact_where_right_angled(entry: f64) -> f64 {
    [0.0, 1.0, -1.0].into_iter().find(|exact| (entry - exact).abs() < RIGHT_ANGLE_EPS).unwrap_or(entry)
}

/// Arm `arm`'s tool frame in AML units for AML joint positions.
pub fn tool_frame(model: &RobotModel, arm: usize, aml_positions: &[f64]) -> Frame {
    frame_of_pose(&tool_pose(model, arm, aml_positions))
}

/// The pose (m) an AML frame asks for, or a `Reach` fault if its matrix is not a rotation.
pub fn pose_of_frame(frame: &Frame) -> Result<Isometry3<f64>, RobotFault> {
    let m = frame.rotation;
    if !m.iter().chain(frame.position.iter()).all(|v| v.is_finite()) {
        return Err(RobotFault::Reach { reason: "the frame holds a number that is not finite".to_string() });
    }
    if (m * m.transpose() - Matrix3::identity()).abs().max() > 1e-6 || (m.determinant() - 1.0).abs() > 1e-6 {
        return Err(RobotFault::Reach { reason: "the frame's matrix is not a rotation".to_string() });
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Ok(Isometry3::from_parts(Translation3::from(frame.position * M_PER_IN), rotation))
}

/// The 6-vector error (position in m, rotation as an axis-angle in rad) from `pose` to `target`.
fn pose_error(pose: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn wrap_deg(angle: f64) -> f64 {
    let wrapped = (angle + 180.0).rem_euclid(360.0) - 180.0;
    if wrapped == -180.0 && angle > 0.0 { 180.0 } else { wrapped }
}

/// Whether an arm's tool joints look like the RS-1's: X, Y, Z prismatic, then three revolute
/// joints.
fn is_cartesian_wrist(model: &RobotModel, joints: &[usize]) -> bool {
    let kind = |j: usize| model.joint_info(j).kind;
    joints.len() == 6
        && joints[..3].iter().all(|&j| kind(j) == JointKind::Linear)
        && joints[3..].iter().all(|&j| kind(j) == JointKind::Angular)
}

/// The closed-form guess for a cartesian arm with a Z-Y-Z (yaw, pitch, roll) wrist, whose
/// tool joints (six) are `j`.
fn cartesian_guess(model: &RobotModel, arm: usize, target: &Isometry3<f64>, current: &[f64]) -> Vec<f64> {
    let j = &model.arms[arm].tool_joints;
    let mut guess = current.to_vec();
    let mut zero = current.to_vec();
    for &joint in j {
        zero[joint] = 0.0;
    }
    let home = tool_pose(model, arm, &zero);
    // The wrist's own rotation, without the tool's fixed rotation at home.
    let wrist = (target.rotation * home.rotation.inverse()).to_rotation_matrix();
    let m = wrist.matrix();
    let pitch = m[(2, 2)].clamp(-1.0, 1.0).acos();
    let (yaw, roll) = if pitch.sin().abs() > 1e-9 {
        (m[(1, 2)].atan2(m[(0, 2)]), -(m[(2, 1)].atan2(-m[(2, 0)])))
    } else {
        // Yaw and roll turn about the same axis: keep the current yaw.
        let yaw = current.get(j[3]).copied().unwrap_or(0.0).to_radians();
        let sum = m[(1, 0)].atan2(m[(0, 0)]);
        (yaw, -(sum - yaw))
    };
    // Of the two wrist solutions, prefer the one with the pitch within +-90 degrees.
    let (yaw, pitch, roll) = if pitch > std::f64::consts::FRAC_PI_2 + 1e-12 {
        (yaw + std::f64::consts::PI, -pitch, roll + std::f64::consts::PI)
    } else {
        (yaw, pitch, roll)
    };
    guess[j[3]] = wrap_deg(yaw.to_degrees());
    guess[j[4]] = pitch.to_degrees();
    guess[j[5]] = wrap_deg(roll.to_degrees());
    // With the wrist set, the wrist centre follows from where the tool must be.
    let mut wrist_only = guess.clone();
    for &joint in &j[..3] {
        wrist_only[joint] = 0.0;
    }
    let offset = tool_pose(model, arm, &wrist_only).translation.vector;
    let centre = (target.translation.vector - offset) / M_PER_IN;
    guess[j[0]] = centre.x;
    guess[j[1]] = centre.y;
    guess[j[2]] = centre.z;
    guess
}

/// Values (AML units) for arm `arm`'s tool joints ([`crate::description::ArmModel::tool_joints`],
/// in their order) that put its tool at `frame`, starting from the `current` positions of
/// every joint.
pub fn solve(model: &RobotModel, arm: usize, frame: &Frame, current: &[f64]) -> Result<Vec<f64>, RobotFault> {
    let target = pose_of_frame(frame)?;
    let info = model.info();
    let joints: Vec<usize> = model.arms[arm].tool_joints.iter().copied().filter(|&j| j < current.len()).collect();
    let n = joints.len();
    let mut q = if is_cartesian_wrist(model, &joints) {
        cartesian_guess(model, arm, &target, current)
    } else {
        current.to_vec()
    };
    // Damped least squares on a numerical Jacobian, in SI-like units (m and rad per joint
    // unit) so the joints are weighted evenly.
    let unit = |j: usize| if info.joints[j].kind == JointKind::Linear { M_PER_IN } else { 1f64.to_radians() };
    let lambda = 1e-6;
    for _ in 0..100 {
        let pose = tool_pose(model, arm, &q);
        let error = pose_error(&pose, &target);
        let position_error = error.fixed_rows::<3>(0).norm();
        let rotation_error = error.fixed_rows::<3>(3).norm();
        if position_error < POSITION_TOLERANCE_M && rotation_error < ROTATION_TOLERANCE_RAD {
            break;
        }
        let mut jacobian = DMatrix::zeros(6, n);
        for (column, &j) in joints.iter().enumerate() {
            let step = 1e-6;
            let mut moved = q.clone();
            moved[j] += step / unit(j);
            let derivative = pose_error(&pose, &tool_pose(model, arm, &moved)) / step;
            jacobian.set_column(column, &derivative);
        }
        let jt = jacobian.transpose();
        let Some(inverse) = (&jacobian * &jt + DMatrix::identity(6, 6) * lambda).try_inverse() else { break };
        let dq: DVector<f64> = &jt * inverse * DVector::from_column_slice(error.as_slice());
        for (column, &j) in joints.iter().enumerate() {
            q[j] += dq[column] / unit(j);
        }
    }
    let pose = tool_pose(model, arm, &q);
    let error = pose_error(&pose, &target);
    let position_error_in = error.fixed_rows::<3>(0).norm() / M_PER_IN;
    if error.fixed_rows::<3>(0).norm() > 1e-6 || error.fixed_rows::<3>(3).norm() > 1e-6 {
        return Err(RobotFault::Reach {
            reason: format!("the closest the tool gets is {position_error_in:.4} in away"),
        });
    }
    for &j in &joints {
        let joint = &info.joints[j];
        if joint.kind == JointKind::Angular && joint.max - joint.min >= 360.0 {
            q[j] = wrap_deg(q[j]);
        }
        // Snap values a rounding error outside their travel back in.
        if q[j] < joint.min && q[j] > joint.min - 1e-7 {
            q[j] = joint.min;
        }
        if q[j] > joint.max && q[j] < joint.max + 1e-7 {
            q[j] = joint.max;
        }
        if q[j] < joint.min || q[j] > joint.max {
            return Err(RobotFault::Reach {
                reason: format!(
                    "joint {} ({}) would be at {} {unit}, outside its travel {} to {} {unit}",
                    j + 1,
                    joint.name,
                    format_real(q[j]),
                    format_real(joint.min),
                    format_real(joint.max),
                    unit = joint.kind.unit(),
                ),
            });
        }
    }
    Ok(joints.iter().map(|&j| q[j]).collect())
}

/// A rotation as an AML-style matrix (for tests and callers building frames).
pub fn rotation_deg(rx: f64, ry: f64, rz: f64) -> Matrix3<f64> {
    aml_core::builtins::frames::euler_rotation(rx, ry, rz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn rs1() -> RobotModel {
        RobotModel::rs1().unwrap_or_else(|e| panic!("the RS-1 description does not load: {e}"))
    }

    /// A frame holding NaN or an infinity (a camera's 1e300-degree noise made one) is out of
    /// reach, not joint values of NaN.
    #[test]
    fn a_frame_that_is_not_finite_is_out_of_reach() {
        let model = rs1();
        let home = [20.0, 15.0, 20.0, 0.0, 0.0, 0.0, 3.0];
        let mut rotation = Matrix3::identity();
        rotation[(0, 1)] = f64::NAN;
        let bad = [
            Frame { position: Vector3::new(20.0, 15.0, 10.0), rotation },
            Frame { position: Vector3::new(f64::INFINITY, 15.0, 10.0), rotation: Matrix3::identity() },
        ];
        for frame in bad {
            match solve(&model, 0, &frame, &home) {
                Err(RobotFault::Reach { reason }) => assert!(reason.contains("not finite"), "{reason}"),
                other => panic!("{other:?}"),
            }
        }
    }

    fn close(a: &Vector3<f64>, b: &Vector3<f64>, tolerance: f64) -> bool {
        (a - b).norm() < tolerance
    }

    #[test]
    fn the_tool_is_five_inches_below_the_wrist_centre_pointing_down() {
        let model = rs1();
        let frame = tool_frame(&model, 0, &[10.0, 20.0, 12.0, 0.0, 0.0, 0.0, 2.0]);
        assert!(close(&frame.position, &Vector3::new(10.0, 20.0, 7.0), 1e-9), "{:?}", frame.position);
        assert!(close(&(frame.rotation * Vector3::z()), &Vector3::new(0.0, 0.0, -1.0), 1e-9));
    }

    #[test]
    fn yaw_turns_the_tool_about_the_vertical() {
        let model = rs1();
        let frame = tool_frame(&model, 0, &[10.0, 20.0, 12.0, 90.0, 0.0, 0.0, 2.0]);
        assert!(close(&frame.position, &Vector3::new(10.0, 20.0, 7.0), 1e-9));
        // The tool's X axis turns from world X to world Y.
        assert!(close(&(frame.rotation * Vector3::x()), &Vector3::new(0.0, 1.0, 0.0), 1e-9));
    }

    #[test]
    fn inverse_kinematics_inverts_forward_kinematics() {
        let model = rs1();
        let gripper = 1.5;
        for joints in [
            [10.0, 20.0, 12.0, 0.0, 0.0, 0.0],
            [25.0, 5.0, 20.0, 45.0, 30.0, -60.0],
            [1.0, 29.0, 6.0, -170.0, -80.0, 170.0],
            [30.0, 15.0, 10.0, 90.0, 0.0, 30.0],
        ] {
            let mut q = joints.to_vec();
            q.push(gripper);
            let frame = tool_frame(&model, 0, &q);
            let solution = solve(&model, 0, &frame, &[20.0, 15.0, 12.0, 0.0, 0.0, 0.0, gripper])
                .unwrap_or_else(|e| panic!("no solution for {joints:?}: {e}"));
            assert_eq!(solution.len(), 6);
            let mut solution = solution;
            solution.push(gripper);
            let reached = tool_frame(&model, 0, &solution);
            assert!(close(&reached.position, &frame.position, 1e-5), "{joints:?} -> {solution:?}");
            assert!((reached.rotation - frame.rotation).abs().max() < 1e-6, "{joints:?} -> {solution:?}");
        }
    }

    #[test]
    fn frames_out_of_reach_are_reach_faults() {
        let model = rs1();
        let current = [20.0, 15.0, 12.0, 0.0, 0.0, 0.0, 1.0];
        let far = Frame { position: Vector3::new(100.0, 0.0, 0.0), rotation: rotation_deg(180.0, 0.0, 0.0) };
        assert!(matches!(solve(&model, 0, &far, &current), Err(RobotFault::Reach { .. })));
        let skewed = Frame { position: Vector3::new(10.0, 10.0, 5.0), rotation: Matrix3::identity() * 2.0 };
        assert!(matches!(solve(&model, 0, &skewed, &current), Err(RobotFault::Reach { .. })));
    }
}
