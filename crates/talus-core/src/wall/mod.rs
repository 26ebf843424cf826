//! Walls: fixed geometry with a material, never particles. Infinite planes, and triangle meshes
//! (LIGGGHTS's mesh walls, docs/sphere-physics.md §7.4: open or closed, touched from either
//! side, prepared once: normals, active edges and corners, coplanar neighbours, a bounding-box
//! tree).

pub mod motion;

pub use motion::{Motion, Pose, WallMotion};

use crate::geometry::sphere_trimesh::SurfaceMesh;
use crate::mesh::TriMesh;
use crate::neighbor::tri_tree::TriTree;
use crate::{Real, Vec3};
use std::sync::Arc;

/// A wall.
#[derive(Clone, Debug)]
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
    /// A triangle mesh (shared, it is never copied per step).
    Mesh {
        /// The prepared surface.
        mesh: Arc<MeshWall>,
        /// Material index.
        material: u32,
    },
}

impl PartialEq for Wall {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (
                Wall::Plane {
                    point: p,
                    normal: n,
                    material: m,
                },
                Wall::Plane {
                    point: q,
                    normal: o,
                    material: l,
                },
            ) => (p, n, m) == (q, o, l),
            (Wall::Mesh { mesh: a, material: m }, Wall::Mesh { mesh: b, material: l }) => {
                m == l
                    && (Arc::ptr_eq(a, b) || (a.surface.nodes == b.surface.nodes && a.surface.tris == b.surface.tris))
            }
            _ => false,
        }
    }
}

/// In a sphere's wall-list feature: the entry is the whole flat patch named by the rest (see
/// [`MeshWall::flat_patch`]), not one triangle.
pub const PATCH: u32 = 1 << 31;

/// How far (as a vector) two triangle normals of one plane may differ by rounding alone: a
/// normalised cross product can be an ulp or two off in each component.
pub const NORMAL_ROUNDING: Real = 8.0 * Real::EPSILON;

/// A wall mesh prepared for sphere contacts.
#[derive(Clone, Debug)]
pub struct MeshWall {
    /// Normals, neighbours, active features (`geometry::sphere_trimesh`).
    pub surface: SurfaceMesh,
    /// Which triangles come near a point.
    pub tree: TriTree,
    /// Each triangle's flat patch (the triangles joined to it across coplanar edges), named by
    /// its lowest triangle: mesh particles make one contact per patch they touch.
    pub patch: Vec<u32>,
}

impl MeshWall {
    /// Prepares `mesh` with coplanarity `curvature` (a cosine, `sphere_trimesh::CURVATURE` by
    /// default) and LIGGGHTS's classification precision.
    /// The triangles are stored in the order of a bounding-box tree's leaves, so that the
    /// triangles near one particle lie together in memory (the mesh's own order, often that of
    /// a CAD export, can scatter them); triangles without area go last.
    pub fn new(mesh: &TriMesh, curvature: Real) -> Self {
        let area = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            (b - a).cross(c - a) != Vec3::ZERO
        };
        let first = TriTree::new(&mesh.vertices, &mesh.triangles, |t| !area(&mesh.triangles[t]));
        let mut triangles: Vec<[u32; 3]> = first.leaf_order().iter().map(|&t| mesh.triangles[t as usize]).collect();
        triangles.extend(mesh.triangles.iter().filter(|t| !area(t)));
        let sorted = TriMesh {
            vertices: mesh.vertices.clone(),
            triangles,
        };
        let surface = SurfaceMesh::new(&sorted, curvature, crate::geometry::sphere_trimesh::PRECISION);
        let tree = TriTree::new(&surface.nodes, &surface.tris, |t| surface.degenerate(t));
        let patch = patches(&surface);
        MeshWall { surface, tree, patch }
    }

    /// The flat patch a sphere at `x` may list as one plane-like entry, given the candidates
    /// `near` for its `reach`: when every triangle within `reach` lies in one patch, with no
    /// active edge or corner within `reach`, with the normal of the patch's own triangle (to
    /// [`NORMAL_ROUNDING`]) and its corners in that triangle's plane (to 1e-12 of their distance from
    /// it), the sphere can only touch faces of that plane before the next rebuild, and
    /// LIGGGHTS's triangles with their history hand-over amount to one contact with the plane.
    pub fn flat_patch(&self, near: &[u32], x: Vec3, reach: Real) -> Option<u32> {
        let s = &self.surface;
        // the patch under the sphere
        let under = *near.iter().find(|&&t| s.geo(t as usize).face_point(x).is_some())?;
        let patch = self.patch[under as usize];
        let (n, a) = (s.normal[patch as usize], s.nodes[s.tris[patch as usize][0] as usize]);
        let flat = |t: usize| {
            (s.geo(t).interior || s.features_beyond(t, x, reach))
                && self.patch[t] == patch
                && (s.normal[t] - n).length_squared() <= NORMAL_ROUNDING * NORMAL_ROUNDING
                && s.tris[t].iter().all(|&c| {
                    let v = s.nodes[c as usize];
                    n.dot(v - a).abs() <= 1e-12 * (v - a).length()
                })
        };
        // a triangle off the plane only matters within reach
        near.iter()
            .all(|&t| flat(t as usize) || s.distance_squared(t as usize, x) > reach * reach)
            .then_some(patch)
    }

    /// How far the deepest of `points` lies behind the surface as seen from `centre`: over the
    /// triangles within `reach` of `centre`, the distance to a triangle's plane of each point
    /// on the plane's other side whose foot lies in the triangle (0 when none does).
    pub fn depth_behind(&self, centre: Vec3, reach: Real, points: &[Vec3]) -> Real {
        let mut near = Vec::new();
        self.tree.within(centre, reach, &mut near);
        let mut depth: Real = 0.0;
        for &t in &near {
            let (t, n) = (t as usize, self.surface.normal[t as usize]);
            let a = self.surface.nodes[self.surface.tris[t][0] as usize];
            let s = n.dot(centre - a);
            for &v in points {
                let h = n.dot(v - a);
                if h * s < 0.0 && self.surface.distance_squared(t, v) <= h * h * (1.0 + 1e-12) {
                    depth = depth.max(h.abs());
                }
            }
        }
        depth
    }

    /// The distance from `x` to the nearest point of the surface (infinite without triangles).
    pub fn distance(&self, x: Vec3) -> Real {
        self.tree
            .nearest(x, |t| self.surface.distance_squared(t, x))
            .map_or(Real::INFINITY, |(d2, _)| d2.sqrt())
    }
}

/// The flat patch of each triangle: the lowest triangle joined to it through coplanar edges
/// (union–find, each root the lowest index of its set).
fn patches(surface: &SurfaceMesh) -> Vec<u32> {
    let mut root: Vec<u32> = (0..surface.tris.len() as u32).collect();
    fn find(root: &mut [u32], mut t: u32) -> u32 {
        while root[t as usize] != t {
            let up = root[root[t as usize] as usize];
            root[t as usize] = up;
            t = up;
        }
        t
    }
    for t in 0..surface.tris.len() {
        for k in 0..3 {
            let o = surface.neighbour[t][k];
            if surface.coplanar[t][k] && o != u32::MAX {
                let (a, b) = (find(&mut root, t as u32), find(&mut root, o));
                let (lo, hi) = (a.min(b), a.max(b));
                root[hi as usize] = lo;
            }
        }
    }
    (0..surface.tris.len() as u32).map(|t| find(&mut root, t)).collect()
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

    /// A mesh wall with coplanarity `curvature` (a cosine).
    pub fn mesh(mesh: &TriMesh, curvature: Real, material: u32) -> Self {
        Wall::Mesh {
            mesh: Arc::new(MeshWall::new(mesh, curvature)),
            material,
        }
    }

    /// Material index.
    pub fn material(&self) -> u32 {
        match self {
            Wall::Plane { material, .. } | Wall::Mesh { material, .. } => *material,
        }
    }

    /// Whether `feature` names a part of this wall (0 for a plane, a triangle of a mesh).
    pub fn has_feature(&self, feature: u32) -> bool {
        match self {
            Wall::Plane { .. } => feature == 0,
            Wall::Mesh { mesh, .. } => ((feature & !PATCH) as usize) < mesh.surface.tris.len(),
        }
    }

    /// The distance from `x` to `feature` of the wall at `pose` and the unit direction from
    /// the wall to `x` (a plane: its signed distance and normal; a mesh triangle: its nearest
    /// active point, `None` when that is an inactive edge or corner or `x` lies on it).
    pub fn feature_distance(&self, pose: &Pose, feature: u32, x: Vec3) -> Option<(Real, Vec3)> {
        let x = pose.to_reference(x);
        let (d, n) = match self {
            Wall::Plane { point, normal, .. } => ((x - *point).dot(*normal), *normal),
            Wall::Mesh { mesh, .. } if feature & PATCH != 0 => {
                let (a, n) = mesh.surface.geo((feature & !PATCH) as usize).plane();
                let d = n.dot(x - a);
                if d == 0.0 {
                    return None;
                }
                (d.abs(), n * d.signum())
            }
            Wall::Mesh { mesh, .. } => {
                let (_, q) = mesh.surface.nearest(feature as usize, x)?;
                let d = (x - q).length();
                if d == 0.0 {
                    return None;
                }
                (d, (x - q) / d)
            }
        };
        Some((d, pose.turn(n)))
    }

    /// Where the wall's torque is reported, at `pose`: the axis point of a rotation; else the
    /// plane's point, or the centre of the mesh's bounding box, carried with the wall.
    pub fn load_point(&self, motion: Option<&WallMotion>, pose: &Pose) -> Vec3 {
        if let Some(WallMotion {
            motion: Motion::Rotate { origin, .. },
            ..
        }) = motion
        {
            return *origin;
        }
        let p = match self {
            Wall::Plane { point, .. } => *point,
            Wall::Mesh { mesh, .. } => mesh.tree.bounds().map_or(Vec3::ZERO, |(lo, hi)| 0.5 * (lo + hi)),
        };
        pose.to_world(p)
    }

    /// The largest distance of the wall's corners from the axis through `origin` along unit
    /// `axis` (0 for a plane, which has none).
    pub fn reach_from_axis(&self, origin: Vec3, axis: Vec3) -> Real {
        match self {
            Wall::Plane { .. } => 0.0,
            Wall::Mesh { mesh, .. } => mesh
                .surface
                .nodes
                .iter()
                .map(|v| (*v - origin).reject_from_normalized(axis).length())
                .fold(0.0, Real::max),
        }
    }

    /// Distance from the wall surface to a point: signed for a plane (positive on the particle
    /// side), the distance to the nearest triangle for a mesh (touched from either side).
    #[inline]
    pub fn signed_distance(&self, x: Vec3) -> Real {
        match self {
            Wall::Plane { point, normal, .. } => (x - *point).dot(*normal),
            Wall::Mesh { mesh, .. } => mesh.distance(x),
        }
    }
}
