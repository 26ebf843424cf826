//! Velocity Verlet for spheres in LIGGGHTS's exact order (`fix nve/sphere`, sphere-physics.md
//! §4.2): half kick, drift with the half-kicked velocity, half kick of the spin; after the
//! forces, the second half kicks.

use crate::neighbor::verlet::PAR_MIN;
use crate::particles::Particles;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// Solid-sphere inertia factor I = 0.4 m r² (LIGGGHTS `INERTIA`).
pub const SPHERE_INERTIA: Real = 0.4;

/// Step 1 of §4.2: `v += (dtf/m) F; x += dt v; ω += ((dtf/0.4)/(r r m)) T` for every free
/// particle.
pub fn half_kick_drift(p: &mut Particles, dt: Real) {
    let dtf = 0.5 * dt;
    let dtfrot = dtf / SPHERE_INERTIA;
    let Particles {
        pos,
        vel,
        omega,
        force,
        torque,
        radius,
        mass,
        fixed,
        ..
    } = p;
    pos.par_iter_mut()
        .with_min_len(PAR_MIN)
        .zip(vel.par_iter_mut())
        .zip(omega.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((x, v), w))| {
            if fixed[i] {
                return;
            }
            let dtfm = dtf / mass[i];
            *v += dtfm * force[i];
            *x += dt * *v;
            let dtirot = dtfrot / (radius[i] * radius[i] * mass[i]);
            *w += dtirot * torque[i];
        });
}

/// Step 4 of §4.2: `v += (dtf/m) F; ω += ((dtf/0.4)/(r r m)) T`. Returns the smallest storage
/// index whose velocity or spin became non-finite, if any.
pub fn half_kick(p: &mut Particles, dt: Real) -> Option<usize> {
    let dtf = 0.5 * dt;
    let dtfrot = dtf / SPHERE_INERTIA;
    let Particles {
        vel,
        omega,
        force,
        torque,
        radius,
        mass,
        fixed,
        ..
    } = p;
    vel.par_iter_mut()
        .with_min_len(PAR_MIN)
        .zip(omega.par_iter_mut())
        .enumerate()
        .filter_map(|(i, (v, w))| {
            if fixed[i] {
                return None;
            }
            let dtfm = dtf / mass[i];
            *v += dtfm * force[i];
            let dtirot = dtfrot / (radius[i] * radius[i] * mass[i]);
            *w += dtirot * torque[i];
            (!(v.is_finite() && w.is_finite())).then_some(i)
        })
        .min()
}

/// Zeroes the force and torque accumulators.
pub fn clear_forces(p: &mut Particles) {
    p.force.iter_mut().for_each(|f| *f = Vec3::ZERO);
    p.torque.iter_mut().for_each(|t| *t = Vec3::ZERO);
}
