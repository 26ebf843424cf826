//! Maps a parsed scene onto the core's [`SceneBuilder`]: names resolved to indices, particle
//! files read, mesh shapes loaded; the builder checks values, placement and the time step.
//! Every problem found — here or by the builder — is reported together, each naming the file
//! and the key or line.

use crate::csv;
use crate::error::{InputError, InputErrors};
use crate::scene::{GroupSec, LoadedScene, MotionSec, RegionSec, ShapeSec, ShapeSel, WallSec};
use std::collections::HashSet;
use std::path::Path;
use std::sync::Arc;
use talus_core::builder::{BuildError, PackSpec, SceneBuilder, Settings};
use talus_core::contact::{ContactOptions, MeshModel};
use talus_core::material::Interaction;
use talus_core::math::Aabb;
use talus_core::pack::Region;
use talus_core::shape::{MeshShape, Shape};
use talus_core::simulation::ParticleSpec;
use talus_core::{Quat, Simulation, Vec3};

pub use talus_core::builder::{MESH_WALL_TOLERANCE, OVERLAP_TOLERANCE, RAYLEIGH_WARN};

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
    /// The stream groups' names, in the simulation's stream order.
    pub stream_names: Vec<String>,
}

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

/// Builds the simulation, or returns every input error found.
pub fn build(ls: &LoadedScene) -> Result<Built, InputErrors> {
    let s = &ls.scene;
    let f: &Path = &ls.path;
    let mut errs: Vec<InputError> = Vec::new();
    let mut b = SceneBuilder::new(settings(ls, &mut errs));
    for (name, m) in &s.materials {
        b.material(name, m.density, m.youngs_modulus, m.poisson_ratio);
    }
    interactions(ls, &mut b, &mut errs);
    shapes(ls, &mut b, &mut errs);
    walls(ls, &mut b, &mut errs);
    particles(ls, &mut b, &mut errs);
    output(ls, &mut errs);
    let mut step_warnings = Vec::new();
    let nsteps = steps(ls, &mut errs, &mut step_warnings);
    let shape_names = b.shape_names().to_vec();
    let to_input = |e: BuildError| InputError::new(f, e.key, e.message, e.hint);
    let built = match b.build() {
        Err(be) => {
            errs.extend(be.0.into_iter().map(to_input));
            return Err(InputErrors(errs));
        }
        Ok(built) => built,
    };
    if let Some(t) = &s.output.trace {
        let ids: HashSet<u64> = built.sim.particles().id.iter().copied().collect();
        for id in t.ids.iter().filter(|id| !ids.contains(id)) {
            errs.push(InputError::new(
                f,
                "output.trace.ids",
                format!("no particle has id {id}"),
                "trace ids must be particle ids of the scene",
            ));
        }
    }
    let mut warnings = built.warnings;
    warnings.extend(step_warnings);
    if !errs.is_empty() {
        return Err(InputErrors(errs));
    }
    let mut stream_names: Vec<String> = s
        .particles
        .iter()
        .filter(|(_, g)| matches!(g, GroupSec::Stream { .. }))
        .map(|(n, _)| n.clone())
        .collect();
    stream_names.sort_by_key(|n| ls.order.iter().position(|o| *o == format!("particles.{n}")));
    Ok(Built {
        sim: built.sim,
        stream_names,
        shape_names,
        nsteps,
        warnings,
        rayleigh_time: built.rayleigh_time,
        skin: built.skin,
    })
}

/// Most steps a run may take (step × dt stays exact to about 1e-16 relative).
pub const MAX_STEPS: f64 = 1e15;

/// The number of steps, round(end_time / dt): an end time that rounds to 0 steps (but is not
/// 0), or more than [`MAX_STEPS`], is an error; an end time, or an `output.every`, that is not
/// a multiple of dt gets a warning saying what the run does instead. (dt itself is checked by
/// the builder.)
fn steps(ls: &LoadedScene, errs: &mut Vec<InputError>, warnings: &mut Vec<String>) -> u64 {
    let f: &Path = &ls.path;
    let (dt, end) = (ls.scene.simulation.dt, ls.scene.simulation.end_time);
    if !(dt > 0.0 && dt.is_finite() && end >= 0.0 && end.is_finite()) {
        return 0;
    }
    let n = (end / dt).round();
    let off_grid = |t: f64, k: f64| (k * dt - t).abs() > 1e-9 * t;
    if n == 0.0 && end > 0.0 {
        errs.push(InputError::new(
            f,
            "simulation.end_time",
            format!("end time {end:e} s is below half the time step dt = {dt:e} s: the run would take 0 steps"),
            "raise end_time or lower dt (end_time = 0 runs no step and writes the initial state)",
        ));
    } else if n > MAX_STEPS {
        errs.push(InputError::new(
            f,
            "simulation.end_time",
            format!("end time {end:e} s at dt = {dt:e} s makes {n:.3e} steps, above the limit of {MAX_STEPS:e}"),
            "lower end_time or raise dt",
        ));
        return 0;
    } else if off_grid(end, n) {
        warnings.push(format!(
            "simulation.end_time = {end:e} s is not a multiple of dt = {dt:e} s: the run takes {n} steps and ends at t = {:e} s",
            n * dt
        ));
    }
    if let Some(ev) = ls.scene.output.every.filter(|e| *e > 0.0 && e.is_finite()) {
        let k = (ev / dt).round();
        if k < 1.0 {
            warnings.push(format!(
                "output.every = {ev:e} s is below dt = {dt:e} s: a snapshot is written every step"
            ));
        } else if off_grid(ev, k) {
            warnings.push(format!(
                "output.every = {ev:e} s is not a multiple of dt = {dt:e} s: snapshots every {k} steps ({:e} s)",
                k * dt
            ));
        }
    }
    n as u64
}

/// `[simulation]`, `[domain]`, `[neighbor]`, `[contact]`: the values the builder checks; the end
/// time, which only the front end uses, is checked here.
fn settings(ls: &LoadedScene, errs: &mut Vec<InputError>) -> Settings {
    let s = &ls.scene;
    let f: &Path = &ls.path;
    let sim = &s.simulation;
    if !(sim.end_time >= 0.0 && sim.end_time.is_finite()) {
        errs.push(InputError::new(
            f,
            "simulation.end_time",
            format!("end time {} must be >= 0", sim.end_time),
            "set end_time in seconds",
        ));
    }
    let mesh_model: MeshModel = s.contact.mesh_model.into();
    Settings {
        dt: sim.dt,
        gravity: v3(sim.gravity),
        skin: s.neighbor.skin,
        domain: s.domain.as_ref().map(|d| Aabb {
            min: v3(d.min),
            max: v3(d.max),
        }),
        periodic: s.domain.as_ref().map_or([false; 3], |d| d.periodic),
        contact: ContactOptions {
            limit_force: s.contact.limit_force,
            tangential_damping: s.contact.tangential_damping,
            mesh_model,
        },
        sort_every: s.neighbor.sort_every,
    }
}

/// `[interactions]`: material names resolved.
fn interactions(ls: &LoadedScene, b: &mut SceneBuilder, errs: &mut Vec<InputError>) {
    let f: &Path = &ls.path;
    for (name, it) in &ls.scene.interactions {
        let coeff = Interaction {
            restitution: it.restitution,
            friction: it.friction,
            rolling_friction: it.rolling_friction,
        };
        let key = format!("interactions.{name}.pair");
        match (&it.pair, name.as_str()) {
            (None, "default") => b.default_interaction(coeff),
            (None, _) => errs.push(InputError::new(
                f,
                key,
                "missing the two material names",
                "add pair = [\"a\", \"b\"], or name the table [interactions.default]",
            )),
            (Some([x, y]), _) => match (b.material_index(x), b.material_index(y)) {
                (Some(ia), Some(ib)) => b.interaction(name, ia, ib, coeff),
                (ia, _) => {
                    let missing = if ia.is_none() { x } else { y };
                    errs.push(InputError::new(
                        f,
                        key,
                        format!("unknown material '{missing}'"),
                        format!(
                            "define [materials.{missing}] or use one of: {}",
                            list(&b.material_names())
                        ),
                    ));
                }
            },
        }
    }
}

/// `[shapes]`: mesh files read, scaled and prepared.
fn shapes(ls: &LoadedScene, b: &mut SceneBuilder, errs: &mut Vec<InputError>) {
    let f: &Path = &ls.path;
    for (name, sh) in &ls.scene.shapes {
        match sh {
            ShapeSec::Sphere { diameter } => {
                b.sphere_shape(name, *diameter);
            }
            ShapeSec::Mesh {
                file,
                scale,
                curvature_factor,
            } => {
                let key = |k: &str| format!("shapes.{name}.{k}");
                if !(*scale > 0.0 && scale.is_finite()) {
                    errs.push(InputError::new(
                        f,
                        key("scale"),
                        format!("scale {scale} must be positive"),
                        "e.g. scale = 0.001 for a file in mm",
                    ));
                    b.failed_shape(name);
                    continue;
                }
                if !(*curvature_factor > 0.0 && curvature_factor.is_finite()) {
                    errs.push(InputError::new(
                        f,
                        key("curvature_factor"),
                        format!("curvature factor {curvature_factor} must be positive"),
                        "C_l of eq. 7: 4 for flat faces, 0.55 for spheres",
                    ));
                }
                match load_mesh_shape_as(&ls.resolve(file), *scale, *curvature_factor, &key("scale")) {
                    Ok((shape, warns)) => {
                        for w in warns {
                            b.warn(format!("shape '{name}' ({}): {w}", file.display()));
                        }
                        b.mesh_shape(name, Arc::new(shape));
                    }
                    Err(err) => {
                        errs.push(err);
                        b.failed_shape(name);
                    }
                }
            }
        }
    }
}

/// `[walls]`.
fn walls(ls: &LoadedScene, b: &mut SceneBuilder, errs: &mut Vec<InputError>) {
    for (name, w) in &ls.scene.walls {
        match w {
            WallSec::Plane {
                point,
                normal,
                material,
                motion,
            } => {
                if plane_wall(ls, b, errs, name, *point, *normal, material) {
                    if let Some(m) = motion {
                        wall_motion(ls, b, errs, name, m);
                    }
                }
            }
            WallSec::Mesh {
                file,
                scale,
                material,
                curvature,
                motion,
            } => {
                if mesh_wall(ls, b, errs, name, file, *scale, material, *curvature) {
                    if let Some(m) = motion {
                        wall_motion(ls, b, errs, name, m);
                    }
                }
            }
        }
    }
}

/// One `kind = "plane"` wall; whether it was added.
fn plane_wall(
    ls: &LoadedScene,
    b: &mut SceneBuilder,
    errs: &mut Vec<InputError>,
    name: &str,
    point: [f64; 3],
    normal: [f64; 3],
    material: &str,
) -> bool {
    let (p, n) = (v3(point), v3(normal));
    match b.material_index(material) {
        Some(m) => {
            let before = b.wall_count();
            b.plane_wall(name, p, n, m);
            b.wall_count() > before
        }
        None => {
            if !(p.is_finite() && n.is_finite() && n.length() > 0.0) {
                b.plane_wall(name, p, n, 0);
            }
            errs.push(InputError::new(
                &ls.path,
                format!("walls.{name}.material"),
                format!("unknown material '{material}'"),
                format!(
                    "define [materials.{material}] or use one of: {}",
                    list(&b.material_names())
                ),
            ));
            false
        }
    }
}

/// A wall's `motion` table.
fn wall_motion(ls: &LoadedScene, b: &mut SceneBuilder, errs: &mut Vec<InputError>, name: &str, m: &MotionSec) {
    use talus_core::wall::{Motion, WallMotion};
    let key = format!("walls.{name}.motion");
    let bad = |why: String, fix: &str| InputError::new(&ls.path, &key, why, fix);
    let unit = |v: [f64; 3], what: &str| {
        let v = v3(v);
        if v.is_finite() && v.length() > 0.0 {
            Ok(v.normalize())
        } else {
            Err(bad(
                format!("the {what} {v} must be finite and non-zero"),
                "e.g. [0.0, 0.0, 1.0]",
            ))
        }
    };
    let kinds = [m.velocity.is_some(), m.rotate.is_some(), m.oscillate.is_some()];
    let motion = match (kinds.iter().filter(|k| **k).count(), &m.velocity, &m.rotate, &m.oscillate) {
        (1, Some(v), _, _) => Ok(Motion::Translate { velocity: v3(*v) }),
        (1, _, Some(r), _) => {
            let omega = match (r.omega, r.period) {
                (Some(w), None) => Ok(w),
                (None, Some(t)) if t != 0.0 && t.is_finite() => Ok(std::f64::consts::TAU / t),
                (None, Some(t)) => Err(bad(format!("period {t} must be finite and non-zero"), "e.g. period = 2.0 (s per turn)")),
                _ => Err(bad("give the rotation either omega (rad/s) or period (s)".into(), "e.g. rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], period = 2.0 }")),
            };
            omega.and_then(|omega| {
                Ok(Motion::Rotate {
                    origin: v3(r.origin),
                    axis: unit(r.axis, "axis")?,
                    omega,
                })
            })
        }
        (1, _, _, Some(o)) => unit(o.direction, "direction").map(|direction| Motion::Oscillate {
            direction,
            amplitude: o.amplitude,
            frequency: o.frequency,
        }),
        _ => Err(bad(
            "a motion is one of velocity, rotate or oscillate".into(),
            "e.g. motion = { velocity = [0.1, 0.0, 0.0] }, or { rotate = { origin = [..], axis = [..], period = T } }, or { oscillate = { direction = [..], amplitude = A, frequency = F } }",
        )),
    };
    match motion {
        Ok(motion) => b.wall_motion(
            name,
            WallMotion {
                motion,
                start: m.start.unwrap_or(0.0),
                stop: m.stop.unwrap_or(f64::INFINITY),
            },
        ),
        Err(e) => errs.push(e),
    }
}

/// One `kind = "mesh"` wall.
#[allow(clippy::too_many_arguments)]
fn mesh_wall(
    ls: &LoadedScene,
    b: &mut SceneBuilder,
    errs: &mut Vec<InputError>,
    name: &str,
    file: &Path,
    scale: f64,
    material: &str,
    curvature: Option<f64>,
) -> bool {
    let f: &Path = &ls.path;
    let key = |k: &str| format!("walls.{name}.{k}");
    let m = b.material_index(material);
    if m.is_none() {
        errs.push(InputError::new(
            f,
            key("material"),
            format!("unknown material '{material}'"),
            format!(
                "define [materials.{material}] or use one of: {}",
                list(&b.material_names())
            ),
        ));
    }
    let cosine = match curvature {
        None => talus_core::geometry::sphere_trimesh::CURVATURE,
        Some(a) if a.is_finite() && a > 0.0 && a < 90.0 => a.to_radians().cos(),
        Some(a) => {
            errs.push(InputError::new(
                f,
                key("curvature"),
                format!("curvature {a} must be an angle in degrees between 0 and 90"),
                "leave it out for LIGGGHTS's default, 0.2563 degrees",
            ));
            return false;
        }
    };
    if !(scale > 0.0 && scale.is_finite()) {
        errs.push(InputError::new(
            f,
            key("scale"),
            format!("scale {scale} must be positive"),
            "e.g. scale = 0.001 for a file in mm",
        ));
        return false;
    }
    let path = ls.resolve(file);
    match crate::stl::read_wall_mesh(&path, scale, &key("scale")) {
        Ok((mesh, warnings)) => {
            for w in warnings {
                b.warn(format!("wall '{name}' ({}): {w}", path.display()));
            }
            let before = b.wall_count();
            if let Some(m) = m {
                b.mesh_wall(name, &mesh, cosine, m);
            }
            b.wall_count() > before
        }
        Err(e) => {
            errs.push(e);
            false
        }
    }
}

/// The shape and material indices of group `name`, or `None` (with errors) when a name is
/// unknown.
fn group_refs(
    ls: &LoadedScene,
    b: &SceneBuilder,
    name: &str,
    shape: &str,
    material: &str,
    errs: &mut Vec<InputError>,
) -> Option<(u32, u32)> {
    let f: &Path = &ls.path;
    let si = b.shape_names().iter().position(|n| n == shape).map(|k| k as u32);
    let mi = b.material_index(material);
    if si.is_none() {
        errs.push(InputError::new(
            f,
            format!("particles.{name}.shape"),
            format!("unknown shape '{shape}'"),
            format!("define [shapes.{shape}] or use one of: {}", list(b.shape_names())),
        ));
    }
    if mi.is_none() {
        errs.push(InputError::new(
            f,
            format!("particles.{name}.material"),
            format!("unknown material '{material}'"),
            format!(
                "define [materials.{material}] or use one of: {}",
                list(&b.material_names())
            ),
        ));
    }
    Some((si?, mi?))
}

/// `[particles]`: file groups first (their ids are given), then packs and streams, each in file
/// order.
fn particles(ls: &LoadedScene, b: &mut SceneBuilder, errs: &mut Vec<InputError>) {
    let s = &ls.scene;
    let mut names: Vec<&String> = s.particles.keys().collect();
    names.sort_by_key(|n| {
        ls.order
            .iter()
            .position(|o| o == &format!("particles.{n}"))
            .unwrap_or(usize::MAX)
    });
    for &g in &names {
        if let GroupSec::File { file, shape, material } = &s.particles[g] {
            let Some((si, mi)) = group_refs(ls, b, g, shape, material, errs) else {
                continue;
            };
            if let Some(specs) = file_group(ls, b, file, (shape, si), mi, errs) {
                // a final.csv of an earlier run: whole, and from a run that ended
                let path = ls.resolve(file);
                if let Some(run) = crate::state::written_by_run(&path) {
                    if let Err(e) = run.check_rows(&path, specs.len()) {
                        errs.push(e);
                        continue;
                    }
                    if let Some(what) = run.unfinished() {
                        b.warn(format!(
                            "particles.{g}.file: {}: the run that wrote it {what}",
                            path.display()
                        ));
                    }
                }
                b.particles(g, specs);
            }
        }
    }
    for &g in &names {
        if let GroupSec::Stream { .. } = &s.particles[g] {
            crate::build_insert::stream(ls, b, g, &s.particles[g], errs);
        }
        if let GroupSec::Pack {
            region,
            count,
            shape,
            diameter,
            scale,
            material,
            seed,
            velocity,
            random_orientation,
        } = &s.particles[g]
        {
            // a mixture or a size distribution: each particle drawn; else one shape as before
            let first: String;
            let (draw, name) = match (shape, diameter, scale) {
                (ShapeSel::Name(n), None, None) => (None, n.as_str()),
                _ => {
                    let keys = crate::build_insert::DrawKeys {
                        shape,
                        diameter: diameter.as_ref(),
                        scale: scale.as_ref(),
                    };
                    let Some(d) = crate::build_insert::draw(ls, b, g, keys, errs) else {
                        continue;
                    };
                    first = b.shape_names()[d.shapes[0].0 as usize].clone();
                    (Some(d), first.as_str())
                }
            };
            let Some((si, mi)) = group_refs(ls, b, g, name, material, errs) else {
                continue;
            };
            let region = match region {
                RegionSec::Box { min, max } => Region::Box {
                    min: v3(*min),
                    max: v3(*max),
                },
                RegionSec::Cylinder {
                    base,
                    axis,
                    radius,
                    height,
                } => Region::Cylinder {
                    base: v3(*base),
                    axis: v3(*axis),
                    radius: *radius,
                    height: *height,
                },
            };
            let spec = PackSpec {
                region,
                count: *count,
                shape: si,
                material: mi,
                seed: *seed,
                velocity: v3(*velocity),
                random_orientation: *random_orientation,
            };
            match draw {
                None => b.pack(g, spec),
                Some(d) => b.pack_drawn(g, spec, d),
            }
        }
    }
}

/// The rows of a particle file as particles of shape `si` (named `shape`) and material `mi`;
/// `None` when the file cannot be read (the error is in `errs`). A mesh row whose radius is
/// not the shape's volume-equivalent radius is that shape scaled (a `final.csv` of a run with a
/// scale distribution): rows within 1e-9 of a scale already made share it.
fn file_group(
    ls: &LoadedScene,
    b: &mut SceneBuilder,
    file: &Path,
    (shape, si): (&str, u32),
    mi: u32,
    errs: &mut Vec<InputError>,
) -> Option<Vec<ParticleSpec>> {
    let path = ls.resolve(file);
    let rows = csv::read(&path).map_err(|e| errs.push(e)).ok()?;
    let mut specs = Vec::with_capacity(rows.len());
    let r_eq = match b.shape(si) {
        Some(Shape::Mesh(m)) => Some(m.equivalent_radius()),
        _ => None,
    };
    for r in rows {
        if let Some(sh) = &r.shape {
            if sh != shape {
                errs.push(InputError::new(
                    &path,
                    format!("line {}", r.line),
                    format!("row has shape '{sh}' but group has shape '{shape}'"),
                    "split the file by shape, or drop the shape column",
                ));
                continue;
            }
        }
        let orient = r
            .quat
            .map(|q| Quat::from_xyzw(q[1], q[2], q[3], q[0]))
            .unwrap_or(Quat::IDENTITY);
        let (row_shape, radius) = match (r_eq, r.diameter) {
            (Some(req), Some(d)) => {
                let s = 0.5 * d / req;
                match b.scaled_shape_near(si, s, 1e-9) {
                    Some(k) => (k, None),
                    None => {
                        errs.push(InputError::new(
                            &path,
                            format!("line {}", r.line),
                            format!("radius {} of mesh shape '{shape}' is not positive and finite", 0.5 * d),
                            "give the volume-equivalent radius of the (scaled) mesh particle, or drop the column",
                        ));
                        continue;
                    }
                }
            }
            (Some(_), None) => (si, None),
            _ => (si, r.diameter.map(|d| 0.5 * d)),
        };
        specs.push(ParticleSpec {
            vel: v3(r.vel),
            omega: v3(r.omega),
            orient,
            radius,
            fixed: r.fixed,
            ..ParticleSpec::new(r.id, row_shape, mi, v3(r.pos))
        });
    }
    Some(specs)
}

/// `[output]`.
fn output(ls: &LoadedScene, errs: &mut Vec<InputError>) {
    let f: &Path = &ls.path;
    let o = &ls.scene.output;
    if o.dir.as_os_str().is_empty() {
        errs.push(InputError::new(
            f,
            "output.dir",
            "the output directory is empty",
            "give a directory such as \"out\" (\".\" is the working directory)",
        ));
    }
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
    if let Some(ev) = o.checkpoint_every {
        if !(ev > 0.0 && ev.is_finite()) {
            errs.push(InputError::new(
                f,
                "output.checkpoint_every",
                format!("checkpoint interval {ev} must be positive"),
                "give the interval in seconds of simulated time, or leave checkpoint_every out",
            ));
        }
    }
    if o.trace.as_ref().is_some_and(|t| t.every_steps == 0) {
        errs.push(InputError::new(
            f,
            "output.trace.every_steps",
            "must be at least 1",
            "e.g. every_steps = 10",
        ));
    }
}

fn list<S: AsRef<str>>(names: &[S]) -> String {
    if names.is_empty() {
        "(none defined)".into()
    } else {
        names.iter().map(|n| n.as_ref()).collect::<Vec<_>>().join(", ")
    }
}

/// Reads, scales, checks and prepares a mesh shape; repairs made are returned as warnings.
pub fn load_mesh_shape(path: &Path, scale: f64, curvature_factor: f64) -> Result<(MeshShape, Vec<String>), InputError> {
    load_mesh_shape_as(path, scale, curvature_factor, "scale")
}

/// [`load_mesh_shape`] with `scale_key` naming the scale in messages.
fn load_mesh_shape_as(
    path: &Path,
    scale: f64,
    curvature_factor: f64,
    scale_key: &str,
) -> Result<(MeshShape, Vec<String>), InputError> {
    let file = crate::stl::read_mesh_file(path, scale, scale_key)?;
    Ok((
        MeshShape::with_precision(&file.mesh, curvature_factor, file.precision),
        file.warnings,
    ))
}
