//! The scene builder: scene parts in, a checked [`Simulation`] out.
//!
//! Every part is validated as it is added (one validator per kind of part, [`validate`]), and
//! [`SceneBuilder::build`] then checks the assembled scene ([`checks`]: coefficients for every
//! material pair that can meet, particles inside the domain and clear of each other and of the
//! walls, the time step against the Rayleigh time and the stiffest mesh contact). All problems
//! are collected and returned together; a scene with none gives a ready simulation. Masses and
//! inertias come from the shapes and materials ([`crate::simulation::runtime`]).
//!
//! Errors name the part by its scene path (`materials.glass.density`), so that a front end can
//! say where in its input the problem is.
//!
//! ```
//! use talus_core::builder::{SceneBuilder, Settings};
//! use talus_core::material::Interaction;
//! use talus_core::simulation::ParticleSpec;
//! use talus_core::Vec3;
//!
//! let mut b = SceneBuilder::new(Settings::new(1e-6).with_gravity(Vec3::new(0.0, -9.81, 0.0)));
//! let glass = b.material("glass", 2500.0, 1e8, 0.3);
//! b.default_interaction(Interaction { restitution: 0.5, friction: 0.3, rolling_friction: 0.0 });
//! let ball = b.sphere_shape("ball", 0.01);
//! b.plane_wall("floor", Vec3::ZERO, Vec3::Y, glass);
//! b.particles("drop", vec![ParticleSpec::new(1, ball, glass, Vec3::new(0.0, 0.02, 0.0))]);
//! let mut sim = b.build().expect("a valid scene").sim;
//! sim.advance(100);
//! assert_eq!(sim.step, 100);
//! ```

pub mod checks;
pub mod validate;

use crate::contact::ContactOptions;
use crate::dist::Draw;
use crate::insert::StreamSpec;
use crate::material::{Interaction, Material, PairTable};
use crate::math::Aabb;
use crate::pack::{self, Region};
use crate::particles::Particles;
use crate::rng::Rng;
use crate::shape::{MeshShape, Shape};
use crate::simulation::runtime::{self, ParticleSpec, Resolved};
use crate::simulation::{SimConfig, Simulation};
use crate::wall::Wall;
use crate::{Quat, Real, Vec3};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

/// Initial overlaps beyond this fraction of the smaller radius are input errors.
pub const OVERLAP_TOLERANCE: Real = 0.01;
/// A mesh body's deepest vertex behind a wall, beyond this fraction of its volume-equivalent
/// radius, is an input error.
pub const MESH_WALL_TOLERANCE: Real = 0.1;
/// A time step above this fraction of the Rayleigh time draws a warning.
pub const RAYLEIGH_WARN: Real = 0.2;
/// A time step above this fraction of the Rayleigh time is refused: sphere contacts are then
/// resolved by too few steps (a sphere with e = 0.5 can rebound faster than it arrived).
pub const RAYLEIGH_MAX: Real = 0.5;

/// One problem with a scene part.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// Scene path of the part (`materials.glass.density`, `particles.bed`).
    pub key: String,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

impl BuildError {
    /// A new error.
    pub fn new(key: impl Into<String>, message: impl Into<String>, hint: impl Into<String>) -> Self {
        BuildError {
            key: key.into(),
            message: message.into(),
            hint: hint.into(),
        }
    }
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.message)?;
        if !self.hint.is_empty() {
            write!(f, " (fix: {})", self.hint)?;
        }
        Ok(())
    }
}

/// Every problem found, in the order found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildErrors(pub Vec<BuildError>);

impl fmt::Display for BuildErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for BuildErrors {}

/// Run-wide settings of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Time step [s].
    pub dt: Real,
    /// Gravitational acceleration [m/s²].
    pub gravity: Vec3,
    /// Neighbour skin [m]; `None`: 15 % of the largest particle diameter.
    pub skin: Option<Real>,
    /// Particles leaving this box are removed.
    pub domain: Option<Aabb>,
    /// Axes along which the domain repeats (particles leaving through a face come back through
    /// the opposite one; pairs meet across it).
    pub periodic: [bool; 3],
    /// Contact-law options.
    pub contact: ContactOptions,
    /// Re-sort by cell every this many steps (0: never).
    pub sort_every: u64,
}

impl Settings {
    /// Defaults with this time step: no gravity, automatic skin, no domain, default contact
    /// options, sorting every 1000 steps.
    pub fn new(dt: Real) -> Self {
        Settings {
            dt,
            gravity: Vec3::ZERO,
            skin: None,
            domain: None,
            periodic: [false; 3],
            contact: ContactOptions::default(),
            sort_every: 1000,
        }
    }

    /// The same settings with this gravity.
    pub fn with_gravity(mut self, g: Vec3) -> Self {
        self.gravity = g;
        self
    }
}

/// Particles placed at random without overlap (seeded).
#[derive(Clone, Debug, PartialEq)]
pub struct PackSpec {
    /// Where.
    pub region: Region,
    /// How many.
    pub count: usize,
    /// Shape index.
    pub shape: u32,
    /// Material index.
    pub material: u32,
    /// Generator seed.
    pub seed: u64,
    /// Initial velocity.
    pub velocity: Vec3,
    /// Mesh shapes: uniformly random orientations (from their own stream).
    pub random_orientation: bool,
}

/// A scene ready to run.
#[derive(Debug)]
pub struct Built {
    /// The simulation at step 0.
    pub sim: Simulation,
    /// Non-fatal remarks.
    pub warnings: Vec<String>,
    /// The Rayleigh time of the smallest, softest particle [s].
    pub rayleigh_time: Real,
    /// The neighbour skin used [m].
    pub skin: Real,
}

/// A particle group: given particles, or a pack to place.
#[derive(Clone, Debug)]
enum Group {
    Given(Vec<ParticleSpec>),
    /// A pack; with a [`Draw`], each particle's shape and size drawn from it.
    Pack(PackSpec, Option<Draw>),
    /// Particles inserted while the simulation runs.
    Stream(StreamSpec),
}

/// Collects scene parts and builds a checked simulation (see the module docs).
#[derive(Debug)]
pub struct SceneBuilder {
    settings: Settings,
    materials: Vec<Material>,
    /// (material a, material b) with a ≤ b → (name of the entry, coefficients).
    interactions: BTreeMap<(u32, u32), (String, Interaction)>,
    default: Option<Interaction>,
    shape_names: Vec<String>,
    shapes: Vec<Shape>,
    /// Scaled copies of mesh shapes made so far: (shape, factor bits) → index.
    scaled: BTreeMap<(u32, u64), u32>,
    wall_names: Vec<String>,
    /// Prescribed motions, by wall index.
    wall_motions: Vec<(usize, crate::wall::WallMotion)>,
    walls: Vec<Wall>,
    groups: Vec<(String, Group)>,
    errors: Vec<BuildError>,
    warnings: Vec<String>,
}

impl SceneBuilder {
    /// An empty scene with these settings (checked now).
    pub fn new(settings: Settings) -> Self {
        SceneBuilder {
            errors: validate::settings(&settings),
            settings,
            materials: Vec::new(),
            interactions: BTreeMap::new(),
            default: None,
            shape_names: Vec::new(),
            shapes: Vec::new(),
            scaled: BTreeMap::new(),
            wall_names: Vec::new(),
            wall_motions: Vec::new(),
            walls: Vec::new(),
            groups: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// Adds a material; returns its index.
    pub fn material(&mut self, name: &str, density: Real, youngs_modulus: Real, poisson_ratio: Real) -> u32 {
        let m = Material {
            name: name.into(),
            density,
            youngs_modulus,
            poisson_ratio,
        };
        self.errors.extend(validate::material(&m));
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    /// Material index by name.
    pub fn material_index(&self, name: &str) -> Option<u32> {
        self.materials.iter().position(|m| m.name == name).map(|k| k as u32)
    }

    /// Names of the materials, in index order.
    pub fn material_names(&self) -> Vec<&str> {
        self.materials.iter().map(|m| m.name.as_str()).collect()
    }

    /// Coefficients of every material pair without its own entry.
    pub fn default_interaction(&mut self, c: Interaction) {
        self.errors.extend(validate::interaction("interactions.default", &c));
        self.default = Some(c);
    }

    /// Coefficients of the material pair (a, b), entry `name` (`interactions.NAME` in errors).
    pub fn interaction(&mut self, name: &str, a: u32, b: u32, c: Interaction) {
        self.errors
            .extend(validate::interaction(&format!("interactions.{name}"), &c));
        let key = (a.min(b), a.max(b));
        if let Some((other, _)) = self.interactions.insert(key, (name.into(), c)) {
            let (na, nb) = (&self.materials[a as usize].name, &self.materials[b as usize].name);
            self.errors.push(BuildError::new(
                format!("interactions.{name}.pair"),
                format!("the pair ({na}, {nb}) is also given by [interactions.{other}]"),
                "keep one entry per material pair",
            ));
        }
    }

    /// Adds a sphere shape; returns its index.
    pub fn sphere_shape(&mut self, name: &str, diameter: Real) -> u32 {
        if !(diameter > 0.0 && diameter.is_finite()) {
            self.errors.push(BuildError::new(
                format!("shapes.{name}.diameter"),
                format!("diameter {diameter} must be positive"),
                "give the diameter in m",
            ));
        }
        self.push_shape(name, Shape::Sphere { radius: 0.5 * diameter })
    }

    /// Adds a mesh shape (prepared from its surface by [`MeshShape::new`]); returns its index.
    pub fn mesh_shape(&mut self, name: &str, shape: Arc<MeshShape>) -> u32 {
        self.push_shape(name, Shape::Mesh(shape))
    }

    /// Reserves a shape index for a shape that could not be made (its error already reported
    /// by the caller), so that later indices stay aligned with the caller's names.
    pub fn failed_shape(&mut self, name: &str) -> u32 {
        self.push_shape(name, Shape::Sphere { radius: Real::NAN })
    }

    fn push_shape(&mut self, name: &str, s: Shape) -> u32 {
        self.shape_names.push(name.into());
        self.shapes.push(s);
        (self.shapes.len() - 1) as u32
    }

    /// The index of shape `k` scaled by `s`: `k` itself for s = 1 or a sphere shape (whose
    /// diameter is per particle), else a copy of the mesh shape made the first time it is
    /// asked for ([`MeshShape::scaled`]), with the same name. `None` for an unknown shape or a
    /// factor that is not positive and finite.
    pub fn scaled_shape(&mut self, k: u32, s: Real) -> Option<u32> {
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let m = match self.shapes.get(k as usize)? {
            Shape::Mesh(m) if s != 1.0 => m.clone(),
            _ => return Some(k),
        };
        if let Some(&c) = self.scaled.get(&(k, s.to_bits())) {
            return Some(c);
        }
        let name = self.shape_names[k as usize].clone();
        let c = self.push_shape(&name, Shape::Mesh(Arc::new(m.scaled(s))));
        self.scaled.insert((k, s.to_bits()), c);
        Some(c)
    }

    /// [`scaled_shape`](Self::scaled_shape) reusing a copy of shape `k` already made whose
    /// factor is within `rel` of `s` (relative); a factor within `rel` of 1 is `k` itself.
    pub fn scaled_shape_near(&mut self, k: u32, s: Real, rel: Real) -> Option<u32> {
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        if (s - 1.0).abs() <= rel {
            return self.scaled_shape(k, 1.0);
        }
        let near = self
            .scaled
            .range((k, 0)..=(k, u64::MAX))
            .find(|((_, bits), _)| (Real::from_bits(*bits) - s).abs() <= rel * s)
            .map(|(_, &c)| c);
        near.or_else(|| self.scaled_shape(k, s))
    }

    /// The scale classes of `draw`'s shapes, made now ([`crate::dist::Scale`]).
    fn make_scale_classes(&mut self, draw: &mut Draw) {
        let Some(mut sc) = draw.scale.take() else { return };
        for &(si, _) in &draw.shapes {
            match self.shapes.get(si as usize) {
                Some(Shape::Mesh(_)) => {
                    let cls = sc
                        .values
                        .iter()
                        .map(|&v| self.scaled_shape(si, v).unwrap_or(si))
                        .collect();
                    sc.classes.push((si, cls));
                }
                Some(Shape::Sphere { radius }) => sc.spheres.push((si, 2.0 * radius)),
                None => {}
            }
        }
        draw.scale = Some(sc);
    }

    /// Shape by index.
    pub fn shape(&self, k: u32) -> Option<&Shape> {
        self.shapes.get(k as usize)
    }

    /// Adds a plane wall through `point` with normal `normal` (any non-zero length) pointing to
    /// the particle side.
    pub fn plane_wall(&mut self, name: &str, point: Vec3, normal: Vec3, material: u32) {
        let ok = point.is_finite() && normal.is_finite() && normal.length() > 0.0;
        if !ok {
            self.errors.push(BuildError::new(
                format!("walls.{name}.normal"),
                "the plane needs a finite point and a non-zero normal",
                "e.g. point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0]",
            ));
            return;
        }
        self.wall_names.push(name.into());
        self.walls.push(Wall::plane(point, normal, material));
    }

    /// Adds a wall mesh (open or closed, touched from either side: LIGGGHTS's mesh walls,
    /// docs/sphere-physics.md §7.4) with coplanarity `curvature`, the cosine above which two
    /// neighbouring triangles count as one flat surface (`sphere_trimesh::CURVATURE` is
    /// LIGGGHTS's default). Spheres only touch it for now.
    pub fn mesh_wall(&mut self, name: &str, mesh: &crate::mesh::TriMesh, curvature: Real, material: u32) {
        let key = format!("walls.{name}");
        if !(curvature.is_finite() && (0.0..1.0).contains(&curvature)) {
            self.errors.push(BuildError::new(
                format!("{key}.curvature"),
                format!("the coplanarity cosine must lie in [0, 1), not {curvature}"),
                "leave it out for LIGGGHTS's default (an angle of 0.26 degrees)",
            ));
            return;
        }
        let bad = mesh.vertices.iter().any(|v| !v.is_finite())
            || mesh
                .triangles
                .iter()
                .flatten()
                .any(|&i| i as usize >= mesh.vertices.len());
        if bad || mesh.triangles.is_empty() {
            self.errors.push(BuildError::new(
                format!("{key}.file"),
                "the wall mesh needs at least one triangle, finite corners and valid corner indices",
                "check the STL file",
            ));
            return;
        }
        let m = crate::wall::MeshWall::new(mesh, curvature);
        if (0..m.surface.tris.len()).all(|t| m.surface.degenerate(t)) {
            self.errors.push(BuildError::new(
                format!("{key}.file"),
                "every triangle of the wall mesh has zero area",
                "check the STL file and its scale",
            ));
            return;
        }
        self.wall_names.push(name.into());
        self.walls.push(Wall::Mesh {
            mesh: std::sync::Arc::new(m),
            material,
        });
    }

    /// The number of walls added so far.
    pub fn wall_count(&self) -> usize {
        self.walls.len()
    }

    /// Gives the wall added last under `name` a prescribed motion (`wall::motion`; a unit
    /// axis or direction, start ≥ 0, stop after start).
    pub fn wall_motion(&mut self, name: &str, motion: crate::wall::WallMotion) {
        let Some(w) = self.wall_names.iter().rposition(|n| n == name) else {
            self.errors.push(BuildError::new(
                format!("walls.{name}.motion"),
                format!("there is no wall '{name}' to move"),
                "add the wall before its motion",
            ));
            return;
        };
        if let Err(why) = crate::wall::motion::check(&motion) {
            self.errors.push(BuildError::new(
                format!("walls.{name}.motion"),
                why,
                "e.g. motion = { rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], period = 2.0 } }",
            ));
            return;
        }
        self.wall_motions.push((w, motion));
    }

    /// Adds a group of particles with their ids. Groups of given particles are placed before
    /// packs, whose ids continue after the largest given id.
    pub fn particles(&mut self, group: &str, specs: Vec<ParticleSpec>) {
        self.check_refs(group, specs.first().map(|s| (s.shape, s.material)));
        self.groups.push((group.into(), Group::Given(specs)));
    }

    /// Adds a pack group.
    pub fn pack(&mut self, group: &str, spec: PackSpec) {
        self.errors.extend(validate::pack(group, &spec));
        self.check_refs(group, Some((spec.shape, spec.material)));
        self.groups.push((group.into(), Group::Pack(spec, None)));
    }

    /// Adds a pack group whose particles take their shape and size from `draw` (`spec.shape`
    /// is then unused); sizes come from their own stream of the seed, so that the positions of
    /// a pack of one size are those [`pack`](Self::pack) gives.
    pub fn pack_drawn(&mut self, group: &str, spec: PackSpec, mut draw: Draw) {
        self.errors.extend(validate::pack(group, &spec));
        let bad = validate::draw(group, &draw, &self.shapes);
        if bad.is_empty() {
            self.make_scale_classes(&mut draw);
        }
        self.errors.extend(bad);
        self.check_refs(group, Some((spec.shape, spec.material)));
        self.groups.push((group.into(), Group::Pack(spec, Some(draw))));
    }

    /// Adds a stream: particles inserted while the simulation runs ([`crate::insert`]). Its
    /// values are checked when the scene is built.
    pub fn stream(&mut self, group: &str, mut spec: StreamSpec) {
        let draw_errors = validate::draw(group, &spec.draw, &self.shapes);
        if draw_errors.is_empty() {
            self.make_scale_classes(&mut spec.draw);
        }
        let density = self.materials.get(spec.material as usize).map(|m| m.density);
        if let (true, Some(rho)) = (draw_errors.is_empty(), density) {
            // the stream's own values now, reported with every other error of the scene
            let (dt, g) = (self.settings.dt, self.settings.gravity);
            if let Err((key, message, hint)) = crate::insert::Stream::new(spec.clone(), dt, g, &self.shapes, rho) {
                self.errors
                    .push(BuildError::new(format!("particles.{group}.{key}"), message, hint));
            }
        }
        self.errors.extend(draw_errors);
        self.check_refs(group, Some((0, spec.material)));
        self.groups.push((group.into(), Group::Stream(spec)));
    }

    /// A warning to report with the build (a front end's remark on its input).
    pub fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// An error found by the front end (a file that does not parse, an unknown name), reported
    /// with the builder's.
    pub fn error(&mut self, e: BuildError) {
        self.errors.push(e);
    }

    fn check_refs(&mut self, group: &str, refs: Option<(u32, u32)>) {
        let Some((_, m)) = refs else { return };
        if let Some(mat) = self.materials.get(m as usize) {
            if mat.youngs_modulus.is_infinite() {
                self.errors.push(BuildError::new(
                    format!("particles.{group}.material"),
                    format!("material '{}' is rigid (infinite modulus)", mat.name),
                    "rigid materials are for walls; give particles a finite youngs_modulus",
                ));
            }
        }
    }

    /// Checks the assembled scene and returns the simulation at step 0, or every problem found.
    pub fn build(mut self) -> Result<Built, BuildErrors> {
        if !self.errors.is_empty() {
            return Err(BuildErrors(self.errors));
        }
        let (parts, groups) = self.place();
        let missing = checks::coefficients(&self, &parts);
        self.errors.extend(missing);
        if !self.errors.is_empty() {
            return Err(BuildErrors(self.errors));
        }
        let mut particles = Particles::default();
        for (init, rigid) in &parts {
            runtime::push(&mut particles, init, *rigid);
        }
        let mut shape_warnings = Vec::new();
        let mut errs = checks::shapes_supported(&self, &parts, &mut shape_warnings);
        self.warnings.extend(shape_warnings);
        let far = checks::extent(&parts);
        let spread_out = far.is_empty();
        errs.extend(far);
        errs.extend(checks::placement(&self, &parts, &groups));
        let unused = checks::unused_settings(&self, &parts);
        self.warnings.extend(unused);
        let s = &self.settings;
        let dmax = parts
            .iter()
            .map(|p| 2.0 * p.0.radius)
            .chain(
                self.streams()
                    .map(|(_, st)| 2.0 * crate::insert::largest_radius(&st.draw, &self.shapes)),
            )
            .fold(0.0, Real::max);
        let skin = s.skin.unwrap_or(if dmax > 0.0 { 0.15 * dmax } else { 1e-3 });
        let config = SimConfig {
            dt: s.dt,
            gravity: s.gravity,
            skin,
            domain: s.domain,
            contact: s.contact,
            sort_every: s.sort_every,
        };
        let default = self.default;
        let table = PairTable::new(&self.materials, |a, b| {
            self.interactions
                .get(&(a as u32, b as u32))
                .map(|x| x.1)
                .or(default)
                .unwrap_or(Interaction {
                    restitution: 1.0,
                    friction: 0.0,
                    rolling_friction: 0.0,
                })
        });
        let mut sim = Simulation::new(config, self.materials.clone(), table, particles, self.walls.clone())
            .with_shapes(self.shapes.clone());
        for &(w, m) in &self.wall_motions {
            // checked when given
            if let Err(why) = sim.set_wall_motion(w, Some(m)) {
                errs.push(BuildError::new(format!("walls.{}.motion", self.wall_names[w]), why, ""));
            }
        }
        errs.extend(self.add_streams(&mut sim));
        if s.periodic.iter().any(|&a| a) {
            if let Err(why) = sim.set_periodic(s.periodic) {
                errs.push(BuildError::new(
                    "domain.periodic",
                    why,
                    "enlarge the domain along the periodic axes, or remove the plane walls across them",
                ));
            }
        }
        if spread_out {
            errs.extend(checks::overlaps(&sim));
        }
        let t_r = checks::time_step(&sim, &mut errs, &mut self.warnings);
        if parts.is_empty() && sim.streams().is_empty() {
            self.warnings.push("the scene has no particles".into());
        }
        if !errs.is_empty() {
            return Err(BuildErrors(errs));
        }
        Ok(Built {
            sim,
            warnings: self.warnings,
            rayleigh_time: t_r,
            skin,
        })
    }

    /// Resolves the given groups and places the packs: every particle in scene order with its
    /// group index. Problems go to `self.errors`.
    fn place(&mut self) -> (Vec<Resolved>, Vec<usize>) {
        let mut parts = Vec::new();
        let mut group_of = Vec::new();
        let mut seen: BTreeMap<u64, usize> = BTreeMap::new();
        for (g, (name, group)) in self.groups.iter().enumerate() {
            let Group::Given(specs) = group else { continue };
            for s in specs {
                if let Some(&other) = seen.get(&s.id) {
                    self.errors.push(BuildError::new(
                        format!("particles.{name}"),
                        format!("particle id {} is also used in group '{}'", s.id, self.groups[other].0),
                        "ids must be unique across all particle groups",
                    ));
                    continue;
                }
                seen.insert(s.id, g);
                match runtime::resolve(s, &self.shapes, &self.materials) {
                    Ok(r) => {
                        parts.push(r);
                        group_of.push(g);
                    }
                    Err(e) => self.errors.push(BuildError::new(
                        format!("particles.{name}"),
                        e.to_string(),
                        "give finite values and known shapes and materials",
                    )),
                }
            }
        }
        // pack ids continue after the largest given id; they must not wrap around
        let mut next_id = parts.iter().map(|p| p.0.id).max().map_or(Some(1), |m| m.checked_add(1));
        for (g, (name, group)) in self.groups.iter().enumerate() {
            let Group::Pack(spec, draw) = group else { continue };
            let Some(first) = next_id.filter(|&f| f.checked_add(spec.count as u64).is_some()) else {
                self.errors.push(BuildError::new(
                    format!("particles.{name}"),
                    format!(
                        "no ids left for {} packed particles: the ids of other groups reach {}",
                        spec.count,
                        parts.iter().map(|p| p.0.id).max().unwrap_or(0)
                    ),
                    "give the particles of file groups smaller ids",
                ));
                continue;
            };
            match pack_group(spec, draw.as_ref(), &self.shapes, &self.walls, &parts, first) {
                Ok(specs) => {
                    next_id = first.checked_add(specs.len() as u64);
                    for s in specs {
                        match runtime::resolve(&s, &self.shapes, &self.materials) {
                            Ok(r) => {
                                parts.push(r);
                                group_of.push(g);
                            }
                            Err(e) => self
                                .errors
                                .push(BuildError::new(format!("particles.{name}"), e.to_string(), "")),
                        }
                    }
                }
                Err(Some(pe)) => self.errors.push(BuildError::new(
                    format!("particles.{name}"),
                    format!("placed only {} of {} particles: {}", pe.placed, pe.requested, pe.reason),
                    "enlarge the region, lower the count, or use a file group",
                )),
                Err(None) => {}
            }
        }
        (parts, group_of)
    }

    /// The stream groups: name and spec.
    fn streams(&self) -> impl Iterator<Item = (&str, &StreamSpec)> {
        self.groups.iter().filter_map(|(n, g)| match g {
            Group::Stream(s) => Some((n.as_str(), s)),
            _ => None,
        })
    }

    /// Gives `sim` the stream groups; errors name the group's key. An inlet must lie inside
    /// the domain.
    fn add_streams(&self, sim: &mut Simulation) -> Vec<BuildError> {
        let mut errs = Vec::new();
        for (name, spec) in self.streams() {
            match sim.add_stream(spec.clone()) {
                Err((key, message, hint)) => {
                    errs.push(BuildError::new(format!("particles.{name}.{key}"), message, hint))
                }
                Ok(k) => {
                    let b = sim.streams()[k].bounds();
                    if let Some(d) = &self.settings.domain {
                        if !(d.contains(b.min) && d.contains(b.max)) {
                            errs.push(BuildError::new(
                                format!("particles.{name}.inlet"),
                                format!(
                                    "the inlet's volume {:?} to {:?} reaches outside the domain",
                                    b.min.to_array(),
                                    b.max.to_array()
                                ),
                                "move the inlet inside [domain] or enlarge the domain",
                            ));
                        }
                    }
                }
            }
        }
        errs
    }

    /// Shape names in index order.
    pub fn shape_names(&self) -> &[String] {
        &self.shape_names
    }

    /// Group names in the order added.
    fn group_name(&self, g: usize) -> &str {
        &self.groups[g].0
    }
}

/// The particles of a pack group (ids from `first_id`), shapes and sizes from `draw` when
/// given; `Err(None)` when a shape has no usable size (its error is reported elsewhere).
fn pack_group(
    spec: &PackSpec,
    draw: Option<&Draw>,
    shapes: &[Shape],
    walls: &[Wall],
    parts: &[Resolved],
    first_id: u64,
) -> Result<Vec<ParticleSpec>, Option<pack::PackError>> {
    let placement = |si: u32, d: Option<Real>| {
        let r = match shapes.get(si as usize) {
            Some(Shape::Sphere { radius }) => d.map_or(*radius, |d| 0.5 * d),
            Some(Shape::Mesh(m)) => m.bounding_radius,
            None => Real::NAN,
        };
        (r > 0.0).then_some(r).ok_or(None)
    };
    // orientations from their own stream, so that they do not change the positions
    let mut orng = Rng::new(spec.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED);
    let existing: Vec<(Vec3, Real)> = parts.iter().map(|p| (p.0.pos, p.0.radius)).collect();
    let (drawn, pts) = match draw {
        None => {
            let r = placement(spec.shape, None)?;
            let pts = pack::pack(&spec.region, spec.count, r, spec.seed, &existing, walls).map_err(Some)?;
            (vec![(spec.shape, None); pts.len()], pts)
        }
        Some(draw) => {
            // refused before anything is drawn when even the smallest particles would not fit
            let r_small = crate::insert::smallest_radius(draw, shapes);
            let asked = spec.count as Real * 4.0 / 3.0 * std::f64::consts::PI * r_small.powi(3) / spec.region.volume();
            if asked.is_nan() || asked > pack::MAX_PACK_FRACTION {
                return Err(Some(pack::PackError {
                    placed: 0,
                    requested: spec.count,
                    reason: format!(
                        "{} particles of diameter at least {:e} would fill {asked:.3} of the region's volume; \
                         random placement jams near 0.38",
                        spec.count,
                        2.0 * r_small
                    ),
                }));
            }
            // sizes from their own stream of the seed
            let mut srng = Rng::new(spec.seed ^ 0xD157_5EED_0000_0001);
            let drawn: Vec<(u32, Option<Real>)> = (0..spec.count).map(|_| draw.sample(&mut srng)).collect();
            let radii = drawn
                .iter()
                .map(|&(si, d)| placement(si, d))
                .collect::<Result<Vec<_>, _>>()?;
            let pts = pack::pack_sized(&spec.region, &radii, spec.seed, &existing, walls).map_err(Some)?;
            (drawn, pts)
        }
    };
    Ok(pts
        .into_iter()
        .zip(drawn)
        .enumerate()
        .map(|(k, (c, (si, d)))| {
            let orient = match &shapes[si as usize] {
                Shape::Mesh(_) if spec.random_orientation => random_quat(&mut orng),
                _ => Quat::IDENTITY,
            };
            ParticleSpec {
                orient,
                vel: spec.velocity,
                radius: d.map(|d| 0.5 * d),
                ..ParticleSpec::new(first_id + k as u64, si, spec.material, c)
            }
        })
        .collect())
}

/// A uniformly distributed random rotation (Shoemake 1992).
pub(crate) fn random_quat(rng: &mut Rng) -> Quat {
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
