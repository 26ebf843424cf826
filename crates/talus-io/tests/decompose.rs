//! The convex decomposition of the scanned grains of `shapes/` (Alumina, Rock) and of the
//! convex shapes: the parts' volumes sum to the mesh's volume, and no two parts overlap
//! (talus_core::mesh::decompose). Prints the parts and the time taken.

use std::path::PathBuf;
use talus_core::geometry::convex::{overlap_convex, ClipScratch};
use talus_core::mesh::decompose::decompose;
use talus_core::mesh::mass::mass_properties;
use talus_core::{Quat, Vec3};

fn shape(name: &str) -> talus_core::mesh::TriMesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shapes")
        .join(format!("{name}.stl"));
    talus_io::stl::read_mesh_file(&p, 1.0, "scale").unwrap().mesh
}

#[test]
fn scanned_grains_split_into_disjoint_convex_parts_of_their_volume() {
    for name in ["icosahedron", "icoSphere", "polyhedron", "Alumina", "Rock"] {
        let mesh = shape(name);
        let t = std::time::Instant::now();
        let d = decompose(&mesh).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let want = mass_properties(&mesh).volume;
        let total: f64 = d.volumes.iter().sum();
        let faces: usize = d.parts.iter().map(|p| p.faces.len()).sum();
        let sc = &mut ClipScratch::default();
        let mut worst: f64 = 0.0;
        for i in 0..d.parts.len() {
            for j in i + 1..d.parts.len() {
                if let Some(o) = overlap_convex(&d.parts[i], &d.parts[j], Quat::IDENTITY, Vec3::ZERO, sc) {
                    worst = worst.max(o.volume / want);
                }
            }
        }
        println!(
            "{name:12} {:5} triangles: {:4} parts ({:.1} faces each), volume {:+.2e} relative, dropped {:.1e}, \
             largest overlap of two parts {worst:.1e}, {secs:.3} s",
            mesh.triangles.len(),
            d.parts.len(),
            faces as f64 / d.parts.len() as f64,
            total / want - 1.0,
            d.dropped_volume / want
        );
        assert!((total / want - 1.0).abs() < 1e-9, "{name}: {total} against {want}");
        assert!(worst < 1e-9, "{name}: parts overlap by {worst}");
    }
}
