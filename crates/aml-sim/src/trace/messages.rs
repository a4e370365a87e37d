//! The shapes of the trace's messages other than the per-tick ones, serialised with serde:
//! Foxglove's `FrameTransforms`, `SceneUpdate` and `Log`, `std_msgs/String`, and our
//! `aml.ProgramEvent`, `aml.MotionEvent` and `aml.MonitorEvent` (TRACE.md).

use crate::description::Shape;
use aml_core::robot::MonitorTest;
use nalgebra::Isometry3;
use serde::Serialize;

#[derive(Serialize)]
pub(super) struct Time {
    pub(super) sec: u64,
    pub(super) nsec: u64,
}

pub(super) fn time(ns: u64) -> Time {
    Time { sec: ns / 1_000_000_000, nsec: ns % 1_000_000_000 }
}

#[derive(Serialize)]
pub(super) struct Xyz {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) z: f64,
}

#[derive(Serialize)]
pub(super) struct Xyzw {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) z: f64,
    pub(super) w: f64,
}

#[derive(Serialize)]
pub(super) struct Transform<'a> {
    pub(super) timestamp: Time,
    pub(super) parent_frame_id: &'a str,
    pub(super) child_frame_id: &'a str,
    pub(super) translation: Xyz,
    pub(super) rotation: Xyzw,
}

pub(super) fn transform<'a>(ns: u64, child: &'a str, pose: &Isometry3<f64>) -> Transform<'a> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion().coords;
    Transform {
        timestamp: time(ns),
        parent_frame_id: "world",
        child_frame_id: child,
        translation: Xyz { x: t.x, y: t.y, z: t.z },
        rotation: Xyzw { x: q.x, y: q.y, z: q.z, w: q.w },
    }
}

#[derive(Serialize)]
pub(super) struct Transforms<'a> {
    pub(super) transforms: Vec<Transform<'a>>,
}

#[derive(Serialize)]
pub(super) struct Program<'a> {
    pub(super) event: &'static str,
    pub(super) file: &'a str,
    pub(super) line: u32,
    pub(super) column: u32,
    pub(super) text: &'a str,
    pub(super) depth: usize,
    pub(super) subr: &'a str,
    /// The `COBEGIN` branch that ran it (1, 2, ...); absent outside one.
    #[serde(skip_serializing_if = "is_zero")]
    pub(super) branch: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// A `/program` event of kind `error`: an uncaught runtime error, where it happened and the
/// calls it unwound (innermost first).
#[derive(Serialize)]
pub(super) struct ErrorEventJson<'a> {
    /// Where it happened, as a program event says where a statement is.
    #[serde(flatten)]
    pub(super) at: Program<'a>,
    pub(super) kind: &'a str,
    pub(super) message: &'a str,
    pub(super) stack: Vec<StackJson<'a>>,
}

/// One call an error unwound.
#[derive(Serialize)]
pub(super) struct StackJson<'a> {
    pub(super) subr: &'a str,
    pub(super) file: &'a str,
    pub(super) line: u32,
    pub(super) column: u32,
}

#[derive(Serialize)]
pub(super) struct ProfileJson {
    pub(super) speed: f64,
    pub(super) accel: f64,
    pub(super) decel: f64,
}

#[derive(Serialize)]
pub(super) struct MonitorJson<'a> {
    pub(super) sensors: Vec<&'a str>,
    pub(super) test: &'static str,
    pub(super) low: f64,
    pub(super) high: f64,
}

#[derive(Serialize, Default)]
pub(super) struct MotionJson<'a> {
    pub(super) event: &'static str,
    #[serde(rename = "move")]
    pub(super) number: u32,
    pub(super) joints: Vec<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) goals: Option<&'a [f64]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) start: Option<Vec<f64>>,
    /// The move's own profiles: none for the joints' defaults, one for every joint, or one
    /// per joint.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) profile: Option<Vec<ProfileJson>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) duration_asked_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) speed_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) monitors: Option<Vec<MonitorJson<'a>>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) reason: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) message: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) duration_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) end: Option<Vec<f64>>,
    /// A planned path's corners, flattened: one value per joint for each.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) via: Option<Vec<f64>>,
}

#[derive(Serialize)]
pub(super) struct MonitorTripJson<'a> {
    #[serde(rename = "move")]
    pub(super) number: u32,
    pub(super) monitor: usize,
    pub(super) sensor: &'a str,
    pub(super) value: f64,
    pub(super) test: &'static str,
    pub(super) low: f64,
    pub(super) high: f64,
    pub(super) time_s: f64,
    pub(super) positions: &'a [f64],
}

#[derive(Serialize)]
pub(super) struct LogJson<'a> {
    pub(super) timestamp: Time,
    pub(super) level: u8,
    pub(super) message: &'a str,
    pub(super) name: &'static str,
    pub(super) file: &'a str,
    pub(super) line: u32,
}

#[derive(Serialize)]
pub(super) struct StringJson<'a> {
    pub(super) data: &'a str,
}

pub(super) fn test_name(test: MonitorTest) -> &'static str {
    match test {
        MonitorTest::Outside => "outside",
        MonitorTest::Inside => "inside",
    }
}

/// Foxglove's log level INFO.
pub(super) const LOG_INFO: u8 = 2;
/// Foxglove's log level WARNING.
pub(super) const LOG_WARNING: u8 = 3;
/// Foxglove's log level ERROR.
pub(super) const LOG_ERROR: u8 = 4;

/// The workcell as Foxglove primitives, one entity per object in its own frame.
pub(super) fn scene_update(world: &crate::world::World, frames: &[String]) -> serde_json::Value {
    use serde_json::json;
    let entities: Vec<serde_json::Value> = world
        .objects
        .iter()
        .zip(frames)
        .map(|(object, frame)| {
            let color = if object.fixed {
                json!({"r": 0.62, "g": 0.64, "b": 0.68, "a": 1.0})
            } else {
                json!({"r": 0.95, "g": 0.55, "b": 0.15, "a": 1.0})
            };
            let (mut cubes, mut cylinders, mut spheres, mut triangles) = (vec![], vec![], vec![], vec![]);
            for (local, shape) in &object.shapes {
                let t = local.translation.vector;
                let q = local.rotation.quaternion().coords;
                let pose = json!({
                    "position": {"x": t.x, "y": t.y, "z": t.z},
                    "orientation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w},
                });
                match shape {
                    Shape::Box { size } => cubes.push(json!({
                        "pose": pose, "size": {"x": size.x, "y": size.y, "z": size.z}, "color": color,
                    })),
                    Shape::Cylinder { radius, length } => cylinders.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length},
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": color,
                    })),
                    Shape::Capsule { radius, length } => cylinders.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": length + 2.0 * radius},
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": color,
                    })),
                    Shape::Sphere { radius } => spheres.push(json!({
                        "pose": pose, "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 2.0 * radius}, "color": color,
                    })),
                    Shape::Mesh { mesh, .. } => {
                        let points: Vec<serde_json::Value> = mesh
                            .triangles
                            .iter()
                            .flat_map(|t| t.iter().map(|&i| mesh.vertices[i as usize]))
                            .map(|p| json!({"x": p.x, "y": p.y, "z": p.z}))
                            .collect();
                        triangles.push(json!({
                            "pose": pose, "points": points, "color": color, "colors": [], "indices": [],
                        }));
                    }
                }
            }
            json!({
                "timestamp": {"sec": 0, "nsec": 0},
                "frame_id": frame,
                "id": object.name,
                "lifetime": {"sec": 0, "nsec": 0},
                "frame_locked": true,
                "metadata": [
                    {"key": "fixed", "value": object.fixed.to_string()},
                    {"key": "mass_kg", "value": object.mass_kg.to_string()},
                ],
                "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": cylinders,
                "lines": [], "triangles": triangles, "texts": [], "models": [],
            })
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}
