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

use crate::neighbor::verlet::PAR_MIN;
use crate::particles::Particles;
use crate::{Quat, Real, Vec3};
use rayon::prelude::*;

/// Solid-sphere inertia factor I = 0.4 m r² (LIGGGHTS `INERTIA`).
pub const SPHERE_INERTIA: Real = 0.4;

/// Free rotation of a rigid body over `dt` (DLM splitting): returns the new orientation (body
/// frame to world). `l` is the (constant) world angular momentum, `inertia` the principal moments.
pub fn free_rotation(q: Quat, l: Vec3, inertia: Vec3, dt: Real) -> Quat {
    let mut q = q;
    let mut pi = q.inverse() * l; // body-frame angular momentum
    for (axis, h) in [(0usize, 0.5 * dt), (1, 0.5 * dt), (2, dt), (1, 0.5 * dt), (0, 0.5 * dt)] {
        let theta = h * pi[axis] / inertia[axis];
        if theta == 0.0 {
            continue;
        }
        let (s, c) = theta.sin_cos();
        // the body turns by θ about its axis; π, seen from the body, turns by −θ
        let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
        let (pj, pk) = (pi[j], pi[k]);
        pi[j] = c * pj + s * pk;
        pi[k] = -s * pj + c * pk;
        let mut e = Vec3::ZERO;
        e[axis] = 1.0;
        q *= Quat::from_axis_angle(e, theta);
    }
    q.normalize()
}

/// ω = R I⁻¹ Rᵀ L.
#[inline]
pub fn angular_velocity(q: Quat, l: Vec3, inertia: Vec3) -> Vec3 {
    q * ((q.inverse() * l) / inertia)
}

/// Step 1 of §4.2: `v += (dtf/m) F; x += dt v; ω += ((dtf/0.4)/(r r m)) T` for every free
/// sphere; for rigid bodies `L += dtf T` and the free rotation.
pub fn half_kick_drift(p: &mut Particles, dt: Real) {
    let dtf = 0.5 * dt;
    let dtfrot = dtf / SPHERE_INERTIA;
    let Particles {
        pos,
        vel,
        omega,
        orient,
        force,
        torque,
        radius,
        mass,
        fixed,
        rigid,
        inertia,
        angmom,
        ..
    } = p;
    pos.par_iter_mut()
        .with_min_len(PAR_MIN)
        .zip(vel.par_iter_mut())
        .zip(omega.par_iter_mut())
        .zip(orient.par_iter_mut())
        .zip(angmom.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((((x, v), w), q), l))| {
            if fixed[i] {
                return;
            }
            let dtfm = dtf / mass[i];
            *v += dtfm * force[i];
            *x += dt * *v;
            if rigid[i] {
                *l += dtf * torque[i];
                *q = free_rotation(*q, *l, inertia[i], dt);
                *w = angular_velocity(*q, *l, inertia[i]);
            } else {
                let dtirot = dtfrot / (radius[i] * radius[i] * mass[i]);
                *w += dtirot * torque[i];
            }
        });
}

/// Step 4 of §4.2: `v += (dtf/m) F; ω += ((dtf/0.4)/(r r m)) T` (rigid bodies: `L += dtf T`).
/// Returns the smallest storage index whose velocity or spin became non-finite, if any.
pub fn half_kick(p: &mut Particles, dt: Real) -> Option<usize> {
    let dtf = 0.5 * dt;
    let dtfrot = dtf / SPHERE_INERTIA;
    let Particles {
        vel,
        omega,
        orient,
        force,
        torque,
        radius,
        mass,
        fixed,
        rigid,
        inertia,
        angmom,
        ..
    } = p;
    vel.par_iter_mut()
        .with_min_len(PAR_MIN)
        .zip(omega.par_iter_mut())
        .zip(angmom.par_iter_mut())
        .enumerate()
        .filter_map(|(i, ((v, w), l))| {
            if fixed[i] {
                return None;
            }
            let dtfm = dtf / mass[i];
            *v += dtfm * force[i];
            if rigid[i] {
                *l += dtf * torque[i];
                *w = angular_velocity(orient[i], *l, inertia[i]);
            } else {
                let dtirot = dtfrot / (radius[i] * radius[i] * mass[i]);
                *w += dtirot * torque[i];
            }
            (!(v.is_finite() && w.is_finite())).then_some(i)
        })
        .min()
}
