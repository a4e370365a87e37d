//! The companion file: how AML sees a URDF (joint numbering and names, accelerations,
//! groups, the tool link, the gripper, the sensors, home), read from TOML and checked against
//! the URDF, every problem a [`DescriptionError`] naming the element.

use super::{
    AmlJoint, Axis, ComplianceParams, DEFAULT_BEAM_HEIGHT_IN, DEFAULT_CONTACT_STIFFNESS_OZF_PER_IN,
    DEFAULT_GRASP_PINCH_OZF, DEFAULT_SAFETY_FORCE_OZF, DescriptionError, Finger, GripperSpec, RobotModel, SensorKind,
    SensorSpec, UrdfJointKind, aml_name_from, finite, is_aml_name,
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
    groups: BTreeMap<String, Vec<usize>>,
    #[serde(default)]
    joints: Vec<CompanionJoint>,
    gripper: Option<CompanionGripper>,
    #[serde(default)]
    sensors: Vec<CompanionSensor>,
    home: Option<Vec<f64>>,
    contact_stiffness_ozf_per_in: Option<f64>,
    compliance: Option<CompanionCompliance>,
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CompanionSensor {
    name: String,
    kind: SensorKind,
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
            groups: BTreeMap::new(),
            joints: Vec::new(),
            gripper: None,
            sensors: Vec::new(),
            home: None,
            contact_stiffness_ozf_per_in: None,
            compliance: None,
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
        self.tool_link = match &companion.tool_link {
            Some(name) => find_link(name)?,
            None => self.last_link(),
        };
        self.gripper = match &companion.gripper {
            Some(gripper) => {
                let (left_finger, right_finger) = (find_link(&gripper.left_finger)?, find_link(&gripper.right_finger)?);
                if left_finger == right_finger {
                    return Err(DescriptionError::BadValue {
                        element: "gripper".to_string(),
                        problem: format!("both fingers are the link '{}'; they must be two links", gripper.left_finger),
                    });
                }
                Some(GripperSpec {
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
            None => None,
        };
        self.safety_force_ozf = positive(
            "gripper safety_force_ozf",
            companion.gripper.as_ref().and_then(|g| g.safety_force_ozf).unwrap_or(DEFAULT_SAFETY_FORCE_OZF),
        )?;
        if let Some(sensor) = companion.sensors.iter().find(|s| s.kind.on_a_finger())
            && self.gripper.is_none()
        {
            return Err(DescriptionError::BadValue {
                element: format!("sensor {}", sensor.name),
                problem: format!("a {} sensor needs a [gripper] with its fingers", sensor.kind.word()),
            });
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
    let parsed = aml_core::syntax::parse(aml_core::eval::PRELUDE);
    parsed
        .program
        .stmts
        .into_iter()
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
