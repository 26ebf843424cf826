//! Contact geometry and kinematics: one file per shape pair, pure functions (the only state, a
//! mesh pair's remembered separating face and the clipping's scratch space, is the caller's).

pub mod convex;
pub mod mesh_mesh;
pub mod mesh_plane;
pub mod sphere_plane;
pub mod sphere_sphere;

use crate::{Real, Vec3};

/// What a contact law needs to know about one contact (LIGGGHTS's "surface model" output).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceKinematics {
    /// Unit normal, pointing from j (or the wall) to i.
    pub n: Vec3,
    /// Overlap δ > 0 [m].
    pub delta: Real,
    /// Normal relative velocity v_r·n (< 0 approaching) [m/s].
    pub vn: Real,
    /// Relative tangential velocity of the material points at the contact [m/s].
    pub vtr: Vec3,
    /// Effective radius R* [m].
    pub reff: Real,
    /// Effective mass [kg].
    pub meff: Real,
    /// Lever arm of body i, centre to the contact mid-plane, r_i − δ/2 [m].
    pub arm_i: Real,
    /// Lever arm of body j [m] (0 for walls).
    pub arm_j: Real,
}
