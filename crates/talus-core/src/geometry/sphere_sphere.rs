//! Sphere–sphere contact kinematics (docs/sphere-physics.md §6, §6.1), generic over the number
//! type: one contact, or a batch of lanes (`contact::hertz_mindlin::batch`).

use super::SurfaceKinematics;
use crate::simd::{SimdReal, SimdVec3};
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
pub fn effective_radius<N: SimdReal>(ri: N, rj: N) -> N {
    ri * rj / (ri + rj)
}

/// m* = m_i m_j / (m_i + m_j), in LIGGGHTS's order (a per-pair constant).
#[inline]
pub fn effective_mass<N: SimdReal>(mi: N, mj: N) -> N {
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
    surface_model(dx, rsq, [i.r, j.r], [i.v, j.v], [i.w, j.w], reff, meff)
}

/// The surface model (§6.1) of [`kinematics_with`] from x_i − x_j = `dx` (|dx|² = `rsq`), the
/// radii, velocities and spins of bodies i and j, and the pair's R* and m*: one source for one
/// contact and for a batch of lanes.
#[inline(always)]
pub fn surface_model<N: SimdReal>(
    dx: N::Vec3,
    rsq: N,
    [ri, rj]: [N; 2],
    [vi, vj]: [N::Vec3; 2],
    [wi, wj]: [N::Vec3; 2],
    reff: N,
    meff: N,
) -> SurfaceKinematics<N> {
    let r = rsq.sqrt();
    let rinv = N::splat(1.0) / r;
    let n = dx.scale(rinv);
    let vr = vi - vj;
    let vn = vr.dot(n);
    let vt = vr - n.scale(vn);
    let delta = (ri + rj) - r;
    let half = N::splat(0.5);
    let arm_i = ri - half * delta;
    let arm_j = rj - half * delta;
    let w = (wi.scale(arm_i) + wj.scale(arm_j)).scale(rinv);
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
