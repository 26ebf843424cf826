//! The sphere–sphere Hertz–Mindlin pair force for [`LANES`] contacts at once: the kinematics of
//! [`crate::geometry::sphere_sphere::surface_model`] and the law of [`super::contact_force`]
//! (rolling resistance included), both instantiated at [`F64x4`]. Each lane gives the scalar
//! result bit for bit (tested below).

use super::{contact_force, Params};
use crate::contact::ContactOptions;
use crate::geometry::sphere_sphere;
use crate::material::PairParams;
use crate::simd::{F64x4, V3x4};
use crate::{Real, Vec3};

pub use crate::simd::LANES;

/// The inputs of [`LANES`] sphere contacts (unused lanes may hold anything finite).
#[derive(Clone, Copy, Debug, Default)]
pub struct Batch {
    /// x_i − x_j.
    pub dx: V3x4,
    /// |dx|² (< (r_i + r_j)²).
    pub rsq: F64x4,
    /// Radii.
    pub ri: F64x4,
    /// Radii.
    pub rj: F64x4,
    /// Velocities.
    pub vi: V3x4,
    /// Velocities.
    pub vj: V3x4,
    /// Spins.
    pub wi: V3x4,
    /// Spins.
    pub wj: V3x4,
    /// Effective radius of each pair.
    pub reff: F64x4,
    /// Effective mass.
    pub meff: F64x4,
    /// Pair parameters (see [`Self::set_params`]).
    pub params: Params<F64x4>,
    /// Tangential spring s of each contact (read, and written back when `update`).
    pub shear: V3x4,
    /// Rolling spring M of each contact: read and written only in lanes with μr > 0, and not at
    /// all when no lane has rolling resistance (then it may hold anything).
    pub roll: V3x4,
}

impl Batch {
    /// Sets the parameters of lane `l`.
    #[inline(always)]
    pub fn set_params(&mut self, l: usize, p: &PairParams) {
        let q = &mut self.params;
        q.yeff.0[l] = p.yeff;
        q.geff.0[l] = p.geff;
        q.beta.0[l] = p.beta;
        q.friction.0[l] = p.friction;
        q.rolling_friction.0[l] = p.rolling_friction;
    }

    /// Loads the rolling springs of the contacts `group` (indices into `roll`, one per lane;
    /// lanes past its end repeat the first). Out of line: a run without rolling resistance
    /// skips it, and its kernel loop keeps its registers.
    #[inline(never)]
    pub fn load_roll(&mut self, roll: &[Vec3], group: &[u32]) {
        for l in 0..LANES {
            let k = group[if l < group.len() { l } else { 0 }] as usize;
            self.roll.set(l, roll[k]);
        }
    }

    /// Writes the rolling springs of the contacts `group` back into `roll` (see
    /// [`Self::load_roll`]).
    #[inline(never)]
    pub fn store_roll(&self, roll: &mut [Vec3], group: &[u32]) {
        for (l, &k) in group.iter().enumerate() {
            roll[k as usize] = self.roll.get(l);
        }
    }
}

/// What the batch does: force on i, torques on i and j, and the overlap, per lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct BatchOut {
    /// Force on i.
    pub force: V3x4,
    /// Torque on i.
    pub torque_i: V3x4,
    /// Torque on j.
    pub torque_j: V3x4,
    /// Overlap δ.
    pub delta: F64x4,
}

/// Kinematics (docs/sphere-physics.md §6.1), normal force (§6.2), tangential force with history
/// (§6.3), torques and rolling resistance (§6.4), for every lane; the histories in `b` are
/// advanced when `update`.
#[inline(always)]
pub fn pair_force(opt: &ContactOptions, b: &mut Batch, dt: Real, update: bool) -> BatchOut {
    let k = sphere_sphere::surface_model(b.dx, b.rsq, [b.ri, b.rj], [b.vi, b.vj], [b.wi, b.wj], b.reff, b.meff);
    let f = contact_force(&b.params, opt, &k, b.wi - b.wj, &mut b.shear, &mut b.roll, dt, update);
    BatchOut {
        force: f.force,
        torque_i: f.torque_i,
        torque_j: f.torque_j,
        delta: k.delta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{hertz_mindlin, History};
    use crate::geometry::sphere_sphere::{self, SphereBody};
    use crate::material::{Interaction, Material};
    use crate::rng::Rng;
    use crate::Vec3;

    trait Between {
        fn between(&mut self, a: f64, b: f64) -> f64;
    }
    impl Between for Rng {
        fn between(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.uniform()
        }
    }

    fn params_rolling(e: f64, mu: f64, mur: f64) -> PairParams {
        let m = Material {
            name: "m".into(),
            density: 2500.0,
            youngs_modulus: 5e8,
            poisson_ratio: 0.3,
        };
        PairParams::new(
            &m,
            &m,
            &Interaction {
                restitution: e,
                friction: mu,
                rolling_friction: mur,
            },
        )
    }

    fn v(rng: &mut Rng, s: f64) -> Vec3 {
        Vec3::new(rng.between(-s, s), rng.between(-s, s), rng.between(-s, s))
    }

    /// Random contacts (stick and slip, tiny and large springs, zero springs) through the batch
    /// and through the scalar code: every output and history bit equal.
    #[test]
    fn lanes_equal_scalar_bit_for_bit() {
        assert_eq!(check_lanes(false), 3 * 2 * 500 * LANES);
    }

    /// The same with rolling resistance in most lanes (μr = 0 in about one lane of four, which
    /// must keep its rolling spring) and random rolling springs, small (rolling) and large (at
    /// the cap): the rolling history bits equal too.
    #[test]
    fn lanes_equal_scalar_bit_for_bit_with_rolling_resistance() {
        assert_eq!(check_lanes(true), 3 * 2 * 500 * LANES);
    }

    /// Lanes checked.
    fn check_lanes(rolling: bool) -> usize {
        let mut rng = Rng::new(if rolling { 11 } else { 7 });
        let opts = [
            ContactOptions::default(),
            ContactOptions {
                limit_force: true,
                ..Default::default()
            },
            ContactOptions {
                tangential_damping: false,
                ..Default::default()
            },
        ];
        let mut checked = 0;
        for opt in opts {
            for update in [true, false] {
                for round in 0..500 {
                    let mut b = Batch::default();
                    let mut scalar = Vec::new();
                    for l in 0..LANES {
                        let (e, mu) = (rng.between(0.05, 1.0), rng.between(0.0, 1.0));
                        let mur = match rolling {
                            false => 0.0,
                            true if rng.uniform() < 0.25 => 0.0,
                            true => rng.between(0.01, 0.5),
                        };
                        let par = params_rolling(e, mu, mur);
                        let ri = rng.between(0.004, 0.015);
                        let rj = rng.between(0.004, 0.015);
                        let dir = v(&mut rng, 1.0).normalize();
                        let dx = dir * ((ri + rj) * rng.between(0.97, 0.99999));
                        let bi = SphereBody {
                            r: ri,
                            m: rng.between(1e-4, 1e-2),
                            v: v(&mut rng, 2.0),
                            w: v(&mut rng, 300.0),
                        };
                        let bj = SphereBody {
                            r: rj,
                            m: rng.between(1e-4, 1e-2),
                            v: v(&mut rng, 2.0),
                            w: v(&mut rng, 300.0),
                        };
                        let shear = match round % 3 {
                            0 => Vec3::ZERO,
                            1 => v(&mut rng, 1e-7),
                            _ => v(&mut rng, 1e-4),
                        };
                        let roll = match (rolling, round % 4) {
                            (false, _) | (true, 0) => Vec3::ZERO,
                            (true, 1) => v(&mut rng, 1e-9),
                            (true, 2) => v(&mut rng, 1e-6),
                            (true, _) => v(&mut rng, 1e-2),
                        };
                        let rsq = dx.length_squared();
                        b.dx.set(l, dx);
                        b.rsq.0[l] = rsq;
                        b.ri.0[l] = ri;
                        b.rj.0[l] = rj;
                        b.vi.set(l, bi.v);
                        b.vj.set(l, bj.v);
                        b.wi.set(l, bi.w);
                        b.wj.set(l, bj.w);
                        b.reff.0[l] = sphere_sphere::effective_radius(ri, rj);
                        b.meff.0[l] = sphere_sphere::effective_mass(bi.m, bj.m);
                        b.set_params(l, &par);
                        b.shear.set(l, shear);
                        b.roll.set(l, roll);
                        let kin = sphere_sphere::kinematics(dx, rsq, &bi, &bj);
                        let mut h = History { shear, roll };
                        let f = hertz_mindlin::pair_force(&par, &opt, &kin, bi.w - bj.w, &mut h, 1e-5, update);
                        scalar.push((f, h, kin.delta));
                    }
                    let out = pair_force(&opt, &mut b, 1e-5, update);
                    for (l, (f, h, d)) in scalar.iter().enumerate() {
                        let bits = |a: Vec3| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()];
                        assert_eq!(bits(out.force.get(l)), bits(f.force), "force lane {l}");
                        assert_eq!(bits(out.torque_i.get(l)), bits(f.torque_i));
                        assert_eq!(bits(out.torque_j.get(l)), bits(f.torque_j));
                        assert_eq!(bits(b.shear.get(l)), bits(h.shear), "history lane {l}");
                        assert_eq!(bits(b.roll.get(l)), bits(h.roll), "rolling history lane {l}");
                        assert_eq!(out.delta.0[l].to_bits(), d.to_bits());
                        checked += 1;
                    }
                }
            }
        }
        checked
    }
}
