//! Time integration.
//!
//! Spheres: velocity Verlet in LIGGGHTS's exact order (`fix nve/sphere`, sphere-physics.md
//! §4.2): half kick, drift with the half-kicked velocity, half kick of the spin; after the
//! forces, the second half kicks.
//!
//! Rigid bodies of general shape: the same translation; rotation by the angular momentum L:
//! half kick `L += T dt/2`, then the free rotation over dt by the symplectic splitting of
//! Dullweber, Leimkuhler & McLachlan (1997) — exact rotations about the principal axes
//! 1, 2, 3, 2, 1 with steps dt/2, dt/2, dt, dt/2, dt/2 — which keeps |L| exact, energy error
//! bounded and includes the gyroscopic term; then `L += T dt/2` after the forces. The angular
//! velocity is derived: ω = R I⁻¹ Rᵀ L.

use crate::par;
use crate::particles::Particles;
use crate::tuning::{PARTICLE_CHUNK as CHUNK, ROTATION_CHUNK as RCHUNK, ROTATION_MIN, STREAM_MIN};
use crate::{Quat, Real, Vec3};

/// Solid-sphere inertia factor I = 0.4 m r² (LIGGGHTS `INERTIA`).
pub const SPHERE_INERTIA: Real = 0.4;

/// Free rotation of a rigid body over `dt` (DLM splitting): returns the new orientation (body
/// frame to world) and the angular velocity there. `l` is the (constant) world angular
/// momentum, `inertia` the principal moments.
pub fn free_rotation(q: Quat, l: Vec3, inertia: Vec3, dt: Real) -> (Quat, Vec3) {
    let inv = Vec3::ONE / inertia;
    let mut q = q;
    let mut pi = q.inverse() * l; // body-frame angular momentum
    for (axis, h) in [(0usize, 0.5 * dt), (1, 0.5 * dt), (2, dt), (1, 0.5 * dt), (0, 0.5 * dt)] {
        let theta = h * pi[axis] * inv[axis];
        if theta == 0.0 {
            continue;
        }
        // One sin_cos of the half angle serves the quaternion (θ/2, as `Quat::from_axis_angle`)
        // and the turn of π: sin θ = 2 sin(θ/2) cos(θ/2), cos θ = 1 − 2 sin²(θ/2).
        let (sh, ch) = sin_cos_small(0.5 * theta);
        let (s, c) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
        // the body turns by θ about its axis; π, seen from the body, turns by −θ
        let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
        let (pj, pk) = (pi[j], pi[k]);
        pi[j] = c * pj + s * pk;
        pi[k] = -s * pj + c * pk;
        q = mul_axis(q, axis, sh, ch);
    }
    let q = q.normalize();
    (q, q * (pi * inv))
}

/// q · (cos(θ/2) + sin(θ/2) e_axis): the quaternion product with one imaginary component.
#[inline]
fn mul_axis(q: Quat, axis: usize, sh: Real, ch: Real) -> Quat {
    match axis {
        0 => Quat::from_xyzw(
            q.x * ch + q.w * sh,
            q.y * ch + q.z * sh,
            q.z * ch - q.y * sh,
            q.w * ch - q.x * sh,
        ),
        1 => Quat::from_xyzw(
            q.x * ch - q.z * sh,
            q.y * ch + q.w * sh,
            q.z * ch + q.x * sh,
            q.w * ch - q.y * sh,
        ),
        _ => Quat::from_xyzw(
            q.x * ch + q.y * sh,
            q.y * ch - q.x * sh,
            q.z * ch + q.w * sh,
            q.w * ch - q.z * sh,
        ),
    }
}

/// `x.sin_cos()`, by Taylor polynomials when |x| < 1/16 (a rotation per step is far smaller: the
/// series' remainders, x¹¹/11! and x¹²/12!, are then below 1e-20 relative, so the result is within
/// an ulp or two of the library's), else by the library. Below 2⁻¹⁰ (nearly every step: a body
/// spinning at 100 rad/s turns 1e-4 rad per µs) two terms less: x⁷/7! and x⁶/6! are then below
/// 2e-22 relative.
#[inline]
pub fn sin_cos_small(x: Real) -> (Real, Real) {
    // Taylor coefficients of (sin x − x)/x³ and (cos x − 1)/x² in powers of x²
    const S: [Real; 4] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
    const C: [Real; 5] = [-0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0];
    let x2 = x * x;
    if x.abs() < 0.0009765625 {
        return (x + x * x2 * (S[0] + x2 * S[1]), 1.0 + x2 * (C[0] + x2 * C[1]));
    }
    if x.abs() >= 0.0625 {
        return x.sin_cos();
    }
    let s = x + x * x2 * (S[0] + x2 * (S[1] + x2 * (S[2] + x2 * S[3])));
    let c = 1.0 + x2 * (C[0] + x2 * (C[1] + x2 * (C[2] + x2 * (C[3] + x2 * C[4]))));
    (s, c)
}

/// ω = R I⁻¹ Rᵀ L.
#[inline]
pub fn angular_velocity(q: Quat, l: Vec3, inertia: Vec3) -> Vec3 {
    q * ((q.inverse() * l) / inertia)
}

/// How a particle is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Motion {
    /// Not integrated.
    Fixed,
    /// A sphere: `nve/sphere` (ω integrated directly).
    Sphere,
    /// A rigid body of general shape: angular momentum and the DLM rotation.
    Rigid,
}

const FIXED: u8 = Motion::Fixed as u8;
const SPHERE: u8 = Motion::Sphere as u8;
const RIGID: u8 = Motion::Rigid as u8;

/// How each particle is integrated, and its kick factors, precomputed for one storage order.
/// The factors are LIGGGHTS's own expressions (`dtfm = dtf / m`, `dtirot = (dtf/0.4)/(r r m)`,
/// sphere-physics.md §4.2) evaluated once instead of every half step: the same bits, no divisions
/// in the step loop.
#[derive(Clone, Debug, Default)]
pub struct Kick {
    /// How each particle moves: `Motion as u8` (stored as bytes: the loops below dispatch on
    /// them faster than on the enum).
    pub kind: Vec<u8>,
    /// dtf / m.
    pub dtfm: Vec<Real>,
    /// (dtf / 0.4) / (r r m) for spheres (unused for rigid bodies).
    pub dtirot: Vec<Real>,
    /// Some particle is a free rigid body: the rotation pass has work.
    pub any_rigid: bool,
}

impl Kick {
    /// Factors for the particles as stored now.
    pub fn compute(&mut self, p: &Particles, dt: Real) {
        let dtf = 0.5 * dt;
        let dtfrot = dtf / SPHERE_INERTIA;
        let n = p.len();
        self.kind.clear();
        self.dtfm.clear();
        self.dtirot.clear();
        for i in 0..n {
            self.kind.push(if p.fixed[i] {
                Motion::Fixed
            } else if p.rigid[i] {
                Motion::Rigid
            } else {
                Motion::Sphere
            } as u8);
            self.dtfm.push(dtf / p.mass[i]);
            self.dtirot.push(dtfrot / (p.radius[i] * p.radius[i] * p.mass[i]));
        }
        self.any_rigid = self.kind.contains(&RIGID);
    }
}

/// Step 1 of §4.2: `v += (dtf/m) F; x += dt v; ω += ((dtf/0.4)/(r r m)) T` for every free
/// sphere; for rigid bodies `L += dtf T` and the free rotation. `k` must match the storage order.
/// Returns whether some particle is now farther than `sqrt(limit_sq)` from its position in
/// `hold` (the neighbour-list decision of §5.1, done in the same pass over the positions).
/// Consumes the forces and torques: they are zero afterwards, ready to be accumulated by the
/// next force evaluation (which saves that stage a pass clearing them).
pub fn half_kick_drift(p: &mut Particles, k: &Kick, dt: Real, hold: &[Vec3], limit_sq: Real) -> bool {
    let moved = translate(p, k, dt, hold, limit_sq, false).1;
    rotate_rigid(p, k, dt, false);
    moved
}

/// The second half kick of one step (step 4) and the first half kick and drift of the next
/// (step 1) in one pass over the particles: the same operations on the same values as
/// [`half_kick`] followed by [`half_kick_drift`], so the same bits, with half the memory
/// traffic. Returns (the smallest index whose velocity or spin became non-finite in the kick,
/// whether some particle moved beyond the rebuild limit). When a velocity became non-finite,
/// the other particles have drifted on: the state is half a step further than after
/// [`half_kick`] alone.
pub fn kick_drift(p: &mut Particles, k: &Kick, dt: Real, hold: &[Vec3], limit_sq: Real) -> (Option<usize>, bool) {
    let (bad_v, moved) = translate(p, k, dt, hold, limit_sq, true);
    let bad_w = rotate_rigid(p, k, dt, true);
    let bad = if bad_v || bad_w {
        (0..p.len()).find(|&i| k.kind[i] != FIXED && !(p.vel[i].is_finite() && p.omega[i].is_finite()))
    } else {
        None
    };
    (bad, moved)
}

/// The translational (and sphere-spin) part of [`half_kick_drift`], optionally preceded per
/// particle by the previous step's second half kick. Returns (some kicked velocity or spin is
/// non-finite, some particle moved beyond the limit).
fn translate(p: &mut Particles, k: &Kick, dt: Real, hold: &[Vec3], limit_sq: Real, kick_first: bool) -> (bool, bool) {
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        ..
    } = p;
    let n = pos.len();
    type DriftChunk<'a> = (
        usize,
        (
            (((&'a mut [Vec3], &'a mut [Vec3]), &'a mut [Vec3]), &'a mut [Vec3]),
            &'a mut [Vec3],
        ),
    );
    let drift = |(c, ((((x, v), w), f), t)): DriftChunk| {
        let len = x.len();
        let r = c * CHUNK..c * CHUNK + len;
        let (kind, dtfm, dtirot) = (&k.kind[r.clone()], &k.dtfm[r.clone()], &k.dtirot[r.clone()]);
        let h = &hold[r];
        // every slice cut to one length: the loop below runs without bounds checks
        let (v, w, f, t) = (&mut v[..len], &mut w[..len], &mut f[..len], &mut t[..len]);
        let (kind, dtfm, dtirot, h) = (&kind[..len], &dtfm[..len], &dtirot[..len], &h[..len]);
        let (mut moved, mut bad) = (false, false);
        for a in 0..len {
            // new values in registers first: the displacement test must not re-read the store
            let nx = match kind[a] {
                SPHERE => {
                    let (mut nv, mut nw) = (v[a], w[a]);
                    if kick_first {
                        nv += dtfm[a] * f[a];
                        nw += dtirot[a] * t[a];
                        bad |= (nv + nw).element_sum() * 0.0 != 0.0;
                    }
                    nv += dtfm[a] * f[a];
                    v[a] = nv;
                    w[a] = nw + dtirot[a] * t[a];
                    t[a] = Vec3::ZERO;
                    x[a] + dt * nv
                }
                RIGID => {
                    // (the torque is used and cleared by the rotation pass)
                    let mut nv = v[a];
                    if kick_first {
                        nv += dtfm[a] * f[a];
                        bad |= nv.element_sum() * 0.0 != 0.0;
                    }
                    nv += dtfm[a] * f[a];
                    v[a] = nv;
                    x[a] + dt * nv
                }
                _ => {
                    f[a] = Vec3::ZERO;
                    t[a] = Vec3::ZERO;
                    continue;
                }
            };
            f[a] = Vec3::ZERO;
            x[a] = nx;
            moved |= nx.distance_squared(h[a]) > limit_sq;
        }
        (bad, moved)
    };
    par::chunked!(
        par::serial(n, STREAM_MIN),
        CHUNK,
        [pos, vel, omega, force, torque],
        drift,
        (false, false),
        |a: (bool, bool), b: (bool, bool)| (a.0 | b.0, a.1 | b.1)
    )
}

/// Rigid-body rotation of [`half_kick_drift`] (`L += dtf T`, the free rotation, ω), optionally
/// preceded by the previous step's second half kick of L; clears the torques of rigid bodies.
/// Returns whether a kicked spin is non-finite. Spheres never touch orientations or momenta;
/// rotations are expensive, so these chunks are small.
fn rotate_rigid(p: &mut Particles, k: &Kick, dt: Real, kick_first: bool) -> bool {
    let dtf = 0.5 * dt;
    let Particles {
        omega,
        orient,
        torque,
        inertia,
        angmom,
        ..
    } = p;
    let inertia = &inertia[..];
    let n = orient.len();
    if !k.any_rigid {
        return false;
    }
    type RotChunk<'a> = (
        usize,
        (((&'a mut [Quat], &'a mut [Vec3]), &'a mut [Vec3]), &'a mut [Vec3]),
    );
    let rotate = |(c, (((q, l), w), t)): RotChunk| {
        let base = c * RCHUNK;
        let mut bad = false;
        for a in 0..q.len() {
            let i = base + a;
            if k.kind[i] == RIGID {
                if kick_first {
                    l[a] += dtf * t[a];
                    // where single steps would compute ω = R I⁻¹ Rᵀ L and check it: ω is
                    // non-finite exactly when L is (R a rotation, I finite and positive)
                    bad |= l[a].element_sum() * 0.0 != 0.0;
                }
                l[a] += dtf * t[a];
                t[a] = Vec3::ZERO;
                (q[a], w[a]) = free_rotation(q[a], l[a], inertia[i], dt);
            }
        }
        bad
    };
    par::chunked!(
        par::serial(n, ROTATION_MIN),
        RCHUNK,
        [orient, angmom, omega, torque],
        rotate,
        false,
        |a: bool, b: bool| a | b
    )
}

/// Step 4 of §4.2: `v += (dtf/m) F; ω += ((dtf/0.4)/(r r m)) T` (rigid bodies: `L += dtf T`).
/// Returns the smallest storage index whose velocity or spin became non-finite, if any.
pub fn half_kick(p: &mut Particles, k: &Kick, dt: Real) -> Option<usize> {
    let dtf = 0.5 * dt;
    let Particles {
        vel,
        omega,
        orient,
        force,
        torque,
        inertia,
        angmom,
        ..
    } = p;
    let (force, torque, inertia, orient) = (&force[..], &torque[..], &inertia[..], &orient[..]);
    let n = vel.len();
    type KickChunk<'a> = (usize, ((&'a mut [Vec3], &'a mut [Vec3]), &'a mut [Vec3]));
    let kick = |(c, ((v, w), l)): KickChunk| {
        let base = c * CHUNK;
        let len = v.len();
        let r = base..base + len;
        let (kind, dtfm, dtirot) = (&k.kind[r.clone()], &k.dtfm[r.clone()], &k.dtirot[r.clone()]);
        let (f, t, q, inr) = (&force[r.clone()], &torque[r.clone()], &orient[r.clone()], &inertia[r]);
        // every slice cut to one length: the loop below runs without bounds checks
        let (w, l) = (&mut w[..len], &mut l[..len]);
        let (kind, dtfm, dtirot) = (&kind[..len], &dtfm[..len], &dtirot[..len]);
        let (f, t, q, inr) = (&f[..len], &t[..len], &q[..len], &inr[..len]);
        let mut bad = false;
        for a in 0..len {
            let (nv, nw) = match kind[a] {
                SPHERE => (v[a] + dtfm[a] * f[a], w[a] + dtirot[a] * t[a]),
                RIGID => {
                    l[a] += dtf * t[a];
                    (v[a] + dtfm[a] * f[a], angular_velocity(q[a], l[a], inr[a]))
                }
                _ => continue,
            };
            v[a] = nv;
            w[a] = nw;
            // 0·x is 0 for every finite x and NaN for infinities and NaN
            bad |= (nv + nw).element_sum() * 0.0 != 0.0;
        }
        if !bad {
            return None;
        }
        (0..len)
            .find(|&a| kind[a] != FIXED && !(v[a].is_finite() && w[a].is_finite()))
            .map(|a| base + a)
    };
    par::chunked!(
        par::serial(n, STREAM_MIN),
        CHUNK,
        [vel, omega, angmom],
        kick,
        None,
        par::min_index
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_sin_cos_matches_the_library() {
        let mut worst: Real = 0.0;
        for k in 0..=20_000 {
            for x in [
                k as Real * 0.0625 / 20_000.0,
                -(k as Real) * 0.0625 / 20_000.0,
                k as Real * 0.001 / 20_000.0,
                -(k as Real) * 0.001 / 20_000.0,
                1e-300 * k as Real,
            ] {
                let (s, c) = sin_cos_small(x);
                let (s0, c0) = x.sin_cos();
                worst = worst.max((s - s0).abs() / Real::EPSILON.max(s0.abs() * Real::EPSILON));
                worst = worst.max((c - c0).abs() / Real::EPSILON);
            }
        }
        // In ulps of the result (of 1 for the sine's absolute floor).
        assert!(worst <= 2.0, "{worst}");
        assert_eq!(sin_cos_small(0.5), 0.5f64.sin_cos());
        assert_eq!(sin_cos_small(0.0), (0.0, 1.0));
    }

    #[test]
    fn axis_product_is_the_quaternion_product() {
        let q = Quat::from_xyzw(0.3, -0.5, 0.7, 0.4).normalize();
        for axis in 0..3 {
            let (sh, ch) = 0.37f64.sin_cos();
            let mut e = Vec3::ZERO;
            e[axis] = sh;
            let r = q * Quat::from_xyzw(e.x, e.y, e.z, ch);
            let m = mul_axis(q, axis, sh, ch);
            assert!(
                (glam::DVec4::from(r) - glam::DVec4::from(m)).length() < 1e-15,
                "{axis}: {r:?} {m:?}"
            );
        }
    }

    #[test]
    fn free_rotation_returns_the_angular_velocity_of_its_orientation() {
        let (l, inertia) = (Vec3::new(0.3, -1.2, 0.8), Vec3::new(1.0, 2.0, 3.5));
        let mut q = Quat::from_rotation_y(0.4);
        for _ in 0..1000 {
            let (q1, w) = free_rotation(q, l, inertia, 1e-2);
            assert!((w - angular_velocity(q1, l, inertia)).length() < 1e-14 * w.length());
            q = q1;
        }
    }
}
