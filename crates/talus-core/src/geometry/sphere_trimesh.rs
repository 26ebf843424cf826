//! A sphere against a triangle mesh: the geometry of LIGGGHTS's mesh walls
//! (docs/sphere-physics.md §7.4), for wall meshes and for spheres touching mesh particles.
//!
//! Each triangle gives at most one contact, at the point of the triangle nearest the sphere's
//! centre: on its face, on one of its edges, or at a corner. A feature shared by several
//! triangles counts once: an edge between two coplanar triangles is inactive on both (the
//! faces on either side cover it), an edge between non-coplanar triangles is active on the one
//! with the larger index only, a boundary edge is active; a corner is active on the
//! largest-index triangle that holds it, and only where some edge there is active. A triangle
//! whose nearest point is on an inactive feature gives no contact. A sphere over the edge between two coplanar triangles may
//! see both faces within the classification tolerance; [`SurfaceMesh::contacts`] keeps the first.
//!
//! Differences from LIGGGHTS: the nearest point outside a face is the nearest of its three
//! edges, so an obtuse corner is resolved for every corner (LIGGGHTS effectively flags only node
//! 2 as obtuse); a node splitting a straight edge is a corner (LIGGGHTS reaches it as an edge
//! contact clamped to the node).

use crate::mesh::{EdgeSide, TriMesh};
use crate::{Real, Vec3};

/// Default coplanarity of two triangles: |n_a · n_b| above this (LIGGGHTS's `curvature`
/// default, an angle of about 0.26°).
pub const CURVATURE: Real = 1.0 - 1e-5;

/// Default classification tolerance [m] (LIGGGHTS's `precision`): a barycentric coordinate counts
/// as positive above −precision / (2 r_bound), r_bound the triangle's bounding radius.
pub const PRECISION: Real = 1e-8;

/// The part of a triangle a contact lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// The interior of the face.
    Face,
    /// Edge k, from corner k to corner k + 1.
    Edge(u8),
    /// Corner k.
    Corner(u8),
}

/// One contact of a sphere with a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriContact {
    /// The triangle's index.
    pub tri: u32,
    /// Where on it.
    pub feature: Feature,
    /// From the nearest surface point to the sphere's centre (§7.1's −d); its length is the
    /// centre's distance.
    pub dvec: Vec3,
    /// Overlap r − |dvec| ≥ 0.
    pub delta: Real,
}

/// A triangle mesh prepared once for sphere contacts: unit normals, coplanar neighbours, which
/// edges and corners are active.
#[derive(Clone, Debug)]
pub struct SurfaceMesh {
    /// Corner positions.
    pub nodes: Vec<Vec3>,
    /// Triangles (corner indices).
    pub tris: Vec<[u32; 3]>,
    /// Unit normal of each triangle (right-handed in its corner order).
    pub normal: Vec<Vec3>,
    /// The triangle across edge k (`u32::MAX` on a boundary edge).
    pub neighbour: Vec<[u32; 3]>,
    /// Whether edge k's neighbour is coplanar.
    pub coplanar: Vec<[bool; 3]>,
    /// Whether edge k, and corner k, count on this triangle.
    edge_active: Vec<[bool; 3]>,
    corner_active: Vec<[bool; 3]>,
    /// Barycentric tolerance of each triangle.
    tol: Vec<Real>,
    /// `flat_start[t]..flat_start[t + 1]` indexes `flat` for triangle t: the other triangles
    /// that share a corner with t and are coplanar with it (LIGGGHTS's coplanar node
    /// neighbours, which hand a contact's history on, §7.4 step 4), ascending.
    flat_start: Vec<u32>,
    flat: Vec<u32>,
    /// Triangles none of whose edges and corners count (inside a flat region): only their
    /// face can touch.
    interior: Vec<bool>,
    /// Per triangle: corner 0, the edges from it to corners 1 and 2, and the terms of the
    /// barycentric solve (computed once; the contact test reads one record).
    geo: Vec<TriGeo>,
}

/// A triangle's data for barycentric coordinates: corner `a`, edges `e0` = b − a and `e1` =
/// c − a, their dot products and the inverse of the Gram determinant. A copy in the wall list
/// lets the force stage stream it instead of gathering it from a large mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TriGeo {
    a: Vec3,
    e0: Vec3,
    e1: Vec3,
    /// The unit normal (zero without area).
    n: Vec3,
    d00: Real,
    d01: Real,
    d11: Real,
    inv_den: Real,
    /// The barycentric tolerance.
    tol: Real,
    /// None of the triangle's edges and corners count: only its face can touch.
    pub interior: bool,
}

impl TriGeo {
    /// The barycentric coordinates (of corners 1 and 2) of the projection of `x` on the
    /// triangle's plane, and `x` − corner 0.
    #[inline]
    fn barycentric(&self, x: Vec3) -> (Real, Real, Vec3) {
        let q = x - self.a;
        let (d20, d21) = (q.dot(self.e0), q.dot(self.e1));
        let l1 = (self.d11 * d20 - self.d01 * d21) * self.inv_den;
        let l2 = (self.d00 * d21 - self.d01 * d20) * self.inv_den;
        (l1, l2, q)
    }

    /// Corner 0 and the unit normal: the triangle's plane.
    #[inline]
    pub fn plane(&self) -> (Vec3, Vec3) {
        (self.a, self.n)
    }

    /// The foot of `x` on the triangle's plane (as [`Self::face_point`] computes it).
    #[inline]
    pub fn plane_point(&self, x: Vec3) -> Vec3 {
        x - self.n * (x - self.a).dot(self.n)
    }

    /// For a triangle inside a flat region: the foot of `x` on its face when it lies inside
    /// (the face contact point), else `None` (its edges and corners do not count).
    #[inline]
    pub fn face_point(&self, x: Vec3) -> Option<Vec3> {
        let n = self.n;
        let (l1, l2, q) = self.barycentric(x);
        let tol = self.tol;
        let inside = n != Vec3::ZERO && 1.0 - l1 - l2 > -tol && l1 > -tol && l2 > -tol;
        inside.then(|| x - n * q.dot(n))
    }
}

impl SurfaceMesh {
    /// Prepares `mesh` (open or closed; triangles without area never touch) with
    /// coplanarity `curvature` (cosine) and classification `precision` [m].
    pub fn new(mesh: &TriMesh, curvature: Real, precision: Real) -> Self {
        let nt = mesh.triangles.len();
        let normal: Vec<Vec3> = (0..nt)
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let sides = crate::mesh::edge_sides(&mesh.triangles);
        let mut neighbour = vec![[u32::MAX; 3]; nt];
        let mut edge_active = vec![[true; 3]; nt];
        let mut coplanar = vec![[false; 3]; nt];
        for group in sides.chunk_by(EdgeSide::same_edge) {
            // every triangle on this edge: the edge is active on the largest index only, and on
            // none when some pair is coplanar (a flat continuation covers it)
            let last = group.iter().map(|e| e.tri).max().unwrap_or(0);
            let flat =
                group.len() == 2 && normal[group[0].tri as usize].dot(normal[group[1].tri as usize]).abs() > curvature;
            for e in group {
                let (t, k) = (e.tri as usize, e.k as usize);
                edge_active[t][k] = !flat && (group.len() == 1 || e.tri == last);
                coplanar[t][k] = flat;
                if group.len() == 2 {
                    neighbour[t][k] = group.iter().find(|o| o.tri != e.tri).map_or(u32::MAX, |o| o.tri);
                }
            }
        }
        let corner_active = corners_active(mesh, &sides, &edge_active);
        let tol: Vec<Real> = (0..nt)
            .map(|t| {
                let c = mesh.corners(t);
                let centre = (c[0] + c[1] + c[2]) / 3.0;
                let r = c.iter().map(|p| p.distance(centre)).fold(0.0, Real::max);
                precision / (2.0 * r.max(Real::MIN_POSITIVE))
            })
            .collect();
        let (flat_start, flat) = coplanar_node_neighbours(mesh, &normal, curvature);
        let interior: Vec<bool> = (0..nt)
            .map(|t| !edge_active[t].iter().chain(&corner_active[t]).any(|&a| a))
            .collect();
        let geo = (0..nt)
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                let (e0, e1) = (b - a, c - a);
                let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
                TriGeo {
                    a,
                    e0,
                    e1,
                    n: normal[t],
                    d00,
                    d01,
                    d11,
                    inv_den: 1.0 / (d00 * d11 - d01 * d01),
                    tol: tol[t],
                    interior: interior[t],
                }
            })
            .collect();
        SurfaceMesh {
            nodes: mesh.vertices.clone(),
            tris: mesh.triangles.clone(),
            normal,
            neighbour,
            coplanar,
            edge_active,
            corner_active,
            tol,
            flat_start,
            flat,
            interior,
            geo,
        }
    }

    /// Triangle `t`'s barycentric data.
    pub fn geo(&self, t: usize) -> TriGeo {
        self.geo[t]
    }

    /// Whether triangle `t` may touch a sphere of radius up to `reach` − `margin` centred
    /// within `margin` of `x` (the neighbour list's test, `margin` the skin): within `reach`,
    /// and, for a triangle inside a flat region, whose face alone can touch, with the foot of
    /// `x` on its plane within `margin` of it (farther, the sphere's nearest point stays on an
    /// edge the neighbouring face covers).
    pub fn within_reach(&self, t: usize, x: Vec3, reach: Real, margin: Real) -> bool {
        if self.distance_squared(t, x) > reach * reach {
            return false;
        }
        if !self.interior[t] {
            return true;
        }
        let a = self.nodes[self.tris[t][0] as usize];
        let foot = x - self.normal[t] * (x - a).dot(self.normal[t]);
        self.distance_squared(t, foot) <= margin * margin
    }

    /// Whether every active edge and corner of triangle `t` lies farther than `reach` from `x`
    /// (then only its face can touch a sphere of that reach there).
    pub fn features_beyond(&self, t: usize, x: Vec3, reach: Real) -> bool {
        let c = self.tris[t].map(|k| self.nodes[k as usize]);
        let r2 = reach * reach;
        (0..3).all(|k| {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            let corner = !self.corner_active[t][k] || a.distance_squared(x) > r2;
            let edge = !self.edge_active[t][k] || super::nearest_on_segment(a, b, x).1.distance_squared(x) > r2;
            corner && edge
        })
    }

    /// Whether triangle `t` has no area (it never touches anything).
    pub fn degenerate(&self, t: usize) -> bool {
        self.normal[t] == Vec3::ZERO
    }

    /// The triangles that share a corner with `t` and are coplanar with it, ascending.
    pub fn coplanar_node_neighbours(&self, t: usize) -> &[u32] {
        &self.flat[self.flat_start[t] as usize..self.flat_start[t + 1] as usize]
    }

    /// The squared distance from `x` to triangle `t` (whatever feature is nearest; infinite for
    /// a triangle without area).
    pub fn distance_squared(&self, t: usize, x: Vec3) -> Real {
        match self.closest(t, x) {
            Some((_, p)) => p.distance_squared(x),
            None => Real::INFINITY,
        }
    }

    /// The nearest point of triangle `t` to `x` and the feature it lies on; `None` when that
    /// feature is not active on `t`.
    pub fn nearest(&self, t: usize, x: Vec3) -> Option<(Feature, Vec3)> {
        if self.interior[t] {
            // only the face counts here: inside it or nothing
            return self.geo[t].face_point(x).map(|p| (Feature::Face, p));
        }
        let (feature, p) = self.closest(t, x)?;
        let active = match feature {
            Feature::Face => true,
            Feature::Edge(k) => self.edge_active[t][k as usize],
            Feature::Corner(k) => self.corner_active[t][k as usize],
        };
        active.then_some((feature, p))
    }

    /// The nearest point of triangle `t` to `x` and the feature it lies on, active or not;
    /// `None` for a triangle without area.
    fn closest(&self, t: usize, x: Vec3) -> Option<(Feature, Vec3)> {
        let [a, b, c] = self.tris[t].map(|i| self.nodes[i as usize]);
        let n = self.normal[t];
        if n == Vec3::ZERO {
            return None; // a triangle without area has no face to touch
        }
        let (l1, l2, q) = self.geo[t].barycentric(x);
        let l0 = 1.0 - l1 - l2;
        let tol = self.tol[t];
        let (feature, p) = if l0 > -tol && l1 > -tol && l2 > -tol {
            (Feature::Face, x - n * q.dot(n))
        } else {
            // outside: the nearest point of the three edges
            let corners = [a, b, c];
            let mut best = (Real::INFINITY, Feature::Face, x);
            for k in 0..3 {
                let (s, p) = super::nearest_on_segment(corners[k], corners[(k + 1) % 3], x);
                let d = p.distance_squared(x);
                if d < best.0 {
                    let f = if s <= 1e-10 {
                        Feature::Corner(k as u8)
                    } else if s >= 1.0 - 1e-10 {
                        Feature::Corner(((k + 1) % 3) as u8)
                    } else {
                        Feature::Edge(k as u8)
                    };
                    best = (d, f, p);
                }
            }
            (best.1, best.2)
        };
        Some((feature, p))
    }

    /// The contacts of the sphere (centre `x`, `radius`) with the triangles `candidates`, in
    /// their order, appended to `out`: touching counts (as for planes); of two face contacts on
    /// coplanar neighbours (a centre over their shared edge), the first is kept.
    pub fn contacts(&self, candidates: &[u32], x: Vec3, radius: Real, out: &mut Vec<TriContact>) {
        let start = out.len();
        for &t in candidates {
            let Some((feature, p)) = self.nearest(t as usize, x) else {
                continue;
            };
            let dvec = x - p;
            let dist = dvec.length();
            if dist > radius {
                continue;
            }
            if feature == Feature::Face {
                let covered = out[start..].iter().any(|c| {
                    c.feature == Feature::Face
                        && (0..3).any(|k| self.neighbour[t as usize][k] == c.tri && self.coplanar[t as usize][k])
                });
                if covered {
                    continue;
                }
            }
            out.push(TriContact {
                tri: t,
                feature,
                dvec,
                delta: radius - dist,
            });
        }
    }
}

/// Corner k of triangle t is active on the largest-index triangle holding that node, when some
/// edge at the node is active (on any triangle). A node inside a flat region is no corner (the
/// faces around it cover it); a node splitting a straight edge is one, so that a sphere whose
/// nearest point is that node gets one contact, not one per edge segment ending there.
fn corners_active(mesh: &TriMesh, sides: &[EdgeSide], edge_active: &[[bool; 3]]) -> Vec<[bool; 3]> {
    let nv = mesh.vertices.len();
    let mut owner = vec![None::<u32>; nv];
    let mut has_active = vec![false; nv];
    for e in sides {
        if edge_active[e.tri as usize][e.k as usize] {
            has_active[e.lo as usize] = true;
            has_active[e.hi as usize] = true;
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            let o = &mut owner[v as usize];
            *o = Some(o.map_or(t as u32, |p| p.max(t as u32)));
        }
    }
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| tri.map(|v| has_active[v as usize] && owner[v as usize] == Some(t as u32)))
        .collect()
}

/// For each triangle, the other triangles that share a corner with it and whose normals agree
/// within `curvature` (|n_a · n_b| > curvature), as a compressed list (start offsets, entries).
fn coplanar_node_neighbours(mesh: &TriMesh, normal: &[Vec3], curvature: Real) -> (Vec<u32>, Vec<u32>) {
    let nv = mesh.vertices.len();
    // the triangles at each node, compressed
    let mut at_start = vec![0u32; nv + 1];
    for tri in &mesh.triangles {
        for &v in tri {
            at_start[v as usize + 1] += 1;
        }
    }
    for v in 0..nv {
        at_start[v + 1] += at_start[v];
    }
    let mut fill = at_start[..nv].to_vec();
    let mut at = vec![0u32; at_start[nv] as usize];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            at[fill[v as usize] as usize] = t as u32;
            fill[v as usize] += 1;
        }
    }
    let mut start = vec![0u32];
    let mut flat = Vec::new();
    let mut near = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        near.clear();
        if normal[t] != Vec3::ZERO {
            for &v in tri {
                let (a, b) = (at_start[v as usize] as usize, at_start[v as usize + 1] as usize);
                near.extend(
                    at[a..b]
                        .iter()
                        .copied()
                        .filter(|&o| o as usize != t && normal[o as usize].dot(normal[t]).abs() > curvature),
                );
            }
        }
        near.sort_unstable();
        near.dedup();
        flat.extend_from_slice(&near);
        start.push(flat.len() as u32);
    }
    (start, flat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::sphere_plane;
    use crate::mesh::primitives::cuboid;

    /// A flat square [−1, 1]² at z = 0, split along a diagonal, normal +z.
    fn square() -> TriMesh {
        TriMesh {
            vertices: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    fn contacts(m: &SurfaceMesh, x: Vec3, r: Real) -> Vec<TriContact> {
        let all: Vec<u32> = (0..m.tris.len() as u32).collect();
        let mut out = Vec::new();
        m.contacts(&all, x, r, &mut out);
        out
    }

    #[test]
    fn a_flat_patch_is_the_plane_and_its_diagonal_counts_once() {
        let m = SurfaceMesh::new(&square(), CURVATURE, PRECISION);
        let r = 0.1;
        for x in [
            Vec3::new(0.3, -0.2, 0.07),
            Vec3::new(-0.5, 0.4, 0.099),
            Vec3::new(0.25, 0.25, 0.05),
        ] {
            let c = contacts(&m, x, r);
            assert_eq!(c.len(), 1, "{x}: {c:?}");
            assert_eq!(c[0].feature, Feature::Face);
            let (k, _) =
                sphere_plane::kinematics(x, r, 1.0, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::Z, Vec3::ZERO).unwrap();
            assert_eq!(c[0].delta, k.delta, "{x}");
            assert_eq!(c[0].dvec / c[0].dvec.length(), k.n);
        }
        // beyond the patch's boundary edge, and beyond its corner: one contact each
        let c = contacts(&m, Vec3::new(1.05, 0.2, 0.05), r);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Edge(_)));
        assert!((c[0].dvec - Vec3::new(0.05, 0.0, 0.05)).length() < 1e-15);
        let c = contacts(&m, Vec3::new(1.05, 1.05, 0.05), r);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Corner(_)));
        // out of reach
        assert!(contacts(&m, Vec3::new(0.0, 0.0, 0.11), r).is_empty());
        // a zero-area triangle touches nothing (it used to report the sphere's centre)
        let mut sq = square();
        sq.vertices.push(Vec3::new(0.0, 0.0, 0.0));
        sq.triangles.push([4, 4, 4]);
        let m = SurfaceMesh::new(&sq, CURVATURE, PRECISION);
        assert!(contacts(&m, Vec3::new(0.0, 0.0, 0.05), r).iter().all(|c| c.tri != 2));
    }

    #[test]
    fn box_edges_and_corners_count_once_and_inside_corners_once_per_face() {
        let outside = SurfaceMesh::new(&cuboid(1.0, 1.0, 1.0), CURVATURE, PRECISION);
        let r = 0.1;
        // beyond an edge of the box: one edge contact (not one per face)
        let c = contacts(&outside, Vec3::new(1.05, 0.5, 1.05), r);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Edge(_)));
        assert!((c[0].delta - (r - 0.05 * 2f64.sqrt())).abs() < 1e-15);
        // beyond a corner: one corner contact
        let c = contacts(&outside, Vec3::new(1.04, 1.04, -0.04), r);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Corner(_)));
        assert!((c[0].dvec - Vec3::new(0.04, 0.04, -0.04)).length() < 1e-15);
        // over the middle of a face split by its diagonal: one face contact
        let c = contacts(&outside, Vec3::new(0.5, 0.5, 1.05), r);
        assert_eq!(c.len(), 1, "{c:?}");
        // inside the box (its faces seen from within, as a container): a sphere in a corner
        // touches the three walls, one face contact each
        let mut inner = cuboid(1.0, 1.0, 1.0);
        for t in &mut inner.triangles {
            t.swap(1, 2);
        }
        let inside = SurfaceMesh::new(&inner, CURVATURE, PRECISION);
        let c = contacts(&inside, Vec3::new(0.08, 0.07, 0.09), r);
        assert_eq!(c.len(), 3, "{c:?}");
        assert!(c.iter().all(|c| c.feature == Feature::Face));
        let mut d: Vec<Real> = c.iter().map(|c| c.delta).collect();
        d.sort_by(Real::total_cmp);
        assert!(
            (d[0] - 0.01).abs() < 1e-15 && (d[1] - 0.02).abs() < 1e-15 && (d[2] - 0.03).abs() < 1e-15,
            "{d:?}"
        );
    }

    #[test]
    fn a_node_splitting_a_straight_edge_gives_one_contact() {
        // a flat strip [0, 2] × [0, 1]; its boundary edge y = 0 is split at (1, 0)
        let m = TriMesh {
            vertices: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4]],
        };
        let s = SurfaceMesh::new(&m, CURVATURE, PRECISION);
        // beside the split node, beyond the boundary: one contact at the node, whichever segment
        // ends there; a little to either side, one edge contact
        for (x, corner) in [(1.0, true), (0.9, false), (1.1, false)] {
            let c = contacts(&s, Vec3::new(x, -0.05, 0.02), 0.1);
            assert_eq!(c.len(), 1, "{x}: {c:?}");
            assert_eq!(matches!(c[0].feature, Feature::Corner(_)), corner, "{x}: {c:?}");
            assert!((c[0].dvec - Vec3::new(0.0, -0.05, 0.02)).length() < 1e-15);
        }
        // over the inner diagonal and the inner edge x = 1 (coplanar, inactive): one face contact
        for x in [
            Vec3::new(0.5, 0.5, 0.05),
            Vec3::new(1.0, 0.5, 0.05),
            Vec3::new(1.0, 1.0 - 1e-12, 0.05),
        ] {
            let c = contacts(&s, x, 0.1);
            assert_eq!(c.len(), 1, "{x}: {c:?}");
        }
    }
}
