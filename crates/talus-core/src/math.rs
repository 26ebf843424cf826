//! Scalar and vector aliases used throughout Talus (f64 everywhere).

/// The floating-point type of all physics.
pub type Real = f64;
/// A 3-vector of [`Real`].
pub type Vec3 = glam::DVec3;
/// A unit quaternion of [`Real`] (orientation).
pub type Quat = glam::DQuat;

/// sqrt(5/6) as LIGGGHTS writes it (sphere-physics.md §6.2).
pub const SQRT_5_6: Real = 0.912_870_929_175_276_855_761_616_304_668;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// True when `p` lies inside or on the box.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        p.x >= self.min.x
            && p.y >= self.min.y
            && p.z >= self.min.z
            && p.x <= self.max.x
            && p.y <= self.max.y
            && p.z <= self.max.z
    }
}
