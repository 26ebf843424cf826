//! Mesh particle against a plane wall: the part of the convex body behind the plane, computed
//! in the body frame. The wall's solid side is n̂·(x − p) < 0.

use super::convex::{overlap_halfspace, ClipScratch, ConvexPolyhedron};
use super::VolumeContact;
use crate::{Quat, Vec3};

/// Overlap of the body (polyhedron `a` at centre of mass `x`, orientation `q`) with the solid
/// half-space behind the plane through `point` with unit normal `normal`. `scratch`: the
/// caller's clipping space (one per thread or task).
#[inline]
pub fn contact(
    a: &ConvexPolyhedron,
    x: Vec3,
    q: Quat,
    point: Vec3,
    normal: Vec3,
    scratch: &mut ClipScratch,
) -> Option<VolumeContact> {
    // n̂·(x + q y − p) < 0  ⇔  (q⁻¹ n̂)·y < n̂·(p − x)
    let ov = overlap_halfspace(a, q.inverse() * normal, normal.dot(point - x), scratch)?;
    Some(VolumeContact {
        volume: ov.volume,
        centre: x + q * ov.centroid,
        area_vector: q * ov.area_vector,
    })
}
