//! What a run reports about itself, apart from its state: counters, per-stage wall-clock time,
//! the latest force evaluation's counts and the reason it was stopped as unstable.

use crate::{Real, Vec3};
use std::time::Duration;

/// Counts from the latest force evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Pair and wall contacts in touch.
    pub contacts: usize,
    /// Largest overlap δ [m].
    pub max_overlap: Real,
}

/// Counters of a run, part of its state (`state()` carries them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunCounters {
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

/// Wall-clock time per stage (not part of the state).
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimers {
    /// Integration (both half steps).
    pub integrate: Duration,
    /// Neighbour decision and rebuilds.
    pub neighbor: Duration,
    /// Contact forces, gather, body forces.
    pub forces: Duration,
}

/// Overlap beyond this fraction of the smaller radius means the run has blown up.
pub const RUNAWAY_OVERLAP: Real = 0.5;

/// The load on one wall: the force the particles put on it and its torque about `point`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallLoad {
    /// Where the torque is taken (world).
    pub point: Vec3,
    /// Force [N].
    pub force: Vec3,
    /// Torque about `point` [N m].
    pub torque: Vec3,
}
