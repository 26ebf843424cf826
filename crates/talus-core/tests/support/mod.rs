//! Test support shared by the integration tests: meshes built in code (no files), and the
//! report helpers. Each test file includes it with `mod support;` and uses what it needs.
#![allow(dead_code)]

use talus_core::mesh::TriMesh;
use talus_core::Vec3;

/// Turns every triangle of a star-shaped (about the origin) mesh outward.
pub fn outward(vertices: Vec<Vec3>, tris: Vec<[u32; 3]>) -> TriMesh {
    let triangles = tris
        .into_iter()
        .map(|[a, b, c]| {
            let (pa, pb, pc) = (vertices[a as usize], vertices[b as usize], vertices[c as usize]);
            if (pb - pa).cross(pc - pa).dot(pa + pb + pc) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    TriMesh { vertices, triangles }
}

/// Axis-aligned cube of side `a` centred at the origin (12 triangles).
pub fn cube_mesh(a: f64) -> TriMesh {
    let h = 0.5 * a;
    let vertices: Vec<Vec3> = (0..8)
        .map(|k| {
            let s = |bit: u32| if k & (1 << bit) == 0 { -h } else { h };
            Vec3::new(s(0), s(1), s(2))
        })
        .collect();
    let mut tris = Vec::new();
    for axis in 0..3u32 {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2u32 {
            // corners of the face in cyclic order in the (u, w) plane
            let idx = |cu: u32, cw: u32| (side << axis) | (cu << u) | (cw << w);
            let q = [idx(0, 0), idx(1, 0), idx(1, 1), idx(0, 1)];
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
        }
    }
    outward(vertices, tris)
}

/// Icosahedron subdivided `k` times (20·4^k faces), vertices on the sphere of radius `r`.
pub use talus_core::mesh::primitives::icosphere;
