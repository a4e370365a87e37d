//! `GRASPS` (issue 21; textbook section 10.9, grasp planning): the ways a parallel-jaw hand
//! can hold an object where it stands. Candidates come from each of the object's shapes: a
//! jaw axis across two parallel faces (a box's opposite faces, a cylinder's or capsule's
//! diameter, a sphere's, a convex mesh's pairs of antiparallel faces) the fingers' opening
//! fits, and an approach at right angles to it (along the shape's other axes, and straight
//! down). The tool point goes between the faces, near the far end of the shape along the
//! approach (the fingers' pads grip from there back towards the hand). A candidate is kept
//! when the arm reaches it and the point back along the approach where the fingertips are an
//! inch clear of the shape, and its hand, open a little wider than the faces, is clear of
//! everything there by FREEMOVE's margin (a free move can take it there) and touches
//! nothing on the way in from there (not the object's other shapes, not its neighbours, not
//! the other arm). Each is scored by the torque the part's weight would
//! put about the jaw axis (the centre of mass's distance from it: 1 / (1 + inches)) and by
//! the hand's clearance from the neighbours (up to an inch): score = torque term times
//! (1 + clearance term) / 2, from 0 to 1.

use super::Sim;
use crate::description::{M_PER_IN, Shape};
use crate::kinematics;
use crate::physics::clearance::Clearance;
use crate::physics::{rapier_shape, to_pose};
use aml_core::robot::{Grasp, RobotFault};
use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rapier3d::prelude::SharedShape;

/// How much wider than the faces the fingers open to go round them (in, in all).
const OPEN_WIDER_IN: f64 = 0.3;
/// How far beyond the object's near end along the approach a move onto a grasp starts (in).
const APPROACH_IN: f64 = 1.0;
/// How far short of the shape's far end the tool point stops, at most (in).
const DEPTH_IN: f64 = 0.2;
/// The narrowest faces worth a grasp (in).
const NARROWEST_IN: f64 = 0.05;

/// One candidate: the jaw axis and the approach (unit, world), from one shape.
struct Candidate {
    shape: usize,
    jaw: Vector3<f64>,
    approach: Vector3<f64>,
}

impl Sim {
    /// The box round the object `name` where it stands now (in): the least and greatest
    /// corners of its shapes' boxes.
    pub fn bounds(&self, name: &str) -> Result<(Vector3<f64>, Vector3<f64>), RobotFault> {
        let Some(index) = self.world.objects.iter().position(|o| o.name == name) else {
            return Err(RobotFault::Other(format!("there is no object '{name}' in the world")));
        };
        let object = &self.world.objects[index];
        let pose = self.object_pose_at(index).unwrap_or(object.world_pose);
        let mut low = Vector3::repeat(f64::INFINITY);
        let mut high = Vector3::repeat(f64::NEG_INFINITY);
        for (local, shape) in &object.shapes {
            let (shared, along, _) =
                rapier_shape(&object.name, shape, object.fixed).map_err(|e| RobotFault::Other(e.to_string()))?;
            let aabb = shared.compute_aabb(&to_pose(&(pose * local * along)));
            for k in 0..3 {
                low[k] = low[k].min(f64::from(aabb.mins[k]) / M_PER_IN);
                high[k] = high[k].max(f64::from(aabb.maxs[k]) / M_PER_IN);
            }
        }
        Ok((low, high))
    }

    /// The ways arm `arm`'s hand can grasp the object `name` where it stands, best first.
    pub fn grasps(&self, arm: usize, name: &str) -> Result<Vec<Grasp>, RobotFault> {
        let model = &self.model;
        let Some(index) = self.world.objects.iter().position(|o| o.name == name) else {
            return Err(RobotFault::Other(format!("there is no object '{name}' in the world")));
        };
        let object = &self.world.objects[index];
        if object.fixed {
            return Err(RobotFault::Other(format!("'{name}' is fixed to the world: it cannot be grasped")));
        }
        let Some(gripper) = model.arms.get(arm).and_then(|a| a.gripper.as_ref()) else {
            return Err(RobotFault::Other(format!("arm {} has no gripper", arm + 1)));
        };
        let finger_joint = model.joints.iter().position(|j| j.child == gripper.left_finger);
        let Some(opening_joint) = model.aml_joints.iter().position(|a| Some(a.urdf_joint) == finger_joint) else {
            return Err(RobotFault::Other(format!("arm {}'s gripper has no AML joint", arm + 1)));
        };
        let widest = self.info.joints[opening_joint].max;
        let pose = self.object_pose_at(index).unwrap_or(object.world_pose);
        let fault = |e: crate::physics::PhysicsError| RobotFault::Other(e.to_string());
        let mut shapes = Vec::with_capacity(object.shapes.len());
        let mut centre = Vector3::zeros();
        let mut volume = 0.0;
        for (local, shape) in &object.shapes {
            let (shared, along, v) = rapier_shape(&object.name, shape, false).map_err(fault)?;
            let at = pose * local * along;
            centre += at.translation.vector * v;
            volume += v;
            shapes.push((at, shared, shape));
        }
        let centre = if volume > 0.0 { centre / volume } else { pose.translation.vector };
        // Everything else where it stands; and with the object, for the hand's collisions.
        let others: Vec<_> = self
            .world
            .objects
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != index && !self.held.iter().any(|h| h.object == *i && h.arm == arm))
            .filter_map(|(i, o)| Some((self.object_pose_at(i)?, o)))
            .collect();
        let mut with_it = others.clone();
        with_it.push((pose, object));
        let mut still = vec![false; model.links.len()];
        for (other, a) in model.arms.iter().enumerate() {
            if other != arm {
                for (link, &on) in a.links.iter().enumerate() {
                    still[link] |= on;
                }
            }
        }
        let mut touching = Clearance::new(model, arm, &with_it, 0.0).map_err(fault)?;
        touching.add_links(model, &still, &self.link_poses).map_err(fault)?;
        // Where the approach starts, FREEMOVE must be able to go: clear by its margin.
        let mut free = Clearance::new(model, arm, &with_it, model.planning.margin_in).map_err(fault)?;
        free.add_links(model, &still, &self.link_poses).map_err(fault)?;
        let mut apart = Clearance::new(model, arm, &others, 0.0).map_err(fault)?;
        apart.add_links(model, &still, &self.link_poses).map_err(fault)?;

        let mut found: Vec<Grasp> = Vec::new();
        for candidate in candidates(&shapes) {
            let (at, shared, _) = &shapes[candidate.shape];
            let Some((frame, width, inside)) = place(at, shared, &candidate) else { continue };
            let opening = width / M_PER_IN;
            if opening < NARROWEST_IN || opening + OPEN_WIDER_IN > widest + 1e-9 {
                continue;
            }
            let tool = kinematics::frame_of_pose(&frame);
            let approach = inside / M_PER_IN + APPROACH_IN;
            let back =
                kinematics::frame_of_pose(&(frame * nalgebra::Translation3::new(0.0, 0.0, -approach * M_PER_IN)));
            let (Ok(at_grasp), Ok(at_back)) = (
                kinematics::solve(model, arm, &tool, &self.positions),
                kinematics::solve(model, arm, &back, &self.positions),
            ) else {
                continue;
            };
            let joints = &model.arms[arm].tool_joints;
            let configuration = |values: &[f64]| {
                let mut all = self.positions.clone();
                for (&j, &v) in joints.iter().zip(values) {
                    all[j] = v;
                }
                all[opening_joint] = (opening + OPEN_WIDER_IN).min(widest);
                all
            };
            let (grasp_q, back_q) = (configuration(&at_grasp), configuration(&at_back));
            // Along the approach at least every tenth of an inch.
            let steps = (approach * 10.0).ceil().max(4.0) as u32;
            let clear_all_the_way = (0..=steps).all(|k| {
                let t = f64::from(k) / f64::from(steps);
                let q: Vec<f64> = back_q.iter().zip(&grasp_q).map(|(b, g)| b + (g - b) * t).collect();
                touching.clear(model, &q)
            });
            if !clear_all_the_way || !free.clear(model, &back_q) {
                continue;
            }
            let lever = distance_to_line(&centre, &frame.translation.vector, &candidate.jaw) / M_PER_IN;
            let room = apart.distance_in(model, &grasp_q, 1.0);
            let score = (1.0 / (1.0 + lever)) * (1.0 + room.min(1.0)) / 2.0;
            if found.iter().any(|g| same_grasp(g, &tool, opening)) {
                continue;
            }
            found.push(Grasp { frame: tool, opening, score, approach });
        }
        found.sort_by(|a, b| b.score.total_cmp(&a.score));
        Ok(found)
    }
}

/// The candidates of every shape: jaw axes across parallel faces, approaches at right
/// angles to them.
fn candidates(shapes: &[(Isometry3<f64>, SharedShape, &Shape)]) -> Vec<Candidate> {
    let down = -Vector3::z();
    let mut out = Vec::new();
    for (k, (at, shared, shape)) in shapes.iter().enumerate() {
        let axis = |v: Vector3<f64>| at.rotation * v;
        let (jaws, approaches): (Vec<Vector3<f64>>, Vec<Vector3<f64>>) = match shape {
            Shape::Box { .. } => {
                let axes = [axis(Vector3::x()), axis(Vector3::y()), axis(Vector3::z())];
                (axes.to_vec(), axes.iter().flat_map(|a| [*a, -*a]).collect())
            }
            // Along their Z in the description: rapier's cylinder is along its Y (`along`
            // turned it), its capsule along its Z.
            Shape::Cylinder { .. } | Shape::Capsule { .. } => {
                let length_axis =
                    axis(if matches!(shape, Shape::Cylinder { .. }) { Vector3::y() } else { Vector3::z() });
                let across = any_perpendicular(&length_axis);
                let jaws = (0..8)
                    .map(|i| {
                        let turn = UnitQuaternion::from_axis_angle(
                            &nalgebra::Unit::new_normalize(length_axis),
                            f64::from(i) * std::f64::consts::PI / 8.0,
                        );
                        turn * across
                    })
                    .collect::<Vec<_>>();
                let mut approaches = vec![length_axis, -length_axis];
                approaches.extend(jaws.iter().flat_map(|j| {
                    let side = length_axis.cross(j);
                    [side, -side]
                }));
                (jaws, approaches)
            }
            Shape::Sphere { .. } => (vec![Vector3::x(), Vector3::y()], vec![down, Vector3::x(), Vector3::y()]),
            Shape::Mesh { .. } => {
                let normals: Vec<Vector3<f64>> = shared
                    .as_convex_polyhedron()
                    .map(|hull| {
                        hull.faces()
                            .iter()
                            .map(|f| {
                                axis(Vector3::new(f64::from(f.normal.x), f64::from(f.normal.y), f64::from(f.normal.z)))
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                let mut jaws = Vec::new();
                for (i, n) in normals.iter().enumerate() {
                    if normals[i + 1..].iter().any(|m| n.dot(m) < -0.999)
                        && !jaws.iter().any(|j: &Vector3<f64>| j.dot(n).abs() > 0.999)
                    {
                        jaws.push(*n);
                    }
                }
                let mut approaches = normals.clone();
                approaches.push(down);
                (jaws, approaches)
            }
        };
        for jaw in &jaws {
            let mut seen: Vec<Vector3<f64>> = Vec::new();
            let mut options = approaches.clone();
            options.push(down);
            for approach in options {
                // At right angles to the jaw axis (the part of it that is), not from below.
                let approach = approach - jaw * jaw.dot(&approach);
                if approach.norm() < 1e-6 {
                    continue;
                }
                let approach = approach.normalize();
                if approach.z > 0.2 || seen.iter().any(|s| s.dot(&approach) > 0.999) {
                    continue;
                }
                seen.push(approach);
                out.push(Candidate { shape: k, jaw: *jaw, approach });
            }
        }
    }
    out
}

/// The tool pose for a candidate on its shape (the tool's Y the jaw axis, its Z the
/// approach; the tool point centred between the faces and across the pads, near the shape's
/// far end along the approach), the faces' distance apart (m), and how far the tool point is
/// inside the shape's near end along the approach (m).
fn place(at: &Isometry3<f64>, shape: &SharedShape, candidate: &Candidate) -> Option<(Isometry3<f64>, f64, f64)> {
    let y = candidate.jaw.normalize();
    let z = candidate.approach;
    let x = y.cross(&z);
    let rotation = Matrix3::from_columns(&[x, y, z]);
    let to_tool = Rotation3::from_matrix_unchecked(rotation.transpose());
    // The shape's extents along the tool's axes: its box in a frame turned that way.
    let turned =
        Isometry3::from_parts(nalgebra::Translation3::identity(), UnitQuaternion::from_rotation_matrix(&to_tool)) * at;
    let aabb = shape.compute_aabb(&to_pose(&turned));
    let (lo, hi) = (aabb.mins, aabb.maxs);
    let (lo, hi) = (
        Vector3::new(f64::from(lo.x), f64::from(lo.y), f64::from(lo.z)),
        Vector3::new(f64::from(hi.x), f64::from(hi.y), f64::from(hi.z)),
    );
    let width = hi.y - lo.y;
    let depth = (hi.z - lo.z).max(0.0);
    let into = hi.z - (DEPTH_IN * M_PER_IN).min(depth / 4.0);
    let local = Vector3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, into);
    let position = to_tool.inverse() * local;
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation));
    width
        .is_finite()
        .then(|| (Isometry3::from_parts(nalgebra::Translation3::from(position), rotation), width, into - lo.z))
}

/// A unit vector at right angles to `v`.
fn any_perpendicular(v: &Vector3<f64>) -> Vector3<f64> {
    let other = if v.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    v.cross(&other).normalize()
}

/// How far `point` is from the line through `through` along `direction` (unit).
fn distance_to_line(point: &Vector3<f64>, through: &Vector3<f64>, direction: &Vector3<f64>) -> f64 {
    let d = point - through;
    (d - direction * d.dot(direction)).norm()
}

/// Whether a grasp found already is this one (the same place and turn, within 0.01 in and a
/// hundredth of a radian, or the same turned half round about the approach: the fingers
/// swapped).
fn same_grasp(grasp: &Grasp, tool: &aml_core::robot::Frame, opening: f64) -> bool {
    if (grasp.frame.position - tool.position).norm() > 0.01 || (grasp.opening - opening).abs() > 0.01 {
        return false;
    }
    let (a, b) = (grasp.frame.rotation, tool.rotation);
    let same_z = a.column(2).dot(&b.column(2)) > 0.9999;
    let jaw = a.column(1).dot(&b.column(1)).abs() > 0.9999;
    same_z && jaw
}
