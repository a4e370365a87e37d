//! Faults a world file injects (`[[faults]]`): the held part slipping out of the gripper, and
//! an object pushed aside.
//!
//! A slip lets go of the part as a release does, and for as long as the part still overlaps
//! the robot it passes through the robot's colliders (its collision groups leave the robot
//! out), so the fingers that were squeezing it neither hold it up nor feel it; once its box
//! is clear of every robot collider's, it collides with the robot again.

use super::{Body, Physics, WORLD_GROUP, from_pose, to_pose};
use nalgebra::Vector3;
use rapier3d::math::Vector;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::prelude::{ColliderHandle, Group, InteractionGroups, InteractionTestMode};

impl Physics {
    /// Held part `index` slips out of its hand and falls, moving at `velocity_m_s`.
    pub fn slip(&mut self, index: usize, velocity_m_s: &Vector3<f64>) {
        if !self.is_held(index) {
            return;
        }
        self.release(index, velocity_m_s);
        self.touch_robot(index, false);
        if !self.slipping.contains(&index) {
            self.slipping.push(index);
        }
    }

    /// Whether part `index` is slipping out of a hand, not yet clear of the robot.
    pub fn is_slipping(&self, index: usize) -> bool {
        self.slipping.contains(&index)
    }

    fn object_colliders_of(&self, index: usize) -> Vec<ColliderHandle> {
        let mut handles: Vec<ColliderHandle> =
            self.owners.iter().filter(|(_, b)| **b == Body::Object(index)).map(|(h, _)| h).collect();
        handles.sort_by_key(|h| h.into_raw_parts());
        handles
    }

    /// Whether object `index` collides with the robot.
    fn touch_robot(&mut self, index: usize, touch: bool) {
        let filter = if touch { Group::ALL } else { WORLD_GROUP };
        let groups = InteractionGroups::new(WORLD_GROUP, filter, InteractionTestMode::And);
        for handle in self.object_colliders_of(index) {
            if let Some(collider) = self.world.colliders.get_mut(handle) {
                collider.set_collision_groups(groups);
            }
        }
    }

    /// Ends a slip once the part's box is clear of every robot collider's (at each step).
    /// The boxes are computed where the colliders are now: a free tick moves the links
    /// without telling the broad phase, so its tree may be behind.
    pub(super) fn end_slip_if_clear(&mut self) {
        if self.slipping.is_empty() {
            return;
        }
        let robot: Vec<Aabb> = self
            .link_colliders
            .iter()
            .filter_map(|(h, _)| self.world.colliders.get(*h))
            .map(|c| c.compute_aabb())
            .collect();
        for index in self.slipping.clone() {
            let clear = self.object_colliders_of(index).into_iter().all(|handle| {
                let Some(collider) = self.world.colliders.get(handle) else { return true };
                let aabb = collider.compute_aabb();
                !robot.iter().any(|r| r.intersects(&aabb))
            });
            if clear {
                self.touch_robot(index, true);
                self.slipping.retain(|&i| i != index);
            }
        }
    }

    /// Moves free object `index` by `by_m` and leaves it at rest; false (and nothing moves)
    /// when it is held or fixed.
    pub fn push(&mut self, index: usize, by_m: &Vector3<f64>) -> bool {
        if self.is_held(index) || !self.is_free(index) {
            return false;
        }
        let Some(body) = self.object_bodies.get(index).and_then(|h| self.world.bodies.get_mut(*h)) else {
            return false;
        };
        let mut pose = from_pose(body.position());
        pose.translation.vector += by_m;
        body.set_position(to_pose(&pose), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
        body.wake_up(true);
        // The broad phase must see it where it is now.
        self.rebuilt = true;
        true
    }
}
