//! EPSD2 rolling resistance (LIGGGHTS `rolling_friction epsd2`, docs/sphere-physics.md §6.4),
//! generic over the number type like the Hertz–Mindlin law that calls it.

use crate::simd::{SimdReal, SimdVec3};
use crate::Real;

/// Advances the rolling spring and returns the rolling torque M' (subtract from body i, add to
/// body j). `omega_rel` is ω_i − ω_j for a pair, (c/r)·ω_i for a wall (§7.3); its twisting
/// part is removed. `fn_total` is the total normal force (its absolute value caps M').
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn epsd2<N: SimdReal>(
    mu_r: N,
    omega_rel: N::Vec3,
    n: N::Vec3,
    kt: N,
    reff: N,
    fn_total: N,
    hist: &mut N::Vec3,
    dt: Real,
    update: bool,
) -> N::Vec3 {
    let w_t = omega_rel - n.scale(omega_rel.dot(n));
    let kr = kt * reff * reff;
    let mut m = *hist + w_t.scale(N::splat(dt)).scale(kr);
    let m_max = fn_total.abs() * reff * mu_r;
    let mag = m.length();
    let capped = mag.simd_gt(m_max);
    if N::needs(capped) {
        m = N::Vec3::select(capped, m.scale(m_max / mag), m);
    }
    if update {
        *hist = m;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn capped_at_mu_r_reff_fn_and_ignores_twist() {
        let mut h = Vec3::ZERO;
        // pure twist about n: no rolling torque
        let m = epsd2(
            0.1,
            Vec3::new(0.0, 5.0, 0.0),
            Vec3::Y,
            1e5,
            0.01,
            2.0,
            &mut h,
            1e-6,
            true,
        );
        assert_eq!(m, Vec3::ZERO);
        // fast rolling: capped
        let m = epsd2(
            0.1,
            Vec3::new(1e6, 0.0, 0.0),
            Vec3::Y,
            1e5,
            0.01,
            -2.0,
            &mut h,
            1e-6,
            true,
        );
        assert!((m.length() - 2.0 * 0.01 * 0.1).abs() < 1e-15);
        assert_eq!(h, m);
    }
}
