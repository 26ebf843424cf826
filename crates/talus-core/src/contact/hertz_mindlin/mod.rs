//! Hertz–Mindlin with Tsuji-type damping, incremental tangential history, the Coulomb cap and
//! EPSD2 rolling resistance, exactly as LIGGGHTS 3.8 evaluates `gran model hertz tangential
//! history` (docs/sphere-physics.md §6.2–6.4), for sphere pairs and sphere–wall contacts (§7.1).
//!
//! One source, generic over the number type ([`crate::simd`]): [`contact_force`] at [`Real`] is
//! the law of one contact ([`pair_force`], [`wall_force`]); at four lanes it is the batched
//! sphere kernel of [`batch`], which gives each lane the f64 result bit for bit. Branches on
//! per-contact values are per-lane selects between values computed as the scalar law computes
//! them (plain branches at one lane, [`SimdReal::needs`]); the options and `update` are the same
//! for every lane and stay branches.

pub mod batch;

use super::{rolling, ContactOptions, History, PairForce};
use crate::geometry::SurfaceKinematics;
use crate::material::PairParams;
use crate::math::SQRT_5_6;
use crate::simd::{SimdReal, SimdVec3};
use crate::{Real, Vec3};

/// The pair parameters the law reads, per lane (see [`PairParams`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Params<N> {
    /// Effective Young's modulus Y*.
    pub yeff: N,
    /// Effective shear modulus G*.
    pub geff: N,
    /// Damping exponent β.
    pub beta: N,
    /// Sliding friction μ.
    pub friction: N,
    /// Rolling friction μr (EPSD2; 0: none).
    pub rolling_friction: N,
}

impl Params<Real> {
    /// The law's parameters of one material pair.
    #[inline(always)]
    pub fn of(p: &PairParams) -> Self {
        Params {
            yeff: p.yeff,
            geff: p.geff,
            beta: p.beta,
            friction: p.friction,
            rolling_friction: p.rolling_friction,
        }
    }
}

/// Normal and tangential force of one contact, before torques.
#[derive(Clone, Copy, Debug)]
pub struct NormalTangential<N: SimdReal = Real> {
    /// Total normal force (elastic + damping), + repulsive (§6.2).
    pub fn_total: N,
    /// Tangential force on body i (§6.3).
    pub ft: N::Vec3,
    /// Incremental tangential stiffness k_t = 8 Geff sqrt(R* δ) (used by EPSD2).
    pub kt: N,
}

/// Force on body i and torques on both bodies of a contact.
#[derive(Clone, Copy, Debug)]
pub struct Forces<N: SimdReal = Real> {
    /// Force on body i (the force on j is its negative).
    pub force: N::Vec3,
    /// Torque on body i.
    pub torque_i: N::Vec3,
    /// Torque on body j.
    pub torque_j: N::Vec3,
}

/// The normal (§6.2) and tangential (§6.3) parts; `shear` is the tangential spring s, advanced
/// when `update` (false only during the setup force evaluation, §4.1, when the history is read
/// but not advanced).
#[inline(always)]
pub fn normal_tangential_of<N: SimdReal>(
    p: &Params<N>,
    opt: &ContactOptions,
    k: &SurfaceKinematics<N>,
    shear: &mut N::Vec3,
    dt: Real,
    update: bool,
) -> NormalTangential<N> {
    // §6.2 normal: Hertz with damping from restitution.
    let sqrtval = (k.reff * k.delta).sqrt();
    let sn = N::splat(2.0) * p.yeff * sqrtval;
    let st = N::splat(8.0) * p.geff * sqrtval;
    let kn = N::splat(4.0 / 3.0) * p.yeff * sqrtval;
    let kt = st;
    let c = N::splat(-2.0 * SQRT_5_6) * p.beta;
    let gamman = c * (sn * k.meff).sqrt();
    let gammat = if opt.tangential_damping {
        c * (st * k.meff).sqrt()
    } else {
        N::splat(0.0)
    };
    let fn_damping = -gamman * k.vn;
    let fn_contact = kn * k.delta;
    let mut fn_total = fn_damping + fn_contact;
    if opt.limit_force {
        let zero = N::splat(0.0);
        fn_total = N::select(zero.simd_gt(fn_total), zero, fn_total);
    }

    // §6.3 tangential: increment, then project onto the tangent plane (no magnitude restoration).
    let mut s = *shear;
    if update {
        s = s + k.vtr.scale(N::splat(dt));
        let rsht = s.dot(k.n);
        s = s - k.n.scale(rsht);
    }
    let shrmag = s.length();
    let ft_friction = p.friction * fn_total.abs();
    let ft_shear = kt * shrmag;
    let ft_el = s.scale(-kt);
    // Stick: elastic plus viscous. Gross slip: the elastic force capped (none from a zero
    // spring), the spring rescaled, no viscous term.
    let mut ft = ft_el - k.vtr.scale(gammat);
    let slip = ft_shear.simd_gt(ft_friction);
    if N::needs(slip) {
        let nonzero = shrmag.simd_ne(N::splat(0.0));
        let ft_slip = N::Vec3::select(nonzero, ft_el.scale(ft_friction / ft_shear), N::Vec3::default());
        ft = N::Vec3::select(slip, ft_slip, ft);
        if update {
            s = N::Vec3::select(slip & nonzero, (-ft).unscale(kt), s);
        }
    }
    if update {
        *shear = s;
    }
    NormalTangential { fn_total, ft, kt }
}

/// The whole contact: force on i, torques on i and j (§6.3), and EPSD2 rolling resistance
/// (§6.4) where μr > 0, with `omega_rel` = ω_i − ω_j for a pair, (c/r)·ω_i for a wall (§7.3).
/// `shear` and `roll` are the contact's history (the rolling spring M is read and written only
/// where μr > 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn contact_force<N: SimdReal>(
    p: &Params<N>,
    opt: &ContactOptions,
    k: &SurfaceKinematics<N>,
    omega_rel: N::Vec3,
    shear: &mut N::Vec3,
    roll: &mut N::Vec3,
    dt: Real,
    update: bool,
) -> Forces<N> {
    let nt = normal_tangential_of(p, opt, k, shear, dt, update);
    let force = k.n.scale(nt.fn_total) + nt.ft;
    let tor = k.n.cross(nt.ft);
    let mut torque_i = tor.scale(-k.arm_i);
    let mut torque_j = tor.scale(-k.arm_j);
    let rolling = p.rolling_friction.simd_gt(N::splat(0.0));
    if N::any(rolling) {
        let mut m_hist = *roll;
        let m = rolling::epsd2(
            p.rolling_friction,
            omega_rel,
            k.n,
            nt.kt,
            k.reff,
            nt.fn_total,
            &mut m_hist,
            dt,
            update,
        );
        *roll = N::Vec3::select(rolling, m_hist, *roll);
        torque_i = N::Vec3::select(rolling, torque_i - m, torque_i);
        torque_j = N::Vec3::select(rolling, torque_j + m, torque_j);
    }
    Forces {
        force,
        torque_i,
        torque_j,
    }
}

/// [`normal_tangential_of`] for one contact.
#[inline]
pub fn normal_tangential(
    p: &PairParams,
    opt: &ContactOptions,
    k: &SurfaceKinematics,
    shear: &mut Vec3,
    dt: Real,
    update: bool,
) -> NormalTangential {
    normal_tangential_of(&Params::of(p), opt, k, shear, dt, update)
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
    let f = contact_force(
        &Params::of(p),
        opt,
        k,
        omega_rel,
        &mut hist.shear,
        &mut hist.roll,
        dt,
        update,
    );
    PairForce {
        force: f.force,
        torque_i: f.torque_i,
        torque_j: f.torque_j,
    }
}

/// Sphere–wall contact: force and torque on the particle (§7.1), the pair law with the wall as
/// body j. `omega_roll` is the rolling rate the wall rolling model uses, (c/r)·ω_i (§7.3).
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
    let f = contact_force(
        &Params::of(p),
        opt,
        k,
        omega_roll,
        &mut hist.shear,
        &mut hist.roll,
        dt,
        update,
    );
    (f.force, f.torque_i)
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
