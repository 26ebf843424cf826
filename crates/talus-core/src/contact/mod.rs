//! Contact laws: pure functions of the contact kinematics, the pair parameters and the
//! contact's own history. One file per law.

pub mod hertz_mindlin;
pub mod regions;
pub mod rolling;
pub mod volumetric;

use crate::Vec3;

/// Options of the sphere contact law that change the physics (docs/sphere-physics.md §9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// Clamp the normal force at zero (LIGGGHTS `limitForce`, default off).
    pub limit_force: bool,
    /// Viscous tangential damping in stick (LIGGGHTS `tangential_damping`, default on).
    pub tangential_damping: bool,
    /// Contact law for mesh particles.
    pub mesh_model: MeshModel,
}

/// Contact law between mesh particles (and mesh particles and walls).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MeshModel {
    /// The paper's eq. 7: k_n = Y* A_c / l_c, F_n = k_n V°/A_c + damping.
    #[default]
    Volumetric,
    /// The same geometry mapped to Hertz (exact for spheres).
    VolumetricHertz,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            limit_force: false,
            tangential_damping: true,
            mesh_model: MeshModel::Volumetric,
        }
    }
}

/// Per-contact history carried between steps (LIGGGHTS: 3 doubles of shear, 3 of rolling torque).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// Sphere contacts: the tangential spring displacement s [m] (§6.3). Mesh contacts
    /// (volumetric law): the stored tangential force [N].
    pub shear: Vec3,
    /// EPSD2 rolling spring torque M [N m] (§6.4).
    pub roll: Vec3,
}

impl History {
    /// The history as seen from the other body of the pair (ownership flip, §5.2).
    #[inline]
    pub fn flipped(self) -> Self {
        History {
            shear: -self.shear,
            roll: -self.roll,
        }
    }
}

/// What a pair contact does to its two bodies: the force on `i` (the force on `j` is its
/// negative) and the torques on both.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairForce {
    /// Force on body i [N].
    pub force: Vec3,
    /// Torque on body i [N m].
    pub torque_i: Vec3,
    /// Torque on body j [N m].
    pub torque_j: Vec3,
}

impl PairForce {
    /// The same contact seen with the bodies' roles exchanged.
    #[inline]
    pub fn swapped(self) -> Self {
        PairForce {
            force: -self.force,
            torque_i: self.torque_j,
            torque_j: self.torque_i,
        }
    }
}
