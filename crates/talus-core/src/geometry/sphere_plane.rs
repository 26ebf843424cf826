//! Sphere against a one-sided infinite plane (sphere-physics.md §7.1–7.3). The plane is solid
//! on the side opposite its normal; a sphere whose centre has crossed it is still pushed back
//! along the normal.

use super::SurfaceKinematics;
use crate::{Real, Vec3};

/// Kinematics of a sphere touching the plane through `point` with unit `normal`, moving with
/// `v_wall`; `None` when it does not touch (touching counts as contact, §7.2). The second value
/// is the rolling rate for the wall rolling model, (c/r)·ω (§7.3).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn kinematics(
    x: Vec3,
    radius: Real,
    mass: Real,
    v: Vec3,
    w: Vec3,
    point: Vec3,
    normal: Vec3,
    v_wall: Vec3,
) -> Option<(SurfaceKinematics, Vec3)> {
    let s = (x - point).dot(normal); // signed centre distance
    if s > radius {
        return None;
    }
    Some(surface(radius, mass, v, w, s, normal * s, normal, v_wall))
}

/// The kinematics of a sphere whose centre lies at signed distance `s` ≤ `radius` from a
/// surface point, `dvec` (of length |s|) from that point to the centre, `normal` the
/// surface's normal there (used when the centre is on or behind the surface), the surface
/// point moving with `v_wall`: planes, and the faces, edges and corners of wall meshes (§7.4,
/// the same law). The second value is the rolling rate (c/r)·ω (§7.3).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn surface(
    radius: Real,
    mass: Real,
    v: Vec3,
    w: Vec3,
    s: Real,
    dvec: Vec3,
    normal: Vec3,
    v_wall: Vec3,
) -> (SurfaceKinematics, Vec3) {
    let delta_w = radius - s;
    let r = radius - delta_w;
    let arm = radius - 0.5 * delta_w;
    let vr = v - v_wall;
    // LIGGGHTS's form (§7.1) while the centre is in front of the plane; on or behind it
    // (runaway) the normal is the plane's and the lever is taken directly
    let regular = r > 1e-12 * radius;
    let (n, wv) = if regular {
        let rinv = 1.0 / r;
        (dvec * rinv, w * arm * rinv)
    } else {
        (normal, w * arm / radius.max(Real::MIN_POSITIVE))
    };
    let vn = vr.dot(n);
    let vt = vr - n * vn;
    let vtr = if regular {
        vt + dvec.cross(wv)
    } else {
        vt + n.cross(w * arm)
    };
    (
        SurfaceKinematics {
            n,
            delta: radius - r,
            vn,
            vtr,
            reff: radius,
            meff: mass,
            arm_i: arm,
            arm_j: 0.0,
        },
        wv,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_counts_and_separated_does_not() {
        let p = Vec3::ZERO;
        let nrm = Vec3::Y;
        assert!(kinematics(
            Vec3::new(0.0, 0.005, 0.0),
            0.005,
            1.0,
            Vec3::ZERO,
            Vec3::ZERO,
            p,
            nrm,
            Vec3::ZERO
        )
        .is_some());
        assert!(kinematics(
            Vec3::new(0.0, 0.0051, 0.0),
            0.005,
            1.0,
            Vec3::ZERO,
            Vec3::ZERO,
            p,
            nrm,
            Vec3::ZERO
        )
        .is_none());
    }

    #[test]
    fn rolling_without_slip_has_zero_contact_velocity() {
        // v = ω × (c n) rolling: contact point at rest
        let r = 0.01;
        let x = Vec3::new(0.0, r - 1e-5, 0.0);
        let arm = r - 0.5e-5;
        let w = Vec3::new(0.0, 0.0, -3.0);
        let v = Vec3::new(3.0 * arm, 0.0, 0.0);
        let (k, roll) = kinematics(x, r, 1.0, v, w, Vec3::ZERO, Vec3::Y, Vec3::ZERO).unwrap();
        assert!(k.vtr.length() < 1e-12, "{:?}", k.vtr);
        assert!((k.delta - 1e-5).abs() < 1e-15);
        assert!(roll.z < w.z); // scaled by c/r > 1
    }

    #[test]
    fn centre_behind_the_plane_is_pushed_out_along_the_normal() {
        let (k, _) = kinematics(
            Vec3::new(0.0, -0.002, 0.0),
            0.01,
            1.0,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::Y,
            Vec3::ZERO,
        )
        .unwrap();
        assert!((k.n - Vec3::Y).length() < 1e-15);
        assert!((k.delta - 0.012).abs() < 1e-15);
    }
}
