//! The simulation state and the time step.
//!
//! [`Simulation::step`] is one fixed list of stages (sphere-physics.md §4.2):
//! 1. half kick and drift (integrated particles only), noting whether some particle is now
//!    more than skin/2 from where it was at the last rebuild;
//! 2. neighbour decision: if one is, save the contact histories,
//!    remove particles that left the domain, sort particles by cell every `sort_every` steps,
//!    rebuild the cell grid, the pair list and the wall list, restore the histories;
//! 3. forces: every pair and wall contact into its own slot (in parallel, no shared writes),
//!    then one gather per particle in a fixed order, then gravity — so the result does not
//!    depend on the number of threads, bit for bit;
//! 4. second half kick.

use crate::contact::volumetric::{self, BodyState};
use crate::contact::{hertz_mindlin, ContactOptions, History, PairForce};
use crate::geometry::convex::{ClipScratch, ConvexPolyhedron};
use crate::geometry::{mesh_mesh, mesh_plane, sphere_plane, sphere_sphere};
use crate::integrate;
use crate::material::{Material, PairTable};
use crate::math::Aabb;
use crate::neighbor::verlet::SavedHistory;
use crate::neighbor::{CellGrid, PairList, WallList};
use crate::par;
use crate::particles::Particles;
use crate::shape::Shape;
use crate::wall::Wall;
use crate::{Real, Vec3};
use std::time::{Duration, Instant};

/// Run-wide settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Time step [s].
    pub dt: Real,
    /// Gravitational acceleration [m/s2].
    pub gravity: Vec3,
    /// Neighbour-list skin [m] (LIGGGHTS `neighbor SKIN bin`).
    pub skin: Real,
    /// Particles whose centre leaves this box are removed at the next rebuild.
    pub domain: Option<Aabb>,
    /// Contact-law options.
    pub contact: ContactOptions,
    /// Re-sort particles by cell at the first rebuild after every this many steps (0: never).
    /// Sorting changes only the order of floating-point sums.
    pub sort_every: u64,
}

/// Counts from the latest force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Pair and wall contacts in touch.
    pub contacts: usize,
    /// Largest overlap δ [m].
    pub max_overlap: Real,
}

/// Why a run was stopped as unstable.
#[derive(Clone, Debug, PartialEq)]
pub struct Instability {
    /// Step at which it was detected.
    pub step: u64,
    /// Particle id(s) involved.
    pub ids: Vec<u64>,
    /// What happened.
    pub reason: String,
}

/// Wall-clock time per stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimers {
    /// Integration (both half steps).
    pub integrate: Duration,
    /// Neighbour decision and rebuilds.
    pub neighbor: Duration,
    /// Contact forces, gather, gravity.
    pub forces: Duration,
}

/// Overlap beyond this fraction of the smaller radius means the run has blown up.
pub const RUNAWAY_OVERLAP: Real = 0.5;

/// All state of a run.
#[derive(Debug)]
pub struct Simulation {
    /// Settings.
    pub config: SimConfig,
    /// Materials (particles and walls refer to them by index).
    pub materials: Vec<Material>,
    /// Contact parameters per material pair.
    pub pair_params: PairTable,
    /// Particle state. Masses, radii and `fixed` flags are read into per-particle factors at
    /// every neighbour rebuild; change them only before the first step.
    pub particles: Particles,
    /// Walls.
    pub walls: Vec<Wall>,
    /// Shapes, indexed by `Particles::shape` (may be empty when every particle is a sphere).
    pub shapes: Vec<Shape>,
    /// Steps taken.
    pub step: u64,
    /// Particles removed for leaving the domain.
    pub removed: u64,
    /// Neighbour-list builds (including the first).
    pub rebuilds: u64,
    /// Sum over the steps taken of the particles present in each (for throughput figures).
    pub particle_steps: u64,
    /// Sum over the force evaluations of the candidate pairs and wall entries tested.
    pub candidate_checks: u64,
    /// Sum over the force evaluations of the contacts in touch (each evaluated by a contact law).
    pub contact_evals: u64,
    /// Time per stage.
    pub timers: StageTimers,
    /// Set when the run became unstable; the caller stops.
    pub instability: Option<Instability>,
    stats: StepStats,
    pairs: PairList,
    wall_list: WallList,
    grid: CellGrid,
    x_hold: Vec<Vec3>,
    saved: SavedHistory,
    pair_buf: Vec<PairForce>,
    /// Clipping scratch space, one per force block (mesh contacts).
    clip: Vec<ClipScratch>,
    lanes: bool,
    last_sort: u64,
    kick: integrate::Kick,
    initialized: bool,
    gravity_acc: Vec3,
}

impl Simulation {
    /// A simulation at step 0. Inputs are assumed validated (see `talus-io`).
    pub fn new(
        config: SimConfig,
        materials: Vec<Material>,
        pair_params: PairTable,
        particles: Particles,
        walls: Vec<Wall>,
    ) -> Self {
        // LIGGGHTS `fix gravity`: magnitude times the unit direction.
        let gmag = config.gravity.length();
        let gravity_acc = if gmag > 0.0 {
            gmag * (config.gravity / gmag)
        } else {
            Vec3::ZERO
        };
        Simulation {
            config,
            materials,
            pair_params,
            particles,
            walls,
            shapes: Vec::new(),
            step: 0,
            removed: 0,
            rebuilds: 0,
            particle_steps: 0,
            candidate_checks: 0,
            contact_evals: 0,
            timers: StageTimers::default(),
            instability: None,
            stats: StepStats::default(),
            pairs: PairList::default(),
            wall_list: WallList::default(),
            grid: CellGrid::default(),
            x_hold: Vec::new(),
            saved: SavedHistory::default(),
            pair_buf: Vec::new(),
            clip: Vec::new(),
            lanes: false,
            last_sort: 0,
            kick: integrate::Kick::default(),
            initialized: false,
            gravity_acc,
        }
    }

    /// Simulated time [s].
    pub fn time(&self) -> Real {
        self.step as Real * self.config.dt
    }

    /// Counts from the latest force evaluation.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Setup (§4.1): build the lists and compute the forces once without advancing histories.
    /// Called by the first [`step`](Self::step) if not called before.
    pub fn setup(&mut self) {
        if self.initialized {
            return;
        }
        self.initialized = true;
        // the batched sphere kernel covers Hertz–Mindlin, rolling resistance included
        self.lanes = !self.particles.rigid.iter().any(|&r| r);
        self.rebuild(false);
        self.compute_forces(false);
    }

    /// One time step (§4.2): half kick and drift, neighbour decision, forces, half kick.
    pub fn step(&mut self) {
        self.advance(1);
    }

    /// `n` time steps: the same states as `n` calls of [`step`](Self::step), bit for bit, faster:
    /// each step's second half kick runs in one pass over the particles with the next step's
    /// first half kick and drift ([`integrate::kick_drift`]). Use it between outputs. Stops after
    /// the step in which the run became unstable (if a velocity became non-finite, the particles
    /// that stayed finite have then drifted half a step further than [`step`](Self::step)
    /// leaves them).
    pub fn advance(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        self.setup();
        let dt = self.config.dt;
        let limit_sq = (0.5 * self.config.skin) * (0.5 * self.config.skin);
        let t0 = Instant::now();
        let mut moved = integrate::half_kick_drift(&mut self.particles, &self.kick, dt, &self.x_hold, limit_sq);
        self.timers.integrate += t0.elapsed();
        for s in 0..n {
            let t1 = Instant::now();
            if moved {
                self.rebuild(true);
            }
            let t2 = Instant::now();
            self.compute_forces(true);
            let t3 = Instant::now();
            self.step += 1;
            self.particle_steps += self.particles.len() as u64;
            let last = s + 1 == n || self.instability.is_some();
            let bad = if last {
                integrate::half_kick(&mut self.particles, &self.kick, dt)
            } else {
                let (bad, mv) = integrate::kick_drift(&mut self.particles, &self.kick, dt, &self.x_hold, limit_sq);
                moved = mv;
                bad
            };
            self.timers.neighbor += t2 - t1;
            self.timers.forces += t3 - t2;
            self.timers.integrate += t3.elapsed();
            if let Some(i) = bad {
                self.flag(vec![self.particles.id[i]], "velocity or spin became non-finite".into());
            }
            if last || self.instability.is_some() {
                break;
            }
        }
    }

    fn flag(&mut self, ids: Vec<u64>, reason: String) {
        if self.instability.is_none() {
            self.instability = Some(Instability {
                step: self.step,
                ids,
                reason,
            });
        }
    }

    /// Saves histories, removes escaped particles, sorts if due, and rebuilds all lists.
    fn rebuild(&mut self, count: bool) {
        self.pairs.save(&self.particles, &mut self.saved);
        self.wall_list.save(&self.particles, &mut self.saved);
        let n = self.particles.len();
        let mut order: Vec<usize> = match &self.config.domain {
            Some(d) => (0..n).filter(|&i| d.contains(self.particles.pos[i])).collect(),
            None => (0..n).collect(),
        };
        self.removed += (n - order.len()) as u64;
        let rmax = self.particles.radius.iter().copied().fold(0.0, Real::max);
        let cell = 2.0 * rmax + self.config.skin;
        if self.config.sort_every > 0 && (self.step >= self.last_sort + self.config.sort_every || !count) {
            self.last_sort = self.step;
            self.grid.build(&self.particles.pos, cell);
            let key = &self.grid.cell_of;
            order.sort_by_key(|&i| (key[i], i));
        }
        if order.len() != n || order.iter().enumerate().any(|(k, &i)| k != i) {
            self.particles.permute(&order);
        }
        self.kick.compute(&self.particles, self.config.dt);
        self.grid.build(&self.particles.pos, cell);
        self.pairs
            .build(&self.particles, &self.grid, self.config.skin, &self.saved);
        self.wall_list
            .build(&self.particles, &self.walls, self.config.skin, &self.saved);
        self.x_hold.clone_from(&self.particles.pos);
        self.rebuilds += 1;
    }

    /// Step 3 of §4.2: contact forces summed per particle, then gravity.
    ///
    /// Particles are taken in blocks (`PairList::block`: equal blocks of at most 8192
    /// particles, an even number of them; 64 when there are mesh bodies; storage order, i.e.
    /// cell order), one task per block: the block's pairs (those whose i is in the block) in
    /// list order, adding each contact's force to its particles in the block and leaving it in
    /// the pair's slot when j lies in a later block; then the block's wall contacts, then
    /// gravity. Then, as soon as every block reaching into it is done (in the task that joins
    /// them), each particle of the block adds the slots of its cross-block pairs in list order.
    /// Every particle's sum is thus taken in one fixed order whatever the number of threads —
    /// the same bits on 1 and N threads — and within a block it is the order of the pair list,
    /// as LIGGGHTS adds a half list.
    fn compute_forces(&mut self, update: bool) {
        let mut force = std::mem::take(&mut self.particles.force);
        let mut torque = std::mem::take(&mut self.particles.torque);
        // the accumulators start at zero: cleared by the drift that used them (or never
        // written before the first evaluation)
        debug_assert!(force.iter().chain(&torque).all(|f| *f == Vec3::ZERO));
        let ctx = ForceCtx {
            p: &self.particles,
            shapes: &self.shapes,
            table: &self.pair_params,
            opt: self.config.contact,
            walls: &self.walls,
            dt: self.config.dt,
            update,
            lanes: self.lanes,
            gravity: self.gravity_acc,
        };
        let pl = &mut self.pairs;
        let wl = &mut self.wall_list;
        let n = force.len();
        self.pair_buf.resize(pl.pairs.len(), PairForce::default());
        self.clip.resize_with(n.div_ceil(pl.block()), ClipScratch::default);
        let lists = Lists {
            pairs: &pl.pairs,
            cut_sq: &pl.cut_sq,
            block_start: &pl.block_start,
            block: pl.block(),
            walls: &wl.entries,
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
            touched: &mut pl.touched,
            active: &mut pl.active,
            slot: &mut self.pair_buf,
            wall_hist: &mut wl.hist,
            wall_active: &mut wl.active,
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
        self.candidate_checks += (self.pairs.pairs.len() + self.wall_list.entries.len()) as u64;
        self.contact_evals += (pacc.n + wacc.n) as u64;
        if pacc.worst > RUNAWAY_OVERLAP {
            let [i, j] = self.pairs.pairs[pacc.worst_k];
            let ids = vec![self.particles.id[i as usize], self.particles.id[j as usize]];
            self.flag(
                ids,
                format!(
                    "runaway overlap: {:.3} of the smaller radius (the time step is too large or the \
                     particles were placed inside each other)",
                    pacc.worst
                ),
            );
        }
    }

    /// Pairs of particles that overlap by more than `tolerance` times the smaller radius,
    /// as (id, id, overlap [m]); pairs of two fixed particles are ignored. For input checks.
    pub fn initial_overlaps(&self, tolerance: Real) -> Vec<(u64, u64, Real)> {
        let p = &self.particles;
        let rmax = p.radius.iter().copied().fold(0.0, Real::max);
        let mut grid = CellGrid::default();
        grid.build(&p.pos, 2.0 * rmax);
        let mut out = Vec::new();
        for i in 0..p.len() {
            grid.for_each_near(grid.cell_of[i], |j| {
                let j = j as usize;
                if j <= i || (p.fixed[i] && p.fixed[j]) || p.rigid[i] || p.rigid[j] {
                    return;
                }
                let d = p.radius[i] + p.radius[j] - p.pos[i].distance(p.pos[j]);
                if d > tolerance * p.radius[i].min(p.radius[j]) {
                    out.push((p.id[i].min(p.id[j]), p.id[i].max(p.id[j]), d));
                }
            });
        }
        out.sort_by_key(|a| (a.0, a.1));
        out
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
    touched: &'a mut [bool],
    active: &'a mut [bool],
    slot: &'a mut [PairForce],
    wall_hist: &'a mut [History],
    wall_active: &'a mut [bool],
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
            touched: self.touched,
            active: self.active,
            slot: self.slot,
            wall_hist: self.wall_hist,
            wall_active: self.wall_active,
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
        let (u0, u1) = self.touched.split_at_mut(nk);
        let (a0, a1) = self.active.split_at_mut(nk);
        let (s0, s1) = self.slot.split_at_mut(nk);
        let (wh0, wh1) = self.wall_hist.split_at_mut(nw);
        let (wa0, wa1) = self.wall_active.split_at_mut(nw);
        let (c0, c1) = self.clip.split_at_mut(nb);
        (
            BlockData {
                force: f0,
                torque: t0,
                shear: h0,
                roll: r0,
                witness: x0,
                touched: u0,
                active: a0,
                slot: s0,
                wall_hist: wh0,
                wall_active: wa0,
                clip: c0,
            },
            BlockData {
                force: f1,
                torque: t1,
                shear: h1,
                roll: r1,
                witness: x1,
                touched: u1,
                active: a1,
                slot: s1,
                wall_hist: wh1,
                wall_active: wa1,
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
    dt: Real,
    update: bool,
    /// Sphere pairs go through the batched kernel (no mesh bodies in the run).
    lanes: bool,
    gravity: Vec3,
}

/// A run of the pair list (`base` is the index of its first pair) with its scratch space.
struct PairChunk<'a> {
    base: usize,
    pairs: &'a [[u32; 2]],
    cut_sq: &'a [Real],
    shear: &'a mut [Vec3],
    roll: &'a mut [Vec3],
    witness: &'a mut [u32],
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
            touched,
            active,
            slot,
            wall_hist,
            wall_active,
            clip,
        } = d;
        let chunk = PairChunk {
            base: k0,
            pairs: &l.pairs[k0..k1],
            cut_sq: &l.cut_sq[k0..k1],
            shear: &mut shear[..k1 - k0],
            roll: &mut roll[..k1 - k0],
            witness: &mut witness[..k1 - k0],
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
        for (a, &[i, w]) in l.walls[w0..w1].iter().enumerate() {
            let i = i as usize;
            match self.wall(i, w as usize, &mut wall_hist[a], &mut clip[0]) {
                Some((f, t, delta)) => {
                    wall_active[a] = true;
                    force[i - base] += f;
                    torque[i - base] += t;
                    wacc.add(delta, 0.0, w0 + a);
                }
                None => wall_active[a] = false,
            }
        }
        for (f, &m) in force[..end - base].iter_mut().zip(&self.p.mass[base..end]) {
            *f += m * self.gravity;
        }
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
        const RUN: usize = 1024;
        let mut cand = [0u32; RUN + LANES];
        let mut m = 0;
        let npairs = ch.pairs.len();
        for k0 in (0..npairs).step_by(RUN) {
            let k1 = (k0 + RUN).min(npairs);
            if self.lanes {
                // spheres: (r_i + r_j)² from the radii, as the list build computes its
                // cut-off column (the same bits), which is then not streamed
                for (k, &[i, j]) in ch.pairs[k0..k1].iter().enumerate() {
                    let (i, j) = (i as usize, j as usize);
                    let rsq = (p.pos[i] - p.pos[j]).length_squared();
                    let rsum = p.radius[i] + p.radius[j];
                    cand[m] = (k0 + k) as u32;
                    m += (rsq < rsum * rsum) as usize;
                }
            } else {
                for (k, (&[i, j], &cut_sq)) in ch.pairs[k0..k1].iter().zip(&ch.cut_sq[k0..k1]).enumerate() {
                    let rsq = (p.pos[i as usize] - p.pos[j as usize]).length_squared();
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
                    let dx = p.pos[i] - p.pos[j];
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
            let hit = self.pair(i, j, ch.cut_sq[k], &mut h, &mut ch.witness[k], ch.clip);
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
    #[inline(always)]
    fn pair(
        &self,
        i: usize,
        j: usize,
        cut_sq: Real,
        hist: &mut History,
        witness: &mut u32,
        clip: &mut ClipScratch,
    ) -> Option<(PairForce, Real)> {
        let p = self.p;
        let dx = p.pos[i] - p.pos[j];
        let rsq = dx.length_squared();
        if rsq >= cut_sq {
            return None;
        }
        if p.rigid[i] {
            // both are mesh bodies (the lists hold no mixed pairs)
            let r = mesh_pair(
                p,
                self.shapes,
                self.table,
                &self.opt,
                i,
                j,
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

    /// One wall entry: `Some((force, torque, δ))` in contact; `None` ends its history (§7.2).
    #[inline(always)]
    fn wall(&self, i: usize, w: usize, hist: &mut History, clip: &mut ClipScratch) -> Option<(Vec3, Vec3, Real)> {
        let p = self.p;
        let Wall::Plane {
            point,
            normal,
            material,
        } = &self.walls[w];
        let r = if p.rigid[i] {
            mesh_wall(
                p,
                self.shapes,
                self.table,
                &self.opt,
                i,
                *point,
                *normal,
                *material,
                hist,
                clip,
                self.dt,
                self.update,
            )
        } else {
            sphere_plane::kinematics(
                p.pos[i],
                p.radius[i],
                p.mass[i],
                p.vel[i],
                p.omega[i],
                *point,
                *normal,
                Vec3::ZERO,
            )
            .map(|(kin, roll)| {
                let par = self.table.get(p.material[i] as usize, *material as usize);
                let (f, t) = hertz_mindlin::wall_force(par, &self.opt, &kin, roll, hist, self.dt, self.update);
                (f, t, kin.delta)
            })
        };
        if r.is_none() {
            *hist = History::default();
        }
        r
    }
}

/// The convex body-frame polyhedron of particle `i`'s mesh shape.
#[inline]
fn convex_of<'a>(shapes: &'a [Shape], p: &Particles, i: usize) -> Option<&'a ConvexPolyhedron> {
    match shapes.get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) => m.convex.as_ref(),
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

/// Volumetric contact of two mesh bodies; `None` when they do not overlap.
#[allow(clippy::too_many_arguments)]
#[inline]
fn mesh_pair(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    i: usize,
    j: usize,
    hist: &mut crate::contact::History,
    witness: &mut u32,
    clip: &mut ClipScratch,
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let (a, b) = (convex_of(shapes, p, i)?, convex_of(shapes, p, j)?);
    let g = mesh_mesh::contact(a, p.pos[i], p.orient[i], b, p.pos[j], p.orient[j], witness, clip)?;
    let par = table.get(p.material[i] as usize, p.material[j] as usize);
    let c_l = 0.5 * (curvature_of(shapes, p, i) + curvature_of(shapes, p, j));
    Some(volumetric::force(
        par,
        opt,
        &g,
        &body(p, i),
        &body(p, j),
        c_l,
        false,
        hist,
        dt,
        update,
    ))
}

/// Volumetric contact of a mesh body with a plane wall: (force, torque, δ°).
#[allow(clippy::too_many_arguments)]
#[inline]
fn mesh_wall(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    i: usize,
    point: Vec3,
    normal: Vec3,
    material: u32,
    hist: &mut crate::contact::History,
    clip: &mut ClipScratch,
    dt: Real,
    update: bool,
) -> Option<(Vec3, Vec3, Real)> {
    let a = convex_of(shapes, p, i)?;
    // Most listed bodies are clear of the wall: a sphere about the centre of mass holding every
    // vertex says so without rotating anything (a margin above round-off, so the exact test
    // could only agree).
    if normal.dot(p.pos[i] - point) > a.origin_radius * (1.0 + 1e-9) {
        return None;
    }
    let g = mesh_plane::contact(a, p.pos[i], p.orient[i], point, normal, clip)?;
    let par = table.get(p.material[i] as usize, material as usize);
    let wall = BodyState {
        x: g.centre,
        v: Vec3::ZERO,
        w: Vec3::ZERO,
        m: Real::INFINITY,
    };
    let (f, delta) = volumetric::force(
        par,
        opt,
        &g,
        &body(p, i),
        &wall,
        curvature_of(shapes, p, i),
        true,
        hist,
        dt,
        update,
    );
    Some((f.force, f.torque_i, delta))
}
