//! The whole dynamic state of a simulation as plain data: [`Simulation::state`] reads it,
//! [`Simulation::restore`] writes it back into a simulation of the same scene, and the run goes
//! on with the same bits as if it had not been interrupted. The checkpoint format serialises
//! this type.

use super::{Instability, RunCounters, Simulation};
use crate::contact::History;
use crate::particles::Particles;
use crate::{Real, Vec3};
use std::collections::HashMap;
use std::fmt;

/// One listed particle pair (a candidate within the skin, touching or not) and its contact
/// state. Identity: (`ids`, `region`); `ids` in list order (the first is the lower storage
/// index), the history oriented from `ids[0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairContact {
    /// The two particle ids.
    pub ids: [u64; 2],
    /// Contact region of the pair (0: the only one of a convex or sphere pair).
    pub region: u32,
    /// Tangential and rolling history.
    pub history: History,
    /// Touched since the last rebuild.
    pub touched: bool,
    /// In contact at the last force evaluation.
    pub active: bool,
    /// Mesh pairs: the remembered face (a cache of the geometry that changes results only at
    /// round-off, kept so that a restored run has the same bits).
    pub witness: u32,
}

/// One listed particle–wall entry and its contact state. Identity: (`id`, `wall`, `feature`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// Particle id.
    pub id: u64,
    /// Wall index.
    pub wall: u32,
    /// Feature of the wall (0 for a plane; a triangle, edge or corner of a mesh wall).
    pub feature: u32,
    /// History.
    pub history: History,
    /// In contact at the last force evaluation.
    pub active: bool,
}

/// One region of a contact with several (a non-convex body's, `contact::regions`), as of the
/// last force evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionContact {
    /// Whose: a wall entry (`true`) or a listed pair, by its index in `walls` or `pairs`.
    pub wall: bool,
    /// Index of the pair or wall entry.
    pub entry: u32,
    /// What the region covers (part pairs, or triangles), ascending.
    pub tags: Vec<[u32; 2]>,
    /// Its history, oriented as the pair is listed.
    pub history: History,
}

/// The neighbour lists as of the last rebuild.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighborState {
    /// Positions at the last rebuild, in storage order.
    pub x_hold: Vec<Vec3>,
    /// Step of the last sort by cell.
    pub last_sort: u64,
    /// Step whose positions the lists were built on (walls in motion: their poses then).
    pub last_build: u64,
    /// Listed pairs, in list order.
    pub pairs: Vec<PairContact>,
    /// Listed wall entries, in list order.
    pub walls: Vec<WallContact>,
    /// The regions of contacts with several, by pair or entry, in list order.
    pub regions: Vec<RegionContact>,
}

/// Everything that changes while a simulation runs (the scene's materials, shapes, walls and
/// settings are not in it: restore into a simulation built from the same scene).
#[derive(Clone, Debug, PartialEq)]
pub struct SimState {
    /// Time step the state was made with (a restore with another is refused).
    pub dt: Real,
    /// Steps taken.
    pub step: u64,
    /// Particles in storage order, forces of the last evaluation included.
    pub particles: Particles,
    /// Counters.
    pub counters: RunCounters,
    /// Why the run stopped, if it became unstable.
    pub instability: Option<Instability>,
    /// The lists and contact states; `None` before the first step (setup).
    pub neighbors: Option<NeighborState>,
    /// Ids removed through the API, taken out at the next step.
    pub pending_removal: Vec<u64>,
    /// Particles were added or removed since the last step.
    pub stale: bool,
    /// What the run-time checks compare with.
    pub monitor: super::monitor::Monitor,
    /// The streams' generators, insertions and counts, and the next id they give.
    pub insertion: super::InsertionState,
}

/// Why a state does not fit this simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct RestoreError(pub String);

impl fmt::Display for RestoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "state does not fit this simulation: {}", self.0)
    }
}

impl std::error::Error for RestoreError {}

impl Simulation {
    /// The whole dynamic state.
    pub fn state(&self) -> SimState {
        let p = &self.particles;
        let neighbors = self.initialized.then(|| {
            let pl = &self.nb.pairs;
            let wl = &self.nb.walls;
            NeighborState {
                x_hold: self.nb.x_hold.clone(),
                last_sort: self.nb.last_sort,
                last_build: self.nb.last_build,
                pairs: (0..pl.pairs.len())
                    .map(|k| {
                        let [i, j] = pl.pairs[k];
                        PairContact {
                            ids: [p.id[i as usize], p.id[j as usize]],
                            region: 0,
                            history: History {
                                shear: pl.shear[k],
                                roll: pl.roll[k],
                            },
                            touched: pl.touched[k],
                            active: pl.active[k],
                            witness: pl.witness[k],
                        }
                    })
                    .collect(),
                walls: (0..wl.entries.len())
                    .map(|k| {
                        let [i, w] = wl.entries[k];
                        WallContact {
                            id: p.id[i as usize],
                            wall: w,
                            feature: wl.feature[k],
                            history: wl.hist[k],
                            active: wl.active[k],
                        }
                    })
                    .collect(),
                regions: region_contacts(&pl.regions, false)
                    .chain(region_contacts(&wl.regions, true))
                    .collect(),
            }
        });
        SimState {
            dt: self.config.dt,
            step: self.step,
            particles: p.clone(),
            counters: self.counters,
            instability: self.instability.clone(),
            neighbors,
            pending_removal: self.to_remove.clone(),
            stale: self.stale,
            monitor: self.monitor,
            insertion: self.insertion.clone(),
        }
    }

    /// Replaces the dynamic state by `s` (from [`state`](Self::state) of a simulation of the
    /// same scene). Checked before anything changes: the time step, and that every material,
    /// shape, wall and particle the state refers to exists.
    pub fn restore(&mut self, s: &SimState) -> Result<(), RestoreError> {
        let err = |m: String| Err(RestoreError(m));
        if s.dt.to_bits() != self.config.dt.to_bits() {
            return err(format!(
                "it was made with dt = {:e} s, this simulation has {:e} s",
                s.dt, self.config.dt
            ));
        }
        let p = &s.particles;
        let n = p.len();
        let cols = [
            p.pos.len(),
            p.vel.len(),
            p.omega.len(),
            p.orient.len(),
            p.force.len(),
            p.torque.len(),
            p.radius.len(),
            p.mass.len(),
            p.material.len(),
            p.shape.len(),
            p.fixed.len(),
            p.rigid.len(),
            p.inertia.len(),
            p.angmom.len(),
            p.ext_force.len(),
            p.ext_torque.len(),
        ];
        if cols.iter().any(|&c| c != n) {
            return err("the particle columns differ in length".into());
        }
        if let Some(m) = p.material.iter().find(|&&m| m as usize >= self.materials.len()) {
            return err(format!(
                "a particle has material {m}, the scene has {}",
                self.materials.len()
            ));
        }
        if !self.shapes.is_empty() {
            if let Some(sh) = p.shape.iter().find(|&&sh| sh as usize >= self.shapes.len()) {
                return err(format!(
                    "a particle has shape {sh}, the scene has {}",
                    self.shapes.len()
                ));
            }
        }
        if s.insertion.streams.len() != self.streams.len() {
            return err(format!(
                "it has {} stream(s), the scene has {}",
                s.insertion.streams.len(),
                self.streams.len()
            ));
        }
        let index: HashMap<u64, u32> = p.id.iter().enumerate().map(|(k, &id)| (id, k as u32)).collect();
        if index.len() != n {
            return err("two particles share an id".into());
        }
        let lists = match &s.neighbors {
            None => None,
            Some(nb) => {
                if nb.x_hold.len() != n && !(s.stale && nb.x_hold.len() < n) {
                    return err("the rebuild positions do not match the particles".into());
                }
                let mut pairs = Vec::with_capacity(nb.pairs.len());
                for c in &nb.pairs {
                    match (index.get(&c.ids[0]), index.get(&c.ids[1])) {
                        (Some(&i), Some(&j)) if i < j && c.region == 0 => pairs.push(([i, j], *c)),
                        _ => return err(format!("the listed pair {:?} does not fit the particles", c.ids)),
                    }
                }
                if pairs.windows(2).any(|w| w[0].0 >= w[1].0) {
                    return err("the pair list is not in storage order".into());
                }
                let mut walls = Vec::with_capacity(nb.walls.len());
                for c in &nb.walls {
                    match index.get(&c.id) {
                        Some(&i)
                            if self
                                .walls
                                .get(c.wall as usize)
                                .is_some_and(|w| w.has_feature(c.feature)) =>
                        {
                            walls.push(([i, c.wall, c.feature], *c))
                        }
                        _ => return err(format!("the wall entry ({}, {}) does not fit the scene", c.id, c.wall)),
                    }
                }
                if walls.windows(2).any(|w| w[0].0 >= w[1].0) {
                    return err("the wall list is not in storage order".into());
                }
                for r in &nb.regions {
                    let len = if r.wall { walls.len() } else { pairs.len() };
                    let sorted = r.tags.windows(2).all(|w| w[0] < w[1]);
                    if !self.nb.pairs.multi || r.entry as usize >= len || r.tags.is_empty() || !sorted {
                        return err(format!(
                            "a contact region of {} {} does not fit the scene",
                            if r.wall { "wall entry" } else { "pair" },
                            r.entry
                        ));
                    }
                }
                Some((nb, pairs, walls))
            }
        };
        self.step = s.step;
        self.pos_step = s.step;
        self.particles = s.particles.clone();
        self.counters = s.counters;
        self.instability = s.instability.clone();
        self.to_remove = s.pending_removal.clone();
        self.stale = s.stale;
        self.monitor = s.monitor;
        self.insertion = s.insertion.clone();
        self.index = None;
        self.external = p.ext_force.iter().chain(&p.ext_torque).any(|f| *f != Vec3::ZERO);
        self.initialized = lists.is_some();
        if let Some((nb, pairs, walls)) = lists {
            self.choose_kernels();
            self.kick.compute(&self.particles, self.config.dt);
            self.nb.x_hold.clone_from(&nb.x_hold);
            self.nb.last_sort = nb.last_sort;
            self.nb.last_build = nb.last_build;
            self.update_reach();
            self.nb.pairs.restore(
                &self.particles,
                pairs
                    .iter()
                    .map(|(ij, c)| (*ij, c.history, c.touched, c.active, c.witness)),
            );
            self.nb.walls.restore(
                &self.particles,
                &self.walls,
                walls.iter().map(|(k, c)| ([k[0], k[1]], k[2], c.history, c.active)),
            );
            for r in &nb.regions {
                let column = if r.wall {
                    &mut self.nb.walls.regions
                } else {
                    &mut self.nb.pairs.regions
                };
                column[r.entry as usize].push(crate::contact::regions::RegionHist {
                    tags: r.tags.clone(),
                    hist: r.history,
                });
            }
        }
        Ok(())
    }
}

/// The regions of a column of several-region contacts, as state entries.
fn region_contacts(
    column: &[Vec<crate::contact::regions::RegionHist>],
    wall: bool,
) -> impl Iterator<Item = RegionContact> + '_ {
    column.iter().enumerate().flat_map(move |(k, rs)| {
        rs.iter().map(move |r| RegionContact {
            wall,
            entry: k as u32,
            tags: r.tags.clone(),
            history: r.hist,
        })
    })
}
