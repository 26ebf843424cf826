//! Turns a parsed scene into a ready [`Simulation`], checking everything a run depends on:
//! values in range, names that exist, files that parse, particles that do not overlap and sit
//! inside the domain, and a time step below the Rayleigh limit. All problems found are
//! reported together.

use crate::csv;
use crate::error::{InputError, InputErrors};
use crate::scene::{GroupSec, LoadedScene, RegionSec, ShapeSec, WallSec};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;
use std::sync::Arc;
use talus_core::contact::{ContactOptions, MeshModel};
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::math::Aabb;
use talus_core::pack::{self, Region};
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::shape::{MeshShape, Shape};
use talus_core::timestep::rayleigh_time;
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

/// Initial overlaps beyond this fraction of the smaller radius are input errors.
pub const OVERLAP_TOLERANCE: f64 = 0.01;
/// A mesh body's deepest vertex behind a wall, beyond this fraction of its volume-equivalent
/// radius, is an input error.
pub const MESH_WALL_TOLERANCE: f64 = 0.1;
/// A time step above this fraction of the Rayleigh time draws a warning.
pub const RAYLEIGH_WARN: f64 = 0.2;

/// A scene made ready to run.
#[derive(Debug)]
pub struct Built {
    /// The simulation at step 0.
    pub sim: Simulation,
    /// Shape names, indexed by `Particles::shape`.
    pub shape_names: Vec<String>,
    /// Steps to run: round(end_time / dt).
    pub nsteps: u64,
    /// Non-fatal remarks (printed by `talus check` and `talus run`).
    pub warnings: Vec<String>,
    /// The Rayleigh time of the smallest, softest particle [s].
    pub rayleigh_time: f64,
    /// The neighbour skin used [m].
    pub skin: f64,
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

fn finite3(a: &[f64; 3]) -> bool {
    a.iter().all(|x| x.is_finite())
}

/// Builds the simulation, or returns every input error found.
pub fn build(ls: &LoadedScene) -> Result<Built, InputErrors> {
    let s = &ls.scene;
    let f: &Path = &ls.path;
    let mut errs: Vec<InputError> = Vec::new();
    let mut warnings = Vec::new();
    macro_rules! e {
        ($key:expr, $msg:expr, $hint:expr $(,)?) => {
            errs.push(scene_error(f, $key, $msg, $hint))
        };
    }

    // [simulation]
    let sim = &s.simulation;
    if !(sim.dt > 0.0 && sim.dt.is_finite()) {
        e!(
            "simulation.dt",
            format!("time step {} must be positive", sim.dt),
            "set dt to a positive value such as 1e-6",
        );
    }
    if !(sim.end_time >= 0.0 && sim.end_time.is_finite()) {
        e!(
            "simulation.end_time",
            format!("end time {} must be >= 0", sim.end_time),
            "set end_time in seconds",
        );
    }
    if !finite3(&sim.gravity) {
        e!(
            "simulation.gravity",
            "gravity must be finite".into(),
            "give three finite numbers, e.g. [0.0, -9.81, 0.0]",
        );
    }
    let domain = s.domain.as_ref().and_then(|d| {
        if finite3(&d.min) && finite3(&d.max) && (0..3).all(|k| d.min[k] < d.max[k]) {
            Some(Aabb {
                min: v3(d.min),
                max: v3(d.max),
            })
        } else {
            e!(
                "domain",
                "min must be below max on every axis".into(),
                "give domain.min and domain.max as finite [x, y, z] with min < max",
            );
            None
        }
    });
    if let Some(sk) = s.neighbor.skin {
        if !(sk > 0.0 && sk.is_finite()) {
            e!(
                "neighbor.skin",
                format!("skin {sk} must be positive"),
                "a skin of 10–20 % of the particle diameter is typical",
            );
        }
    }

    // [materials]
    let mat_names: Vec<&String> = s.materials.keys().collect();
    let mut materials = Vec::new();
    for (name, m) in &s.materials {
        let key = |k: &str| format!("materials.{name}.{k}");
        if !(m.density > 0.0 && m.density.is_finite()) {
            e!(
                &key("density"),
                format!("density {} must be positive", m.density),
                "give the density in kg/m3, e.g. 2650.0",
            );
        }
        if m.youngs_modulus.is_nan() || m.youngs_modulus <= 0.0 {
            e!(
                &key("youngs_modulus"),
                format!("Young's modulus {} must be positive", m.youngs_modulus),
                "give the modulus in Pa, e.g. 5e8 (inf makes a rigid wall material)",
            );
        }
        if !(0.0..=0.5).contains(&m.poisson_ratio) {
            e!(
                &key("poisson_ratio"),
                format!("Poisson ratio {} is outside [0, 0.5]", m.poisson_ratio),
                "use a value between 0 and 0.5, e.g. 0.3",
            );
        }
        materials.push(Material {
            name: name.clone(),
            density: m.density,
            youngs_modulus: m.youngs_modulus,
            poisson_ratio: m.poisson_ratio,
        });
    }
    let mat_index = |name: &str| mat_names.iter().position(|n| n.as_str() == name);

    // [interactions]
    let mut pair_coeff: BTreeMap<(usize, usize), (String, Interaction)> = BTreeMap::new();
    let mut default: Option<Interaction> = None;
    for (name, it) in &s.interactions {
        let key = |k: &str| format!("interactions.{name}.{k}");
        if !(it.restitution > 0.0 && it.restitution <= 1.0) {
            e!(
                &key("restitution"),
                format!("restitution {} is outside (0, 1]", it.restitution),
                "use a value above 0 and at most 1 (1: elastic)",
            );
        }
        if !(it.friction >= 0.0 && it.friction.is_finite()) {
            e!(
                &key("friction"),
                format!("friction {} must be >= 0", it.friction),
                "use a finite value >= 0",
            );
        }
        if !(it.rolling_friction >= 0.0 && it.rolling_friction.is_finite()) {
            e!(
                &key("rolling_friction"),
                format!("rolling friction {} must be >= 0", it.rolling_friction),
                "use a finite value >= 0 (0: none)",
            );
        }
        let coeff = Interaction {
            restitution: it.restitution,
            friction: it.friction,
            rolling_friction: it.rolling_friction,
        };
        match (&it.pair, name.as_str()) {
            (None, "default") => default = Some(coeff),
            (None, _) => e!(
                &key("pair"),
                "missing the two material names".into(),
                "add pair = [\"a\", \"b\"], or name the table [interactions.default]",
            ),
            (Some([a, b]), _) => match (mat_index(a), mat_index(b)) {
                (Some(ia), Some(ib)) => {
                    let k = (ia.min(ib), ia.max(ib));
                    if let Some((other, _)) = pair_coeff.insert(k, (name.clone(), coeff)) {
                        e!(
                            &key("pair"),
                            format!("the pair ({a}, {b}) is also given by [interactions.{other}]"),
                            "keep one entry per material pair",
                        );
                    }
                }
                _ => {
                    let missing = if mat_index(a).is_none() { a } else { b };
                    e!(
                        &key("pair"),
                        format!("unknown material '{missing}'"),
                        &format!("define [materials.{missing}] or use one of: {}", list(&mat_names)),
                    );
                }
            },
        }
    }

    // [contact]
    if s.contact.sphere_model != "hertz_mindlin" {
        e!(
            "contact.sphere_model",
            format!("unknown sphere model '{}'", s.contact.sphere_model),
            "the available model is \"hertz_mindlin\"",
        );
    }
    if !["volumetric", "volumetric_hertz"].contains(&s.contact.mesh_model.as_str()) {
        e!(
            "contact.mesh_model",
            format!("unknown mesh model '{}'", s.contact.mesh_model),
            "use \"volumetric\" or \"volumetric_hertz\"",
        );
    }

    // [shapes]
    let shape_names: Vec<String> = s.shapes.keys().cloned().collect();
    let mut shapes: Vec<Shape> = Vec::new();
    for (name, sh) in &s.shapes {
        match sh {
            ShapeSec::Sphere { diameter } => {
                if !(*diameter > 0.0 && diameter.is_finite()) {
                    e!(
                        &format!("shapes.{name}.diameter"),
                        format!("diameter {diameter} must be positive"),
                        "give the diameter in m",
                    );
                }
                shapes.push(Shape::Sphere { radius: 0.5 * diameter });
            }
            ShapeSec::Mesh {
                file,
                scale,
                curvature_factor,
            } => {
                let key = |k: &str| format!("shapes.{name}.{k}");
                if !(*scale > 0.0 && scale.is_finite()) {
                    e!(
                        &key("scale"),
                        format!("scale {scale} must be positive"),
                        "e.g. scale = 0.001 for a file in mm"
                    );
                    shapes.push(Shape::Sphere { radius: f64::NAN });
                    continue;
                }
                if !(*curvature_factor > 0.0 && curvature_factor.is_finite()) {
                    e!(
                        &key("curvature_factor"),
                        format!("curvature factor {curvature_factor} must be positive"),
                        "C_l of eq. 7: 4 for flat faces, 0.55 for spheres",
                    );
                }
                match load_mesh_shape(&ls.resolve(file), *scale, *curvature_factor) {
                    Ok((shape, warns)) => {
                        for w in warns {
                            warnings.push(format!("shape '{name}' ({}): {w}", file.display()));
                        }
                        shapes.push(Shape::Mesh(Arc::new(shape)));
                    }
                    Err(err) => {
                        errs.push(err);
                        shapes.push(Shape::Sphere { radius: f64::NAN });
                    }
                }
            }
        }
    }
    let shape_index = |name: &str| shape_names.iter().position(|n| n == name);

    // [walls]
    let mut walls = Vec::new();
    let mut wall_names = Vec::new();
    for (name, w) in &s.walls {
        match w {
            WallSec::Plane {
                point,
                normal,
                material,
            } => {
                let nv = v3(*normal);
                let ok_geom = finite3(point) && finite3(normal) && nv.length() > 0.0;
                if !ok_geom {
                    e!(
                        &format!("walls.{name}.normal"),
                        "the plane needs a finite point and a non-zero normal".into(),
                        "e.g. point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0]",
                    );
                }
                match mat_index(material) {
                    Some(m) if ok_geom => {
                        walls.push(Wall::plane(v3(*point), nv, m as u32));
                        wall_names.push(name.clone());
                    }
                    Some(_) => {}
                    None => e!(
                        &format!("walls.{name}.material"),
                        format!("unknown material '{material}'"),
                        &format!("define [materials.{material}] or use one of: {}", list(&mat_names)),
                    ),
                }
            }
            WallSec::Mesh { .. } => e!(
                &format!("walls.{name}.kind"),
                "STL mesh walls are not supported by this version of Talus yet".into(),
                "use kind = \"plane\" walls for now",
            ),
        }
    }

    // [particles]: file groups first (their ids are given), then packs in file order.
    struct Pending {
        group: String,
        init: ParticleInit,
        /// Mass and principal inertia of a rigid (mesh) body; `None` for spheres.
        rigid: Option<(f64, Vec3)>,
    }
    // mass and principal moments of a mesh body of shape `si` and material `mi`
    let rigid_of = |si: usize, mi: usize| match &shapes[si] {
        Shape::Mesh(m) => Some((materials[mi].density * m.volume, materials[mi].density * m.unit_inertia)),
        Shape::Sphere { .. } => None,
    };
    let mut parts: Vec<Pending> = Vec::new();
    let group_order: Vec<&String> = {
        let mut names: Vec<&String> = s.particles.keys().collect();
        names.sort_by_key(|n| {
            ls.order
                .iter()
                .position(|o| o == &format!("particles.{n}"))
                .unwrap_or(usize::MAX)
        });
        names
    };
    let group_refs = |name: &str, shape: &str, material: &str, errs: &mut Vec<InputError>| -> Option<(usize, usize)> {
        let si = shape_index(shape);
        let mi = mat_index(material);
        if si.is_none() {
            errs.push(InputError::new(
                f,
                format!("particles.{name}.shape"),
                format!("unknown shape '{shape}'"),
                format!(
                    "define [shapes.{shape}] or use one of: {}",
                    list(&shape_names.iter().collect::<Vec<_>>())
                ),
            ));
        }
        match mi {
            None => errs.push(InputError::new(
                f,
                format!("particles.{name}.material"),
                format!("unknown material '{material}'"),
                format!("define [materials.{material}] or use one of: {}", list(&mat_names)),
            )),
            Some(m) if materials[m].youngs_modulus.is_infinite() => errs.push(InputError::new(
                f,
                format!("particles.{name}.material"),
                format!("material '{material}' is rigid (infinite modulus)"),
                "rigid materials are for walls; give particles a finite youngs_modulus",
            )),
            _ => {}
        }
        Some((si?, mi?))
    };
    for &gname in &group_order {
        if let GroupSec::File { file, shape, material } = &s.particles[gname] {
            let Some((si, mi)) = group_refs(gname, shape, material, &mut errs) else {
                continue;
            };
            let path = ls.resolve(file);
            match csv::read(&path) {
                Err(err) => errs.push(err),
                Ok(rows) => {
                    for r in rows {
                        if let Some(sh) = &r.shape {
                            if sh != shape {
                                errs.push(InputError::new(
                                    &path,
                                    format!("line {}", r.line),
                                    format!("row has shape '{sh}' but group '{gname}' has shape '{shape}'"),
                                    "split the file by shape, or drop the shape column",
                                ));
                                continue;
                            }
                        }
                        let q_file = r
                            .quat
                            .map(|q| Quat::from_xyzw(q[1], q[2], q[3], q[0]))
                            .unwrap_or(Quat::IDENTITY);
                        let (radius, orient) = match &shapes[si] {
                            Shape::Sphere { radius } => (r.diameter.map_or(*radius, |d| 0.5 * d), Quat::IDENTITY),
                            Shape::Mesh(m) => {
                                // a Talus final.csv carries the volume-equivalent radius: accept it
                                let same =
                                    |d: f64| (0.5 * d - m.equivalent_radius()).abs() <= 1e-9 * m.equivalent_radius();
                                if r.diameter.is_some_and(|d| !same(d)) {
                                    errs.push(InputError::new(
                                        &path,
                                        format!("line {}", r.line),
                                        format!("the diameter or radius differs from the size of mesh shape '{shape}'"),
                                        "sizes of mesh particles come from the shape's STL and scale: drop the column (a final.csv's volume-equivalent radius is accepted)",
                                    ));
                                    continue;
                                }
                                (m.bounding_radius, m.body_orientation(q_file))
                            }
                        };
                        parts.push(Pending {
                            group: gname.clone(),
                            rigid: rigid_of(si, mi),
                            init: ParticleInit {
                                id: r.id,
                                pos: v3(r.pos),
                                vel: v3(r.vel),
                                omega: v3(r.omega),
                                orient,
                                radius,
                                density: materials[mi].density,
                                material: mi as u32,
                                shape: si as u32,
                                fixed: r.fixed,
                            },
                        });
                    }
                }
            }
        }
    }
    // duplicate ids across groups
    {
        let mut seen: BTreeMap<u64, &str> = BTreeMap::new();
        for p in &parts {
            if let Some(g) = seen.insert(p.init.id, &p.group) {
                errs.push(InputError::new(
                    f,
                    format!("particles.{}", p.group),
                    format!("particle id {} is also used in group '{g}'", p.init.id),
                    "ids must be unique across all particle groups",
                ));
            }
        }
    }
    let mut next_id = parts.iter().map(|p| p.init.id).max().map_or(1, |m| m + 1);
    for &gname in &group_order {
        if let GroupSec::Pack {
            region,
            count,
            shape,
            material,
            seed,
            velocity,
            random_orientation,
        } = &s.particles[gname]
        {
            let Some((si, mi)) = group_refs(gname, shape, material, &mut errs) else {
                continue;
            };
            let key = format!("particles.{gname}.region");
            let region = match region {
                RegionSec::Box { min, max } => {
                    if !(finite3(min) && finite3(max) && (0..3).all(|k| min[k] < max[k])) {
                        errs.push(InputError::new(
                            f,
                            key,
                            "box min must be below max on every axis",
                            "give finite min and max corners",
                        ));
                        continue;
                    }
                    Region::Box {
                        min: v3(*min),
                        max: v3(*max),
                    }
                }
                RegionSec::Cylinder {
                    base,
                    axis,
                    radius,
                    height,
                } => {
                    if !(finite3(base) && finite3(axis) && v3(*axis).length() > 0.0 && *radius > 0.0 && *height > 0.0) {
                        errs.push(InputError::new(
                            f,
                            key,
                            "the cylinder needs a finite base, a non-zero axis and positive radius and height",
                            "e.g. { cylinder = { base = [0, 0, 0], axis = [0, 1, 0], radius = 0.1, height = 0.5 } }",
                        ));
                        continue;
                    }
                    Region::Cylinder {
                        base: v3(*base),
                        axis: v3(*axis),
                        radius: *radius,
                        height: *height,
                    }
                }
            };
            if !finite3(velocity) {
                errs.push(InputError::new(
                    f,
                    format!("particles.{gname}.velocity"),
                    "velocity must be finite",
                    "give three finite numbers",
                ));
                continue;
            }
            let r = match &shapes[si] {
                Shape::Sphere { radius } => *radius,
                Shape::Mesh(m) => m.bounding_radius,
            };
            if r.is_nan() || r <= 0.0 {
                continue;
            }
            // orientations from their own stream, so that they do not change the positions
            let mut orng = Rng::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
            let existing: Vec<(Vec3, f64)> = parts.iter().map(|p| (p.init.pos, p.init.radius)).collect();
            match pack::pack(&region, *count, r, *seed, &existing, &walls) {
                Err(pe) => errs.push(InputError::new(
                    f,
                    format!("particles.{gname}"),
                    format!("placed only {} of {} particles: {}", pe.placed, pe.requested, pe.reason),
                    "enlarge the region, lower the count, or use a file group",
                )),
                Ok(pts) => {
                    for c in pts {
                        let orient = match &shapes[si] {
                            Shape::Mesh(m) => {
                                let q_file = if *random_orientation {
                                    random_quat(&mut orng)
                                } else {
                                    Quat::IDENTITY
                                };
                                m.body_orientation(q_file)
                            }
                            Shape::Sphere { .. } => Quat::IDENTITY,
                        };
                        parts.push(Pending {
                            group: gname.clone(),
                            rigid: rigid_of(si, mi),
                            init: ParticleInit {
                                id: next_id,
                                pos: c,
                                vel: v3(*velocity),
                                omega: Vec3::ZERO,
                                orient,
                                radius: r,
                                density: materials[mi].density,
                                material: mi as u32,
                                shape: si as u32,
                                fixed: false,
                            },
                        });
                        next_id += 1;
                    }
                }
            }
        }
    }

    // every material pair that can meet needs coefficients
    let used: HashSet<u32> = parts.iter().map(|p| p.init.material).collect();
    let wall_mats: HashSet<u32> = walls.iter().map(|w| w.material()).collect();
    let mut missing = Vec::new();
    for &a in &used {
        for &b in used.iter().chain(wall_mats.iter()) {
            let k = ((a.min(b)) as usize, (a.max(b)) as usize);
            if default.is_none() && !pair_coeff.contains_key(&k) && !missing.contains(&k) {
                missing.push(k);
            }
        }
    }
    missing.sort_unstable();
    for (a, b) in missing {
        errs.push(InputError::new(
            f,
            "interactions",
            format!(
                "no coefficients for the material pair ({}, {})",
                mat_names[a], mat_names[b]
            ),
            format!(
                "add [interactions.default] or an [interactions.NAME] table with pair = [\"{}\", \"{}\"]",
                mat_names[a], mat_names[b]
            ),
        ));
    }

    // [output]
    let o = &s.output;
    if let Some(ev) = o.every {
        if !(ev > 0.0 && ev.is_finite()) {
            errs.push(InputError::new(
                f,
                "output.every",
                format!("snapshot interval {ev} must be positive"),
                "give the interval in seconds",
            ));
        }
    }
    if o.checkpoint_every.is_some() {
        errs.push(InputError::new(
            f,
            "output.checkpoint_every",
            "checkpoints are not supported by this version of Talus yet",
            "remove checkpoint_every",
        ));
    }
    if let Some(t) = &o.trace {
        if t.every_steps == 0 {
            errs.push(InputError::new(
                f,
                "output.trace.every_steps",
                "must be at least 1",
                "e.g. every_steps = 10",
            ));
        }
        let ids: HashSet<u64> = parts.iter().map(|p| p.init.id).collect();
        for id in &t.ids {
            if !ids.contains(id) {
                errs.push(InputError::new(
                    f,
                    "output.trace.ids",
                    format!("no particle has id {id}"),
                    "trace ids must be particle ids of the scene",
                ));
            }
        }
    }
    if !errs.is_empty() {
        return Err(InputErrors(errs));
    }

    // geometry checks on the assembled particles
    let mut particles = Particles::default();
    for p in &parts {
        match p.rigid {
            Some((mass, inertia)) => particles.push_rigid(&p.init, mass, inertia),
            None => particles.push(&p.init),
        }
    }
    // the mesh contact model needs convex shapes, and sphere–mesh contacts are not modelled
    let mut used_shapes: Vec<u32> = parts.iter().map(|p| p.init.shape).collect();
    used_shapes.sort_unstable();
    used_shapes.dedup();
    let has_spheres = parts.iter().any(|p| p.rigid.is_none());
    let has_meshes = parts.iter().any(|p| p.rigid.is_some());
    for &si in &used_shapes {
        if let Shape::Mesh(m) = &shapes[si as usize] {
            if m.convex.is_none() {
                errs.push(InputError::new(
                    f,
                    format!("shapes.{}", shape_names[si as usize]),
                    format!(
                        "shape '{}' is not convex: the volumetric contact model supports convex shapes only",
                        shape_names[si as usize]
                    ),
                    "use a convex mesh (e.g. its convex hull); contacts of non-convex particles are planned",
                ));
            }
        }
    }
    if has_spheres && has_meshes {
        errs.push(InputError::new(
            f,
            "particles",
            "the scene mixes sphere and mesh particles: sphere–mesh contacts are not modelled",
            "model the spheres as mesh particles too (e.g. shapes/polyhedron.stl, a 320-face sphere, with curvature_factor = 0.55), or split the scene",
        ));
    }
    for p in &parts {
        if let Some(d) = &domain {
            if !d.contains(p.init.pos) {
                errs.push(InputError::new(
                    f,
                    format!("particles.{}", p.group),
                    format!(
                        "particle {} at {:?} is outside the domain",
                        p.init.id,
                        p.init.pos.to_array()
                    ),
                    "move it inside [domain] or enlarge the domain",
                ));
            }
        }
        // depth of the deepest point behind each wall, and the size it is compared with: spheres
        // by their radius (1 %); mesh bodies by their deepest vertex against 10 % of their
        // volume-equivalent radius (settled mesh contacts overlap a few per cent by design)
        let (mesh, size, tol) = match &shapes[p.init.shape as usize] {
            Shape::Mesh(m) if p.rigid.is_some() => (Some(m), m.equivalent_radius(), MESH_WALL_TOLERANCE),
            _ => (None, p.init.radius, OVERLAP_TOLERANCE),
        };
        for (w, wall) in walls.iter().enumerate() {
            let d = match mesh {
                Some(m) => m
                    .body_mesh
                    .vertices
                    .iter()
                    .map(|v| -wall.signed_distance(p.init.pos + p.init.orient * *v))
                    .fold(f64::NEG_INFINITY, f64::max),
                None => p.init.radius - wall.signed_distance(p.init.pos),
            };
            if d > tol * size {
                errs.push(InputError::new(
                    f,
                    format!("particles.{}", p.group),
                    format!(
                        "particle {} overlaps wall '{}' by {:.3e} m ({:.1} % of its radius)",
                        p.init.id,
                        wall_names[w],
                        d,
                        100.0 * d / size
                    ),
                    "place particles on the side the wall normal points to, without overlap",
                ));
            }
        }
    }
    let dmax = parts.iter().map(|p| 2.0 * p.init.radius).fold(0.0, f64::max);
    let skin = s.neighbor.skin.unwrap_or(if dmax > 0.0 { 0.15 * dmax } else { 1e-3 });
    let mut sim_obj = Simulation::new(
        SimConfig {
            dt: sim.dt,
            gravity: v3(sim.gravity),
            skin,
            domain,
            contact: ContactOptions {
                limit_force: s.contact.limit_force,
                tangential_damping: s.contact.tangential_damping,
                mesh_model: if s.contact.mesh_model == "volumetric_hertz" {
                    MeshModel::VolumetricHertz
                } else {
                    MeshModel::Volumetric
                },
            },
            sort_every: s.neighbor.sort_every,
        },
        materials.clone(),
        PairTable::new(&materials, |a, b| {
            pair_coeff.get(&(a, b)).map(|x| x.1).or(default).unwrap_or(Interaction {
                restitution: 1.0,
                friction: 0.0,
                rolling_friction: 0.0,
            })
        }),
        particles,
        walls,
    );
    sim_obj.shapes = shapes;
    let overlaps = sim_obj.initial_overlaps(OVERLAP_TOLERANCE);
    for (a, b, d) in overlaps.iter().take(10) {
        errs.push(InputError::new(
            f,
            "particles",
            format!("particles {a} and {b} overlap by {d:.3e} m"),
            "initial particles must not overlap (more than 1 % of the smaller radius); spread them out",
        ));
    }
    if overlaps.len() > 10 {
        errs.push(InputError::new(
            f,
            "particles",
            format!("... and {} more overlapping pairs", overlaps.len() - 10),
            "",
        ));
    }
    // time step against the Rayleigh limit of the most restrictive particle
    let mut t_r = f64::INFINITY;
    for p in &parts {
        let m = &sim_obj.materials[p.init.material as usize];
        let r = match &sim_obj.shapes[p.init.shape as usize] {
            Shape::Mesh(m) => m.equivalent_radius(),
            Shape::Sphere { .. } => p.init.radius,
        };
        t_r = t_r.min(rayleigh_time(r, m.density, m.youngs_modulus, m.poisson_ratio));
    }
    if sim.dt > t_r {
        errs.push(InputError::new(f, "simulation.dt", format!("dt = {:e} s is {:.0} % of the Rayleigh time {:.3e} s of the smallest, softest particle: the run would be unstable", sim.dt, 100.0 * sim.dt / t_r, t_r), format!("use dt <= {:.2e} s (20 % of the Rayleigh time)", RAYLEIGH_WARN * t_r)));
    } else if sim.dt > RAYLEIGH_WARN * t_r {
        warnings.push(format!(
            "dt = {:e} s is {:.0} % of the Rayleigh time {:.3e} s; above 20 % contacts may be poorly resolved",
            sim.dt,
            100.0 * sim.dt / t_r,
            t_r
        ));
    }
    // mesh particles: the stiffest contact the volumetric model can produce, k = Y* A_c / l_c with
    // A_c at most the bounding disc and l_c at least C_l l_min / 2 (l_min: the centre's distance to
    // the nearest face); a linear contact of that stiffness lasts T = π sqrt(M*/k).
    let mut t_mesh = f64::INFINITY;
    let mut seen_sm = HashSet::new();
    for p in &parts {
        let Some((mass, _)) = p.rigid else { continue };
        if !seen_sm.insert((p.init.shape, p.init.material)) {
            continue;
        }
        let Shape::Mesh(m) = &sim_obj.shapes[p.init.shape as usize] else {
            continue;
        };
        let Some(cv) = &m.convex else { continue };
        let l_min = cv.faces.iter().map(|fc| fc.offset.abs()).fold(f64::INFINITY, f64::min);
        let a_max = std::f64::consts::PI * m.bounding_radius * m.bounding_radius;
        let mi = p.init.material as usize;
        let k_pair = sim_obj.pair_params.get(mi, mi).yeff * a_max / (m.curvature_factor * l_min / 2.0);
        t_mesh = t_mesh.min(std::f64::consts::PI * (0.5 * mass / k_pair).sqrt());
        for w in &sim_obj.walls {
            let k_wall = sim_obj.pair_params.get(mi, w.material() as usize).yeff * a_max / (m.curvature_factor * l_min);
            t_mesh = t_mesh.min(std::f64::consts::PI * (mass / k_wall).sqrt());
        }
    }
    if sim.dt > t_mesh / 10.0 {
        warnings.push(format!(
            "dt = {:e} s is above 1/10 of the shortest mesh contact the model can produce ({:.3e} s, the stiffest \
             contact: full bounding-disc area at the shortest lever); use dt <= {:.2e} s for well-resolved contacts",
            sim.dt,
            t_mesh,
            t_mesh / 10.0
        ));
    }
    if parts.is_empty() {
        warnings.push("the scene has no particles".into());
    }
    if !errs.is_empty() {
        return Err(InputErrors(errs));
    }
    let nsteps = if sim.dt > 0.0 {
        (sim.end_time / sim.dt).round() as u64
    } else {
        0
    };
    Ok(Built {
        sim: sim_obj,
        shape_names,
        nsteps,
        warnings,
        rayleigh_time: t_r,
        skin,
    })
}

fn list<S: AsRef<str>>(names: &[S]) -> String {
    if names.is_empty() {
        "(none defined)".into()
    } else {
        names.iter().map(|n| n.as_ref()).collect::<Vec<_>>().join(", ")
    }
}

/// A uniformly distributed random rotation (Shoemake 1992).
fn random_quat(rng: &mut Rng) -> Quat {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    Quat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

/// Reads, scales, checks and prepares a mesh shape; repairs made are returned as warnings.
pub fn load_mesh_shape(path: &Path, scale: f64, curvature_factor: f64) -> Result<(MeshShape, Vec<String>), InputError> {
    let (mesh, warnings) = crate::stl::read_mesh(path, scale)?;
    Ok((MeshShape::new(&mesh, curvature_factor), warnings))
}

fn scene_error(file: &Path, key: &str, msg: String, hint: &str) -> InputError {
    InputError::new(file, key, msg, hint)
}
