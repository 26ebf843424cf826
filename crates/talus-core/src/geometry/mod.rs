//! Contact geometry and kinematics: one file per shape pair, pure functions (the only state, a
//! mesh pair's remembered separating face and the clipping's scratch space, is the caller's).

pub mod convex;
pub mod mesh_mesh;
pub mod mesh_plane;
pub mod mesh_triangle;
pub mod nonconvex;
pub mod sphere_mesh;
pub mod sphere_plane;
pub mod sphere_sphere;
pub mod sphere_trimesh;

use crate::simd::SimdReal;
use crate::{Real, Vec3};

/// The point of the segment `a`–`b` nearest to `x`, with its parameter s in [0, 1] (a + s (b − a)).
#[inline]
pub fn nearest_on_segment(a: Vec3, b: Vec3, x: Vec3) -> (Real, Vec3) {
    let e = b - a;
    let s = ((x - a).dot(e) / e.dot(e)).clamp(0.0, 1.0);
    (s, a + e * s)
}

/// Measured geometry of one overlap region of two bodies (or a body and a wall), in world
/// coordinates: what the volumetric law (docs/volumetric-model.md) needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeContact {
    /// Overlap volume V° [m³].
    pub volume: Real,
    /// Contact centre x_c (centroid of the overlap).
    pub centre: Vec3,
    /// Vector area S, from j into i; |S| = A_c.
    pub area_vector: Vec3,
}

/// What a contact law needs to know about one contact (LIGGGHTS's "surface model" output), for
/// one contact (`N` = [`Real`]) or a batch of lanes (`N` = [`crate::simd::F64x4`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceKinematics<N: SimdReal = Real> {
    /// Unit normal, pointing from j (or the wall) to i.
    pub n: N::Vec3,
    /// Overlap δ > 0 [m].
    pub delta: N,
    /// Normal relative velocity v_r·n (< 0 approaching) [m/s].
    pub vn: N,
    /// Relative tangential velocity of the material points at the contact [m/s].
    pub vtr: N::Vec3,
    /// Effective radius R* [m].
    pub reff: N,
    /// Effective mass [kg].
    pub meff: N,
    /// Lever arm of body i, centre to the contact mid-plane, r_i − δ/2 [m].
    pub arm_i: N,
    /// Lever arm of body j [m] (0 for walls).
    pub arm_j: N,
}
