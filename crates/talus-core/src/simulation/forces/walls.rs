//! The wall part of stage 3: a particle against a plane (spheres by §7.1–7.3, mesh bodies by the
//! volumetric law) and a sphere against the triangles of a wall mesh (§7.4, with LIGGGHTS's
//! hand-over of history between coplanar triangles), each wall at its pose.

use super::{body, convex_of, curvature_of, nonconvex_of, parts_of, ForceCtx};
use crate::contact::regions::{self, RegionHist};
use crate::contact::volumetric::{self, BodyState};
use crate::contact::{hertz_mindlin, ContactOptions, History};
use crate::geometry::convex::ClipScratch;
use crate::geometry::sphere_trimesh::TriGeo;
use crate::geometry::{mesh_plane, mesh_triangle, nonconvex, sphere_plane, VolumeContact};
use crate::material::PairTable;
use crate::particles::Particles;
use crate::shape::{NonConvex, Shape};
use crate::wall::{MeshWall, Pose, Wall, PATCH};
use crate::{Real, Vec3};

impl ForceCtx<'_> {
    /// One wall entry: `Some((force, torque, δ))` in contact; `None` ends its history (§7.2).
    #[inline(always)]
    pub(super) fn wall(
        &self,
        i: usize,
        w: usize,
        hist: &mut History,
        regions: Option<&mut Vec<RegionHist>>,
        clip: &mut ClipScratch,
    ) -> Option<(Vec3, Vec3, Real)> {
        let p = self.p;
        let Wall::Plane {
            point,
            normal,
            material,
        } = &self.walls[w]
        else {
            return None; // mesh walls go through `mesh_wall`
        };
        let pose = &self.poses[w];
        let (point, normal) = (&pose.to_world(*point), &pose.turn(*normal));
        let r = if let (Some(regions), Some(nc)) = (regions, nonconvex_of(self.shapes, p, i)) {
            // a non-convex body: one contact per region behind the plane
            self.regions_wall(i, nc, (*point, *normal, pose), *material, regions, clip)
        } else if p.rigid[i] {
            mesh_wall(
                p,
                self.shapes,
                self.table,
                &self.opt,
                i,
                (*point, *normal, pose),
                *material,
                hist,
                clip,
                self.dt,
                self.update,
            )
        } else {
            // the plane's point under the centre moves with the wall
            let x = p.pos[i];
            let v_wall = pose.velocity_at(x - *normal * (x - *point).dot(*normal));
            sphere_plane::kinematics(
                p.pos[i],
                p.radius[i],
                p.mass[i],
                p.vel[i],
                p.omega[i],
                *point,
                *normal,
                v_wall,
            )
            .map(|(kin, roll)| {
                let par = self.table.get(p.material[i] as usize, *material as usize);
                let (f, t) = hertz_mindlin::wall_force(par, &self.opt, &kin, roll, hist, self.dt, self.update);
                (f, t, kin.delta)
            })
        };
        if r.is_none() {
            *hist = History::default();
        }
        r
    }

    /// Non-convex body `i` against the plane through `point` with unit `normal` (the solid
    /// behind it): one volumetric contact per connected region of the body behind the plane
    /// (`geometry::nonconvex::halfspace_regions`), each with its history handed over from the
    /// last evaluation's regions (`contact::regions`); forces and torques summed, the deepest
    /// δ°.
    fn regions_wall(
        &self,
        i: usize,
        nc: &NonConvex,
        (point, normal, pose): (Vec3, Vec3, &Pose),
        material: u32,
        regions: &mut Vec<RegionHist>,
        clip: &mut ClipScratch,
    ) -> Option<(Vec3, Vec3, Real)> {
        let p = self.p;
        let (x, q) = (p.pos[i], p.orient[i]);
        let found = if normal.dot(x - point) > nc.parts.hull.origin_radius * (1.0 + 1e-9) {
            Vec::new()
        } else {
            nonconvex::halfspace_regions(nc.parts.view(), q.inverse() * normal, normal.dot(point - x), clip)
        };
        let (mut f, mut t, mut deepest) = (Vec3::ZERO, Vec3::ZERO, 0.0 as Real);
        let touching = regions::evaluate(regions, found, self.update, |r, h| {
            let (fr, tr, d) = body_wall_force(
                p,
                self.shapes,
                self.table,
                &self.opt,
                i,
                &r.posed(x, q),
                (pose, material),
                h,
                self.dt,
                self.update,
            );
            f += fr;
            t += tr;
            deepest = deepest.max(d);
        });
        touching.then_some((f, t, deepest))
    }

    /// Sphere `i` against the listed triangles `features` of a wall mesh (ascending), with
    /// their histories and flags: `sink(k, (force, torque, δ))` for each triangle k in contact.
    /// LIGGGHTS's rules (docs/sphere-physics.md §7.4 step 4): a contact that was active keeps
    /// its history; a new one is skipped when a coplanar neighbour (sharing a corner) already
    /// made contact in this evaluation, and otherwise starts from the history of a coplanar
    /// neighbour that was in contact at the last evaluation (the last one listed), so that the
    /// shear carries over as the sphere crosses from triangle to triangle; a triangle out of
    /// contact ends its history, once every triangle has been seen.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn mesh_wall(
        &self,
        i: usize,
        mesh: &MeshWall,
        pose: &Pose,
        material: u32,
        (features, geo): (&[u32], &[TriGeo]),
        hist: &mut [History],
        active: &mut [bool],
        mut sink: impl FnMut(usize, (Vec3, Vec3, Real)),
    ) {
        let p = self.p;
        let r = p.radius[i];
        // the wall as built, the sphere where the wall's motion puts it
        let x = pose.to_reference(p.pos[i]);
        let n = features.len();
        if let ([f], [g]) = (features, geo) {
            if f & PATCH != 0 {
                // a whole flat patch, where only its plane can touch: the face contact of the
                // triangle under the sphere, the history kept as the sphere crosses triangles
                let q = g.plane_point(x);
                active[0] = (x - q).length() <= r;
                if active[0] {
                    sink(0, self.face_force(i, pose, material, x - q, g.plane().1, &mut hist[0]));
                } else {
                    hist[0] = History::default();
                }
                return;
            }
        }
        let mut was_buf = [false; 32];
        let heap;
        let was: &[bool] = if n <= was_buf.len() {
            was_buf[..n].copy_from_slice(active);
            &was_buf[..n]
        } else {
            heap = active.to_vec();
            &heap
        };
        let surf = &mesh.surface;
        for k in 0..n {
            let t = features[k] as usize;
            active[k] = false;
            // a triangle inside a flat region from the list's copy, others from the mesh
            let q = if geo[k].interior {
                geo[k].face_point(x)
            } else {
                surf.nearest(t, x).map(|(_, q)| q)
            };
            let Some(q) = q else {
                continue;
            };
            let dref = x - q;
            let s = dref.length();
            if s > r {
                continue;
            }
            if !was[k] {
                let flat = surf.coplanar_node_neighbours(t);
                let near = |m: usize| flat.binary_search(&features[m]).is_ok();
                if (0..k).any(|m| active[m] && near(m)) {
                    continue;
                }
                hist[k] = (0..n)
                    .rev()
                    .find(|&m| m != k && was[m] && near(m))
                    .map_or(History::default(), |m| hist[m]);
            }
            active[k] = true;
            sink(
                k,
                self.face_force(i, pose, material, dref, surf.normal[t], &mut hist[k]),
            );
        }
        for (h, _) in hist.iter_mut().zip(active.iter()).filter(|(_, a)| !**a) {
            *h = History::default();
        }
    }

    /// Sphere `i` touching a wall mesh's triangle of normal `nt` (either orientation) at the
    /// point `dref` away from its centre (the wall's frame): §7.4 with the wall at `pose`.
    #[inline]
    fn face_force(
        &self,
        i: usize,
        pose: &Pose,
        material: u32,
        dref: Vec3,
        nt: Vec3,
        hist: &mut History,
    ) -> (Vec3, Vec3, Real) {
        let p = self.p;
        // the face normal, towards the centre, for a centre on the surface
        let normal = pose.turn(if nt.dot(dref) < 0.0 { -nt } else { nt });
        let dvec = pose.turn(dref);
        let v_wall = pose.velocity_at(p.pos[i] - dvec);
        let s = dref.length();
        let (kin, roll) = sphere_plane::surface(p.radius[i], p.mass[i], p.vel[i], p.omega[i], s, dvec, normal, v_wall);
        let par = self.table.get(p.material[i] as usize, material as usize);
        let (f, tq) = hertz_mindlin::wall_force(par, &self.opt, &kin, roll, hist, self.dt, self.update);
        (f, tq, kin.delta)
    }

    /// Mesh body `i` against the listed flat patches `patches` (ascending, each named by its
    /// lowest triangle) of a wall mesh, with their histories and flags: one volumetric contact
    /// per patch, its pieces behind each of the patch's triangles summed
    /// (`geometry::mesh_triangle`), and `sink(k, (force, torque, δ°))` for each patch k in
    /// contact. A patch out of contact ends its history.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn body_mesh_wall(
        &self,
        i: usize,
        mesh: &MeshWall,
        pose: &Pose,
        material: u32,
        patches: &[u32],
        (hist, active): (&mut [History], &mut [bool]),
        regions: &mut [Vec<RegionHist>],
        clip: &mut ClipScratch,
        mut sink: impl FnMut(usize, (Vec3, Vec3, Real)),
    ) {
        let p = self.p;
        active.fill(false);
        // a non-convex body's parts, each clipped as a convex body would be, summed per patch
        let Some(parts) = parts_of(self.shapes, p, i) else {
            hist.fill(History::default());
            return;
        };
        // the wall as built, the body where the wall's motion puts it; every triangle whose
        // prism reaches the body's part behind its plane lies within the body's radius
        let x = p.pos[i];
        let surf = &mesh.surface;
        let origin_radius = parts.parts.iter().map(|a| a.origin_radius).fold(0.0, Real::max);
        let reach = origin_radius * (1.0 + 1e-9);
        let mut near = Vec::new();
        if !matches!(patches, [f] if f & PATCH != 0) {
            mesh.tree.within(pose.to_reference(x), reach, &mut near);
        }
        for (k, &patch) in patches.iter().enumerate() {
            if let (true, Some(nc), Some(reg)) =
                (patch & PATCH != 0, nonconvex_of(self.shapes, p, i), regions.get_mut(k))
            {
                // a non-convex body over the middle of a flat patch: the plane's contacts, one
                // per region, as on a plane wall
                let (corner, n) = surf.geo((patch & !PATCH) as usize).plane();
                let (point, n) = (pose.to_world(corner), pose.turn(n));
                let normal = if n.dot(x - point) < 0.0 { -n } else { n };
                match self.regions_wall(i, nc, (point, normal, pose), material, reg, clip) {
                    Some(c) => {
                        active[k] = true;
                        sink(k, c);
                    }
                    None => hist[k] = History::default(),
                }
                continue;
            }
            let g = if patch & PATCH != 0 {
                // only faces of this flat patch in reach (listed so at the rebuild: a body on a
                // finely meshed floor): the plane's contact, one clip however fine the mesh
                let (corner, n) = surf.geo((patch & !PATCH) as usize).plane();
                let (point, n) = (pose.to_world(corner), pose.turn(n));
                let normal = if n.dot(x - point) < 0.0 { -n } else { n };
                match parts.parts {
                    [a] => mesh_plane::contact(a, x, p.orient[i], point, normal, clip),
                    all => mesh_triangle::combine(
                        all.iter()
                            .filter_map(|a| mesh_plane::contact(a, x, p.orient[i], point, normal, clip))
                            .collect::<Vec<_>>(),
                    ),
                }
            } else {
                let pieces = near
                    .iter()
                    .filter(|&&t| mesh.patch[t as usize] == patch)
                    .flat_map(|&t| parts.parts.iter().map(move |a| (t, a)))
                    .filter_map(|(t, a)| {
                        let corners = surf.tris[t as usize].map(|c| pose.to_world(surf.nodes[c as usize]));
                        mesh_triangle::contact(a, x, p.orient[i], corners, pose.turn(surf.normal[t as usize]), clip)
                    });
                mesh_triangle::combine(pieces)
            };
            match g {
                Some(g) => {
                    active[k] = true;
                    let c = body_wall_force(
                        p,
                        self.shapes,
                        self.table,
                        &self.opt,
                        i,
                        &g,
                        (pose, material),
                        &mut hist[k],
                        self.dt,
                        self.update,
                    );
                    sink(k, c);
                }
                None => hist[k] = History::default(),
            }
        }
    }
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
    (point, normal, pose): (Vec3, Vec3, &Pose),
    material: u32,
    hist: &mut crate::contact::History,
    clip: &mut ClipScratch,
    dt: Real,
    update: bool,
) -> Option<(Vec3, Vec3, Real)> {
    let a = convex_of(shapes, p, i)?;
    // Most listed bodies are clear of the wall: a sphere about the centre of mass holding every
    // vertex says so without rotating anything (a margin above round-off, so the exact test
    // could only agree).
    if normal.dot(p.pos[i] - point) > a.origin_radius * (1.0 + 1e-9) {
        return None;
    }
    let g = mesh_plane::contact(a, p.pos[i], p.orient[i], point, normal, clip)?;
    Some(body_wall_force(
        p,
        shapes,
        table,
        opt,
        i,
        &g,
        (pose, material),
        hist,
        dt,
        update,
    ))
}

/// The volumetric law for mesh body `i` against a wall (at `pose`, of `material`) over the
/// overlap `g`: (force, torque, δ°).
#[allow(clippy::too_many_arguments)]
#[inline]
fn body_wall_force(
    p: &Particles,
    shapes: &[Shape],
    table: &PairTable,
    opt: &ContactOptions,
    i: usize,
    g: &VolumeContact,
    (pose, material): (&Pose, u32),
    hist: &mut History,
    dt: Real,
    update: bool,
) -> (Vec3, Vec3, Real) {
    let par = table.get(p.material[i] as usize, material as usize);
    let wall = BodyState {
        x: g.centre,
        v: pose.velocity_at(g.centre),
        w: pose.omega,
        m: Real::INFINITY,
    };
    let (f, delta) = volumetric::force(
        par,
        opt,
        g,
        &body(p, i),
        &wall,
        curvature_of(shapes, p, i),
        true,
        hist,
        dt,
        update,
    );
    (f.force, f.torque_i, delta)
}
