//! Mesh files of any content load or fail with a message, never a panic: arbitrary bytes,
//! and damaged copies of good STL and OBJ files.

use aml_sim::mesh;
use nalgebra::Vector3;
use proptest::prelude::*;
use std::path::Path;

fn good(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("test_data/meshes").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn parse(bytes: &[u8], extension: &str) -> Result<mesh::MeshData, String> {
    mesh::parse(bytes, extension, &Vector3::new(1.0, 1.0, 1.0), 0.0254)
}

#[test]
fn the_test_meshes_load_with_their_sizes() {
    let cube = parse(&good("cube.stl"), "stl").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cube.triangles.len(), 12);
    let widest = cube.vertices.iter().map(|p| p.x.abs()).fold(0.0, f64::max);
    assert!((widest - 0.5 * 0.0254).abs() < 1e-9, "half width {widest} m");
    let tray = parse(&good("tray.obj"), "obj").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(tray.triangles.len(), 2 * (2 + 3 * 4));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), obj in any::<bool>()) {
        let _ = parse(&bytes, if obj { "obj" } else { "stl" });
    }

    #[test]
    fn damaged_good_files_never_panic(
        obj in any::<bool>(),
        cut in 0.0..1.0f64,
        flips in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 0..8),
    ) {
        let mut bytes = good(if obj { "tray.obj" } else { "cube.stl" });
        for (at, byte) in flips {
            let i = ((bytes.len() - 1) as f64 * at) as usize;
            bytes[i] = byte;
        }
        bytes.truncate((bytes.len() as f64 * cut) as usize);
        let _ = parse(&bytes, if obj { "obj" } else { "stl" });
    }

    #[test]
    fn binary_stl_with_any_header_never_panics(count in any::<u32>(), body in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut bytes = vec![0u8; 80];
        bytes.extend(count.to_le_bytes());
        bytes.extend(body);
        let _ = parse(&bytes, "stl");
    }
}
