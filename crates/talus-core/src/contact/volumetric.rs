//! The volumetric contact law for mesh particles (the paper's eq. 7, volumetric-model.md
//! "Forces"), and its Hertz-exact variant `volumetric_hertz` (same measured geometry mapped to
//! Hertz: δ_eq = 2V°/A_c, R*_eq = A_c²/(4πV°)).
//!
//! Inputs are what the exact overlap geometry measures: overlap volume V°, contact centre x_c,
//! vector area S (n = S/|S| points from j into i, A_c = |S|), and the lever lengths
//! l = |x_c − X|. History: the stored tangential force, rotated onto the current tangent plane
//! with its magnitude kept, incremented by −k_t u_t dt and capped at μ F_n.

use super::{ContactOptions, History, MeshModel, PairForce};
use crate::material::PairParams;
use crate::math::SQRT_5_6;
use crate::{Real, Vec3};

pub use crate::geometry::VolumeContact;

/// A contact whose area A_c is below this times V°^(2/3) is engulfed: its normal S/|S| is not
/// defined (one body inside the other has S = 0 exactly; 1e-12 is far below any overlap a stable
/// run produces, where A_c is of the order of V°^(2/3) or larger).
pub const ENGULFED: Real = 1e-12;

/// Whether a contact of area `area` and volume `volume` > 0 is engulfed (see [`ENGULFED`]):
/// A_c ≤ ENGULFED V°^(2/3), compared cubed (no pow on every contact); a NaN area is.
pub fn engulfed(area: Real, volume: Real) -> bool {
    area.is_nan() || area * area * area <= ENGULFED * ENGULFED * ENGULFED * volume * volume
}

/// The bodies' kinematics at a contact: centres of mass, velocities, spins, masses.
#[derive(Clone, Copy, Debug)]
pub struct BodyState {
    /// Centre of mass.
    pub x: Vec3,
    /// Velocity.
    pub v: Vec3,
    /// Angular velocity (world).
    pub w: Vec3,
    /// Mass (`f64::INFINITY` for a wall).
    pub m: Real,
}

/// Force and torques of a volumetric contact on i (j gets −force and `torque_j`). `c_l` is the
/// pair's curvature factor C_l (the mean of the two shapes'); `wall` means j is a wall (l_j → ∞,
/// M* = m_i). Returns the contact's effective overlap δ° = V°/A_c alongside.
#[allow(clippy::too_many_arguments)]
pub fn force(
    p: &PairParams,
    opt: &ContactOptions,
    g: &VolumeContact,
    i: &BodyState,
    j: &BodyState,
    c_l: Real,
    wall: bool,
    hist: &mut History,
    dt: Real,
    update: bool,
) -> (PairForce, Real) {
    let area = g.area_vector.length();
    if g.volume.is_nan() || g.volume <= 0.0 {
        return (PairForce::default(), 0.0);
    }
    if engulfed(area, g.volume) {
        // one body (nearly) inside the other, or inside a wall's solid: no surface to push
        // across and no normal. No force, and an overlap as deep as the region is large, so
        // that the run's overlap check reports it as the instability it is.
        return (PairForce::default(), g.volume.cbrt());
    }
    let n = g.area_vector / area;
    let (ri, rj) = (g.centre - i.x, g.centre - j.x);
    let (li, lj) = (ri.length(), rj.length());
    // eq. 7: effective mass and length
    let meff = if wall { i.m } else { i.m * j.m / (i.m + j.m) };
    let lc = if wall { c_l * li } else { c_l * li * lj / (li + lj) };
    let delta = g.volume / area;
    // relative velocity of the material points at the contact centre
    let ur = i.v - j.v + i.w.cross(ri) - j.w.cross(rj);
    let un = ur.dot(n);
    let ut = ur - n * un;
    // |ln e| / sqrt(ln² e + π²): the pair's |β| (computed once with the table, the same bits)
    let damp = p.beta.abs();
    let (fn_, kt) = match opt.mesh_model {
        MeshModel::Volumetric => {
            // F_n = k_n δ° + β sqrt(k_n M*)(−u_n), β = √5 |ln e|/sqrt(ln²e + π²); k_t = 8 G* A_c/l_c
            let kn = p.yeff * area / lc;
            let fn_ = kn * delta + 5f64.sqrt() * damp * (kn * meff).sqrt() * (-un);
            (fn_, 8.0 * p.geff * area / lc)
        }
        MeshModel::VolumetricHertz => {
            // Hertz with δ_eq = 2V°/A_c and R*_eq = A_c²/(4πV°); LIGGGHTS damping (sphere-physics §6.2)
            let d_eq = 2.0 * g.volume / area;
            let r_eq = area * area / (4.0 * std::f64::consts::PI * g.volume);
            let a = (r_eq * d_eq).sqrt();
            let sn = 2.0 * p.yeff * a;
            let fn_ = 4.0 / 3.0 * p.yeff * a * d_eq + 2.0 * SQRT_5_6 * damp * (sn * meff).sqrt() * (-un);
            (fn_, 8.0 * p.geff * a)
        }
    };
    let fn_ = fn_.max(0.0); // never attractive
                            // tangential: rotate the stored force onto the tangent plane keeping its magnitude, increment, cap
    let mut fs = hist.shear;
    let mag = fs.length();
    fs -= n * fs.dot(n);
    let m2 = fs.length();
    if m2 > 0.0 {
        fs *= mag / m2;
    }
    fs -= kt * ut * dt;
    let cap = p.friction * fn_;
    let gamma_t = if opt.tangential_damping {
        2.0 * SQRT_5_6 * damp * (kt * meff).sqrt()
    } else {
        0.0
    };
    let (ft, stored) = if fs.length() > cap {
        let s = if fs.length() > 0.0 {
            fs * (cap / fs.length())
        } else {
            Vec3::ZERO
        };
        (s, s) // slip: no damping
    } else {
        (fs - gamma_t * ut, fs)
    };
    if update {
        hist.shear = stored;
    }
    let f = n * fn_ + ft;
    (
        PairForce {
            force: f,
            torque_i: ri.cross(f),
            torque_j: rj.cross(-f),
        },
        delta,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Interaction, Material};

    #[test]
    fn an_engulfed_contact_pushes_nothing_and_reports_its_depth() {
        let m = Material {
            name: "m".into(),
            density: 2500.0,
            youngs_modulus: 1e7,
            poisson_ratio: 0.3,
        };
        let ab = Interaction {
            restitution: 0.5,
            friction: 0.3,
            rolling_friction: 0.0,
        };
        let p = PairParams::new(&m, &m, &ab);
        let body = |x: Vec3| BodyState {
            x,
            v: Vec3::new(0.0, 0.0, -1.0),
            w: Vec3::ZERO,
            m: 1e-3,
        };
        let (i, j) = (body(Vec3::ZERO), body(Vec3::new(0.0, 0.0, 0.01)));
        let opt = ContactOptions::default();
        let eval = |s: Vec3| {
            let g = VolumeContact {
                volume: 1e-9,
                centre: Vec3::new(0.0, 0.0, 0.005),
                area_vector: s,
            };
            force(&p, &opt, &g, &i, &j, 1.0, false, &mut History::default(), 1e-6, true)
        };
        // S = 0 (one body inside the other) and S of rounding size: no force, δ° = V°^(1/3)
        for s in [Vec3::ZERO, Vec3::new(1e-25, 0.0, 0.0)] {
            let (f, delta) = eval(s);
            assert_eq!(f, PairForce::default());
            assert!((delta - 1e-3).abs() < 1e-15, "{delta}");
        }
        // a small but real cap: the law acts, along the cap's normal
        let (f, delta) = eval(Vec3::new(0.0, 0.0, -1e-12));
        assert!(f.force.z < 0.0 && f.force.x == 0.0, "{f:?}");
        assert!((delta - 1e3).abs() < 1e-9, "{delta}");
    }
}
