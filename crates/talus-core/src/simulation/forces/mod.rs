//! Stage 3 of the step: contact forces by blocks of particles, then each block's body forces
//! (gravity, external loads).

mod mesh_pair;
mod sphere_body;
mod walls;

use super::{Simulation, StepStats, RUNAWAY_OVERLAP};
use crate::contact::regions::RegionHist;
use crate::contact::volumetric::BodyState;
use crate::contact::{hertz_mindlin, ContactOptions, History, PairForce};
use crate::geometry::convex::{ClipScratch, ConvexPolyhedron};
use crate::geometry::nonconvex::PairCache;
use crate::geometry::sphere_sphere;
use crate::geometry::sphere_trimesh::TriGeo;
use crate::material::PairTable;
use crate::par;
use crate::particles::Particles;
use crate::shape::Shape;
use crate::wall::{Pose, Wall};
use crate::{Real, Vec3};

impl Simulation {
    /// Step 3 of §4.2: contact forces summed per particle, then the body forces.
    ///
    /// Particles are taken in blocks (`PairList::block`: equal blocks of at most 8192
    /// particles, an even number of them; 64 when there are mesh bodies; storage order, i.e.
    /// cell order), one task per block: the block's pairs (those whose i is in the block) in
    /// list order, adding each contact's force to its particles in the block and leaving it in
    /// the pair's slot when j lies in a later block; then the block's wall contacts, then
    /// gravity and the external loads. Then, as soon as every block reaching into it is done
    /// (in the task that joins them), each particle of the block adds the slots of its
    /// cross-block pairs in list order. Every particle's sum is thus taken in one fixed order
    /// whatever the number of threads — the same bits on 1 and N threads — and within a block
    /// it is the order of the pair list, as LIGGGHTS adds a half list.
    pub(super) fn compute_forces(&mut self, update: bool) {
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        // the accumulators start at zero: cleared by the drift that used them (or never
        // written before the first evaluation)
        debug_assert!(force.iter().chain(&torque).all(|f| *f == Vec3::ZERO));
        self.update_poses(self.pos_step);
        let ctx = ForceCtx {
            p: &self.particles,
            shapes: &self.shapes,
            table: &self.pair_params,
            opt: self.config.contact,
            walls: &self.walls,
            poses: &self.poses,
            dt: self.config.dt,
            update,
            lanes: self.lanes,
            gravity: self.gravity_acc,
            external: self.external,
            periodic: self.periodic,
        };
        let pl = &mut self.nb.pairs;
        let wl = &mut self.nb.walls;
        let n = force.len();
        self.pair_buf.resize(pl.pairs.len(), PairForce::default());
        self.clip.resize_with(n.div_ceil(pl.block()), ClipScratch::default);
        let lists = Lists {
            pairs: &pl.pairs,
            cut_sq: &pl.cut_sq,
            block_start: &pl.block_start,
            block: pl.block(),
            walls: &wl.entries,
            wall_feature: &wl.feature,
            wall_geo: &wl.geo,
            wall_start: &wl.start,
            cross_start: &pl.cross_start,
            cross: &pl.cross,
            reach_from: &pl.reach_from,
        };
        let mut data = BlockData {
            force: &mut force,
            torque: &mut torque,
            shear: &mut pl.shear,
            roll: &mut pl.roll,
            witness: &mut pl.witness,
            regions: &mut pl.regions,
            caches: &mut pl.caches,
            touched: &mut pl.touched,
            active: &mut pl.active,
            slot: &mut self.pair_buf,
            wall_hist: &mut wl.hist,
            wall_regions: &mut wl.regions,
            wall_active: &mut wl.active,
            wall_load: &mut wl.load,
            clip: &mut self.clip,
        };
        let block = lists.block;
        let nb = n.div_ceil(block);
        let parallel = !par::serial(n, block);
        let (pacc, wacc) = if nb == 0 {
            (Acc::default(), Acc::default())
        } else {
            ctx.blocks(0, nb, &mut data, &lists, parallel)
        };
        self.particles.force = force;
        self.particles.torque = torque;
        self.stats = StepStats {
            contacts: pacc.n + wacc.n,
            max_overlap: Real::max(pacc.max_delta, wacc.max_delta),
        };
        self.counters.candidate_checks += (self.nb.pairs.pairs.len() + self.nb.walls.entries.len()) as u64;
        self.counters.contact_evals += (pacc.n + wacc.n) as u64;
        if pacc.worst > RUNAWAY_OVERLAP {
            let [i, j] = self.nb.pairs.pairs[pacc.worst_k];
            let ids = vec![self.particles.id[i as usize], self.particles.id[j as usize]];
            self.flag(
                ids,
                format!(
                    "runaway overlap: {:.3} of the smaller radius (the time step is too large or the \
                     particles were placed inside each other)",
                    pacc.worst
                ),
            );
        } else if wacc.worst > RUNAWAY_OVERLAP {
            let [i, w] = self.nb.walls.entries[wacc.worst_k];
            self.flag(
                vec![self.particles.id[i as usize]],
                format!(
                    "runaway overlap: {:.3} of the radius into wall {w} (the time step is too large, or the \
                     particle is driven through the wall)",
                    wacc.worst
                ),
            );
        }
    }
}

/// Contact counts of one force evaluation, combined in chunk order.
#[derive(Clone, Copy, Debug)]
struct Acc {
    n: usize,
    max_delta: Real,
    /// Worst overlap ratio δ / r_min and its contact index (the lowest index on ties).
    worst: Real,
    worst_k: usize,
}

impl Default for Acc {
    fn default() -> Self {
        Acc {
            n: 0,
            max_delta: 0.0,
            worst: 0.0,
            worst_k: usize::MAX,
        }
    }
}

impl Acc {
    #[inline]
    fn add(&mut self, delta: Real, ratio: Real, k: usize) {
        self.n += 1;
        self.max_delta = Real::max(self.max_delta, delta);
        if ratio > self.worst {
            self.worst = ratio;
            self.worst_k = k;
        }
    }

    fn join(a: Acc, b: Acc) -> Acc {
        let (worst, worst_k) = if b.worst > a.worst || (b.worst == a.worst && b.worst_k < a.worst_k) {
            (b.worst, b.worst_k)
        } else {
            (a.worst, a.worst_k)
        };
        Acc {
            n: a.n + b.n,
            max_delta: Real::max(a.max_delta, b.max_delta),
            worst,
            worst_k,
        }
    }
}

/// The lists the force stage reads.
struct Lists<'a> {
    pairs: &'a [[u32; 2]],
    cut_sq: &'a [Real],
    block_start: &'a [u32],
    /// Particles per block.
    block: usize,
    walls: &'a [[u32; 2]],
    wall_feature: &'a [u32],
    wall_geo: &'a [TriGeo],
    wall_start: &'a [u32],
    cross_start: &'a [u32],
    cross: &'a [u32],
    reach_from: &'a [u32],
}

/// What the force stage writes, for a run of whole blocks (each slice starts at the run's
/// first particle, pair or wall entry).
struct BlockData<'a> {
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
    shear: &'a mut [Vec3],
    roll: &'a mut [Vec3],
    witness: &'a mut [u32],
    /// Empty without non-convex bodies.
    regions: &'a mut [Vec<RegionHist>],
    /// Empty without non-convex bodies.
    caches: &'a mut [PairCache],
    touched: &'a mut [bool],
    active: &'a mut [bool],
    slot: &'a mut [PairForce],
    wall_hist: &'a mut [History],
    /// Empty without non-convex bodies.
    wall_regions: &'a mut [Vec<RegionHist>],
    wall_active: &'a mut [bool],
    /// Force and torque each wall entry put on its particle.
    wall_load: &'a mut [[Vec3; 2]],
    /// One per block.
    clip: &'a mut [ClipScratch],
}

impl<'a> BlockData<'a> {
    /// The same slices, borrowed again.
    fn reborrow(&mut self) -> BlockData<'_> {
        BlockData {
            force: self.force,
            torque: self.torque,
            shear: self.shear,
            roll: self.roll,
            witness: self.witness,
            regions: self.regions,
            caches: self.caches,
            touched: self.touched,
            active: self.active,
            slot: self.slot,
            wall_hist: self.wall_hist,
            wall_regions: self.wall_regions,
            wall_active: self.wall_active,
            wall_load: self.wall_load,
            clip: self.clip,
        }
    }

    /// Splits after `np` particles, `nk` pairs, `nw` wall entries and `nb` blocks (the halves
    /// borrow `self`, which is whole again when they are gone).
    fn split(&mut self, np: usize, nk: usize, nw: usize, nb: usize) -> (BlockData<'_>, BlockData<'_>) {
        let (f0, f1) = self.force.split_at_mut(np);
        let (t0, t1) = self.torque.split_at_mut(np);
        let (h0, h1) = self.shear.split_at_mut(nk);
        let (r0, r1) = self.roll.split_at_mut(nk);
        let (x0, x1) = self.witness.split_at_mut(nk);
        let (g0, g1) = split_column(self.regions, nk);
        let (pc0, pc1) = split_column(self.caches, nk);
        let (wg0, wg1) = split_column(self.wall_regions, nw);
        let (u0, u1) = self.touched.split_at_mut(nk);
        let (a0, a1) = self.active.split_at_mut(nk);
        let (s0, s1) = self.slot.split_at_mut(nk);
        let (wh0, wh1) = self.wall_hist.split_at_mut(nw);
        let (wa0, wa1) = self.wall_active.split_at_mut(nw);
        let (wl0, wl1) = self.wall_load.split_at_mut(nw);
        let (c0, c1) = self.clip.split_at_mut(nb);
        (
            BlockData {
                force: f0,
                torque: t0,
                shear: h0,
                roll: r0,
                witness: x0,
                regions: g0,
                caches: pc0,
                touched: u0,
                active: a0,
                slot: s0,
                wall_hist: wh0,
                wall_regions: wg0,
                wall_active: wa0,
                wall_load: wl0,
                clip: c0,
            },
            BlockData {
                force: f1,
                torque: t1,
                shear: h1,
                roll: r1,
                witness: x1,
                regions: g1,
                caches: pc1,
                touched: u1,
                active: a1,
                slot: s1,
                wall_hist: wh1,
                wall_regions: wg1,
                wall_active: wa1,
                wall_load: wl1,
                clip: c1,
            },
        )
    }
}

/// What a contact evaluation reads (the particle forces and torques are not in `p`: they are
/// taken out while being written).
struct ForceCtx<'a> {
    p: &'a Particles,
    shapes: &'a [Shape],
    table: &'a PairTable,
    opt: ContactOptions,
    walls: &'a [Wall],
    /// Each wall's pose at the positions' time.
    poses: &'a [Pose],
    dt: Real,
    update: bool,
    /// Sphere pairs go through the batched kernel (no mesh bodies in the run).
    lanes: bool,
    gravity: Vec3,
    /// Add `Particles::ext_force` and `ext_torque` (some particle carries an external load).
    external: bool,
    /// Periodic axes: a pair meets through the nearest image of j.
    periodic: Option<crate::math::Periodic>,
}

impl ForceCtx<'_> {
    /// Where particle j meets particle i: its nearest image (itself without periodic axes).
    #[inline(always)]
    fn pos_j(&self, i: usize, j: usize) -> Vec3 {
        crate::math::Periodic::image_of(self.periodic.as_ref(), self.p.pos[i], self.p.pos[j])
    }
}

/// A run of the pair list (`base` is the index of its first pair) with its scratch space.
struct PairChunk<'a> {
    base: usize,
    pairs: &'a [[u32; 2]],
    cut_sq: &'a [Real],
    shear: &'a mut [Vec3],
    roll: &'a mut [Vec3],
    witness: &'a mut [u32],
    /// Empty without non-convex bodies.
    regions: &'a mut [Vec<RegionHist>],
    /// Empty without non-convex bodies.
    caches: &'a mut [PairCache],
    touched: &'a mut [bool],
    active: &'a mut [bool],
    clip: &'a mut ClipScratch,
}

impl ForceCtx<'_> {
    /// The force stage for blocks `b0..b1` (`d` starts at block b0), halving the run with
    /// `rayon::join` when `parallel`: each block's own pairs, walls and gravity
    /// ([`block`](Self::block)), then its cross-block sums ([`cross_sums`](Self::cross_sums))
    /// as soon as every block reaching into it is done — in the call that covers both
    /// (`PairList::reach_from`), right after its halves are joined. Returns (pair counts, wall
    /// counts).
    fn blocks(&self, b0: usize, b1: usize, d: &mut BlockData, l: &Lists, parallel: bool) -> (Acc, Acc) {
        if b1 - b0 == 1 {
            // a block that an earlier one reaches into is finished by a caller
            return self.block(b0, d.reborrow(), l);
        }
        let mid = (b0 + b1) / 2;
        let np = (mid - b0) * l.block;
        let nk = (l.block_start[mid] - l.block_start[b0]) as usize;
        let nw = (l.wall_start[mid * l.block] - l.wall_start[b0 * l.block]) as usize;
        let (a, b) = {
            let (mut lo, mut hi) = d.split(np, nk, nw, mid - b0);
            if parallel {
                rayon::join(
                    || self.blocks(b0, mid, &mut lo, l, true),
                    || self.blocks(mid, b1, &mut hi, l, true),
                )
            } else {
                (
                    self.blocks(b0, mid, &mut lo, l, false),
                    self.blocks(mid, b1, &mut hi, l, false),
                )
            }
        };
        for b in mid..b1 {
            let from = l.reach_from[b] as usize;
            if from < mid && from >= b0 {
                self.cross_sums(b, b0, d, l);
            }
        }
        (Acc::join(a.0, b.0), Acc::join(a.1, b.1))
    }

    /// Block b's cross-block sums: each particle subtracts the forces (and adds the torques on
    /// j) that pairs from earlier blocks left in their slots, in list order. `d` starts at block
    /// b0 and covers every block from `reach_from[b]` to b.
    fn cross_sums(&self, b: usize, b0: usize, d: &mut BlockData, l: &Lists) {
        let n = self.p.len();
        let (p0, k0) = (b0 * l.block, l.block_start[b0] as usize);
        for q in b * l.block..((b + 1) * l.block).min(n) {
            for &k in &l.cross[l.cross_start[q] as usize..l.cross_start[q + 1] as usize] {
                let k = k as usize - k0;
                if d.active[k] {
                    d.force[q - p0] -= d.slot[k].force;
                    d.torque[q - p0] += d.slot[k].torque_j;
                }
            }
        }
    }

    /// The body forces of particles `base..end` (`force` and `torque` start at `base`): gravity
    /// (LIGGGHTS `fix gravity`, m g), then the external loads a coupled solver set.
    #[inline]
    fn body_forces(&self, base: usize, end: usize, force: &mut [Vec3], torque: &mut [Vec3]) {
        let p = self.p;
        for (f, &m) in force[..end - base].iter_mut().zip(&p.mass[base..end]) {
            *f += m * self.gravity;
        }
        if self.external {
            for (f, &e) in force[..end - base].iter_mut().zip(&p.ext_force[base..end]) {
                *f += e;
            }
            for (t, &e) in torque[..end - base].iter_mut().zip(&p.ext_torque[base..end]) {
                *t += e;
            }
        }
    }

    /// One block's own work: its pairs, its wall contacts, gravity (cross-block sums follow in
    /// [`blocks`](Self::blocks)).
    fn block(&self, b: usize, d: BlockData, l: &Lists) -> (Acc, Acc) {
        let n = self.p.len();
        let (base, end) = (b * l.block, ((b + 1) * l.block).min(n));
        let (k0, k1) = (l.block_start[b] as usize, l.block_start[b + 1] as usize);
        let BlockData {
            force,
            torque,
            shear,
            roll,
            witness,
            regions,
            caches,
            touched,
            active,
            slot,
            wall_hist,
            wall_regions,
            wall_active,
            wall_load,
            clip,
        } = d;
        let chunk = PairChunk {
            base: k0,
            pairs: &l.pairs[k0..k1],
            cut_sq: &l.cut_sq[k0..k1],
            shear: &mut shear[..k1 - k0],
            roll: &mut roll[..k1 - k0],
            witness: &mut witness[..k1 - k0],
            regions: split_column(regions, k1 - k0).0,
            caches: split_column(caches, k1 - k0).0,
            touched: &mut touched[..k1 - k0],
            active: &mut active[..k1 - k0],
            clip: &mut clip[0],
        };
        let pacc = self.pairs(chunk, |k, [i, j], c| {
            force[i - base] += c.force;
            torque[i - base] += c.torque_i;
            if j < end {
                force[j - base] -= c.force;
                torque[j - base] += c.torque_j;
            } else {
                slot[k] = c;
            }
        });
        let (w0, w1) = (l.wall_start[base] as usize, l.wall_start[end] as usize);
        let mut wacc = Acc::default();
        let entries = &l.walls[w0..w1];
        wall_load.fill([Vec3::ZERO; 2]);
        let mut a = 0;
        while a < entries.len() {
            let [i, w] = entries[a];
            let i = i as usize;
            let mut sink = |k: usize, (f, t, delta): (Vec3, Vec3, Real)| {
                force[i - base] += f;
                torque[i - base] += t;
                wall_load[k] = [f, t];
                wacc.add(delta, delta / self.p.radius[i], w0 + k);
            };
            if let (Wall::Mesh { mesh, material }, true) = (&self.walls[w as usize], self.p.rigid[i]) {
                // a mesh body's patches of one mesh, together (one search of the mesh's tree)
                let n = entries[a..].iter().take_while(|e| **e == [i as u32, w]).count();
                let g = a..a + n;
                self.body_mesh_wall(
                    i,
                    mesh,
                    &self.poses[w as usize],
                    *material,
                    &l.wall_feature[w0 + a..w0 + a + n],
                    (&mut wall_hist[g.clone()], &mut wall_active[g.clone()]),
                    wall_regions.get_mut(g).unwrap_or_default(),
                    &mut clip[0],
                    |k, c| sink(a + k, c),
                );
                a += n;
            } else if let Wall::Mesh { mesh, material } = &self.walls[w as usize] {
                // a sphere's triangles of one mesh, together (the hand-over reads them all)
                let n = entries[a..].iter().take_while(|e| **e == [i as u32, w]).count();
                let g = a..a + n;
                let features = &l.wall_feature[w0 + a..w0 + a + n];
                let geo = &l.wall_geo[w0 + a..w0 + a + n];
                self.mesh_wall(
                    i,
                    mesh,
                    &self.poses[w as usize],
                    *material,
                    (features, geo),
                    &mut wall_hist[g.clone()],
                    &mut wall_active[g],
                    |k, c| sink(a + k, c),
                );
                a += n;
            } else {
                match self.wall(i, w as usize, &mut wall_hist[a], wall_regions.get_mut(a), &mut clip[0]) {
                    Some(c) => {
                        wall_active[a] = true;
                        sink(a, c);
                    }
                    None => wall_active[a] = false,
                }
                a += 1;
            }
        }
        self.body_forces(base, end, force, torque);
        (pacc, wacc)
    }

    /// Every pair of the chunk: flags, histories, and `sink(local index, [i, j], force)` for each
    /// contact in ascending order. Returns the chunk's counts.
    #[inline(always)]
    fn pairs(&self, mut ch: PairChunk, mut sink: impl FnMut(usize, [usize; 2], PairForce)) -> Acc {
        use crate::contact::hertz_mindlin::batch::{Batch, LANES};
        let p = self.p;
        ch.active.fill(false);
        let mut acc = Acc::default();
        // every lane of every field is written for each group: one batch serves them all
        let mut b = Batch::default();
        // one material: the parameters are the same in every lane of every group
        let single = self.table.len() == 1;
        if self.lanes && single {
            for l in 0..LANES {
                b.set_params(l, self.table.get(0, 0));
            }
        }
        // Which listed pairs overlap, without branches, so that the contact loop has no
        // unpredictable branch between one contact and the next; a sub-run of the pairs at a
        // time into a scratch list that stays in the first-level cache (a list as long as the
        // block's pairs streamed 8 bytes per listed pair through memory). Candidates that do not
        // fill a batch of LANES wait for the next sub-run, so the batches are those of one list.
        const RUN: usize = crate::tuning::CANDIDATE_RUN;
        let mut cand = [0u32; RUN + LANES];
        let mut m = 0;
        let npairs = ch.pairs.len();
        for k0 in (0..npairs).step_by(RUN) {
            let k1 = (k0 + RUN).min(npairs);
            if self.lanes && self.periodic.is_none() {
                // spheres: (r_i + r_j)² from the radii, as the list build computes its
                // cut-off column (the same bits), which is then not streamed
                for (k, &[i, j]) in ch.pairs[k0..k1].iter().enumerate() {
                    let (i, j) = (i as usize, j as usize);
                    let rsq = (p.pos[i] - p.pos[j]).length_squared();
                    let rsum = p.radius[i] + p.radius[j];
                    cand[m] = (k0 + k) as u32;
                    m += (rsq < rsum * rsum) as usize;
                }
            } else if self.lanes {
                // the same through the nearest image
                for (k, &[i, j]) in ch.pairs[k0..k1].iter().enumerate() {
                    let (i, j) = (i as usize, j as usize);
                    let rsq = (p.pos[i] - self.pos_j(i, j)).length_squared();
                    let rsum = p.radius[i] + p.radius[j];
                    cand[m] = (k0 + k) as u32;
                    m += (rsq < rsum * rsum) as usize;
                }
            } else {
                for (k, (&[i, j], &cut_sq)) in ch.pairs[k0..k1].iter().zip(&ch.cut_sq[k0..k1]).enumerate() {
                    let rsq = (p.pos[i as usize] - self.pos_j(i as usize, j as usize)).length_squared();
                    cand[m] = (k0 + k) as u32;
                    m += (rsq < cut_sq) as usize;
                }
            }
            let ready = if k1 == npairs || !self.lanes { m } else { m - m % LANES };
            self.contacts(&mut ch, &cand[..ready], &mut b, single, &mut acc, &mut sink);
            cand.copy_within(ready..m, 0);
            m -= ready;
        }
        acc
    }

    /// The listed pairs `cand` (local indices, ascending) of the chunk that overlap: histories,
    /// flags, and `sink` for each contact in order.
    #[inline(always)]
    fn contacts(
        &self,
        ch: &mut PairChunk,
        cand: &[u32],
        b: &mut crate::contact::hertz_mindlin::batch::Batch,
        single: bool,
        acc: &mut Acc,
        sink: &mut impl FnMut(usize, [usize; 2], PairForce),
    ) {
        let p = self.p;
        if self.lanes {
            use crate::contact::hertz_mindlin::batch::{self as hl, LANES};
            // the rolling springs are streamed only when some pair has rolling resistance
            let rolling = self.table.any_rolling();
            for group in cand.chunks(LANES) {
                for l in 0..LANES {
                    // unused lanes repeat the first contact (finite inputs; results dropped)
                    let k = group[if l < group.len() { l } else { 0 }] as usize;
                    let [i, j] = ch.pairs[k];
                    let (i, j) = (i as usize, j as usize);
                    let dx = p.pos[i] - self.pos_j(i, j);
                    b.dx.set(l, dx);
                    b.rsq.0[l] = dx.length_squared();
                    b.ri.0[l] = p.radius[i];
                    b.rj.0[l] = p.radius[j];
                    b.vi.set(l, p.vel[i]);
                    b.vj.set(l, p.vel[j]);
                    b.wi.set(l, p.omega[i]);
                    b.wj.set(l, p.omega[j]);
                    // R* and m* per contact (LIGGGHTS's expressions; reading them from a
                    // per-pair column instead streams 16 more bytes per listed pair)
                    b.reff.0[l] = sphere_sphere::effective_radius(p.radius[i], p.radius[j]);
                    b.meff.0[l] = sphere_sphere::effective_mass(p.mass[i], p.mass[j]);
                    if !single {
                        b.set_params(l, self.table.get(p.material[i] as usize, p.material[j] as usize));
                    }
                    b.shear.set(l, ch.shear[k]);
                }
                if rolling {
                    b.load_roll(ch.roll, group);
                }
                let out = hl::pair_force(&self.opt, b, self.dt, self.update);
                if rolling {
                    b.store_roll(ch.roll, group);
                }
                for (l, &k) in group.iter().enumerate() {
                    let k = k as usize;
                    let [i, j] = ch.pairs[k];
                    let (i, j) = (i as usize, j as usize);
                    ch.shear[k] = b.shear.get(l);
                    ch.touched[k] = true;
                    ch.active[k] = true;
                    let f = PairForce {
                        force: out.force.get(l),
                        torque_i: out.torque_i.get(l),
                        torque_j: out.torque_j.get(l),
                    };
                    sink(k, [i, j], f);
                    let delta = out.delta.0[l];
                    acc.add(delta, delta / p.radius[i].min(p.radius[j]), ch.base + k);
                }
            }
            return;
        }
        for &k in cand {
            let k = k as usize;
            let [i, j] = ch.pairs[k];
            let (i, j) = (i as usize, j as usize);
            let mut h = History {
                shear: ch.shear[k],
                roll: ch.roll[k],
            };
            let multi = ch.regions.get_mut(k).zip(ch.caches.get_mut(k));
            let hit = self.pair(i, j, ch.cut_sq[k], &mut h, &mut ch.witness[k], multi, ch.clip);
            ch.shear[k] = h.shear;
            ch.roll[k] = h.roll;
            if let Some((f, delta)) = hit {
                ch.touched[k] = true;
                ch.active[k] = true;
                sink(k, [i, j], f);
                acc.add(delta, delta / p.radius[i].min(p.radius[j]), ch.base + k);
            }
        }
    }

    /// One listed pair: `Some((force, δ))` in contact, `None` out of touch (a mesh pair's
    /// history ends with the contact; a sphere pair keeps its stale history, §5.2).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn pair(
        &self,
        i: usize,
        j: usize,
        cut_sq: Real,
        hist: &mut History,
        witness: &mut u32,
        multi: Option<(&mut Vec<RegionHist>, &mut PairCache)>,
        clip: &mut ClipScratch,
    ) -> Option<(PairForce, Real)> {
        let p = self.p;
        let dx = p.pos[i] - self.pos_j(i, j);
        let rsq = dx.length_squared();
        if rsq >= cut_sq {
            return None;
        }
        if p.rigid[i] != p.rigid[j] {
            // a sphere and a mesh body: the law sees the sphere as i, the history is i's
            let (s, b) = if p.rigid[i] { (j, i) } else { (i, j) };
            let swap = s != i;
            if let (Some((regions, _)), Some(_)) = (multi, nonconvex_of(self.shapes, p, b)) {
                // a non-convex body: one contact per triangle touched, the histories the
                // sphere's while the law runs
                let flip = |g: &mut Vec<RegionHist>| g.iter_mut().for_each(|r| r.hist = r.hist.flipped());
                if swap {
                    flip(regions);
                }
                let r = sphere_body::contact_nonconvex(
                    p,
                    self.shapes,
                    self.table,
                    &self.opt,
                    (s, b, self.pos_j(s, b)),
                    regions,
                    self.dt,
                    self.update,
                );
                if swap {
                    flip(regions);
                }
                return r.map(|(f, d)| (if swap { f.swapped() } else { f }, d));
            }
            if swap {
                *hist = hist.flipped();
            }
            let r = sphere_body::contact(
                p,
                self.shapes,
                self.table,
                &self.opt,
                (s, b, self.pos_j(s, b)),
                hist,
                self.dt,
                self.update,
            );
            if swap {
                *hist = hist.flipped();
            }
            if r.is_none() {
                *hist = History::default();
            }
            return r.map(|(f, d)| (if swap { f.swapped() } else { f }, d));
        }
        if p.rigid[i] {
            // both are mesh bodies
            if let Some((regions, cache)) =
                multi.filter(|_| nonconvex_of(self.shapes, p, i).is_some() || nonconvex_of(self.shapes, p, j).is_some())
            {
                return mesh_pair::regions_contact(
                    p,
                    self.shapes,
                    self.table,
                    &self.opt,
                    i,
                    (j, self.pos_j(i, j)),
                    (regions, cache),
                    clip,
                    self.dt,
                    self.update,
                );
            }
            let r = mesh_pair::contact(
                p,
                self.shapes,
                self.table,
                &self.opt,
                i,
                (j, self.pos_j(i, j)),
                hist,
                witness,
                clip,
                self.dt,
                self.update,
            );
            if r.is_none() {
                *hist = History::default();
            }
            return r;
        }
        let bi = sphere_sphere::SphereBody {
            r: p.radius[i],
            m: p.mass[i],
            v: p.vel[i],
            w: p.omega[i],
        };
        let bj = sphere_sphere::SphereBody {
            r: p.radius[j],
            m: p.mass[j],
            v: p.vel[j],
            w: p.omega[j],
        };
        let (reff, meff) = (
            sphere_sphere::effective_radius(bi.r, bj.r),
            sphere_sphere::effective_mass(bi.m, bj.m),
        );
        let kin = sphere_sphere::kinematics_with(dx, rsq, &bi, &bj, reff, meff);
        let par = self.table.get(p.material[i] as usize, p.material[j] as usize);
        let w_rel = p.omega[i] - p.omega[j];
        let f = hertz_mindlin::pair_force(par, &self.opt, &kin, w_rel, hist, self.dt, self.update);
        Some((f, kin.delta))
    }
}

/// A per-contact column split after `n` entries (an empty column, kept only with non-convex
/// bodies, splits into two empty halves).
fn split_column<T>(c: &mut [T], n: usize) -> (&mut [T], &mut [T]) {
    let n = if c.is_empty() { 0 } else { n };
    c.split_at_mut(n)
}

/// The convex body-frame polyhedron of particle `i`'s mesh shape.
#[inline]
fn convex_of<'a>(shapes: &'a [Shape], p: &Particles, i: usize) -> Option<&'a ConvexPolyhedron> {
    match shapes.get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) => m.convex.as_ref(),
        _ => None,
    }
}

/// Particle `i`'s mesh shape as convex parts (a convex shape is its one part).
#[inline]
fn parts_of<'a>(shapes: &'a [Shape], p: &Particles, i: usize) -> Option<crate::geometry::nonconvex::View<'a>> {
    match shapes.get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) => m.parts_view(),
        _ => None,
    }
}

/// Particle `i`'s non-convex shape data, if its shape is not convex.
#[inline]
fn nonconvex_of<'a>(shapes: &'a [Shape], p: &Particles, i: usize) -> Option<&'a crate::shape::NonConvex> {
    match shapes.get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) => m.nonconvex.as_deref(),
        _ => None,
    }
}

#[inline]
fn curvature_of(shapes: &[Shape], p: &Particles, i: usize) -> Real {
    match shapes.get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) => m.curvature_factor,
        _ => 0.55,
    }
}

fn body(p: &Particles, i: usize) -> BodyState {
    BodyState {
        x: p.pos[i],
        v: p.vel[i],
        w: p.omega[i],
        m: p.mass[i],
    }
}
