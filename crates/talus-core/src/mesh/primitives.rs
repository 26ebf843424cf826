//! Meshes built in code: an axis-aligned box, an L-shaped prism and the icosphere (an icosahedron subdivided and
//! projected onto a sphere), closed and outward-oriented, for scenes built in Rust and for tests.

use super::TriMesh;
use crate::{Real, Vec3};
use std::collections::HashMap;

/// The box [0, a] × [0, b] × [0, c]: 8 corners (bit 0 of the index is x, bit 1 y, bit 2 z), 12
/// triangles, counter-clockwise seen from outside.
pub fn cuboid(a: Real, b: Real, c: Real) -> TriMesh {
    let vertices = (0..8)
        .map(|k| {
            Vec3::new(
                a * (k & 1) as Real,
                b * ((k >> 1) & 1) as Real,
                c * ((k >> 2) & 1) as Real,
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriMesh { vertices, triangles }
}

/// The square [−h, h]² of the plane y = 0 (normal +y) cut into n × n cells of two triangles,
/// each cell's diagonal chosen by `diag(i, k)`.
pub fn flat_grid(h: Real, n: usize, diag: impl Fn(usize, usize) -> bool) -> TriMesh {
    let step = 2.0 * h / n as Real;
    let mut vertices = Vec::new();
    for k in 0..=n {
        for i in 0..=n {
            vertices.push(Vec3::new(-h + i as Real * step, 0.0, -h + k as Real * step));
        }
    }
    let at = |i: usize, k: usize| (k * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    for k in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k + 1));
            // counter-clockwise seen from +y: a, d, c then a, c, b
            if diag(i, k) {
                triangles.extend([[a, d, c], [a, c, b]]);
            } else {
                triangles.extend([[a, d, b], [b, d, c]]);
            }
        }
    }
    TriMesh { vertices, triangles }
}

/// The L-shaped prism [0, 2]×[0, 1]×[0, dz] ∪ [0, 1]×[1, 2]×[0, dz] (not convex: its inner
/// edge x = y = 1 folds inward): 12 corners, the outline counter-clockwise at z = 0 (indices 0
/// to 5) and at z = dz (6 to 11), 20 triangles, outward.
pub fn l_prism(dz: Real) -> TriMesh {
    let outline = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)];
    let mut vertices = Vec::new();
    for z in [0.0, dz] {
        for (x, y) in outline {
            vertices.push(Vec3::new(x, y, z));
        }
    }
    let mut triangles = Vec::new();
    for f in 1..5u32 {
        triangles.push([0, f + 1, f]); // bottom, seen from −z
        triangles.push([6, 6 + f, 6 + f + 1]); // top
    }
    for i in 0..6u32 {
        let j = (i + 1) % 6;
        triangles.push([i, j, 6 + j]);
        triangles.push([i, 6 + j, 6 + i]);
    }
    TriMesh { vertices, triangles }
}

/// The U-shaped prism of outline (0,0) (3,0) (3,3) (2,3) (2,1) (1,1) (1,3) (0,3) (two prongs
/// [0, 1]×[1, 3] and [2, 3]×[1, 3] on the base [0, 3]×[0, 1]), `dz` deep: 16 corners, the
/// outline at z = 0 (indices 0 to 7) and at z = dz (8 to 15), 28 triangles, outward.
pub fn u_prism(dz: Real) -> TriMesh {
    let outline = [
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 3.0),
        (2.0, 3.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ];
    let n = outline.len() as u32;
    let mut vertices = Vec::new();
    for z in [0.0, dz] {
        for (x, y) in outline {
            vertices.push(Vec3::new(x, y, z));
        }
    }
    // the outline's ear triangulation, bottom (seen from −z) and top
    let ears = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [0, 4, 5], [0, 5, 7], [5, 6, 7]];
    let mut triangles = Vec::new();
    for [a, b, c] in ears {
        triangles.push([a, c, b]);
        triangles.push([n + a, n + b, n + c]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([i, j, n + j]);
        triangles.push([i, n + j, n + i]);
    }
    TriMesh { vertices, triangles }
}

/// The icosahedron subdivided `k` times (20·4^k triangles), every vertex on the sphere of radius
/// `r` about the origin. Its corners are (0, ±1, ±φ) and their cyclic permutations, normalised:
/// the coordinate axes are 2-fold symmetry axes and the coordinate planes mirror planes, which
/// subdivision keeps.
pub fn icosphere(k: u32, r: Real) -> TriMesh {
    let phi = 0.5 * (1.0 + (5.0 as Real).sqrt());
    let mut v = Vec::new();
    for s1 in [-1.0, 1.0] {
        for s2 in [-1.0, 1.0] {
            v.push(Vec3::new(0.0, s1, s2 * phi));
            v.push(Vec3::new(s1, s2 * phi, 0.0));
            v.push(Vec3::new(s2 * phi, 0.0, s1));
        }
    }
    // faces: the triples of mutually adjacent corners (edge length 2)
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
    // outward: the origin is inside, behind every face
    let triangles = tris
        .into_iter()
        .map(|[a, b, c]| {
            let (pa, pb, pc) = (v[a as usize], v[b as usize], v[c as usize]);
            if (pb - pa).cross(pc - pa).dot(pa) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    TriMesh { vertices: v, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::mass_properties;

    #[test]
    fn volumes_and_closure() {
        let b = mass_properties(&cuboid(1.0, 2.0, 3.0));
        assert!((b.volume - 6.0).abs() < 1e-12);
        let l = mass_properties(&l_prism(0.5));
        assert!((l.volume - 1.5).abs() < 1e-12);
        for k in 0..4 {
            let m = icosphere(k, 2.0);
            assert_eq!(m.triangles.len(), 20 * 4usize.pow(k));
            assert!(m.vertices.iter().all(|p| (p.length() - 2.0).abs() < 1e-12));
            let v = mass_properties(&m).volume;
            // below the sphere's, closer with each subdivision
            assert!(v > 0.0 && v < 4.0 / 3.0 * std::f64::consts::PI * 8.0);
        }
        let (coarse, fine) = (
            mass_properties(&icosphere(1, 1.0)).volume,
            mass_properties(&icosphere(3, 1.0)).volume,
        );
        assert!(fine > coarse);
    }
}
