//! Hertz–Mindlin with Tsuji-type damping, incremental tangential history and the Coulomb cap,
//! exactly as LIGGGHTS 3.8 evaluates `gran model hertz tangential history`
//! (sphere-physics.md §6.2–6.3), for sphere pairs and sphere–wall contacts (§7.1).

use super::{rolling, ContactOptions, History, PairForce};
use crate::geometry::SurfaceKinematics;
use crate::material::PairParams;
use crate::math::SQRT_5_6;
use crate::{Real, Vec3};

/// Normal and tangential force of one contact, before torques.
#[derive(Clone, Copy, Debug)]
pub struct NormalTangential {
    /// Total normal force (elastic + damping), + repulsive (§6.2).
    pub fn_total: Real,
    /// Tangential force on body i (§6.3).
    pub ft: Vec3,
    /// Incremental tangential stiffness k_t = 8 Geff sqrt(R* δ) (used by EPSD2).
    pub kt: Real,
}

/// The normal (§6.2) and tangential (§6.3) parts. `update` is false only during the setup force
/// evaluation (§4.1), when the history is read but not advanced.
#[inline]
pub fn normal_tangential(
    p: &PairParams,
    opt: &ContactOptions,
    k: &SurfaceKinematics,
    shear: &mut Vec3,
    dt: Real,
    update: bool,
) -> NormalTangential {
    // §6.2 normal: Hertz with damping from restitution.
    let sqrtval = (k.reff * k.delta).sqrt();
    let sn = 2.0 * p.yeff * sqrtval;
    let st = 8.0 * p.geff * sqrtval;
    let kn = 4.0 / 3.0 * p.yeff * sqrtval;
    let kt = st;
    let gamman = -2.0 * SQRT_5_6 * p.beta * (sn * k.meff).sqrt();
    let gammat = if opt.tangential_damping {
        -2.0 * SQRT_5_6 * p.beta * (st * k.meff).sqrt()
    } else {
        0.0
    };
    let fn_damping = -gamman * k.vn;
    let fn_contact = kn * k.delta;
    let mut fn_total = fn_damping + fn_contact;
    if opt.limit_force && fn_total < 0.0 {
        fn_total = 0.0;
    }

    // §6.3 tangential: increment, then project onto the tangent plane (no magnitude restoration).
    let mut s = *shear;
    if update {
        s += k.vtr * dt;
        let rsht = s.dot(k.n);
        s -= k.n * rsht;
    }
    let shrmag = s.length();
    let ft_friction = p.friction * fn_total.abs();
    let ft_shear = kt * shrmag;
    let ft_el = -kt * s;
    let ft = if ft_shear > ft_friction {
        // Gross slip: cap the elastic force, rescale the spring, no viscous term.
        if shrmag != 0.0 {
            let ft = ft_el * (ft_friction / ft_shear);
            if update {
                s = -ft / kt;
            }
            ft
        } else {
            Vec3::ZERO
        }
    } else {
        ft_el - gammat * k.vtr
    };
    if update {
        *shear = s;
    }
    NormalTangential { fn_total, ft, kt }
}

/// Full pair contact of two spheres: force on i, torques on both (§6.3, §6.4).
/// `omega_rel` is ω_i − ω_j (used only by rolling resistance).
#[inline]
pub fn pair_force(
    p: &PairParams,
    opt: &ContactOptions,
    k: &SurfaceKinematics,
    omega_rel: Vec3,
    hist: &mut History,
    dt: Real,
    update: bool,
) -> PairForce {
    let nt = normal_tangential(p, opt, k, &mut hist.shear, dt, update);
    let force = k.n * nt.fn_total + nt.ft;
    let tor = k.n.cross(nt.ft);
    let mut torque_i = -k.arm_i * tor;
    let mut torque_j = -k.arm_j * tor;
    if p.rolling_friction > 0.0 {
        let m = rolling::epsd2(
            p.rolling_friction,
            omega_rel,
            k.n,
            nt.kt,
            k.reff,
            nt.fn_total,
            &mut hist.roll,
            dt,
            update,
        );
        torque_i -= m;
        torque_j += m;
    }
    PairForce {
        force,
        torque_i,
        torque_j,
    }
}

/// Sphere–wall contact: force and torque on the particle (§7.1). `omega_roll` is the rolling
/// rate the wall rolling model uses, (c/r)·ω_i (§7.3).
#[inline]
pub fn wall_force(
    p: &PairParams,
    opt: &ContactOptions,
    k: &SurfaceKinematics,
    omega_roll: Vec3,
    hist: &mut History,
    dt: Real,
    update: bool,
) -> (Vec3, Vec3) {
    let nt = normal_tangential(p, opt, k, &mut hist.shear, dt, update);
    let force = k.n * nt.fn_total + nt.ft;
    let mut torque = -k.arm_i * k.n.cross(nt.ft);
    if p.rolling_friction > 0.0 {
        torque -= rolling::epsd2(
            p.rolling_friction,
            omega_roll,
            k.n,
            nt.kt,
            k.reff,
            nt.fn_total,
            &mut hist.roll,
            dt,
            update,
        );
    }
    (force, torque)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Interaction, Material, PairParams};

    fn params(e: f64, mu: f64) -> PairParams {
        let m = Material {
            name: "m".into(),
            density: 2500.0,
            youngs_modulus: 1e8,
            poisson_ratio: 0.0,
        };
        PairParams::new(
            &m,
            &m,
            &Interaction {
                restitution: e,
                friction: mu,
                rolling_friction: 0.0,
            },
        )
    }

    fn kin(delta: f64, vn: f64, vtr: Vec3) -> SurfaceKinematics {
        SurfaceKinematics {
            n: Vec3::Y,
            delta,
            vn,
            vtr,
            reff: 0.005,
            meff: 0.005,
            arm_i: 0.01 - delta / 2.0,
            arm_j: 0.01 - delta / 2.0,
        }
    }

    #[test]
    fn elastic_normal_force_is_hertz() {
        // F = 4/3 Yeff sqrt(R*) δ^1.5 with no damping for e = 1.
        let p = params(1.0, 0.0);
        let mut s = Vec3::ZERO;
        let d = 1e-5;
        let nt = normal_tangential(
            &p,
            &ContactOptions::default(),
            &kin(d, -1.0, Vec3::ZERO),
            &mut s,
            1e-6,
            true,
        );
        let hertz = 4.0 / 3.0 * 0.5e8 * 0.005f64.sqrt() * d.powf(1.5);
        assert!((nt.fn_total - hertz).abs() < 1e-12 * hertz);
    }

    #[test]
    fn coulomb_cap_and_spring_rescale_in_slip() {
        let p = params(0.5, 0.3);
        let mut s = Vec3::new(1e-3, 0.0, 0.0); // a huge spring: must slip
        let nt = normal_tangential(
            &p,
            &ContactOptions::default(),
            &kin(1e-5, 0.0, Vec3::ZERO),
            &mut s,
            1e-6,
            true,
        );
        assert!((nt.ft.length() - 0.3 * nt.fn_total.abs()).abs() < 1e-12 * nt.fn_total.abs());
        assert!(nt.ft.x < 0.0);
        // the spring is rescaled so that k_t |s| = μ |F_n|
        assert!((nt.kt * s.length() - 0.3 * nt.fn_total.abs()).abs() < 1e-12);
    }

    #[test]
    fn setup_evaluation_does_not_touch_history() {
        let p = params(0.5, 0.3);
        let mut s = Vec3::new(1e-9, 0.0, 0.0);
        let before = s;
        normal_tangential(
            &p,
            &ContactOptions::default(),
            &kin(1e-5, 0.1, Vec3::X),
            &mut s,
            1e-6,
            false,
        );
        assert_eq!(s, before);
    }

    #[test]
    fn limit_force_clamps_attraction() {
        let p = params(0.1, 0.0);
        let mut s = Vec3::ZERO;
        let k = kin(1e-9, 5.0, Vec3::ZERO); // separating fast at tiny overlap: attractive
        let free = normal_tangential(&p, &ContactOptions::default(), &k, &mut s, 1e-6, true);
        assert!(free.fn_total < 0.0);
        let opt = ContactOptions {
            limit_force: true,
            ..Default::default()
        };
        assert_eq!(normal_tangential(&p, &opt, &k, &mut s, 1e-6, true).fn_total, 0.0);
    }
}
