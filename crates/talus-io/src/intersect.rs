//! Self-intersection check of a closed triangle mesh: two triangles that share no vertex must
//! not cross. A surface that crosses itself bounds no solid: its volume, centre of mass and
//! inertia (divergence theorem) count the overlap twice or cancel it, so the STL reader
//! refuses it and says where.
//!
//! Candidate pairs come from a uniform grid over the triangles' bounding boxes; each pair is
//! tested once (in the cell holding the lower corner of the overlap of their boxes). Pairs
//! sharing a vertex are skipped, and so are coplanar pairs. Two triangles cross when their
//! segments on the line where their planes meet overlap by more than 1e-9 of the mesh size.

use std::collections::HashMap;
use talus_core::mesh::TriMesh;
use talus_core::Vec3;

/// Two triangles (indices into the mesh's triangles) that cross, and a point on the crossing.
#[derive(Clone, Debug, PartialEq)]
pub struct Crossing {
    /// The triangle pair, lower index first.
    pub triangles: (usize, usize),
    /// A point where they cross.
    pub point: Vec3,
}

/// Most cells one triangle is entered into; a larger triangle is tested against every other.
const MAX_CELLS: i64 = 512;

/// The first crossing found, or `None` for a surface that does not cross itself.
pub fn self_intersection(mesh: &TriMesh) -> Option<Crossing> {
    let n = mesh.triangles.len();
    if n < 4 {
        return None;
    }
    let boxes: Vec<(Vec3, Vec3)> = (0..n)
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    let (lo, hi) = mesh.bounds();
    let size = (hi - lo).length();
    if !(size > 0.0 && size.is_finite()) {
        return None;
    }
    let tol = 1e-9 * size;
    let mean_extent = boxes.iter().map(|(a, b)| (*b - *a).max_element()).sum::<f64>() / n as f64;
    let h = (2.0 * mean_extent).max(size * 1e-6);
    let cell = |p: Vec3| -> [i64; 3] {
        let q = ((p - lo) / h).floor();
        [q.x as i64, q.y as i64, q.z as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut large = Vec::new();
    for (t, (a, b)) in boxes.iter().enumerate() {
        let (c0, c1) = (cell(*a), cell(*b));
        let count = (0..3).map(|k| c1[k] - c0[k] + 1).product::<i64>();
        if count > MAX_CELLS {
            large.push(t);
            continue;
        }
        for x in c0[0]..=c1[0] {
            for y in c0[1]..=c1[1] {
                for z in c0[2]..=c1[2] {
                    grid.entry([x, y, z]).or_default().push(t as u32);
                }
            }
        }
    }
    let overlap = |i: usize, j: usize| {
        let (a, b) = (boxes[i], boxes[j]);
        a.0.cmple(b.1 + Vec3::splat(tol)).all() && b.0.cmple(a.1 + Vec3::splat(tol)).all()
    };
    let test = |i: usize, j: usize| -> Option<Crossing> {
        let (ti, tj) = (mesh.triangles[i], mesh.triangles[j]);
        if ti.iter().any(|v| tj.contains(v)) || !overlap(i, j) {
            return None;
        }
        crossing(mesh.corners(i), mesh.corners(j), tol).map(|point| Crossing {
            triangles: (i.min(j), i.max(j)),
            point,
        })
    };
    // deterministic order: cells sorted
    let mut keys: Vec<&[i64; 3]> = grid.keys().collect();
    keys.sort_unstable();
    for key in keys {
        let list = &grid[key];
        for (k, &i) in list.iter().enumerate() {
            for &j in &list[k + 1..] {
                let (i, j) = (i as usize, j as usize);
                // the pair is tested in one cell only: the one holding the lower corner of the
                // overlap of their boxes (a cell both were entered into)
                if cell(boxes[i].0.max(boxes[j].0)) != *key {
                    continue;
                }
                if let Some(x) = test(i, j) {
                    return Some(x);
                }
            }
        }
    }
    for &i in &large {
        for j in 0..n {
            if j != i && (!large.contains(&j) || j > i) {
                if let Some(x) = test(i, j) {
                    return Some(x);
                }
            }
        }
    }
    None
}

/// The segment (its ends along `dir`, and its points) where triangle `t` meets the plane
/// `n·x = d`, or `None` when it lies on one side.
fn segment(t: [Vec3; 3], n: Vec3, d: f64, eps: f64, dir: Vec3) -> Option<(f64, f64, Vec3)> {
    let s = t.map(|p| n.dot(p) - d);
    let side = s.map(|x| {
        if x > eps {
            1
        } else if x < -eps {
            -1
        } else {
            0
        }
    });
    if side.iter().all(|&x| x == 1) || side.iter().all(|&x| x == -1) || side.iter().all(|&x| x == 0) {
        return None;
    }
    let mut pts = Vec::with_capacity(3);
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        if side[a] == 0 {
            pts.push(t[a]);
        }
        if side[a] * side[b] < 0 {
            pts.push(t[a] + (t[b] - t[a]) * (s[a] / (s[a] - s[b])));
        }
    }
    let proj: Vec<f64> = pts.iter().map(|p| dir.dot(*p)).collect();
    let lo = proj.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mid = pts.iter().copied().sum::<Vec3>() / pts.len() as f64;
    Some((lo, hi, mid))
}

/// Whether triangles `a` and `b` (no shared vertex) cross by more than `tol`; a point on the
/// crossing.
fn crossing(a: [Vec3; 3], b: [Vec3; 3], tol: f64) -> Option<Vec3> {
    let na = (a[1] - a[0]).cross(a[2] - a[0]);
    let nb = (b[1] - b[0]).cross(b[2] - b[0]);
    let (la, lb) = (na.length(), nb.length());
    if la == 0.0 || lb == 0.0 {
        return None;
    }
    let (na, nb) = (na / la, nb / lb);
    let dir = na.cross(nb);
    if dir.length() < 1e-9 {
        return None; // parallel or coplanar
    }
    let dir = dir.normalize();
    let eps = tol * 1e-3;
    let (a0, a1, am) = segment(a, nb, nb.dot(b[0]), eps, dir)?;
    let (b0, b1, bm) = segment(b, na, na.dot(a[0]), eps, dir)?;
    (a0.max(b0) < a1.min(b1) - tol).then(|| 0.5 * (am + bm))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(offset: Vec3, s: f64, base: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let m = talus_core::mesh::primitives::cuboid(s, s, s).map(|v| offset + v);
        (m.vertices, m.triangles.iter().map(|t| t.map(|k| k + base)).collect())
    }

    #[test]
    fn a_cube_is_clean_and_two_overlapping_cubes_cross() {
        let (v, t) = cube(Vec3::ZERO, 1.0, 0);
        let m = TriMesh {
            vertices: v.clone(),
            triangles: t.clone(),
        };
        assert_eq!(self_intersection(&m), None);
        // two cubes, apart and then overlapping
        let (v2, t2) = cube(Vec3::splat(2.0), 1.0, 8);
        let apart = TriMesh {
            vertices: [v.clone(), v2].concat(),
            triangles: [t.clone(), t2].concat(),
        };
        assert_eq!(self_intersection(&apart), None);
        let (v3, t3) = cube(Vec3::splat(0.5), 1.0, 8);
        let crossing = TriMesh {
            vertices: [v, v3].concat(),
            triangles: [t, t3].concat(),
        };
        let x = self_intersection(&crossing).expect("the cubes cross");
        assert!(
            x.point.cmpge(Vec3::splat(0.5)).all() && x.point.cmple(Vec3::splat(1.0)).all(),
            "{x:?}"
        );
    }

    #[test]
    fn a_vertex_pushed_through_the_opposite_face_crosses() {
        let (mut v, t) = cube(Vec3::ZERO, 1.0, 0);
        v[7] = Vec3::new(0.5, 0.5, -0.5); // the corner (1,1,1) pushed through the face z = 0
        let m = TriMesh {
            vertices: v,
            triangles: t,
        };
        assert!(self_intersection(&m).is_some());
    }
}
