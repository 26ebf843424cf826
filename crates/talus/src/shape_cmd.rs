//! `talus mass`, `talus lambda` and `talus overlap`: what Talus computes from an STL shape on its
//! own.

use std::path::Path;
use talus_core::geometry::convex::{overlap_convex, overlap_halfspace, ClipScratch, ConvexPolyhedron};
use talus_core::geometry::nonconvex::{halfspace_regions, overlap_regions, Parts, View};
use talus_core::mesh::decompose::decompose;
use talus_core::mesh::lambda::{volume_fractions, Grid};
use talus_core::mesh::mass::mass_properties;
use talus_core::mesh::TriMesh;
use talus_core::{Quat, Vec3};
use talus_io::vtk::{write_image_vti_file, DataArray};

/// Reads, scales and checks a mesh; prints the repairs as warnings. Exit code 2 on failure.
fn load(path: &Path, scale: f64) -> Result<TriMesh, u8> {
    load_with_precision(path, scale).map(|m| m.0)
}

/// [`load`], with the precision of the file's coordinates (a length).
fn load_with_precision(path: &Path, scale: f64) -> Result<(TriMesh, f64), u8> {
    if !(scale > 0.0 && scale.is_finite()) {
        errln!("error: --scale {scale}: must be positive\n  fix: e.g. --scale 0.001 for a file in mm");
        return Err(2);
    }
    let file = talus_io::stl::read_mesh_file(path, scale, "--scale").map_err(|e| {
        errln!("error: {e}");
        2u8
    })?;
    for w in file.warnings {
        errln!("warning: {}: {w}", path.display());
    }
    Ok((file.mesh, file.precision))
}

/// Exit code 2, with a message naming `what`, when a result to print is not finite (no NaN or
/// infinity is ever printed).
fn finite_outputs(path: &Path, what: &str, values: &[f64]) -> Result<(), u8> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    errln!(
        "error: {}: the results overflow the range of f64 (a value is not finite)\n  fix: choose smaller {what}",
        path.display()
    );
    Err(2)
}

fn fmt3(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

pub fn mass(path: &Path, density: f64, scale: f64, json: bool) -> u8 {
    if !(density > 0.0 && density.is_finite()) {
        errln!("error: --density {density}: must be positive\n  fix: give the density in kg/m3");
        return 2;
    }
    let (mesh, precision) = match load_with_precision(path, scale) {
        Ok(m) => m,
        Err(c) => return c,
    };
    let mp = mass_properties(&mesh);
    let convexity = Convexity::of(&mesh, precision);
    if let Err(c) = finite_outputs(
        path,
        "--density and --scale",
        &[
            mp.volume * density,
            (mp.inertia * density)
                .abs()
                .to_cols_array()
                .iter()
                .fold(0.0f64, |a, &b| a.max(b)),
        ],
    ) {
        return c;
    }
    let inertia = mp.inertia * density;
    let rows = [inertia.row(0), inertia.row(1), inertia.row(2)];
    let moments = mp.principal_moments * density;
    let axes = [
        mp.principal_axes.col(0),
        mp.principal_axes.col(1),
        mp.principal_axes.col(2),
    ];
    if json {
        let v = serde_json::json!({
            "volume": mp.volume,
            "mass": mp.volume * density,
            "center_of_mass": mp.centroid.to_array(),
            "inertia": rows.map(|r| r.to_array()),
            "principal_moments": moments.to_array(),
            "principal_axes": axes.map(|a| a.to_array()),
            "triangles": mesh.triangles.len(),
            "convex": convexity.json(),
        });
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        outln!("volume = {:?}", mp.volume);
        outln!("mass = {:?}", mp.volume * density);
        outln!("center_of_mass = {}", fmt3(mp.centroid));
        outln!("inertia = [{}, {}, {}]", fmt3(rows[0]), fmt3(rows[1]), fmt3(rows[2]));
        outln!("principal_moments = {}", fmt3(moments));
        outln!(
            "principal_axes = [{}, {}, {}]",
            fmt3(axes[0]),
            fmt3(axes[1]),
            fmt3(axes[2])
        );
        outln!("convex = {}", convexity.text());
    }
    0
}

/// Whether a shape is convex as the contact model sees it (`talus mass` reports it, so that a
/// user learns before writing a scene).
enum Convexity {
    /// Convex to round-off: its polygon faces.
    Exact(usize),
    /// Convex to the file's precision: the hull's faces and the gap.
    Hull(usize, String),
    /// Not convex: why, and how far; the parts of its convex decomposition (or why it failed).
    No(String, Result<usize, String>),
}

impl Convexity {
    fn of(mesh: &TriMesh, precision: f64) -> Self {
        match ConvexPolyhedron::from_mesh_within(mesh, precision) {
            Ok((p, None)) => Convexity::Exact(p.faces.len()),
            Ok((p, Some(gap))) => Convexity::Hull(p.faces.len(), gap.describe()),
            Err(e) => Convexity::No(e.describe(), decompose(mesh).map(|d| d.parts.len())),
        }
    }

    fn json(&self) -> serde_json::Value {
        match self {
            Convexity::Exact(f) => serde_json::json!({"status": "exact", "faces": f}),
            Convexity::Hull(f, why) => serde_json::json!({"status": "to_file_precision", "faces": f, "detail": why}),
            Convexity::No(why, Ok(n)) => serde_json::json!({"status": "no", "detail": why, "parts": n}),
            Convexity::No(why, Err(e)) => {
                serde_json::json!({"status": "no", "detail": why, "parts": null, "decomposition_error": e})
            }
        }
    }

    fn text(&self) -> String {
        match self {
            Convexity::Exact(f) => format!("exact ({f} faces)"),
            Convexity::Hull(f, why) => {
                format!("to the file's precision ({why}); contacts use its convex hull ({f} faces)")
            }
            Convexity::No(why, Ok(n)) => format!("no ({why}); contacts use its exact convex decomposition ({n} parts)"),
            Convexity::No(why, Err(e)) => {
                format!("no ({why}); its convex decomposition failed ({e}): it cannot be a particle")
            }
        }
    }
}

/// Numbers separated by commas, each finite.
fn numbers(s: &str, form: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|x| crate::args::number(x).map_err(|_| format!("'{s}' is not {form} (with finite numbers)")))
        .collect()
}

/// `v` scaled so that its largest component is ±1 (keeps the direction of any finite
/// non-zero vector, however small or large), or `None` for a zero vector.
fn direction(v: Vec3) -> Option<Vec3> {
    let m = v.abs().max_element();
    (m > 0.0).then(|| (v / m).normalize())
}

/// Parses "x,y,z" (each component at most [`crate::args::MAX_LENGTH`] in size).
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v = numbers(s, "x,y,z")?;
    if v.len() != 3 {
        return Err(format!("'{s}' is not three numbers x,y,z"));
    }
    let max = crate::args::MAX_LENGTH;
    if v.iter().any(|x| x.abs() > max) {
        return Err(format!("'{s}': each component must lie within ±{max:e}"));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// Parses "ax,ay,az,deg" into a rotation (any non-zero axis, any finite angle).
pub fn parse_rotation(s: &str) -> Result<Quat, String> {
    let v = numbers(s, "ax,ay,az,deg")?;
    if v.len() != 4 {
        return Err(format!("'{s}' is not four numbers ax,ay,az,deg"));
    }
    let Some(axis) = direction(Vec3::new(v[0], v[1], v[2])) else {
        return Err(format!("'{s}': the rotation axis is zero"));
    };
    // reduce the angle first: to_radians of a huge angle is still finite, but sin/cos of it
    // lose every digit; the turn it describes is the angle modulo 360
    Ok(Quat::from_axis_angle(axis, v[3].rem_euclid(360.0).to_radians()))
}

pub fn lambda(path: &Path, cell: f64, scale: f64, translate: Vec3, rotate: Quat, out: &Path, json: bool) -> u8 {
    if !(cell > 0.0 && cell.is_finite()) {
        errln!(
            "error: --cell {cell}: must be positive\n  fix: give the grid cell size in the units of the (scaled) mesh"
        );
        return 2;
    }
    if out.exists() && talus_io::rundir::same_file(out, path) {
        errln!(
            "error: --out {}: is the input mesh {}; lambda would write over it\n  fix: choose another --out path, e.g. {}",
            out.display(),
            path.display(),
            path.with_extension("vti").display()
        );
        return 2;
    }
    let mesh = match load(path, scale) {
        Ok(m) => m,
        Err(c) => return c,
    };
    // pose as for `talus overlap`: rotate about the centre of mass, then translate
    let c = mass_properties(&mesh).centroid;
    let posed = mesh.map(|v| c + rotate * (v - c) + translate);
    let mp = mass_properties(&posed);
    let (lo, hi) = posed.bounds();
    if let Err(msg) = check_grid(lo, hi, cell) {
        errln!("error: --cell {cell:e}: {msg}");
        return 2;
    }
    let grid = Grid::covering(lo, hi, cell);
    let lam = volume_fractions(&posed, &grid);
    let h3 = cell * cell * cell;
    let sum: f64 = lam.iter().sum::<f64>() * h3;
    let rel = (sum - mp.volume) / mp.volume;
    if let Err(c) = finite_outputs(path, "--scale, --translate or a larger --cell", &[sum, mp.volume, rel]) {
        return c;
    }
    if let Err(e) = write_image_vti_file(
        out,
        grid.origin.to_array(),
        grid.cell,
        grid.dims,
        &[DataArray::F64 {
            name: "lambda",
            data: &lam,
        }],
    ) {
        errln!("error: cannot write {e}\n  fix: choose a writable --out path on a disk with free space");
        return 2;
    }
    if json {
        let v = serde_json::json!({
            "cells": grid.dims, "origin": grid.origin.to_array(), "cell": cell,
            "lambda_volume": sum, "mesh_volume": mp.volume, "relative_difference": rel,
            "out": out.display().to_string(),
        });
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        outln!(
            "cells={}x{}x{} lambda_volume={:?} mesh_volume={:?} relative_difference={:.2e} -> {}",
            grid.dims[0],
            grid.dims[1],
            grid.dims[2],
            sum,
            mp.volume,
            rel,
            out.display()
        );
    }
    0
}

/// Largest grid `talus lambda` makes (interface.md).
pub const MAX_GRID_CELLS: f64 = 2e8;

/// Checks the grid of cubic cells of size `cell` covering `lo..hi` before it is made: at
/// most [`MAX_GRID_CELLS`] cells, a cell at most 1000 times the box's size (a cell volume
/// that stays finite), and coordinates at most 1e15 cells from the origin (so that cell
/// indices are exact).
fn check_grid(lo: Vec3, hi: Vec3, cell: f64) -> Result<(), String> {
    let ext = hi - lo;
    let size = ext.length();
    if cell > 1e3 * size {
        return Err(format!(
            "a cell is more than 1000 times the size of the posed mesh ({size:.3e} across)\n  fix: use a cell smaller than the mesh, e.g. --cell {:.1e}",
            size / 50.0
        ));
    }
    let n: f64 = (0..3).map(|a| (ext[a] / cell).ceil().max(1.0) + 2.0).product();
    if n > MAX_GRID_CELLS {
        let suggest = cell * (n / MAX_GRID_CELLS).cbrt() * 1.01;
        return Err(format!(
            "the grid would have about {n:.3e} cells, above the limit of {MAX_GRID_CELLS:e}\n  fix: use a larger cell, at least --cell {suggest:.3e}"
        ));
    }
    let far = lo.abs().max(hi.abs()).max_element();
    if far / cell > 1e15 {
        return Err(format!(
            "the mesh lies {far:.3e} from the origin, more than 1e15 cells away (cell indices would not be exact)\n  fix: use a larger --cell, or translate the mesh nearer to the origin"
        ));
    }
    Ok(())
}

/// The first argument of `talus overlap`: a mesh file or a solid half-space.
#[derive(Clone, Debug)]
pub enum OverlapA {
    /// An STL file.
    Mesh(std::path::PathBuf),
    /// The half-space n·x < d.
    Plane(Vec3, f64),
}

/// Parses `plane:nx,ny,nz,d` or a path.
pub fn parse_overlap_a(s: &str) -> Result<OverlapA, String> {
    match s.strip_prefix("plane:") {
        None => Ok(OverlapA::Mesh(s.into())),
        Some(rest) => {
            let v = numbers(rest, "plane:nx,ny,nz,d")
                .map_err(|_| format!("'{s}' is not plane:nx,ny,nz,d with four finite numbers"))?;
            if v.len() != 4 {
                return Err(format!("'{s}' is not plane:nx,ny,nz,d with four finite numbers"));
            }
            let n = Vec3::new(v[0], v[1], v[2]);
            let Some(unit) = direction(n) else {
                return Err(format!("'{s}': the plane normal is zero"));
            };
            // n·x < d  <=>  unit·x < d / |n|, with |n| = m |n/m| computed without overflow
            let m = n.abs().max_element();
            let d = (v[3] / m) / (n / m).length();
            let max = crate::args::MAX_LENGTH;
            if d.is_nan() || d.abs() > max {
                return Err(format!("'{s}': the plane lies {d:e} from the origin, beyond ±{max:e}"));
            }
            Ok(OverlapA::Plane(unit, d))
        }
    }
}

/// A body as the contact model sees it: a convex polyhedron, or the convex parts of a
/// non-convex mesh.
enum Body {
    Convex(ConvexPolyhedron),
    Parts(Parts),
}

impl Body {
    fn view(&self) -> View<'_> {
        match self {
            Body::Convex(c) => View::convex(c),
            Body::Parts(p) => p.view(),
        }
    }
}

/// The mesh as a convex polyhedron (its hull when it is convex only to the file's precision,
/// with a warning), else as its exact convex decomposition; exit code 2 when neither can be
/// made.
fn body(path: &Path, (mesh, precision): &(TriMesh, f64)) -> Result<Body, u8> {
    match ConvexPolyhedron::from_mesh_within(mesh, *precision) {
        Ok((p, gap)) => {
            if let Some(gap) = gap {
                errln!(
                    "warning: {}: the mesh is convex only to the file's precision: {}; its convex hull is used",
                    path.display(),
                    gap.describe()
                );
            }
            Ok(Body::Convex(p))
        }
        Err(why) => match decompose(mesh) {
            Ok(d) => Ok(Body::Parts(Parts::new(d))),
            Err(e) => {
                errln!(
                    "error: {}: {}, and its convex decomposition failed: {e}\n  fix: check that the mesh is closed, outward and not self-intersecting",
                    path.display(),
                    why.describe()
                );
                Err(2)
            }
        },
    }
}

pub fn overlap(a: &OverlapA, b_path: &Path, scale: f64, translate: Vec3, rotate: Quat, json: bool) -> u8 {
    let b_file = match load_with_precision(b_path, scale) {
        Ok(m) => m,
        Err(c) => return c,
    };
    let b = match body(b_path, &b_file) {
        Ok(c) => c,
        Err(c) => return c,
    };
    // B is rotated about its centre of mass, then translated: y ↦ q y + t
    let c = mass_properties(&b_file.0).centroid;
    let t = c + translate - rotate * c;
    // (volume, centroid, vector area S from B toward A), all in the common (A's file) frame
    let scratch = &mut ClipScratch::default();
    let found: Vec<(f64, Vec3, Vec3)> = match a {
        OverlapA::Plane(n, d) => {
            let inv = rotate.inverse();
            let (n_b, d_b) = (inv * *n, *d - n.dot(t));
            match &b {
                Body::Convex(b) => overlap_halfspace(b, n_b, d_b, scratch)
                    .map(|o| (o.volume, o.centroid, o.area_vector))
                    .into_iter()
                    .collect::<Vec<_>>(),
                Body::Parts(_) => halfspace_regions(b.view(), n_b, d_b, scratch)
                    .into_iter()
                    .map(|r| (r.volume, r.centroid, r.area_vector))
                    .collect(),
            }
            .into_iter()
            .map(|(v, c, s)| (v, rotate * c + t, rotate * s))
            .collect()
        }
        OverlapA::Mesh(path) => {
            let a_file = match load_with_precision(path, scale) {
                Ok(m) => m,
                Err(c) => return c,
            };
            let a = match body(path, &a_file) {
                Ok(c) => c,
                Err(c) => return c,
            };
            // S points from B into A (the force on A): the force on B is −S
            match (&a, &b) {
                (Body::Convex(a), Body::Convex(b)) => overlap_convex(a, b, rotate, t, scratch)
                    .map(|o| (o.volume, o.centroid, -o.area_vector))
                    .into_iter()
                    .collect(),
                _ => overlap_regions(a.view(), b.view(), rotate, t, scratch)
                    .into_iter()
                    .map(|r| (r.volume, r.centroid, -r.area_vector))
                    .collect(),
            }
        }
    };
    // every region with volume, engulfed ones (no surface across, S = 0) included
    let regions: Vec<_> = found.into_iter().filter(|r| r.0 > 0.0).collect();
    for (v, c, s) in &regions {
        let vals = [*v, c.x, c.y, c.z, s.x, s.y, s.z, s.length()];
        if let Err(code) = finite_outputs(b_path, "--scale or --translate", &vals) {
            return code;
        }
    }
    // the normal is S/|S|, undefined for an engulfed region (volumetric-model.md)
    let normal = |v: f64, s: Vec3| (!talus_core::contact::volumetric::engulfed(s.length(), v)).then(|| s / s.length());
    if json {
        let list: Vec<_> = regions
            .iter()
            .map(|(v, c, s)| {
                serde_json::json!({"volume": v, "centroid": c.to_array(), "vector_area": s.to_array(),
                    "normal": normal(*v, *s).map(|n| n.to_array()), "area": s.length()})
            })
            .collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "regions": list })).unwrap_or_default()
        );
    } else if regions.is_empty() {
        outln!("no overlap");
    } else {
        for (v, c, s) in &regions {
            let n = match normal(*v, *s) {
                Some(n) => fmt3(n),
                None => "none (engulfed: one body inside the other)".into(),
            };
            outln!("volume={v:?} centroid={} normal={n} area={:?}", fmt3(*c), s.length());
        }
    }
    0
}
