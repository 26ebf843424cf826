//! Verlet lists of candidate sphere pairs and sphere–wall contacts, with their histories.
//!
//! History rules (sphere-physics.md §5.2, §7.2): a pair keeps its history across steps while it
//! stays in the list, even after separating ("stale" history resumes if it touches again before
//! the next rebuild). At a rebuild a pair's history survives only if it was touched since the
//! previous build and still overlaps now. Wall history is zeroed as soon as the contact ends.
//! Histories travel across rebuilds keyed by particle ids, never by storage index.

use super::{CellGrid, IntMap};
use crate::contact::regions::RegionHist;
use crate::contact::History;
use crate::geometry::convex::NO_WITNESS;
use crate::geometry::nonconvex::PairCache;
use crate::geometry::sphere_trimesh::TriGeo;
use crate::particles::Particles;
use crate::tuning::{FORCE_BLOCK as BLOCK, LIST_MIN, MESH_FORCE_BLOCK as MESH_BLOCK};
use crate::wall::{MeshWall, Pose, Wall, PATCH};
use crate::{Real, Vec3};
use rayon::prelude::*;

/// Candidate sphere pairs (i < j in storage order), their histories, and the incidence lists
/// that gather per-pair forces into per-particle sums in a fixed order.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// Storage indices (i, j), i < j; i's pairs are contiguous.
    pub pairs: Vec<[u32; 2]>,
    /// Contact when |x_i − x_j|² < `cut_sq` = (r_i + r_j)² (read for every listed mesh pair and
    /// by the scalar sphere law; the batched sphere path computes the same expression from the
    /// radii instead of streaming it).
    pub cut_sq: Vec<Real>,
    /// Tangential history of each pair (`History::shear`), oriented as stored (i is body i).
    /// Kept apart from the rolling history so that runs without rolling resistance stream half
    /// the bytes.
    pub shear: Vec<Vec3>,
    /// Rolling history of each pair (`History::roll`).
    pub roll: Vec<Vec3>,
    /// Mesh pairs: the face that separated the two bodies, or served as the reference face, at
    /// the last force evaluation (`geometry::convex::overlap_convex_with`): a cache that saves
    /// the face scans; reset by every rebuild.
    pub witness: Vec<u32>,
    /// Touched (in contact) at some force evaluation since the last rebuild.
    pub touched: Vec<bool>,
    /// In contact at the latest force evaluation (its force slot is valid).
    pub active: Vec<bool>,
    /// `block_start[b]..block_start[b+1]`: the pairs whose i lies in particle block b
    /// (particles `b·block() .. (b+1)·block()`).
    pub block_start: Vec<u32>,
    /// `cross_start[q]..cross_start[q+1]` indexes `cross` for particle q.
    pub cross_start: Vec<u32>,
    /// The pairs whose j is q and whose i lies in an earlier block, ascending.
    pub cross: Vec<u32>,
    /// Per block b: the earliest block holding the i of a pair whose j lies in b (b itself when
    /// no pair reaches into b from an earlier block). Block b's forces are complete, and its
    /// cross-block sums can be taken, once every block from `reach_from[b]` to b has done
    /// its own pairs.
    pub reach_from: Vec<u32>,
    /// Pairs with a non-convex body: the contact's regions as of the last force evaluation
    /// (`contact::regions`; empty out of contact). One per pair when [`Self::multi`] is set,
    /// else empty.
    pub regions: Vec<Vec<RegionHist>>,
    /// Pairs with a non-convex body: the part pairs that may touch, kept while the bodies'
    /// relative pose stays within a margin (`geometry::nonconvex::PairCache`: saves searches,
    /// changes no result). Reset by every rebuild and restore; one per pair with `multi`.
    pub caches: Vec<PairCache>,
    /// The scene has non-convex bodies (the `regions` column is kept).
    pub multi: bool,
    /// Particles per force block ([`block_size`]; 0 before the first build).
    block: usize,
}

/// The force-block size for these particles. Mesh scenes: `tuning::MESH_FORCE_BLOCK`. Sphere
/// scenes: one block up to `tuning::FORCE_BLOCK` particles; above, an even number of blocks of
/// equal size, at most that each — so two threads get equal halves (1e5: 14 blocks of 7143, where 12 blocks of
/// 8192 and one of 1696 left a thread idle for about half a block at the end of each step; 1e4:
/// two of 5120, where 8192 + 2048 kept one thread busy four times as long as the other). It
/// depends on the particles only, never on the thread count, so the summation order (and the
/// bits) do not either.
pub fn block_size(p: &Particles) -> usize {
    if p.rigid.iter().any(|&r| r) {
        return MESH_BLOCK;
    }
    sphere_block(p.len())
}

/// Block size of a sphere scene of `n` particles ([`block_size`]).
pub fn sphere_block(n: usize) -> usize {
    let nb = n.div_ceil(BLOCK);
    if nb <= 1 {
        return BLOCK;
    }
    n.div_ceil(nb.next_multiple_of(2))
}

/// Sphere–wall candidates: every particle within `r + skin` of a plane, and every triangle of
/// a wall mesh within `r + skin` of a particle, at the last rebuild.
#[derive(Clone, Debug, Default)]
pub struct WallList {
    /// (particle storage index, wall index), sorted by particle, then wall, then feature.
    pub entries: Vec<[u32; 2]>,
    /// The wall's feature of each entry: 0 for a plane, the triangle for a mesh.
    pub feature: Vec<u32>,
    /// A mesh entry's triangle data (default for a plane), copied at the rebuild so that the
    /// force stage reads it in list order.
    pub geo: Vec<TriGeo>,
    /// History of each entry.
    pub hist: Vec<History>,
    /// A non-convex body against a plane: the contact's regions (as [`PairList::regions`]);
    /// one per entry when [`Self::multi`] is set, else empty.
    pub regions: Vec<Vec<RegionHist>>,
    /// The scene has non-convex bodies.
    pub multi: bool,
    /// In contact at the last force evaluation.
    pub active: Vec<bool>,
    /// Force and torque each entry put on its particle at the last force evaluation (zero out
    /// of contact): the walls' loads.
    pub load: Vec<[Vec3; 2]>,
    /// `start[p]..start[p+1]` indexes `entries` for particle p.
    pub start: Vec<u32>,
}

/// Identity of a particle–particle contact: (lower id, higher id, region of the pair). Convex
/// and sphere pairs have one region, 0.
pub type PairKey = (u64, u64, u32);

/// Identity of a particle–wall contact: (particle id, wall index, feature of the wall). Planes
/// have one feature, 0.
pub type WallKey = (u64, u32, u32);

/// Contact states saved before a rebuild, keyed by contact identity.
#[derive(Default, Debug)]
pub struct SavedHistory {
    pairs: IntMap<PairKey, History>,
    walls: IntMap<WallKey, History>,
    /// Several-region contacts of a pair (oriented from the lower id) or of a particle and a
    /// plane.
    pair_regions: IntMap<(u64, u64), Vec<RegionHist>>,
    wall_regions: IntMap<(u64, u32), Vec<RegionHist>>,
}

impl PairList {
    /// Saves the histories that may survive the rebuild: touched pairs that overlap now, keyed
    /// by (lower id, higher id) and oriented from the lower id; `per`: the periodic axes, if
    /// any (pairs meet through the nearest image).
    pub fn save(&self, p: &Particles, per: Option<&crate::math::Periodic>, saved: &mut SavedHistory) {
        saved.pairs.clear();
        saved.pair_regions.clear();
        for (k, r) in self.regions.iter().enumerate().filter(|(_, r)| !r.is_empty()) {
            let [i, j] = self.pairs[k];
            let (a, b) = (p.id[i as usize], p.id[j as usize]);
            if a < b {
                saved.pair_regions.insert((a, b), r.clone());
            } else {
                saved
                    .pair_regions
                    .insert((b, a), r.iter().map(RegionHist::flipped).collect());
            }
        }
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            if !self.touched[k] {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let rsum = p.radius[i] + p.radius[j];
            let xj = crate::math::Periodic::image_of(per, p.pos[i], p.pos[j]);
            if p.pos[i].distance_squared(xj) < rsum * rsum {
                let (a, b) = (p.id[i], p.id[j]);
                let h = History {
                    shear: self.shear[k],
                    roll: self.roll[k],
                };
                if a < b {
                    saved.pairs.insert((a, b, 0), h);
                } else {
                    saved.pairs.insert((b, a, 0), h.flipped());
                }
            }
        }
    }

    /// Rebuilds the list from the grid (already built on `p.pos`) with cut-off
    /// `r_i + r_j + skin` (inclusive), skipping pairs of two fixed particles (they never move and
    /// nothing acts on them), and restores saved histories.
    pub fn build(&mut self, p: &Particles, grid: &CellGrid, skin: Real, saved: &SavedHistory) {
        let n = p.len();
        let chunks: Vec<Vec<[u32; 2]>> = (0..n)
            .into_par_iter()
            .with_min_len(LIST_MIN)
            .fold(Vec::new, |mut out, i| {
                let xi = p.pos[i];
                let ri = p.radius[i];
                let fi = p.fixed[i];
                // each unordered pair once (the half shell); the test is symmetric in i and j,
                // bit for bit, so the list does not depend on which side finds the pair
                grid.for_each_forward(grid.cell_of[i], i as u32, |j| {
                    let ju = j as usize;
                    if fi && p.fixed[ju] {
                        return;
                    }
                    let cut = ri + p.radius[ju] + skin;
                    if xi.distance_squared(p.pos[ju]) <= cut * cut {
                        out.push([(i as u32).min(j), (i as u32).max(j)]);
                    }
                });
                out
            })
            .collect();
        self.pairs.clear();
        for c in chunks {
            self.pairs.extend_from_slice(&c);
        }
        self.finish(p, saved);
    }

    /// Rebuilds the list as [`Self::build`] does in a box with periodic axes `per`: the
    /// particles within a pair's reach of a periodic face are imaged across it, the grid is
    /// built on the particles and their images, and a pair through an image is listed once
    /// (found from the side of its lower index); the force stage takes the nearest image.
    /// `grid` is scratch space: it is left holding the particles and their images.
    pub fn build_periodic(
        &mut self,
        p: &Particles,
        per: &crate::math::Periodic,
        grid: &mut CellGrid,
        skin: Real,
        saved: &SavedHistory,
    ) {
        let n = p.len();
        let rmax = p.radius.iter().copied().fold(0.0, Real::max);
        let reach = 2.0 * rmax + skin;
        // the images: (position, original index)
        let mut pos = p.pos.clone();
        let mut orig: Vec<u32> = (0..n as u32).collect();
        for i in 0..n {
            let x = p.pos[i];
            // per axis the one shift that brings the particle within reach beyond a face (the
            // box is over twice the reach, so there is at most one), then every combination
            let mut shift = [0.0 as Real; 3];
            for a in (0..3).filter(|&a| per.axes[a]) {
                if x[a] < per.min[a] + reach {
                    shift[a] = per.len[a];
                } else if x[a] >= per.min[a] + per.len[a] - reach {
                    shift[a] = -per.len[a];
                }
            }
            for mask in 1..8u32 {
                if (0..3).any(|a| mask & (1 << a) != 0 && shift[a] == 0.0) {
                    continue;
                }
                let pick = |a: usize| if mask & (1 << a) != 0 { shift[a] } else { 0.0 };
                pos.push(x + Vec3::new(pick(0), pick(1), pick(2)));
                orig.push(i as u32);
            }
        }
        grid.build(&pos, reach);
        let mut found: Vec<[u32; 2]> = Vec::new();
        for e in 0..pos.len() {
            let (xe, oe) = (pos[e], orig[e] as usize);
            grid.for_each_forward(grid.cell_of[e], e as u32, |f| {
                let of = orig[f as usize] as usize;
                let (real_e, real_f) = (e < n, (f as usize) < n);
                if (!real_e && !real_f) || oe == of || (p.fixed[oe] && p.fixed[of]) {
                    return;
                }
                // a pair through an image is met twice (each particle against the other's
                // image): keep it where the real one has the lower index
                if real_e != real_f {
                    let real = if real_e { oe } else { of };
                    if real != oe.min(of) {
                        return;
                    }
                }
                let cut = p.radius[oe] + p.radius[of] + skin;
                if xe.distance_squared(pos[f as usize]) <= cut * cut {
                    found.push([oe.min(of) as u32, oe.max(of) as u32]);
                }
            });
        }
        found.sort_unstable();
        found.dedup();
        self.pairs = found;
        self.finish(p, saved);
    }

    /// The columns of a new pair list: cut-offs, histories restored by identity, blocks.
    fn finish(&mut self, p: &Particles, saved: &SavedHistory) {
        let n = p.len();
        // The 27-cell scan visits j in cell order; sort each i's run by j so the list does not
        // depend on how the grid happened to be laid out.
        self.pairs.par_sort_unstable();
        self.cut_sq.clear();
        self.cut_sq.extend(self.pairs.iter().map(|&[i, j]| {
            let rsum = p.radius[i as usize] + p.radius[j as usize];
            rsum * rsum
        }));
        self.shear.clear();
        self.roll.clear();
        self.witness.clear();
        self.witness.resize(self.pairs.len(), NO_WITNESS);
        self.touched.clear();
        self.active.clear();
        self.active.resize(self.pairs.len(), false);
        self.regions.clear();
        self.caches.clear();
        if self.multi {
            self.caches.resize(self.pairs.len(), PairCache::default());
            self.regions.extend(self.pairs.iter().map(|&[i, j]| {
                let (a, b) = (p.id[i as usize], p.id[j as usize]);
                match saved.pair_regions.get(&(a.min(b), a.max(b))) {
                    Some(r) if a < b => r.clone(),
                    Some(r) => r.iter().map(RegionHist::flipped).collect(),
                    None => Vec::new(),
                }
            }));
        }
        for &[i, j] in &self.pairs {
            let (a, b) = (p.id[i as usize], p.id[j as usize]);
            let h = if a < b {
                saved.pairs.get(&(a, b, 0)).copied()
            } else {
                saved.pairs.get(&(b, a, 0)).map(|h| h.flipped())
            };
            self.touched.push(h.is_some());
            let h = h.unwrap_or_default();
            self.shear.push(h.shear);
            self.roll.push(h.roll);
        }
        self.block = block_size(p);
        self.index_blocks(n);
    }

    /// Replaces the list by `entries` ((i, j) in storage order, ascending, with their history,
    /// touched and active flags and remembered face), as [`Simulation::state`] read them.
    ///
    /// [`Simulation::state`]: crate::Simulation::state
    pub fn restore(&mut self, p: &Particles, entries: impl Iterator<Item = ([u32; 2], History, bool, bool, u32)>) {
        self.pairs.clear();
        self.shear.clear();
        self.roll.clear();
        self.touched.clear();
        self.active.clear();
        self.witness.clear();
        for (ij, h, touched, active, witness) in entries {
            self.pairs.push(ij);
            self.shear.push(h.shear);
            self.roll.push(h.roll);
            self.touched.push(touched);
            self.active.push(active);
            self.witness.push(witness);
        }
        // the regions are restored by the caller
        self.regions.clear();
        self.caches.clear();
        if self.multi {
            self.regions.resize(self.pairs.len(), Vec::new());
            self.caches.resize(self.pairs.len(), PairCache::default());
        }
        self.cut_sq.clear();
        self.cut_sq.extend(self.pairs.iter().map(|&[i, j]| {
            let rsum = p.radius[i as usize] + p.radius[j as usize];
            rsum * rsum
        }));
        self.block = block_size(p);
        self.index_blocks(p.len());
    }

    /// Particles per force block.
    pub fn block(&self) -> usize {
        if self.block == 0 {
            BLOCK
        } else {
            self.block
        }
    }

    /// The per-block pair ranges and the cross-block incidence (pairs are sorted by i).
    fn index_blocks(&mut self, n: usize) {
        let block = self.block();
        let nb = n.div_ceil(block);
        self.block_start.clear();
        self.block_start.push(0);
        let mut k = 0;
        for b in 0..nb {
            let end = ((b + 1) * block) as u32;
            while k < self.pairs.len() && self.pairs[k][0] < end {
                k += 1;
            }
            self.block_start.push(k as u32);
        }
        self.cross_start.clear();
        self.cross_start.resize(n + 1, 0);
        let crosses = |&[i, j]: &[u32; 2]| i as usize / block != j as usize / block;
        self.reach_from.clear();
        self.reach_from.extend(0..nb as u32);
        for pair in self.pairs.iter().filter(|p| crosses(p)) {
            self.cross_start[pair[1] as usize + 1] += 1;
            let (bi, bj) = (pair[0] as usize / block, pair[1] as usize / block);
            self.reach_from[bj] = self.reach_from[bj].min(bi as u32);
        }
        for q in 0..n {
            self.cross_start[q + 1] += self.cross_start[q];
        }
        self.cross.clear();
        self.cross.resize(self.cross_start[n] as usize, 0);
        let mut fill: Vec<u32> = self.cross_start[..n].to_vec();
        for (k, pair) in self.pairs.iter().enumerate() {
            if crosses(pair) {
                let j = pair[1] as usize;
                self.cross[fill[j] as usize] = k as u32;
                fill[j] += 1;
            }
        }
    }
}

impl WallList {
    /// Saves the histories of contacts active at the last force evaluation.
    pub fn save(&self, p: &Particles, saved: &mut SavedHistory) {
        saved.walls.clear();
        saved.wall_regions.clear();
        for (k, r) in self.regions.iter().enumerate().filter(|(_, r)| !r.is_empty()) {
            let [i, w] = self.entries[k];
            saved.wall_regions.insert((p.id[i as usize], w), r.clone());
        }
        for (k, &[i, w]) in self.entries.iter().enumerate() {
            if self.active[k] {
                saved.walls.insert((p.id[i as usize], w, self.feature[k]), self.hist[k]);
            }
        }
    }

    /// Lists every particle within `r + skin` of each plane (or behind it), and each triangle
    /// of a mesh wall within `r + skin` of a sphere (each flat patch with a triangle in reach of
    /// a mesh particle), and restores saved histories. Fixed particles against planes only (a fixed sphere on a wall mesh feels nothing that
    /// moves anything, and would cost a triangle test per step).
    pub fn build(&mut self, p: &Particles, walls: &[Wall], poses: &[Pose], skin: Real, saved: &SavedHistory) {
        self.entries.clear();
        self.feature.clear();
        self.geo.clear();
        self.hist.clear();
        self.regions.clear();
        self.active.clear();
        self.load.clear();
        self.start.clear();
        self.start.push(0);
        let mut near = Vec::new();
        for i in 0..p.len() {
            let reach = p.radius[i] + skin;
            for (w, (wall, pose)) in walls.iter().zip(poses).enumerate() {
                // the wall as built, the particle where the wall's motion puts it
                let x = pose.to_reference(p.pos[i]);
                match wall {
                    Wall::Plane { .. } => {
                        if wall.signed_distance(x) <= reach {
                            self.push(p, saved, i, w, 0, TriGeo::default());
                            if let (Some(r), Some(last)) =
                                (saved.wall_regions.get(&(p.id[i], w as u32)), self.regions.last_mut())
                            {
                                last.clone_from(r);
                            }
                        }
                    }
                    Wall::Mesh { mesh, .. } if !p.rigid[i] && !p.fixed[i] => {
                        mesh.tree.within(x, reach, &mut near);
                        self.push_sphere_mesh(p, saved, (i, w), mesh, &near, x, (reach, 0.5 * skin * (1.0 + 1e-9)));
                    }
                    Wall::Mesh { mesh, .. } if !p.fixed[i] => {
                        // a mesh body: one entry per flat patch in reach, the feature its
                        // lowest triangle (the force stage finds the patch's triangles); when
                        // only one patch's faces are in reach, one entry flagged PATCH that the
                        // force stage meets as the patch's plane (the body moves at most skin/2
                        // before the next rebuild, within `reach`)
                        mesh.tree.within(x, reach, &mut near);
                        if let Some(f) = mesh.flat_patch(&near, x, reach) {
                            let (id, wk) = (p.id[i], w as u32);
                            let h = saved
                                .walls
                                .get(&(id, wk, PATCH | f))
                                .or_else(|| saved.walls.get(&(id, wk, f)))
                                .copied();
                            self.push_entry(i, w, PATCH | f, mesh.surface.geo(f as usize), h);
                            // a non-convex body's regions on the patch (its one entry on this wall)
                            if let (Some(r), Some(last)) = (saved.wall_regions.get(&(id, wk)), self.regions.last_mut())
                            {
                                last.clone_from(r);
                            }
                            continue;
                        }
                        let mut patches: Vec<u32> = near
                            .iter()
                            .filter(|&&t| mesh.surface.distance_squared(t as usize, x) <= reach * reach)
                            .map(|&t| mesh.patch[t as usize])
                            .collect();
                        patches.sort_unstable();
                        patches.dedup();
                        for f in patches {
                            let (id, wk) = (p.id[i], w as u32);
                            let h = saved
                                .walls
                                .get(&(id, wk, f))
                                .or_else(|| saved.walls.get(&(id, wk, PATCH | f)))
                                .copied();
                            self.push_entry(i, w, f, TriGeo::default(), h);
                        }
                    }
                    Wall::Mesh { .. } => {}
                }
            }
            self.start.push(self.entries.len() as u32);
        }
    }

    /// Sphere `i`'s entries on wall mesh `w` given the triangles `near` in its reach from `x`
    /// (the wall's frame): one for the whole flat patch when the sphere can only meet its plane
    /// ([`MeshWall::flat_patch`]), else one per triangle it may touch, a triangle inside a flat
    /// region only when the foot of `x` lies within `margin` of it (`reach`: the sphere's radius
    /// and skin) (the wall and the particle
    /// move apart by at most skin/2 before the next rebuild; the rebuild test counts the
    /// wall's motion). A history moves between the two forms: the patch takes the history of
    /// its triangle that was in contact, and the patch's history goes to the triangle under
    /// the sphere, where LIGGGHTS's hand-over carries it on.
    #[allow(clippy::too_many_arguments)]
    fn push_sphere_mesh(
        &mut self,
        p: &Particles,
        saved: &SavedHistory,
        (i, w): (usize, usize),
        mesh: &MeshWall,
        near: &[u32],
        x: Vec3,
        (reach, margin): (Real, Real),
    ) {
        let (id, wk) = (p.id[i], w as u32);
        let surf = &mesh.surface;
        if let Some(patch) = mesh.flat_patch(near, x, reach) {
            let key = (id, wk, PATCH | patch);
            let h = saved
                .walls
                .get(&key)
                .or_else(|| near.iter().find_map(|&t| saved.walls.get(&(id, wk, t))))
                .copied();
            self.push_entry(i, w, PATCH | patch, surf.geo(patch as usize), h);
            return;
        }
        let mut handed = false;
        for &t in near {
            if !surf.within_reach(t as usize, x, reach, margin) {
                continue;
            }
            let geo = surf.geo(t as usize);
            let mut h = saved.walls.get(&(id, wk, t)).copied();
            if h.is_none() && !handed && geo.face_point(x).is_some() {
                h = saved.walls.get(&(id, wk, PATCH | mesh.patch[t as usize])).copied();
                handed = h.is_some();
            }
            self.push_entry(i, w, t, geo, h);
        }
    }

    fn push(&mut self, p: &Particles, saved: &SavedHistory, i: usize, w: usize, feature: u32, geo: TriGeo) {
        let h = saved.walls.get(&(p.id[i], w as u32, feature)).copied();
        self.push_entry(i, w, feature, geo, h);
    }

    fn push_entry(&mut self, i: usize, w: usize, feature: u32, geo: TriGeo, h: Option<History>) {
        if self.multi {
            self.regions.push(Vec::new());
        }
        self.entries.push([i as u32, w as u32]);
        self.feature.push(feature);
        self.geo.push(geo);
        self.active.push(h.is_some());
        self.hist.push(h.unwrap_or_default());
        self.load.push([Vec3::ZERO; 2]);
    }
}

impl WallList {
    /// Replaces the list by `entries` ((particle, wall) ascending, feature, history, active
    /// flag) on `walls`.
    pub fn restore(
        &mut self,
        p: &Particles,
        walls: &[Wall],
        entries: impl Iterator<Item = ([u32; 2], u32, History, bool)>,
    ) {
        self.entries.clear();
        self.feature.clear();
        self.geo.clear();
        self.hist.clear();
        self.active.clear();
        self.load.clear();
        for (e, f, h, a) in entries {
            self.load.push([Vec3::ZERO; 2]);
            self.geo.push(match &walls[e[1] as usize] {
                Wall::Mesh { mesh, .. } if !p.rigid[e[0] as usize] || f & PATCH != 0 => {
                    mesh.surface.geo((f & !PATCH) as usize)
                }
                Wall::Mesh { .. } => TriGeo::default(),
                Wall::Plane { .. } => TriGeo::default(),
            });
            self.entries.push(e);
            self.feature.push(f);
            self.hist.push(h);
            self.active.push(a);
        }
        // the regions are restored by the caller
        self.regions.clear();
        if self.multi {
            self.regions.resize(self.entries.len(), Vec::new());
        }
        self.start.clear();
        self.start.resize(p.len() + 1, 0);
        for &[i, _] in &self.entries {
            self.start[i as usize + 1] += 1;
        }
        for q in 0..p.len() {
            self.start[q + 1] += self.start[q];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_blocks_are_even_in_number_equal_and_at_most_the_limit() {
        assert_eq!(sphere_block(0), BLOCK);
        assert_eq!(sphere_block(1000), BLOCK);
        assert_eq!(sphere_block(BLOCK), BLOCK);
        assert_eq!(sphere_block(10_240), 5120);
        assert_eq!(sphere_block(100_000), 7143);
        for n in (BLOCK + 1..40 * BLOCK).step_by(977) {
            let b = sphere_block(n);
            let nb = n.div_ceil(b);
            assert!(b <= BLOCK && nb % 2 == 0, "{n}: {b} x {nb}");
            // equal sizes: the last block is short by less than one particle per block
            assert!(nb * b - n < nb, "{n}: {b} x {nb}");
        }
    }
}
