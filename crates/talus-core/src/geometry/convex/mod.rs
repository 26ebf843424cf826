//! Exact overlap geometry of convex polyhedra: the heart of the volumetric contact model
//! (`docs/volumetric-model.md`, "Geometry of one contact" and "Computing V°, x_c and S").
//!
//! A body's closed triangle mesh becomes a [`ConvexPolyhedron`] once (coplanar triangles merged
//! into polygon faces, convexity checked, and its vertex graph built). For one contact,
//! [`overlap_convex`] clips one body (in its own frame) by the face planes of the other
//! (transformed into that frame), remembering for each face of the clipped polyhedron which body
//! it lies on, and integrates over the result:
//!
//! - the overlap volume `V°` and its centroid `x_c`, as pyramids from an interior point over the
//!   faces;
//! - the vector area `S` = Σ over the faces on B's surface of (area × B's outward normal), which
//!   points from B into A. Faces lying on both surfaces at once (coplanar faces of A and B with
//!   the same orientation, e.g. the flush side faces of two stacked equal cubes) count half: the
//!   mean of the two one-sided limits, which keeps `S(A, B) = −S(B, A)` exact.
//!
//! [`overlap_halfspace`] does the same for a body against a solid half-space (a plane wall).
//!
//! The clipping works on the polyhedron's vertex graph (each vertex with its neighbours in order
//! around it and the faces between them; see [`cut::Graph`]), the representation of r3d (Powell &
//! Abel 2015) for vertices of any degree: a cut keeps the vertices behind the plane, puts a new
//! vertex on each edge it crosses and links the new vertices into the cap, touching nothing else.
//! There are no face lists to rebuild.
//!
//! Cost: one body is cut by the reference face plane of the other first, which leaves the
//! small piece of it beyond that face, then only by those planes of the other that reach the
//! piece (see [`overlap_convex`]); two icosahedra in a settled bed clip a piece of about 6
//! vertices by one more plane.
//!
//! Robustness: a vertex closer to a cutting plane than [`CLIP_TOLERANCE`] × the size counts as
//! lying on it (kept, and the new vertex on an edge from it to a removed one is itself: near-
//! parallel faces and touching vertices or edges snap instead of making slivers); any set of kept
//! vertices gives a closed, consistent graph, so the clipped polyhedron stays closed whatever the
//! round-off; a contact of zero volume returns `None`. All loops run in index order (no hash
//! maps), so results are deterministic.
//!
//! Scratch space: every call works in a [`ClipScratch`] that the caller owns and passes in (one
//! per thread or task, e.g. per force block); a call allocates nothing once its buffers have
//! grown, and what a scratch holds from earlier calls never changes a result.
//!
//! Files: `polyhedron` builds a [`ConvexPolyhedron`] from a mesh (faces, planes, vertex graph);
//! `fit` accepts meshes convex only to their file's precision (through the convex hull);
//! `cut` is the cut of a vertex graph by one plane; `clip` the early exits, the reference face,
//! the remembered witness face and the sequence of cuts; `integrate` the volume, centroid and
//! vector area of the clipped piece; `tests` the checks, by concern.

mod clip;
mod cut;
mod fit;
mod integrate;
mod polyhedron;
#[cfg(test)]
mod tests;

pub use clip::ClipScratch;
pub use fit::{HullGap, NotConvex, MAX_FIT_DEPTH, PRECISION_FACTOR};
pub use polyhedron::{ConvexPolyhedron, Face, CONVEX_TOLERANCE};

use crate::{Quat, Real, Vec3};

/// Clipping tolerance, relative to the smaller bounding radius of the two bodies: a vertex closer
/// than this to a cutting plane counts as lying on it. Far above f64 round-off at that size
/// (~1e-16), far below any physical overlap.
pub const CLIP_TOLERANCE: Real = 1e-12;

/// The overlap region P = A ∩ B of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Overlap volume V°.
    pub volume: Real,
    /// Centroid x_c of the overlap region.
    pub centroid: Vec3,
    /// Vector area S = Σ over the faces of P lying on B's surface of (area × B's outward
    /// normal): it points from B into A (the direction of the force on A). |S| = A_c. Faces on
    /// both surfaces (coplanar, same orientation) count half.
    pub area_vector: Vec3,
}

/// Overlap of A (in its own frame) with B posed by (rotation `q`, translation `t`): B's point
/// `p_B` lands at `q·p_B + t` in A's frame. `None` when they do not overlap (or the overlap volume
/// is 0). Results in A's frame.
///
/// Early exits, in order: bounding spheres; each body's bounding sphere against every face plane
/// of the other; the exact depth of each body below the face plane of the other that faces it
/// most (separating-axis tests on those two normals). Of those two faces, the one the other body
/// reaches least below is the reference face (as in polyhedral contact clipping): the other body
/// is cut by its plane first, straight from its own graph, which for a corner or an edge into a
/// face leaves only a small piece; then by those of the reference body's other planes that reach
/// the piece's bounding sphere, the deepest first, each re-tested as the piece shrinks, ending
/// the search when the piece lies wholly outside one. Edge–edge axes are not tested apart: the
/// clipping finds those separations itself (the piece vanishes). When the reference face is
/// A's, B is clipped in B's frame and the results are turned into A's. `scratch`: the caller's
/// working space (see [`ClipScratch`]).
pub fn overlap_convex(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    q: Quat,
    t: Vec3,
    scratch: &mut ClipScratch,
) -> Option<Overlap> {
    overlap_convex_with(a, b, q, t, &mut { NO_WITNESS }, scratch)
}

/// No separating face remembered (see [`overlap_convex_with`]).
pub const NO_WITNESS: u32 = u32::MAX;

/// [`overlap_convex`] with a face remembered between calls for the same pair of bodies (in the
/// same order): `witness` holds the face of A (its index) or of B (index | 1 << 31) that
/// separated them, or served as the reference face, at the last call; or [`NO_WITNESS`]. If the
/// other body still does not reach below that face's plane (its exact depth, within the
/// clipping tolerance), the call ends there (about 15 dot products); if it does, the face is the
/// reference face again and both bodies' face scans are skipped. Otherwise (no witness) the whole
/// test runs and remembers the face that separated them or the reference face; a pair found
/// apart only by clipping remembers nothing. Bodies move little between steps, so most
/// separated pairs of a settling bed end at once. Apart, the result is the same either way (a
/// face the other body does not reach below leaves no overlap whatever the other planes do);
/// touching, it is the same polyhedron clipped in another order: equal to round-off.
pub fn overlap_convex_with(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    q: Quat,
    t: Vec3,
    witness: &mut u32,
    scratch: &mut ClipScratch,
) -> Option<Overlap> {
    if !scratch.clip_pair(a, b, q, t, witness) {
        return None;
    }
    let o = scratch.integrate()?;
    Some(if scratch.in_b {
        // back from B's frame
        Overlap {
            volume: o.volume,
            centroid: q * o.centroid + t,
            area_vector: q * o.area_vector,
        }
    } else {
        o
    })
}

/// The part of A (in its own frame) inside the convex region {x : nᵢ·x ≤ dᵢ for every plane}
/// (e.g. a tetrahedron's four faces, outward): volume and centroid, exact to round-off, and the
/// vector area of the region's faces inside A. `None` when nothing is left. The planes' normals
/// need not be unit.
pub fn overlap_planes(a: &ConvexPolyhedron, planes: &[(Vec3, Real)], scratch: &mut ClipScratch) -> Option<Overlap> {
    let eps = CLIP_TOLERANCE * a.bounding_radius;
    scratch.in_b = false;
    scratch.load(a, 0.0);
    for &(n, d) in planes {
        let len = n.length();
        if !len.is_finite() || len <= 0.0 || !d.is_finite() {
            return None;
        }
        if matches!(scratch.clip(n / len, d / len, eps), clip::Clip::Empty) {
            return None;
        }
    }
    scratch.integrate()
}

/// Overlap of a convex polyhedron (in its frame) with the solid half-space {x : n·x < d} inside
/// the prism {x : mₖ·x ≤ eₖ} of `sides` (the part of a body behind one wall triangle; `n` and
/// every mₖ unit, in the same frame): S is the cap on the half-space's plane only, the prism's
/// sides being no contact surface. When no side cuts the piece, the result is
/// [`overlap_halfspace`]'s, bit for bit.
pub fn overlap_halfspace_prism(
    a: &ConvexPolyhedron,
    n: Vec3,
    d: Real,
    sides: &[(Vec3, Real)],
    scratch: &mut ClipScratch,
) -> Option<Overlap> {
    let eps = CLIP_TOLERANCE * a.bounding_radius;
    // a side the body lies wholly beyond leaves nothing, without clipping
    if sides
        .iter()
        .any(|&(m, e)| m.dot(a.centre) - e - a.bounding_radius > -eps)
    {
        return None;
    }
    if !scratch.clip_halfspace(a, n, d) {
        return None;
    }
    for &(m, e) in sides {
        // a side clear of the whole body cuts nothing
        if m.dot(a.centre) - e + a.bounding_radius < -eps {
            continue;
        }
        if matches!(scratch.clip_side(m, e, eps), clip::Clip::Empty) {
            return None;
        }
    }
    scratch.integrate()
}

/// Overlap of a convex polyhedron (in its frame) with the solid half-space {x : n·x < d} (`n`
/// unit, given in the same frame): P is the part of the body in the half-space, S = (cap area) ×
/// n. `scratch`: the caller's working space (see [`ClipScratch`]).
pub fn overlap_halfspace(a: &ConvexPolyhedron, n: Vec3, d: Real, scratch: &mut ClipScratch) -> Option<Overlap> {
    if scratch.clip_halfspace(a, n, d) {
        scratch.integrate()
    } else {
        None
    }
}
