//! `FREEMOVE`'s path (issue 21): a path in the space of the joints asked for, from where
//! they are to their goals, that keeps the arms they move (with what those hands hold) more
//! than the robot's planning margin from the world as it is now: every object not held by
//! a moving hand where it stands, and the other arms where they stand, with the parts they
//! hold. The planner is `aml_plan::motion`'s RRT-Connect with shortcuts over
//! [`Clearance`]; the joints not asked for stay where they are.
//!
//! The metric weighs each joint by how far it can move a point of the arm: a slide by its
//! travel (1 in per in, over the joint's scale), a turn by the reach below it
//! ([`Clearance::reach_below`]) times the angle. A configuration is clear when the arm is
//! more than the margin from everything, and its room is that distance less half the margin:
//! the planner checks along a segment no farther apart than the room (and never closer than
//! half the margin), so every configuration it checks keeps the margin and every one between
//! keeps half of it.

use super::Sim;
use crate::description::{M_PER_IN, PlanningParams, RobotModel, UrdfJointKind};
use crate::physics::clearance::Clearance;
use aml_core::robot::{RobotFault, StopFlag};
use aml_plan::motion::{Limits, MotionError, Space, plan};

/// What a plan found, for the trace and the tests: the path's corners, its samples and its
/// clearance checks.
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    /// The corners between start and goal (the start and goal not included).
    pub via: Vec<Vec<f64>>,
    /// Random samples drawn.
    pub samples: usize,
    /// Configurations checked.
    pub checks: usize,
}

/// How far from the world the planner measures (in): farther is as good (no step it takes
/// along a segment moves a point more than this).
const ROOM_CUTOFF_IN: f64 = 4.0;

/// The free space of some of the robot's joints, the rest standing where they are: the
/// configuration space the planner searches (their travel and weights) and its clearance
/// test, over the world as it was when it was made. `FREEMOVE` plans in one; a Python
/// user (and the benchmark's OMPL) can test configurations in one.
pub struct FreeSpace {
    model: RobotModel,
    clearance: Clearance,
    /// Every joint's position, the ones planned for replaced in each test.
    current: Vec<f64>,
    joints: Vec<usize>,
    space: Space,
    params: PlanningParams,
    seed: u64,
}

impl std::fmt::Debug for FreeSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FreeSpace").field("joints", &self.joints).field("space", &self.space).finish()
    }
}

impl FreeSpace {
    /// The joints (AML, 0-based), their travel and weights.
    pub fn space(&self) -> &Space {
        &self.space
    }

    /// The joints planned for (AML, 0-based).
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// Where the joints planned for are now.
    pub fn start(&self) -> Vec<f64> {
        self.joints.iter().map(|&j| self.current[j]).collect()
    }

    /// The margin kept (in).
    pub fn margin_in(&self) -> f64 {
        self.params.margin_in
    }

    fn full(&self, q: &[f64]) -> Vec<f64> {
        let mut all = self.current.clone();
        for (&joint, &value) in self.joints.iter().zip(q) {
            all[joint] = value;
        }
        all
    }

    fn check_len(&self, q: &[f64]) -> Result<(), RobotFault> {
        if q.len() == self.joints.len() {
            return Ok(());
        }
        Err(RobotFault::Other(format!("{} joint values for {} joints", q.len(), self.joints.len())))
    }

    /// How far the robot with these values of the joints is from the world (in; anything
    /// beyond 4 in counts as 4), 0 when it touches.
    pub fn distance_in(&self, q: &[f64]) -> Result<f64, RobotFault> {
        self.check_len(q)?;
        Ok(self.clearance.distance_in(&self.model, &self.full(q), ROOM_CUTOFF_IN))
    }

    /// Whether these values of the joints keep the robot farther than the margin from the
    /// world.
    pub fn clear(&self, q: &[f64]) -> Result<bool, RobotFault> {
        self.check_len(q)?;
        Ok(self.clearance.clear(&self.model, &self.full(q)))
    }

    /// The pair closest together within the margin at these values: the distance (in), the
    /// moving owner (a link or a part held) and the still one.
    pub fn nearest(&self, q: &[f64]) -> Result<Option<(f64, String, String)>, RobotFault> {
        self.check_len(q)?;
        let near = self.clearance.nearest(&self.model, &self.full(q));
        Ok(near.map(|(m, a, b)| (m / M_PER_IN, a, b)))
    }

    /// A path from where the joints are to `targets`, or a `NoPath` fault saying why not. It
    /// polls `stop`.
    pub fn plan(&self, targets: &[f64], stop: &StopFlag) -> Result<Planned, RobotFault> {
        self.plan_from(&self.start(), targets, stop)
    }

    /// A path from `start` to `targets` (the other joints where they stand).
    pub fn plan_from(&self, start: &[f64], targets: &[f64], stop: &StopFlag) -> Result<Planned, RobotFault> {
        self.check_len(start)?;
        self.check_len(targets)?;
        let margin = self.params.margin_in;
        for (what, q) in [("where it starts", start), ("at the goal", targets)] {
            if let Some((distance, near, object)) = self.nearest(q)? {
                let thousandths = (distance * 1000.0).round();
                let how = if distance <= 0.0 {
                    format!("{near} touches {object}")
                } else if thousandths == 0.0 {
                    format!("{near} is within 0.001 in of {object}, inside the planning margin of {margin} in")
                } else {
                    let apart = aml_core::value::format_real(thousandths / 1000.0);
                    format!("{near} is {apart} in from {object}, within the planning margin of {margin} in")
                };
                return Err(RobotFault::NoPath(format!("no free path: {what} {how}")));
            }
        }
        // A configuration more than the margin from everything is clear, and every point of
        // the arm may move by its distance less half the margin and stay clear by that half.
        let limits = Limits {
            max_samples: self.params.max_samples,
            step: STEP_OF_EXTENT * self.space.distance(&self.space.lower, &self.space.upper),
            resolution: margin / 2.0,
            shortcuts: self.params.shortcuts,
        };
        let mut clear = |q: &[f64]| {
            let distance = self.clearance.distance_in(&self.model, &self.full(q), ROOM_CUTOFF_IN);
            (distance > margin).then(|| distance - margin / 2.0)
        };
        let found = plan(&self.space, start, targets, &limits, self.seed, &mut clear, &|| stop.is_set());
        match found {
            Ok(path) => {
                let n = path.waypoints.len();
                let via = path.waypoints.into_iter().skip(1).take(n.saturating_sub(2)).collect();
                Ok(Planned { via, samples: path.samples, checks: path.checks })
            }
            Err(MotionError::Stopped) => Err(RobotFault::Stopped),
            Err(MotionError::NoPath { samples }) => Err(RobotFault::NoPath(format!(
                "no free path found in {samples} samples (the planning limit: max_samples in the robot's [planning])"
            ))),
            Err(e @ (MotionError::StartBlocked | MotionError::GoalBlocked | MotionError::Input(_))) => {
                Err(RobotFault::NoPath(format!("no free path: {e}")))
            }
        }
    }
}

/// The longest step a tree of the planner grows by, as a fraction of the space's diagonal
/// (OMPL's RRT-Connect's default range).
const STEP_OF_EXTENT: f64 = 0.2;

impl Sim {
    /// A path for `joints` (AML, 0-based) from where they are to `targets`, clear of the
    /// world by the planning margin, or a `NoPath` fault saying why not.
    pub fn plan_path(&mut self, joints: &[usize], targets: &[f64], stop: &StopFlag) -> Result<Planned, RobotFault> {
        self.free_space(joints)?.plan(targets, stop)
    }

    /// The free space of `joints` (AML, 0-based, each once) in the world as it is now.
    pub fn free_space(&self, joints: &[usize]) -> Result<FreeSpace, RobotFault> {
        let n = self.info.joints.len();
        if let Some(&bad) = joints.iter().find(|&&j| j >= n) {
            return Err(RobotFault::Other(format!("there is no joint {}: the robot has joints 1 to {n}", bad + 1)));
        }
        if joints.is_empty() || (1..joints.len()).any(|i| joints[..i].contains(&joints[i])) {
            return Err(RobotFault::Other("the joints to plan for must be one or more, each named once".into()));
        }
        let clearance = self.clearance_for(joints)?;
        let model = &self.model;
        let mut weights = Vec::with_capacity(joints.len());
        for &joint in joints {
            let aml = &model.aml_joints[joint];
            let weight = match model.joints[aml.urdf_joint].kind {
                UrdfJointKind::Prismatic => 1.0 / aml.scale,
                _ => {
                    let reach_in = clearance.reach_below(model, &self.positions, aml.urdf_joint) / M_PER_IN;
                    reach_in * std::f64::consts::PI / 180.0 / aml.scale
                }
            };
            // A joint that moves nothing that could touch still counts a little, so that the
            // path does not wander in it.
            weights.push(weight.max(1e-3));
        }
        let space = Space {
            lower: joints.iter().map(|&j| self.info.joints[j].min).collect(),
            upper: joints.iter().map(|&j| self.info.joints[j].max).collect(),
            weights,
            orthogonal: self.orthogonal_slides(joints),
        };
        Ok(FreeSpace {
            model: model.clone(),
            clearance,
            current: self.positions.clone(),
            joints: joints.to_vec(),
            space,
            params: model.planning.clone(),
            seed: self.options.seed,
        })
    }

    /// The slides among `joints` (their indices in it) ahead of every turn, when there are
    /// two or more and their axes are at right angles: together they move every point by the
    /// Euclidean norm of their changes (a gantry's X, Y and Z), not the sum.
    fn orthogonal_slides(&self, joints: &[usize]) -> Vec<Vec<usize>> {
        let model = &self.model;
        let poses = crate::kinematics::link_poses(model, &model.urdf_positions(&self.positions));
        let turned_above = |mut link: usize| {
            while let Some(parent) = model.joints.iter().find(|j| j.child == link) {
                if parent.kind != UrdfJointKind::Prismatic {
                    return true;
                }
                link = parent.parent;
            }
            false
        };
        let mut slides: Vec<(usize, nalgebra::Vector3<f64>)> = Vec::new();
        for (i, &joint) in joints.iter().enumerate() {
            let urdf = &model.joints[model.aml_joints[joint].urdf_joint];
            if urdf.kind == UrdfJointKind::Prismatic && !turned_above(urdf.parent) {
                let axis = poses[urdf.parent].rotation * urdf.origin.rotation * urdf.axis.into_inner();
                slides.push((i, axis));
            }
        }
        let square =
            slides.iter().enumerate().all(|(m, (_, a))| slides[m + 1..].iter().all(|(_, b)| a.dot(b).abs() < 1e-9));
        if slides.len() < 2 || !square {
            return Vec::new();
        }
        vec![slides.into_iter().map(|(i, _)| i).collect()]
    }

    /// The clearance of the arms `joints` move (with the parts their hands hold) from
    /// everything else as it stands now.
    fn clearance_for(&self, joints: &[usize]) -> Result<Clearance, RobotFault> {
        let model = &self.model;
        let moves = |arm: usize| {
            joints.iter().any(|&j| model.arms[arm].links[model.joints[model.aml_joints[j].urdf_joint].child])
        };
        let moving_arms: Vec<bool> = (0..model.arms.len()).map(moves).collect();
        let mut moving = vec![false; model.links.len()];
        let mut still = vec![false; model.links.len()];
        for (arm, &moved) in model.arms.iter().zip(&moving_arms) {
            for (link, &on) in arm.links.iter().enumerate() {
                if on {
                    if moved {
                        moving[link] = true;
                    } else {
                        still[link] = true;
                    }
                }
            }
        }
        let carried: Vec<&super::Held> = self.held.iter().filter(|h| moving_arms.get(h.arm) == Some(&true)).collect();
        let objects: Vec<_> = self
            .world
            .objects
            .iter()
            .enumerate()
            .filter(|(i, _)| carried.iter().all(|h| h.object != *i))
            .filter_map(|(i, object)| Some((self.object_pose_at(i)?, object)))
            .collect();
        let fault = |e: crate::physics::PhysicsError| RobotFault::Other(e.to_string());
        let mut clearance = Clearance::of_links(model, &moving, &objects, model.planning.margin_in).map_err(fault)?;
        clearance.add_links(model, &still, &self.link_poses).map_err(fault)?;
        for held in carried {
            let tool_link = model.arms[held.arm].tool_link;
            clearance.hold(tool_link, &held.in_tool, &self.world.objects[held.object]).map_err(fault)?;
        }
        Ok(clearance)
    }
}
