//! The sphere–sphere Hertz–Mindlin pair force of [`super::hertz_mindlin::pair_force`] (with the
//! kinematics of [`crate::geometry::sphere_sphere::kinematics`]) for [`LANES`] contacts at once.
//!
//! Every lane performs exactly the scalar operations in the scalar order — the same square
//! roots, divisions and products as LIGGGHTS (sphere-physics.md §6.1–6.3) — written on small
//! fixed arrays that the compiler turns into SIMD instructions; branches become per-lane
//! selects between values computed as the scalar code computes them. IEEE 754 arithmetic is
//! exactly rounded lane by lane, so each lane gives the scalar result bit for bit (tested
//! below). Rolling resistance (EPSD2) is not included: runs that use it take the scalar path.

// Lane loops index several arrays by the lane number on purpose: that is the form that vectorises.
#![allow(clippy::needless_range_loop)]

use super::ContactOptions;
use crate::material::PairParams;
use crate::math::SQRT_5_6;
use crate::{Real, Vec3};
use std::ops::{Add, Mul, Neg, Sub};

/// Contacts per batch.
pub const LANES: usize = 4;

/// One value per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct W(pub [Real; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for W {
            type Output = W;
            #[inline(always)]
            fn $f(self, o: W) -> W {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                W(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for W {
    type Output = W;
    #[inline(always)]
    fn neg(self) -> W {
        W(self.0.map(|x| -x))
    }
}

impl W {
    #[inline(always)]
    fn splat(x: Real) -> W {
        W([x; LANES])
    }
    #[inline(always)]
    fn div(self, o: W) -> W {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] / o.0[l];
        }
        W(r)
    }
    #[inline(always)]
    fn sqrt(self) -> W {
        W(self.0.map(Real::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> W {
        W(self.0.map(Real::abs))
    }
    /// Per lane: `if c { a } else { b }`.
    #[inline(always)]
    fn select(c: [bool; LANES], a: W, b: W) -> W {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = if c[l] { a.0[l] } else { b.0[l] };
        }
        W(r)
    }
    #[inline(always)]
    fn gt(self, o: W) -> [bool; LANES] {
        let mut r = [false; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] > o.0[l];
        }
        r
    }
}

/// A vector per lane, with glam's `DVec3` evaluation order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3 {
    /// x components.
    pub x: W,
    /// y components.
    pub y: W,
    /// z components.
    pub z: W,
}

impl V3 {
    /// Lane `l` set to `v`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: Vec3) {
        self.x.0[l] = v.x;
        self.y.0[l] = v.y;
        self.z.0[l] = v.z;
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Vec3 {
        Vec3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }
    #[inline(always)]
    fn dot(self, o: V3) -> W {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    #[inline(always)]
    fn cross(self, o: V3) -> V3 {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }
    #[inline(always)]
    fn scale(self, s: W) -> V3 {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    #[inline(always)]
    fn div(self, s: W) -> V3 {
        V3 {
            x: self.x.div(s),
            y: self.y.div(s),
            z: self.z.div(s),
        }
    }
    #[inline(always)]
    fn select(c: [bool; LANES], a: V3, b: V3) -> V3 {
        V3 {
            x: W::select(c, a.x, b.x),
            y: W::select(c, a.y, b.y),
            z: W::select(c, a.z, b.z),
        }
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

/// The inputs of [`LANES`] sphere contacts (unused lanes may hold anything finite).
#[derive(Clone, Copy, Debug, Default)]
pub struct Batch {
    /// x_i − x_j.
    pub dx: V3,
    /// |dx|² (< (r_i + r_j)²).
    pub rsq: W,
    /// Radii.
    pub ri: W,
    /// Radii.
    pub rj: W,
    /// Velocities.
    pub vi: V3,
    /// Velocities.
    pub vj: V3,
    /// Spins.
    pub wi: V3,
    /// Spins.
    pub wj: V3,
    /// Effective radius and mass of each pair.
    pub reff: W,
    /// Effective mass.
    pub meff: W,
    /// Pair parameters: Y*, G*, β, μ.
    pub yeff: W,
    /// G*.
    pub geff: W,
    /// β.
    pub beta: W,
    /// μ.
    pub friction: W,
    /// Tangential spring s of each contact (read, and written back when `update`).
    pub shear: V3,
}

impl Batch {
    /// Sets the parameters of lane `l`.
    #[inline(always)]
    pub fn set_params(&mut self, l: usize, p: &PairParams) {
        self.yeff.0[l] = p.yeff;
        self.geff.0[l] = p.geff;
        self.beta.0[l] = p.beta;
        self.friction.0[l] = p.friction;
    }
}

/// What the batch does: force on i, torques on i and j, and the overlap, per lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct BatchOut {
    /// Force on i.
    pub force: V3,
    /// Torque on i.
    pub torque_i: V3,
    /// Torque on j.
    pub torque_j: V3,
    /// Overlap δ.
    pub delta: W,
}

/// Kinematics (§6.1), normal force (§6.2), tangential force with history (§6.3) and torques,
/// for every lane; the shear history in `b` is advanced when `update`.
#[inline(always)]
pub fn pair_force(opt: &ContactOptions, b: &mut Batch, dt: Real, update: bool) -> BatchOut {
    let half = W::splat(0.5);
    // §6.1 surface model (sphere_sphere::kinematics)
    let r = b.rsq.sqrt();
    let rinv = W::splat(1.0).div(r);
    let n = b.dx.scale(rinv);
    let vr = b.vi - b.vj;
    let vn = vr.dot(n);
    let vt = vr - n.scale(vn);
    let delta = (b.ri + b.rj) - r;
    let arm_i = b.ri - half * delta;
    let arm_j = b.rj - half * delta;
    let w = (b.wi.scale(arm_i) + b.wj.scale(arm_j)).scale(rinv);
    let vtr = vt + b.dx.cross(w);
    // §6.2 normal
    let sqrtval = (b.reff * delta).sqrt();
    let sn = W::splat(2.0) * b.yeff * sqrtval;
    let st = W::splat(8.0) * b.geff * sqrtval;
    let kn = W::splat(4.0 / 3.0) * b.yeff * sqrtval;
    let kt = st;
    let c = W::splat(-2.0 * SQRT_5_6) * b.beta;
    let gamman = c * (sn * b.meff).sqrt();
    let gammat = if opt.tangential_damping {
        c * (st * b.meff).sqrt()
    } else {
        W::splat(0.0)
    };
    let fn_damping = -gamman * vn;
    let fn_contact = kn * delta;
    let mut fn_total = fn_damping + fn_contact;
    if opt.limit_force {
        let neg = W::splat(0.0).gt(fn_total);
        fn_total = W::select(neg, W::splat(0.0), fn_total);
    }
    // §6.3 tangential
    let mut s = b.shear;
    if update {
        s = s + vtr.scale(W::splat(dt));
        let rsht = s.dot(n);
        s = s - n.scale(rsht);
    }
    let shrmag = s.dot(s).sqrt();
    let ft_friction = b.friction * fn_total.abs();
    let ft_shear = kt * shrmag;
    let ft_el = s.scale(-kt);
    let slip = ft_shear.gt(ft_friction);
    let nonzero = {
        let mut m = [false; LANES];
        for l in 0..LANES {
            m[l] = shrmag.0[l] != 0.0;
        }
        m
    };
    let ft_slip = V3::select(nonzero, ft_el.scale(ft_friction.div(ft_shear)), V3::default());
    let ft_stick = ft_el - vtr.scale(gammat);
    let ft = V3::select(slip, ft_slip, ft_stick);
    if update {
        let mut rescale = [false; LANES];
        for l in 0..LANES {
            rescale[l] = slip[l] && nonzero[l];
        }
        let s_slip = V3 {
            x: -ft.x,
            y: -ft.y,
            z: -ft.z,
        }
        .div(kt);
        b.shear = V3::select(rescale, s_slip, s);
    }
    // forces and torques (hertz_mindlin::pair_force)
    let force = n.scale(fn_total) + ft;
    let tor = n.cross(ft);
    BatchOut {
        force,
        torque_i: tor.scale(-arm_i),
        torque_j: tor.scale(-arm_j),
        delta,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{hertz_mindlin, History};
    use crate::geometry::sphere_sphere::{self, SphereBody};
    use crate::material::{Interaction, Material};
    use crate::rng::Rng;

    trait Between {
        fn between(&mut self, a: f64, b: f64) -> f64;
    }
    impl Between for Rng {
        fn between(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.uniform()
        }
    }

    fn params(e: f64, mu: f64) -> PairParams {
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
                rolling_friction: 0.0,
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
        let mut rng = Rng::new(7);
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
                        let par = params(rng.between(0.05, 1.0), rng.between(0.0, 1.0));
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
                        let kin = sphere_sphere::kinematics(dx, rsq, &bi, &bj);
                        let mut h = History {
                            shear,
                            roll: Vec3::ZERO,
                        };
                        let f = hertz_mindlin::pair_force(&par, &opt, &kin, bi.w - bj.w, &mut h, 1e-5, update);
                        scalar.push((f, h.shear, kin.delta));
                    }
                    let out = pair_force(&opt, &mut b, 1e-5, update);
                    for (l, (f, s, d)) in scalar.iter().enumerate() {
                        let bits = |a: Vec3| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()];
                        assert_eq!(bits(out.force.get(l)), bits(f.force), "force lane {l}");
                        assert_eq!(bits(out.torque_i.get(l)), bits(f.torque_i));
                        assert_eq!(bits(out.torque_j.get(l)), bits(f.torque_j));
                        assert_eq!(bits(b.shear.get(l)), bits(*s), "history lane {l}");
                        assert_eq!(out.delta.0[l].to_bits(), d.to_bits());
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 3 * 2 * 500 * LANES);
    }
}
