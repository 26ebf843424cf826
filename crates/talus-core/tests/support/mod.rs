//! Test support shared by the integration tests: meshes built in code (no files), and the
//! report helpers. Each test file includes it with `mod support;` and uses what it needs.
#![allow(dead_code)]

use std::collections::HashMap;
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
/// Vertices (0, ±1, ±φ) and cyclic: the coordinate axes are 2-fold symmetry axes and the
/// coordinate planes mirror planes, which subdivision keeps.
pub fn icosphere(k: u32, r: f64) -> TriMesh {
    let phi = 0.5 * (1.0 + 5f64.sqrt());
    let mut v = Vec::new();
    for s1 in [-1.0, 1.0] {
        for s2 in [-1.0, 1.0] {
            v.push(Vec3::new(0.0, s1, s2 * phi));
            v.push(Vec3::new(s1, s2 * phi, 0.0));
            v.push(Vec3::new(s2 * phi, 0.0, s1));
        }
    }
    // faces: the triples of mutually adjacent vertices (edge length 2)
    let mut tris = Vec::new();
    let adj = |a: usize, b: usize| (v[a].distance(v[b]) - 2.0).abs() < 1e-9;
    for a in 0..12 {
        for b in a + 1..12 {
            for c in b + 1..12 {
                if adj(a, b) && adj(b, c) && adj(a, c) {
                    tris.push([a as u32, b as u32, c as u32]);
                }
            }
        }
    }
    assert_eq!(tris.len(), 20);
    let mut v: Vec<Vec3> = v.into_iter().map(|p| p.normalize() * r).collect();
    for _ in 0..k {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let mut m = |p: u32, q: u32| {
                *mid.entry((p.min(q), p.max(q))).or_insert_with(|| {
                    v.push((0.5 * (v[p as usize] + v[q as usize])).normalize() * r);
                    (v.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        tris = next;
    }
    outward(v, tris)
}
