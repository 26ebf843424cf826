//! Checks of the assembled scene: what no single part can tell.

use super::{BuildError, SceneBuilder, MESH_WALL_TOLERANCE, OVERLAP_TOLERANCE, RAYLEIGH_MAX, RAYLEIGH_WARN};
use crate::shape::Shape;
use crate::simulation::runtime::Resolved;
use crate::simulation::Simulation;
use crate::timestep::rayleigh_time;
use crate::Real;
use std::collections::HashSet;

type Part = Resolved;

/// Every material pair that can meet (particle–particle, particle–wall) needs coefficients.
pub fn coefficients(b: &SceneBuilder, parts: &[Part]) -> Vec<BuildError> {
    let streams = b.streams().map(|(_, s)| s.material);
    let used: HashSet<u32> = parts.iter().map(|p| p.0.material).chain(streams).collect();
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

/// Every mesh shape in use is convex or has a convex decomposition (a mesh that is neither is
/// refused with the reason). A shape convex only to its coordinates' precision draws a warning
/// saying how far it lies inside the convex hull that stands for it; a decomposition that
/// dropped slivers, one saying how much volume they held.
pub fn shapes_supported(b: &SceneBuilder, parts: &[Part], warnings: &mut Vec<String>) -> Vec<BuildError> {
    let mut e = Vec::new();
    let stream_shapes: Vec<u32> = b
        .streams()
        .flat_map(|(_, s)| s.draw.shapes.iter().filter(|w| w.1 > 0.0).map(|w| w.0))
        .collect();
    let mut used: Vec<u32> = parts
        .iter()
        .map(|p| p.0.shape)
        .chain(stream_shapes.iter().copied())
        .collect();
    used.sort_unstable();
    used.dedup();
    for &si in &used {
        if let Shape::Mesh(m) = &b.shapes[si as usize] {
            if let Some(gap) = &m.hull_gap {
                warnings.push(format!(
                    "shape '{}' is convex only to its coordinates' precision: {}; its contacts use the convex hull",
                    b.shape_names[si as usize],
                    gap.describe()
                ));
            }
            if let Some(nc) = &m.nonconvex {
                warnings.push(format!(
                    "shape '{}' is not convex ({}); its contacts use its exact convex decomposition into {} parts",
                    b.shape_names[si as usize],
                    m.not_convex.as_deref().unwrap_or("the mesh is not convex"),
                    nc.parts.parts.len()
                ));
                if nc.dropped_volume > 1e-9 * m.volume {
                    warnings.push(format!(
                        "shape '{}': its convex decomposition dropped slivers thinner than {:.0e} of its size, \
                         {:.2e} of its volume; contacts there are not seen",
                        b.shape_names[si as usize],
                        crate::mesh::decompose::TOLERANCE,
                        nc.dropped_volume / m.volume
                    ));
                }
            } else if m.convex.is_none() {
                let n = &b.shape_names[si as usize];
                let why = m.not_convex.as_deref().unwrap_or("the mesh is not convex");
                e.push(BuildError::new(
                    format!("shapes.{n}"),
                    format!("shape '{n}': {why}"),
                    "check the mesh (closed, outward, not self-intersecting), or use its convex hull",
                ));
            }
        }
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
            let d = match (mesh, wall) {
                (Some(m), crate::wall::Wall::Mesh { mesh: mw, .. }) => {
                    let points: Vec<_> = m.body_mesh.vertices.iter().map(|v| p.pos + p.orient * *v).collect();
                    mw.depth_behind(p.pos, p.radius, &points)
                }
                (Some(m), _) => m
                    .body_mesh
                    .vertices
                    .iter()
                    .map(|v| -wall.signed_distance(p.pos + p.orient * *v))
                    .fold(Real::NEG_INFINITY, Real::max),
                (None, _) => p.radius - wall.signed_distance(p.pos),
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

/// Particle pairs overlapping by more than 1 % of the smaller radius: the first ten by id,
/// then how many more (the search stops at [`MAX_OVERLAPS_LISTED`], so that a scene of
/// coincident particles costs neither quadratic time nor memory).
pub fn overlaps(sim: &Simulation) -> Vec<BuildError> {
    let overlaps = sim.initial_overlaps_up_to(OVERLAP_TOLERANCE, MAX_OVERLAPS_LISTED);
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
        let more = if overlaps.len() >= MAX_OVERLAPS_LISTED {
            "at least "
        } else {
            ""
        };
        e.push(BuildError::new(
            "particles",
            format!("... and {more}{} more overlapping pairs", overlaps.len() - 10),
            "",
        ));
    }
    e
}

/// Overlapping pairs searched for at most.
pub const MAX_OVERLAPS_LISTED: usize = 1000;

/// The time step against the Rayleigh time of the most restrictive particle (an error above
/// it, a warning above 20 % of it) and, for mesh particles, against the stiffest contact the
/// volumetric model can produce. Returns the Rayleigh time.
pub fn time_step(sim: &Simulation, errs: &mut Vec<BuildError>, warnings: &mut Vec<String>) -> Real {
    let dt = sim.config().dt;
    let p = sim.particles();
    let (mut t_r, mut t_r_sphere) = (Real::INFINITY, Real::INFINITY);
    for i in 0..p.len() {
        let m = &sim.materials()[p.material[i] as usize];
        let r = match &sim.shapes()[p.shape[i] as usize] {
            Shape::Mesh(m) => m.equivalent_radius(),
            Shape::Sphere { .. } => p.radius[i],
        };
        let t = rayleigh_time(r, m.density, m.youngs_modulus, m.poisson_ratio);
        t_r = t_r.min(t);
        if !p.rigid[i] {
            t_r_sphere = t_r_sphere.min(t);
        }
    }
    // the smallest particle each stream can insert
    for st in sim.streams() {
        let m = &sim.materials()[st.spec.material as usize];
        for &(si, _) in &st.spec.draw.shapes {
            let one = st.spec.draw.only(si);
            let r = crate::insert::smallest_radius(&one, sim.shapes());
            let t = rayleigh_time(r, m.density, m.youngs_modulus, m.poisson_ratio);
            t_r = t_r.min(t);
            if matches!(sim.shapes()[si as usize], Shape::Sphere { .. }) {
                t_r_sphere = t_r_sphere.min(t);
            }
        }
    }
    // Sphere contacts (Hertz) need dt below RAYLEIGH_MAX of the Rayleigh time; mesh contacts,
    // whose stiffness the volumetric law sets, below the Rayleigh time itself (the mesh contact
    // time below guides further). A lone particle without walls never touches anything.
    let contacts_possible = p.len() > 1 || !sim.walls().is_empty() || !sim.streams().is_empty();
    let (limit, t_lim) = if dt > RAYLEIGH_MAX * t_r_sphere {
        (RAYLEIGH_MAX, t_r_sphere)
    } else {
        (1.0, t_r)
    };
    if dt > limit * t_lim && contacts_possible {
        errs.push(BuildError::new(
            "simulation.dt",
            format!(
                "dt = {:e} s is {:.0} % of the Rayleigh time {:.3e} s of the smallest, softest particle: above \
                 {:.0} % contacts are not resolved (rebounds come out faster than impacts) and the run would be \
                 unstable",
                dt,
                100.0 * dt / t_lim,
                t_lim,
                100.0 * limit
            ),
            format!("use dt <= {:.2e} s (20 % of the Rayleigh time)", RAYLEIGH_WARN * t_lim),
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
        let mass = p.mass[i];
        // the nearest face plane to the centre of mass; a non-convex body's face planes may
        // pass near it, and its contacts' lever is then taken as half its equivalent radius
        let l_min = match &m.convex {
            Some(cv) => cv
                .faces
                .iter()
                .map(|fc| fc.offset.abs())
                .fold(Real::INFINITY, Real::min),
            None => 0.5 * m.equivalent_radius(),
        };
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

/// Particles farther apart than this many largest diameters are refused (a coordinate typo such
/// as 1e20 for 1e-2 would otherwise leave one cell grid cell holding all other particles).
pub const MAX_EXTENT_DIAMETERS: Real = 1e6;

/// The particles' bounding box against [`MAX_EXTENT_DIAMETERS`]: names the particle that lies
/// farthest from the others' median position.
pub fn extent(parts: &[Part]) -> Vec<BuildError> {
    if parts.len() < 2 {
        return Vec::new();
    }
    let dmax = parts.iter().map(|p| 2.0 * p.0.radius).fold(0.0, Real::max);
    let (mut lo, mut hi) = (parts[0].0.pos, parts[0].0.pos);
    for p in parts {
        lo = lo.min(p.0.pos);
        hi = hi.max(p.0.pos);
    }
    let ext = (hi - lo).max_element();
    if ext <= MAX_EXTENT_DIAMETERS * dmax {
        return Vec::new();
    }
    let median = |k: usize| {
        let mut v: Vec<Real> = parts.iter().map(|p| p.0.pos[k]).collect();
        v.sort_by(Real::total_cmp);
        v[v.len() / 2]
    };
    let m = crate::Vec3::new(median(0), median(1), median(2));
    let far = parts
        .iter()
        .max_by(|a, b| (a.0.pos - m).length().total_cmp(&(b.0.pos - m).length()))
        .map(|p| &p.0)
        .expect("two or more particles");
    vec![BuildError::new(
        "particles",
        format!(
            "particle {} at {:?} lies {:.3e} m from the others (median position {:?}): the particles span \
             more than {:.0e} largest diameters",
            far.id,
            far.pos.to_array(),
            (far.pos - m).length(),
            m.to_array(),
            MAX_EXTENT_DIAMETERS
        ),
        "check its coordinates for a typo (units, exponent)",
    )]
}

/// Remarks on settings that do not apply to the particles of the scene: rolling friction of an
/// interaction that mesh particles use (EPSD2 is a sphere model; a mesh particle's shape
/// resists rolling), named by its entry (`interactions.NAME`, or `interactions.default`).
pub fn unused_settings(b: &SceneBuilder, parts: &[Part]) -> Vec<String> {
    let mesh_mats: HashSet<u32> = parts.iter().filter(|p| p.1.is_some()).map(|p| p.0.material).collect();
    let wall_mats = b.walls.iter().map(|w| w.material());
    let all: HashSet<u32> = parts.iter().map(|p| p.0.material).chain(wall_mats).collect();
    let mut entries = std::collections::BTreeMap::new();
    for &a in &mesh_mats {
        for &c in &all {
            let entry = match b.interactions.get(&(a.min(c), a.max(c))) {
                Some((name, it)) => Some((name.clone(), it.rolling_friction)),
                None => b.default.map(|d| ("default".to_string(), d.rolling_friction)),
            };
            if let Some((name, mu_r)) = entry.filter(|e| e.1 > 0.0) {
                entries.insert(name, mu_r);
            }
        }
    }
    entries
        .into_iter()
        .map(|(name, mu_r)| {
            format!(
                "interactions.{name}.rolling_friction = {mu_r} has no effect on mesh particles (rolling resistance \
                 is a sphere model; a mesh particle's shape resists rolling); it applies to spheres only"
            )
        })
        .collect()
}
