//! The simulation and its time step.
//!
//! [`Simulation::advance`] runs one fixed list of stages per step (docs/sphere-physics.md §4.2):
//! 1. **integrate, first half**: half kick and drift of the integrated particles
//!    ([`integrate`]); the same pass notes whether a particle is now more than skin/2 from where
//!    it was at the last rebuild (the neighbour decision of §5.1 needs the new positions, and
//!    reading them again would cost a pass);
//! 2. **neighbours**: if one is, rebuild ([`neighbors`]): save contact states by identity,
//!    drop particles that left the domain, sort by cell when due, rebuild grid, pair list and
//!    wall list, restore the contact states;
//! 3. **forces** ([`forces`]): every contact by blocks of particles (contact laws on the
//!    geometry of each shape pair), then the body forces of each block (gravity, then the
//!    external loads a coupled solver sets) — summed in an order that does not depend on the
//!    number of threads;
//! 4. **integrate, second half**: the second half kick (fused with the next step's stage 1
//!    when several steps run in one call: one pass over the particles, the same bits).
//!
//! Between steps the scene may change through the API ([`runtime`]: particles added or
//! removed, external loads set) and the whole state can be read and written back
//! ([`state`]: `state()` / `restore()`).

mod forces;
pub mod insertion;
pub mod monitor;
mod neighbors;
pub mod runtime;
pub mod state;
mod stats;

pub use insertion::{InsertionState, StreamReport};
pub use runtime::{ParticleSpec, RuntimeError};
pub use state::{RestoreError, SimState};
pub use stats::{Instability, RunCounters, StageTimers, StepStats, WallLoad, RUNAWAY_OVERLAP};

use crate::contact::{ContactOptions, PairForce};
use crate::geometry::convex::ClipScratch;
use crate::integrate;
use crate::material::{Material, PairTable};
use crate::math::Aabb;
use crate::neighbor::verlet::SavedHistory;
use crate::neighbor::{CellGrid, IntMap, PairList, WallList};
use crate::particles::Particles;
use crate::shape::Shape;
use crate::wall::{motion, Pose, Wall, WallMotion};
use crate::{Real, Vec3};
use std::time::Instant;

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

/// The neighbour stage's data: grid, lists (which own the live contact states) and what the
/// rebuild decision compares with.
#[derive(Debug, Default)]
struct Neighbors {
    grid: CellGrid,
    pairs: PairList,
    walls: WallList,
    /// Positions at the last rebuild.
    x_hold: Vec<Vec3>,
    /// Contact states between the save and the restore of a rebuild (scratch).
    saved: SavedHistory,
    /// Step of the last sort by cell.
    last_sort: u64,
    /// The step whose positions the lists were built on (moving walls: the poses then).
    last_build: u64,
    /// Per wall in rotation: how far from its axis a point that matters lies (particles and
    /// the wall's corners), at the last rebuild; 0 otherwise.
    reach: Vec<Real>,
}

/// A discrete element simulation: the scene (materials, shapes, walls, particles), its
/// settings, the state of every contact and the counters of the run.
///
/// Build one with [`crate::builder::SceneBuilder`] (checked) or [`Simulation::new`] (inputs
/// assumed valid), then [`advance`](Self::advance). Between calls the scene may change
/// through [`add_particles`](Self::add_particles), [`remove_particles`](Self::remove_particles)
/// and [`set_external_load`](Self::set_external_load); [`state`](Self::state) and
/// [`restore`](Self::restore) read and write the whole dynamic state.
///
/// A box of 100 spheres, changed between steps and resumed from its state:
///
/// ```
/// use talus_core::builder::{PackSpec, SceneBuilder, Settings};
/// use talus_core::material::Interaction;
/// use talus_core::pack::Region;
/// use talus_core::simulation::ParticleSpec;
/// use talus_core::{Simulation, Vec3};
///
/// fn scene() -> Simulation {
///     let g = Vec3::new(0.0, -9.81, 0.0);
///     let mut b = SceneBuilder::new(Settings::new(1e-5).with_gravity(g));
///     let glass = b.material("glass", 2500.0, 1e7, 0.3);
///     b.default_interaction(Interaction { restitution: 0.5, friction: 0.4, rolling_friction: 0.0 });
///     let ball = b.sphere_shape("ball", 0.01);
///     let l = 0.1;
///     b.plane_wall("floor", Vec3::ZERO, Vec3::Y, glass);
///     b.plane_wall("left", Vec3::ZERO, Vec3::X, glass);
///     b.plane_wall("right", Vec3::new(l, 0.0, 0.0), -Vec3::X, glass);
///     b.plane_wall("back", Vec3::ZERO, Vec3::Z, glass);
///     b.plane_wall("front", Vec3::new(0.0, 0.0, l), -Vec3::Z, glass);
///     let region = Region::Box { min: Vec3::ZERO, max: Vec3::splat(l) };
///     b.pack("bed", PackSpec {
///         region, count: 100, shape: ball, material: glass, seed: 7,
///         velocity: Vec3::ZERO, random_orientation: false,
///     });
///     b.build().expect("a valid scene").sim
/// }
///
/// let mut a = scene();
/// a.advance(2000);
/// // between steps: two more spheres above the bed, an upward pull on sphere 1
/// let (ball, glass) = (0, 0);
/// a.add_particles(&[
///     ParticleSpec::new(101, ball, glass, Vec3::new(0.03, 0.13, 0.05)),
///     ParticleSpec::new(102, ball, glass, Vec3::new(0.07, 0.13, 0.05)),
/// ]).unwrap();
/// a.set_external_load(1, Vec3::new(0.0, 2e-3, 0.0), Vec3::ZERO).unwrap();
/// a.advance(1000);
/// let saved = a.state();
/// a.advance(1000);
///
/// // a new simulation of the same scene, resumed from the saved state
/// let mut b = scene();
/// b.restore(&saved).unwrap();
/// b.advance(1000);
/// assert_eq!(b.particles().len(), 102);
/// let bits = |s: &Simulation| -> Vec<u64> {
///     let p = s.particles();
///     p.pos.iter().chain(&p.vel).chain(&p.omega).flat_map(|v| v.to_array()).map(f64::to_bits).collect()
/// };
/// assert_eq!(bits(&a), bits(&b));
/// assert_eq!(a.state(), b.state());
/// ```
#[derive(Debug)]
pub struct Simulation {
    config: SimConfig,
    materials: Vec<Material>,
    pair_params: PairTable,
    particles: Particles,
    walls: Vec<Wall>,
    shapes: Vec<Shape>,
    /// Steps taken.
    pub step: u64,
    counters: RunCounters,
    timers: StageTimers,
    instability: Option<Instability>,
    stats: StepStats,
    nb: Neighbors,
    kick: integrate::Kick,
    /// Force stage scratch: the forces of pairs that reach into a later block.
    pair_buf: Vec<PairForce>,
    /// Force stage scratch: clipping space for mesh contacts, one per force block.
    clip: Vec<ClipScratch>,
    /// Sphere pairs go through the batched kernel (set at setup).
    lanes: bool,
    initialized: bool,
    /// The lists no longer match the particles (added or removed through the API): the next
    /// step first rebuilds them and re-evaluates the forces.
    stale: bool,
    /// Ids to remove at the next refresh.
    to_remove: Vec<u64>,
    /// Some particle carries an external load.
    external: bool,
    /// Storage index by id, built on demand after each reordering.
    index: Option<IntMap<u64, u32>>,
    /// What the run-time checks compare with.
    monitor: monitor::Monitor,
    gravity_acc: Vec3,
    /// Prescribed motion of each wall (`None`: fixed).
    motions: Vec<Option<WallMotion>>,
    /// Each wall's pose at the positions' time (`pos_step`).
    poses: Vec<Pose>,
    /// The step the positions belong to: `step`, or `step + 1` between the drift and the end
    /// of a step.
    pos_step: u64,
    /// Continuous insertion: the streams and their state.
    streams: Vec<crate::insert::Stream>,
    insertion: InsertionState,
    /// Periodic axes of the domain (`None`: none).
    periodic: Option<crate::math::Periodic>,
}

impl Simulation {
    /// A simulation at step 0. Inputs are assumed valid ([`crate::builder::SceneBuilder`]
    /// checks them).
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
        let walls_len = walls.len();
        let external = particles
            .ext_force
            .iter()
            .chain(&particles.ext_torque)
            .any(|f| *f != Vec3::ZERO);
        Simulation {
            config,
            materials,
            pair_params,
            particles,
            walls,
            shapes: Vec::new(),
            step: 0,
            counters: RunCounters::default(),
            timers: StageTimers::default(),
            instability: None,
            stats: StepStats::default(),
            nb: Neighbors::default(),
            kick: integrate::Kick::default(),
            pair_buf: Vec::new(),
            clip: Vec::new(),
            lanes: false,
            initialized: false,
            stale: false,
            to_remove: Vec::new(),
            external,
            index: None,
            monitor: monitor::Monitor::default(),
            gravity_acc,
            motions: vec![None; walls_len],
            poses: vec![Pose::FIXED; walls_len],
            pos_step: 0,
            streams: Vec::new(),
            insertion: InsertionState::default(),
            periodic: None,
        }
    }

    /// The same simulation with these shapes (indexed by `Particles::shape`).
    pub fn with_shapes(mut self, shapes: Vec<Shape>) -> Self {
        // contacts with several regions need their own columns
        let multi = shapes
            .iter()
            .any(|s| matches!(s, Shape::Mesh(m) if m.nonconvex.is_some()));
        self.nb.pairs.multi = multi;
        self.nb.walls.multi = multi;
        self.shapes = shapes;
        self
    }

    /// Settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }
    /// Materials (particles and walls refer to them by index).
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }
    /// Contact parameters per material pair.
    pub fn pair_params(&self) -> &PairTable {
        &self.pair_params
    }
    /// The particles, in storage order (which changes at rebuilds; ids are stable).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// Walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }
    /// Shapes, indexed by `Particles::shape` (may be empty when every particle is a sphere).
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }
    /// Counters of the run (rebuilds, removals, work done).
    pub fn counters(&self) -> &RunCounters {
        &self.counters
    }
    /// Wall-clock time per stage.
    pub fn timers(&self) -> &StageTimers {
        &self.timers
    }
    /// Set when the run became unstable; the caller stops.
    pub fn instability(&self) -> Option<&Instability> {
        self.instability.as_ref()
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
            self.refresh();
            return;
        }
        self.initialized = true;
        self.stale = false;
        self.choose_kernels();
        self.rebuild(false);
        self.compute_forces(false);
        self.arm_monitor();
    }

    /// One time step (§4.2).
    pub fn step(&mut self) {
        self.advance(1);
    }

    /// `n` time steps: the same states as `n` calls of [`step`](Self::step), bit for bit, faster:
    /// each step's second half kick runs in one pass over the particles with the next step's
    /// first half kick and drift ([`integrate::kick_drift`]). Use it between outputs. Stops after
    /// the step in which the run became unstable (if a velocity became non-finite, the particles
    /// that stayed finite have then drifted half a step further than [`step`](Self::step)
    /// leaves them).
    ///
    /// Streams ([`add_stream`](Self::add_stream)) insert at their own fixed steps, before the
    /// step from each such step on: the same particles however the steps are batched.
    pub fn advance(&mut self, n: u64) {
        if self.streams.is_empty() || n == 0 {
            return self.advance_steps(n);
        }
        let end = self.step.saturating_add(n);
        self.setup();
        while self.step < end && self.instability.is_none() {
            self.insert_due();
            let next = self.next_insertion().filter(|&s| s > self.step).unwrap_or(u64::MAX);
            self.advance_steps(next.min(end) - self.step);
        }
    }

    /// `n` steps without insertion (the fused loop of [`advance`](Self::advance)).
    fn advance_steps(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        self.setup();
        let dt = self.config.dt;
        let t0 = Instant::now();
        // stage 1: first half kick and drift (+ the displacement test of stage 2)
        let limit_sq = self.rebuild_limit_sq(self.step + 1);
        let mut moved = integrate::half_kick_drift(&mut self.particles, &self.kick, dt, &self.nb.x_hold, limit_sq);
        self.timers.integrate += t0.elapsed();
        for s in 0..n {
            self.pos_step = self.step + 1;
            let t1 = Instant::now();
            // stage 2: neighbours
            if moved {
                self.rebuild(true);
                self.check_run();
            }
            let t2 = Instant::now();
            // stage 3: contact and body forces
            self.compute_forces(true);
            let t3 = Instant::now();
            self.step += 1;
            self.counters.particle_steps += self.particles.len() as u64;
            // stage 4: second half kick, fused with the next step's stage 1
            let last = s + 1 == n || self.instability.is_some();
            let bad = if last {
                integrate::half_kick(&mut self.particles, &self.kick, dt)
            } else {
                let limit_sq = self.rebuild_limit_sq(self.step + 1);
                let (bad, mv) = integrate::kick_drift(&mut self.particles, &self.kick, dt, &self.nb.x_hold, limit_sq);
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
        self.pos_step = self.step;
    }

    /// The squared displacement since the last rebuild beyond which a particle triggers the
    /// next one, for positions at `step`: (skin/2)², less what the walls in motion have moved
    /// since (their points within the listed reach); negative (a rebuild now) once a wall has
    /// moved skin/2.
    fn rebuild_limit_sq(&self, step: u64) -> Real {
        let half = 0.5 * self.config.skin;
        if self.motions.iter().all(Option::is_none) {
            return half * half;
        }
        let dt = self.config.dt;
        let (t0, t1) = (self.nb.last_build as Real * dt, step as Real * dt);
        let wall = self
            .motions
            .iter()
            .zip(&self.nb.reach)
            .filter_map(|(m, &r)| m.map(|m| m.max_displacement(t0, t1, r)))
            .fold(0.0, Real::max);
        let left = half - wall;
        if left > 0.0 {
            left * left
        } else {
            -1.0
        }
    }

    /// Sets every wall's pose for positions at `step`.
    fn update_poses(&mut self, step: u64) {
        let t = step as Real * self.config.dt;
        for (p, m) in self.poses.iter_mut().zip(&self.motions) {
            *p = m.map_or(Pose::FIXED, |m| m.pose(t));
        }
    }

    /// Gives wall `wall` a prescribed motion (`None`: fixed where it was built), a function of
    /// the simulation time: set it before the first step, or expect the wall to jump to where
    /// the motion puts it now. The lists are rebuilt before the next step.
    pub fn set_wall_motion(&mut self, wall: usize, motion: Option<WallMotion>) -> Result<(), String> {
        if wall >= self.walls.len() {
            return Err(format!("there is no wall {wall} ({} walls)", self.walls.len()));
        }
        if let Some(m) = &motion {
            motion::check(m)?;
        }
        self.motions[wall] = motion;
        self.stale = true;
        Ok(())
    }

    /// Makes the domain's `axes` periodic (all false: none): a particle leaving through one face
    /// comes back through the opposite one, and pairs meet through the nearest image. Needs a
    /// domain at least 2 (2 r_max + skin) long along each periodic axis (r_max: the largest
    /// particle now or to come from a stream), and no plane wall facing a periodic axis. The
    /// lists are rebuilt before the next step.
    pub fn set_periodic(&mut self, axes: [bool; 3]) -> Result<(), String> {
        if !axes.iter().any(|&a| a) {
            self.periodic = None;
            self.stale = true;
            return Ok(());
        }
        let d = self
            .config
            .domain
            .ok_or("periodic axes need a domain: the box that repeats")?;
        let len = d.max - d.min;
        let r_max = self
            .particles
            .radius
            .iter()
            .copied()
            .chain(
                self.streams
                    .iter()
                    .map(|s| crate::insert::largest_radius(&s.spec.draw, &self.shapes)),
            )
            .fold(0.0, Real::max);
        let reach = 2.0 * r_max + self.config.skin;
        for (a, name) in ["x", "y", "z"].iter().enumerate() {
            if axes[a] && (len[a].is_nan() || len[a] <= 2.0 * reach) {
                return Err(format!(
                    "the domain is {:.4e} m along the periodic {name} axis; it must exceed twice the reach of a pair, 2 (2 r_max + skin) = {:.4e} m",
                    len[a],
                    2.0 * reach
                ));
            }
        }
        for w in &self.walls {
            if let Wall::Plane { normal, .. } = w {
                if let Some(a) = (0..3).find(|&a| axes[a] && normal[a].abs() > 1e-12) {
                    return Err(format!(
                        "a plane wall with normal {:?} faces the periodic {} axis (a periodic box has no walls across it)",
                        normal.to_array(),
                        ["x", "y", "z"][a]
                    ));
                }
            }
        }
        self.periodic = Some(crate::math::Periodic { min: d.min, len, axes });
        self.stale = true;
        Ok(())
    }

    /// The periodic axes, if any.
    pub fn periodic(&self) -> Option<&crate::math::Periodic> {
        self.periodic.as_ref()
    }

    /// The load the particles put on each wall at the last force evaluation: force, and torque
    /// about the wall's load point ([`Wall::load_point`] at its pose), summed in list order.
    pub fn wall_loads(&self) -> Vec<WallLoad> {
        let mut out: Vec<WallLoad> = (0..self.walls.len())
            .map(|w| WallLoad {
                point: self.walls[w].load_point(self.motions[w].as_ref(), &self.poses[w]),
                force: Vec3::ZERO,
                torque: Vec3::ZERO,
            })
            .collect();
        let wl = &self.nb.walls;
        for (k, &[i, w]) in wl.entries.iter().enumerate() {
            let [f, t] = wl.load[k];
            let o = &mut out[w as usize];
            // what the particle gets, the wall gives back: −f at the particle's centre, −t
            o.force -= f;
            o.torque -= t + (self.particles.pos[i as usize] - o.point).cross(f);
        }
        out
    }

    /// Wall `wall`'s prescribed motion.
    pub fn wall_motion(&self, wall: usize) -> Option<WallMotion> {
        self.motions.get(wall).copied().flatten()
    }

    /// Where wall `wall` is at the current time ([`Pose::FIXED`] for a wall that never moves).
    pub fn wall_pose(&self, wall: usize) -> Pose {
        self.motions
            .get(wall)
            .copied()
            .flatten()
            .map_or(Pose::FIXED, |m| m.pose(self.time()))
    }

    /// After particles were added or removed between steps: rebuild the lists and evaluate the
    /// forces again, without advancing histories (as at setup), so that the next step starts
    /// from forces that match the particles.
    fn refresh(&mut self) {
        if !self.stale {
            return;
        }
        self.stale = false;
        self.choose_kernels();
        self.particles.force.fill(Vec3::ZERO);
        self.particles.torque.fill(Vec3::ZERO);
        self.rebuild(true);
        self.compute_forces(false);
    }

    /// The batched sphere kernel covers Hertz–Mindlin, rolling resistance included, in scenes
    /// without mesh bodies.
    fn choose_kernels(&mut self) {
        self.lanes = !self.particles.rigid.iter().any(|&r| r);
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
}
