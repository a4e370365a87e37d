//! How far the robot is from the world, for planning moves free of collisions (issue 21):
//! the links that move (an arm's: bridge, carriage, ram, wrist, hand, fingers), posed for a
//! configuration by the kinematics, with the parts their hands hold, against the world's
//! objects where they stand and the links that stay where they are (another arm's), with
//! parry's distance queries on the shapes the physics itself builds. A configuration is
//! clear when every such pair is farther apart than the margin.
//!
//! Moving shapes are not tested against each other (a hand touches the part it holds; an
//! arm's links touch along their slides), nor the robot's fixed links (its base and rails,
//! which the moving links run on) against anything.

use super::{PhysicsError, rapier_shape, to_pose};
use crate::description::{M_PER_IN, RobotModel};
use crate::kinematics;
use crate::world::WorldObject;
use nalgebra::Isometry3;
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::parry::query::ClosestPoints;
use rapier3d::parry::shape::Shape;
use rapier3d::prelude::SharedShape;

/// One shape that moves with a link: the link, the shape's pose in the link's frame, the
/// shape, and what to call it (the link's name, or the held part's).
type Moving = (usize, Isometry3<f64>, SharedShape, String);

/// A moving shape where it is (its pose, shape and box) and a still one (its pose, shape and
/// box), with their owners' names.
type Pair<'a> = (Pose, &'a dyn Shape, Aabb, &'a Pose, &'a dyn Shape, Aabb, &'a str, &'a str);

/// The least distance between a point of one box and a point of the other (m): no two
/// shapes inside them are nearer.
fn gap(a: &Aabb, b: &Aabb) -> f32 {
    let apart = (a.mins - b.maxs).max(b.mins - a.maxs).max(rapier3d::math::Vector::ZERO);
    apart.length()
}

/// The moving shapes and the still ones, ready for queries.
pub struct Clearance {
    moving: Vec<Moving>,
    /// The still shapes where they are, their boxes, and their owners' names.
    world: Vec<(Pose, SharedShape, Aabb, String)>,
    margin_m: f32,
}

impl std::fmt::Debug for Clearance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Clearance")
            .field("moving", &self.moving.len())
            .field("world", &self.world.len())
            .field("margin_m", &self.margin_m)
            .finish()
    }
}

impl Clearance {
    /// Arm `arm` of `model` against `objects` (each where it stands now, in metres), kept
    /// `margin_in` inches clear.
    pub fn new(
        model: &RobotModel,
        arm: usize,
        objects: &[(Isometry3<f64>, &WorldObject)],
        margin_in: f64,
    ) -> Result<Clearance, PhysicsError> {
        let links = model.arms.get(arm).map_or_else(|| vec![false; model.links.len()], |a| a.links.clone());
        Clearance::of_links(model, &links, objects, margin_in)
    }

    /// The links of `model` marked in `moving` against `objects`, kept `margin_in` inches
    /// clear.
    pub fn of_links(
        model: &RobotModel,
        moving: &[bool],
        objects: &[(Isometry3<f64>, &WorldObject)],
        margin_in: f64,
    ) -> Result<Clearance, PhysicsError> {
        let margin_m = (margin_in.max(0.0) * M_PER_IN) as f32;
        let mut clearance = Clearance { moving: Vec::new(), world: Vec::new(), margin_m };
        for (index, link) in model.links.iter().enumerate() {
            if !moving.get(index).copied().unwrap_or(false) {
                continue;
            }
            for (local, shape) in &link.collisions {
                let (shared, along, _) = rapier_shape(&link.name, shape, false)?;
                clearance.moving.push((index, local * along, shared, link.name.clone()));
            }
        }
        for (pose, object) in objects {
            for (local, shape) in &object.shapes {
                let (shared, along, _) = rapier_shape(&object.name, shape, object.fixed)?;
                clearance.add_still(&(pose * local * along), shared, &object.name);
            }
        }
        Ok(clearance)
    }

    fn add_still(&mut self, pose: &Isometry3<f64>, shape: SharedShape, name: &str) {
        let at = to_pose(pose);
        let aabb = shape.compute_aabb(&at);
        self.world.push((at, shape, aabb, name.to_string()));
    }

    /// A part held by link `link` (its hand's tool link), at `in_link` in the link's frame:
    /// it moves with the link and is kept clear too.
    pub fn hold(&mut self, link: usize, in_link: &Isometry3<f64>, object: &WorldObject) -> Result<(), PhysicsError> {
        for (local, shape) in &object.shapes {
            let (shared, along, _) = rapier_shape(&object.name, shape, false)?;
            self.moving.push((link, in_link * local * along, shared, object.name.clone()));
        }
        Ok(())
    }

    /// The links of `model` marked in `still`, at `poses` (every link's, in metres), as
    /// obstacles: another arm, standing where it is.
    pub fn add_links(
        &mut self,
        model: &RobotModel,
        still: &[bool],
        poses: &[Isometry3<f64>],
    ) -> Result<(), PhysicsError> {
        for (index, link) in model.links.iter().enumerate() {
            let Some(pose) = poses.get(index).filter(|_| still.get(index).copied().unwrap_or(false)) else { continue };
            for (local, shape) in &link.collisions {
                let (shared, along, _) = rapier_shape(&link.name, shape, false)?;
                self.add_still(&(pose * local * along), shared, &link.name);
            }
        }
        Ok(())
    }

    /// The margin (in).
    pub fn margin_in(&self) -> f64 {
        f64::from(self.margin_m) / M_PER_IN
    }

    /// Whether the robot at these AML joint positions (all of the robot's: the gripper's
    /// opening counts) is farther than the margin from everything still (with no margin:
    /// not touching anything).
    pub fn clear(&self, model: &RobotModel, aml_positions: &[f64]) -> bool {
        let poses = kinematics::link_poses(model, &model.urdf_positions(aml_positions));
        self.pairs(&poses, self.margin_m).into_iter().all(|(pose, shape, _, object_pose, object_shape, _, _, _)| {
            // Farther than the margin, or a query parry cannot answer (two meshes' concave
            // parts), which counts as touching.
            matches!(
                rapier3d::parry::query::closest_points(&pose, shape, object_pose, object_shape, self.margin_m),
                Ok(ClosestPoints::Disjoint)
            )
        })
    }

    /// The closest pair no farther apart than the margin, if any: the distance (m, 0 when
    /// they touch or overlap), the moving shape's owner (a link, or a part held) and the
    /// still one's (an object, or a link of another arm).
    pub fn nearest(&self, model: &RobotModel, aml_positions: &[f64]) -> Option<(f64, String, String)> {
        let poses = kinematics::link_poses(model, &model.urdf_positions(aml_positions));
        let mut worst: Option<(f64, String, String)> = None;
        for (pose, shape, _, object_pose, object_shape, _, owner, name) in self.pairs(&poses, self.margin_m) {
            let distance =
                rapier3d::parry::query::distance(&pose, shape, object_pose, object_shape).map_or(0.0, |d| d.distance);
            if distance <= self.margin_m && worst.as_ref().is_none_or(|w| f64::from(distance) < w.0) {
                worst = Some((f64::from(distance), owner.to_string(), name.to_string()));
            }
        }
        worst
    }

    /// How far (m) any point of the moving shapes hanging below URDF joint `joint` can be
    /// from the joint's origin (the child link's), whatever the joints between do: along the
    /// chain from the joint down to each shape, the distances between the joints' origins
    /// (fixed across a revolute joint; across a prismatic one, longer by at most its travel),
    /// then to the shape's bounding sphere. A turn of the joint by θ moves no point of them
    /// farther than this times θ. Measured with the joints at `aml_positions`.
    pub fn reach_below(&self, model: &RobotModel, aml_positions: &[f64], joint: usize) -> f64 {
        let poses = kinematics::link_poses(model, &model.urdf_positions(aml_positions));
        let Some(top) = model.joints.get(joint) else { return 0.0 };
        let origin = |j: usize| poses[model.joints[j].child].translation.vector;
        let mut reach: f64 = 0.0;
        for (link, local, shape, _) in &self.moving {
            // The joints from the shape's link up to `joint`, nearest the shape first.
            let mut chain = Vec::new();
            let mut at = *link;
            let found = loop {
                let Some(parent) = model.joints.iter().position(|j| j.child == at) else { break false };
                if parent == joint {
                    break true;
                }
                chain.push(parent);
                at = model.joints[parent].parent;
            };
            if !found {
                continue;
            }
            let sphere = shape.compute_bounding_sphere(&to_pose(&(poses[*link] * local)));
            let centre = nalgebra::Vector3::new(
                f64::from(sphere.center.x),
                f64::from(sphere.center.y),
                f64::from(sphere.center.z),
            );
            let mut length = f64::from(sphere.radius);
            let mut from = centre;
            for &j in &chain {
                length += (from - origin(j)).norm();
                if model.joints[j].kind == crate::description::UrdfJointKind::Prismatic {
                    length += model.joints[j].upper - model.joints[j].lower;
                }
                from = origin(j);
            }
            length += (from - poses[top.child].translation.vector).norm();
            reach = reach.max(length);
        }
        reach
    }

    /// How far the robot at these AML joint positions is from everything still (in), up to
    /// `cutoff_in` (anything farther counts as that far); 0 when it touches something. The
    /// pairs are measured in the order of their boxes' gaps, stopping at the first whose gap
    /// is no nearer than the nearest pair found.
    pub fn distance_in(&self, model: &RobotModel, aml_positions: &[f64], cutoff_in: f64) -> f64 {
        let poses = kinematics::link_poses(model, &model.urdf_positions(aml_positions));
        let mut best = (cutoff_in.max(0.0) * M_PER_IN) as f32;
        let mut pairs: Vec<(f32, Pair<'_>)> =
            self.pairs(&poses, best).into_iter().map(|pair| (gap(&pair.2, &pair.5), pair)).collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (gap, (pose, shape, _, object_pose, object_shape, _, _, _)) in pairs {
            if gap >= best {
                break;
            }
            match rapier3d::parry::query::closest_points(&pose, shape, object_pose, object_shape, best) {
                Ok(ClosestPoints::Disjoint) => {}
                Ok(ClosestPoints::WithinMargin(a, b)) => best = best.min((a - b).length()),
                // Touching, or a query parry cannot answer (two meshes' concave parts).
                Ok(ClosestPoints::Intersecting) | Err(_) => return 0.0,
            }
        }
        f64::from(best) / M_PER_IN
    }

    /// Every pair of a moving shape (posed by `poses`) and a still one whose boxes are
    /// within `within` (m) of each other (boxes farther apart, so are the shapes): the still
    /// shapes near the moving ones' common box first, then each moving shape against those.
    fn pairs(&self, poses: &[Isometry3<f64>], within: f32) -> Vec<Pair<'_>> {
        let mut posed = Vec::with_capacity(self.moving.len());
        let mut common: Option<Aabb> = None;
        for (link, local, shape, owner) in &self.moving {
            let Some(link_pose) = poses.get(*link) else { continue };
            let pose = to_pose(&(link_pose * local));
            let aabb = shape.compute_aabb(&pose);
            let reach = aabb.loosened(within);
            common = Some(common.map_or(reach, |c| c.merged(&reach)));
            posed.push((pose, aabb, reach, shape.as_ref(), owner.as_str()));
        }
        let Some(common) = common else { return Vec::new() };
        let near: Vec<&(Pose, SharedShape, Aabb, String)> =
            self.world.iter().filter(|w| common.intersects(&w.2)).collect();
        let mut pairs = Vec::new();
        for (pose, aabb, reach, shape, owner) in posed {
            for (object_pose, object_shape, object_aabb, name) in near.iter().copied() {
                if reach.intersects(object_aabb) {
                    pairs.push((
                        pose,
                        shape,
                        aabb,
                        object_pose,
                        object_shape.as_ref(),
                        *object_aabb,
                        owner,
                        name.as_str(),
                    ));
                }
            }
        }
        pairs
    }
}
