//! Free ticks: a tick in which only the robot would move, clear of everything, puts the
//! robot's bodies at their commanded poses without a rapier step (see [`Physics::step`]),
//! and the clearance budgets that let a body found clear skip the query for a while.

use super::Physics;
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::prelude::RigidBodyHandle;

/// How close (m) a robot-side collider's box may come to another collider's before the tick
/// must be a full physics step: rapier pairs colliders whose boxes come within its prediction
/// distance (0.2 mm at the workcell's scale); the rest covers a tick's travel at any speed
/// the servos reach (0.5 m/s is 0.5 mm a tick) with room to spare.
pub(super) const FREE_MARGIN_M: f32 = 2e-3;

/// How much farther than [`FREE_MARGIN_M`] a robot-side body is looked for clearance, so that
/// it need not be looked at again until it has moved that far (m).
const CLEAR_REACH_M: f64 = 0.01;

impl Physics {
    /// Whether the last tick moved only the robot, clear of everything (see [`Physics::step`]).
    pub fn last_tick_free(&self) -> bool {
        self.last_tick_free
    }

    /// The robot-side bodies: the held objects, then the links from the last (the hand's
    /// end of the chain, what comes near things first) to the first.
    pub(super) fn robot_bodies(&self) -> Vec<RigidBodyHandle> {
        let mut bodies = Vec::with_capacity(self.held.len() + self.link_bodies.len());
        bodies.extend(self.held.iter().filter_map(|h| self.object_bodies.get(h.index).copied()));
        bodies.extend(self.link_bodies.iter().rev().copied());
        bodies
    }

    /// How far each of [`Physics::robot_bodies`] reaches from its origin (m): the farthest
    /// point of any of its colliders' bounding spheres.
    pub(super) fn robot_reaches(&self) -> Vec<f64> {
        let reach = |handle: RigidBodyHandle| {
            let Some(body) = self.world.bodies.get(handle) else { return f64::INFINITY };
            body.colliders()
                .iter()
                .filter_map(|&c| self.world.colliders.get(c))
                .map(|c| {
                    let sphere = c.shape().compute_local_bounding_sphere();
                    let offset = c.position_wrt_parent().map_or(0.0, |p| p.translation.length());
                    (offset + sphere.center().length() + sphere.radius()) as f64
                })
                .fold(0.0, f64::max)
        };
        self.robot_bodies().into_iter().map(reach).collect()
    }

    /// Whether this tick needs no rapier step (see [`Physics::step`]): if so, how far each of
    /// the `robot`'s bodies ([`Physics::robot_bodies`]) may move from its commanded pose and stay clear (m).
    ///
    /// A body's colliders found clear by [`FREE_MARGIN_M`] plus [`CLEAR_REACH_M`] stay clear by
    /// the margin while the body moves less than the reach in all (a point moved that far
    /// stays inside its box loosened by as much): until then its ticks need no query.
    pub(super) fn clear_of_everything(&self, robot: &[RigidBodyHandle]) -> Option<Vec<f64>> {
        let bodies = &self.world.bodies;
        if self.rebuilt || self.world.islands.active_bodies().any(|h| bodies.get(h).is_some_and(|b| b.is_dynamic())) {
            return None;
        }
        let others = super::held_excluded(!self.held.is_empty());
        let mut budgets = Vec::with_capacity(robot.len());
        for (i, &handle) in robot.iter().enumerate() {
            let body = bodies.get(handle)?;
            let (now, next) = (*body.position(), *body.next_position());
            let clear_by = |margin: f32| {
                body.colliders().iter().all(|&collider| {
                    let Some(collider) = self.world.colliders.get(collider) else { return false };
                    let local = collider.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
                    // The other colliders' boxes in the broad phase are current: nothing but
                    // the robot has moved since the last full step.
                    let aabb = collider.shape().compute_aabb(&(next * local)).loosened(margin);
                    self.world.intersect_aabb_conservative(aabb, others).next().is_none()
                })
            };
            let reach = self.robot_reach.get(i).copied().unwrap_or(f64::INFINITY);
            let left = self.clear_budgets.get(i).copied().unwrap_or(0.0) - Physics::travel_bound(reach, &now, &next);
            let budget = if left >= 0.0 {
                left
            } else if clear_by(FREE_MARGIN_M + CLEAR_REACH_M as f32) {
                CLEAR_REACH_M
            } else if clear_by(FREE_MARGIN_M) {
                0.0
            } else {
                return None;
            };
            budgets.push(budget);
        }
        Some(budgets)
    }

    /// How far any point of a body `reach` across moves from pose `now` to `next` (m), at most.
    fn travel_bound(reach: f64, now: &Pose, next: &Pose) -> f64 {
        let moved = (next.translation - now.translation).length() as f64;
        let turned = (now.rotation.inverse() * next.rotation).to_axis_angle().1.abs() as f64;
        // f32 rounding of the poses, with room to spare.
        moved + turned * reach + 1e-6
    }
}
