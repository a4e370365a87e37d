//! Robot descriptions: a URDF (read with urdf-rs) and the companion TOML file that says how
//! AML sees it (joint numbering and names, accelerations, gripper, sensors).
//!
//! [`RobotModel::load`] checks the structure once: every joint's links exist, each link has
//! at most one parent (no closed chains), one root, only joint kinds the simulator supports
//! (revolute, continuous, prismatic, fixed), finite limits where a joint needs them, and a
//! companion that names only what the URDF has. Each problem is a [`DescriptionError`] that
//! names the element. Without a companion, every movable joint that mimics no other becomes
//! an AML joint in document order, named after the URDF joint.
//!
//! Inside the model everything is SI (m, rad, s) as in the URDF; [`RobotModel::info`] gives
//! the language its view in AML units.

use aml_core::robot::{ArmInfo, JointInfo, JointKind, RobotInfo, SensorInfo, WristAxis};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod companion;
mod urdf;
use urdf::{link_model, order_from_root, pose};

/// Metres per inch.
pub const M_PER_IN: f64 = 0.0254;

/// The largest length the physics holds (m, 10,000 in): a shape's size and any position of
/// a link's or an object's shapes. Far beyond any cell, far below where rapier's f32
/// positions lose the hundredths of a millimetre contacts are measured in (and parry's
/// queries fail: a fixed box 1e21 in long made EPA index out of bounds).
pub const MAX_LENGTH_M: f64 = 254.0;

/// The smallest size of a shape the physics holds (m, 0.001 in).
pub const MIN_SIZE_M: f64 = 2.54e-5;

/// Whether a length is one the physics holds as a shape's size (m).
pub(crate) fn holdable_size(v: f64) -> bool {
    (MIN_SIZE_M..=MAX_LENGTH_M).contains(&v)
}

/// The default robot, embedded so `aml` runs from any directory.
pub const RS1_URDF: &str = include_str!("../../../../robots/rs1.urdf");
/// The default robot's companion file.
pub const RS1_TOML: &str = include_str!("../../../../robots/rs1.toml");

/// What is wrong with a robot description.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DescriptionError {
    /// A file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// The URDF is not well-formed or not a URDF.
    #[error("the URDF does not parse: {0}")]
    Urdf(String),
    /// The companion file is not valid TOML of the expected shape.
    #[error("the companion file does not parse: {0}")]
    Companion(String),
    /// A joint kind the simulator does not support.
    #[error("joint '{joint}' is {kind}; only revolute, continuous, prismatic and fixed joints are supported")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint '{joint}' names link '{link}', which the URDF does not define")]
    MissingLink {
        /// The joint's name.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints: a closed chain.
    #[error("link '{link}' is the child of both '{first}' and '{second}': closed chains are not supported")]
    ClosedChain {
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other.
        second: String,
    },
    /// The links do not form one tree.
    #[error("the links do not form one tree: {0}")]
    NotATree(String),
    /// A value that must be a finite number, or positive, is not.
    #[error("{element}: {problem}")]
    BadValue {
        /// Which element and attribute.
        element: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The companion names a URDF joint or link that does not exist.
    #[error("the companion file names {what} '{name}', which the URDF does not define")]
    UnknownName {
        /// "joint" or "link".
        what: &'static str,
        /// The name.
        name: String,
    },
    /// Two AML joints or sensors have the same name, or a name is not an AML identifier.
    #[error("{0}")]
    BadName(String),
    /// Nothing to move.
    #[error("the robot has no movable joints")]
    NoJoints,
}

/// A URDF joint's kind, among those supported.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UrdfJointKind {
    /// Turns about its axis within limits.
    Revolute,
    /// Turns about its axis without limits.
    Continuous,
    /// Slides along its axis.
    Prismatic,
    /// Does not move.
    Fixed,
}

/// A collision or visual shape of a link, in the link's frame (m).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box with these full side lengths.
    Box { size: Vector3<f64> },
    /// A cylinder along its Z axis.
    Cylinder { radius: f64, length: f64 },
    /// A capsule along its Z axis.
    Capsule { radius: f64, length: f64 },
    /// A sphere.
    Sphere { radius: f64 },
    /// A triangle mesh loaded from a file (its path kept for messages), already scaled.
    Mesh { path: PathBuf, mesh: std::sync::Arc<crate::mesh::MeshData> },
}

/// A link: its shapes and mass properties.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkModel {
    /// The URDF name.
    pub name: String,
    /// Collision shapes with their poses in the link frame.
    pub collisions: Vec<(Isometry3<f64>, Shape)>,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub local_com: Vector3<f64>,
    /// Principal moments of inertia about the centre of mass (kg·m²), from the URDF's
    /// diagonal (off-diagonal terms are ignored).
    pub inertia_diagonal: Vector3<f64>,
}

/// A URDF joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// The URDF name.
    pub name: String,
    /// Its kind.
    pub kind: UrdfJointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame (the URDF `origin`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (the URDF `axis`).
    pub axis: Unit<Vector3<f64>>,
    /// Lowest position (m or rad); `-inf` for a continuous joint.
    pub lower: f64,
    /// Highest position (m or rad); `+inf` for a continuous joint.
    pub upper: f64,
    /// Top speed (m/s or rad/s).
    pub velocity: f64,
    /// `(master joint index, multiplier, offset)` when it mimics another joint.
    pub mimic: Option<(usize, f64, f64)>,
}

/// An AML joint: which URDF joint it drives and how AML measures it.
#[derive(Clone, Debug, PartialEq)]
pub struct AmlJoint {
    /// The name bound as a constant.
    pub name: String,
    /// Index into [`RobotModel::joints`].
    pub urdf_joint: usize,
    /// AML position = `scale` × URDF position, converted to in or deg.
    pub scale: f64,
    /// Acceleration limit in AML units (in/s² or deg/s²).
    pub max_accel: f64,
}

/// What a sensor measures.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// Normal force on a finger's inside face.
    Pinch,
    /// Force along a finger, on its tip.
    Tip,
    /// Force across a finger.
    Side,
    /// The light beam between the fingertips.
    Beam,
    /// Wrist force along a tool-frame axis.
    WristForce,
    /// Wrist torque about a tool-frame axis.
    WristTorque,
    /// A joint's measured position.
    Joint,
}

impl SensorKind {
    /// The companion file's word for it.
    pub fn word(&self) -> &'static str {
        match self {
            SensorKind::Pinch => "pinch",
            SensorKind::Tip => "tip",
            SensorKind::Side => "side",
            SensorKind::Beam => "beam",
            SensorKind::WristForce => "wrist_force",
            SensorKind::WristTorque => "wrist_torque",
            SensorKind::Joint => "joint",
        }
    }

    /// Whether it is a finger's sensor (it needs `finger`).
    pub fn on_a_finger(&self) -> bool {
        matches!(self, SensorKind::Pinch | SensorKind::Tip | SensorKind::Side)
    }

    /// Whether it is a wrist sensor (it needs `axis`).
    pub fn on_the_wrist(&self) -> bool {
        matches!(self, SensorKind::WristForce | SensorKind::WristTorque)
    }
}

/// Which finger a finger sensor is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finger {
    /// The gripper's `left_finger` link.
    Left,
    /// The gripper's `right_finger` link.
    Right,
}

/// A tool-frame axis of a wrist sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The tool frame's X.
    X,
    /// The tool frame's Y.
    Y,
    /// The tool frame's Z (the approach direction).
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// One sensor channel.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorSpec {
    /// Its AML name.
    pub name: String,
    /// What it measures.
    pub kind: SensorKind,
    /// The finger of a finger sensor (pinch, tip, side).
    pub finger: Option<Finger>,
    /// The axis of a wrist sensor.
    pub axis: Option<Axis>,
    /// For joint sensors, the AML joint index (0-based).
    pub joint: Option<usize>,
    /// The arm (0-based) whose fingers, beam or wrist it reads (0 for joint sensors).
    pub arm: usize,
    /// Standard deviation of Gaussian noise, in the reading's unit: ozf for a force
    /// (`noise_ozf` in the companion file), ozf·in for a torque (`noise_ozf_in`).
    pub noise_in_reading_unit: f64,
    /// Constant offset, in the reading's unit (`bias_ozf`, `bias_ozf_in`).
    pub bias_in_reading_unit: f64,
}

/// The gripper: the finger links, when it takes hold, and its light beam.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperSpec {
    /// Index of the left finger link.
    pub left_finger: usize,
    /// Index of the right finger link.
    pub right_finger: usize,
    /// Pinch force on each finger above which the hand takes hold of a free object (ozf;
    /// the companion's `grasp_pinch_ozf`, [`DEFAULT_GRASP_PINCH_OZF`] by default).
    pub grasp_pinch_ozf: f64,
    /// How far up from the fingertips the LED beam runs (in; `beam_height_in`,
    /// [`DEFAULT_BEAM_HEIGHT_IN`] by default).
    pub beam_height_in: f64,
}

/// One arm of a robot: its tool, the AML joints that place the tool, its gripper, and which
/// links move with it.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmModel {
    /// The link whose frame is the arm's tool frame.
    pub tool_link: usize,
    /// The AML joints (0-based, in AML order) on the chain from the root to the tool link:
    /// the joints the tool frame depends on, which `JOINTS` solves for.
    pub tool_joints: Vec<usize>,
    /// The gripper, if the arm has one.
    pub gripper: Option<GripperSpec>,
    /// By link: whether it moves with this arm (it hangs below the arm's first tool joint).
    pub links: Vec<bool>,
    /// By link: whether the arm's wrist sensor feels its contacts (the links below the last
    /// tool joint: the hand and its fingers).
    pub hand: Vec<bool>,
}

/// The grasp threshold when the companion file gives none (ozf): well above the contact
/// noise of a finger brushing a part, well below any pinch a `GRASP` commands.
pub const DEFAULT_GRASP_PINCH_OZF: f64 = 0.5;

/// The beam's height when the companion file gives none (in): above the fingertips' rounded
/// ends, so a part seated between the fingers breaks it.
pub const DEFAULT_BEAM_HEIGHT_IN: f64 = 0.2;

/// The protective-stop force when the companion file gives none (ozf).
pub const DEFAULT_SAFETY_FORCE_OZF: f64 = 80.0;

/// A loaded, checked robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    /// The robot's name.
    pub name: String,
    /// The URDF text (recorded in traces).
    pub urdf_text: String,
    /// The companion file's text, if there was one (recorded in traces).
    pub companion_text: Option<String>,
    /// Links; `links[root]` is fixed to the world.
    pub links: Vec<LinkModel>,
    /// URDF joints, parents before children.
    pub joints: Vec<JointModel>,
    /// The root link.
    pub root: usize,
    /// AML joints in AML order.
    pub aml_joints: Vec<AmlJoint>,
    /// Named groups of AML joint numbers.
    pub groups: Vec<(String, Vec<usize>)>,
    /// Sensor channels in order, joint sensors last.
    pub sensors: Vec<SensorSpec>,
    /// The arms, at least one: each a tool frame, the joints that place it, and a gripper
    /// (a second arm on the same rails is `arms[1]`).
    pub arms: Vec<ArmModel>,
    /// Contact force above which a move not yet stopped by a monitor is a protective stop
    /// (ozf; the companion's `[gripper] safety_force_ozf`, [`DEFAULT_SAFETY_FORCE_OZF`] by
    /// default).
    pub safety_force_ozf: f64,
    /// Where the arm starts and `:reset` puts it, in AML units (the companion's `home`, or
    /// each joint at 0 clamped into its travel).
    pub home: Vec<f64>,
    /// The stiffness of a contact between the arm and fixed geometry, as its force sensors
    /// feel it (ozf per inch of overlap; the companion's `contact_stiffness_ozf_per_in`).
    pub contact_stiffness_ozf_per_in: f64,
    /// How the wrist's force control yields (the companion's `[compliance]`).
    pub compliance: ComplianceParams,
    /// How `FREEMOVE` plans (the companion's `[planning]`).
    pub planning: PlanningParams,
}

/// How collision-free moves are planned (the companion's `[planning]`, AML units).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanningParams {
    /// The least distance a planned path keeps between the robot (with what it holds) and
    /// the world (in).
    pub margin_in: f64,
    /// The planner's limit: random samples drawn before it gives up with `'NOPATH'`.
    pub max_samples: usize,
    /// Shortcuts tried on a path found, to shorten it.
    pub shortcuts: usize,
}

impl Default for PlanningParams {
    fn default() -> PlanningParams {
        PlanningParams { margin_in: 0.1, max_samples: 20_000, shortcuts: 80 }
    }
}

/// How a compliant move's force-controlled axes yield, and when such a move has settled (the
/// companion's `[compliance]`, AML units). A move's `FORCE` may override the first three.
///
/// A force axis moves at (set-point - force - stiffness * distance from the path) / damping,
/// at most at `speed_in_s`, and at that speed towards its set-point while it feels less than
/// half of it (seeking contact). Against a contact of stiffness k the force settles with a
/// time constant damping / k, and the control tick's delay keeps it from ringing while
/// k * tick / damping stays below 1/4: with the RS-1's 10,000 ozf/in contacts, two of them
/// (both fingertips), 1 ms ticks, damping 200 gives 0.1 and a 10 ms time constant; seeking
/// at 0.1 in/s presses 2 ozf deeper per tick before the control sees the contact. Turning,
/// the two fingertips 1.5 in either side of the tool point stiffen the tool against the
/// table by 2 * 10,000 * 1.5² ozf*in/rad, 785 ozf*in/deg: damping 10 ozf*in*s/deg gives 0.08
/// and a 13 ms time constant.
#[derive(Clone, Debug, PartialEq)]
pub struct ComplianceParams {
    /// The spring pulling a force axis back towards the move's path (ozf/in); 0 (the
    /// default) lets the force alone place it.
    pub stiffness_ozf_per_in: f64,
    /// The damping (ozf*s/in).
    pub damping_ozf_s_per_in: f64,
    /// A force axis' top speed, and its speed seeking contact (in/s).
    pub speed_in_s: f64,
    /// The same for a torque axis, which turns the tool: its spring (ozf*in/deg) ...
    pub rotational_stiffness_ozf_in_per_deg: f64,
    /// ... its damping (ozf*in*s/deg) ...
    pub rotational_damping_ozf_in_s_per_deg: f64,
    /// ... and its top speed (deg/s).
    pub rotational_speed_deg_s: f64,
    /// A force axis within this of its set-point (ozf) ...
    pub settle_ozf: f64,
    /// ... a torque axis within this (ozf*in) ...
    pub settle_ozf_in: f64,
    /// ... for this long (s) has settled: a compliant move without a duration ends when its
    /// path is done and every force axis has settled ...
    pub settle_s: f64,
    /// ... or when this long (s) has passed since it started.
    pub time_limit_s: f64,
}

impl Default for ComplianceParams {
    fn default() -> ComplianceParams {
        ComplianceParams {
            stiffness_ozf_per_in: 0.0,
            damping_ozf_s_per_in: 200.0,
            speed_in_s: 0.1,
            rotational_stiffness_ozf_in_per_deg: 0.0,
            rotational_damping_ozf_in_s_per_deg: 10.0,
            rotational_speed_deg_s: 5.0,
            settle_ozf: 0.5,
            settle_ozf_in: 0.5,
            settle_s: 0.1,
            time_limit_s: 10.0,
        }
    }
}

/// The contact stiffness when the companion file gives none (ozf/in): a 16 ozf pinch at
/// 0.0016 in of squeeze, so a slow grasp stops within 0.01 in of the part's width.
pub const DEFAULT_CONTACT_STIFFNESS_OZF_PER_IN: f64 = 10_000.0;

fn finite(element: impl Into<String>, value: f64) -> Result<f64, DescriptionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DescriptionError::BadValue { element: element.into(), problem: format!("{value} is not a finite number") })
    }
}

/// Whether `name` can be an AML name (a letter, then letters, digits and `_`), and is not
/// a keyword.
fn is_aml_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && aml_core::lexer::Keyword::from_word(&name.to_ascii_uppercase()).is_none()
}

/// An AML name made from a URDF joint name (`elbow-joint` becomes `ELBOW_JOINT`).
fn aml_name_from(urdf_name: &str) -> String {
    let mut name: String =
        urdf_name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_uppercase() } else { '_' }).collect();
    if !name.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) || !is_aml_name(&name) {
        name.insert_str(0, "J_");
    }
    name
}

impl RobotModel {
    /// The default RS-1.
    pub fn rs1() -> Result<RobotModel, DescriptionError> {
        RobotModel::load(RS1_URDF, Some(RS1_TOML), Path::new("robots"))
    }

    /// Loads a robot from a file: a companion `.toml` (which names its URDF), or a `.urdf`
    /// (with the companion of the same name beside it, if there is one).
    pub fn load_file(path: &Path) -> Result<RobotModel, DescriptionError> {
        let read = |p: &Path| {
            crate::files::read_text(p, crate::files::FileKind::Text)
                .map_err(|reason| DescriptionError::Io { path: p.display().to_string(), reason })
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        if path.extension().is_some_and(|e| e == "toml") {
            let companion_text = read(path)?;
            let companion = companion::parse(&companion_text)?;
            let Some(urdf) = companion.urdf else {
                return Err(DescriptionError::Companion("it does not name its URDF (urdf = \"...\")".to_string()));
            };
            let urdf_text = read(&dir.join(urdf))?;
            return RobotModel::load(&urdf_text, Some(&companion_text), dir);
        }
        let urdf_text = read(path)?;
        let companion_path = path.with_extension("toml");
        let companion_text = if companion_path.exists() { Some(read(&companion_path)?) } else { None };
        RobotModel::load(&urdf_text, companion_text.as_deref(), dir)
    }

    /// Loads a robot from URDF text and optional companion text; meshes resolve from `dir`.
    pub fn load(urdf_text: &str, companion_text: Option<&str>, dir: &Path) -> Result<RobotModel, DescriptionError> {
        let urdf = urdf_rs::read_from_string(urdf_text).map_err(|e| DescriptionError::Urdf(e.to_string()))?;
        let companion = companion_text.map(companion::parse).transpose()?;
        let mut links = Vec::with_capacity(urdf.links.len());
        let mut link_index = HashMap::new();
        for link in &urdf.links {
            if link_index.insert(link.name.clone(), links.len()).is_some() {
                return Err(DescriptionError::BadName(format!("link '{}' is defined twice", link.name)));
            }
            links.push(link_model(link, dir)?);
        }
        // Joints, checked and indexed.
        let mut joints = Vec::with_capacity(urdf.joints.len());
        let mut parent_of: HashMap<usize, String> = HashMap::new();
        let mut joint_index = HashMap::new();
        for joint in &urdf.joints {
            let kind = match joint.joint_type {
                urdf_rs::JointType::Revolute => UrdfJointKind::Revolute,
                urdf_rs::JointType::Continuous => UrdfJointKind::Continuous,
                urdf_rs::JointType::Prismatic => UrdfJointKind::Prismatic,
                urdf_rs::JointType::Fixed => UrdfJointKind::Fixed,
                ref other => {
                    return Err(DescriptionError::UnsupportedJoint {
                        joint: joint.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let find = |link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| DescriptionError::MissingLink { joint: joint.name.clone(), link: link.to_string() })
            };
            let (parent, child) = (find(&joint.parent.link)?, find(&joint.child.link)?);
            if let Some(first) = parent_of.insert(child, joint.name.clone()) {
                return Err(DescriptionError::ClosedChain {
                    link: joint.child.link.clone(),
                    first,
                    second: joint.name.clone(),
                });
            }
            let element = format!("joint '{}'", joint.name);
            let axis_vector = Vector3::from(joint.axis.xyz.0);
            let axis = Unit::try_new(axis_vector, 1e-9).ok_or_else(|| DescriptionError::BadValue {
                element: format!("{element} axis"),
                problem: "the axis has no direction".to_string(),
            })?;
            let (lower, upper, velocity) = match kind {
                UrdfJointKind::Fixed => (0.0, 0.0, 0.0),
                UrdfJointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY, joint.limit.velocity),
                _ => (
                    finite(format!("{element} lower limit"), joint.limit.lower)?,
                    finite(format!("{element} upper limit"), joint.limit.upper)?,
                    joint.limit.velocity,
                ),
            };
            if kind != UrdfJointKind::Fixed && !(velocity.is_finite() && velocity > 0.0) {
                return Err(DescriptionError::BadValue {
                    element: format!("{element} velocity limit"),
                    problem: format!("the top speed must be above 0, found {velocity}"),
                });
            }
            if lower > upper {
                return Err(DescriptionError::BadValue {
                    element: format!("{element} limits"),
                    problem: format!("lower {lower} is above upper {upper}"),
                });
            }
            joint_index.insert(joint.name.clone(), joints.len());
            joints.push(JointModel {
                name: joint.name.clone(),
                kind,
                parent,
                child,
                origin: pose(&element, &joint.origin)?,
                axis,
                lower,
                upper,
                velocity,
                mimic: None,
            });
        }
        for (idx, joint) in urdf.joints.iter().enumerate() {
            if let Some(mimic) = &joint.mimic {
                let master = joint_index
                    .get(&mimic.joint)
                    .copied()
                    .ok_or_else(|| DescriptionError::UnknownName { what: "joint", name: mimic.joint.clone() })?;
                let element = format!("joint '{}' mimic", joint.name);
                let multiplier = finite(element.clone(), mimic.multiplier.unwrap_or(1.0))?;
                let offset = finite(element, mimic.offset.unwrap_or(0.0))?;
                joints[idx].mimic = Some((master, multiplier, offset));
            }
        }
        let roots: Vec<usize> = (0..links.len()).filter(|idx| !parent_of.contains_key(idx)).collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] if links.is_empty() => {
                let problem = "it has no links (a URDF is a <robot> element holding <link>s and <joint>s)";
                return Err(DescriptionError::NotATree(problem.to_string()));
            }
            [] => return Err(DescriptionError::NotATree("every link has a parent (a cycle)".to_string())),
            many => {
                let names: Vec<&str> = many.iter().map(|&i| links[i].name.as_str()).collect();
                return Err(DescriptionError::NotATree(format!("several links have no parent: {}", names.join(", "))));
            }
        };
        let joints = order_from_root(joints, root, links.len())?;
        let joint_index: HashMap<String, usize> = joints.iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();
        let mut joints = joints;
        // Mimic indices refer to the order before sorting: remap by name.
        let names_before: Vec<String> = urdf.joints.iter().map(|j| j.name.clone()).collect();
        for joint in &mut joints {
            if let Some((master, multiplier, offset)) = joint.mimic {
                let master = joint_index.get(&names_before[master]).copied().unwrap_or(master);
                joint.mimic = Some((master, multiplier, offset));
            }
        }

        let mut model = RobotModel {
            name: urdf.name.clone(),
            urdf_text: urdf_text.to_string(),
            companion_text: companion_text.map(str::to_string),
            links,
            joints,
            root,
            aml_joints: Vec::new(),
            groups: Vec::new(),
            sensors: Vec::new(),
            arms: Vec::new(),
            safety_force_ozf: DEFAULT_SAFETY_FORCE_OZF,
            compliance: ComplianceParams::default(),
            planning: PlanningParams::default(),
            home: Vec::new(),
            contact_stiffness_ozf_per_in: DEFAULT_CONTACT_STIFFNESS_OZF_PER_IN,
        };
        model.apply_companion(companion, &link_index)?;
        Ok(model)
    }

    /// How the language sees AML joint `idx` (0-based), in AML units.
    pub fn joint_info(&self, idx: usize) -> JointInfo {
        let aml = &self.aml_joints[idx];
        let joint = &self.joints[aml.urdf_joint];
        let (kind, unit) = match joint.kind {
            UrdfJointKind::Prismatic => (JointKind::Linear, 1.0 / M_PER_IN),
            _ => (JointKind::Angular, 180.0 / std::f64::consts::PI),
        };
        let factor = aml.scale * unit;
        let (a, b) = (joint.lower * factor, joint.upper * factor);
        JointInfo {
            name: aml.name.clone(),
            kind,
            min: a.min(b),
            max: a.max(b),
            max_speed: joint.velocity * factor.abs(),
            max_accel: aml.max_accel,
        }
    }

    /// The language's view of the robot: joints, groups and sensors in AML units.
    pub fn info(&self) -> RobotInfo {
        RobotInfo {
            name: self.name.clone(),
            joints: (0..self.aml_joints.len()).map(|i| self.joint_info(i)).collect(),
            groups: self.groups.clone(),
            sensors: self
                .sensors
                .iter()
                .map(|s| SensorInfo {
                    name: s.name.clone(),
                    unit: match s.kind {
                        SensorKind::Joint => s.joint.map_or("", |j| self.joint_info(j).kind.unit()).to_string(),
                        SensorKind::Beam => String::new(),
                        SensorKind::WristTorque => "ozf*in".to_string(),
                        _ => "ozf".to_string(),
                    },
                    wrist: match (&s.kind, s.axis) {
                        (SensorKind::WristForce, Some(axis)) => Some(WristAxis::Force(axis.index())),
                        (SensorKind::WristTorque, Some(axis)) => Some(WristAxis::Torque(axis.index())),
                        _ => None,
                    },
                    arm: s.arm,
                })
                .collect(),
            arms: self.arms.iter().map(|a| ArmInfo { tool_joints: a.tool_joints.clone() }).collect(),
        }
    }

    /// Converts AML joint positions (in, deg) to every URDF joint's position (m, rad), with
    /// mimic joints following their masters and unnamed joints at 0.
    pub fn urdf_positions(&self, aml_positions: &[f64]) -> Vec<f64> {
        let mut positions = vec![0.0; self.joints.len()];
        for (aml, &value) in self.aml_joints.iter().zip(aml_positions) {
            let unit = match self.joints[aml.urdf_joint].kind {
                UrdfJointKind::Prismatic => M_PER_IN,
                _ => std::f64::consts::PI / 180.0,
            };
            positions[aml.urdf_joint] = value * unit / aml.scale;
        }
        for idx in 0..self.joints.len() {
            if let Some((master, multiplier, offset)) = self.joints[idx].mimic {
                positions[idx] = positions[master] * multiplier + offset;
            }
        }
        positions
    }
}
