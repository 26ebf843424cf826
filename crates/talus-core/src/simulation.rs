//! The simulation state and the time step.
//!
//! [`Simulation::step`] is one fixed list of stages (sphere-physics.md §4.2):
//! 1. half kick and drift (integrated particles only);
//! 2. neighbour decision: if some particle moved more than skin/2, save the contact histories,
//!    remove particles that left the domain, sort particles by cell every `sort_every` steps,
//!    rebuild the cell grid, the pair list and the wall list, restore the histories;
//! 3. forces: every pair and wall contact into its own slot (in parallel, no shared writes),
//!    then one gather per particle in a fixed order, then gravity — so the result does not
//!    depend on the number of threads, bit for bit;
//! 4. second half kick.

use crate::contact::volumetric::{self, BodyState};
use crate::contact::{hertz_mindlin, ContactOptions, PairForce};
use crate::geometry::convex::ConvexPolyhedron;
use crate::geometry::{mesh_mesh, mesh_plane, sphere_plane, sphere_sphere};
use crate::integrate;
use crate::material::{Material, PairTable};
use crate::math::Aabb;
use crate::neighbor::verlet::{max_displacement_sq, SavedHistory, PAR_MIN};
use crate::neighbor::{CellGrid, PairList, WallList};
use crate::particles::Particles;
use crate::shape::Shape;
use crate::wall::Wall;
use crate::{Real, Vec3};
use rayon::prelude::*;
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
    /// Particle state.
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
    wall_buf: Vec<(Vec3, Vec3)>,
    last_sort: u64,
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
            timers: StageTimers::default(),
            instability: None,
            stats: StepStats::default(),
            pairs: PairList::default(),
            wall_list: WallList::default(),
            grid: CellGrid::default(),
            x_hold: Vec::new(),
            saved: SavedHistory::default(),
            pair_buf: Vec::new(),
            wall_buf: Vec::new(),
            last_sort: 0,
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
        self.rebuild(false);
        self.compute_forces(false);
    }

    /// One time step (§4.2).
    pub fn step(&mut self) {
        self.setup();
        let dt = self.config.dt;
        let t0 = Instant::now();
        integrate::half_kick_drift(&mut self.particles, dt);
        let t1 = Instant::now();
        let half = 0.5 * self.config.skin;
        if max_displacement_sq(&self.particles.pos, &self.x_hold) > half * half {
            self.rebuild(true);
        }
        let t2 = Instant::now();
        self.compute_forces(true);
        let t3 = Instant::now();
        let bad = integrate::half_kick(&mut self.particles, dt);
        self.step += 1;
        self.particle_steps += self.particles.len() as u64;
        let t4 = Instant::now();
        self.timers.integrate += (t1 - t0) + (t4 - t3);
        self.timers.neighbor += t2 - t1;
        self.timers.forces += t3 - t2;
        if let Some(i) = bad {
            self.flag(vec![self.particles.id[i]], "velocity or spin became non-finite".into());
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
        self.grid.build(&self.particles.pos, cell);
        self.pairs
            .build(&self.particles, &self.grid, self.config.skin, &self.saved);
        self.wall_list
            .build(&self.particles, &self.walls, self.config.skin, &self.saved);
        self.x_hold.clone_from(&self.particles.pos);
        self.rebuilds += 1;
    }

    /// Step 3 of §4.2: contact forces into per-contact slots, gather, gravity.
    fn compute_forces(&mut self, update: bool) {
        let dt = self.config.dt;
        let opt = self.config.contact;
        let p = &self.particles;
        let table = &self.pair_params;
        let shapes = &self.shapes;
        let pl = &mut self.pairs;
        self.pair_buf.resize(pl.pairs.len(), PairForce::default());
        // pairs: (contacts, max overlap, worst overlap ratio, its pair index)
        let (np, maxd, worst, worst_k) = pl
            .pairs
            .par_iter()
            .with_min_len(PAR_MIN)
            .zip(pl.hist.par_iter_mut())
            .zip(pl.touched.par_iter_mut())
            .zip(self.pair_buf.par_iter_mut())
            .enumerate()
            .map(|(k, (((&[i, j], hist), touched), out))| {
                let (i, j) = (i as usize, j as usize);
                let dx = p.pos[i] - p.pos[j];
                let rsq = dx.length_squared();
                let rsum = p.radius[i] + p.radius[j];
                if rsq >= rsum * rsum {
                    *out = PairForce::default();
                    return (0usize, 0.0, 0.0, k);
                }
                if p.rigid[i] {
                    // both are mesh bodies (the lists hold no mixed pairs)
                    return match mesh_pair(p, shapes, table, &opt, i, j, hist, dt, update) {
                        Some((f, delta)) => {
                            *touched = true;
                            *out = f;
                            (1, delta, delta / p.radius[i].min(p.radius[j]), k)
                        }
                        None => {
                            *hist = Default::default(); // mesh contact history ends with the contact
                            *out = PairForce::default();
                            (0, 0.0, 0.0, k)
                        }
                    };
                }
                *touched = true;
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
                let kin = sphere_sphere::kinematics(dx, rsq, &bi, &bj);
                let par = table.get(p.material[i] as usize, p.material[j] as usize);
                *out = hertz_mindlin::pair_force(par, &opt, &kin, p.omega[i] - p.omega[j], hist, dt, update);
                let ratio = kin.delta / bi.r.min(bj.r);
                (1, kin.delta, ratio, k)
            })
            .reduce(
                || (0, 0.0, 0.0, usize::MAX),
                |a, b| {
                    let (w, wk) = if b.2 > a.2 || (b.2 == a.2 && b.3 < a.3) {
                        (b.2, b.3)
                    } else {
                        (a.2, a.3)
                    };
                    (a.0 + b.0, a.1.max(b.1), w, wk)
                },
            );
        // walls
        let walls = &self.walls;
        let shapes = &self.shapes;
        let wl = &mut self.wall_list;
        self.wall_buf.resize(wl.entries.len(), (Vec3::ZERO, Vec3::ZERO));
        let (nw, maxdw) = wl
            .entries
            .par_iter()
            .with_min_len(PAR_MIN)
            .zip(wl.hist.par_iter_mut())
            .zip(wl.active.par_iter_mut())
            .zip(self.wall_buf.par_iter_mut())
            .map(|(((&[i, w], hist), active), out)| {
                let i = i as usize;
                let wall = &walls[w as usize];
                let Wall::Plane {
                    point,
                    normal,
                    material,
                } = wall;
                if p.rigid[i] {
                    return match mesh_wall(p, shapes, table, &opt, i, *point, *normal, *material, hist, dt, update) {
                        Some((f, t, delta)) => {
                            *active = true;
                            *out = (f, t);
                            (1usize, delta)
                        }
                        None => {
                            *active = false;
                            *hist = Default::default();
                            *out = (Vec3::ZERO, Vec3::ZERO);
                            (0, 0.0)
                        }
                    };
                }
                match sphere_plane::kinematics(
                    p.pos[i],
                    p.radius[i],
                    p.mass[i],
                    p.vel[i],
                    p.omega[i],
                    *point,
                    *normal,
                    Vec3::ZERO,
                ) {
                    Some((kin, roll)) => {
                        *active = true;
                        let par = table.get(p.material[i] as usize, *material as usize);
                        *out = hertz_mindlin::wall_force(par, &opt, &kin, roll, hist, dt, update);
                        (1usize, kin.delta)
                    }
                    None => {
                        // wall history ends with the contact (§7.2)
                        *active = false;
                        *hist = Default::default();
                        *out = (Vec3::ZERO, Vec3::ZERO);
                        (0, 0.0)
                    }
                }
            })
            .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
        self.stats = StepStats {
            contacts: np + nw,
            max_overlap: maxd.max(maxdw),
        };
        // gather in a fixed order, then gravity (post_force order of the reference decks)
        let g = self.gravity_acc;
        let pb = &self.pair_buf;
        let wb = &self.wall_buf;
        let pl = &self.pairs;
        let wl = &self.wall_list;
        let Particles {
            force, torque, mass, ..
        } = &mut self.particles;
        force
            .par_iter_mut()
            .with_min_len(PAR_MIN)
            .zip(torque.par_iter_mut())
            .enumerate()
            .for_each(|(q, (f, t))| {
                let mut fs = Vec3::ZERO;
                let mut ts = Vec3::ZERO;
                for &e in &pl.incid[pl.incid_start[q] as usize..pl.incid_start[q + 1] as usize] {
                    let c = &pb[(e >> 1) as usize];
                    if e & 1 == 0 {
                        fs += c.force;
                        ts += c.torque_i;
                    } else {
                        fs -= c.force;
                        ts += c.torque_j;
                    }
                }
                for c in &wb[wl.start[q] as usize..wl.start[q + 1] as usize] {
                    fs += c.0;
                    ts += c.1;
                }
                *f = fs + mass[q] * g;
                *t = ts;
            });
        if worst > RUNAWAY_OVERLAP {
            let [i, j] = self.pairs.pairs[worst_k];
            let ids = vec![self.particles.id[i as usize], self.particles.id[j as usize]];
            self.flag(
                ids,
                format!(
                    "runaway overlap: {:.3} of the smaller radius (the time step is too large or the \
                     particles were placed inside each other)",
                    worst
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
    dt: Real,
    update: bool,
) -> Option<(PairForce, Real)> {
    let (a, b) = (convex_of(shapes, p, i)?, convex_of(shapes, p, j)?);
    let g = mesh_mesh::contact(a, p.pos[i], p.orient[i], b, p.pos[j], p.orient[j])?;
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
    dt: Real,
    update: bool,
) -> Option<(Vec3, Vec3, Real)> {
    let a = convex_of(shapes, p, i)?;
    let g = mesh_plane::contact(a, p.pos[i], p.orient[i], point, normal)?;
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
