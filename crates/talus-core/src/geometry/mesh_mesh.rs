//! Mesh particle against mesh particle: exact overlap of two convex polyhedra, computed in the
//! first body's frame (no per-step rebuild of either body's data), returned in world frame.

use super::convex::{overlap_convex_with, ClipScratch, ConvexPolyhedron};
use super::VolumeContact;
use crate::{Quat, Vec3};

/// Overlap of body i (polyhedron `a`, centre of mass `xi`, orientation `qi`) with body j.
/// `witness`: the face the pair remembered from the last call (see [`overlap_convex_with`];
/// `NO_WITNESS` to start), updated. `scratch`: the caller's clipping space (one per thread or
/// task).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn contact(
    a: &ConvexPolyhedron,
    xi: Vec3,
    qi: Quat,
    b: &ConvexPolyhedron,
    xj: Vec3,
    qj: Quat,
    witness: &mut u32,
    scratch: &mut ClipScratch,
) -> Option<VolumeContact> {
    let inv = qi.inverse();
    let ov = overlap_convex_with(a, b, inv * qj, inv * (xj - xi), witness, scratch)?;
    Some(VolumeContact {
        volume: ov.volume,
        centre: xi + qi * ov.centroid,
        area_vector: qi * ov.area_vector,
    })
}
