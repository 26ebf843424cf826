//! The scene file (TOML): its schema, `--set` overrides, and the defaults written back to
//! `scene.toml`. The contract is `docs/interface.md` (every key: `docs/scene.md`); semantic checks live in
//! [`crate::build`].

use crate::error::InputError;
pub use crate::scene_insert::{InletSec, ScaleSec, ShapeSel, SizeSec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A whole scene.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Time stepping and body forces.
    pub simulation: SimulationSec,
    /// Removal box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<DomainSec>,
    /// Neighbour search.
    #[serde(default)]
    pub neighbor: NeighborSec,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialSec>,
    /// Pair coefficients by entry name (`default` for every other pair).
    #[serde(default)]
    pub interactions: BTreeMap<String, InteractionSec>,
    /// Contact models.
    #[serde(default)]
    pub contact: ContactSec,
    /// Particle shapes by name.
    pub shapes: BTreeMap<String, ShapeSec>,
    /// Particle groups by name.
    #[serde(default)]
    pub particles: BTreeMap<String, GroupSec>,
    /// Walls by name.
    #[serde(default)]
    pub walls: BTreeMap<String, WallSec>,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSec,
}

/// `[simulation]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimulationSec {
    /// Time step [s].
    pub dt: f64,
    /// End time [s]; the run takes round(end_time / dt) steps.
    pub end_time: f64,
    /// Gravity vector [m/s2] (default none).
    #[serde(default)]
    pub gravity: [f64; 3],
}

/// `[domain]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DomainSec {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
    /// Axes along which the box repeats.
    #[serde(default, skip_serializing_if = "is_not_periodic")]
    pub periodic: [bool; 3],
}

fn is_not_periodic(p: &[bool; 3]) -> bool {
    !p.iter().any(|&a| a)
}

/// `[neighbor]` (a Talus extension of the contract).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NeighborSec {
    /// Verlet skin [m]; default 0.15 × the largest particle diameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
    /// Re-sort particles by cell every this many steps (0: never).
    #[serde(default = "default_sort_every")]
    pub sort_every: u64,
}

fn default_sort_every() -> u64 {
    1000
}

impl Scene {
    /// Every input file the scene names, as written (particle CSVs, mesh shapes, wall meshes).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut v = Vec::new();
        self.clone().map_input_files(|p| {
            v.push(p.to_path_buf());
            p.to_path_buf()
        });
        v
    }

    /// Replaces every input file the scene names (particle CSVs, mesh shapes, wall meshes) by
    /// `f` of it.
    pub fn map_input_files(&mut self, mut f: impl FnMut(&Path) -> PathBuf) {
        for g in self.particles.values_mut() {
            if let GroupSec::File { file, .. } = g {
                *file = f(file);
            }
        }
        for sh in self.shapes.values_mut() {
            if let ShapeSec::Mesh { file, .. } = sh {
                *file = f(file);
            }
        }
        for w in self.walls.values_mut() {
            if let WallSec::Mesh { file, .. } = w {
                *file = f(file);
            }
        }
    }
}

impl Default for NeighborSec {
    fn default() -> Self {
        NeighborSec {
            skin: None,
            sort_every: default_sort_every(),
        }
    }
}

/// `[materials.NAME]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSec {
    /// Density [kg/m3].
    pub density: f64,
    /// Young's modulus [Pa] (`inf`: rigid, walls only).
    pub youngs_modulus: f64,
    /// Poisson ratio in [0, 0.5].
    pub poisson_ratio: f64,
}

/// `[interactions.NAME]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InteractionSec {
    /// The two materials (absent for `default`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair: Option<[String; 2]>,
    /// Coefficient of restitution in (0, 1].
    pub restitution: f64,
    /// Sliding friction >= 0.
    pub friction: f64,
    /// EPSD2 rolling friction >= 0.
    #[serde(default)]
    pub rolling_friction: f64,
}

/// `[contact]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSec {
    /// Sphere–sphere and sphere–wall model.
    #[serde(default)]
    pub sphere_model: SphereModel,
    /// Mesh model.
    #[serde(default)]
    pub mesh_model: MeshModelSec,
    /// Clamp attractive normal forces to zero (LIGGGHTS `limitForce`).
    #[serde(default)]
    pub limit_force: bool,
    /// Viscous tangential damping in stick (LIGGGHTS `tangential_damping`).
    #[serde(default = "yes")]
    pub tangential_damping: bool,
}

/// `contact.sphere_model`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SphereModel {
    /// Hertz–Mindlin with tangential history (LIGGGHTS `hertz tangential history`).
    #[default]
    HertzMindlin,
}

/// `contact.mesh_model`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum MeshModelSec {
    /// The paper's eq. 7.
    #[default]
    Volumetric,
    /// The same geometry mapped to Hertz.
    VolumetricHertz,
}

impl From<MeshModelSec> for talus_core::contact::MeshModel {
    fn from(m: MeshModelSec) -> Self {
        match m {
            MeshModelSec::Volumetric => talus_core::contact::MeshModel::Volumetric,
            MeshModelSec::VolumetricHertz => talus_core::contact::MeshModel::VolumetricHertz,
        }
    }
}
fn yes() -> bool {
    true
}

impl Default for ContactSec {
    fn default() -> Self {
        ContactSec {
            sphere_model: SphereModel::HertzMindlin,
            mesh_model: MeshModelSec::Volumetric,
            limit_force: false,
            tangential_damping: true,
        }
    }
}

/// `[shapes.NAME]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSec {
    /// A sphere.
    Sphere {
        /// Diameter [m].
        diameter: f64,
    },
    /// A triangulated solid from an STL file.
    Mesh {
        /// STL file, relative to the scene file.
        file: PathBuf,
        /// Coordinate scale.
        #[serde(default = "one")]
        scale: f64,
        /// C_l of the paper's eq. 7.
        #[serde(default = "four")]
        curvature_factor: f64,
    },
}

fn one() -> f64 {
    1.0
}
fn four() -> f64 {
    4.0
}

/// `[particles.NAME]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GroupSec {
    /// Particles listed in a CSV file.
    File {
        /// CSV file, relative to the scene file.
        file: PathBuf,
        /// Shape name.
        shape: String,
        /// Material name.
        material: String,
    },
    /// Random non-overlapping placement.
    Pack {
        /// Region to fill.
        region: RegionSec,
        /// Number of particles.
        count: usize,
        /// Shape name, or a weighted mixture.
        shape: ShapeSel,
        /// Sphere diameters: one, or a distribution (default: the shape's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        diameter: Option<SizeSec>,
        /// A factor on each particle's size: one, or a distribution (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        scale: Option<ScaleSec>,
        /// Material name.
        material: String,
        /// Random seed.
        #[serde(default = "seed_one")]
        seed: u64,
        /// Initial velocity.
        #[serde(default)]
        velocity: [f64; 3],
        /// Random orientation (mesh shapes).
        #[serde(default)]
        random_orientation: bool,
    },
    /// Continuous insertion through an inlet (talus-core `insert`).
    Stream {
        /// Where particles enter.
        inlet: InletSec,
        /// Particles per second (or `mass_flow`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rate: Option<f64>,
        /// Kilograms per second (or `rate`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mass_flow: Option<f64>,
        /// Shape name, or a weighted mixture.
        shape: ShapeSel,
        /// Sphere diameters: one, or a distribution (default: the shape's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        diameter: Option<SizeSec>,
        /// A factor on each particle's size: one, or a distribution (default 1).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        scale: Option<ScaleSec>,
        /// Material name.
        material: String,
        /// Initial velocity [m/s].
        #[serde(default)]
        velocity: [f64; 3],
        /// Time of the first insertion [s].
        #[serde(default)]
        start: f64,
        /// No insertion from this time on [s] (default: never stops).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        stop: Option<f64>,
        /// Seconds between insertions (default: from the speed).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        every: Option<f64>,
        /// Random seed.
        #[serde(default = "seed_one")]
        seed: u64,
        /// Random orientation (mesh shapes).
        #[serde(default)]
        random_orientation: bool,
    },
}

fn seed_one() -> u64 {
    1
}

/// A placement region.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionSec {
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
    },
    /// Cylinder.
    Cylinder {
        /// Centre of the base disc.
        base: [f64; 3],
        /// Axis direction.
        axis: [f64; 3],
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
    },
}

/// `[walls.NAME]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WallSec {
    /// Infinite plane; particles live on the side the normal points to.
    Plane {
        /// A point of the plane.
        point: [f64; 3],
        /// Normal (any length but zero).
        normal: [f64; 3],
        /// Material name.
        material: String,
        /// Prescribed motion.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<MotionSec>,
    },
    /// STL surface.
    Mesh {
        /// STL file.
        file: PathBuf,
        /// Coordinate scale.
        #[serde(default = "one")]
        scale: f64,
        /// Material name.
        material: String,
        /// Angle [degrees] below which two neighbouring triangles count as one flat surface
        /// (LIGGGHTS's `curvature`; default 0.2563, the angle of LIGGGHTS's cosine 1 − 1e-5).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        curvature: Option<f64>,
        /// Prescribed motion.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        motion: Option<MotionSec>,
    },
}

/// `motion = { ... }` of a wall: one of `velocity`, `rotate`, `oscillate`, and when it runs.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionSec {
    /// Constant velocity [m/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Rotation about an axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<RotateSec>,
    /// Back and forth along a direction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oscillate: Option<OscillateSec>,
    /// Time the motion starts [s] (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Time it stops [s] (default: never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<f64>,
}

/// `rotate = { origin, axis, omega | period }`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RotateSec {
    /// A point of the axis.
    pub origin: [f64; 3],
    /// The axis (any length but zero); the rotation is right-handed about it.
    pub axis: [f64; 3],
    /// Angular speed [rad/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Or the period of one turn [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
}

/// `oscillate = { direction, amplitude, frequency }`: offset A sin(2π f t) along the direction.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OscillateSec {
    /// Direction (any length but zero).
    pub direction: [f64; 3],
    /// Amplitude [m].
    pub amplitude: f64,
    /// Frequency [Hz].
    pub frequency: f64,
}

/// `[output]`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSec {
    /// Output directory, relative to the working directory (`--out` overrides).
    #[serde(default = "default_dir")]
    pub dir: PathBuf,
    /// Seconds between snapshots (VTK files and stats rows); default end_time / 20.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<f64>,
    /// Write the VTK series.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// Per-particle trace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace: Option<TraceSec>,
    /// Checkpoint interval [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_every: Option<f64>,
}

fn default_dir() -> PathBuf {
    PathBuf::from("out")
}

impl Default for OutputSec {
    fn default() -> Self {
        OutputSec {
            dir: default_dir(),
            every: None,
            vtk: true,
            trace: None,
            checkpoint_every: None,
        }
    }
}

/// `[output] trace = { ids = [...], every_steps = N }`
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TraceSec {
    /// Particle ids to trace.
    pub ids: Vec<u64>,
    /// Steps between rows.
    #[serde(default = "every_one")]
    pub every_steps: u64,
}

fn every_one() -> u64 {
    1
}

/// A parsed scene with where it came from.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// The scene file.
    pub path: PathBuf,
    /// Directory that relative paths in the scene are resolved against.
    pub base_dir: PathBuf,
    /// Group and wall names in the order they appear in the file.
    pub order: Vec<String>,
}

impl LoadedScene {
    /// Resolves a path of the scene against the scene file's directory.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }
}

/// Reads a scene file and applies `--set KEY=VALUE` overrides.
pub fn load(path: &Path, sets: &[String]) -> Result<LoadedScene, InputError> {
    let text = crate::text::read(path, "the scene file", "check the path and permissions")?;
    parse(&text, path, sets)
}

/// Parses scene text (`path` is used for messages and relative paths).
pub fn parse(text: &str, path: &Path, sets: &[String]) -> Result<LoadedScene, InputError> {
    let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
        let hint = if e.message().contains("overflow") {
            "TOML integers are 64-bit: at most 9223372036854775807; write a smaller number"
        } else {
            "fix the syntax at the line shown"
        };
        InputError::new(path, "", format!("not valid TOML: {e}"), hint)
    })?;
    for s in sets {
        apply_set(&mut doc, s)
            .map_err(|(msg, hint)| InputError::new(Path::new(""), format!("--set {s}"), msg, hint))?;
    }
    let edited = doc.to_string();
    let scene: Scene = toml::from_str(&edited).map_err(|e| {
        let what = e.message().to_string();
        let src = if sets.is_empty() {
            String::new()
        } else {
            format!(" (after --set {})", sets.join(", --set "))
        };
        if let Some(err) = locate_error(&edited, &what, e.span(), path, &src) {
            return err;
        }
        let line = e
            .span()
            .map(|sp| {
                format!(
                    "line {}",
                    edited[..sp.start.min(edited.len())].matches('\n').count() + 1
                )
            })
            .unwrap_or_default();
        let snippet: Vec<String> = e
            .to_string()
            .lines()
            .filter(|l| l.contains('|'))
            .map(str::to_string)
            .collect();
        let hint = if what.contains("unknown variant") {
            "use one of the values listed (docs/scene.md lists every key and its values)"
        } else if what.contains("unknown field") {
            "remove or rename the key; the keys are listed in docs/scene.md"
        } else if what.contains("missing field") {
            "add the missing key (docs/scene.md lists every key and its default)"
        } else {
            "give the value the type shown (numbers as 1.0 or 1e-6, vectors as [x, y, z])"
        };
        InputError::new(
            path,
            line,
            format!("{}{}\n{}", what.trim(), src, snippet.join("\n")),
            hint,
        )
    })?;
    let mut order = Vec::new();
    for table in ["particles", "walls"] {
        if let Some(t) = doc.get(table).and_then(|t| t.as_table_like()) {
            for (k, _) in t.iter() {
                order.push(format!("{table}.{k}"));
            }
        }
    }
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base_dir = if base_dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        base_dir
    };
    Ok(LoadedScene {
        scene,
        path: path.to_path_buf(),
        base_dir,
        order,
    })
}

/// A leaf of the document that a serde message points at: the value it quotes, or the key it
/// names.
#[derive(Clone, Copy)]
enum Needle<'a> {
    Float(f64),
    Integer(f64),
    Str(&'a str),
    Bool(bool),
    Key(&'a str),
}

/// What serde's message quotes: `floating point `1e9``, `integer `-5``, `string "x"`,
/// `boolean `true``, or `unknown field `cout``.
fn needle(what: &str) -> Option<Needle<'_>> {
    let tick = || what.split('`').nth(1);
    if what.starts_with("unknown field") {
        return tick().map(Needle::Key);
    }
    let rest = what
        .strip_prefix("invalid type: ")
        .or_else(|| what.strip_prefix("invalid value: "))?;
    if rest.starts_with("floating point") {
        tick()?.parse().ok().map(Needle::Float)
    } else if rest.starts_with("integer") {
        tick()?.parse().ok().map(Needle::Integer)
    } else if rest.starts_with("boolean") {
        tick()?.parse().ok().map(Needle::Bool)
    } else if let Some(r) = rest.strip_prefix("string \"") {
        r.rfind('"').map(|end| Needle::Str(&r[..end]))
    } else {
        None
    }
}

/// A value of the wrong type, or an unknown key, inside a tagged table (`[particles.X]`,
/// `[shapes.X]`, `[walls.X]`): serde names the value but only the table's line. This finds the
/// key inside `span` (the table) that holds that value, and names it, its line and what to
/// write, e.g. `particles.pour.count = 1e9 is written as a floating-point number, but it must
/// be a whole number; fix: write ... count = 1000000000`.
fn locate_error(
    text: &str,
    what: &str,
    span: Option<std::ops::Range<usize>>,
    path: &Path,
    src: &str,
) -> Option<InputError> {
    let want = needle(what)?;
    let doc = toml_edit::Document::parse(text).ok()?;
    let mut found = Vec::new();
    find_leaves(doc.as_table(), "", want, &mut found);
    // serde's span is the value itself, or the header of the tagged table holding it: the
    // first match at or after its start
    if let Some(sp) = &span {
        found.retain(|(_, r)| r.start >= sp.start);
    }
    found.sort_by_key(|(_, r)| r.start);
    let (key, at) = found.into_iter().next()?;
    let line = text[..at.start.min(text.len())].matches('\n').count() + 1;
    let written = text.get(at.clone()).unwrap_or("").trim().to_string();
    let expected = what.split("expected ").nth(1).unwrap_or("").trim().to_string();
    let whole = ["usize", "u64", "u32", "an integer"]
        .iter()
        .any(|w| expected.starts_with(w));
    let (message, hint) = match want {
        Needle::Key(k) => (
            format!(
                "unknown field `{k}` in [{}]{src}",
                key.rsplit_once('.').map_or("", |(t, _)| t)
            ),
            format!("remove or rename it; {}", expected_keys(&expected)),
        ),
        Needle::Float(x) if whole => (
            format!("{key} = {written} is written as a floating-point number, but it must be a whole number{src}"),
            format!(
                "write a whole number without a decimal point or exponent, e.g. {key} = {}",
                if x.fract() == 0.0 && (0.0..1.8e19).contains(&x) {
                    format!("{}", x as u64)
                } else {
                    "10".to_string()
                }
            ),
        ),
        Needle::Integer(x) if whole && x < 0.0 => (
            format!("{key} = {written} is negative, but it must be a whole number >= 0{src}"),
            format!("give {key} a value of 0 or more"),
        ),
        _ => (
            format!("{key} = {written}: {}{src}", what.trim()),
            match expected.as_str() {
                e if e.starts_with("f64") => "write a number such as 1.0 or 1e-6 (without quotes)".to_string(),
                e if e.contains("string") => "write a string in quotes, e.g. \"ball\"".to_string(),
                e if e.contains("bool") => "write true or false".to_string(),
                _ if whole => "write a whole number such as 10".to_string(),
                e => format!("give a value of the type shown ({e})"),
            },
        ),
    };
    Some(InputError::new(path, format!("line {line}"), message, hint))
}

/// "one of `a`, `b`" from serde's "expected one of ..." (or a pointer to docs/scene.md).
fn expected_keys(expected: &str) -> String {
    if expected.starts_with("one of") {
        format!(
            "the keys here are {}",
            expected.trim_start_matches("one of").trim().replace('`', "")
        )
    } else {
        "the keys are listed in docs/scene.md".to_string()
    }
}

/// Every leaf of `table` matching `want` (a value, or a key name), with its dotted key and the
/// span of the value (of the key, for a key name).
fn find_leaves(
    table: &dyn toml_edit::TableLike,
    prefix: &str,
    want: Needle,
    out: &mut Vec<(String, std::ops::Range<usize>)>,
) {
    for (k, item) in table.iter() {
        let key = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        if let Needle::Key(name) = want {
            if k == name {
                if let Some(span) = table.key(k).and_then(|kk| kk.span()) {
                    out.push((key.clone(), span));
                }
            }
        }
        match item {
            toml_edit::Item::Value(v) => find_in_value(v, &key, want, out),
            toml_edit::Item::Table(t) => find_leaves(t, &key, want, out),
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    find_leaves(t, &format!("{key}[{i}]"), want, out);
                }
            }
            toml_edit::Item::None => {}
        }
    }
}

fn find_in_value(v: &toml_edit::Value, key: &str, want: Needle, out: &mut Vec<(String, std::ops::Range<usize>)>) {
    let hit = match (v, want) {
        (toml_edit::Value::Float(f), Needle::Float(x)) => *f.value() == x,
        (toml_edit::Value::Integer(i), Needle::Integer(x)) => *i.value() as f64 == x,
        (toml_edit::Value::String(s), Needle::Str(x)) => s.value() == x,
        (toml_edit::Value::Boolean(b), Needle::Bool(x)) => *b.value() == x,
        (toml_edit::Value::InlineTable(t), _) => {
            find_leaves(t, key, want, out);
            false
        }
        (toml_edit::Value::Array(a), _) => {
            for (i, x) in a.iter().enumerate() {
                find_in_value(x, &format!("{key}[{i}]"), want, out);
            }
            false
        }
        _ => false,
    };
    if hit {
        if let Some(span) = v.span() {
            out.push((key.to_string(), span));
        }
    }
}

/// Applies one `KEY=VALUE`: every table on the path must exist; the last key may be new (the
/// schema then decides whether it is allowed). VALUE is TOML; a bare word is a string.
fn apply_set(doc: &mut toml_edit::DocumentMut, s: &str) -> Result<(), (String, String)> {
    let (key, value) = s.split_once('=').ok_or_else(|| {
        (
            "expected KEY=VALUE".to_string(),
            "write e.g. --set simulation.dt=1e-5".to_string(),
        )
    })?;
    let key = key.trim();
    let value = value.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err((
            format!("bad key path '{key}'"),
            "use a dotted path such as interactions.default.friction".into(),
        ));
    }
    let parsed: toml_edit::Value = match format!("v = {value}").parse::<toml_edit::DocumentMut>() {
        Ok(d) => d["v"]
            .as_value()
            .cloned()
            .ok_or_else(|| ("bad value".to_string(), String::new()))?,
        Err(_) => toml_edit::Value::from(value),
    };
    let mut item: &mut toml_edit::Item = doc.as_item_mut();
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let tbl = item.as_table_like_mut().ok_or_else(|| {
            (
                format!("'{}' is not a table", parts[..k].join(".")),
                "only keys inside tables can be set".to_string(),
            )
        })?;
        if last {
            tbl.insert(part, toml_edit::Item::Value(parsed));
            return Ok(());
        }
        if tbl.get(part).is_none() {
            return Err((
                format!("unknown path: the scene has no '{}'", parts[..=k].join(".")),
                "--set changes values of tables that exist in the scene; check the spelling".into(),
            ));
        }
        item = tbl.get_mut(part).expect("checked above");
    }
    Ok(())
}

/// The scene as TOML text (for `scene.toml` in the output directory).
pub fn to_toml(scene: &Scene) -> String {
    toml::to_string_pretty(scene).unwrap_or_else(|e| format!("# could not serialise the scene: {e}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
[simulation]
dt = 1e-6
end_time = 0.01
gravity = [0.0, -9.81, 0.0]
[materials.glass]
density = 2500.0
youngs_modulus = 1e8
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.3
[shapes.ball]
kind = "sphere"
diameter = 0.01
[particles.b]
kind = "pack"
region = { box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] } }
count = 10
shape = "ball"
material = "glass"
[particles.a]
kind = "file"
file = "a.csv"
shape = "ball"
material = "glass"
"#;

    #[test]
    fn parses_with_defaults_and_keeps_file_order() {
        let s = parse(MIN, Path::new("dir/scene.toml"), &[]).unwrap();
        assert_eq!(s.scene.simulation.dt, 1e-6);
        assert_eq!(s.scene.interactions["default"].rolling_friction, 0.0);
        assert!(s.scene.contact.tangential_damping);
        assert_eq!(s.order, vec!["particles.b", "particles.a"]);
        assert_eq!(s.resolve(Path::new("a.csv")), PathBuf::from("dir/a.csv"));
        // defaults are written back
        let text = to_toml(&s.scene);
        assert!(text.contains("sphere_model = \"hertz_mindlin\""), "{text}");
        let again = parse(&text, Path::new("x.toml"), &[]).unwrap();
        assert_eq!(again.scene, s.scene);
    }

    #[test]
    fn set_overrides_values_and_rejects_unknown_paths() {
        let sets = vec![
            "simulation.dt=1e-5".to_string(),
            "interactions.default.friction=0.0".to_string(),
            "particles.a.file=other.csv".to_string(),
            "interactions.default.rolling_friction=0.1".to_string(),
        ];
        let s = parse(MIN, Path::new("scene.toml"), &sets).unwrap();
        assert_eq!(s.scene.simulation.dt, 1e-5);
        assert_eq!(s.scene.interactions["default"].friction, 0.0);
        assert_eq!(s.scene.interactions["default"].rolling_friction, 0.1);
        match &s.scene.particles["a"] {
            GroupSec::File { file, .. } => assert_eq!(file, &PathBuf::from("other.csv")),
            _ => panic!(),
        }
        let e = parse(MIN, Path::new("scene.toml"), &["simulaton.dt=1".into()]).unwrap_err();
        assert!(e.to_string().contains("unknown path"), "{e}");
        let e = parse(MIN, Path::new("scene.toml"), &["simulation.dtt=1".into()]).unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let e = parse(MIN, Path::new("scene.toml"), &["simulation.dt".into()]).unwrap_err();
        assert!(e.to_string().contains("KEY=VALUE"), "{e}");
    }

    #[test]
    fn unknown_key_names_the_line_and_wrong_type_is_explained() {
        let bad = MIN.replace("friction = 0.3", "friction = 0.3\nfriktion = 1.0");
        let e = parse(&bad, Path::new("s.toml"), &[]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("s.toml") && msg.contains("friktion") && msg.contains("line 13"),
            "{msg}"
        );
        let bad = MIN.replace("dt = 1e-6", "dt = \"fast\"");
        let msg = parse(&bad, Path::new("s.toml"), &[]).unwrap_err().to_string();
        assert!(msg.contains("line 3") && msg.contains("fix:"), "{msg}");
        // a whole number written as a float, or negative: the key and its line are named
        let bad = MIN.replace("count = 10", "count = 1e9");
        let e = parse(&bad, Path::new("s.toml"), &[]).unwrap_err();
        assert_eq!(e.location, "line 19", "{e}");
        assert!(
            e.message.contains("particles.b.count = 1e9") && e.hint.contains("count = 1000000000"),
            "{e}"
        );
        let e = parse(&MIN.replace("count = 10", "count = -5"), Path::new("s.toml"), &[]).unwrap_err();
        assert!(e.message.contains("particles.b.count = -5 is negative"), "{e}");
        let e = parse(MIN, Path::new("s.toml"), &["particles.b.seed=2.5".into()]).unwrap_err();
        assert!(
            e.message.contains("particles.b.seed = 2.5") && e.message.contains("--set"),
            "{e}"
        );
        let e = parse(
            &MIN.replace("count = 10", "count = 99999999999999999999"),
            Path::new("s.toml"),
            &[],
        )
        .unwrap_err();
        assert!(e.hint.contains("64-bit"), "{e}");
        let msg = parse("[simulation\n", Path::new("s.toml"), &[])
            .unwrap_err()
            .to_string();
        assert!(msg.contains("not valid TOML"), "{msg}");
        let msg = parse(
            &MIN.replace("kind = \"pack\"", "kind = \"heap\""),
            Path::new("s.toml"),
            &[],
        )
        .unwrap_err()
        .to_string();
        assert!(msg.contains("heap"), "{msg}");
    }
}
