//! The pair part of stage 3 for two mesh bodies: the volumetric law (docs/volumetric-model.md,
//! the paper's eq. 7 or its Hertz-exact variant) on the exact overlap of their convex
//! polyhedra (`geometry::mesh_mesh`).

use super::{body, convex_of, curvature_of, parts_of};
use crate::contact::regions::{self, RegionHist};
use crate::contact::volumetric::{self, BodyState};
use crate::contact::{ContactOptions, PairForce};
use crate::geometry::convex::ClipScratch;
use crate::geometry::{mesh_mesh, nonconvex};
use crate::material::PairTable;
use crate::particles::Particles;
use crate::shape::Shape;
use crate::{Real, Vec3};

/// Volumetric contact of two mesh bodies, j at `xj` (its nearest image); `None` when they do
/// not overlap.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn contact(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    i: usize,
    (j, xj): (usize, Vec3),
    hist: &mut crate::contact::History,
    witness: &mut u32,
    clip: &mut ClipScratch,
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let (a, b) = (convex_of(shapes, p, i)?, convex_of(shapes, p, j)?);
    let g = mesh_mesh::contact(a, p.pos[i], p.orient[i], b, xj, p.orient[j], witness, clip)?;
    let par = table.get(p.material[i] as usize, p.material[j] as usize);
    let c_l = 0.5 * (curvature_of(shapes, p, i) + curvature_of(shapes, p, j));
    Some(volumetric::force(
        par,
        opt,
        &g,
        &body(p, i),
        &BodyState { x: xj, ..body(p, j) },
        c_l,
        false,
        hist,
        dt,
        update,
    ))
}

/// Volumetric contact of two mesh bodies of which one at least is not convex, j at `xj`: one
/// contact per connected region of the overlap (`geometry::nonconvex`), each with its own
/// history handed over from the regions of the last evaluation (`contact::regions`); the
/// forces and torques summed, with the deepest region's δ°. `None` when they do not overlap
/// (the regions end).
#[allow(clippy::too_many_arguments)]
pub(super) fn regions_contact(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    i: usize,
    (j, xj): (usize, Vec3),
    (regions, cache): (&mut Vec<RegionHist>, &mut nonconvex::PairCache),
    clip: &mut ClipScratch,
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let (a, b) = (parts_of(shapes, p, i)?, parts_of(shapes, p, j)?);
    let (xi, qi) = (p.pos[i], p.orient[i]);
    let inv = qi.inverse();
    let found = nonconvex::overlap_regions_cached(a, b, inv * p.orient[j], inv * (xj - xi), cache, clip);
    let par = table.get(p.material[i] as usize, p.material[j] as usize);
    let c_l = 0.5 * (curvature_of(shapes, p, i) + curvature_of(shapes, p, j));
    let (bi, bj) = (body(p, i), BodyState { x: xj, ..body(p, j) });
    let mut sum = PairForce::default();
    let mut deepest: Real = 0.0;
    let touching = regions::evaluate(regions, found, update, |r, h| {
        let (f, delta) = volumetric::force(par, opt, &r.posed(xi, qi), &bi, &bj, c_l, false, h, dt, update);
        sum.force += f.force;
        sum.torque_i += f.torque_i;
        sum.torque_j += f.torque_j;
        deepest = deepest.max(delta);
    });
    touching.then_some((sum, deepest))
}
