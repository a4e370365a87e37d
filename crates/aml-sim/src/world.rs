//! World files: the objects of a workcell, their shapes, poses and materials.
//!
//! A world file is TOML. Lengths are in inches and angles in degrees (the units of the AML
//! programs that refer to these positions), mass in kilograms; every key carries its unit:
//!
//! ```toml
//! name = "example"
//!
//! [[objects]]
//! name = "table"
//! fixed = true
//! friction = 0.8
//! position_in = [20, 15, -0.5]
//! shapes = [{ kind = "box", size_in = [60, 40, 1] }]
//!
//! [[objects]]
//! name = "bolt"
//! mass_kg = 0.04
//! position_in = [25, 20, 0]
//! rotation_deg = [0, 0, 0]          # EULERROT order: Rz * Ry * Rx
//! shapes = [
//!   { kind = "cylinder", radius_in = 0.25, length_in = 1.5, offset_in = [0, 0, 0.75] },
//!   { kind = "cylinder", radius_in = 0.4, length_in = 0.25, offset_in = [0, 0, 1.625] },
//! ]
//! ```
//!
//! An object is fixed (part of the cell) or free (moved by contact and gravity); its shapes
//! form a union, each with an optional `offset_in` and `rotation_deg` in the object's frame.
//! Shapes are `box` (`size_in`, full sides), `cylinder` (`radius_in`, `length_in`, along
//! local Z), `sphere` (`radius_in`) and `mesh` (`file`, an STL or OBJ relative to the world
//! file, its coordinates in inches times an optional `scale`: a mesh in millimetres takes
//! `scale = [0.03937, 0.03937, 0.03937]`). A fixed object's mesh collides as it is (it may
//! be concave); a free object's as its convex hull. Named frames affixed to an object
//! (`frames = [{ name, position_in, rotation_deg }]` or `[[objects.frames]]`, in the
//! object's frame, names unique in the world and none an object's) are what `WHERE` finds
//! and `MOVETO` may take as a goal. An optional `[vision]` table makes `LOCATE` (the simulated camera)
//! noisy: `position_noise_in` and `rotation_noise_deg` are standard deviations, seeded per
//! run. Faults may be injected (`[[faults]]`, for testing how a program copes): `kind =
//! "drop"` makes the held part slip out of the gripper and fall, `at_s` (simulated seconds)
//! or `after_s` (default 0.5) after the run's `grasp`-th grasp; `kind = "push"` moves a free
//! `object` by `by_in` at `at_s`, leaving it at rest. [`World::load`] checks everything once
//! and converts to SI.

use crate::description::{M_PER_IN, MAX_LENGTH_M, MIN_SIZE_M, Shape, holdable_size};
use aml_core::value::format_real;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The default workcell, embedded so `aml` runs from any directory.
pub const WORKCELL_TOML: &str = include_str!("../../../robots/workcell.toml");

/// What is wrong with a world file.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum WorldError {
    /// The file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        reason: String,
    },
    /// Not TOML of the expected shape.
    #[error("the world file does not parse: {0}")]
    Parse(String),
    /// A value that cannot be.
    #[error("object '{object}': {problem}")]
    BadValue {
        /// The object.
        object: String,
        /// What is wrong.
        problem: String,
    },
    /// Two objects with one name.
    #[error("two objects are named '{0}'")]
    DuplicateName(String),
}

/// One object, in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldObject {
    /// Its name (for `LOCATE`, collisions, the trace).
    pub name: String,
    /// Fixed to the world, or free.
    pub fixed: bool,
    /// Mass (kg); 0 for fixed objects.
    pub mass_kg: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Pose of the object's frame in the world (m).
    pub world_pose: Isometry3<f64>,
    /// Its shapes with their poses in the object frame (m).
    pub shapes: Vec<(Isometry3<f64>, Shape)>,
    /// Frames affixed to it, by name, with their poses in the object frame (m).
    pub frames: Vec<(String, Isometry3<f64>)>,
}

/// A loaded, checked world.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// The world's name.
    pub name: String,
    /// The world file's text (recorded in traces).
    pub source: String,
    /// The objects.
    pub objects: Vec<WorldObject>,
    /// How precisely `LOCATE` (the simulated camera) sees them.
    pub vision: Vision,
    /// Faults injected into every run in it (`[[faults]]`).
    pub faults: Vec<Fault>,
}

/// The simulated camera behind `LOCATE`: Gaussian noise on what it reports, seeded per run
/// like the sensors' (standard deviations; 0, the default, is a perfect camera).
#[derive(Clone, Copy, Debug, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vision {
    /// On each coordinate of an object's position (in the file: inches; loaded: metres).
    #[serde(default, rename = "position_noise_in")]
    pub position_noise: f64,
    /// On each angle of a small rotation applied to its orientation (in the file: degrees;
    /// loaded: radians).
    #[serde(default, rename = "rotation_noise_deg")]
    pub rotation_noise: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    #[serde(default)]
    name: String,
    /// Another world this one starts from: `"workcell"` for the built-in one, or a path
    /// relative to this file.
    base: Option<String>,
    /// Objects of the base world to leave out.
    #[serde(default)]
    without: Vec<String>,
    #[serde(default)]
    objects: Vec<ObjectFile>,
    /// The camera; a world without one keeps its base world's.
    vision: Option<Vision>,
    /// Faults to inject (added to the base world's).
    #[serde(default)]
    faults: Vec<FaultFile>,
}

/// A fault as the file gives it.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum FaultFile {
    Drop { at_s: Option<f64>, grasp: Option<u32>, after_s: Option<f64> },
    Push { object: String, at_s: f64, by_in: [f64; 3] },
}

/// A fault injected into a run: something going wrong that the program did not ask for,
/// for testing how it copes (execution monitoring, retries).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The held part slips out of the gripper and falls.
    Drop(DropWhen),
    /// A free object is pushed aside: moved by an offset at a time, left at rest.
    Push {
        /// The object's index in [`World::objects`].
        object: usize,
        /// When (simulated s).
        at_s: f64,
        /// By how much (world frame, m).
        by: Vector3<f64>,
    },
}

/// When a [`Fault::Drop`] happens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DropWhen {
    /// At this simulated time (s), whatever is held then (nothing held: nothing falls).
    At(f64),
    /// `after_s` after the hand takes hold of a part for the `n`-th time in the run (if it
    /// still holds it then).
    Grasp {
        /// Which grasp (1 is the first).
        n: u32,
        /// How long after it (s).
        after_s: f64,
    },
}

/// How long after its grasp a `drop` fault with `grasp` and no `after_s` happens (s): the
/// part is lifted by then in the usual pick.
const DEFAULT_DROP_AFTER_S: f64 = 0.5;

/// The most simulated time a fault may wait for (s): a day.
const MAX_FAULT_TIME_S: f64 = 86_400.0;

fn fault_model(index: usize, fault: FaultFile, objects: &[WorldObject]) -> Result<Fault, WorldError> {
    let bad = |problem: String| WorldError::Parse(format!("fault {}: {problem}", index + 1));
    let time = |what: &str, t: f64| {
        if t.is_finite() && (0.0..=MAX_FAULT_TIME_S).contains(&t) {
            Ok(t)
        } else {
            Err(bad(format!("{what} must be from 0 to {MAX_FAULT_TIME_S} s, found {}", format_real(t))))
        }
    };
    match fault {
        FaultFile::Drop { at_s: Some(at), grasp: None, after_s: None } => {
            Ok(Fault::Drop(DropWhen::At(time("at_s", at)?)))
        }
        FaultFile::Drop { at_s: None, grasp: Some(n), after_s } => {
            if n == 0 {
                return Err(bad("grasp counts from 1 (the run's first grasp)".into()));
            }
            let after_s = time("after_s", after_s.unwrap_or(DEFAULT_DROP_AFTER_S))?;
            Ok(Fault::Drop(DropWhen::Grasp { n, after_s }))
        }
        FaultFile::Drop { at_s: None, grasp: None, .. } => {
            Err(bad("a drop needs at_s (a time) or grasp (the n-th grasp of the run)".into()))
        }
        FaultFile::Drop { at_s: Some(_), grasp: Some(_), .. } => {
            Err(bad("a drop takes at_s or grasp, not both".into()))
        }
        FaultFile::Drop { at_s: Some(_), grasp: None, after_s: Some(_) } => {
            Err(bad("after_s goes with grasp (with at_s, give the time itself)".into()))
        }
        FaultFile::Push { object, at_s, by_in } => {
            let Some(i) = objects.iter().position(|o| o.name == object) else {
                return Err(bad(format!("there is no object '{object}' to push")));
            };
            if objects[i].fixed {
                return Err(bad(format!("'{object}' is fixed; only a free object can be pushed")));
            }
            if by_in.iter().any(|v| !v.is_finite() || v.abs() > MAX_LENGTH_IN) {
                return Err(bad(format!("by_in must be within {MAX_LENGTH_IN} in on each axis")));
            }
            Ok(Fault::Push { object: i, at_s: time("at_s", at_s)?, by: Vector3::from(by_in) * M_PER_IN })
        }
    }
}

/// How deep `base` worlds may nest (a cycle ends here with an error).
const MAX_BASE_DEPTH: usize = 8;

fn default_friction() -> f64 {
    0.6
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    #[serde(default)]
    fixed: bool,
    mass_kg: Option<f64>,
    #[serde(default = "default_friction")]
    friction: f64,
    #[serde(default)]
    position_in: [f64; 3],
    #[serde(default)]
    rotation_deg: [f64; 3],
    shapes: Vec<ShapeFile>,
    /// Named frames affixed to the object (`[[objects.frames]]`).
    #[serde(default)]
    frames: Vec<FrameFile>,
}

/// A named frame on an object: its pose in the object's frame.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameFile {
    name: String,
    #[serde(default)]
    position_in: [f64; 3],
    #[serde(default)]
    rotation_deg: [f64; 3],
}

#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum ShapeFile {
    Box {
        size_in: [f64; 3],
        #[serde(default)]
        offset_in: [f64; 3],
        #[serde(default)]
        rotation_deg: [f64; 3],
    },
    Cylinder {
        radius_in: f64,
        length_in: f64,
        #[serde(default)]
        offset_in: [f64; 3],
        #[serde(default)]
        rotation_deg: [f64; 3],
    },
    Sphere {
        radius_in: f64,
        #[serde(default)]
        offset_in: [f64; 3],
    },
    Mesh {
        file: String,
        #[serde(default = "unit_scale")]
        scale: [f64; 3],
        #[serde(default)]
        offset_in: [f64; 3],
        #[serde(default)]
        rotation_deg: [f64; 3],
    },
}

fn unit_scale() -> [f64; 3] {
    [1.0, 1.0, 1.0]
}

/// A pose from a position in inches and EULERROT angles in degrees.
fn pose_in_deg(position_in: [f64; 3], rotation_deg: [f64; 3]) -> Isometry3<f64> {
    let [rx, ry, rz] = rotation_deg.map(f64::to_radians);
    // EULERROT is Rz * Ry * Rx, which is nalgebra's roll-pitch-yaw order.
    let rotation = UnitQuaternion::from_euler_angles(rx, ry, rz);
    Isometry3::from_parts(Translation3::from(Vector3::from(position_in) * M_PER_IN), rotation)
}

impl World {
    /// The default workcell of ROBOT.md.
    pub fn workcell() -> Result<World, WorldError> {
        World::load(WORKCELL_TOML, Path::new("robots"))
    }

    /// Loads a world file.
    pub fn load_file(path: &Path) -> Result<World, WorldError> {
        let text = crate::files::read_text(path, crate::files::FileKind::Text)
            .map_err(|reason| WorldError::Io { path: path.display().to_string(), reason })?;
        World::load(&text, path.parent().unwrap_or(Path::new(".")))
    }

    /// Loads world text; mesh files and a `base` world resolve from `dir`.
    pub fn load(text: &str, dir: &Path) -> Result<World, WorldError> {
        World::load_nested(text, dir, 0)
    }

    fn load_nested(text: &str, dir: &Path, depth: usize) -> Result<World, WorldError> {
        let file: WorldFile = toml::from_str(text).map_err(|e| WorldError::Parse(e.to_string()))?;
        let (mut objects, base_vision, mut faults) = match &file.base {
            None => (Vec::new(), Vision::default(), Vec::new()),
            Some(_) if depth >= MAX_BASE_DEPTH => {
                return Err(WorldError::Parse(format!("base worlds nest more than {MAX_BASE_DEPTH} deep (a cycle?)")));
            }
            Some(base) if base == "workcell" => {
                let base = World::load_nested(WORKCELL_TOML, Path::new("robots"), depth + 1)?;
                (base.objects, base.vision, base.faults)
            }
            Some(base) => {
                let path = dir.join(base);
                let base_text = crate::files::read_text(&path, crate::files::FileKind::Text)
                    .map_err(|reason| WorldError::Io { path: path.display().to_string(), reason })?;
                let base = World::load_nested(&base_text, path.parent().unwrap_or(Path::new(".")), depth + 1)?;
                (base.objects, base.vision, base.faults)
            }
        };
        let vision = match file.vision {
            None => base_vision,
            Some(v) => {
                for (what, value) in [("position_noise_in", v.position_noise), ("rotation_noise_deg", v.rotation_noise)]
                {
                    if !(value.is_finite() && value >= 0.0) {
                        return Err(WorldError::Parse(format!("vision: {what} must be 0 or more, found {value}")));
                    }
                    // A standard deviation past these says nothing more (a turn is 360 degrees,
                    // the cell 10000 in) and makes the camera's frames meaningless.
                    let most = if what == "rotation_noise_deg" { 180.0 } else { MAX_LENGTH_IN };
                    if value > most {
                        let value = format_real(value);
                        return Err(WorldError::Parse(format!("vision: {what} must be at most {most}, found {value}")));
                    }
                }
                Vision { position_noise: v.position_noise * M_PER_IN, rotation_noise: v.rotation_noise.to_radians() }
            }
        };
        for name in &file.without {
            let Some(idx) = objects.iter().position(|o: &WorldObject| o.name == *name) else {
                return Err(WorldError::Parse(format!("'without' names '{name}', which the base world does not have")));
            };
            objects.remove(idx);
        }
        let mut names: HashSet<String> = objects.iter().map(|o| o.name.clone()).collect();
        objects.reserve(file.objects.len());
        for object in file.objects {
            if object.name.eq_ignore_ascii_case("world") {
                let problem =
                    "'world' is the frame everything is placed in (the traces' /tf root); name the object otherwise";
                return Err(WorldError::BadValue { object: object.name, problem: problem.to_string() });
            }
            if !names.insert(object.name.clone()) {
                return Err(WorldError::DuplicateName(object.name));
            }
            objects.push(object_model(object, dir)?);
        }
        // Frames are named across the world, apart from its objects (the traces' /tf has both).
        let mut frames: Vec<(&str, &str)> = Vec::new();
        for object in &objects {
            for (name, _) in &object.frames {
                let clash = frames
                    .iter()
                    .find(|(other, _)| other.eq_ignore_ascii_case(name))
                    .map(|(_, on)| format!("two frames are named '{name}' (the other is on '{on}')"))
                    .or_else(|| {
                        objects
                            .iter()
                            .any(|o| o.name.eq_ignore_ascii_case(name))
                            .then(|| format!("frame '{name}' has the name of an object"))
                    });
                if let Some(problem) = clash {
                    return Err(WorldError::BadValue { object: object.name.clone(), problem });
                }
                frames.push((name, &object.name));
            }
        }
        if !file.without.is_empty() && faults.iter().any(|f| matches!(f, Fault::Push { .. })) {
            // A base world's push names its object by index.
            return Err(WorldError::Parse("'without' cannot be used on a base world that pushes objects".into()));
        }
        for (i, fault) in file.faults.into_iter().enumerate() {
            faults.push(fault_model(i, fault, &objects)?);
        }
        Ok(World { name: file.name, source: text.to_string(), objects, vision, faults })
    }

    /// The object with this name (case-insensitive, as AML names are).
    pub fn object(&self, name: &str) -> Option<&WorldObject> {
        self.objects.iter().find(|o| o.name.eq_ignore_ascii_case(name))
    }
}

/// Numbers as a world file writes them: `<1.0E12, 0.0, 0.0>`.
fn reals(values: &[f64]) -> String {
    format!("<{}>", values.iter().map(|v| format_real(*v)).collect::<Vec<_>>().join(", "))
}

/// The largest length the physics holds, in inches (see [`MAX_LENGTH_M`]).
const MAX_LENGTH_IN: f64 = MAX_LENGTH_M / M_PER_IN;

fn object_model(object: ObjectFile, dir: &Path) -> Result<WorldObject, WorldError> {
    let bad = |problem: String| WorldError::BadValue { object: object.name.clone(), problem };
    let all_finite = |values: &[f64]| values.iter().all(|v| v.is_finite());
    if !all_finite(&object.position_in) || !all_finite(&object.rotation_deg) {
        return Err(bad("the position and rotation must be finite numbers".to_string()));
    }
    let far = |values: &[f64]| values.iter().any(|v| v.abs() > MAX_LENGTH_IN);
    if far(&object.position_in) {
        let message = format!(
            "the position {} is beyond {MAX_LENGTH_IN} in, which the physics holds",
            reals(&object.position_in)
        );
        return Err(bad(message));
    }
    if !(object.friction.is_finite() && object.friction >= 0.0) {
        return Err(bad(format!("friction must be 0 or more, found {}", object.friction)));
    }
    let mass_kg = match (object.fixed, object.mass_kg) {
        (true, None) => 0.0,
        (true, Some(_)) => return Err(bad("a fixed object has no mass_kg".to_string())),
        (false, Some(m)) if m.is_finite() && m > 0.0 => m,
        (false, Some(m)) => return Err(bad(format!("mass_kg must be above 0, found {m}"))),
        (false, None) => return Err(bad("a free object needs mass_kg".to_string())),
    };
    if object.shapes.is_empty() {
        return Err(bad("it has no shapes".to_string()));
    }
    let positive = |what: &str, v: f64| {
        if !(v.is_finite() && v > 0.0) {
            Err(bad(format!("{what} must be above 0, found {v}")))
        } else if !holdable_size(v * M_PER_IN) {
            let (low, high) = (MIN_SIZE_M / M_PER_IN, MAX_LENGTH_IN);
            Err(bad(format!(
                "{what} must be from {low} to {high} in (what the physics holds), found {}",
                format_real(v)
            )))
        } else {
            Ok(v * M_PER_IN)
        }
    };
    let mut shapes = Vec::with_capacity(object.shapes.len());
    for shape in &object.shapes {
        let (offset, rotation, shape) = match shape {
            ShapeFile::Box { size_in, offset_in, rotation_deg } => {
                let [x, y, z] = *size_in;
                let size = Vector3::new(positive("size_in", x)?, positive("size_in", y)?, positive("size_in", z)?);
                (*offset_in, *rotation_deg, Shape::Box { size })
            }
            ShapeFile::Cylinder { radius_in, length_in, offset_in, rotation_deg } => (
                *offset_in,
                *rotation_deg,
                Shape::Cylinder {
                    radius: positive("radius_in", *radius_in)?,
                    length: positive("length_in", *length_in)?,
                },
            ),
            ShapeFile::Sphere { radius_in, offset_in } => {
                (*offset_in, [0.0; 3], Shape::Sphere { radius: positive("radius_in", *radius_in)? })
            }
            ShapeFile::Mesh { file, scale, offset_in, rotation_deg } => {
                if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
                    return Err(bad(format!("the mesh scale must be above 0, found {scale:?}")));
                }
                let path: PathBuf = dir.join(file);
                if !path.is_file() {
                    return Err(bad(format!("the mesh file '{file}' (relative to the world file) does not exist")));
                }
                let mesh = crate::mesh::load(&path, &Vector3::from(*scale), M_PER_IN)
                    .map_err(|problem| bad(format!("mesh '{file}': {problem}")))?;
                if let Some(reach) = mesh.vertices.iter().map(|p| p.coords.amax()).reduce(f64::max)
                    && reach > MAX_LENGTH_M
                {
                    let reach_in = format_real(reach / M_PER_IN);
                    return Err(bad(format!(
                        "mesh '{file}' reaches {reach_in} in from its origin; the physics holds {MAX_LENGTH_IN} in"
                    )));
                }
                (*offset_in, *rotation_deg, Shape::Mesh { path, mesh: std::sync::Arc::new(mesh) })
            }
        };
        if !all_finite(&offset) || !all_finite(&rotation) {
            return Err(bad("a shape's offset and rotation must be finite numbers".to_string()));
        }
        if far(&offset) {
            let offset = reals(&offset);
            return Err(bad(format!(
                "a shape's offset {offset} is beyond {MAX_LENGTH_IN} in, which the physics holds"
            )));
        }
        shapes.push((pose_in_deg(offset, rotation), shape));
    }
    let mut frames = Vec::with_capacity(object.frames.len());
    for frame in &object.frames {
        let name = frame.name.trim();
        if name.is_empty() {
            return Err(bad("a frame needs a name".to_string()));
        }
        if ["HAND", "TOOL"].iter().any(|n| n.eq_ignore_ascii_case(name)) {
            return Err(bad(format!("a frame cannot be named '{name}', which names the robot's own")));
        }
        if !all_finite(&frame.position_in) || !all_finite(&frame.rotation_deg) {
            return Err(bad(format!("frame '{name}': its position and rotation must be finite numbers")));
        }
        if far(&frame.position_in) {
            let position = reals(&frame.position_in);
            return Err(bad(format!(
                "frame '{name}': {position} is beyond {MAX_LENGTH_IN} in, which the physics holds"
            )));
        }
        frames.push((name.to_string(), pose_in_deg(frame.position_in, frame.rotation_deg)));
    }
    Ok(WorldObject {
        frames,
        name: object.name.clone(),
        fixed: object.fixed,
        mass_kg,
        friction: object.friction,
        world_pose: pose_in_deg(object.position_in, object.rotation_deg),
        shapes,
    })
}
