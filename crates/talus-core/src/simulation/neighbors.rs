//! Stage 2 of the step: the neighbour rebuild (docs/sphere-physics.md §5), and the initial
//! overlap check that reuses the cell grid.

use super::Simulation;
use crate::geometry::convex::{ClipScratch, NO_WITNESS};
use crate::geometry::{mesh_mesh, nonconvex};
use crate::neighbor::CellGrid;
use crate::shape::Shape;
use crate::wall::Motion;
use crate::Real;
use std::collections::HashSet;

impl Simulation {
    /// Saves the contact states by identity, removes particles that left the domain (or that
    /// the API removed), sorts by cell if due, rebuilds grid, pair list and wall list, and
    /// restores the contact states. `count`: a rebuild of the run (false at setup, which also
    /// sorts whenever sorting is on).
    pub(super) fn rebuild(&mut self, count: bool) {
        let nb = &mut self.nb;
        nb.pairs.save(&self.particles, self.periodic.as_ref(), &mut nb.saved);
        nb.walls.save(&self.particles, &mut nb.saved);
        // a particle that left through a periodic face comes back through the opposite one
        if let Some(per) = &self.periodic {
            for x in &mut self.particles.pos {
                *x = per.wrap(*x);
            }
        }
        let n = self.particles.len();
        let mut order: Vec<usize> = match &self.config.domain {
            Some(d) => (0..n).filter(|&i| d.contains(self.particles.pos[i])).collect(),
            None => (0..n).collect(),
        };
        self.counters.removed += (n - order.len()) as u64;
        if !self.to_remove.is_empty() {
            let gone: HashSet<u64> = self.to_remove.drain(..).collect();
            order.retain(|&i| !gone.contains(&self.particles.id[i]));
        }
        let rmax = self.particles.radius.iter().copied().fold(0.0, Real::max);
        let cell = 2.0 * rmax + self.config.skin;
        if self.config.sort_every > 0 && (self.step >= nb.last_sort + self.config.sort_every || !count) {
            nb.last_sort = self.step;
            nb.grid.build(&self.particles.pos, cell);
            let key = &nb.grid.cell_of;
            order.sort_by_key(|&i| (key[i], i));
        }
        if order.len() != n {
            // the energy budget loses what the removed particles carried
            let mut kept = vec![false; n];
            for &i in &order {
                kept[i] = true;
            }
            let gone = (0..n).filter(|&i| !kept[i]);
            self.monitor.budget -= super::monitor::mechanical_energy(&self.particles, self.gravity_acc, gone);
        }
        if order.len() != n || order.iter().enumerate().any(|(k, &i)| k != i) {
            self.particles.permute(&order);
            self.index = None;
        }
        // the integrator's per-particle factors follow the storage order
        self.kick.compute(&self.particles, self.config.dt);
        match &self.periodic {
            Some(per) => nb
                .pairs
                .build_periodic(&self.particles, per, &mut nb.grid, self.config.skin, &nb.saved),
            None => {
                nb.grid.build(&self.particles.pos, cell);
                nb.pairs.build(&self.particles, &nb.grid, self.config.skin, &nb.saved);
            }
        }
        let step = self.pos_step;
        self.update_poses(step);
        let nb = &mut self.nb;
        nb.walls
            .build(&self.particles, &self.walls, &self.poses, self.config.skin, &nb.saved);
        nb.x_hold.clone_from(&self.particles.pos);
        nb.last_build = step;
        self.update_reach();
        self.counters.rebuilds += 1;
    }

    /// Each rotating wall's lever for the rebuild test, from the positions of the last rebuild:
    /// the farthest corner of the wall from its axis, or the farthest point a particle reaches
    /// before the next rebuild.
    pub(super) fn update_reach(&mut self) {
        let rmax = self.particles.radius.iter().copied().fold(0.0, Real::max);
        let nb = &mut self.nb;
        nb.reach.clear();
        for (w, m) in self.walls.iter().zip(&self.motions) {
            let r = match m.map(|m| m.motion) {
                Some(Motion::Rotate { origin, axis, .. }) => {
                    let far = nb
                        .x_hold
                        .iter()
                        .map(|x| (*x - origin).reject_from_normalized(axis).length())
                        .fold(0.0, Real::max);
                    w.reach_from_axis(origin, axis).max(far + rmax + self.config.skin)
                }
                _ => 0.0,
            };
            nb.reach.push(r);
        }
    }

    /// Pairs of particles that overlap by more than `tolerance` times the smaller radius (mesh
    /// bodies: the depth V° / A_c against the volume-equivalent radius), as (id, id, overlap
    /// [m]), sorted by id; pairs of two fixed particles are ignored. For input checks.
    pub fn initial_overlaps(&self, tolerance: Real) -> Vec<(u64, u64, Real)> {
        self.initial_overlaps_up_to(tolerance, usize::MAX)
    }

    /// [`initial_overlaps`](Self::initial_overlaps), stopping once `limit` pairs are found (in
    /// storage order; the ones returned are then sorted by id).
    pub fn initial_overlaps_up_to(&self, tolerance: Real, limit: usize) -> Vec<(u64, u64, Real)> {
        let p = &self.particles;
        let rmax = p.radius.iter().copied().fold(0.0, Real::max);
        let mut grid = CellGrid::default();
        let mut out = Vec::new();
        let mut clip = ClipScratch::default();
        let mut pair = |i: usize, j: usize, out: &mut Vec<(u64, u64, Real)>| {
            if out.len() >= limit || (p.fixed[i] && p.fixed[j]) {
                return;
            }
            let d = if p.rigid[i] && p.rigid[j] {
                match self.mesh_overlap_depth(i, j, &mut clip) {
                    Some(d) => d,
                    None => return,
                }
            } else if p.rigid[i] || p.rigid[j] {
                let (s, b) = if p.rigid[i] { (j, i) } else { (i, j) };
                match self.sphere_body_depth(s, b) {
                    Some(d) => d,
                    None => return,
                }
            } else {
                let xj = crate::math::Periodic::image_of(self.periodic.as_ref(), p.pos[i], p.pos[j]);
                p.radius[i] + p.radius[j] - p.pos[i].distance(xj)
            };
            if d > tolerance * self.overlap_size(i).min(self.overlap_size(j)) {
                out.push((p.id[i].min(p.id[j]), p.id[i].max(p.id[j]), d));
            }
        };
        if let Some(per) = &self.periodic {
            // across the faces too: the pairs of a periodic list without skin
            let mut list = crate::neighbor::PairList::default();
            list.build_periodic(p, per, &mut grid, 0.0, &Default::default());
            for &[i, j] in &list.pairs {
                pair(i as usize, j as usize, &mut out);
            }
        } else {
            grid.build(&p.pos, 2.0 * rmax);
            for i in 0..p.len() {
                if out.len() >= limit {
                    break;
                }
                grid.for_each_near(grid.cell_of[i], |j| {
                    let j = j as usize;
                    if j > i {
                        pair(i, j, &mut out);
                    }
                });
            }
        }
        out.sort_by_key(|a| (a.0, a.1));
        out
    }

    /// The size an overlap of particle `i` is compared with: a sphere's radius, a mesh body's
    /// volume-equivalent radius.
    fn overlap_size(&self, i: usize) -> Real {
        match self.shapes.get(self.particles.shape[i] as usize) {
            Some(Shape::Mesh(m)) if self.particles.rigid[i] => m.equivalent_radius(),
            _ => self.particles.radius[i],
        }
    }

    /// Overlap depth of two mesh bodies, V° / A_c (the depth of a slab of the overlap's volume
    /// over its contact area; docs/volumetric-model.md), or `None` when they do not overlap.
    fn mesh_overlap_depth(&self, i: usize, j: usize, clip: &mut ClipScratch) -> Option<Real> {
        let p = &self.particles;
        let xj = crate::math::Periodic::image_of(self.periodic.as_ref(), p.pos[i], p.pos[j]);
        if p.pos[i].distance(xj) >= p.radius[i] + p.radius[j] {
            return None;
        }
        let view = |k: usize| match self.shapes.get(p.shape[k] as usize) {
            Some(Shape::Mesh(m)) => m.parts_view(),
            _ => None,
        };
        let (a, b) = (view(i)?, view(j)?);
        if let ([a], [b]) = (a.parts, b.parts) {
            let mut witness = NO_WITNESS;
            let g = mesh_mesh::contact(a, p.pos[i], p.orient[i], b, xj, p.orient[j], &mut witness, clip)?;
            let area = g.area_vector.length();
            return (area > 0.0).then(|| g.volume / area);
        }
        // the deepest region
        let inv = p.orient[i].inverse();
        nonconvex::overlap_regions(a, b, inv * p.orient[j], inv * (xj - p.pos[i]), clip)
            .iter()
            .filter(|r| r.area_vector.length() > 0.0)
            .map(|r| r.volume / r.area_vector.length())
            .reduce(Real::max)
    }

    /// Overlap depth of sphere `s` on mesh body `b`: its radius less the distance from its
    /// centre to the body's surface (plus that distance when the centre is inside), or `None`
    /// when they do not overlap.
    fn sphere_body_depth(&self, s: usize, b: usize) -> Option<Real> {
        let p = &self.particles;
        let xb = crate::math::Periodic::image_of(self.periodic.as_ref(), p.pos[s], p.pos[b]);
        if p.pos[s].distance(xb) >= p.radius[s] + p.radius[b] {
            return None;
        }
        let m = match self.shapes.get(p.shape[b] as usize) {
            Some(Shape::Mesh(m)) => m,
            _ => return None,
        };
        let y = p.orient[b].inverse() * (p.pos[s] - xb);
        let Some(a) = &m.convex else {
            // a non-convex body: the distance to its surface, plus it for a centre inside a part
            let nc = m.nonconvex.as_ref()?;
            let d = nc.surface.distance(y);
            let inside = nc
                .parts
                .parts
                .iter()
                .any(|c| c.faces.iter().all(|f| f.normal.dot(y) <= f.offset));
            let depth = if inside { p.radius[s] + d } else { p.radius[s] - d };
            return (depth > 0.0).then_some(depth);
        };
        let (q, outside) = crate::geometry::sphere_mesh::nearest(a, y);
        let d = q.distance(y);
        let depth = if outside { p.radius[s] - d } else { p.radius[s] + d };
        (depth > 0.0).then_some(depth)
    }
}
