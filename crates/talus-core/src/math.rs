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

/// Periodic axes of a box (`[domain] periodic`): a particle leaving through one face comes back
/// through the opposite one (wrapped at the neighbour rebuilds), and a pair meets through the
/// nearest image. The box must be over twice a pair's reach along each periodic axis, so that
/// the nearest image is the only one in reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Periodic {
    /// Lower corner of the box.
    pub min: Vec3,
    /// Edge lengths of the box.
    pub len: Vec3,
    /// Which axes are periodic.
    pub axes: [bool; 3],
}

impl Periodic {
    /// The lattice vector (whole box lengths on the periodic axes) nearest to `d`.
    #[inline]
    pub fn shift(&self, d: Vec3) -> Vec3 {
        let mut s = Vec3::ZERO;
        for a in 0..3 {
            if self.axes[a] {
                s[a] = (d[a] / self.len[a]).round() * self.len[a];
            }
        }
        s
    }

    /// The image of `xj` nearest to `xi`.
    #[inline]
    pub fn image(&self, xi: Vec3, xj: Vec3) -> Vec3 {
        xj + self.shift(xi - xj)
    }

    /// `x` moved by whole box lengths into [min, min + len) on the periodic axes.
    #[inline]
    pub fn wrap(&self, x: Vec3) -> Vec3 {
        let mut y = x;
        for a in 0..3 {
            if self.axes[a] {
                let k = ((x[a] - self.min[a]) / self.len[a]).floor();
                y[a] = x[a] - k * self.len[a];
                // rounding can leave it a hair outside
                if y[a] >= self.min[a] + self.len[a] {
                    y[a] -= self.len[a];
                }
                if y[a] < self.min[a] {
                    y[a] = self.min[a];
                }
            }
        }
        y
    }

    /// The nearest image of `xj` to `xi` when `p` is periodic, else `xj` itself (the same
    /// bits).
    #[inline]
    pub fn image_of(p: Option<&Periodic>, xi: Vec3, xj: Vec3) -> Vec3 {
        match p {
            Some(p) => p.image(xi, xj),
            None => xj,
        }
    }
}
