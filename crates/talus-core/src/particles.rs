//! The particle store: one column per quantity (structure of arrays), in storage order.
//!
//! Storage order changes (spatial sorting, removal); the stable identity of a particle is its
//! `id`, and everything that must survive a reordering (contact histories, traces) is keyed by
//! ids, never by storage indices.

use crate::{Quat, Real, Vec3};

/// Per-particle state, one column per quantity.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Stable global id (unique, from the input).
    pub id: Vec<u64>,
    /// Centre position [m].
    pub pos: Vec<Vec3>,
    /// Velocity [m/s].
    pub vel: Vec<Vec3>,
    /// Angular velocity, world frame [rad/s].
    pub omega: Vec<Vec3>,
    /// Orientation (file frame to world). Spheres keep the identity: their orientation is not
    /// integrated, as in LIGGGHTS `atom_style granular`.
    pub orient: Vec<Quat>,
    /// Force accumulator [N].
    pub force: Vec<Vec3>,
    /// Torque accumulator [N m].
    pub torque: Vec<Vec3>,
    /// Sphere radius [m].
    pub radius: Vec<Real>,
    /// Mass [kg] (fixed particles keep theirs: it enters the effective mass of contacts).
    pub mass: Vec<Real>,
    /// Material index.
    pub material: Vec<u32>,
    /// Shape index (into the scene's shape list).
    pub shape: Vec<u32>,
    /// Not integrated (LIGGGHTS: left out of `fix nve/sphere`).
    pub fixed: Vec<bool>,
    /// Rigid body of general shape (mesh): integrated with the rigid-body rotation scheme and
    /// its angular momentum; `false` for spheres, which follow LIGGGHTS's `nve/sphere`.
    pub rigid: Vec<bool>,
    /// Principal moments of inertia in the body frame [kg m²] (spheres: 0.4 m r² each).
    pub inertia: Vec<Vec3>,
    /// Angular momentum, world frame [kg m²/s] (rigid bodies; spheres integrate ω directly).
    pub angmom: Vec<Vec3>,
    /// External force set through the API (e.g. a fluid's drag) [N], added to every force
    /// evaluation until changed.
    pub ext_force: Vec<Vec3>,
    /// External torque set through the API [N m].
    pub ext_torque: Vec<Vec3>,
}

/// One particle, for building a [`Particles`] store.
#[derive(Clone, Debug)]
pub struct ParticleInit {
    /// Stable id.
    pub id: u64,
    /// Centre position.
    pub pos: Vec3,
    /// Velocity.
    pub vel: Vec3,
    /// Angular velocity.
    pub omega: Vec3,
    /// Orientation.
    pub orient: Quat,
    /// Radius.
    pub radius: Real,
    /// Density (the mass is computed as LIGGGHTS does, from radius and density).
    pub density: Real,
    /// Material index.
    pub material: u32,
    /// Shape index.
    pub shape: u32,
    /// Not integrated.
    pub fixed: bool,
}

/// Sphere mass evaluated in LIGGGHTS's order, ((4π/3)·r)·r·r·ρ (sphere-physics.md §3).
#[inline]
pub fn sphere_mass(radius: Real, density: Real) -> Real {
    4.0 * std::f64::consts::PI / 3.0 * radius * radius * radius * density
}

impl Particles {
    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends one sphere.
    pub fn push(&mut self, p: &ParticleInit) {
        let m = sphere_mass(p.radius, p.density);
        let i = 0.4 * m * p.radius * p.radius;
        self.push_body(p, m, Vec3::splat(i), false);
    }

    /// Appends a rigid body of general shape: `p.radius` is its bounding radius about the centre
    /// of mass, `p.orient` maps its body frame (principal axes) to the world, `inertia` holds its
    /// principal moments; `p.density` is not used.
    pub fn push_rigid(&mut self, p: &ParticleInit, mass: Real, inertia: Vec3) {
        self.push_body(p, mass, inertia, true);
    }

    fn push_body(&mut self, p: &ParticleInit, mass: Real, inertia: Vec3, rigid: bool) {
        self.id.push(p.id);
        self.pos.push(p.pos);
        self.vel.push(p.vel);
        self.omega.push(p.omega);
        self.orient.push(p.orient);
        self.force.push(Vec3::ZERO);
        self.torque.push(Vec3::ZERO);
        self.radius.push(p.radius);
        self.mass.push(mass);
        self.material.push(p.material);
        self.shape.push(p.shape);
        self.fixed.push(p.fixed);
        self.rigid.push(rigid);
        self.inertia.push(inertia);
        // L = R I Rᵀ ω
        let q = p.orient;
        self.angmom.push(q * (inertia * (q.inverse() * p.omega)));
        self.ext_force.push(Vec3::ZERO);
        self.ext_torque.push(Vec3::ZERO);
    }

    /// Reorders every column so that new index `k` holds old index `order[k]`; `order` may be
    /// shorter than `len()` (the left-out particles are dropped).
    pub fn permute(&mut self, order: &[usize]) {
        fn apply<T: Copy>(col: &mut Vec<T>, order: &[usize]) {
            let new: Vec<T> = order.iter().map(|&k| col[k]).collect();
            *col = new;
        }
        apply(&mut self.id, order);
        apply(&mut self.pos, order);
        apply(&mut self.vel, order);
        apply(&mut self.omega, order);
        apply(&mut self.orient, order);
        apply(&mut self.force, order);
        apply(&mut self.torque, order);
        apply(&mut self.radius, order);
        apply(&mut self.mass, order);
        apply(&mut self.material, order);
        apply(&mut self.shape, order);
        apply(&mut self.fixed, order);
        apply(&mut self.rigid, order);
        apply(&mut self.inertia, order);
        apply(&mut self.angmom, order);
        apply(&mut self.ext_force, order);
        apply(&mut self.ext_torque, order);
    }

    /// Storage index of the particle with this id (linear search; for occasional lookups).
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }

    /// Translational plus rotational kinetic energy of the free particles [J]
    /// (spheres: moment of inertia 0.4 m r²; rigid bodies: ω·L/2).
    pub fn kinetic_energy(&self) -> Real {
        let mut e = 0.0;
        for i in 0..self.len() {
            if self.fixed[i] {
                continue;
            }
            let m = self.mass[i];
            let rot = if self.rigid[i] {
                0.5 * self.omega[i].dot(self.angmom[i])
            } else {
                let r = self.radius[i];
                0.5 * 0.4 * m * r * r * self.omega[i].length_squared()
            };
            e += 0.5 * m * self.vel[i].length_squared() + rot;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matches_liggghts_evaluation_order() {
        let r = 0.0125;
        let rho = 2650.0;
        let m = ((4.0 * std::f64::consts::PI / 3.0) * r) * r * r * rho;
        assert_eq!(sphere_mass(r, rho).to_bits(), m.to_bits());
    }

    #[test]
    fn permute_keeps_rows_together() {
        let mut p = Particles::default();
        for k in 0..4u64 {
            p.push(&ParticleInit {
                id: 10 + k,
                pos: Vec3::splat(k as f64),
                vel: Vec3::ZERO,
                omega: Vec3::ZERO,
                orient: Quat::IDENTITY,
                radius: 1.0 + k as f64,
                density: 1.0,
                material: 0,
                shape: 0,
                fixed: k == 2,
            });
        }
        p.permute(&[3, 0, 2]);
        assert_eq!(p.id, vec![13, 10, 12]);
        assert_eq!(p.pos[0], Vec3::splat(3.0));
        assert_eq!(p.radius, vec![4.0, 1.0, 3.0]);
        assert_eq!(p.fixed, vec![false, false, true]);
        assert_eq!(p.index_of(12), Some(2));
        assert_eq!(p.index_of(11), None);
    }
}
