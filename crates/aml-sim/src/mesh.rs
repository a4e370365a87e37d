//! Mesh files for collision shapes: STL (binary or ASCII, read with stl_io) and Wavefront OBJ
//! (read with tobj), loaded once when the robot or world is loaded and checked there, so a
//! bad mesh is an error naming its link or object before anything runs.
//!
//! How the simulator uses a mesh (see `physics.rs`): a fixed world object collides as the
//! triangle mesh itself, so it may be concave (a bin, a fixture); a free object and a robot
//! link collide as the mesh's convex hull, which is what rapier can give mass and resolve
//! contacts for robustly.

use nalgebra::{Point3, Vector3};
use std::path::Path;

/// The largest mesh file read (bytes). Collision meshes are small; a bigger file is most
/// likely a visual mesh named by mistake.
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// A loaded triangle mesh, scaled into metres.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshData {
    /// Vertex positions (m).
    pub vertices: Vec<Point3<f64>>,
    /// Triangles, as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// Loads the mesh at `path`: each vertex coordinate times `scale` times `metres_per_unit`
/// (1 for a URDF, whose meshes are in metres; 0.0254 for a world file, in inches). The error
/// says what is wrong with the file ("it ..."), for the caller to prefix with the element and
/// the file's name as its owner wrote it.
pub fn load(path: &Path, scale: &Vector3<f64>, metres_per_unit: f64) -> Result<MeshData, String> {
    let size = std::fs::metadata(path).map_err(|e| format!("cannot read it: {e}"))?.len();
    if size > MAX_MESH_BYTES {
        return Err(format!("it is {size} bytes, more than the {MAX_MESH_BYTES} a collision mesh may be"));
    }
    let bytes =
        crate::files::read_bytes(path, crate::files::FileKind::Mesh).map_err(|e| format!("cannot read it: {e}"))?;
    let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    parse(&bytes, &extension, scale, metres_per_unit)
}

/// Reads mesh file contents of the format its `extension` (lower case, without the dot)
/// names; what [`load`] does once it has the bytes.
pub fn parse(bytes: &[u8], extension: &str, scale: &Vector3<f64>, metres_per_unit: f64) -> Result<MeshData, String> {
    let (raw, triangles) = match extension {
        "stl" => read_stl(bytes).map_err(|e| format!("it does not read as STL: {e}"))?,
        "obj" => read_obj(bytes).map_err(|e| format!("it does not read as OBJ: {e}"))?,
        other => {
            let what = if other.is_empty() { "no extension".to_string() } else { format!("the extension '.{other}'") };
            return Err(format!("it has {what}: meshes must be STL (.stl) or OBJ (.obj)"));
        }
    };
    let factor = scale * metres_per_unit;
    let vertices: Vec<Point3<f64>> = raw.iter().map(|p| Point3::from(p.component_mul(&factor))).collect();
    check(&vertices, &triangles).map_err(|problem| format!("it {problem}"))?;
    Ok(MeshData { vertices, triangles })
}

/// A file's vertices (in its own units) and triangles.
type RawMesh = (Vec<Vector3<f64>>, Vec<[u32; 3]>);

fn read_stl(bytes: &[u8]) -> Result<RawMesh, String> {
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| e.to_string())?;
    let vertices = mesh.vertices.iter().map(|v| Vector3::new(v.0[0], v.0[1], v.0[2]).cast::<f64>()).collect();
    let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| u32::try_from(i).unwrap_or(u32::MAX))).collect();
    Ok((vertices, triangles))
}

fn read_obj(bytes: &[u8]) -> Result<RawMesh, String> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // Materials do not matter for collision: the material library is not read.
    let (models, _) =
        tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, |_| Ok((Vec::new(), Default::default())))
            .map_err(|e| e.to_string())?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in &models {
        let base = u32::try_from(vertices.len()).map_err(|_| "too many vertices".to_string())?;
        let positions = &model.mesh.positions;
        vertices.extend(positions.chunks_exact(3).map(|p| Vector3::new(p[0], p[1], p[2]).cast::<f64>()));
        for t in model.mesh.indices.chunks_exact(3) {
            triangles.push([base.saturating_add(t[0]), base.saturating_add(t[1]), base.saturating_add(t[2])]);
        }
    }
    Ok((vertices, triangles))
}

/// A mesh the simulator can use: triangles, finite vertices, indices in range, and a volume
/// (not every point on one plane).
fn check(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> Result<(), String> {
    if triangles.is_empty() {
        return Err("has no triangles".to_string());
    }
    if let Some(p) = vertices.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(format!("has a vertex that is not a finite point: {p:?}"));
    }
    let n = vertices.len();
    if let Some(t) = triangles.iter().find(|t| t.iter().any(|&i| i as usize >= n)) {
        return Err(format!("has a triangle {t:?} naming a vertex it does not have ({n} vertices)"));
    }
    // Flat: every vertex within a hair of the plane of the first triangle with an area.
    let extent = vertices.iter().map(|p| p.coords.norm()).fold(0.0, f64::max).max(1e-9);
    let flat = triangles
        .iter()
        .map(|t| t.map(|i| vertices[i as usize]))
        .map(|[a, b, c]| (a, (b - a).cross(&(c - a))))
        .find(|(_, normal)| normal.norm() > 1e-12 * extent * extent)
        .is_none_or(|(origin, normal)| {
            let unit = normal.normalize();
            vertices.iter().all(|p| (p - origin).dot(&unit).abs() <= 1e-9 * extent)
        });
    if flat {
        return Err("is flat: a collision mesh needs a volume".to_string());
    }
    Ok(())
}
