//! Walls: fixed geometry with a material, never particles. Planes now; STL meshes and moving
//! walls build on the same contact kernel (sphere-physics.md §7).

use crate::{Real, Vec3};

/// A wall.
#[derive(Clone, Debug, PartialEq)]
pub enum Wall {
    /// An infinite plane; particles live on the side its normal points to.
    Plane {
        /// A point on the plane.
        point: Vec3,
        /// Unit normal, pointing into the particle side.
        normal: Vec3,
        /// Material index.
        material: u32,
    },
}

impl Wall {
    /// A plane wall; `normal` need not be unit length (it must not be zero).
    pub fn plane(point: Vec3, normal: Vec3, material: u32) -> Self {
        Wall::Plane {
            point,
            normal: normal.normalize(),
            material,
        }
    }

    /// Material index.
    pub fn material(&self) -> u32 {
        match self {
            Wall::Plane { material, .. } => *material,
        }
    }

    /// Signed distance from the wall surface to a point (positive on the particle side).
    #[inline]
    pub fn signed_distance(&self, x: Vec3) -> Real {
        match self {
            Wall::Plane { point, normal, .. } => (x - *point).dot(*normal),
        }
    }
}
