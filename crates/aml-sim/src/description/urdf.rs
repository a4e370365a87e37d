//! Reading a URDF's parts: each link's collision shapes (meshes found beside the URDF or in
//! a ROS package) and inertia, poses, and the joints put in order from the root.

use super::*;

/// A URDF origin as a pose, refused unless finite.
pub(super) fn pose(element: &str, origin: &urdf_rs::Pose) -> Result<Isometry3<f64>, DescriptionError> {
    let [x, y, z] = origin.xyz.0;
    let [roll, pitch, yaw] = origin.rpy.0;
    for value in [x, y, z, roll, pitch, yaw] {
        finite(format!("{element} origin"), value)?;
    }
    // URDF rpy: fixed-axis roll about X, then pitch about Y, then yaw about Z.
    Ok(Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(roll, pitch, yaw)))
}

/// Where a URDF's mesh file is: a path relative to the URDF (or `file://` absolute), or a ROS
/// `package://NAME/rest`, looked for as `rest` and `NAME/rest` beside the URDF and in each
/// folder above it (a package checked out next to its URDF).
fn mesh_path(filename: &str, dir: &Path) -> Result<PathBuf, String> {
    if let Some(absolute) = filename.strip_prefix("file://") {
        return Ok(PathBuf::from(absolute));
    }
    let Some(in_package) = filename.strip_prefix("package://") else {
        return Ok(dir.join(filename));
    };
    let (package, rest) = in_package.split_once('/').unwrap_or((in_package, ""));
    let found = dir
        .ancestors()
        .flat_map(|folder| [folder.join(rest), folder.join(package).join(rest)])
        .find(|candidate| candidate.is_file());
    found.ok_or_else(|| {
        format!(
            "no file {rest} of package '{package}' in the URDF's folder or a folder above it (or give the mesh a path relative to the URDF)"
        )
    })
}

pub(super) fn link_model(link: &urdf_rs::Link, dir: &Path) -> Result<LinkModel, DescriptionError> {
    let element = format!("link '{}'", link.name);
    let mut collisions = Vec::new();
    for collision in &link.collision {
        let positive = |what: &str, v: f64| {
            let problem = if !(v.is_finite() && v > 0.0) {
                format!("must be above 0, found {v}")
            } else if !holdable_size(v) {
                let v = aml_core::value::format_real(v);
                format!("must be from {MIN_SIZE_M} to {MAX_LENGTH_M} m (what the physics holds), found {v}")
            } else {
                return Ok(v);
            };
            Err(DescriptionError::BadValue { element: format!("{element} collision {what}"), problem })
        };
        let shape = match &collision.geometry {
            urdf_rs::Geometry::Box { size } => {
                let [x, y, z] = size.0;
                Shape::Box {
                    size: Vector3::new(positive("box size", x)?, positive("box size", y)?, positive("box size", z)?),
                }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => {
                Shape::Cylinder { radius: positive("radius", *radius)?, length: positive("length", *length)? }
            }
            urdf_rs::Geometry::Capsule { radius, length } => {
                Shape::Capsule { radius: positive("radius", *radius)?, length: positive("length", *length)? }
            }
            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: positive("radius", *radius)? },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let scale = scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| Vector3::from(s.0));
                let bad = |problem: String| DescriptionError::BadValue {
                    element: format!("{element} collision mesh '{filename}'"),
                    problem,
                };
                if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
                    return Err(bad(format!("the scale must be above 0, found {:?}", scale.as_slice())));
                }
                let path = mesh_path(filename, dir).map_err(bad)?;
                let mesh = crate::mesh::load(&path, &scale, 1.0).map_err(bad)?;
                if let Some(far) = mesh.vertices.iter().map(|p| p.coords.amax()).reduce(f64::max)
                    && far > MAX_LENGTH_M
                {
                    let far = aml_core::value::format_real(far);
                    return Err(bad(format!("it reaches {far} m from its origin; the physics holds {MAX_LENGTH_M} m")));
                }
                Shape::Mesh { path, mesh: std::sync::Arc::new(mesh) }
            }
        };
        let at = pose(&element, &collision.origin)?;
        if at.translation.vector.amax() > MAX_LENGTH_M {
            return Err(DescriptionError::BadValue {
                element: format!("{element} collision origin"),
                problem: format!(
                    "is {} m from the link; the physics holds {MAX_LENGTH_M} m",
                    aml_core::value::format_real(at.translation.vector.amax())
                ),
            });
        }
        collisions.push((at, shape));
    }
    let inertial = &link.inertial;
    let mass = finite(format!("{element} mass"), inertial.mass.value)?;
    if mass < 0.0 {
        return Err(DescriptionError::BadValue {
            element: format!("{element} mass"),
            problem: format!("{mass} is negative"),
        });
    }
    let com = pose(&element, &inertial.origin)?.translation.vector;
    let i = &inertial.inertia;
    let diagonal = Vector3::new(
        finite(format!("{element} inertia"), i.ixx)?,
        finite(format!("{element} inertia"), i.iyy)?,
        finite(format!("{element} inertia"), i.izz)?,
    );
    Ok(LinkModel { name: link.name.clone(), collisions, mass, local_com: com, inertia_diagonal: diagonal })
}

/// Sorts joints so that every joint comes after the joint of its parent link.
pub(super) fn order_from_root(
    joints: Vec<JointModel>,
    root: usize,
    n_links: usize,
) -> Result<Vec<JointModel>, DescriptionError> {
    let mut reached = vec![false; n_links];
    reached[root] = true;
    let mut remaining = joints;
    let mut ordered = Vec::with_capacity(remaining.len());
    while !remaining.is_empty() {
        let before = remaining.len();
        let mut rest = Vec::new();
        for joint in remaining {
            if reached[joint.parent] {
                reached[joint.child] = true;
                ordered.push(joint);
            } else {
                rest.push(joint);
            }
        }
        if rest.len() == before {
            let names: Vec<String> = rest.iter().map(|j| j.name.clone()).collect();
            return Err(DescriptionError::NotATree(format!(
                "joints {} are not connected to the root",
                names.join(", ")
            )));
        }
        remaining = rest;
    }
    Ok(ordered)
}
