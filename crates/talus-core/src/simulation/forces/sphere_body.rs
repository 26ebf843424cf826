//! The pair part of stage 3 for a sphere and a convex mesh body: LIGGGHTS's mesh-wall contact
//! (docs/sphere-physics.md §7.1–7.4) on the body's surface, at the nearest point of the body to
//! the sphere's centre (`geometry::sphere_mesh`), with the body's velocity at that point, both
//! masses in m* (a fixed body counts as a wall, of infinite mass) and Hertz–Mindlin with the
//! pair's history. Rolling resistance takes the sphere's spin relative to the body's.

use super::{convex_of, nonconvex_of};
use crate::contact::regions::{RegionHist, TRIANGLE};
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
    Some(touch(
        p,
        table,
        opt,
        (s, b, xb),
        (contact, dvec, dist, normal),
        hist,
        dt,
        update,
    ))
}

/// Hertz–Mindlin for sphere `s` touching body `b` (at `xb`) at the world point `contact`, its
/// centre `dvec` (length `dist`, negative when the centre went through the surface) from it,
/// along the unit `normal` towards the sphere: the body's velocity at the contact, both masses
/// in m* (a fixed body is a wall, of infinite mass), the rolling rate relative to the body.
/// (force and torques, δ).
#[allow(clippy::too_many_arguments)]
#[inline]
fn touch(
    p: &Particles,
    table: &PairTable,
    opt: &ContactOptions,
    (s, b, xb): (usize, usize, crate::Vec3),
    (contact, dvec, dist, normal): (crate::Vec3, crate::Vec3, Real, crate::Vec3),
    hist: &mut History,
    dt: Real,
    update: bool,
) -> (PairForce, Real) {
    let r = p.radius[s];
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
    (
        PairForce {
            force: f,
            torque_i: t_s,
            torque_j: -(t_s + (p.pos[s] - xb).cross(f)),
        },
        kin.delta,
    )
}

/// Sphere `s` against non-convex mesh body `b` at `xb`: LIGGGHTS's mesh-wall contact on the
/// body's triangles (docs/sphere-physics.md §7.4, `geometry::sphere_trimesh`), one contact per
/// triangle at its nearest face, edge or corner, a feature shared by triangles counted once,
/// and the wall's history rules: a triangle in contact at the last evaluation keeps its
/// history; a new one is skipped when a coplanar neighbour already touches in this
/// evaluation, and otherwise takes the history of a coplanar neighbour that touched at the
/// last one, so the shear carries over as the sphere rolls from triangle to triangle. Each
/// contact is [`touch`] with the triangle's normal; `regions` holds the touching triangles
/// (tags (triangle, `TRIANGLE`)) with their histories. Forces summed, the deepest δ.
#[allow(clippy::too_many_arguments)]
pub(super) fn contact_nonconvex(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    (s, b, xb): (usize, usize, crate::Vec3),
    regions: &mut Vec<RegionHist>,
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let nc = nonconvex_of(shapes, p, b)?;
    let r = p.radius[s];
    let qb = p.orient[b];
    let y = qb.inverse() * (p.pos[s] - xb);
    let reach = nc.parts.hull.origin_radius + r;
    if y.length_squared() > reach * reach {
        regions.clear();
        return None;
    }
    let surf = &nc.surface.surface;
    let mut near = Vec::new();
    nc.surface.tree.within(y, r, &mut near);
    let old = |t: u32| regions.iter().position(|g| g.tags[0] == [t, TRIANGLE]);
    let mut now: Vec<RegionHist> = Vec::new();
    let mut sum = PairForce::default();
    let mut deepest: Real = 0.0;
    for &t in &near {
        let Some((_, q)) = surf.nearest(t as usize, y) else {
            continue;
        };
        let dref = y - q;
        let dist = dref.length();
        if dist > r {
            continue;
        }
        let mut hist = match old(t) {
            Some(k) => regions[k].hist,
            None => {
                let flat = surf.coplanar_node_neighbours(t as usize);
                let near_t = |u: u32| flat.binary_search(&u).is_ok();
                if now.iter().any(|g| near_t(g.tags[0][0])) {
                    continue;
                }
                regions
                    .iter()
                    .rev()
                    .find(|g| near_t(g.tags[0][0]))
                    .map_or(History::default(), |g| g.hist)
            }
        };
        let nt = surf.normal[t as usize];
        // the face normal, towards the centre, for a centre on the surface
        let normal = qb * if nt.dot(dref) < 0.0 { -nt } else { nt };
        let (f, delta) = touch(
            p,
            table,
            opt,
            (s, b, xb),
            (xb + qb * q, qb * dref, dist, normal),
            &mut hist,
            dt,
            update,
        );
        sum.force += f.force;
        sum.torque_i += f.torque_i;
        sum.torque_j += f.torque_j;
        deepest = deepest.max(delta);
        now.push(RegionHist {
            tags: vec![[t, TRIANGLE]],
            hist,
        });
    }
    let touching = !now.is_empty();
    if update || !touching {
        *regions = now;
    }
    touching.then_some((sum, deepest))
}
