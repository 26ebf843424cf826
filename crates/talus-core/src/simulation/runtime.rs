//! Changes to a running simulation between steps: particles added and removed, external loads
//! set (a coupled fluid solver's drag and torque). Each change is checked; none panics.

use super::Simulation;
use crate::material::Material;
use crate::particles::{ParticleInit, Particles};
use crate::shape::Shape;
use crate::{Quat, Real, Vec3};
use std::collections::HashSet;
use std::fmt;

/// One particle to add: its shape and material by index, and its initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Stable id, unique in the simulation.
    pub id: u64,
    /// Shape index.
    pub shape: u32,
    /// Material index.
    pub material: u32,
    /// Position of the centre (of mass, for mesh shapes) [m].
    pub pos: Vec3,
    /// Velocity [m/s].
    pub vel: Vec3,
    /// Angular velocity [rad/s].
    pub omega: Vec3,
    /// Orientation of the shape's file frame in the world (mesh shapes; spheres ignore it).
    pub orient: Quat,
    /// Radius of a sphere particle when it differs from its shape's.
    pub radius: Option<Real>,
    /// Not integrated (held in place; it still pushes others).
    pub fixed: bool,
}

impl ParticleSpec {
    /// A particle at rest at `pos`.
    pub fn new(id: u64, shape: u32, material: u32, pos: Vec3) -> Self {
        ParticleSpec {
            id,
            shape,
            material,
            pos,
            vel: Vec3::ZERO,
            omega: Vec3::ZERO,
            orient: Quat::IDENTITY,
            radius: None,
            fixed: false,
        }
    }

    /// The same particle with this velocity.
    pub fn with_velocity(mut self, vel: Vec3) -> Self {
        self.vel = vel;
        self
    }
}

/// A change the simulation refused.
#[derive(Clone, Debug, PartialEq)]
pub enum RuntimeError {
    /// The id is already used.
    DuplicateId(u64),
    /// No particle has this id.
    UnknownId(u64),
    /// The shape index is out of range.
    UnknownShape(u32),
    /// The material index is out of range, or the material is rigid (walls only).
    BadMaterial(u32),
    /// A value is not finite or out of range.
    BadValue {
        /// Particle id.
        id: u64,
        /// What is wrong.
        what: &'static str,
    },
    /// The particle would start outside the domain.
    OutsideDomain(u64),
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RuntimeError::DuplicateId(id) => write!(f, "particle id {id} is already used"),
            RuntimeError::UnknownId(id) => write!(f, "no particle has id {id}"),
            RuntimeError::UnknownShape(s) => write!(f, "no shape has index {s}"),
            RuntimeError::BadMaterial(m) => write!(f, "material {m} does not exist or is rigid (walls only)"),
            RuntimeError::BadValue { id, what } => write!(f, "particle {id}: {what}"),
            RuntimeError::OutsideDomain(id) => write!(f, "particle {id} is outside the domain"),
        }
    }
}

impl std::error::Error for RuntimeError {}

/// A particle ready to store: its init record and, for a mesh body, (mass, principal moments).
pub(crate) type Resolved = (ParticleInit, Option<(Real, Vec3)>);

/// The stored form of a particle: its init record and, for a mesh body, (mass, principal
/// moments). Masses of spheres follow LIGGGHTS (`sphere_mass`), of mesh bodies ρ V and ρ I₁.
pub(crate) fn resolve(spec: &ParticleSpec, shapes: &[Shape], materials: &[Material]) -> Result<Resolved, RuntimeError> {
    let bad = |what| RuntimeError::BadValue { id: spec.id, what };
    let mat = materials
        .get(spec.material as usize)
        .filter(|m| m.youngs_modulus.is_finite())
        .ok_or(RuntimeError::BadMaterial(spec.material))?;
    let shape = shapes
        .get(spec.shape as usize)
        .ok_or(RuntimeError::UnknownShape(spec.shape))?;
    if !(spec.pos.is_finite() && spec.vel.is_finite() && spec.omega.is_finite()) {
        return Err(bad("position, velocity and spin must be finite"));
    }
    let (radius, orient, rigid) = match shape {
        Shape::Sphere { radius } => (spec.radius.unwrap_or(*radius), Quat::IDENTITY, None),
        Shape::Mesh(m) => {
            if !(spec.orient.is_finite() && spec.orient.length() > 0.0) {
                return Err(bad("orientation must be a finite non-zero quaternion"));
            }
            let mass = (mat.density * m.volume, mat.density * m.unit_inertia);
            (m.bounding_radius, m.body_orientation(spec.orient), Some(mass))
        }
    };
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(bad("radius must be positive and finite"));
    }
    let init = ParticleInit {
        id: spec.id,
        pos: spec.pos,
        vel: spec.vel,
        omega: spec.omega,
        orient,
        radius,
        density: mat.density,
        material: spec.material,
        shape: spec.shape,
        fixed: spec.fixed,
    };
    Ok((init, rigid))
}

/// Appends a resolved particle.
pub(crate) fn push(p: &mut Particles, init: &ParticleInit, rigid: Option<(Real, Vec3)>) {
    match rigid {
        Some((mass, inertia)) => p.push_rigid(init, mass, inertia),
        None => p.push(init),
    }
}

impl Simulation {
    /// Adds particles between steps. All are checked first (ids unique, shape and material
    /// known, values finite, inside the domain); on error nothing is added. Overlaps with
    /// existing particles are not checked: placing them clear is the caller's job. The next
    /// step first rebuilds the neighbour lists and evaluates the forces with the new particles
    /// (without advancing contact histories).
    pub fn add_particles(&mut self, specs: &[ParticleSpec]) -> Result<(), RuntimeError> {
        // ids in the simulation through its id map; ids within this batch in a set of their own
        let mut batch: HashSet<u64> = HashSet::with_capacity(specs.len());
        let mut ready = Vec::with_capacity(specs.len());
        for s in specs {
            if self.index_of(s.id).is_some() || !batch.insert(s.id) {
                return Err(RuntimeError::DuplicateId(s.id));
            }
            let r = resolve(s, &self.shapes, &self.materials)?;
            if self.config.domain.is_some_and(|d| !d.contains(s.pos)) {
                return Err(RuntimeError::OutsideDomain(s.id));
            }
            ready.push(r);
        }
        let first = self.particles.len();
        for (init, rigid) in &ready {
            push(&mut self.particles, init, *rigid);
            if let Some(map) = &mut self.index {
                map.insert(init.id, (self.particles.len() - 1) as u32);
            }
        }
        let n = self.particles.len();
        self.monitor.budget += super::monitor::mechanical_energy(&self.particles, self.gravity_acc, first..n);
        self.stale |= self.initialized && !ready.is_empty();
        Ok(())
    }

    /// Removes the particles with these ids before the next step (their contacts end). On an
    /// unknown id nothing is removed.
    pub fn remove_particles(&mut self, ids: &[u64]) -> Result<(), RuntimeError> {
        for &id in ids {
            if self.index_of(id).is_none() || self.to_remove.contains(&id) {
                return Err(RuntimeError::UnknownId(id));
            }
        }
        self.to_remove.extend_from_slice(ids);
        // applied by the rebuild that setup or the next step's refresh makes
        self.stale |= self.initialized && !ids.is_empty();
        Ok(())
    }

    /// Sets the external force and torque on particle `id` (world frame), added at every force
    /// evaluation until changed. It acts from now on: the force of the current state is
    /// corrected by the change, so the next half kick already uses it.
    pub fn set_external_load(&mut self, id: u64, force: Vec3, torque: Vec3) -> Result<(), RuntimeError> {
        let i = self.index_of(id).ok_or(RuntimeError::UnknownId(id))?;
        if !(force.is_finite() && torque.is_finite()) {
            return Err(RuntimeError::BadValue {
                id,
                what: "external force and torque must be finite",
            });
        }
        let p = &mut self.particles;
        if self.initialized && !self.stale {
            p.force[i] += force - p.ext_force[i];
            p.torque[i] += torque - p.ext_torque[i];
        }
        p.ext_force[i] = force;
        p.ext_torque[i] = torque;
        self.external |= force != Vec3::ZERO || torque != Vec3::ZERO;
        // the energy check cannot tell the loads' work from a numerical gain
        self.monitor.armed &= !self.external;
        Ok(())
    }

    /// Storage index of the particle with this id (a map built on first use after each
    /// reordering).
    pub fn index_of(&mut self, id: u64) -> Option<usize> {
        let p = &self.particles;
        let map = self
            .index
            .get_or_insert_with(|| p.id.iter().enumerate().map(|(k, &id)| (id, k as u32)).collect());
        map.get(&id).map(|&k| k as usize)
    }
}
