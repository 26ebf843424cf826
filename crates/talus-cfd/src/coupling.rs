//! The coupled run behind the C interface, in safe Rust: a Talus scene whose mesh bodies are
//! projected on the flow solver's mesh through their solid fraction λ (exact for convex bodies,
//! `talus_core::fv`), the solver's loads frozen on the bodies over the DEM sub-steps of one
//! flow step (docs/cfd-coupling.md; the C functions: docs/interface.md). Spheres stand in λ for a
//! volume-matched icosphere.

use std::path::Path;
use talus_core::fv::PolyMesh;
use talus_core::geometry::convex::{ClipScratch, ConvexPolyhedron};
use talus_core::shape::Shape;
use talus_core::{Simulation, Vec3};

/// One (cell, body) pair of the overlap list: the body's solid fraction of the cell, the solid
/// volume and its centroid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Cell index in the solver's mesh.
    pub cell: u32,
    /// Body index (bodies in ascending id order).
    pub body: u32,
    /// λ, the body's share of the cell's volume.
    pub lambda: f64,
    /// Solid volume λ V_c [m³].
    pub volume: f64,
    /// Centroid of the solid part of the cell.
    pub centroid: Vec3,
}

/// The solver's mesh and a uniform grid of its cell centres for finding the cells near a body.
struct Mesh {
    poly: PolyMesh,
    /// Grid: origin, bin size, bins per axis, `start[b]..start[b+1]` indexes `cells`.
    origin: Vec3,
    bin: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    cells: Vec<u32>,
    /// The largest distance from a cell's centre to one of its points.
    cell_reach: f64,
}

impl Mesh {
    fn new(poly: PolyMesh) -> Result<Self, String> {
        let n = poly.n_cells();
        let centres = poly.cell_centres().to_vec();
        let cell_reach = poly.cell_reaches().iter().copied().fold(0.0, f64::max);
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for c in &centres {
            lo = lo.min(*c);
            hi = hi.max(*c);
        }
        if n == 0 || !lo.is_finite() || !hi.is_finite() {
            return Err("the mesh has no cells, or a cell centre is not finite".into());
        }
        // about one cell per bin, at most 2^24 bins
        let extent = (hi - lo).max(Vec3::splat(f64::MIN_POSITIVE));
        let mut bin = (extent.x * extent.y * extent.z / n as f64)
            .cbrt()
            .max(cell_reach * 1e-3);
        let dims = loop {
            let along = |e: f64| ((e / bin).floor() as usize).saturating_add(1);
            let d = [along(extent.x), along(extent.y), along(extent.z)];
            if (d[0] as f64) * (d[1] as f64) * (d[2] as f64) <= (1u64 << 24) as f64 {
                break d;
            }
            bin *= 2.0;
        };
        let key = |c: Vec3| {
            let k = ((c - lo) / bin).floor();
            let at = |v: f64, d: usize| (v.max(0.0) as usize).min(d - 1);
            (at(k.z, dims[2]) * dims[1] + at(k.y, dims[1])) * dims[0] + at(k.x, dims[0])
        };
        let nbin = dims[0] * dims[1] * dims[2];
        let mut start = vec![0u32; nbin + 1];
        for c in &centres {
            start[key(*c) + 1] += 1;
        }
        for b in 0..nbin {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut cells = vec![0u32; n];
        for (i, c) in centres.iter().enumerate() {
            let b = key(*c);
            cells[fill[b] as usize] = i as u32;
            fill[b] += 1;
        }
        Ok(Mesh {
            poly,
            origin: lo,
            bin,
            dims,
            start,
            cells,
            cell_reach,
        })
    }

    /// The cells whose centre lies within `r` (plus a cell's reach) of `x`, ascending.
    fn cells_near(&self, x: Vec3, r: f64) -> Vec<u32> {
        let r = r + self.cell_reach;
        let lo = ((x - Vec3::splat(r) - self.origin) / self.bin).floor();
        let hi = ((x + Vec3::splat(r) - self.origin) / self.bin).floor();
        let span = |l: f64, h: f64, d: usize| {
            let l = l.max(0.0).min(d as f64) as usize;
            let h = (h.max(-1.0) + 1.0).min(d as f64) as usize;
            l..h
        };
        let mut out = Vec::new();
        for z in span(lo.z, hi.z, self.dims[2]) {
            for y in span(lo.y, hi.y, self.dims[1]) {
                let row = (z * self.dims[1] + y) * self.dims[0];
                for xb in span(lo.x, hi.x, self.dims[0]) {
                    let b = row + xb;
                    out.extend_from_slice(&self.cells[self.start[b] as usize..self.start[b + 1] as usize]);
                }
            }
        }
        out.sort_unstable();
        out
    }
}

/// A coupled run.
pub struct Coupling {
    sim: Simulation,
    /// The bodies' particle ids, ascending (the C interface's body order).
    ids: Vec<u64>,
    mesh: Option<Mesh>,
    overlaps: Vec<Overlap>,
    scratch: ClipScratch,
    /// The polytope standing for a sphere of each radius (keyed by the radius's bits).
    spheres: Vec<(u64, ConvexPolyhedron)>,
    /// Forcing targets until the next `advance`: each body's trial velocity and spin
    /// ([`Coupling::set_trial`]); `None`: the bodies' own.
    trial: Option<Vec<[Vec3; 2]>>,
    /// The relaxed trial iteration's state within a step ([`Coupling::set_trial_relaxed`]): per
    /// body the last residual (velocity, spin × radius) and relaxation factor; empty at the
    /// step's first call.
    aitken: Vec<([f64; 6], f64)>,
    /// The forcing's offset [m] ([`Coupling::set_forcing_offset`]), with the inflated polytopes
    /// of the spheres (by radius bits) and of the mesh shapes (by shape index).
    offset: f64,
    inflated_spheres: Vec<(u64, ConvexPolyhedron)>,
    inflated_shapes: Vec<(u32, ConvexPolyhedron)>,
    /// The scene's file, its text and shape names (for the run's output), and the output
    /// once opened ([`Coupling::open_output`]).
    scene_path: std::path::PathBuf,
    scene_text: String,
    shape_names: Vec<String>,
    wall_names: Vec<String>,
    output: Option<(talus_io::output::Output, talus_io::output::RunInfo, std::time::Instant)>,
}

/// A body's true surface, posed.
enum Surface<'a> {
    Sphere {
        x: Vec3,
        r: f64,
    },
    Polytope {
        x: Vec3,
        q: talus_core::Quat,
        c: &'a ConvexPolyhedron,
    },
}

impl Surface<'_> {
    fn contains(&self, y: Vec3) -> bool {
        match self {
            Surface::Sphere { x, r } => (y - *x).length_squared() < r * r,
            Surface::Polytope { x, q, c } => {
                let b = q.inverse() * (y - *x);
                c.faces.iter().all(|f| f.normal.dot(b) < f.offset)
            }
        }
    }

    /// The distance t ≥ 0 along the ray o + t d (d a unit vector) at which it enters the body
    /// (0 when o is inside), or `None` when it misses.
    fn entry(&self, o: Vec3, d: Vec3) -> Option<f64> {
        match self {
            Surface::Sphere { x, r } => {
                // |o - x + t d|² = r²
                let m = o - *x;
                let b = m.dot(d);
                let c = m.length_squared() - r * r;
                if c < 0.0 {
                    return Some(0.0);
                }
                let disc = b * b - c;
                if disc < 0.0 || b > 0.0 {
                    return None;
                }
                Some(-b - disc.sqrt())
            }
            Surface::Polytope { x, q, c } => {
                // the ray clipped by every face's half-space n · y ≤ offset
                let qi = q.inverse();
                let (y0, e) = (qi * (o - *x), qi * d);
                let (mut enter, mut leave) = (0.0_f64, f64::INFINITY);
                for f in &c.faces {
                    let (h, s) = (f.offset - f.normal.dot(y0), f.normal.dot(e));
                    if s == 0.0 {
                        if h < 0.0 {
                            return None;
                        }
                    } else if s < 0.0 {
                        enter = enter.max(h / s);
                    } else {
                        leave = leave.min(h / s);
                    }
                }
                (enter <= leave).then_some(enter)
            }
        }
    }
}

/// Subdivisions of the icosahedron that stands for a sphere in λ: 1280 faces, edges of 0.09 R.
pub const SPHERE_SUBDIVISIONS: u32 = 3;

/// The polytope that stands for a sphere of radius `r` in λ: the icosphere of
/// [`SPHERE_SUBDIVISIONS`] scaled to the sphere's volume (so Σ λ V is the sphere's volume to
/// round-off, and buoyancy and forcing see the same volume), centred on its centre.
pub fn sphere_polytope(r: f64) -> Result<ConvexPolyhedron, String> {
    let unit = talus_core::mesh::primitives::icosphere(SPHERE_SUBDIVISIONS, 1.0);
    let v = talus_core::mesh::mass::mass_properties(&unit).volume;
    let f = r * (4.0 / 3.0 * std::f64::consts::PI / v).cbrt();
    let scaled = talus_core::mesh::TriMesh {
        vertices: unit.vertices.iter().map(|x| *x * f).collect(),
        triangles: unit.triangles,
    };
    ConvexPolyhedron::from_mesh(&scaled)
}

impl Coupling {
    /// A coupled run of the scene at `path` (a Talus scene TOML; `sets` as `--set`). Its
    /// particles must be spheres (projected through [`sphere_polytope`]) or convex mesh bodies,
    /// and it may not insert particles while it runs.
    pub fn from_scene(path: &Path, sets: &[String]) -> Result<Self, String> {
        let ls = talus_io::scene::load(path, sets).map_err(|e| e.to_string())?;
        let built = talus_io::build::build(&ls)
            .map_err(|e| e.0.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("; "))?;
        let shape_names = built.shape_names.clone();
        let wall_names: Vec<String> = ls.scene.walls.keys().cloned().collect();
        let scene_text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut sim = built.sim;
        if !sim.streams().is_empty() {
            return Err("a coupled scene may not have streams (bodies are fixed in number)".into());
        }
        let p = sim.particles();
        let mut spheres: Vec<(u64, ConvexPolyhedron)> = Vec::new();
        for i in 0..p.len() {
            if !p.rigid[i] {
                let r = p.radius[i];
                if !spheres.iter().any(|(bits, _)| *bits == r.to_bits()) {
                    spheres.push((r.to_bits(), sphere_polytope(r)?));
                }
                continue;
            }
            let convex = matches!(sim.shapes().get(p.shape[i] as usize), Some(Shape::Mesh(m)) if m.convex.is_some());
            if !convex {
                return Err(format!(
                    "particle {} is not convex: coupled scenes take spheres and convex mesh bodies",
                    p.id[i]
                ));
            }
        }
        let mut ids = p.id.clone();
        ids.sort_unstable();
        sim.setup();
        Ok(Coupling {
            sim,
            ids,
            mesh: None,
            overlaps: Vec::new(),
            scratch: ClipScratch::default(),
            spheres,
            trial: None,
            aitken: Vec::new(),
            offset: 0.0,
            inflated_spheres: Vec::new(),
            inflated_shapes: Vec::new(),
            scene_path: path.to_path_buf(),
            scene_text,
            shape_names,
            wall_names,
            output: None,
        })
    }

    /// The simulation (read only).
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.ids.len()
    }

    /// Replaces the solver's mesh: OpenFOAM's lists (points, faces as a CSR of point labels,
    /// owner per face, neighbour per internal face).
    pub fn set_mesh(
        &mut self,
        points: &[f64],
        face_offsets: &[i32],
        face_points: &[i32],
        owner: &[i32],
        neighbour: &[i32],
    ) -> Result<(), String> {
        if points.len() % 3 != 0 {
            return Err(format!("{} point coordinates: not a multiple of 3", points.len()));
        }
        let pts: Vec<Vec3> = points.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let label = |v: i32, what: &str| u32::try_from(v).map_err(|_| format!("negative {what} label {v}"));
        if face_offsets.is_empty() || face_offsets[0] != 0 {
            return Err("face offsets must start at 0 (one more offset than faces)".into());
        }
        let mut faces = Vec::with_capacity(face_offsets.len() - 1);
        for w in face_offsets.windows(2) {
            let (a, b) = (
                label(w[0], "face offset")? as usize,
                label(w[1], "face offset")? as usize,
            );
            if b < a || b > face_points.len() {
                return Err(format!(
                    "face offsets {a}..{b} do not fit {} face points",
                    face_points.len()
                ));
            }
            faces.push(
                face_points[a..b]
                    .iter()
                    .map(|&v| label(v, "point"))
                    .collect::<Result<Vec<u32>, String>>()?,
            );
        }
        let owner = owner
            .iter()
            .map(|&v| label(v, "owner"))
            .collect::<Result<Vec<u32>, String>>()?;
        let neighbour = neighbour
            .iter()
            .map(|&v| label(v, "neighbour"))
            .collect::<Result<Vec<u32>, String>>()?;
        let poly = PolyMesh::new(pts, faces, owner, neighbour)?;
        self.mesh = Some(Mesh::new(poly)?);
        self.overlaps.clear();
        Ok(())
    }

    /// Number of cells of the mesh (0 before `set_mesh`).
    pub fn cell_count(&self) -> usize {
        self.mesh.as_ref().map_or(0, |m| m.poly.n_cells())
    }

    /// The storage index of each body, in body order.
    fn indices(&self) -> Vec<usize> {
        let p = self.sim.particles();
        let mut by_id: Vec<(u64, usize)> = (0..p.len()).map(|i| (p.id[i], i)).collect();
        by_id.sort_unstable();
        // the bodies are all the particles, and their ids are sorted the same way
        by_id.into_iter().map(|(_, i)| i).collect()
    }

    /// The overlap list of the bodies where they are now, body by body, cells ascending.
    /// Makes `begin_step` project the bodies inflated by `delta` ≥ 0 [m] (0: the bodies as
    /// they are, the default): a sphere of radius r as one of r + δ, a mesh body scaled about
    /// its centre of mass so that its nearest face moves out by δ (every face of a body whose
    /// faces are equidistant from its centre, such as a cube or an icosahedron, moves by δ).
    /// A solver whose forcing makes a covered cell the λ-weighted blend of the body's and the
    /// fluid's velocity sees the body's no-slip surface about 0.2 cells inside the true one;
    /// projecting it inflated by that much puts it back (docs/cfd-coupling.md). Σ λ V is then
    /// the inflated bodies' volume; `body_volumes` stays the true one.
    pub fn set_forcing_offset(&mut self, delta: f64) -> Result<(), String> {
        if !(delta.is_finite() && delta >= 0.0) {
            return Err(format!("the forcing offset {delta} m must be finite and at least 0"));
        }
        self.offset = delta;
        self.inflated_spheres.clear();
        self.inflated_shapes.clear();
        if delta == 0.0 {
            return Ok(());
        }
        for (bits, _) in &self.spheres {
            self.inflated_spheres
                .push((*bits, sphere_polytope(f64::from_bits(*bits) + delta)?));
        }
        for (k, shape) in self.sim.shapes().iter().enumerate() {
            if let Shape::Mesh(m) = shape {
                if let Some(c) = &m.convex {
                    let inradius = c.faces.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
                    if inradius.is_nan() || inradius <= 0.0 {
                        return Err(format!("shape {k}: its centre of mass is not inside every face"));
                    }
                    self.inflated_shapes.push((k as u32, c.scaled(1.0 + delta / inradius)));
                }
            }
        }
        Ok(())
    }

    pub fn begin_step(&mut self) -> Result<(), String> {
        let mesh = self.mesh.as_ref().ok_or("no mesh: call set_mesh first")?;
        let idx = self.indices();
        let p = self.sim.particles();
        let mut out = Vec::new();
        for (b, &i) in idx.iter().enumerate() {
            let (convex, q) = if p.rigid[i] {
                let Some(Shape::Mesh(shape)) = self.sim.shapes().get(p.shape[i] as usize) else {
                    return Err(format!("body {} has no mesh shape", p.id[i]));
                };
                let c = shape
                    .convex
                    .as_ref()
                    .ok_or_else(|| format!("body {} is not convex", p.id[i]))?;
                let c = match self.inflated_shapes.iter().find(|(k, _)| *k == p.shape[i]) {
                    Some((_, inflated)) => inflated,
                    None => c,
                };
                (c, p.orient[i])
            } else {
                let bits = p.radius[i].to_bits();
                let table = if self.offset > 0.0 {
                    &self.inflated_spheres
                } else {
                    &self.spheres
                };
                let c = table
                    .iter()
                    .find(|(r, _)| *r == bits)
                    .map(|(_, c)| c)
                    .ok_or_else(|| format!("sphere {} has a radius the run did not start with", p.id[i]))?;
                (c, talus_core::Quat::IDENTITY)
            };
            let x = p.pos[i];
            let near = mesh.cells_near(q * convex.centre + x, convex.bounding_radius);
            for f in mesh.poly.solid_fractions(convex, (q, x), near, &mut self.scratch)? {
                out.push(Overlap {
                    cell: f.cell,
                    body: b as u32,
                    lambda: f.lambda,
                    volume: f.volume,
                    centroid: f.centroid,
                });
            }
        }
        self.overlaps = out;
        Ok(())
    }

    /// The overlap list of the last `begin_step`.
    pub fn overlaps(&self) -> &[Overlap] {
        &self.overlaps
    }

    /// λ summed over the bodies in every cell (0 where none is), from the last `begin_step`.
    pub fn fill_lambda(&self, out: &mut [f64]) -> Result<(), String> {
        if out.len() != self.cell_count() {
            return Err(format!(
                "lambda buffer of {} for {} cells",
                out.len(),
                self.cell_count()
            ));
        }
        out.fill(0.0);
        for o in &self.overlaps {
            out[o.cell as usize] += o.lambda;
        }
        Ok(())
    }

    /// Per body, this rank's share of Σ λ f V_c and Σ (x_s − x_b) × λ f V_c (f: a force per unit
    /// volume per cell, three components each; x_s the solid centroid): six numbers per body.
    pub fn partial_loads(&self, f: &[f64], out: &mut [f64]) -> Result<(), String> {
        let n = self.cell_count();
        if f.len() != 3 * n || out.len() != 6 * self.ids.len() {
            return Err(format!(
                "field of {} values for {n} cells (3 each), output of {} for {} bodies (6 each)",
                f.len(),
                out.len(),
                self.ids.len()
            ));
        }
        out.fill(0.0);
        let p = self.sim.particles();
        let x: Vec<Vec3> = self.indices().into_iter().map(|i| p.pos[i]).collect();
        for o in &self.overlaps {
            let c = o.cell as usize;
            let force = Vec3::new(f[3 * c], f[3 * c + 1], f[3 * c + 2]) * o.volume;
            let torque = (o.centroid - x[o.body as usize]).cross(force);
            let b = 6 * o.body as usize;
            for k in 0..3 {
                out[b + k] += force[k];
                out[b + 3 + k] += torque[k];
            }
        }
        Ok(())
    }

    /// The bodies' rigid velocity in every cell they cover, λ-weighted: Σ_b λ_b (v_b + ω_b ×
    /// (x_s − x_b)) with x_s the solid centroid in the cell (three values per cell; zero where
    /// no body is), from the last `begin_step`.
    pub fn body_velocity(&self, out: &mut [f64]) -> Result<(), String> {
        let n = self.cell_count();
        if out.len() != 3 * n {
            return Err(format!("velocity buffer of {} for {n} cells (3 each)", out.len()));
        }
        out.fill(0.0);
        let states = self.targets();
        for o in &self.overlaps {
            let [x, v, w] = states[o.body as usize];
            let u = (v + w.cross(o.centroid - x)) * o.lambda;
            let c = 3 * o.cell as usize;
            for k in 0..3 {
                out[c + k] += u[k];
            }
        }
        Ok(())
    }

    /// The direct-forcing update of the immersed boundary: in every cell a body covers,
    /// f += α λ (U_b − U) / Δt, with U_b the body's rigid velocity at the solid centroid
    /// (three values per cell for `u` and `f`).
    pub fn update_forcing(&self, u: &[f64], f: &mut [f64], alpha: f64, dt: f64) -> Result<(), String> {
        let n = self.cell_count();
        if u.len() != 3 * n || f.len() != 3 * n {
            return Err(format!(
                "fields of {} and {} values for {n} cells (3 each)",
                u.len(),
                f.len()
            ));
        }
        if !(alpha.is_finite() && dt.is_finite() && dt > 0.0) {
            return Err(format!("alpha = {alpha} and dt = {dt} must be finite, dt positive"));
        }
        let states = self.targets();
        for o in &self.overlaps {
            let [x, v, w] = states[o.body as usize];
            let ub = v + w.cross(o.centroid - x);
            let c = 3 * o.cell as usize;
            for k in 0..3 {
                f[c + k] += alpha * o.lambda * (ub[k] - u[c + k]) / dt;
            }
        }
        Ok(())
    }

    /// Each body's position with the velocity and spin the forcing aims at: the trial ones
    /// when set, else the body's own.
    fn targets(&self) -> Vec<[Vec3; 3]> {
        let mut s = self.body_states();
        if let Some(t) = &self.trial {
            for (b, [v, w]) in t.iter().enumerate() {
                s[b][1] = *v;
                s[b][2] = *w;
            }
        }
        s
    }

    /// Sets each body's forcing target to the velocity and spin it would reach over `dt` under
    /// the fluid's load `loads` (6 per body, as for [`Coupling::set_loads`]) and the forces of
    /// the DEM's last evaluation (contacts, gravity): v + dt F/m and, with the world inertia
    /// I = R diag(I_b) Rᵀ, I⁻¹ (L + dt T) (spheres: ω + dt T / I). The outer correctors of a
    /// step call this with their latest load, which iterates the body equation of Kempe &
    /// Fröhlich (2012) within the step (docs/cfd-coupling.md); `advance` clears the targets.
    /// Fixed bodies keep their own velocity. Returns the largest change of a target speed
    /// (|Δv| + |Δω| × bounding radius) from the previous targets, for the solver's report.
    pub fn set_trial(&mut self, loads: &[f64], dt: f64) -> Result<f64, String> {
        if loads.len() != 6 * self.ids.len() {
            return Err(format!(
                "{} load values for {} bodies (6 each)",
                loads.len(),
                self.ids.len()
            ));
        }
        if !(dt.is_finite() && dt > 0.0) || loads.iter().any(|x| !x.is_finite()) {
            return Err(format!("dt = {dt} must be positive and the loads finite"));
        }
        let before = self.targets();
        let radius = self.body_radii();
        let idx = self.indices();
        let p = self.sim.particles();
        let mut out = Vec::with_capacity(idx.len());
        let mut change: f64 = 0.0;
        for (b, &i) in idx.iter().enumerate() {
            let l = &loads[6 * b..6 * b + 6];
            let (fl, tl) = (Vec3::new(l[0], l[1], l[2]), Vec3::new(l[3], l[4], l[5]));
            let (v, w) = if p.fixed[i] {
                (p.vel[i], p.omega[i])
            } else {
                let f = p.force[i] - p.ext_force[i] + fl;
                let t = p.torque[i] - p.ext_torque[i] + tl;
                let v = p.vel[i] + dt / p.mass[i] * f;
                let w = if p.rigid[i] {
                    let q = p.orient[i];
                    let l_new = p.angmom[i] + dt * t;
                    q * ((q.inverse() * l_new) / p.inertia[i])
                } else {
                    p.omega[i] + dt * t / p.inertia[i].x
                };
                (v, w)
            };
            change = change.max((v - before[b][1]).length() + (w - before[b][2]).length() * radius[b]);
            out.push([v, w]);
        }
        self.trial = Some(out);
        Ok(change)
    }

    /// [`Coupling::set_trial`] under-relaxed: the new target is u + ω (G − u), u the previous
    /// target and G what `set_trial` gives, with ω = `omega0` at a step's first call and then
    /// Aitken's factor from the last two residuals r = G − u of each body (Küttler & Wall
    /// 2008), ω = −ω' r'·(r − r') / |r − r'|², kept within [0.02, 2]. The fixed point is the
    /// same; the iteration converges where the loads respond to the target more strongly than
    /// the body's mass resists (a forcing whose loads carry a large numerical added mass, as the
    /// sharp forcing's do on coarse grids: docs/cfd-coupling.md). Returns the largest change of
    /// a target, as `set_trial`.
    pub fn set_trial_relaxed(&mut self, loads: &[f64], dt: f64, omega0: f64) -> Result<f64, String> {
        if !(omega0 > 0.0 && omega0 <= 1.0) {
            return Err(format!("the first relaxation factor {omega0} must lie in (0, 1]"));
        }
        let before = self.targets();
        self.set_trial(loads, dt)?;
        let g = self.trial.take().unwrap_or_default();
        let radius = self.body_radii();
        let first = self.aitken.len() != g.len();
        let mut out = Vec::with_capacity(g.len());
        let mut state = Vec::with_capacity(g.len());
        let mut change: f64 = 0.0;
        for (b, [gv, gw]) in g.iter().enumerate() {
            let (u, w) = (before[b][1], before[b][2]);
            let (dv, dw) = (*gv - u, (*gw - w) * radius[b]);
            let r = [dv.x, dv.y, dv.z, dw.x, dw.y, dw.z];
            let omega = if first {
                omega0
            } else {
                let (rp, wp) = self.aitken[b];
                let d: Vec<f64> = (0..6).map(|k| r[k] - rp[k]).collect();
                let dd: f64 = d.iter().map(|x| x * x).sum();
                let rd: f64 = (0..6).map(|k| rp[k] * d[k]).sum();
                if dd > 0.0 {
                    (-wp * rd / dd).clamp(0.02, 2.0)
                } else {
                    wp
                }
            };
            let (v, s) = (u + (*gv - u) * omega, w + (*gw - w) * omega);
            change = change.max((v - u).length() + (s - w).length() * radius[b]);
            out.push([v, s]);
            state.push((r, omega));
        }
        self.trial = Some(out);
        self.aitken = state;
        Ok(change)
    }

    /// Each body's radius for comparing spins with velocities: a sphere's, a mesh body's
    /// bounding radius.
    fn body_radii(&self) -> Vec<f64> {
        let p = self.sim.particles();
        self.indices()
            .into_iter()
            .map(|i| {
                p.radius[i].max(match self.sim.shapes().get(p.shape[i] as usize) {
                    Some(Shape::Mesh(m)) => m.bounding_radius,
                    _ => 0.0,
                })
            })
            .collect()
    }

    /// The forcing targets (velocity, spin) per body: the trial ones when set, else the
    /// bodies' own.
    pub fn trial_states(&self) -> Vec<[Vec3; 2]> {
        self.targets().into_iter().map(|[_, v, w]| [v, w]).collect()
    }

    /// Sets the fluid's force and torque on each body (six numbers per body), held until the
    /// next call.
    pub fn set_loads(&mut self, loads: &[f64]) -> Result<(), String> {
        if loads.len() != 6 * self.ids.len() {
            return Err(format!(
                "{} load values for {} bodies (6 each)",
                loads.len(),
                self.ids.len()
            ));
        }
        for (b, &id) in self.ids.iter().enumerate() {
            let l = &loads[6 * b..6 * b + 6];
            self.sim
                .set_external_load(id, Vec3::new(l[0], l[1], l[2]), Vec3::new(l[3], l[4], l[5]))
                .map_err(|e| format!("body {id}: {e}"))?;
        }
        Ok(())
    }

    /// Advances the DEM over one flow step `dt`: dt / dt_DEM sub-steps (an integer, to 1e-9),
    /// the loads frozen.
    pub fn advance(&mut self, dt: f64) -> Result<u64, String> {
        let dt_dem = self.sim.config().dt;
        let n = dt / dt_dem;
        if !(dt.is_finite() && dt > 0.0) || (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
            return Err(format!(
                "the flow step {dt} s must be a positive whole multiple of the DEM step {dt_dem} s"
            ));
        }
        let n = n.round() as u64;
        self.trial = None;
        self.aitken.clear();
        self.sim.advance(n);
        if let Some(why) = self.sim.instability() {
            return Err(format!("the DEM became unstable: {why:?}"));
        }
        Ok(n)
    }

    /// The bodies' true surfaces where they are now (not inflated by the forcing offset): a
    /// sphere exactly, a mesh body as its convex polytope; body order.
    fn surfaces(&self) -> Result<Vec<Surface<'_>>, String> {
        let p = self.sim.particles();
        self.indices()
            .into_iter()
            .map(|i| {
                if !p.rigid[i] {
                    return Ok(Surface::Sphere {
                        x: p.pos[i],
                        r: p.radius[i],
                    });
                }
                match self.sim.shapes().get(p.shape[i] as usize) {
                    Some(Shape::Mesh(m)) => match &m.convex {
                        Some(c) => Ok(Surface::Polytope {
                            x: p.pos[i],
                            q: p.orient[i],
                            c,
                        }),
                        None => Err(format!("body {} is not convex", p.id[i])),
                    },
                    _ => Err(format!("body {} has no mesh shape", p.id[i])),
                }
            })
            .collect()
    }

    /// For each point (xyz in `points`), the index of the body whose true surface contains it,
    /// or −1 (the sharp forcing's solid cells: docs/cfd-coupling.md, "The sharp forcing").
    pub fn inside(&self, points: &[f64], out: &mut [i32]) -> Result<(), String> {
        if points.len() != 3 * out.len() {
            return Err(format!(
                "{} coordinates for {} points (3 each)",
                points.len(),
                out.len()
            ));
        }
        let surfaces = self.surfaces()?;
        for (k, o) in out.iter_mut().enumerate() {
            let y = Vec3::new(points[3 * k], points[3 * k + 1], points[3 * k + 2]);
            if !y.is_finite() {
                return Err(format!("point {k} is not finite"));
            }
            *o = surfaces.iter().position(|s| s.contains(y)).map_or(-1, |b| b as i32);
        }
        Ok(())
    }

    /// For each ray (origin and unit direction, xyz each), the distance along it at which it
    /// first enters a body's true surface, if within `max_t`, and that body's index; else
    /// `max_t` and −1. A ray that starts inside a body enters it at 0.
    pub fn ray_entry(
        &self,
        origins: &[f64],
        dirs: &[f64],
        max_t: f64,
        t: &mut [f64],
        body: &mut [i32],
    ) -> Result<(), String> {
        let n = t.len();
        if origins.len() != 3 * n || dirs.len() != 3 * n || body.len() != n {
            return Err(format!(
                "{} origin and {} direction coordinates, {} bodies for {n} rays (3, 3, 1 each)",
                origins.len(),
                dirs.len(),
                body.len()
            ));
        }
        if !(max_t.is_finite() && max_t >= 0.0) {
            return Err(format!("the largest distance {max_t} must be finite and at least 0"));
        }
        let surfaces = self.surfaces()?;
        for k in 0..n {
            let o = Vec3::new(origins[3 * k], origins[3 * k + 1], origins[3 * k + 2]);
            let d = Vec3::new(dirs[3 * k], dirs[3 * k + 1], dirs[3 * k + 2]);
            if !o.is_finite() || !d.is_finite() || (d.length() - 1.0).abs() > 1e-9 {
                return Err(format!(
                    "ray {k}: the origin must be finite and the direction a unit vector"
                ));
            }
            let (mut best, mut hit) = (max_t, -1);
            for (b, s) in surfaces.iter().enumerate() {
                if let Some(e) = s.entry(o, d) {
                    if e <= best && (hit < 0 || e < best) {
                        best = e;
                        hit = b as i32;
                    }
                }
            }
            t[k] = best;
            body[k] = hit;
        }
        Ok(())
    }

    /// Each body's centre of mass, velocity and angular velocity (world), in body order.
    pub fn body_states(&self) -> Vec<[Vec3; 3]> {
        let p = self.sim.particles();
        self.indices()
            .into_iter()
            .map(|i| [p.pos[i], p.vel[i], p.omega[i]])
            .collect()
    }

    /// Each body's volume (exact for its mesh) and mass, in body order.
    pub fn body_volumes_and_masses(&self) -> Vec<(f64, f64)> {
        let p = self.sim.particles();
        self.indices()
            .into_iter()
            .map(|i| match self.sim.shapes().get(p.shape[i] as usize) {
                Some(Shape::Mesh(m)) if p.rigid[i] => (m.volume, p.mass[i]),
                _ => (4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3), p.mass[i]),
            })
            .collect()
    }

    /// Opens the DEM's output in `dir` as `talus run` writes it (`summary.json`, `scene.toml`,
    /// `stats.csv`, `walls.csv` (scenes with walls), `vtk/` with the particles and the mesh
    /// bodies' surfaces; `final.csv` at
    /// [`Coupling::finish_output`]); an existing Talus run directory there is cleared first.
    pub fn open_output(&mut self, dir: &Path) -> Result<(), String> {
        use talus_io::output::{Output, RunInfo, RunStatus};
        talus_io::rundir::prepare(dir, std::slice::from_ref(&self.scene_path), "the coupled run's output")
            .map_err(|e| e.to_string())?;
        let info = RunInfo {
            wall_seconds: 0.0,
            threads: 1,
            status: RunStatus::Running,
            message: None,
            output_seconds: 0.0,
            planned_steps: 0,
            resumed_from: None,
            last_checkpoint: None,
            stream_names: Vec::new(),
        };
        let out = Output::create(dir, &self.scene_text, &self.sim, &self.shape_names, None, true, &info)
            .and_then(|o| o.with_wall_loads(&self.wall_names, None))
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        self.output = Some((out, info, std::time::Instant::now()));
        Ok(())
    }

    /// Writes a snapshot of the bodies now (a `stats.csv` row and the VTK files).
    pub fn snapshot(&mut self) -> Result<(), String> {
        let (out, _, _) = self.output.as_mut().ok_or("no output: call open_output first")?;
        out.snapshot(&self.sim).map_err(|e| e.to_string())
    }

    /// Ends the output: `final.csv` and `summary.json` (status completed).
    pub fn finish_output(&mut self) -> Result<(), String> {
        let (mut out, mut info, start) = self.output.take().ok_or("no output: call open_output first")?;
        info.status = talus_io::output::RunStatus::Completed;
        info.wall_seconds = start.elapsed().as_secs_f64();
        info.planned_steps = self.sim.step;
        out.finish(&self.sim, &info).map_err(|e| e.to_string())
    }

    /// Body `b`'s id in the scene.
    pub fn body_id(&self, b: usize) -> Option<u64> {
        self.ids.get(b).copied()
    }

    /// A 64-bit FNV-1a hash of the step and of every body's id, position, velocity and angular
    /// momentum bits: replicated runs on several ranks compare it.
    pub fn checksum(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for byte in x.to_le_bytes() {
                h ^= byte as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        eat(self.sim.step);
        let p = self.sim.particles();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        for i in order {
            eat(p.id[i]);
            for v in [p.pos[i], p.vel[i], p.angmom[i]] {
                for c in v.to_array() {
                    eat(c.to_bits());
                }
            }
        }
        h
    }
}
