//! Particle shapes: spheres, and rigid solids bounded by a triangle mesh stored once in their
//! body frame (origin at the centre of mass, axes along the principal axes of inertia).
//!
//! Frames (interface.md): a mesh's *file frame* is the STL as read and scaled. A particle's
//! position is the world position of its centre of mass; its orientation `q_file` maps the file
//! frame into the world, so that a file vertex v lands at `x + R(q_file)(v − c)`. Internally
//! Talus stores `q_body = q_file · body_to_file`, which maps body-frame vectors into the world.

use crate::geometry::convex::{ConvexPolyhedron, HullGap};
use crate::geometry::nonconvex::Parts;
use crate::mesh::mass::mass_properties;
use crate::mesh::TriMesh;
use crate::wall::MeshWall;
use crate::{Quat, Real, Vec3};
use std::sync::Arc;

/// A mesh shape, prepared once.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshShape {
    /// Surface in the body frame.
    pub body_mesh: TriMesh,
    /// Volume [m³].
    pub volume: Real,
    /// Principal moments per unit density, ascending (body axes x, y, z) [m⁵].
    pub unit_inertia: Vec3,
    /// Centre of mass in the file frame.
    pub file_centroid: Vec3,
    /// Rotation from body-frame to file-frame vectors (the principal axes).
    pub body_to_file: Quat,
    /// Largest distance from the centre of mass to a vertex.
    pub bounding_radius: Real,
    /// C_l of the paper's eq. 7.
    pub curvature_factor: Real,
    /// The surface as a convex polyhedron (coplanar triangles merged), for the exact contact
    /// geometry; `None` when the shape is not convex.
    pub convex: Option<ConvexPolyhedron>,
    /// Set when the mesh is convex only to its coordinates' precision: `convex` is then the
    /// convex hull of its vertices, and this says how far the mesh lies inside it (positions in
    /// the file frame).
    pub hull_gap: Option<HullGap>,
    /// Why `convex` is `None` (how far from convex the mesh is, and where, in the file frame).
    pub not_convex: Option<String>,
    /// A shape that is not convex: its exact convex decomposition and its surface prepared
    /// for sphere contacts, both in the body frame (`None` for convex shapes, or when the
    /// decomposition failed: `not_convex` then says why).
    pub nonconvex: Option<Arc<NonConvex>>,
}

/// What the contacts of a non-convex body read, prepared once per shape.
#[derive(Clone, Debug)]
pub struct NonConvex {
    /// Disjoint convex parts whose union is the body, with the faces neighbouring parts share
    /// (`mesh::decompose`, `geometry::nonconvex`): the volumetric contacts.
    pub parts: Parts,
    /// The surface with its bounding-box tree and active edges and corners
    /// (`geometry::sphere_trimesh`): sphere contacts, as on a wall mesh.
    pub surface: MeshWall,
    /// Volume of the slivers the decomposition dropped (thinner than its tolerance).
    pub dropped_volume: Real,
}

impl PartialEq for NonConvex {
    /// Derived data of the body mesh (which `MeshShape` compares): equal when the parts are.
    fn eq(&self, other: &Self) -> bool {
        self.parts.parts == other.parts.parts
    }
}

impl NonConvex {
    /// Decomposes the body-frame mesh `body_mesh`; `Err` says why it could not be.
    pub fn new(body_mesh: &TriMesh) -> Result<Self, String> {
        let d = crate::mesh::decompose::decompose(body_mesh)?;
        let dropped_volume = d.dropped_volume;
        Ok(NonConvex {
            parts: Parts::new(d),
            surface: MeshWall::new(body_mesh, crate::geometry::sphere_trimesh::CURVATURE),
            dropped_volume,
        })
    }

    /// Every length × `s` (the body mesh `scaled_mesh` is the shape's, already scaled).
    fn scaled(&self, s: Real, scaled_mesh: &TriMesh) -> Self {
        NonConvex {
            parts: self.parts.scaled(s),
            surface: MeshWall::new(scaled_mesh, crate::geometry::sphere_trimesh::CURVATURE),
            dropped_volume: self.dropped_volume * s * s * s,
        }
    }
}

impl MeshShape {
    /// Prepares a shape from its (checked, scaled) file-frame mesh, its coordinates taken as
    /// exact.
    pub fn new(file_mesh: &TriMesh, curvature_factor: Real) -> Self {
        Self::with_precision(file_mesh, curvature_factor, 0.0)
    }

    /// [`MeshShape::new`] for coordinates rounded to `precision` (a length: what a file's number
    /// format resolves, e.g. half a float32 step of the largest coordinate of a binary STL): a
    /// mesh convex to that precision is accepted as convex
    /// ([`ConvexPolyhedron::from_mesh_within`]).
    pub fn with_precision(file_mesh: &TriMesh, curvature_factor: Real, precision: Real) -> Self {
        let mp = mass_properties(file_mesh);
        let body_to_file = Quat::from_mat3(&mp.principal_axes).normalize();
        let to_body = body_to_file.inverse();
        let c = mp.centroid;
        let body_mesh = file_mesh.map(|v| to_body * (v - c));
        let bounding_radius = body_mesh.bounding_radius(Vec3::ZERO);
        // the gap's positions are reported in the file's frame, where the user can find them
        let to_file = |v: Vec3| body_to_file * v + c;
        let (convex, hull_gap, mut not_convex) = match ConvexPolyhedron::from_mesh_within(&body_mesh, precision) {
            Ok((p, gap)) => (Some(p), gap.map(|g| g.mapped(to_file)), None),
            Err(mut e) => {
                e.gap = e.gap.map(|g| Box::new(g.mapped(to_file)));
                (None, None, Some(e.describe()))
            }
        };
        let nonconvex = match convex {
            Some(_) => None,
            None => match NonConvex::new(&body_mesh) {
                Ok(n) => Some(Arc::new(n)),
                Err(why) => {
                    not_convex = Some(format!(
                        "{}; its convex decomposition failed: {why}",
                        not_convex.unwrap_or_default()
                    ));
                    None
                }
            },
        };
        MeshShape {
            convex,
            nonconvex,
            hull_gap,
            not_convex,
            body_mesh,
            volume: mp.volume,
            unit_inertia: mp.principal_moments,
            file_centroid: c,
            body_to_file,
            bounding_radius,
            curvature_factor,
        }
    }

    /// The shape with every length multiplied by `s` > 0 (its file frame scaled about the file
    /// origin): volume × s³, inertia per unit density × s⁵, the same principal axes and the
    /// same contact geometry, scaled.
    pub fn scaled(&self, s: Real) -> Self {
        let body_mesh = self.body_mesh.map(|v| v * s);
        MeshShape {
            nonconvex: self.nonconvex.as_ref().map(|n| Arc::new(n.scaled(s, &body_mesh))),
            body_mesh,
            volume: self.volume * s * s * s,
            unit_inertia: self.unit_inertia * s.powi(5),
            file_centroid: self.file_centroid * s,
            body_to_file: self.body_to_file,
            bounding_radius: self.bounding_radius * s,
            curvature_factor: self.curvature_factor,
            convex: self.convex.as_ref().map(|p| p.scaled(s)),
            hull_gap: self.hull_gap.as_ref().map(|g| g.scaled(s)),
            not_convex: self.not_convex.clone(),
        }
    }

    /// The shape as convex parts, as the region code reads it: a convex shape is its one part;
    /// `None` for a shape that is neither convex nor decomposed.
    pub fn parts_view(&self) -> Option<crate::geometry::nonconvex::View<'_>> {
        match (&self.convex, &self.nonconvex) {
            (Some(c), _) => Some(crate::geometry::nonconvex::View::convex(c)),
            (None, Some(n)) => Some(n.parts.view()),
            (None, None) => None,
        }
    }

    /// Radius of the sphere of equal volume.
    pub fn equivalent_radius(&self) -> Real {
        (3.0 * self.volume / (4.0 * std::f64::consts::PI)).cbrt()
    }

    /// Internal (body-frame) orientation from the file-frame orientation of the interface.
    pub fn body_orientation(&self, q_file: Quat) -> Quat {
        (q_file * self.body_to_file).normalize()
    }

    /// File-frame orientation of the interface from the internal one.
    pub fn file_orientation(&self, q_body: Quat) -> Quat {
        (q_body * self.body_to_file.inverse()).normalize()
    }
}

/// A particle shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere of this radius.
    Sphere {
        /// Radius [m].
        radius: Real,
    },
    /// A rigid solid bounded by a triangle mesh.
    Mesh(Arc<MeshShape>),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::tests::box_mesh;

    #[test]
    fn body_frame_is_principal_and_file_vertices_land_where_the_interface_says() {
        let file = box_mesh(1.0, 3.0, 2.0)
            .map(|v| Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.9) * v + Vec3::new(5.0, 1.0, -2.0));
        let s = MeshShape::new(&file, 4.0);
        // body frame: centroid at the origin, diagonal inertia with ascending moments
        let mp = mass_properties(&s.body_mesh);
        assert!(mp.centroid.length() < 1e-12);
        let off = mp.inertia.to_cols_array();
        assert!(off[1].abs() + off[2].abs() + off[5].abs() < 1e-12 * off[0].abs());
        assert!(
            (s.unit_inertia - Vec3::new(mp.inertia.x_axis.x, mp.inertia.y_axis.y, mp.inertia.z_axis.z)).length()
                < 1e-12
        );
        assert!((s.volume - 6.0).abs() < 1e-12);
        // a particle at x with file orientation q: file vertex v lands at x + R(q)(v − c)
        let q_file = Quat::from_axis_angle(Vec3::new(-0.4, 0.1, 0.7).normalize(), 2.1);
        let x = Vec3::new(0.3, 0.2, 0.1);
        let q_body = s.body_orientation(q_file);
        for (k, v) in file.vertices.iter().enumerate() {
            let via_body = x + q_body * s.body_mesh.vertices[k];
            let want = x + q_file * (*v - s.file_centroid);
            assert!((via_body - want).length() < 1e-12);
        }
        let back = s.file_orientation(q_body);
        assert!(back.dot(q_file).abs() > 1.0 - 1e-14);
        assert!((s.equivalent_radius() - (6.0 * 3.0 / (4.0 * std::f64::consts::PI)).cbrt()).abs() < 1e-14);
    }
}
