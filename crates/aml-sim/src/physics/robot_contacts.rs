//! What touches the robot: every contact on the robot side with its force, from the contact
//! graph's pairs of the robot's own colliders and parry's exact overlaps, and the overlap of
//! the hand on the part it holds, kept in the link's frame while the gripper is still.

use super::{Body, Physics, from_pose, to_pose};
use nalgebra::{Isometry3, Vector3};
use rapier3d::math::Pose;
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::utils::PoseOpt;
use rapier3d::prelude::{ColliderHandle, ContactPair, PairContacts};

/// A contact on the robot side (a link, or the object the hand holds) from the world, with
/// the force the world applies to it.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotContact {
    /// The robot-side body: a link, or the held object.
    pub robot: Body,
    /// What it touches: a world object (possibly the held object, for the fingers).
    pub other: Body,
    /// The deepest point of the contact on the robot-side body (world, m).
    pub point_m: Vector3<f64>,
    /// The force on the robot-side body (world, N).
    pub force_n: Vector3<f64>,
    /// How deep the bodies overlap (m).
    pub depth_m: f64,
}

/// Values by collider pair, for the handful of pairs the robot touches at a time: a list
/// searched in order (cheaper than hashing the pair at these sizes).
#[derive(Clone, Debug)]
pub(super) struct PairMap<V>(Vec<((ColliderHandle, ColliderHandle), V)>);

impl<V> Default for PairMap<V> {
    fn default() -> Self {
        PairMap(Vec::new())
    }
}

impl<V> PairMap<V> {
    fn get(&self, pair: &(ColliderHandle, ColliderHandle)) -> Option<&V> {
        self.0.iter().find(|(p, _)| p == pair).map(|(_, v)| v)
    }

    fn insert(&mut self, pair: (ColliderHandle, ColliderHandle), value: V) {
        match self.0.iter_mut().find(|(p, _)| *p == pair) {
            Some((_, v)) => *v = value,
            None => self.0.push((pair, value)),
        }
    }

    /// Adds (or updates) every pair of `other`.
    pub(super) fn extend(&mut self, other: PairMap<V>) {
        for (pair, value) in other.0 {
            self.insert(pair, value);
        }
    }

    /// Keeps the pairs `keep` says to.
    pub(super) fn retain(&mut self, keep: impl Fn(&(ColliderHandle, ColliderHandle)) -> bool) {
        self.0.retain(|(pair, _)| keep(pair));
    }
}

/// How deep two colliders overlap (m), the normal from the first into the second and the
/// deepest point on the first.
type Overlap = (f64, Vector3<f64>, Vector3<f64>);

/// An overlap of a link on the held object, as found in the link collider's frame: what
/// [`Physics::overlap`] gives, at a relative pose.
#[derive(Clone, Copy, Debug)]
pub(super) struct HandOverlap {
    relative: [u32; 7],
    found: Option<Overlap>,
}

/// Slack on how far an overlap can grow in one tick beyond the bodies' travel (m): solver
/// corrections and rounding.
const TRAVEL_SLACK_M: f64 = 2e-5;

/// How far bounding spheres are loosened before the test that rules an overlap out (m): more
/// than their rounding, far less than any depth a sensor reads.
const BOUND_SLACK_M: f32 = 1e-5;

/// How deep two shapes at two poses overlap (m), the normal from the first into the second
/// and the deepest point on the first (in the frame of the poses), when they do.
fn overlap_at(
    pose1: &Pose,
    shape1: &dyn rapier3d::parry::shape::Shape,
    pose2: &Pose,
    shape2: &dyn rapier3d::parry::shape::Shape,
) -> Option<Overlap> {
    // Spheres around the two (loosened a little against rounding) that do not meet rule an
    // overlap out cheaply; most pairs the broad phase offers are this far apart. (Spheres,
    // not boxes: a cylinder's box takes six support-point queries, a sphere none.)
    let sphere1 = shape1.compute_bounding_sphere(pose1).loosened(BOUND_SLACK_M);
    if !sphere1.intersects(&shape2.compute_bounding_sphere(pose2)) {
        return None;
    }
    // The boolean test first: the penetration query alone can report a spurious overlap
    // for convex shapes that are close but apart (flat faces parallel).
    if !rapier3d::parry::query::intersection_test(pose1, shape1, pose2, shape2).is_ok_and(|i| i.intersecting) {
        return None;
    }
    let contact = rapier3d::parry::query::contact(pose1, shape1, pose2, shape2, 0.0).ok()??;
    if contact.dist >= 0.0 {
        return None;
    }
    let normal = Vector3::new(contact.normal1.x as f64, contact.normal1.y as f64, contact.normal1.z as f64);
    let point = Vector3::new(contact.point1.x as f64, contact.point1.y as f64, contact.point1.z as f64);
    Some((-(contact.dist as f64), normal, point))
}

/// Where a contact pair's push acts on its robot-side collider (world, m): the centre of its
/// contact manifolds' points, each weighted by its share of the push. Against a free object
/// that is the solver's impulse at the point; against a fixed or held one (a stiff contact)
/// how deep the point is, the manifolds' depths carried to the overlap now (`depth_m`): the
/// narrow phase found them at the start of the step, before the robot moved. None when no
/// point of them presses. (Parry's deepest point alone is any point of a face-to-face patch,
/// one that depends on where on the table the patch is: the wrist read torques that changed
/// sign across the table.)
fn pressure_centre(
    physics: &Physics,
    pair: &ContactPair,
    robot_collider: ColliderHandle,
    robot_second: bool,
    depth_m: f64,
    by_impulse: bool,
) -> Option<Vector3<f64>> {
    let PairContacts::Rigid(rigid) = &pair.contacts else { return None };
    let pose = *physics.world.colliders.get(robot_collider)?.position();
    let deepest = rigid.manifolds.iter().flat_map(|m| &m.points).map(|p| -(p.dist as f64)).reduce(f64::max)?;
    let shift = depth_m - deepest;
    let impulses: f64 = rigid.manifolds.iter().flat_map(|m| &m.points).map(|p| p.data.impulse.max(0.0) as f64).sum();
    let by_impulse = by_impulse && impulses > 0.0;
    let mut sum = Vector3::zeros();
    let mut weights = 0.0;
    for manifold in &rigid.manifolds {
        let subshape = if robot_second { manifold.subshape_pos2() } else { manifold.subshape_pos1() };
        let at = subshape.prepend_to(&pose);
        for point in &manifold.points {
            let weight =
                if by_impulse { point.data.impulse.max(0.0) as f64 } else { (shift - point.dist as f64).max(0.0) };
            if weight > 0.0 {
                let local = if robot_second { point.local_p2 } else { point.local_p1 };
                let world = at * local;
                sum += Vector3::new(world.x as f64, world.y as f64, world.z as f64) * weight;
                weights += weight;
            }
        }
    }
    (weights > 0.0).then(|| sum / weights)
}

/// How closely the normals of two stiff contacts of the same two bodies must agree for them
/// to be one face's contact (the cosine of 10 degrees).
const SAME_FACE_COS: f64 = 0.985;

/// The contacts found, stiff ones (`true`: against fixed geometry or the held part) of the
/// same two bodies on the same face merged into one. The contact stiffness is the robot's
/// compliance in series with rigid bodies, so a face pressed into a body made of several
/// colliders (the beam's four boxes round its bore, under the bolt's head) presses as far as
/// its deepest overlap, once: summed per collider it read four times the force (145 ozf where
/// a 0.5 in/s stop onto the beam presses 36). The merged contact has the deepest overlap's
/// force and depth, at the depth-weighted centre of the merged contacts' points.
fn merge_faces(found: Vec<(RobotContact, bool)>) -> Vec<RobotContact> {
    let mut merged: Vec<(RobotContact, Option<f64>)> = Vec::with_capacity(found.len());
    for (contact, stiff) in found {
        if stiff {
            let direction = contact.force_n.normalize();
            let face = merged.iter_mut().find(|(c, weight)| {
                weight.is_some()
                    && c.robot == contact.robot
                    && c.other == contact.other
                    && c.force_n.normalize().dot(&direction) > SAME_FACE_COS
            });
            if let Some((face, Some(weight))) = face {
                let total = *weight + contact.depth_m;
                face.point_m = (face.point_m * *weight + contact.point_m * contact.depth_m) / total;
                *weight = total;
                if contact.depth_m > face.depth_m {
                    face.force_n = contact.force_n;
                    face.depth_m = contact.depth_m;
                }
                continue;
            }
        }
        let weight = stiff.then_some(contact.depth_m);
        merged.push((contact, weight));
    }
    merged.into_iter().map(|(contact, _)| contact).collect()
}

impl Physics {
    /// How deep each of a just-held object's `colliders` rests in fixed geometry now (m), by
    /// pair (see `Physics::resting_depths`). The part's colliders were just rebuilt, so the
    /// broad phase has no pairs of theirs yet: each one's box is looked up among the others'.
    pub(super) fn held_resting_depths(&self, colliders: &[ColliderHandle]) -> PairMap<f64> {
        let mut depths = PairMap::default();
        let others = super::held_excluded(!self.held.is_empty());
        for &held in colliders {
            let Some(collider) = self.world.colliders.get(held) else { continue };
            let aabb = collider.compute_aabb();
            for (other, other_collider) in self.world.intersect_aabb_conservative(aabb, others) {
                let fixed = matches!(self.owners.get(other), Some(Body::Object(i)) if !self.is_free(*i));
                if !fixed {
                    continue;
                }
                let overlap = overlap_at(
                    collider.position(),
                    collider.shape(),
                    other_collider.position(),
                    other_collider.shape(),
                );
                if let Some((depth, _, _)) = overlap {
                    depths.insert((held, other), depth);
                }
            }
        }
        depths
    }

    /// The colliders of every held object, part by part, each in handle order.
    pub(super) fn held_colliders(&self) -> impl Iterator<Item = ColliderHandle> + '_ {
        self.held.iter().flat_map(|h| h.colliders.iter().copied())
    }

    /// Whether a body is on the robot's side: a link, or an object a hand holds.
    pub(super) fn robot_side(&self, body: Body) -> bool {
        match body {
            Body::Link(_) => true,
            Body::Object(i) => self.is_held(i),
        }
    }

    /// Every contact on the robot side after the last step. Against a free object the
    /// force is the solver's, at most the compliance's; against a fixed object or the held
    /// one (which the solver cannot push apart from a servoed arm) it is the compliance of
    /// the contact: the exact overlap depth from parry times `stiffness_n_per_m`, along the
    /// contact normal, once per face (see `merge_faces`). This is what a strain-gauge sensor
    /// in a stiff structure reads. Each force acts at its contact's centre of pressure.
    pub fn robot_contacts(&mut self, stiffness_n_per_m: f64) -> Vec<RobotContact> {
        let held: Vec<(usize, Vec<ColliderHandle>, Option<Isometry3<f64>>)> =
            self.held.iter().map(|h| (h.index, h.colliders.clone(), h.commanded)).collect();
        let mut found = Vec::new();
        let mut seen = PairMap::default();
        let mut resting = PairMap::default();
        // The contact graph's pairs of each robot-side collider with the world. Links never
        // meet links there; a link on a held object, two arms' links and two held parts are
        // measured directly below (a freshly held object's pairs are not in the contact graph
        // until the next step).
        let robot_side = self
            .link_colliders
            .iter()
            .map(|&(handle, link)| (handle, Body::Link(link)))
            .chain(held.iter().flat_map(|(i, colliders, _)| colliders.iter().map(move |&h| (h, Body::Object(*i)))));
        for (robot_collider, robot) in robot_side {
            for pair in self.world.narrow_phase.contact_pairs_with(robot_collider) {
                let (other_collider, flip) =
                    if pair.collider1 == robot_collider { (pair.collider2, false) } else { (pair.collider1, true) };
                let Some(&other) = self.owners.get(other_collider) else { continue };
                if self.robot_side(other) {
                    continue;
                }
                let Some((depth, normal, point)) = self.checked_overlap(robot_collider, other_collider, &mut seen)
                else {
                    continue;
                };
                let free_other = matches!(other, Body::Object(i) if self.is_free(i));
                let depth_now = depth;
                // The held part on what it rested on: only what goes beyond its rest presses.
                let depth = match self.resting_depths.get(&(robot_collider, other_collider)) {
                    Some(&rest) if !free_other && matches!(robot, Body::Object(_)) => {
                        resting.insert((robot_collider, other_collider), rest.min(depth));
                        if depth <= rest {
                            continue;
                        }
                        depth - rest
                    }
                    _ => depth,
                };
                let force = if free_other {
                    // The impulse acts on collider 2 of the pair; collider 1 feels the opposite.
                    let i = pair.total_impulse();
                    let on_second = Vector3::new(i.x as f64, i.y as f64, i.z as f64) / self.dt_s;
                    let solver = if flip { on_second } else { -on_second };
                    // The arm's compliance bounds it: the solver holds a free part pressed
                    // against what it rests on as a rigid stack, and its impulse grew 130 ozf
                    // in a tick as a disk was lowered onto one resting on the table.
                    let compliance = stiffness_n_per_m * depth;
                    let norm = solver.norm();
                    if norm > compliance { solver * (compliance / norm) } else { solver }
                } else {
                    // normal1 points from the robot-side body into the other: the push is opposite.
                    -normal * stiffness_n_per_m * depth
                };
                let point = pressure_centre(self, pair, robot_collider, flip, depth_now, free_other).unwrap_or(point);
                found
                    .push((RobotContact { robot, other, point_m: point, force_n: force, depth_m: depth }, !free_other));
            }
        }
        for (held, held_colliders, commanded) in held {
            // Bounding spheres that do not meet rule a pair out before its poses are looked at:
            // of a held part of many shapes, most never come near most links.
            let sphere = |physics: &Physics, handle: ColliderHandle| {
                physics
                    .world
                    .colliders
                    .get(handle)
                    .map(|c| c.shape().compute_bounding_sphere(c.position()).loosened(BOUND_SLACK_M))
            };
            let held_spheres: Vec<_> = held_colliders.iter().map(|&h| sphere(self, h)).collect();
            for i in 0..self.link_colliders.len() {
                let (link_collider, link) = self.link_colliders[i];
                let link_sphere = sphere(self, link_collider);
                for (&held_collider, held_sphere) in held_colliders.iter().zip(&held_spheres) {
                    if let (Some(a), Some(b)) = (&link_sphere, held_sphere)
                        && !a.intersects(b)
                    {
                        continue;
                    }
                    let overlap = self.hand_overlap(link_collider, link, held_collider, commanded);
                    if let Some((depth, normal, point)) = self.checked(link_collider, held_collider, overlap, &mut seen)
                    {
                        let force = -normal * stiffness_n_per_m * depth;
                        let contact = RobotContact {
                            robot: Body::Link(link),
                            other: Body::Object(held),
                            point_m: point,
                            force_n: force,
                            depth_m: depth,
                        };
                        found.push((contact, true));
                    }
                }
            }
        }
        found.extend(self.arm_on_arm_contacts(stiffness_n_per_m, &mut seen));
        found.extend(self.held_on_held_contacts(stiffness_n_per_m, &mut seen));
        self.last_depths = seen;
        self.resting_depths = resting;
        self.last_positions.record(&self.world.colliders);
        let key = |b: &Body| match b {
            Body::Link(i) => (0, *i),
            Body::Object(i) => (1, *i),
        };
        let mut found = merge_faces(found);
        found.sort_by(|x, y| {
            (key(&x.robot), key(&x.other)).cmp(&(key(&y.robot), key(&y.other))).then(x.depth_m.total_cmp(&y.depth_m))
        });
        found
    }

    /// Where two arms touch, each side's contact (stiff: both are servoed): the links of a
    /// robot never meet in the physics' collision groups, so the arms' colliders are tested
    /// against each other here, every tick, pairs whose bounding spheres meet. Nothing to do on
    /// a robot with one arm.
    fn arm_on_arm_contacts(&self, stiffness_n_per_m: f64, seen: &mut PairMap<f64>) -> Vec<(RobotContact, bool)> {
        let mut found = Vec::new();
        if self.model.arms.len() < 2 {
            return found;
        }
        let arm_of = |link: usize| self.model.arms.iter().position(|arm| arm.links[link]);
        let sphere = |handle: ColliderHandle| {
            self.world
                .colliders
                .get(handle)
                .map(|c| c.shape().compute_bounding_sphere(c.position()).loosened(BOUND_SLACK_M))
        };
        for (i, &(first, first_link)) in self.link_colliders.iter().enumerate() {
            let Some(first_arm) = arm_of(first_link) else { continue };
            for &(second, second_link) in &self.link_colliders[i + 1..] {
                if arm_of(second_link).is_none_or(|arm| arm == first_arm) {
                    continue;
                }
                if let (Some(a), Some(b)) = (sphere(first), sphere(second))
                    && !a.intersects(&b)
                {
                    continue;
                }
                let Some((depth, normal, point)) = self.checked_overlap(first, second, seen) else { continue };
                let force = -normal * stiffness_n_per_m * depth;
                let (a, b) = (Body::Link(first_link), Body::Link(second_link));
                found.push((RobotContact { robot: a, other: b, point_m: point, force_n: force, depth_m: depth }, true));
                found
                    .push((RobotContact { robot: b, other: a, point_m: point, force_n: -force, depth_m: depth }, true));
            }
        }
        found
    }

    /// Where two held parts (in two hands) touch, each side's contact (stiff: both move with
    /// servoed hands), tested as the arms' links are in [`Physics::arm_on_arm_contacts`].
    fn held_on_held_contacts(&self, stiffness_n_per_m: f64, seen: &mut PairMap<f64>) -> Vec<(RobotContact, bool)> {
        let mut found = Vec::new();
        let sphere = |handle: ColliderHandle| {
            self.world
                .colliders
                .get(handle)
                .map(|c| c.shape().compute_bounding_sphere(c.position()).loosened(BOUND_SLACK_M))
        };
        for (i, first) in self.held.iter().enumerate() {
            for second in &self.held[i + 1..] {
                for &a in &first.colliders {
                    for &b in &second.colliders {
                        if let (Some(x), Some(y)) = (sphere(a), sphere(b))
                            && !x.intersects(&y)
                        {
                            continue;
                        }
                        let Some((depth, normal, point)) = self.checked_overlap(a, b, seen) else { continue };
                        let force = -normal * stiffness_n_per_m * depth;
                        let (p, q) = (Body::Object(first.index), Body::Object(second.index));
                        let contact =
                            RobotContact { robot: p, other: q, point_m: point, force_n: force, depth_m: depth };
                        found.push((contact, true));
                        let contact =
                            RobotContact { robot: q, other: p, point_m: point, force_n: -force, depth_m: depth };
                        found.push((contact, true));
                    }
                }
            }
        }
        found
    }

    /// [`Physics::overlap`], refusing an overlap deeper than the bodies could have moved into
    /// each other since the last tick: parry's convex queries can report a spurious deep
    /// overlap for a cylinder just apart from a box, and real penetration only grows as fast
    /// as the surfaces approach.
    fn checked_overlap(
        &self,
        first: ColliderHandle,
        second: ColliderHandle,
        seen: &mut PairMap<f64>,
    ) -> Option<Overlap> {
        let found = self.overlap(first, second);
        self.checked(first, second, found, seen)
    }

    /// The check of [`Physics::checked_overlap`] on an overlap found.
    fn checked(
        &self,
        first: ColliderHandle,
        second: ColliderHandle,
        found: Option<Overlap>,
        seen: &mut PairMap<f64>,
    ) -> Option<Overlap> {
        let found = found?;
        let before = self.last_depths.get(&(first, second)).copied().unwrap_or(0.0);
        let travel = |handle: ColliderHandle| -> f64 {
            let (Some(collider), Some(previous)) = (self.world.colliders.get(handle), self.last_positions.get(handle))
            else {
                return f64::INFINITY;
            };
            let now = collider.position();
            let moved = (now.translation - previous.translation).length() as f64;
            let turned = (now.rotation.inverse() * previous.rotation).to_axis_angle().1.abs() as f64;
            moved + turned * collider.shape().compute_local_bounding_sphere().radius() as f64
        };
        let reachable = before + travel(first) + travel(second) + TRAVEL_SLACK_M;
        if found.0 > reachable {
            return None;
        }
        seen.insert((first, second), found.0);
        Some(found)
    }

    /// [`Physics::overlap`] of a link collider and a collider of the held object. Both move
    /// with the tool, so while the gripper is still their relative pose is the same from tick
    /// to tick: it is computed from the commanded poses (f64, so the same to the bit), the
    /// overlap found in the link collider's frame at that pose is kept, and only carried to
    /// where the link is now. (From the two world poses, each rounded to f32 on its own, the
    /// relative pose would change in its last bits every tick and the queries, GJK and EPA on
    /// a cylinder, run again: a third of the insertion's time.)
    fn hand_overlap(
        &mut self,
        link_collider: ColliderHandle,
        link: usize,
        held_collider: ColliderHandle,
        commanded: Option<Isometry3<f64>>,
    ) -> Option<Overlap> {
        let (Some(link_pose), Some(held_pose), Some(c1), Some(c2)) = (
            self.commanded_links.get(link),
            commanded,
            self.world.colliders.get(link_collider),
            self.world.colliders.get(held_collider),
        ) else {
            return self.overlap(link_collider, held_collider);
        };
        let local = |c: &rapier3d::prelude::Collider| from_pose(c.position_wrt_parent().unwrap_or(&Pose::IDENTITY));
        let relative = to_pose(&((link_pose * local(c1)).inverse() * (held_pose * local(c2))));
        let t = relative.translation;
        let q = relative.rotation;
        let bits = [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f32::to_bits);
        let found = match self.hand_overlaps.get(&(link_collider, held_collider)) {
            Some(known) if known.relative == bits => known.found,
            _ => {
                let found = overlap_at(&Pose::IDENTITY, c1.shape(), &relative, c2.shape());
                self.hand_overlaps.insert((link_collider, held_collider), HandOverlap { relative: bits, found });
                found
            }
        };
        let (depth, normal, point) = found?;
        let at = from_pose(c1.position());
        Some((depth, at.rotation * normal, (at * nalgebra::Point3::from(point)).coords))
    }

    /// How deep two colliders overlap (m), the normal from the first into the second and the
    /// deepest point on the first (world), when they do.
    fn overlap(&self, first: ColliderHandle, second: ColliderHandle) -> Option<Overlap> {
        let (c1, c2) = (self.world.colliders.get(first)?, self.world.colliders.get(second)?);
        overlap_at(c1.position(), c1.shape(), c2.position(), c2.shape())
    }
}

#[cfg(test)]
mod tests {
    use super::super::PhysicsParams;
    use super::*;
    use crate::{RobotModel, World};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    const IN: f64 = 0.0254;

    /// The fingers, `gripper_in` apart, on part1 held centred between them at the tool, the
    /// arm at `x_in` along X: every link and part collider pair by both ways of finding the
    /// overlap (the kept one in the link's frame, and parry's on the world poses).
    fn hand_on_part(physics: &mut Physics, x_in: f64, yaw_deg: f64, gripper_in: f64) -> Vec<[Option<Overlap>; 2]> {
        let joints = [x_in, 15.0, 10.0, yaw_deg, 0.0, 0.0, gripper_in];
        let poses = physics.command(&joints);
        let tool = poses[physics.model.arms[0].tool_link].translation.vector;
        // part1's origin is its bottom face; its middle 0.3 in above the fingertips.
        let turn = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians());
        let part = Isometry3::from_parts(Translation3::new(tool.x, tool.y, tool.z - 0.2 * IN), turn);
        let index = physics.held[0].index;
        physics.move_held(index, &part);
        physics.step();
        let held: Vec<ColliderHandle> = physics.held_colliders().collect();
        let commanded = physics.held[0].commanded;
        let links = physics.link_colliders.clone();
        let mut found = Vec::new();
        for &(link_collider, link) in &links {
            for &held_collider in &held {
                let kept = physics.hand_overlap(link_collider, link, held_collider, commanded);
                found.push([kept, physics.overlap(link_collider, held_collider)]);
            }
        }
        found
    }

    #[test]
    fn a_kept_hand_overlap_is_the_overlap() {
        let (model, world) = (RobotModel::rs1(), World::workcell());
        let (Ok(model), Ok(world)) = (model, world) else { panic!("the built-in robot or workcell") };
        let Some(part) = world.objects.iter().position(|o| o.name == "part1") else { panic!("no part1") };
        let home = [20.0, 15.0, 20.0, 0.0, 0.0, 0.0, 3.0];
        let Ok(mut physics) = Physics::new(&model, &world, &home, &PhysicsParams::default()) else { panic!("physics") };
        physics.hold(part);
        let close = |a: &Vector3<f64>, b: &Vector3<f64>, tolerance: f64| (a - b).norm() < tolerance;
        let mut overlapping = 0;
        let cases = [(20.0, 0.0, 0.98), (24.0, 0.0, 0.98), (24.5, 0.0, 0.98), (24.5, 0.0, 0.97), (30.0, 0.0, 1.2)];
        let turned = [(22.0, 30.0, 0.98), (23.0, -50.0, 0.97)];
        for (x_in, yaw_deg, gripper_in) in cases.into_iter().chain(turned) {
            for [kept, direct] in hand_on_part(&mut physics, x_in, yaw_deg, gripper_in) {
                match (kept, direct) {
                    (None, None) => {}
                    (Some(k), Some(d)) => {
                        overlapping += 1;
                        assert!((k.0 - d.0).abs() < 1e-6, "depth {} kept, {} found, at x {x_in}", k.0, d.0);
                        assert!(close(&k.1, &d.1, 1e-4), "normal {:?} kept, {:?} found", k.1, d.1);
                        // Where faces meet the deepest point is any point of the patch, and the
                        // two queries may pick different ones: on the same plane.
                        let apart = (k.2 - d.2).dot(&d.1).abs();
                        assert!(apart < 1e-5, "point {:?} kept, {:?} found: {apart} m apart", k.2, d.2);
                    }
                    _ => panic!("kept {kept:?}, found {direct:?} at x {x_in}, gripper {gripper_in}"),
                }
            }
        }
        // Both fingers 0.01 in into the part at 0.98 in (three arm positions, one turned),
        // 0.015 in at 0.97 (once turned the other way).
        assert_eq!(overlapping, 12, "overlapping pairs");
        // Moved with the gripper still, the overlap is the one kept: the same depth to the bit.
        let depths = |found: Vec<[Option<Overlap>; 2]>| -> Vec<u64> {
            found.iter().filter_map(|[kept, _]| kept.map(|k| k.0.to_bits())).collect()
        };
        let here = depths(hand_on_part(&mut physics, 21.0, 0.0, 0.98));
        assert_eq!(here.len(), 2);
        assert_eq!(here, depths(hand_on_part(&mut physics, 27.3, 0.0, 0.98)));
        assert_ne!(here, depths(hand_on_part(&mut physics, 27.3, 0.0, 0.975)));
    }
}
