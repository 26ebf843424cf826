//! Triangle meshes of rigid particles: the checked, closed, outward-oriented surface
//! ([`TriMesh`]), its repair ([`repair`]), exact mass properties ([`mass`]), inside tests and the
//! colour function (solid volume fraction per grid cell, [`lambda`]).

pub mod decompose;
pub mod hull;
pub mod lambda;
pub mod mass;
pub mod primitives;
pub mod repair;

use crate::{Real, Vec3};

/// One side of an undirected mesh edge: edge `k` of triangle `tri`, from its corner k to corner
/// k + 1; `lo` < `hi` (or equal, for a degenerate triangle) are the edge's two corners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct EdgeSide {
    /// The lower corner index.
    pub lo: u32,
    /// The higher corner index.
    pub hi: u32,
    /// The triangle.
    pub tri: u32,
    /// Which of its edges.
    pub k: u8,
    /// Whether the triangle runs the edge from `lo` to `hi`.
    pub forward: bool,
}

impl EdgeSide {
    /// Whether two sides lie on one undirected edge (for `chunk_by`).
    pub fn same_edge(a: &EdgeSide, b: &EdgeSide) -> bool {
        (a.lo, a.hi) == (b.lo, b.hi)
    }

    /// The corner the triangle runs the edge from.
    pub fn from(&self) -> u32 {
        if self.forward {
            self.lo
        } else {
            self.hi
        }
    }

    /// The corner the triangle runs the edge to.
    pub fn to(&self) -> u32 {
        if self.forward {
            self.hi
        } else {
            self.lo
        }
    }
}

/// Every edge of every triangle, sorted so that the sides of one undirected edge are adjacent
/// (then by triangle and edge): `sides.chunk_by(EdgeSide::same_edge)` yields them edge by edge.
pub fn edge_sides(triangles: &[[u32; 3]]) -> Vec<EdgeSide> {
    let mut sides = Vec::with_capacity(3 * triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            sides.push(EdgeSide {
                lo: a.min(b),
                hi: a.max(b),
                tri: t as u32,
                k: k as u8,
                forward: a < b,
            });
        }
    }
    sides.sort_unstable();
    sides
}

/// A closed, consistently outward-oriented triangle mesh with shared vertices.
///
/// Invariants (established by [`repair::build`]): every undirected edge is shared by exactly
/// two triangles, which traverse it in opposite directions; no triangle has zero area; the
/// enclosed volume is positive.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Vec3>,
    /// Triangles as counter-clockwise (seen from outside) vertex index triples.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// The three corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Axis-aligned bounding box (min, max).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let lo = self.vertices.iter().fold(Vec3::splat(Real::INFINITY), |a, b| a.min(*b));
        let hi = self
            .vertices
            .iter()
            .fold(Vec3::splat(Real::NEG_INFINITY), |a, b| a.max(*b));
        (lo, hi)
    }

    /// The mesh with every vertex mapped by `f`.
    pub fn map(&self, f: impl Fn(Vec3) -> Vec3) -> TriMesh {
        TriMesh {
            vertices: self.vertices.iter().map(|v| f(*v)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Largest distance from `centre` to a vertex (bounding-sphere radius about it).
    pub fn bounding_radius(&self, centre: Vec3) -> Real {
        self.vertices.iter().map(|v| v.distance(centre)).fold(0.0, Real::max)
    }

    /// True when `p` is inside the closed surface (parity of crossings of a ray; the ray
    /// direction is fixed and irrational-looking so that it misses edges and vertices of
    /// ordinary meshes). Independent of the divergence-theorem code: used to cross-check it.
    pub fn contains(&self, p: Vec3) -> bool {
        let dir = Vec3::new(0.573_462_3, 0.642_181_7, 0.508_776_1).normalize();
        let mut crossings = 0u32;
        for t in 0..self.triangles.len() {
            let [a, b, c] = self.corners(t);
            // Möller–Trumbore
            let e1 = b - a;
            let e2 = c - a;
            let h = dir.cross(e2);
            let det = e1.dot(h);
            if det.abs() < 1e-300 {
                continue;
            }
            let inv = 1.0 / det;
            let s = p - a;
            let u = s.dot(h) * inv;
            if !(0.0..=1.0).contains(&u) {
                continue;
            }
            let q = s.cross(e1);
            let v = dir.dot(q) * inv;
            if v < 0.0 || u + v > 1.0 {
                continue;
            }
            if e2.dot(q) * inv > 0.0 {
                crossings += 1;
            }
        }
        crossings % 2 == 1
    }
}
