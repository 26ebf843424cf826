//! Checks of the assembled scene: what no single part can tell.

use super::{BuildError, SceneBuilder, MESH_WALL_TOLERANCE, OVERLAP_TOLERANCE, RAYLEIGH_WARN};
use crate::shape::Shape;
use crate::simulation::runtime::Resolved;
use crate::simulation::Simulation;
use crate::timestep::rayleigh_time;
use crate::Real;
use std::collections::HashSet;

type Part = Resolved;

/// Every material pair that can meet (particle–particle, particle–wall) needs coefficients.
pub fn coefficients(b: &SceneBuilder, parts: &[Part]) -> Vec<BuildError> {
    let used: HashSet<u32> = parts.iter().map(|p| p.0.material).collect();
    let wall_mats: HashSet<u32> = b.walls.iter().map(|w| w.material()).collect();
    let mut missing = Vec::new();
    for &a in &used {
        for &c in used.iter().chain(wall_mats.iter()) {
            let k = (a.min(c), a.max(c));
            if b.default.is_none() && !b.interactions.contains_key(&k) && !missing.contains(&k) {
                missing.push(k);
            }
        }
    }
    missing.sort_unstable();
    let name = |m: u32| &b.materials[m as usize].name;
    missing
        .into_iter()
        .map(|(a, c)| {
            BuildError::new(
                "interactions",
                format!("no coefficients for the material pair ({}, {})", name(a), name(c)),
                format!(
                    "add [interactions.default] or an [interactions.NAME] table with pair = [\"{}\", \"{}\"]",
                    name(a),
                    name(c)
                ),
            )
        })
        .collect()
}

/// The mesh contact model needs convex shapes, and sphere–mesh contacts are not modelled.
pub fn shapes_supported(b: &SceneBuilder, parts: &[Part]) -> Vec<BuildError> {
    let mut e = Vec::new();
    let mut used: Vec<u32> = parts.iter().map(|p| p.0.shape).collect();
    used.sort_unstable();
    used.dedup();
    for &si in &used {
        if let Shape::Mesh(m) = &b.shapes[si as usize] {
            if m.convex.is_none() {
                let n = &b.shape_names[si as usize];
                e.push(BuildError::new(
                    format!("shapes.{n}"),
                    format!("shape '{n}' is not convex: the volumetric contact model supports convex shapes only"),
                    "use a convex mesh (e.g. its convex hull); contacts of non-convex particles are planned",
                ));
            }
        }
    }
    let has_spheres = parts.iter().any(|p| p.1.is_none());
    let has_meshes = parts.iter().any(|p| p.1.is_some());
    if has_spheres && has_meshes {
        e.push(BuildError::new(
            "particles",
            "the scene mixes sphere and mesh particles: sphere–mesh contacts are not modelled",
            "model the spheres as mesh particles too (e.g. shapes/polyhedron.stl, a 320-face sphere, with curvature_factor = 0.55), or split the scene",
        ));
    }
    e
}

/// Particles inside the domain and not behind a wall: spheres by their radius (1 %), mesh
/// bodies by their deepest vertex against 10 % of their volume-equivalent radius (settled mesh
/// contacts overlap a few per cent by design).
pub fn placement(b: &SceneBuilder, parts: &[Part], groups: &[usize]) -> Vec<BuildError> {
    let mut e = Vec::new();
    for (p, &g) in parts.iter().zip(groups) {
        let (p, rigid) = (&p.0, p.1);
        let key = format!("particles.{}", b.group_name(g));
        if let Some(d) = &b.settings.domain {
            if !d.contains(p.pos) {
                e.push(BuildError::new(
                    key.clone(),
                    format!("particle {} at {:?} is outside the domain", p.id, p.pos.to_array()),
                    "move it inside [domain] or enlarge the domain",
                ));
            }
        }
        let (mesh, size, tol) = match &b.shapes[p.shape as usize] {
            Shape::Mesh(m) if rigid.is_some() => (Some(m), m.equivalent_radius(), MESH_WALL_TOLERANCE),
            _ => (None, p.radius, OVERLAP_TOLERANCE),
        };
        for (w, wall) in b.walls.iter().enumerate() {
            let d = match mesh {
                Some(m) => m
                    .body_mesh
                    .vertices
                    .iter()
                    .map(|v| -wall.signed_distance(p.pos + p.orient * *v))
                    .fold(Real::NEG_INFINITY, Real::max),
                None => p.radius - wall.signed_distance(p.pos),
            };
            if d > tol * size {
                e.push(BuildError::new(
                    key.clone(),
                    format!(
                        "particle {} overlaps wall '{}' by {:.3e} m ({:.1} % of its radius)",
                        p.id,
                        b.wall_names[w],
                        d,
                        100.0 * d / size
                    ),
                    "place particles on the side the wall normal points to, without overlap",
                ));
            }
        }
    }
    e
}

/// Particle pairs overlapping by more than 1 % of the smaller radius (the first ten, then a
/// count).
pub fn overlaps(sim: &Simulation) -> Vec<BuildError> {
    let overlaps = sim.initial_overlaps(OVERLAP_TOLERANCE);
    let mut e: Vec<BuildError> = overlaps
        .iter()
        .take(10)
        .map(|(a, b, d)| {
            BuildError::new(
                "particles",
                format!("particles {a} and {b} overlap by {d:.3e} m"),
                "initial particles must not overlap (more than 1 % of the smaller radius); spread them out",
            )
        })
        .collect();
    if overlaps.len() > 10 {
        e.push(BuildError::new(
            "particles",
            format!("... and {} more overlapping pairs", overlaps.len() - 10),
            "",
        ));
    }
    e
}

/// The time step against the Rayleigh time of the most restrictive particle (an error above
/// it, a warning above 20 % of it) and, for mesh particles, against the stiffest contact the
/// volumetric model can produce. Returns the Rayleigh time.
pub fn time_step(sim: &Simulation, errs: &mut Vec<BuildError>, warnings: &mut Vec<String>) -> Real {
    let dt = sim.config().dt;
    let p = sim.particles();
    let mut t_r = Real::INFINITY;
    for i in 0..p.len() {
        let m = &sim.materials()[p.material[i] as usize];
        let r = match &sim.shapes()[p.shape[i] as usize] {
            Shape::Mesh(m) => m.equivalent_radius(),
            Shape::Sphere { .. } => p.radius[i],
        };
        t_r = t_r.min(rayleigh_time(r, m.density, m.youngs_modulus, m.poisson_ratio));
    }
    if dt > t_r {
        errs.push(BuildError::new(
            "simulation.dt",
            format!(
                "dt = {:e} s is {:.0} % of the Rayleigh time {:.3e} s of the smallest, softest particle: the run would be unstable",
                dt,
                100.0 * dt / t_r,
                t_r
            ),
            format!("use dt <= {:.2e} s (20 % of the Rayleigh time)", RAYLEIGH_WARN * t_r),
        ));
    } else if dt > RAYLEIGH_WARN * t_r {
        warnings.push(format!(
            "dt = {:e} s is {:.0} % of the Rayleigh time {:.3e} s; above 20 % contacts may be poorly resolved",
            dt,
            100.0 * dt / t_r,
            t_r
        ));
    }
    let t_mesh = mesh_contact_time(sim);
    if dt > t_mesh / 10.0 {
        warnings.push(format!(
            "dt = {:e} s is above 1/10 of the shortest mesh contact the model can produce ({:.3e} s, the stiffest \
             contact: full bounding-disc area at the shortest lever); use dt <= {:.2e} s for well-resolved contacts",
            dt,
            t_mesh,
            t_mesh / 10.0
        ));
    }
    t_r
}

/// The shortest contact the volumetric model can produce for the scene's mesh particles:
/// k = Y* A_c / l_c with A_c at most the bounding disc and l_c at least C_l l_min / 2 (l_min:
/// the centre's distance to the nearest face); a linear contact of that stiffness lasts
/// T = π sqrt(M*/k). Infinite without mesh particles.
fn mesh_contact_time(sim: &Simulation) -> Real {
    let p = sim.particles();
    let mut t_mesh = Real::INFINITY;
    let mut seen = HashSet::new();
    for i in 0..p.len() {
        if !p.rigid[i] || !seen.insert((p.shape[i], p.material[i])) {
            continue;
        }
        let Shape::Mesh(m) = &sim.shapes()[p.shape[i] as usize] else {
            continue;
        };
        let Some(cv) = &m.convex else { continue };
        let mass = p.mass[i];
        let l_min = cv
            .faces
            .iter()
            .map(|fc| fc.offset.abs())
            .fold(Real::INFINITY, Real::min);
        let a_max = std::f64::consts::PI * m.bounding_radius * m.bounding_radius;
        let mi = p.material[i] as usize;
        let k_pair = sim.pair_params().get(mi, mi).yeff * a_max / (m.curvature_factor * l_min / 2.0);
        t_mesh = t_mesh.min(std::f64::consts::PI * (0.5 * mass / k_pair).sqrt());
        for w in sim.walls() {
            let k_wall = sim.pair_params().get(mi, w.material() as usize).yeff * a_max / (m.curvature_factor * l_min);
            t_mesh = t_mesh.min(std::f64::consts::PI * (mass / k_wall).sqrt());
        }
    }
    t_mesh
}
