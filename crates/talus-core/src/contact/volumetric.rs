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
    if !(area > 0.0 && g.volume > 0.0) {
        return (PairForce::default(), 0.0);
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
