//! The pair part of stage 3 for two mesh bodies: the volumetric law (docs/volumetric-model.md,
//! the paper's eq. 7 or its Hertz-exact variant) on the exact overlap of their convex
//! polyhedra (`geometry::mesh_mesh`).

use super::{body, convex_of, curvature_of};
use crate::contact::volumetric::{self, BodyState};
use crate::contact::{ContactOptions, PairForce};
use crate::geometry::convex::ClipScratch;
use crate::geometry::mesh_mesh;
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
