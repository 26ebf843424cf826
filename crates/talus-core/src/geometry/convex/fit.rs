//! Meshes that are convex only to the precision of their file.
//!
//! A CAD export rounds every coordinate (binary STL to float32, ASCII STL to a fixed number of
//! digits), so the two triangles of a flat face fold by a rounding step, sometimes inward. Such a
//! mesh is convex to its file's precision but not to the exact construction's 1e-9. Here it is
//! compared with the convex hull of its vertices: how deep its deepest vertex lies inside the
//! hull (and which vertex), and how much volume the hull adds. Within the tolerance the hull is
//! the polyhedron (a body of the same vertices, its surface within that depth of the mesh);
//! beyond it, the measures say how far from convex the mesh is and where.

use super::polyhedron::{ConvexPolyhedron, CONVEX_TOLERANCE};
use crate::mesh::hull::convex_hull;
use crate::mesh::mass::mass_properties;
use crate::mesh::TriMesh;
use crate::{Real, Vec3};

/// A hull-fitted mesh is accepted when its deepest vertex lies at most this many times the
/// file's precision inside the hull: a vertex moved by rounding (≤ √3 precision) below a hull
/// lifted by the rounding of its neighbours (≤ √3 precision) ends at most 2√3 < 4 deep.
pub const PRECISION_FACTOR: Real = 4.0;

/// The largest depth accepted whatever the file's precision, relative to the bounding radius:
/// coordinates written with a few digits (a hand-made file, an exporter set to 3 decimals)
/// would otherwise make any mesh "convex to its precision". A tenth of a per cent of the size
/// still admits a part written with 7 digits a hundred sizes away from the file's origin.
pub const MAX_FIT_DEPTH: Real = 1e-3;

/// How a mesh departs from its convex hull.
#[derive(Clone, Debug, PartialEq)]
pub struct HullGap {
    /// Depth of the deepest mesh vertex below the hull's surface [m].
    pub depth: Real,
    /// That vertex's index in the mesh, and its position (`None` when every vertex is a corner
    /// of the hull).
    pub vertex: Option<(usize, Vec3)>,
    /// The mesh's largest inward fold: how far the far corner of a triangle lies in front of the
    /// plane of its neighbour across an edge [m], and that edge's ends (`None` if no edge folds
    /// inward). It locates a concavity whose vertices all lie on the hull (a dent between them).
    pub fold: Option<(Real, [Vec3; 2])>,
    /// Hull volume minus mesh volume [m³].
    pub volume_gap: Real,
    /// Volume of the hull [m³].
    pub hull_volume: Real,
    /// Bounding radius of the mesh about its centroid [m].
    pub size: Real,
    /// The largest depth that was accepted [m].
    pub tolerance: Real,
    /// The precision of the coordinates the tolerance was set from [m] (0: exact).
    pub precision: Real,
}

/// Why a mesh is not taken as convex.
#[derive(Clone, Debug, PartialEq)]
pub struct NotConvex {
    /// How the mesh departs from its hull, when the hull exists.
    pub gap: Option<Box<HullGap>>,
    /// What the exact construction found.
    pub reason: String,
}

impl NotConvex {
    /// The message: how far from convex and where, and what would have been accepted.
    pub fn describe(&self) -> String {
        let Some(gap) = &self.gap else {
            return self.reason.clone();
        };
        let allowed = if gap.precision > 0.0 {
            format!(
                "at most {:.3e} m is accepted ({PRECISION_FACTOR} x the file's precision {:.3e} m, capped at \
                 {MAX_FIT_DEPTH:e} of the size)",
                gap.tolerance, gap.precision
            )
        } else {
            format!("at most {:.3e} m is accepted (exact coordinates)", gap.tolerance)
        };
        format!("the mesh is not convex: {}; {allowed}", gap.describe())
    }
}

impl HullGap {
    /// The same gap with its positions mapped (e.g. from a body frame back to the file's).
    pub fn mapped(&self, f: impl Fn(Vec3) -> Vec3) -> HullGap {
        HullGap {
            vertex: self.vertex.map(|(i, p)| (i, f(p))),
            fold: self.fold.map(|(h, [a, b])| (h, [f(a), f(b)])),
            ..self.clone()
        }
    }

    /// The gap of the mesh scaled by `s` about the origin.
    pub fn scaled(&self, s: Real) -> HullGap {
        let m = self.mapped(|p| p * s);
        HullGap {
            depth: self.depth * s,
            fold: m.fold.map(|(h, e)| (h * s, e)),
            volume_gap: self.volume_gap * s * s * s,
            hull_volume: self.hull_volume * s * s * s,
            size: self.size * s,
            tolerance: self.tolerance * s,
            precision: self.precision * s,
            ..m
        }
    }

    /// Whether the hull may stand for the mesh: vertex depth and the volume between the two
    /// surfaces (as a shell over the hull's area) both within the tolerance.
    pub fn within(&self, hull_area: Real) -> bool {
        self.depth <= self.tolerance && self.volume_gap <= self.tolerance * hull_area
    }

    /// "a vertex lies 3e-8 m (6e-7 of the size) inside the convex hull, at (x, y, z) (vertex 17);
    /// the hull holds 0.0001 % more volume".
    pub fn describe(&self) -> String {
        let p = |p: Vec3| format!("({:.6e}, {:.6e}, {:.6e})", p.x, p.y, p.z);
        let volume = format!(
            "the hull holds {:.3e} % more volume",
            100.0 * self.volume_gap / self.hull_volume
        );
        // a vertex inside the hull is the clearer place; a fold tells where a concavity lies
        // whose vertices are all corners of the hull
        let fold_first = self.depth <= self.tolerance && self.fold.is_some_and(|f| f.0 > self.tolerance);
        match (self.vertex, self.fold) {
            (_, Some((f, [a, b]))) if fold_first || self.vertex.is_none() => format!(
                "its surface folds inward by {f:.3e} m ({:.2e} of its size) at the edge from {} to {}, and {volume}",
                f / self.size,
                p(a),
                p(b)
            ),
            (Some((i, at)), _) => format!(
                "its deepest vertex lies {:.3e} m ({:.2e} of its size) inside its convex hull, at {} (vertex {i}), and \
                 {volume}",
                self.depth,
                self.depth / self.size,
                p(at)
            ),
            _ => format!("every vertex is a corner of its convex hull, and {volume}"),
        }
    }
}

impl ConvexPolyhedron {
    /// The convex hull of `points` (quickhull with exact orientation, on the corners it uses).
    pub fn hull_of_points(points: &[Vec3]) -> Result<Self, String> {
        let tris = convex_hull(points).map_err(|e| format!("no convex hull: {e:?}"))?;
        let (hull, _) = compacted(points, &tris);
        Self::build(&hull, CONVEX_TOLERANCE, Some(&hull.triangles))
    }

    /// [`ConvexPolyhedron::from_mesh`] for a mesh whose coordinates were rounded to `precision`
    /// (an absolute length, e.g. half a float32 step of the largest coordinate; 0 for exact
    /// coordinates): the exact construction if it succeeds; otherwise, when the mesh lies within
    /// [`PRECISION_FACTOR`] × `precision` (at most [`MAX_FIT_DEPTH`] of its size) of the convex
    /// hull of its vertices, the hull, with the gap. `Err` says why and, for a mesh that is not
    /// convex, how far from convex it is and where.
    pub fn from_mesh_within(mesh: &TriMesh, precision: Real) -> Result<(Self, Option<HullGap>), NotConvex> {
        let tris = convex_hull(&mesh.vertices).ok();
        let reason = match Self::build(mesh, CONVEX_TOLERANCE, tris.as_deref()) {
            Ok(p) => return Ok((p, None)),
            Err(e) => e,
        };
        let Some(tris) = tris else {
            return Err(NotConvex { gap: None, reason });
        };
        let (hull, gap, area) = hull_gap(mesh, precision, &tris);
        if gap.within(area) {
            // the hull's own triangles are its hull
            return match Self::build(&hull, CONVEX_TOLERANCE, Some(&hull.triangles)) {
                Ok(poly) => Ok((poly, Some(gap))),
                Err(e) => Err(NotConvex {
                    gap: None,
                    reason: format!("its convex hull cannot be built ({e})"),
                }),
            };
        }
        Err(NotConvex {
            gap: Some(Box::new(gap)),
            reason,
        })
    }
}

/// The triangles `tris` (indices into `points`) as a mesh on the corners they use, with each
/// point's new index (`u32::MAX`: not a corner).
fn compacted(points: &[Vec3], tris: &[[u32; 3]]) -> (TriMesh, Vec<u32>) {
    let mut remap = vec![u32::MAX; points.len()];
    let mut vertices = Vec::new();
    let triangles: Vec<[u32; 3]> = tris
        .iter()
        .map(|t| {
            t.map(|i| {
                if remap[i as usize] == u32::MAX {
                    remap[i as usize] = vertices.len() as u32;
                    vertices.push(points[i as usize]);
                }
                remap[i as usize]
            })
        })
        .collect();
    (TriMesh { vertices, triangles }, remap)
}

/// The hull of the mesh's vertices (its triangles `tris`) as a mesh of its own, the gap, and
/// the hull's area.
fn hull_gap(mesh: &TriMesh, precision: Real, tris: &[[u32; 3]]) -> (TriMesh, HullGap, Real) {
    let mp = mass_properties(mesh);
    let size = mesh.bounding_radius(mp.centroid);
    let tolerance = (PRECISION_FACTOR * precision)
        .min(MAX_FIT_DEPTH * size)
        .max(CONVEX_TOLERANCE * size);
    // the hull on its own corners (compacted), and which mesh vertices are corners
    let (hull, remap) = compacted(&mesh.vertices, tris);
    // each hull face's plane, and the hull's area
    let mut area = 0.0;
    let planes: Vec<(Vec3, Real)> = (0..hull.triangles.len())
        .map(|t| {
            let [a, b, c] = hull.corners(t);
            let cr = (b - a).cross(c - a);
            area += 0.5 * cr.length();
            let n = cr.normalize_or_zero();
            (n, n.dot(a))
        })
        .collect();
    let hull_volume = mass_properties(&hull).volume;
    let (depth, vertex) = deepest_vertex(mesh, &hull, &planes, &remap);
    let gap = HullGap {
        depth,
        vertex,
        fold: largest_fold(mesh),
        volume_gap: (hull_volume - mp.volume).max(0.0),
        hull_volume,
        size,
        tolerance,
        precision,
    };
    (hull, gap, area)
}

/// Depth inside a convex hull: the smallest distance behind its face planes.
fn depth_below(p: Vec3, planes: impl Iterator<Item = (Vec3, Real)>) -> Real {
    planes
        .map(|(n, o)| o - n.dot(p))
        .fold(Real::INFINITY, Real::min)
        .max(0.0)
}

/// The deepest mesh vertex that is not a hull corner, and its depth. Each such vertex is first
/// measured against the hull faces at the corners among its mesh neighbours (an upper bound of
/// its depth, exact for a vertex folded in by rounding); the deepest by that bound are then
/// measured against every face, as many as a budget of vertex-face tests allows.
fn deepest_vertex(
    mesh: &TriMesh,
    hull: &TriMesh,
    planes: &[(Vec3, Real)],
    remap: &[u32],
) -> (Real, Option<(usize, Vec3)>) {
    let nv = mesh.vertices.len();
    // hull faces at each hull corner
    let mut at_corner: Vec<Vec<u32>> = vec![Vec::new(); hull.vertices.len()];
    for (t, tri) in hull.triangles.iter().enumerate() {
        for &v in tri {
            at_corner[v as usize].push(t as u32);
        }
    }
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for tri in &mesh.triangles {
        for k in 0..3 {
            ring[tri[k] as usize].push(tri[(k + 1) % 3]);
        }
    }
    let mut bounds: Vec<(Real, usize)> = Vec::new();
    for i in 0..nv {
        if remap[i] != u32::MAX {
            continue;
        }
        let p = mesh.vertices[i];
        let near = ring[i]
            .iter()
            .filter(|&&w| remap[w as usize] != u32::MAX)
            .flat_map(|&w| at_corner[remap[w as usize] as usize].iter())
            .map(|&t| planes[t as usize]);
        bounds.push((depth_below(p, near), i));
    }
    if bounds.is_empty() {
        return (0.0, None);
    }
    bounds.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let budget = (20_000_000 / planes.len().max(1)).max(1);
    let mut best = (0.0, bounds[0].1);
    for &(bound, i) in bounds.iter().take(budget) {
        if bound <= best.0 {
            return (best.0, Some((best.1, mesh.vertices[best.1]))); // the rest are shallower
        }
        let d = depth_below(mesh.vertices[i], planes.iter().copied());
        if d > best.0 {
            best = (d, i);
        }
    }
    // beyond the budget only the bound is known: the depth reported is no smaller than theirs
    let rest = bounds.get(budget).map_or(0.0, |b| b.0);
    (best.0.max(rest), Some((best.1, mesh.vertices[best.1])))
}

/// The largest inward fold across an edge (see [`HullGap::fold`]).
fn largest_fold(mesh: &TriMesh) -> Option<(Real, [Vec3; 2])> {
    let sides = crate::mesh::edge_sides(&mesh.triangles);
    let mut best: Option<(Real, [Vec3; 2])> = None;
    for pair in sides.chunk_by(crate::mesh::EdgeSide::same_edge) {
        let [x, y] = pair else { continue };
        // each side against the plane of its triangle: the far corner of the other triangle
        for (s, o) in [(x, y), (y, x)] {
            let (a, b) = (s.from(), s.to());
            let u = mesh.triangles[o.tri as usize];
            let far = u.iter().copied().find(|&v| v != a && v != b).unwrap_or(u[0]);
            let [p, q, r] = mesh.corners(s.tri as usize);
            let n = (q - p).cross(r - p).normalize_or_zero();
            let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
            let h = n.dot(mesh.vertices[far as usize] - pa);
            if h > best.map_or(0.0, |b| b.0) {
                best = Some((h, [pa, pb]));
            }
        }
    }
    best
}
