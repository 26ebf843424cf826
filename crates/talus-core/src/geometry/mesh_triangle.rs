//! Mesh particle against one triangle of a wall mesh: the part of the convex body behind the
//! triangle's plane and inside the prism the triangle sweeps along its normal
//! (docs/volumetric-model.md, "Wall meshes"). The solid side is the one away from the body's
//! centre of mass, so a wall mesh can be touched from either side, as spheres touch it.
//!
//! Over coplanar triangles the prisms tile the plane, so the pieces of one flat patch add up to
//! the half-space overlap of a plane wall ([`super::mesh_plane`]); a body inside one prism gets
//! that result bit for bit.

use super::convex::{overlap_halfspace_prism, ClipScratch, ConvexPolyhedron};
use super::VolumeContact;
use crate::{Quat, Real, Vec3};

/// Overlap of the body (polyhedron `a` at centre of mass `x`, orientation `q`) with the solid
/// behind the triangle `corners` (world coordinates) of unit normal `normal` (either
/// orientation: the solid is the side away from `x`). `None` when they do not overlap or `x`
/// lies in the triangle's plane.
#[inline]
pub fn contact(
    a: &ConvexPolyhedron,
    x: Vec3,
    q: Quat,
    corners: [Vec3; 3],
    normal: Vec3,
    scratch: &mut ClipScratch,
) -> Option<VolumeContact> {
    let s = normal.dot(x - corners[0]);
    if s == 0.0 || !s.is_finite() {
        return None;
    }
    // the plane's normal towards the centre: the solid is n̂·(X − p) < 0
    let n = if s > 0.0 { normal } else { -normal };
    let qi = q.inverse();
    // the prism's sides, outward: (c_{k+1} − c_k) × n̂ for corners counter-clockwise about n̂
    let mut sides = [(Vec3::ZERO, 0.0 as Real); 3];
    for (k, side) in sides.iter_mut().enumerate() {
        let (u, v) = (corners[k], corners[(k + 1) % 3]);
        let m = (v - u).cross(normal).normalize_or_zero();
        if m == Vec3::ZERO {
            return None;
        }
        // world m·X ≤ m·u, with X = x + q y
        *side = (qi * m, m.dot(u - x));
    }
    // n̂·(x + q y − p) < 0  ⇔  (q⁻¹ n̂)·y < n̂·(p − x), as mesh_plane writes it
    let ov = overlap_halfspace_prism(a, qi * n, n.dot(corners[0] - x), &sides, scratch)?;
    Some(VolumeContact {
        volume: ov.volume,
        centre: x + q * ov.centroid,
        area_vector: q * ov.area_vector,
    })
}

/// The contacts of one flat patch, summed into one: volumes add, the centre is the
/// volume-weighted mean, the vector areas add. One piece is returned as it is.
pub fn combine(pieces: impl IntoIterator<Item = VolumeContact>) -> Option<VolumeContact> {
    let mut it = pieces.into_iter();
    let first = it.next()?;
    let Some(second) = it.next() else {
        return Some(first);
    };
    let (mut v, mut m, mut s) = (0.0, Vec3::ZERO, Vec3::ZERO);
    for c in [first, second].into_iter().chain(it) {
        v += c.volume;
        m += c.volume * c.centre;
        s += c.area_vector;
    }
    Some(VolumeContact {
        volume: v,
        centre: m / v,
        area_vector: s,
    })
}
