//! An exact decomposition of a closed triangle mesh into disjoint convex parts, made once per
//! shape: the ground for the contact geometry of non-convex bodies (the overlap of two bodies is
//! the sum over pairs of their parts, each pair an exact convex clip).
//!
//! Method: a binary space partition whose splitting planes are the mesh's own face planes (an
//! *autopartition*, Paterson & Yao 1990). A cell starts as the mesh's bounding box with every
//! triangle in it; a cell that still holds pieces of the surface is split by the plane of one of
//! them (of the first 16 distinct planes it holds, the one that cuts the fewest other pieces),
//! which removes every piece lying in that plane; a cell that holds none is wholly inside or
//! wholly outside the solid, told apart by the mesh's winding number at an interior point
//! (Jacobson et al. 2013: the sum of the triangles' solid angles over 4π, 1 inside a closed
//! outward mesh, 0 outside, continuous away from the surface). The inside cells are the parts.
//! Each split removes at least one plane, so the tree is at most as deep as the mesh has planes.
//! Cells are convex polyhedra held as face loops and cut exactly (to [`TOLERANCE`] × the mesh's
//! size, where points count as on a plane); parts thinner than that (slivers of nearly coplanar
//! faces) are dropped, and their volume is reported.

use crate::geometry::convex::ConvexPolyhedron;
use crate::mesh::mass::mass_properties;
use crate::mesh::TriMesh;
use crate::{Real, Vec3};

/// Points closer than this × the mesh's bounding radius to a plane count as on it.
pub const TOLERANCE: Real = 1e-11;

/// The convex parts of a mesh.
#[derive(Clone, Debug)]
pub struct ConvexParts {
    /// The parts, in the mesh's frame.
    pub parts: Vec<ConvexPolyhedron>,
    /// Each part's volume.
    pub volumes: Vec<Real>,
    /// The volume of the inside cells too thin to make a part of (dropped).
    pub dropped_volume: Real,
}

/// A plane n·x = d with unit n.
#[derive(Clone, Copy, Debug)]
struct Plane {
    n: Vec3,
    d: Real,
}

/// A piece of the mesh's surface: a convex polygon in the plane `plane` (an index into the
/// table of the mesh's distinct planes).
#[derive(Clone, Debug)]
struct Piece {
    poly: Vec<Vec3>,
    plane: usize,
}

/// A convex cell: its face loops (each counter-clockwise seen from outside).
type Cell = Vec<Vec<Vec3>>;

/// Splits the closed, outward-oriented mesh `mesh` into disjoint convex parts whose union is
/// the solid. `Err` when the mesh is empty or a part cannot be made a convex polyhedron.
pub fn decompose(mesh: &TriMesh) -> Result<ConvexParts, String> {
    if mesh.triangles.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let (lo, hi) = mesh.vertices.iter().fold(
        (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY)),
        |(l, h), v| (l.min(*v), h.max(*v)),
    );
    let size = 0.5 * (hi - lo).length();
    let eps = TOLERANCE * size;
    // the distinct planes of the triangles, and one piece per triangle
    let mut planes: Vec<Plane> = Vec::new();
    let mut pieces = Vec::with_capacity(mesh.triangles.len());
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let n = (b - a).cross(c - a);
        let len = n.length();
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        let n = n / len;
        let d = n.dot(a);
        let k = planes
            .iter()
            .position(|p| (p.n - n).length() < 1e-12 && (p.d - d).abs() <= eps)
            .unwrap_or_else(|| {
                planes.push(Plane { n, d });
                planes.len() - 1
            });
        pieces.push(Piece {
            poly: vec![a, b, c],
            plane: k,
        });
    }
    let (lo, hi) = (lo - Vec3::splat(0.01 * size), hi + Vec3::splat(0.01 * size));
    let mut stack: Vec<(Cell, Vec<Piece>)> = vec![(box_cell(lo, hi), pieces)];
    let mut out = ConvexParts {
        parts: Vec::new(),
        volumes: Vec::new(),
        dropped_volume: 0.0,
    };
    while let Some((cell, pieces)) = stack.pop() {
        if pieces.is_empty() {
            leaf(mesh, &cell, eps, &mut out)?;
            continue;
        }
        let violated = violated_planes(&pieces, &planes, eps);
        if violated.is_empty() {
            // every surface piece here lies behind every other's plane: the solid in this cell
            // is the cell behind all their planes, one convex part (checked by the winding
            // number at its centre; if that fails, the cell is split as any other)
            let mut c = cell.clone();
            let mut seen: Vec<usize> = Vec::new();
            for piece in &pieces {
                if !seen.contains(&piece.plane) {
                    seen.push(piece.plane);
                    c = cut_cell(&c, planes[piece.plane], eps);
                    if c.is_empty() {
                        break;
                    }
                }
            }
            let (before, dropped) = (out.parts.len(), out.dropped_volume);
            if !c.is_empty() {
                leaf(mesh, &c, eps, &mut out)?;
                if out.parts.len() > before || out.dropped_volume > dropped {
                    continue;
                }
            }
        }
        let split = choose(&pieces, &planes, &violated, eps);
        let p = planes[split];
        let (back, front) = (
            cut_cell(&cell, p, eps),
            cut_cell(&cell, Plane { n: -p.n, d: -p.d }, eps),
        );
        let (mut in_back, mut in_front) = (Vec::new(), Vec::new());
        for piece in pieces {
            if piece.plane == split {
                continue;
            }
            let s: Vec<Real> = piece.poly.iter().map(|x| p.n.dot(*x) - p.d).collect();
            if s.iter().all(|v| v.abs() <= eps) {
                // in the plane, facing the other way: on the cells' common face
                continue;
            }
            if s.iter().all(|&v| v <= eps) {
                in_back.push(piece);
            } else if s.iter().all(|&v| v >= -eps) {
                in_front.push(piece);
            } else {
                let (b, f) = split_polygon(&piece.poly, &s, eps);
                if b.len() >= 3 {
                    in_back.push(Piece {
                        poly: b,
                        plane: piece.plane,
                    });
                }
                if f.len() >= 3 {
                    in_front.push(Piece {
                        poly: f,
                        plane: piece.plane,
                    });
                }
            }
        }
        // in reverse, so that the back side (inside of the splitting face) is taken first
        if !front.is_empty() {
            stack.push((front, in_front));
        }
        if !back.is_empty() {
            stack.push((back, in_back));
        }
    }
    merge(&mut out, eps);
    Ok(out)
}

/// Joins parts whose union is convex, greedily, until no two can be joined: fewer, fatter
/// parts for the contact search. Two parts P and Q with coplanar faces of opposite normals (s
/// of P, s' of Q) have a convex union exactly when every corner of Q lies behind every plane of
/// P but s, and every corner of P behind every plane of Q but s' (to `eps`): the union is then
/// the intersection of those half-spaces. The joined part is the convex hull of both parts'
/// corners.
fn merge(out: &mut ConvexParts, eps: Real) {
    let behind_all = |p: &ConvexPolyhedron, skip: usize, q: &ConvexPolyhedron| {
        p.faces
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != skip)
            .all(|(_, f)| q.vertices.iter().all(|v| f.normal.dot(*v) - f.offset <= eps))
    };
    loop {
        let n = out.parts.len();
        let mut alive = vec![true; n];
        let mut joined = false;
        for i in 0..n {
            for k in i + 1..n {
                if !alive[i] || !alive[k] {
                    continue;
                }
                let (p, q) = (&out.parts[i], &out.parts[k]);
                if p.centre.distance(q.centre) > p.bounding_radius + q.bounding_radius + eps {
                    continue;
                }
                let shared = p.faces.iter().enumerate().find_map(|(a, fp)| {
                    q.faces
                        .iter()
                        .position(|fq| fp.normal.dot(fq.normal) < -1.0 + 1e-9 && (fp.offset + fq.offset).abs() <= eps)
                        .map(|b| (a, b))
                });
                let Some((a, b)) = shared else { continue };
                if !(behind_all(p, a, q) && behind_all(q, b, p)) {
                    continue;
                }
                let mut corners: Vec<Vec3> = p.vertices.iter().chain(&q.vertices).copied().collect();
                dedup(&mut corners, eps);
                let Ok(u) = ConvexPolyhedron::hull_of_points(&corners) else {
                    continue;
                };
                out.parts[i] = u;
                out.volumes[i] += out.volumes[k];
                alive[k] = false;
                joined = true;
            }
        }
        let mut k = 0;
        out.parts.retain(|_| {
            k += 1;
            alive[k - 1]
        });
        let mut k = 0;
        out.volumes.retain(|_| {
            k += 1;
            alive[k - 1]
        });
        if !joined {
            return;
        }
    }
}

/// The planes of `pieces` that some other piece reaches in front of (by more than `eps`): the
/// planes at the cell's inward folds. None: the pieces bound one convex region of the cell.
fn violated_planes(pieces: &[Piece], planes: &[Plane], eps: Real) -> Vec<usize> {
    let mut distinct: Vec<usize> = Vec::new();
    for p in pieces {
        if !distinct.contains(&p.plane) {
            distinct.push(p.plane);
        }
    }
    distinct
        .into_iter()
        .filter(|&k| {
            let pl = planes[k];
            pieces
                .iter()
                .any(|p| p.plane != k && p.poly.iter().any(|x| pl.n.dot(*x) - pl.d > eps))
        })
        .collect()
}

/// The splitting plane: of the first 16 distinct planes at inward folds (`violated`; of all
/// the pieces' planes when there are none), the one whose plane cuts the fewest other pieces
/// (ties: the first).
fn choose(pieces: &[Piece], planes: &[Plane], violated: &[usize], eps: Real) -> usize {
    let mut candidates: Vec<usize> = violated.iter().copied().take(64).collect();
    if candidates.is_empty() {
        for p in pieces {
            if !candidates.contains(&p.plane) {
                candidates.push(p.plane);
                if candidates.len() == 16 {
                    break;
                }
            }
        }
    }
    let cuts = |k: usize| {
        let pl = planes[k];
        pieces
            .iter()
            .filter(|p| {
                let s = p.poly.iter().map(|x| pl.n.dot(*x) - pl.d);
                let (mut below, mut above) = (false, false);
                for v in s {
                    below |= v < -eps;
                    above |= v > eps;
                }
                below && above
            })
            .count()
    };
    let mut best = (usize::MAX, candidates[0]);
    for &k in &candidates {
        let c = cuts(k);
        if c < best.0 {
            best = (c, k);
        }
    }
    best.1
}

/// The box [lo, hi] as face loops.
fn box_cell(lo: Vec3, hi: Vec3) -> Cell {
    let v = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ]
    .iter()
    .map(|f| f.iter().map(|&i| v(i)).collect())
    .collect()
}

/// Splits the convex polygon `poly` (signed distances `s`) into its parts behind and in front.
fn split_polygon(poly: &[Vec3], s: &[Real], eps: Real) -> (Vec<Vec3>, Vec<Vec3>) {
    let neg: Vec<Real> = s.iter().map(|v| -v).collect();
    (behind(poly, s, eps), behind(poly, &neg, eps))
}

/// The part of the convex polygon `poly` behind a plane, from its corners' signed distances
/// `s`: the corners with s ≤ `eps`, and a new corner where an edge crosses from beyond −`eps`
/// to beyond `eps` (or back).
pub(crate) fn behind(poly: &[Vec3], s: &[Real], eps: Real) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (sa, sb) = (s[i], s[(i + 1) % n]);
        if sa <= eps {
            out.push(a);
        }
        if (sa < -eps && sb > eps) || (sa > eps && sb < -eps) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    out
}

/// The part of the convex cell behind the plane p (n·x ≤ d), closed by the cap in the plane;
/// empty when nothing of the cell lies behind it (beyond the tolerance).
fn cut_cell(cell: &Cell, p: Plane, eps: Real) -> Cell {
    let mut out: Cell = Vec::with_capacity(cell.len() + 1);
    let mut cap: Vec<Vec3> = Vec::new();
    let mut any_behind = false;
    for face in cell {
        let s: Vec<Real> = face.iter().map(|x| p.n.dot(*x) - p.d).collect();
        any_behind |= s.iter().any(|&v| v < -eps);
        if s.iter().all(|&v| v <= eps) {
            out.push(face.clone());
            for (x, v) in face.iter().zip(&s) {
                if v.abs() <= eps {
                    cap.push(*x);
                }
            }
            continue;
        }
        if s.iter().all(|&v| v >= -eps) {
            for (x, v) in face.iter().zip(&s) {
                if v.abs() <= eps {
                    cap.push(*x);
                }
            }
            continue;
        }
        let (b, _) = split_polygon(face, &s, eps);
        for x in &b {
            if (p.n.dot(*x) - p.d).abs() <= eps {
                cap.push(*x);
            }
        }
        if b.len() >= 3 {
            out.push(b);
        }
    }
    if !any_behind {
        return Vec::new();
    }
    // the cap: the points in the plane, in order about their mean, counter-clockwise seen from
    // in front (its outward normal is n)
    dedup(&mut cap, eps);
    if cap.len() >= 3 {
        let c = cap.iter().copied().sum::<Vec3>() / cap.len() as Real;
        let u = (cap[0] - c).normalize_or_zero();
        let w = p.n.cross(u);
        cap.sort_by(|a, b| {
            let (da, db) = (*a - c, *b - c);
            da.dot(w).atan2(da.dot(u)).total_cmp(&db.dot(w).atan2(db.dot(u)))
        });
        out.push(cap);
    }
    out
}

/// Drops points within `eps` of an earlier one.
fn dedup(v: &mut Vec<Vec3>, eps: Real) {
    let mut kept: Vec<Vec3> = Vec::with_capacity(v.len());
    for x in v.iter() {
        if !kept.iter().any(|k| k.distance(*x) <= eps) {
            kept.push(*x);
        }
    }
    *v = kept;
}

/// A cell without surface: a part when it lies inside the mesh.
fn leaf(mesh: &TriMesh, cell: &Cell, eps: Real, out: &mut ConvexParts) -> Result<(), String> {
    let mut tri = TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for face in cell {
        let mut f = face.clone();
        dedup(&mut f, eps);
        if f.len() < 3 {
            continue;
        }
        let base = tri.vertices.len() as u32;
        tri.vertices.extend(&f);
        for k in 1..f.len() as u32 - 1 {
            tri.triangles.push([base, base + k, base + k + 1]);
        }
    }
    if tri.triangles.is_empty() {
        return Ok(());
    }
    // the cell's interior point: the mean of its corners (the cell is convex)
    let centre = tri.vertices.iter().copied().sum::<Vec3>() / tri.vertices.len() as Real;
    if winding_number(mesh, centre) < 0.5 {
        return Ok(());
    }
    let volume = mass_properties(&tri).volume;
    let merged = weld(&tri, eps);
    match ConvexPolyhedron::from_mesh(&merged) {
        Ok(p) if volume > 0.0 => {
            out.parts.push(p);
            out.volumes.push(volume);
        }
        _ => out.dropped_volume += volume.max(0.0),
    }
    Ok(())
}

/// The mesh with its corners welded where they coincide (within `eps`), triangles that lost an
/// area dropped.
fn weld(m: &TriMesh, eps: Real) -> TriMesh {
    let mut vertices: Vec<Vec3> = Vec::new();
    let index: Vec<u32> = m
        .vertices
        .iter()
        .map(|x| match vertices.iter().position(|k| k.distance(*x) <= eps) {
            Some(i) => i as u32,
            None => {
                vertices.push(*x);
                (vertices.len() - 1) as u32
            }
        })
        .collect();
    let triangles = m
        .triangles
        .iter()
        .map(|t| t.map(|i| index[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    TriMesh { vertices, triangles }
}

/// The winding number of the closed mesh about `p`: Σ of its triangles' solid angles seen from
/// p over 4π (Van Oosterom & Strackee 1983), 1 inside an outward mesh and 0 outside.
pub fn winding_number(mesh: &TriMesh, p: Vec3) -> Real {
    let mut sum = 0.0;
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t).map(|x| x - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        sum += 2.0 * num.atan2(den);
    }
    sum / (4.0 * std::f64::consts::PI)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::convex::{overlap_convex, ClipScratch};
    use crate::mesh::primitives::{cuboid, icosphere, l_prism};
    use crate::Quat;

    fn check(mesh: &TriMesh, min_parts: usize) -> ConvexParts {
        let d = decompose(mesh).unwrap();
        let want = mass_properties(mesh).volume;
        let total: Real = d.volumes.iter().sum();
        assert!(
            (total - want).abs() <= 1e-12 * want,
            "parts {total} against the mesh's {want} ({} parts, {} dropped)",
            d.parts.len(),
            d.dropped_volume
        );
        assert!(d.parts.len() >= min_parts, "{} parts", d.parts.len());
        // disjoint: no two parts overlap by more than round-off
        let sc = &mut ClipScratch::default();
        for i in 0..d.parts.len() {
            for j in i + 1..d.parts.len() {
                if let Some(o) = overlap_convex(&d.parts[i], &d.parts[j], Quat::IDENTITY, Vec3::ZERO, sc) {
                    assert!(o.volume <= 1e-12 * want, "parts {i} and {j} overlap by {}", o.volume);
                }
            }
        }
        d
    }

    #[test]
    fn a_convex_mesh_is_one_part_and_an_l_prism_two_or_more() {
        let d = check(&icosphere(1, 1.0), 1);
        assert_eq!(d.parts.len(), 1);
        let d = check(&cuboid(1.0, 2.0, 3.0), 1);
        assert_eq!(d.parts.len(), 1);
        check(&l_prism(0.5), 2);
    }

    #[test]
    fn a_u_shape_of_three_boxes_and_its_winding_number() {
        // a U: two prongs on a base, as one closed mesh (the boxes' union)
        let u = u_shape();
        assert!((winding_number(&u, Vec3::new(0.5, 0.5, 0.5)) - 1.0).abs() < 1e-12);
        assert!(winding_number(&u, Vec3::new(1.5, 2.0, 0.5)).abs() < 1e-12);
        check(&u, 3);
    }

    /// The U of outline (0,0) (3,0) (3,3) (2,3) (2,1) (1,1) (1,3) (0,3), 1 deep.
    pub(crate) fn u_shape() -> TriMesh {
        crate::mesh::primitives::u_prism(1.0)
    }
}
