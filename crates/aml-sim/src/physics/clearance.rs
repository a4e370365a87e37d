//! How far an arm is from the world, for planning moves free of collisions (issue 21): the
//! arm's links (everything that moves with its first tool joint: bridge, carriage, ram,
//! wrist, hand, fingers), posed for a configuration by the kinematics, against the world's
//! objects where they stand, with parry's distance queries on the shapes the physics itself
//! builds. A configuration is clear when every pair is at least the margin apart.
//!
//! Not here yet: a part the hand holds (it should move with the hand and be kept clear of
//! the world too), and the other arm of a two-arm robot.

use super::{PhysicsError, rapier_shape, to_pose};
use crate::description::{M_PER_IN, RobotModel};
use crate::kinematics;
use crate::world::WorldObject;
use nalgebra::Isometry3;
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::prelude::SharedShape;

/// The arm's shapes and the world's, ready for queries.
pub struct Clearance {
    arm: usize,
    /// The arm's links' shapes: the link, the shape's pose in it, the shape.
    moving: Vec<(usize, Isometry3<f64>, SharedShape)>,
    /// The world's shapes where they are, their boxes loosened by the margin, and their
    /// objects' names.
    world: Vec<(Pose, SharedShape, Aabb, String)>,
    margin_m: f32,
}

impl std::fmt::Debug for Clearance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Clearance")
            .field("arm", &self.arm)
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
        let mut moving = Vec::new();
        let links = model.arms.get(arm).map_or(&[][..], |a| &a.links[..]);
        for (index, link) in model.links.iter().enumerate() {
            if !links.get(index).copied().unwrap_or(false) {
                continue;
            }
            for (local, shape) in &link.collisions {
                let (shared, along, _) = rapier_shape(&link.name, shape, false)?;
                moving.push((index, local * along, shared));
            }
        }
        let margin_m = (margin_in.max(0.0) * M_PER_IN) as f32;
        let mut world = Vec::new();
        for (pose, object) in objects {
            for (local, shape) in &object.shapes {
                let (shared, along, _) = rapier_shape(&object.name, shape, object.fixed)?;
                let at = to_pose(&(pose * local * along));
                let aabb = shared.compute_aabb(&at).loosened(margin_m);
                world.push((at, shared, aabb, object.name.clone()));
            }
        }
        Ok(Clearance { arm, moving, world, margin_m })
    }

    /// Whether the arm at these AML joint positions (all of the robot's: the gripper's
    /// opening counts) is farther than the margin from every object (with no margin: not
    /// touching any).
    pub fn clear(&self, model: &RobotModel, aml_positions: &[f64]) -> bool {
        self.nearest(model, aml_positions).is_none()
    }

    /// The closest pair no farther apart than the margin, if any: the distance (m, 0 when
    /// they touch or overlap), the link's name and the object's.
    pub fn nearest(&self, model: &RobotModel, aml_positions: &[f64]) -> Option<(f64, String, String)> {
        let poses = kinematics::link_poses(model, &model.urdf_positions(aml_positions));
        let mut worst: Option<(f64, String, String)> = None;
        for (link, local, shape) in &self.moving {
            let Some(link_pose) = poses.get(*link) else { continue };
            let pose = to_pose(&(link_pose * local));
            let aabb = shape.compute_aabb(&pose);
            for (object_pose, object_shape, object_aabb, name) in &self.world {
                // Boxes farther apart than the margin: so are the shapes.
                if !aabb.intersects(object_aabb) {
                    continue;
                }
                // A query parry cannot answer (two meshes' concave parts) counts as touching.
                let distance =
                    rapier3d::parry::query::distance(&pose, shape.as_ref(), object_pose, object_shape.as_ref())
                        .map_or(0.0, |d| d.distance);
                if distance <= self.margin_m && worst.as_ref().is_none_or(|w| f64::from(distance) < w.0) {
                    worst = Some((f64::from(distance), model.links[*link].name.clone(), name.clone()));
                }
            }
        }
        worst
    }
}
