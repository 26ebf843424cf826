//! The overlap of two non-convex bodies as a list of connected regions, from their convex parts
//! (`mesh::decompose`): every pair of parts whose bounding spheres meet is clipped exactly
//! (`convex::overlap_convex`), and two part-pair overlaps belong to one region when they touch
//! across a face the parts of one body share — (i, j) and (i', j) when parts i and i' of A share
//! a face that part j of B reaches into with positive area, and likewise across B's shared
//! faces. A region's volume and first moment are the sums over its pairs; its vector area S,
//! summed over the pairs' B-side areas, is exactly that of B's surface inside A there: a face
//! that two parts of B share is crossed by A from both sides within one region and cancels, and
//! A's own faces carry no weight in S (docs/volumetric-model.md, "Geometry of one contact").
//!
//! Each region is one contact of the volumetric law; its identity from step to step is the set
//! of part pairs it covers (`contact::regions`).

use crate::geometry::convex::{overlap_convex, overlap_halfspace, ClipScratch, ConvexPolyhedron, Face, Overlap};
use crate::mesh::decompose::{behind, ConvexParts};
use crate::{Quat, Real, Vec3};

/// A body's convex parts with the faces neighbouring parts share.
#[derive(Clone, Debug)]
pub struct Parts {
    /// The parts, in the body's frame.
    pub parts: Vec<ConvexPolyhedron>,
    /// The faces neighbouring parts share.
    pub shared: Vec<Shared>,
}

/// One connected region of the overlap.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Volume V°.
    pub volume: Real,
    /// Centroid, in A's frame.
    pub centroid: Vec3,
    /// Vector area S of B's surface inside A in this region, pointing from B into A.
    pub area_vector: Vec3,
    /// The part pairs (of A, of B) that make it, ascending.
    pub pairs: Vec<[u32; 2]>,
}

/// A face two parts share: (part i, part k, the polygon, counter-clockwise about i's outward
/// normal), i < k.
pub type Shared = (u32, u32, Vec<Vec3>);

/// A body's parts as the region code reads them (a convex body is its one part).
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// The parts, in the body's frame.
    pub parts: &'a [ConvexPolyhedron],
    /// The faces neighbouring parts share.
    pub shared: &'a [Shared],
}

impl<'a> View<'a> {
    /// A convex body as its one part.
    pub fn convex(p: &'a ConvexPolyhedron) -> Self {
        View {
            parts: std::slice::from_ref(p),
            shared: &[],
        }
    }
}

impl Parts {
    /// The parts of a decomposition with their shared faces (found once: coplanar faces of
    /// opposite normals whose polygons overlap with positive area).
    pub fn new(d: ConvexParts) -> Self {
        let parts = d.parts;
        let size = parts
            .iter()
            .map(|p| p.centre.length() + p.bounding_radius)
            .fold(0.0, Real::max);
        let eps = 1e-10 * size;
        let mut shared = Vec::new();
        for i in 0..parts.len() {
            for k in i + 1..parts.len() {
                let (p, q) = (&parts[i], &parts[k]);
                if p.centre.distance(q.centre) > p.bounding_radius + q.bounding_radius + eps {
                    continue;
                }
                for fp in &p.faces {
                    for fq in &q.faces {
                        if fp.normal.dot(fq.normal) > -1.0 + 1e-9 || (fp.offset + fq.offset).abs() > eps {
                            continue;
                        }
                        let poly = clip_polygon(&polygon(p, fp), q, fq.normal, eps);
                        if polygon_area(&poly, fp.normal) > eps * eps {
                            shared.push((i as u32, k as u32, poly));
                        }
                    }
                }
            }
        }
        Parts { parts, shared }
    }

    /// The parts as the region code reads them.
    pub fn view(&self) -> View<'_> {
        View {
            parts: &self.parts,
            shared: &self.shared,
        }
    }

    /// Every length × `s` > 0.
    pub fn scaled(&self, s: Real) -> Self {
        Parts {
            parts: self.parts.iter().map(|p| p.scaled(s)).collect(),
            shared: self
                .shared
                .iter()
                .map(|(i, k, poly)| (*i, *k, poly.iter().map(|v| *v * s).collect()))
                .collect(),
        }
    }

    /// Largest distance from the body's origin to a point of a part.
    pub fn origin_radius(&self) -> Real {
        self.parts.iter().map(|p| p.origin_radius).fold(0.0, Real::max)
    }
}

/// The corners of face `f` of `p`.
fn polygon(p: &ConvexPolyhedron, f: &Face) -> Vec<Vec3> {
    f.vertices.iter().map(|&v| p.vertices[v as usize]).collect()
}

/// The part of polygon `poly` inside convex polyhedron `q`'s faces other than the one of
/// normal `skip` (the polygon lies in that face's plane).
fn clip_polygon(poly: &[Vec3], q: &ConvexPolyhedron, skip: Vec3, eps: Real) -> Vec<Vec3> {
    let planes = q
        .faces
        .iter()
        .filter(|f| f.normal.dot(skip) <= 1.0 - 1e-9)
        .map(|f| (f.normal, f.offset));
    clip_by(poly, planes, eps)
}

/// The part of polygon `poly` behind every plane (n, d) (n·x ≤ d, to `eps`); empty once fewer
/// than three corners are left.
fn clip_by(poly: &[Vec3], planes: impl Iterator<Item = (Vec3, Real)>, eps: Real) -> Vec<Vec3> {
    let mut out = poly.to_vec();
    for (n, d) in planes {
        let s: Vec<Real> = out.iter().map(|x| n.dot(*x) - d).collect();
        out = behind(&out, &s, eps);
        if out.len() < 3 {
            return Vec::new();
        }
    }
    out
}

/// Area of a planar polygon about normal `n`.
fn polygon_area(poly: &[Vec3], n: Vec3) -> Real {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut s = Vec3::ZERO;
    for i in 1..poly.len() - 1 {
        s += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    0.5 * s.dot(n).abs()
}

/// Whether the shared polygon `poly` (in its body's frame) meets convex polyhedron `other`
/// posed by (`q`, `t`) in that frame with positive area: the polygon is clipped by `other`'s
/// face planes.
fn crosses(poly: &[Vec3], other: &ConvexPolyhedron, (q, t): (Quat, Vec3), eps: Real) -> bool {
    let n = (poly[1] - poly[0]).cross(poly[2] - poly[0]).normalize_or_zero();
    let planes = other.faces.iter().map(|f| {
        let fnrm = q * f.normal;
        (fnrm, f.offset + fnrm.dot(t))
    });
    polygon_area(&clip_by(poly, planes, 0.0), n) > eps * eps
}

/// The overlap regions of A (in its frame) and B posed by (`q`, `t`): B's point p lands at
/// q p + t in A's frame. Regions in ascending order of their first part pair; empty when the
/// bodies do not overlap.
pub fn overlap_regions(a: View, b: View, q: Quat, t: Vec3, scratch: &mut ClipScratch) -> Vec<Region> {
    let size = a
        .parts
        .iter()
        .chain(b.parts)
        .map(|p| p.bounding_radius)
        .fold(0.0, Real::max);
    let eps = 1e-10 * size;
    // the overlapping part pairs
    let mut hits: Vec<([u32; 2], Overlap)> = Vec::new();
    for (i, pa) in a.parts.iter().enumerate() {
        for (j, pb) in b.parts.iter().enumerate() {
            let cb = q * pb.centre + t;
            if cb.distance(pa.centre) > pa.bounding_radius + pb.bounding_radius {
                continue;
            }
            if let Some(o) = overlap_convex(pa, pb, q, t, scratch) {
                hits.push(([i as u32, j as u32], o));
            }
        }
    }
    // union–find over the hits, joined across shared faces
    let mut uf = UnionFind::new(hits.len());
    let index = |pair: [u32; 2]| hits.binary_search_by_key(&pair, |h| h.0).ok();
    let (qi, ti) = (q.inverse(), -(q.inverse() * t));
    for (i, k, poly) in a.shared {
        for (h, &([hi, j], _)) in hits.iter().enumerate() {
            if hi != *i {
                continue;
            }
            let Some(other) = index([*k, j]) else { continue };
            if crosses(poly, &b.parts[j as usize], (q, t), eps) {
                uf.join(h, other);
            }
        }
    }
    for (j, k, poly) in b.shared {
        for (h, &([i, hj], _)) in hits.iter().enumerate() {
            if hj != *j {
                continue;
            }
            let Some(other) = index([i, *k]) else { continue };
            // the shared face in B's frame against A's part posed in B's frame
            if crosses(poly, &a.parts[i as usize], (qi, ti), eps) {
                uf.join(h, other);
            }
        }
    }
    gather(&hits, &mut uf)
}

/// The overlap regions of body A (in its frame) with the solid half-space {x : n·x < d}
/// (`n` unit, in A's frame): each part's piece behind the plane (`convex::overlap_halfspace`,
/// S its cap on the plane), joined where two parts share a face that reaches behind the
/// plane with positive area. A region's S is the plane's section of the body there. Region
/// pairs are (part, 0).
pub fn halfspace_regions(a: View, n: Vec3, d: Real, scratch: &mut ClipScratch) -> Vec<Region> {
    let size = a.parts.iter().map(|p| p.bounding_radius).fold(0.0, Real::max);
    let eps = 1e-10 * size;
    let mut hits = Vec::new();
    for (i, pa) in a.parts.iter().enumerate() {
        if n.dot(pa.centre) - d >= pa.bounding_radius {
            continue;
        }
        if let Some(o) = overlap_halfspace(pa, n, d, scratch) {
            hits.push(([i as u32, 0], o));
        }
    }
    let mut uf = UnionFind::new(hits.len());
    let index = |part: u32| hits.binary_search_by_key(&part, |h| h.0[0]).ok();
    for (i, k, poly) in a.shared {
        let (Some(x), Some(y)) = (index(*i), index(*k)) else {
            continue;
        };
        let behind = clip_by(poly, std::iter::once((n, d)), 0.0);
        if polygon_area3(&behind) > eps * eps {
            uf.join(x, y);
        }
    }
    gather(&hits, &mut uf)
}

/// Vector-area magnitude of a planar polygon.
fn polygon_area3(poly: &[Vec3]) -> Real {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut s = Vec3::ZERO;
    for i in 1..poly.len() - 1 {
        s += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    0.5 * s.length()
}

/// Disjoint sets over the hits of one overlap.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }

    fn join(&mut self, a: usize, b: usize) {
        let (x, y) = (self.find(a), self.find(b));
        self.0[x] = y;
    }
}

/// The regions of joined hits: volumes, first moments and vector areas summed over each set,
/// in ascending order of each region's first pair.
fn gather(hits: &[([u32; 2], Overlap)], uf: &mut UnionFind) -> Vec<Region> {
    let mut regions: Vec<(usize, Region)> = Vec::new();
    for (h, &(pair, o)) in hits.iter().enumerate() {
        let root = uf.find(h);
        let r = match regions.iter_mut().find(|(r, _)| *r == root) {
            Some((_, r)) => r,
            None => {
                regions.push((
                    root,
                    Region {
                        volume: 0.0,
                        centroid: Vec3::ZERO,
                        area_vector: Vec3::ZERO,
                        pairs: Vec::new(),
                    },
                ));
                &mut regions.last_mut().unwrap().1
            }
        };
        r.volume += o.volume;
        r.centroid += o.volume * o.centroid;
        r.area_vector += o.area_vector;
        r.pairs.push(pair);
    }
    regions
        .into_iter()
        .map(|(_, mut r)| {
            r.centroid /= r.volume;
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::decompose::{decompose, tests::u_shape};
    use crate::mesh::primitives::{cuboid, icosphere};

    fn box_at(lo: Vec3, hi: Vec3) -> ConvexPolyhedron {
        let mut m = cuboid(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
        for v in &mut m.vertices {
            *v += lo;
        }
        ConvexPolyhedron::from_mesh(&m).unwrap()
    }

    /// A box pressed into both prongs of a U (outline (0,0) (3,0) (3,3) (2,3) (2,1) (1,1) (1,3)
    /// (0,3), 1 deep): two regions, each the box's slice of a prong, exact.
    #[test]
    fn a_box_across_both_prongs_of_a_u_makes_two_exact_regions() {
        let u = Parts::new(decompose(&u_shape()).unwrap());
        assert!(
            u.parts.len() >= 3 && !u.shared.is_empty(),
            "{} parts, {} shared",
            u.parts.len(),
            u.shared.len()
        );
        // the box [-0.5, 3.5] × [2.7, 4] × [0.2, 0.8]: 0.3 deep into each prong
        let b = box_at(Vec3::new(-0.5, 2.7, 0.2), Vec3::new(3.5, 4.0, 0.8));
        let sc = &mut ClipScratch::default();
        let r = overlap_regions(u.view(), View::convex(&b), Quat::IDENTITY, Vec3::ZERO, sc);
        assert_eq!(r.len(), 2, "{r:?}");
        let mut r = r;
        r.sort_by(|a, b| a.centroid.x.total_cmp(&b.centroid.x));
        for (reg, x) in r.iter().zip([0.5, 2.5]) {
            let want_v = 1.0 * 0.3 * 0.6;
            assert!((reg.volume - want_v).abs() < 1e-12 * want_v, "{reg:?}");
            assert!((reg.centroid - Vec3::new(x, 2.85, 0.5)).length() < 1e-12, "{reg:?}");
            // S: the box's bottom face inside the prong, 1 × 0.6, pointing from B into A (−y)
            assert!(
                (reg.area_vector - Vec3::new(0.0, -0.6, 0.0)).length() < 1e-12,
                "{reg:?}"
            );
        }
        // moved down into the base (y < 1 under the gap): one region
        let b = box_at(Vec3::new(-0.5, 0.7, 0.2), Vec3::new(3.5, 4.0, 0.8));
        let r = overlap_regions(u.view(), View::convex(&b), Quat::IDENTITY, Vec3::ZERO, sc);
        assert_eq!(r.len(), 1, "{r:?}");
        // both prongs whole in y (1 to 3) and the base's top 0.3
        let want = 2.0 * (1.0 * 2.0 * 0.6) + 3.0 * 0.3 * 0.6;
        assert!((r[0].volume - want).abs() < 1e-12 * want, "{r:?}");
        // S: the box's bottom inside the U, 3 × 0.6 (its faces z = 0.2 and 0.8 cancel, its
        // sides x = −0.5 and 3.5 lie outside, faces B's parts would share cancel)
        assert!(
            (r[0].area_vector - Vec3::new(0.0, -3.0 * 0.6, 0.0)).length() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn convex_pairs_through_the_region_path_equal_the_convex_overlap() {
        let a = ConvexPolyhedron::from_mesh(&icosphere(1, 1.0)).unwrap();
        let b = ConvexPolyhedron::from_mesh(&icosphere(0, 0.8)).unwrap();
        let sc = &mut ClipScratch::default();
        let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.3).normalize(), 0.7);
        let t = Vec3::new(1.2, 0.4, -0.3);
        let direct = overlap_convex(&a, &b, q, t, sc).unwrap();
        let r = overlap_regions(View::convex(&a), View::convex(&b), q, t, sc);
        assert_eq!(r.len(), 1);
        assert!((r[0].volume - direct.volume).abs() <= 1e-12 * direct.volume);
        assert!((r[0].centroid - direct.centroid).length() <= 1e-12);
        assert!((r[0].area_vector - direct.area_vector).length() <= 1e-12 * direct.area_vector.length());
    }
}
