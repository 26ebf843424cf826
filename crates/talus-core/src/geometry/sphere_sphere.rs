//! Sphere–sphere contact kinematics (sphere-physics.md §6, §6.1).

use super::SurfaceKinematics;
use crate::{Real, Vec3};

/// One sphere of a pair: radius, mass, velocity, spin.
#[derive(Clone, Copy, Debug)]
pub struct SphereBody {
    /// Radius.
    pub r: Real,
    /// Mass.
    pub m: Real,
    /// Velocity.
    pub v: Vec3,
    /// Angular velocity.
    pub w: Vec3,
}

/// Kinematics of an overlapping pair. `dx = x_i − x_j`, `rsq = |dx|²` with `rsq < (r_i + r_j)²`
/// checked by the caller (the strict contact test of §5.2).
#[inline]
pub fn kinematics(dx: Vec3, rsq: Real, i: &SphereBody, j: &SphereBody) -> SurfaceKinematics {
    kinematics_with(dx, rsq, i, j, effective_radius(i.r, j.r), effective_mass(i.m, j.m))
}

/// R* = r_i r_j / (r_i + r_j), in LIGGGHTS's order (a per-pair constant).
#[inline]
pub fn effective_radius(ri: Real, rj: Real) -> Real {
    ri * rj / (ri + rj)
}

/// m* = m_i m_j / (m_i + m_j), in LIGGGHTS's order (a per-pair constant).
#[inline]
pub fn effective_mass(mi: Real, mj: Real) -> Real {
    mi * mj / (mi + mj)
}

/// [`kinematics`] with the pair's R* and m* precomputed (the same bits).
#[inline]
pub fn kinematics_with(
    dx: Vec3,
    rsq: Real,
    i: &SphereBody,
    j: &SphereBody,
    reff: Real,
    meff: Real,
) -> SurfaceKinematics {
    let r = rsq.sqrt();
    let rinv = 1.0 / r;
    let n = dx * rinv;
    // §6.1 surface model
    let vr = i.v - j.v;
    let vn = vr.dot(n);
    let vt = vr - n * vn;
    let delta = (i.r + j.r) - r;
    let arm_i = i.r - 0.5 * delta;
    let arm_j = j.r - 0.5 * delta;
    let w = (i.w * arm_i + j.w * arm_j) * rinv;
    let vtr = vt + dx.cross(w);
    SurfaceKinematics {
        n,
        delta,
        vn,
        vtr,
        reff,
        meff,
        arm_i,
        arm_j,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_point_velocity_is_tangential_and_flip_symmetric() {
        let a = SphereBody {
            r: 0.005,
            m: 1e-3,
            v: Vec3::new(0.2, -1.0, 0.1),
            w: Vec3::new(0.0, 30.0, 200.0),
        };
        let b = SphereBody {
            r: 0.008,
            m: 5e-3,
            v: Vec3::ZERO,
            w: Vec3::new(50.0, 0.0, -100.0),
        };
        let dx = Vec3::new(0.003, 0.0127, 0.001) * 0.99;
        let k = kinematics(dx, dx.length_squared(), &a, &b);
        assert!(k.vtr.dot(k.n).abs() < 1e-14);
        assert!(k.delta > 0.0);
        let f = kinematics(-dx, dx.length_squared(), &b, &a);
        // the other orientation negates every vector and keeps every scalar, bit for bit (§5.2)
        assert_eq!(f.n, -k.n);
        assert_eq!(f.vtr, -k.vtr);
        assert_eq!(f.vn.to_bits(), k.vn.to_bits());
        assert_eq!(f.delta.to_bits(), k.delta.to_bits());
        assert_eq!(f.reff.to_bits(), k.reff.to_bits());
        assert_eq!(f.meff.to_bits(), k.meff.to_bits());
    }
}
