//! The companion file: how AML sees a URDF (joint numbering and names, accelerations,
//! groups, the tool link, the gripper, the sensors, home), read from TOML and checked against
//! the URDF, every problem a [`DescriptionError`] naming the element.

use super::{
    AmlJoint, ArmModel, Axis, ComplianceParams, DEFAULT_BEAM_HEIGHT_IN, DEFAULT_CONTACT_STIFFNESS_OZF_PER_IN,
    DEFAULT_GRASP_PINCH_OZF, DEFAULT_SAFETY_FORCE_OZF, DescriptionError, Finger, GripperSpec, PlanningParams,
    RobotModel, SensorKind, SensorSpec, UrdfJointKind, aml_name_from, finite, is_aml_name,
};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};

/// Reads a companion file's TOML.
pub(super) fn parse(text: &str) -> Result<Companion, DescriptionError> {
    toml::from_str(text).map_err(|e| DescriptionError::Companion(e.to_string()))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Companion {
    pub(super) urdf: Option<String>,
    tool_link: Option<String>,
    #[serde(default)]
    arms: Vec<CompanionArm>,
    safety_force_ozf: Option<f64>,
    #[serde(default)]
    groups: BTreeMap<String, Vec<usize>>,
    #[serde(default)]
    joints: Vec<CompanionJoint>,
    gripper: Option<CompanionGripper>,
    #[serde(default)]
    sensors: Vec<CompanionSensor>,
    home: Option<Vec<f64>>,
    contact_stiffness_ozf_per_in: Option<f64>,
    compliance: Option<CompanionCompliance>,
    planning: Option<CompanionPlanning>,
}

/// `[planning]`: see [`super::PlanningParams`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionPlanning {
    margin_in: Option<f64>,
    max_samples: Option<u32>,
    shortcuts: Option<u32>,
}

impl CompanionPlanning {
    fn checked(&self) -> Result<PlanningParams, DescriptionError> {
        let d = PlanningParams::default();
        let margin_in = positive("planning margin_in", self.margin_in.unwrap_or(d.margin_in))?;
        let max_samples = self.max_samples.map_or(d.max_samples, |n| n as usize);
        if max_samples == 0 {
            return Err(DescriptionError::BadValue {
                element: "planning max_samples".into(),
                problem: "must be at least 1, found 0".into(),
            });
        }
        Ok(PlanningParams { margin_in, max_samples, shortcuts: self.shortcuts.map_or(d.shortcuts, |n| n as usize) })
    }
}

/// `[compliance]`: see [`super::ComplianceParams`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionCompliance {
    stiffness_ozf_per_in: Option<f64>,
    damping_ozf_s_per_in: Option<f64>,
    speed_in_s: Option<f64>,
    rotational_stiffness_ozf_in_per_deg: Option<f64>,
    rotational_damping_ozf_in_s_per_deg: Option<f64>,
    rotational_speed_deg_s: Option<f64>,
    settle_ozf: Option<f64>,
    settle_ozf_in: Option<f64>,
    settle_s: Option<f64>,
    time_limit_s: Option<f64>,
}

impl CompanionCompliance {
    fn checked(&self) -> Result<ComplianceParams, DescriptionError> {
        let d = ComplianceParams::default();
        let key = |name: &str| format!("compliance {name}");
        Ok(ComplianceParams {
            stiffness_ozf_per_in: at_least_zero(
                key("stiffness_ozf_per_in"),
                self.stiffness_ozf_per_in.unwrap_or(d.stiffness_ozf_per_in),
            )?,
            damping_ozf_s_per_in: positive(
                key("damping_ozf_s_per_in"),
                self.damping_ozf_s_per_in.unwrap_or(d.damping_ozf_s_per_in),
            )?,
            speed_in_s: positive(key("speed_in_s"), self.speed_in_s.unwrap_or(d.speed_in_s))?,
            rotational_stiffness_ozf_in_per_deg: at_least_zero(
                key("rotational_stiffness_ozf_in_per_deg"),
                self.rotational_stiffness_ozf_in_per_deg.unwrap_or(d.rotational_stiffness_ozf_in_per_deg),
            )?,
            rotational_damping_ozf_in_s_per_deg: positive(
                key("rotational_damping_ozf_in_s_per_deg"),
                self.rotational_damping_ozf_in_s_per_deg.unwrap_or(d.rotational_damping_ozf_in_s_per_deg),
            )?,
            rotational_speed_deg_s: positive(
                key("rotational_speed_deg_s"),
                self.rotational_speed_deg_s.unwrap_or(d.rotational_speed_deg_s),
            )?,
            settle_ozf: positive(key("settle_ozf"), self.settle_ozf.unwrap_or(d.settle_ozf))?,
            settle_ozf_in: positive(key("settle_ozf_in"), self.settle_ozf_in.unwrap_or(d.settle_ozf_in))?,
            settle_s: at_least_zero(key("settle_s"), self.settle_s.unwrap_or(d.settle_s))?,
            time_limit_s: positive(key("time_limit_s"), self.time_limit_s.unwrap_or(d.time_limit_s))?,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionJoint {
    name: String,
    urdf: String,
    #[serde(default = "one")]
    scale: f64,
    max_accel: Option<f64>,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionGripper {
    left_finger: String,
    right_finger: String,
    safety_force_ozf: Option<f64>,
    grasp_pinch_ozf: Option<f64>,
    beam_height_in: Option<f64>,
}

/// `[[arms]]`: one arm of a robot with several (instead of the top-level `tool_link` and
/// `[gripper]`, which describe the one arm of a robot that has one).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionArm {
    tool_link: Option<String>,
    gripper: Option<CompanionGripper>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionSensor {
    name: String,
    kind: SensorKind,
    arm: Option<usize>,
    finger: Option<String>,
    axis: Option<String>,
    noise_ozf: Option<f64>,
    bias_ozf: Option<f64>,
    noise_ozf_in: Option<f64>,
    bias_ozf_in: Option<f64>,
}

impl CompanionSensor {
    /// The sensor's finger, axis, noise and bias, each checked against its kind.
    fn checked(&self) -> Result<(Option<Finger>, Option<Axis>, f64, f64), DescriptionError> {
        let element = format!("sensor {}", self.name);
        let bad = |problem: String| DescriptionError::BadValue { element: element.clone(), problem };
        let kind = self.kind.word();
        if self.kind == SensorKind::Joint {
            return Err(bad("joint sensors (J1, J2, ...) come with the joints; the file cannot add one".to_string()));
        }
        let finger = match (self.kind.on_a_finger(), self.finger.as_deref()) {
            (true, Some(word)) => Some(match word.to_ascii_lowercase().as_str() {
                "left" => Finger::Left,
                "right" => Finger::Right,
                _ => return Err(bad(format!("finger '{word}' is not left or right"))),
            }),
            (true, None) => return Err(bad(format!("a {kind} sensor needs finger = \"left\" or \"right\""))),
            (false, Some(_)) => {
                return Err(bad(format!("a {kind} sensor has no finger (only pinch, tip and side do)")));
            }
            (false, None) => None,
        };
        let axis = match (self.kind.on_the_wrist(), self.axis.as_deref()) {
            (true, Some(word)) => Some(match word.to_ascii_lowercase().as_str() {
                "x" => Axis::X,
                "y" => Axis::Y,
                "z" => Axis::Z,
                _ => return Err(bad(format!("axis '{word}' is not x, y or z"))),
            }),
            (true, None) => return Err(bad(format!("a {kind} sensor needs axis = \"x\", \"y\" or \"z\""))),
            (false, Some(_)) => {
                return Err(bad(format!("a {kind} sensor has no axis (only wrist_force and wrist_torque do)")));
            }
            (false, None) => None,
        };
        // Noise and bias carry the reading's unit in their names: ozf for forces, ozf·in for
        // torques; the beam reads 0 or 1 and takes neither.
        let (unit, noise, bias, wrong) = match self.kind {
            SensorKind::WristTorque => ("ozf_in", self.noise_ozf_in, self.bias_ozf_in, [self.noise_ozf, self.bias_ozf]),
            SensorKind::Beam | SensorKind::Joint => {
                ("", None, None, [self.noise_ozf.or(self.noise_ozf_in), self.bias_ozf.or(self.bias_ozf_in)])
            }
            _ => ("ozf", self.noise_ozf, self.bias_ozf, [self.noise_ozf_in, self.bias_ozf_in]),
        };
        if wrong.iter().any(Option::is_some) {
            return Err(bad(if unit.is_empty() {
                format!("a {kind} sensor reads 0 or 1 and takes no noise or bias")
            } else {
                format!(
                    "a {kind} sensor's noise and bias are in {}: noise_{unit} and bias_{unit}",
                    unit.replace('_', "·")
                )
            }));
        }
        let noise = at_least_zero(format!("{element} noise_{unit}"), noise.unwrap_or(0.0))?;
        let bias = finite(format!("{element} bias_{unit}"), bias.unwrap_or(0.0))?;
        Ok((finger, axis, noise, bias))
    }
}

impl RobotModel {
    pub(super) fn apply_companion(
        &mut self,
        companion: Option<Companion>,
        link_index: &HashMap<String, usize>,
    ) -> Result<(), DescriptionError> {
        let joint_index: HashMap<String, usize> =
            self.joints.iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();
        let companion = companion.unwrap_or(Companion {
            urdf: None,
            tool_link: None,
            arms: Vec::new(),
            safety_force_ozf: None,
            groups: BTreeMap::new(),
            joints: Vec::new(),
            gripper: None,
            sensors: Vec::new(),
            home: None,
            contact_stiffness_ozf_per_in: None,
            compliance: None,
            planning: None,
        });
        let find_link = |name: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| DescriptionError::UnknownName { what: "link", name: name.to_string() })
        };
        let mut aml_joints = Vec::new();
        if companion.joints.is_empty() {
            for (idx, joint) in self.joints.iter().enumerate() {
                if joint.kind != UrdfJointKind::Fixed && joint.mimic.is_none() {
                    aml_joints.push(AmlJoint {
                        name: aml_name_from(&joint.name),
                        urdf_joint: idx,
                        scale: 1.0,
                        max_accel: 0.0,
                    });
                }
            }
        } else {
            for joint in &companion.joints {
                let urdf_joint = joint_index
                    .get(&joint.urdf)
                    .copied()
                    .ok_or_else(|| DescriptionError::UnknownName { what: "joint", name: joint.urdf.clone() })?;
                if self.joints[urdf_joint].kind == UrdfJointKind::Fixed {
                    return Err(DescriptionError::BadName(format!(
                        "AML joint {} drives '{}', which is a fixed joint",
                        joint.name, joint.urdf
                    )));
                }
                let element = format!("AML joint {}", joint.name);
                let scale = finite(format!("{element} scale"), joint.scale)?;
                if scale == 0.0 {
                    return Err(DescriptionError::BadValue { element, problem: "the scale cannot be 0".to_string() });
                }
                aml_joints.push(AmlJoint {
                    name: joint.name.to_ascii_uppercase(),
                    urdf_joint,
                    scale,
                    max_accel: match joint.max_accel {
                        None => 0.0,
                        Some(a) => positive(format!("{element} max_accel"), a)?,
                    },
                });
            }
        }
        if aml_joints.is_empty() {
            return Err(DescriptionError::NoJoints);
        }
        for (idx, joint) in aml_joints.iter().enumerate() {
            if let Some(other) = aml_joints[..idx].iter().find(|j| j.urdf_joint == joint.urdf_joint) {
                return Err(DescriptionError::BadName(format!(
                    "AML joints {} and {} both drive '{}'; each URDF joint is one AML joint",
                    other.name, joint.name, self.joints[joint.urdf_joint].name
                )));
            }
        }
        self.aml_joints = aml_joints;
        // Defaults: an acceleration limit of twice the top speed per second, so a full-speed
        // move ramps in half a second.
        for idx in 0..self.aml_joints.len() {
            if self.aml_joints[idx].max_accel <= 0.0 {
                let speed = self.joint_info(idx).max_speed;
                self.aml_joints[idx].max_accel = 2.0 * speed;
            }
        }
        self.groups = companion.groups.into_iter().map(|(name, joints)| (name.to_ascii_uppercase(), joints)).collect();
        for (name, joints) in &self.groups {
            if let Some(bad) = joints.iter().find(|&&j| j == 0 || j > self.aml_joints.len()) {
                return Err(DescriptionError::BadName(format!(
                    "group {name} names joint {bad}, but the robot has joints 1 to {}",
                    self.aml_joints.len()
                )));
            }
        }
        if !companion.arms.is_empty() && (companion.tool_link.is_some() || companion.gripper.is_some()) {
            return Err(DescriptionError::BadValue {
                element: "arms".to_string(),
                problem: "a robot with [[arms]] gives each arm's tool_link and gripper there, not at the top"
                    .to_string(),
            });
        }
        let arms: Vec<(Option<&String>, Option<&CompanionGripper>)> = if companion.arms.is_empty() {
            vec![(companion.tool_link.as_ref(), companion.gripper.as_ref())]
        } else {
            companion.arms.iter().map(|a| (a.tool_link.as_ref(), a.gripper.as_ref())).collect()
        };
        let mut safety_force = companion.safety_force_ozf.map(|f| ("safety_force_ozf", f));
        self.arms = Vec::with_capacity(arms.len());
        for (index, (tool_link, gripper)) in arms.into_iter().enumerate() {
            let tool_link = match tool_link {
                Some(name) => find_link(name)?,
                None if index == 0 => self.last_link(),
                None => {
                    return Err(DescriptionError::BadValue {
                        element: format!("arm {}", index + 1),
                        problem: "it needs its tool_link".to_string(),
                    });
                }
            };
            if let Some(force) = gripper.and_then(|g| g.safety_force_ozf) {
                if safety_force.is_some() {
                    return Err(DescriptionError::BadValue {
                        element: "safety_force_ozf".to_string(),
                        problem: "it is given twice; the robot has one safety force".to_string(),
                    });
                }
                safety_force = Some(("gripper safety_force_ozf", force));
            }
            let gripper = gripper.map(|g| self.gripper_spec(g, &find_link)).transpose()?;
            self.arms.push(self.arm_model(tool_link, gripper));
        }
        self.check_arms()?;
        let (key, force) = safety_force.unwrap_or(("safety_force_ozf", DEFAULT_SAFETY_FORCE_OZF));
        self.safety_force_ozf = positive(key, force)?;
        for sensor in &companion.sensors {
            let arm = sensor.arm.unwrap_or(1);
            let element = format!("sensor {}", sensor.name);
            if arm == 0 || arm > self.arms.len() {
                let has =
                    if self.arms.len() == 1 { "one arm".to_string() } else { format!("arms 1 to {}", self.arms.len()) };
                return Err(DescriptionError::BadValue {
                    element,
                    problem: format!("arm {arm}, but the robot has {has}"),
                });
            }
            if sensor.kind.on_a_finger() && self.arms[arm - 1].gripper.is_none() {
                let whose =
                    if self.arms.len() == 1 { "[gripper]".to_string() } else { format!("gripper on arm {arm}") };
                return Err(DescriptionError::BadValue {
                    element,
                    problem: format!("a {} sensor needs a {whose} with its fingers", sensor.kind.word()),
                });
            }
        }
        let mut sensors = Vec::new();
        for sensor in &companion.sensors {
            let (finger, axis, noise, bias) = sensor.checked()?;
            sensors.push(SensorSpec {
                name: sensor.name.to_ascii_uppercase(),
                kind: sensor.kind.clone(),
                finger,
                axis,
                joint: None,
                arm: sensor.arm.unwrap_or(1) - 1,
                noise_in_reading_unit: noise,
                bias_in_reading_unit: bias,
            });
        }
        for idx in 0..self.aml_joints.len() {
            sensors.push(SensorSpec {
                name: format!("J{}", idx + 1),
                kind: SensorKind::Joint,
                finger: None,
                axis: None,
                joint: Some(idx),
                arm: self
                    .arms
                    .iter()
                    .position(|a| a.links[self.joints[self.aml_joints[idx].urdf_joint].child])
                    .unwrap_or(0),
                noise_in_reading_unit: 0.0,
                bias_in_reading_unit: 0.0,
            });
        }
        self.sensors = sensors;
        self.home = match &companion.home {
            None => (0..self.aml_joints.len())
                .map(|i| {
                    let info = self.joint_info(i);
                    0.0_f64.clamp(info.min, info.max)
                })
                .collect(),
            Some(home) => {
                if home.len() != self.aml_joints.len() {
                    return Err(DescriptionError::BadValue {
                        element: "home".to_string(),
                        problem: format!("gives {} positions for {} joints", home.len(), self.aml_joints.len()),
                    });
                }
                for (idx, &value) in home.iter().enumerate() {
                    let info = self.joint_info(idx);
                    if !(value.is_finite() && value >= info.min && value <= info.max) {
                        return Err(DescriptionError::BadValue {
                            element: "home".to_string(),
                            problem: format!(
                                "{} at {value} is outside its travel {} to {}",
                                info.name,
                                aml_core::value::format_real(info.min),
                                aml_core::value::format_real(info.max)
                            ),
                        });
                    }
                }
                home.clone()
            }
        };
        self.contact_stiffness_ozf_per_in = positive(
            "contact_stiffness_ozf_per_in",
            companion.contact_stiffness_ozf_per_in.unwrap_or(DEFAULT_CONTACT_STIFFNESS_OZF_PER_IN),
        )?;
        self.compliance = match &companion.compliance {
            Some(compliance) => compliance.checked()?,
            None => ComplianceParams::default(),
        };
        self.planning = match &companion.planning {
            Some(planning) => planning.checked()?,
            None => PlanningParams::default(),
        };
        // Every name the language will bind must be an AML name and unique.
        let mut seen = HashMap::new();
        let prelude = prelude_names();
        let names = self
            .aml_joints
            .iter()
            .map(|j| ("joint", &j.name))
            .chain(self.groups.iter().map(|(n, _)| ("group", n)))
            .chain(self.sensors.iter().map(|s| ("sensor", &s.name)));
        for (what, name) in names {
            if !is_aml_name(name) {
                return Err(DescriptionError::BadName(format!("{what} name '{name}' is not an AML name")));
            }
            let taken = if aml_core::builtins::lookup(name).is_some() {
                Some("a system subroutine's")
            } else if prelude.contains(name) {
                Some("a prelude subroutine's")
            } else {
                None
            };
            if let Some(whose) = taken {
                return Err(DescriptionError::BadName(format!(
                    "{what} name {name} is {whose}; the {what} would hide it"
                )));
            }
            if let Some(previous) = seen.insert(name.clone(), what) {
                let whom = if previous == what { format!("two {what}s") } else { format!("a {previous} and a {what}") };
                return Err(DescriptionError::BadName(format!("the name {name} is given to {whom}")));
            }
        }
        Ok(())
    }

    /// A gripper's links and settings, checked.
    fn gripper_spec(
        &self,
        gripper: &CompanionGripper,
        find_link: &impl Fn(&str) -> Result<usize, DescriptionError>,
    ) -> Result<GripperSpec, DescriptionError> {
        let (left_finger, right_finger) = (find_link(&gripper.left_finger)?, find_link(&gripper.right_finger)?);
        if left_finger == right_finger {
            return Err(DescriptionError::BadValue {
                element: "gripper".to_string(),
                problem: format!("both fingers are the link '{}'; they must be two links", gripper.left_finger),
            });
        }
        Ok(GripperSpec {
            left_finger,
            right_finger,
            grasp_pinch_ozf: positive(
                "gripper grasp_pinch_ozf",
                gripper.grasp_pinch_ozf.unwrap_or(DEFAULT_GRASP_PINCH_OZF),
            )?,
            beam_height_in: at_least_zero(
                "gripper beam_height_in",
                gripper.beam_height_in.unwrap_or(DEFAULT_BEAM_HEIGHT_IN),
            )?,
        })
    }

    /// An arm whose tool is `tool_link`: the AML joints on the chain from the root to it, the
    /// links below its first such joint (the arm's) and below its last (the hand).
    fn arm_model(&self, tool_link: usize, gripper: Option<GripperSpec>) -> ArmModel {
        let mut on_path = vec![false; self.joints.len()];
        let mut link = tool_link;
        while let Some(idx) = self.joints.iter().position(|j| j.child == link) {
            on_path[idx] = true;
            link = self.joints[idx].parent;
        }
        let tool_joints: Vec<usize> =
            (0..self.aml_joints.len()).filter(|&i| on_path[self.aml_joints[i].urdf_joint]).collect();
        let below = |aml: Option<&usize>| {
            let mut below = vec![false; self.links.len()];
            if let Some(&aml) = aml {
                below[self.joints[self.aml_joints[aml].urdf_joint].child] = true;
            }
            // Joints are in tree order (parents before children).
            for joint in &self.joints {
                if below[joint.parent] {
                    below[joint.child] = true;
                }
            }
            below
        };
        let links = below(tool_joints.first());
        let hand = below(tool_joints.last());
        ArmModel { tool_link, tool_joints, gripper, links, hand }
    }

    /// Arms must not share links or joints, and each gripper's fingers are on its own arm.
    fn check_arms(&self) -> Result<(), DescriptionError> {
        for (a, arm) in self.arms.iter().enumerate() {
            let fingers = arm.gripper.as_ref().map(|g| [g.left_finger, g.right_finger]);
            if let Some(finger) = fingers.into_iter().flatten().find(|&f| !arm.links[f] && self.arms.len() > 1) {
                return Err(DescriptionError::BadValue {
                    element: format!("arm {} gripper", a + 1),
                    problem: format!("the finger '{}' does not move with the arm", self.links[finger].name),
                });
            }
            for (b, other) in self.arms.iter().enumerate().skip(a + 1) {
                if let Some(shared) = (0..self.links.len()).find(|&l| arm.links[l] && other.links[l]) {
                    return Err(DescriptionError::BadValue {
                        element: format!("arms {} and {}", a + 1, b + 1),
                        problem: format!(
                            "both move the link '{}'; each arm hangs from joints of its own",
                            self.links[shared].name
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The default tool link: the end of the longest chain from the root, not counting links
    /// hung on mimic joints (a second finger); ties go to the first in the URDF.
    fn last_link(&self) -> usize {
        let mut depth = vec![0usize; self.links.len()];
        let mut on_mimic = vec![false; self.links.len()];
        for joint in &self.joints {
            depth[joint.child] = depth[joint.parent] + 1;
            on_mimic[joint.child] = on_mimic[joint.parent] || joint.mimic.is_some();
        }
        let mut best = self.root;
        for idx in 0..self.links.len() {
            if !on_mimic[idx] && depth[idx] > depth[best] {
                best = idx;
            }
        }
        best
    }
}

/// The subroutines the prelude defines (the robot's names may not take them).
fn prelude_names() -> Vec<String> {
    use aml_core::syntax::ast::StmtKind;
    [aml_core::eval::PRELUDE, aml_core::eval::PRELUDE_ARM2]
        .into_iter()
        .flat_map(|text| aml_core::syntax::parse(text).program.stmts)
        .filter_map(|stmt| match stmt.kind {
            StmtKind::Subr { name, .. } => Some(name.name),
            _ => None,
        })
        .collect()
}

/// A finite number above 0, or an error naming the element.
fn positive(element: impl Into<String>, value: f64) -> Result<f64, DescriptionError> {
    if value.is_finite() && value > 0.0 {
        return Ok(value);
    }
    Err(DescriptionError::BadValue { element: element.into(), problem: format!("must be above 0, found {value}") })
}

/// A finite number of 0 or more, or an error naming the element.
fn at_least_zero(element: impl Into<String>, value: f64) -> Result<f64, DescriptionError> {
    let element = element.into();
    match finite(element.clone(), value)? {
        v if v >= 0.0 => Ok(v),
        v => Err(DescriptionError::BadValue { element, problem: format!("must be 0 or more, found {v}") }),
    }
}
