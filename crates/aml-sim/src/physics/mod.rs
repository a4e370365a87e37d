//! The physics of the robot and its workcell, on rapier.
//!
//! The arm is an industrial servo: every link is a kinematic body that follows the commanded
//! joint positions exactly, tick by tick ([`Physics::command`]), while world objects are fixed
//! or dynamic bodies moved by gravity and contact. Robot links never collide with each
//! other; they do touch objects, fixed ones included, and [`Physics::contacts`] reports every
//! touching pair with the solver's force and the deepest penetration, which is what sensors
//! and protective stops are built from.
//!
//! This module works in SI (m, kg, s, N) with nalgebra `f64` types at its interface; rapier
//! works in `f32` (glam), converted here and nowhere else. Stepping is deterministic: the
//! same inputs give bit-identical states (rapier's `enhanced-determinism`).

use crate::description::{RobotModel, Shape};
use crate::kinematics::link_poses;
use crate::world::World;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::dynamics::SpringCoefficients;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{
    ActiveCollisionTypes, ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode, PairContacts,
    PhysicsWorld, QueryFilter, QueryFilterFlags, Ray, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use std::collections::HashMap;

pub mod clearance;
mod faults;
mod free_ticks;
mod robot_contacts;

pub use robot_contacts::RobotContact;
use robot_contacts::{HandOverlap, PairMap};

/// Tunables of the physics, with units and defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsParams {
    /// The control tick and physics step (s). Default 0.001 (1 kHz).
    pub dt_s: f64,
    /// Gravity along -Z (m/s²). Default 9.81.
    pub gravity_m_s2: f64,
    /// Whether a tick in which only the robot would move, clear of everything else, moves
    /// the robot's bodies without a full rapier step (see [`Physics::step`]). Default true;
    /// false steps rapier every tick (the tests compare the two).
    pub free_ticks: bool,
    /// How long a free object must stay below rapier's sleep thresholds (0.5 mm/s, 0.5
    /// rad/s) before it sleeps (s). Default 0.2, not rapier's 0.5: an object at rest is
    /// simulated until then, which was a quarter of the classic tasks' time, and what it
    /// creeps in the extra 0.3 s (contact compliance settling) is under 0.1 mm and 0.1 deg.
    /// (At 0.1 s, parts came to rest a few hundredths of a millimetre from where they do
    /// now, and a one-hour pick-and-place loop then met a grasp on one finger that its
    /// program does not handle; 0.2 s is the shortest that runs it through.)
    pub sleep_after_s: f64,
    /// The natural frequency of rapier's contact constraints (Hz), between free objects and
    /// against fixed ones alike. Default 250, not rapier's 30 (60 against fixed bodies): its
    /// defaults suit game piles, and let a 1 in cube dropped 2.5 in onto the table sink 0.018
    /// in and take 0.15 s to come within 0.005 in of its rest, and a finger pushing a part
    /// across the tray sink 0.03 in into it. At 250 Hz the cube sinks 0.016 in (one tick of
    /// its fall) and is back within 0.005 in 13 ms after it lands.
    pub contact_hz: f64,
    /// The damping ratio of the contact constraints. Default 5: at 250 Hz the cube is within
    /// 0.005 in of its rest 13 ms after it lands, 17 ms at rapier's 10, 27 ms at 1.
    pub contact_damping: f64,
}

impl Default for PhysicsParams {
    fn default() -> PhysicsParams {
        PhysicsParams {
            dt_s: 0.001,
            gravity_m_s2: 9.81,
            free_ticks: true,
            sleep_after_s: 0.2,
            contact_hz: 250.0,
            contact_damping: 5.0,
        }
    }
}

/// What cannot be simulated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PhysicsError {
    /// A mesh rapier cannot build a collider from.
    #[error("{owner}: the mesh {path} cannot be simulated: {problem}")]
    BadMesh {
        /// The link or object.
        owner: String,
        /// The mesh file.
        path: String,
        /// What rapier or parry said.
        problem: String,
    },
    /// The wrong number of joint positions.
    #[error("expected {expected} joint positions, found {found}")]
    JointCount {
        /// How many AML joints the robot has.
        expected: usize,
        /// How many were given.
        found: usize,
    },
}

/// A value per collider, by its handle's index (a plain vector: these are looked up for every
/// contact pair and the poses recorded for every collider each tick, where hashing showed in
/// profiles). A handle of a removed collider, whose index was reused, finds nothing.
#[derive(Debug, Clone)]
struct ColliderMap<T>(Vec<Option<(u32, T)>>);

impl<T> Default for ColliderMap<T> {
    fn default() -> Self {
        ColliderMap(Vec::new())
    }
}

impl<T: Clone> ColliderMap<T> {
    fn insert(&mut self, handle: ColliderHandle, value: T) {
        let (index, generation) = handle.into_raw_parts();
        let index = index as usize;
        if self.0.len() <= index {
            self.0.resize(index + 1, None);
        }
        self.0[index] = Some((generation, value));
    }

    fn remove(&mut self, handle: ColliderHandle) {
        let (index, generation) = handle.into_raw_parts();
        if let Some(slot) = self.0.get_mut(index as usize)
            && slot.as_ref().is_some_and(|(g, _)| *g == generation)
        {
            *slot = None;
        }
    }

    fn get(&self, handle: ColliderHandle) -> Option<&T> {
        let (index, generation) = handle.into_raw_parts();
        match self.0.get(index as usize) {
            Some(Some((g, value))) if *g == generation => Some(value),
            _ => None,
        }
    }

    fn iter(&self) -> impl Iterator<Item = (ColliderHandle, &T)> {
        self.0.iter().enumerate().filter_map(|(index, slot)| {
            slot.as_ref().map(|(generation, value)| (ColliderHandle::from_raw_parts(index as u32, *generation), value))
        })
    }
}

impl ColliderMap<Pose> {
    /// Records every collider's pose now.
    fn record(&mut self, colliders: &rapier3d::prelude::ColliderSet) {
        for slot in &mut self.0 {
            *slot = None;
        }
        for (handle, collider) in colliders.iter() {
            self.insert(handle, *collider.position());
        }
    }
}

/// A body of the simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Body {
    /// A robot link, by index into [`RobotModel::links`].
    Link(usize),
    /// A world object, by index into [`World::objects`].
    Object(usize),
}

/// Two bodies touching.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// One body.
    pub first: Body,
    /// The other.
    pub second: Body,
    /// The contact force the solver applied on `first`, in world coordinates (N); zero
    /// between a link and a fixed object, which the solver cannot push apart.
    pub world_force_n: Vector3<f64>,
    /// The deepest penetration of the pair (m, positive when overlapping).
    pub penetration_m: f64,
}

/// The robot and its workcell in rapier.
pub struct Physics {
    world: PhysicsWorld,
    model: RobotModel,
    objects: World,
    link_bodies: Vec<RigidBodyHandle>,
    /// Every link collider and its link.
    link_colliders: Vec<(ColliderHandle, usize)>,
    object_bodies: Vec<RigidBodyHandle>,
    owners: ColliderMap<Body>,
    dt_s: f64,
    steps: u64,
    /// The parts the hands hold (one per hand at most), in the order taken, each moved as a
    /// kinematic body with its hand.
    held: Vec<HeldPart>,
    /// Robot-side overlaps found at the last tick (m), by collider pair.
    last_depths: PairMap<f64>,
    /// Every collider's pose at the last tick.
    last_positions: ColliderMap<Pose>,
    /// Whether ticks clear of everything may skip rapier's step.
    free_ticks: bool,
    /// How long a free object stays still before it sleeps (s).
    sleep_after_s: f64,
    /// Whether the last tick skipped rapier's step.
    last_tick_free: bool,
    /// How far each robot-side body (as [`Physics::robot_bodies`] lists them) may still move
    /// and stay clear of everything, after the last tick (m): none after a full step.
    clear_budgets: Vec<f64>,
    /// [`Physics::robot_reaches`], as of the last grasp or release.
    robot_reach: Vec<f64>,
    /// A body was built or rebuilt since the last full step: the next tick must be one.
    rebuilt: bool,
    /// Where the links were last commanded to (m), exactly.
    commanded_links: Vec<Isometry3<f64>>,
    /// The overlap of a link collider with a collider of a held object, in the link
    /// collider's frame, by pair, with the relative pose it was found at (its bits).
    /// By link collider and held collider: a map, as a held part of many shapes makes many
    /// pairs (a list searched in order was a third of the insertion's time with the bolt's
    /// fourteen).
    hand_overlaps: HashMap<(ColliderHandle, ColliderHandle), HandOverlap>,
    /// How deep each held part rested in fixed geometry when its hand took hold of it (m), by
    /// pair: the solver's resting penetration, which held the part's weight, not a push the
    /// hand feels. A pair presses only beyond it; the rest shrinks as the part lifts off and
    /// is forgotten once the pair parts.
    resting_depths: PairMap<f64>,
    /// Parts slipping out of a hand (a fault), passing through the robot until clear.
    slipping: Vec<usize>,
}

/// A part a hand holds.
#[derive(Clone, Debug)]
pub(super) struct HeldPart {
    /// The object.
    pub(super) index: usize,
    /// Its colliders, in handle order.
    pub(super) colliders: Vec<ColliderHandle>,
    /// Where it was last commanded to (m), exactly.
    pub(super) commanded: Option<Isometry3<f64>>,
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Physics").field("robot", &self.model.name).field("steps", &self.steps).finish_non_exhaustive()
    }
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const WORLD_GROUP: Group = Group::GROUP_2;

/// A query of the world's objects but those the hands hold (the world's only kinematic
/// bodies: the links are not in the world's group); with nothing held, of them all (without
/// the flag to test, no candidate's body is looked up).
fn held_excluded(anything_held: bool) -> QueryFilter<'static> {
    let flags = if anything_held { QueryFilterFlags::EXCLUDE_KINEMATIC } else { QueryFilterFlags::empty() };
    QueryFilter { flags, ..QueryFilter::default() }.groups(InteractionGroups::new(
        Group::ALL,
        WORLD_GROUP,
        InteractionTestMode::And,
    ))
}

pub(crate) fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    let rotation = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
    Pose::from_parts(Vector::new(t.x as f32, t.y as f32, t.z as f32), rotation)
}

fn from_pose(pose: &Pose) -> Isometry3<f64> {
    let t = pose.translation;
    let q = pose.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w as f64, q.x as f64, q.y as f64, q.z as f64)),
    )
}

/// The rapier shape and the extra rotation that puts its axis along local Z (rapier's
/// cylinders stand along Y), with its volume (m³) for sharing out an object's mass. A mesh is
/// its triangles when `concave` (fixed objects), else its convex hull.
pub(crate) fn rapier_shape(
    owner: &str,
    shape: &Shape,
    concave: bool,
) -> Result<(SharedShape, Isometry3<f64>, f64), PhysicsError> {
    let along_z = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    );
    Ok(match shape {
        Shape::Box { size } => (
            SharedShape::cuboid(size.x as f32 / 2.0, size.y as f32 / 2.0, size.z as f32 / 2.0),
            Isometry3::identity(),
            size.x * size.y * size.z,
        ),
        Shape::Cylinder { radius, length } => (
            SharedShape::cylinder(*length as f32 / 2.0, *radius as f32),
            along_z,
            std::f64::consts::PI * radius * radius * length,
        ),
        Shape::Capsule { radius, length } => (
            SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32),
            Isometry3::identity(),
            std::f64::consts::PI * radius * radius * (length + 4.0 / 3.0 * radius),
        ),
        Shape::Sphere { radius } => (
            SharedShape::ball(*radius as f32),
            Isometry3::identity(),
            4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
        ),
        Shape::Mesh { path, mesh } => {
            let bad = |problem: String| PhysicsError::BadMesh {
                owner: owner.to_string(),
                path: path.display().to_string(),
                problem,
            };
            let points: Vec<Vector> =
                mesh.vertices.iter().map(|p| Vector::new(p.x as f32, p.y as f32, p.z as f32)).collect();
            let hull = SharedShape::convex_hull(&points)
                .ok_or_else(|| bad("it has no convex hull (too few points off one plane)".to_string()))?;
            let volume = f64::from(hull.mass_properties(1.0).mass());
            let shape = if concave {
                SharedShape::trimesh(points, mesh.triangles.clone()).map_err(|e| bad(e.to_string()))?
            } else {
                hull
            };
            (shape, Isometry3::identity(), volume)
        }
    })
}

/// The colliders of a world object.
fn object_colliders(object: &crate::world::WorldObject) -> Result<Vec<ColliderBuilder>, PhysicsError> {
    let world_groups = InteractionGroups::new(WORLD_GROUP, Group::ALL, InteractionTestMode::And);
    let owner = format!("object '{}'", object.name);
    let shapes: Vec<_> = object
        .shapes
        .iter()
        .map(|(pose, shape)| rapier_shape(&owner, shape, object.fixed).map(|s| (pose, s)))
        .collect::<Result<_, _>>()?;
    let total_volume: f64 = shapes.iter().map(|(_, (_, _, volume))| volume).sum();
    Ok(shapes
        .into_iter()
        .map(|(local_pose, (shape, axis_fix, volume))| {
            let collider = ColliderBuilder::new(shape)
                .position(to_pose(&(local_pose * axis_fix)))
                .collision_groups(world_groups)
                .active_collision_types(ActiveCollisionTypes::all())
                .friction(object.friction as f32);
            if !object.fixed && total_volume > 0.0 {
                collider.mass((object.mass_kg * volume / total_volume) as f32)
            } else {
                collider
            }
        })
        .collect())
}

/// Inserts an object's body and colliders, recording who owns the colliders.
fn insert_object(
    world: &mut PhysicsWorld,
    owners: &mut ColliderMap<Body>,
    index: usize,
    body: RigidBodyBuilder,
    colliders: Vec<ColliderBuilder>,
    sleep_after_s: f64,
) -> RigidBodyHandle {
    let handle = world.insert_body(body);
    if let Some(body) = world.bodies.get_mut(handle) {
        body.activation_mut().time_until_sleep = sleep_after_s as f32;
    }
    for collider in colliders {
        owners.insert(world.insert_collider(collider, Some(handle)), Body::Object(index));
    }
    handle
}

impl Physics {
    /// Re-creates an object's body as `body` (at the object's current pose). Changing a body's
    /// type in place confuses rapier's island bookkeeping; a fresh body does not.
    fn rebuild_object(&mut self, index: usize, body: RigidBodyBuilder) {
        let (Some(&old), Some(object)) = (self.object_bodies.get(index), self.objects.objects.get(index)) else {
            return;
        };
        let Some(pose) = self.world.bodies.get(old).map(|b| *b.position()) else { return };
        // The colliders were built once already, so they cannot fail now.
        let Ok(colliders) = object_colliders(object) else { return };
        if let Some(removed) = self.world.remove_body_with_colliders(old, true) {
            for collider in removed.colliders() {
                self.owners.remove(*collider);
            }
        }
        self.object_bodies[index] =
            insert_object(&mut self.world, &mut self.owners, index, body.pose(pose), colliders, self.sleep_after_s);
        self.rebuilt = true;
    }
}

impl Physics {
    /// Builds the simulation with the arm at `aml_positions` (in, deg) and the objects where
    /// the world file puts them.
    pub fn new(
        model: &RobotModel,
        world: &World,
        aml_positions: &[f64],
        params: &PhysicsParams,
    ) -> Result<Physics, PhysicsError> {
        if aml_positions.len() != model.aml_joints.len() {
            return Err(PhysicsError::JointCount { expected: model.aml_joints.len(), found: aml_positions.len() });
        }
        let mut physics_world = PhysicsWorld::new();
        physics_world.gravity = Vector::new(0.0, 0.0, -(params.gravity_m_s2 as f32));
        physics_world.integration_parameters.dt = params.dt_s as f32;
        // Workcell objects are centimetres across: scale the solver's slop, prediction distance
        // and contact recycling to that (the defaults suit metre-sized game objects).
        physics_world.integration_parameters.length_unit = 0.01;
        // Sensors read contacts every tick: recycled (stale) contact points would lag them.
        physics_world.integration_parameters.contact_recycling = false;
        // Stiff contacts: parts at rest sit on what holds them, not in it (see `contact_hz`).
        let softness = SpringCoefficients::new(params.contact_hz as f32, params.contact_damping as f32);
        physics_world.integration_parameters.contact_softness = softness;
        physics_world.integration_parameters.static_contact_softness = softness;
        let mut owners = ColliderMap::default();
        let poses = link_poses(model, &model.urdf_positions(aml_positions));
        let robot_groups = InteractionGroups::new(ROBOT_GROUP, WORLD_GROUP, InteractionTestMode::And);
        let mut link_bodies = Vec::with_capacity(model.links.len());
        let mut link_colliders = Vec::new();
        for (idx, link) in model.links.iter().enumerate() {
            let body = physics_world.insert_body(
                // A servoed link never sleeps: it must take part in every step it moves in.
                RigidBodyBuilder::kinematic_position_based().can_sleep(false).pose(to_pose(&poses[idx])),
            );
            for (local_pose, shape) in &link.collisions {
                let (shape, axis_fix, _) = rapier_shape(&format!("link '{}'", link.name), shape, false)?;
                let collider = ColliderBuilder::new(shape)
                    .position(to_pose(&(local_pose * axis_fix)))
                    .collision_groups(robot_groups)
                    .active_collision_types(ActiveCollisionTypes::all())
                    .friction(0.8);
                let handle = physics_world.insert_collider(collider, Some(body));
                owners.insert(handle, Body::Link(idx));
                link_colliders.push((handle, idx));
            }
            link_bodies.push(body);
        }
        let mut object_bodies = Vec::with_capacity(world.objects.len());
        for (idx, object) in world.objects.iter().enumerate() {
            let builder = if object.fixed { RigidBodyBuilder::fixed() } else { RigidBodyBuilder::dynamic() };
            let colliders = object_colliders(object)?;
            object_bodies.push(insert_object(
                &mut physics_world,
                &mut owners,
                idx,
                builder.pose(to_pose(&object.world_pose)),
                colliders,
                params.sleep_after_s,
            ));
        }
        let mut physics = Physics {
            world: physics_world,
            model: model.clone(),
            objects: world.clone(),
            link_bodies,
            link_colliders,
            object_bodies,
            owners,
            dt_s: params.dt_s,
            steps: 0,
            held: Vec::new(),
            last_depths: PairMap::default(),
            last_positions: ColliderMap::default(),
            free_ticks: params.free_ticks,
            sleep_after_s: params.sleep_after_s,
            last_tick_free: false,
            clear_budgets: Vec::new(),
            robot_reach: Vec::new(),
            rebuilt: true,
            commanded_links: Vec::new(),
            hand_overlaps: HashMap::new(),
            resting_depths: PairMap::default(),
            slipping: Vec::new(),
        };
        physics.robot_reach = physics.robot_reaches();
        Ok(physics)
    }

    /// Sets where the arm's links will be at the end of the next step (in, deg), and
    /// returns those link poses (m).
    pub fn command(&mut self, aml_positions: &[f64]) -> Vec<Isometry3<f64>> {
        let poses = link_poses(&self.model, &self.model.urdf_positions(aml_positions));
        for (handle, pose) in self.link_bodies.iter().zip(&poses) {
            if let Some(body) = self.world.bodies.get_mut(*handle) {
                body.set_next_kinematic_position(to_pose(pose));
            }
        }
        self.commanded_links.clone_from(&poses);
        poses
    }

    /// Advances the simulation by one tick.
    ///
    /// When nothing but the robot would move (every free object asleep, no body rebuilt since
    /// the last step) and no robot-side collider comes within [`FREE_MARGIN_M`] of anything
    /// else at its commanded pose, a rapier step would only carry the robot's kinematic
    /// bodies to those poses and find no contact between the robot and the world: the tick
    /// puts the bodies there itself, at a fraction of the cost (the arm in free space, which is
    /// most of a pick-and-place program). The broad phase catches up with the moved colliders
    /// at the next full step.
    pub fn step(&mut self) {
        self.end_slip_if_clear();
        let robot = self.robot_bodies();
        let budgets = if self.free_ticks { self.clear_of_everything(&robot) } else { None };
        self.last_tick_free = budgets.is_some();
        self.clear_budgets = budgets.unwrap_or_default();
        if self.last_tick_free {
            for handle in robot {
                if let Some(body) = self.world.bodies.get_mut(handle) {
                    let next = *body.next_position();
                    body.set_position(next, false);
                }
            }
            self.world.bodies.propagate_modified_body_positions_to_colliders(&mut self.world.colliders);
        } else {
            self.world.step();
            self.rebuilt = false;
        }
        self.steps += 1;
    }

    /// Whether a hand holds object `index`.
    pub fn is_held(&self, index: usize) -> bool {
        self.held.iter().any(|h| h.index == index)
    }

    /// Takes hold of an object: from now on it moves rigidly where [`Physics::move_held`]
    /// puts it, and what it touches is felt by the robot.
    pub fn hold(&mut self, index: usize) {
        if !self.is_held(index) && self.is_free(index) {
            self.rebuild_object(index, RigidBodyBuilder::kinematic_position_based());
            let mut colliders: Vec<ColliderHandle> =
                self.owners.iter().filter(|(_, b)| **b == Body::Object(index)).map(|(h, _)| h).collect();
            colliders.sort_by_key(|h| h.into_raw_parts());
            self.forget_pairs_of(&colliders);
            let resting = self.held_resting_depths(&colliders);
            self.resting_depths.extend(resting);
            self.held.push(HeldPart { index, colliders, commanded: None });
            self.robot_reach = self.robot_reaches();
        }
    }

    /// Sets where held object `index` will be at the end of the next step (m).
    pub fn move_held(&mut self, index: usize, pose: &Isometry3<f64>) {
        let Some(held) = self.held.iter_mut().find(|h| h.index == index) else { return };
        if let Some(body) = self.object_bodies.get(index).and_then(|h| self.world.bodies.get_mut(*h)) {
            body.set_next_kinematic_position(to_pose(pose));
            held.commanded = Some(*pose);
        }
    }

    /// Lets go of held object `index`: it becomes a free body again, moving at `velocity_m_s`.
    pub fn release(&mut self, index: usize, velocity_m_s: &Vector3<f64>) {
        let Some(at) = self.held.iter().position(|h| h.index == index) else { return };
        let held = self.held.remove(at);
        self.forget_pairs_of(&held.colliders);
        let velocity = Vector::new(velocity_m_s.x as f32, velocity_m_s.y as f32, velocity_m_s.z as f32);
        self.rebuild_object(index, RigidBodyBuilder::dynamic().linvel(velocity));
        self.robot_reach = self.robot_reaches();
    }

    /// Forgets what is kept about pairs of these colliders (a part taken or let go).
    fn forget_pairs_of(&mut self, colliders: &[ColliderHandle]) {
        self.hand_overlaps.retain(|(_, held), _| !colliders.contains(held));
        self.resting_depths.retain(|(held, _)| !colliders.contains(held));
    }

    /// The mass of an object (kg; 0 for fixed ones).
    pub fn object_mass(&self, index: usize) -> f64 {
        self.objects.objects.get(index).map_or(0.0, |o| if o.fixed { 0.0 } else { o.mass_kg })
    }

    /// The friction coefficient of an object.
    pub fn object_friction(&self, index: usize) -> f64 {
        self.objects.objects.get(index).map_or(0.0, |o| o.friction)
    }

    /// Whether a free object is asleep: at rest, and left out of the physics until something
    /// touches it (see [`PhysicsParams::sleep_after_s`]).
    pub fn object_asleep(&self, index: usize) -> bool {
        let body = self.object_bodies.get(index).and_then(|h| self.world.bodies.get(*h));
        body.is_some_and(|b| b.is_dynamic() && b.is_sleeping())
    }

    /// Whether an object is free (moved by gravity and contact) rather than fixed.
    pub fn is_free(&self, index: usize) -> bool {
        self.objects.objects.get(index).is_some_and(|o| !o.fixed)
    }

    /// The first world object a segment from `from` to `to` (m) passes through, the held
    /// object included and the robot's links not: the light beam between the fingertips.
    pub fn segment_hits(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> Option<Body> {
        let delta = to - from;
        let length = delta.norm();
        if length <= 0.0 {
            return None;
        }
        let dir = delta / length;
        let ray = Ray::new(
            Vector::new(from.x as f32, from.y as f32, from.z as f32),
            Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
        );
        // The held objects move with the hands, and the broad phase's boxes follow them only
        // at a full step (see `step`): their own shapes are tested directly. (They are the
        // world's only kinematic bodies.)
        let filter = held_excluded(!self.held.is_empty());
        let mut nearest = self.world.cast_ray(&ray, length as f32, true, filter).map(|(handle, toi)| (toi, handle));
        for handle in self.held_colliders() {
            let Some(collider) = self.world.colliders.get(handle) else { continue };
            let hit = collider.shape().cast_ray(collider.position(), &ray, length as f32, true);
            if let Some(toi) = hit.filter(|&toi| nearest.is_none_or(|(best, _)| toi < best)) {
                nearest = Some((toi, handle));
            }
        }
        self.owners.get(nearest?.1).copied()
    }

    /// Simulated seconds since the start.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }

    /// The world pose of an object (m).
    pub fn object_pose(&self, index: usize) -> Option<Isometry3<f64>> {
        let handle = self.object_bodies.get(index)?;
        self.world.bodies.get(*handle).map(|body| from_pose(body.position()))
    }

    /// The world pose of a link (m), as the simulation has it.
    pub fn link_pose(&self, index: usize) -> Option<Isometry3<f64>> {
        let handle = self.link_bodies.get(index)?;
        self.world.bodies.get(*handle).map(|body| from_pose(body.position()))
    }

    /// The name of a body, for messages.
    pub fn body_name(&self, body: Body) -> &str {
        match body {
            Body::Link(idx) => self.model.links.get(idx).map_or("?", |l| l.name.as_str()),
            Body::Object(idx) => self.objects.objects.get(idx).map_or("?", |o| o.name.as_str()),
        }
    }

    /// Every pair of bodies in contact after the last step, as rapier has them. After a free
    /// tick (see [`Physics::step`]) the robot's pairs are left out: they are the last full
    /// step's, the robot is clear of the world, and [`Physics::robot_contacts`] measures the
    /// hand on its part directly.
    pub fn contacts(&self) -> Vec<Contact> {
        let mut by_pair: HashMap<(Body, Body), Contact> = HashMap::new();
        for pair in self.world.contact_pairs() {
            let (Some(&first), Some(&second)) = (self.owners.get(pair.collider1), self.owners.get(pair.collider2))
            else {
                continue;
            };
            if self.last_tick_free && (self.robot_side(first) || self.robot_side(second)) {
                continue;
            }
            let PairContacts::Rigid(rigid) = &pair.contacts else { continue };
            let mut penetration: f64 = f64::NEG_INFINITY;
            let mut any_point = false;
            for manifold in &rigid.manifolds {
                for point in &manifold.points {
                    any_point = true;
                    penetration = penetration.max(-(point.dist as f64));
                }
            }
            if !any_point {
                continue;
            }
            let impulse = pair.total_impulse();
            // The impulse acts on the second collider; the first feels the opposite.
            let force = -Vector3::new(impulse.x as f64, impulse.y as f64, impulse.z as f64) / self.dt_s;
            let entry = by_pair.entry((first, second)).or_insert(Contact {
                first,
                second,
                world_force_n: Vector3::zeros(),
                penetration_m: 0.0,
            });
            entry.world_force_n += force;
            entry.penetration_m = entry.penetration_m.max(penetration);
        }
        let mut contacts: Vec<Contact> = by_pair.into_values().collect();
        // A stable order, so everything built on contacts stays deterministic.
        let key = |b: &Body| match b {
            Body::Link(i) => (0, *i),
            Body::Object(i) => (1, *i),
        };
        contacts.sort_by_key(|c| (key(&c.first), key(&c.second)));
        contacts
    }
}
