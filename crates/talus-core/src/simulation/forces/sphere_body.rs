//! The pair part of stage 3 for a sphere and a convex mesh body: LIGGGHTS's mesh-wall contact
//! (docs/sphere-physics.md §7.1–7.4) on the body's surface, at the nearest point of the body to
//! the sphere's centre (`geometry::sphere_mesh`), with the body's velocity at that point, both
//! masses in m* (a fixed body counts as a wall, of infinite mass) and Hertz–Mindlin with the
//! pair's history. Rolling resistance takes the sphere's spin relative to the body's.

use super::convex_of;
use crate::contact::{hertz_mindlin, ContactOptions, History, PairForce};
use crate::geometry::{sphere_mesh, sphere_plane, sphere_sphere};
use crate::material::PairTable;
use crate::particles::Particles;
use crate::shape::Shape;
use crate::Real;

/// Sphere `s` against mesh body `b` at `xb` (its nearest image); `hist` is the pair's history
/// oriented from `s` (the sphere's tangential spring). `Some((force on the sphere, torque on
/// the sphere, torque on the body), δ)` in contact.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn contact(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    (s, b, xb): (usize, usize, crate::Vec3),
    hist: &mut History,
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let a = convex_of(shapes, p, b)?;
    let r = p.radius[s];
    let qb = p.orient[b];
    let y = qb.inverse() * (p.pos[s] - xb);
    if y.length_squared() > (a.origin_radius + r) * (a.origin_radius + r) {
        return None;
    }
    let (q, outside) = sphere_mesh::nearest(a, y);
    let dref = y - q;
    let dist = dref.length();
    if outside && dist > r {
        return None;
    }
    // from the surface point to the centre: the contact normal, into the sphere's side; a
    // centre that went through the surface is pushed back out along the nearest face
    let (dvec, dist) = if outside {
        (qb * dref, dist)
    } else {
        (-(qb * dref), -dist)
    };
    let contact = xb + qb * q;
    let normal = if dist > 0.0 {
        dvec / dist
    } else {
        dvec.normalize_or_zero()
    };
    let v_body = p.vel[b] + p.omega[b].cross(contact - xb);
    let meff = if p.fixed[b] {
        p.mass[s]
    } else {
        sphere_sphere::effective_mass(p.mass[s], p.mass[b])
    };
    let (kin, roll) = sphere_plane::surface(r, meff, p.vel[s], p.omega[s], dist.max(0.0), dvec, normal, v_body);
    // the rolling rate relative to the body: (c/r)(ω_s − ω_b), as the wall takes (c/r) ω_s
    let roll = if p.omega[b] == crate::Vec3::ZERO {
        roll
    } else {
        let (_, roll_b) = sphere_plane::surface(r, meff, p.vel[s], p.omega[b], dist.max(0.0), dvec, normal, v_body);
        roll - roll_b
    };
    let par = table.get(p.material[s] as usize, p.material[b] as usize);
    let (f, t_s) = hertz_mindlin::wall_force(par, opt, &kin, roll, hist, dt, update);
    // the body's torque balances the sphere's about the common contact (rolling resistance
    // included), so the pair conserves angular momentum
    Some((
        PairForce {
            force: f,
            torque_i: t_s,
            torque_j: -(t_s + (p.pos[s] - xb).cross(f)),
        },
        kin.delta,
    ))
}
