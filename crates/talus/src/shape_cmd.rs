//! `talus mass` and `talus lambda`: what Talus computes from an STL shape on its own.

use std::path::Path;
use talus_core::geometry::convex::{overlap_convex, overlap_halfspace, ClipScratch, ConvexPolyhedron};
use talus_core::mesh::lambda::{volume_fractions, Grid};
use talus_core::mesh::mass::mass_properties;
use talus_core::mesh::TriMesh;
use talus_core::{Quat, Vec3};
use talus_io::vtk::{write_image_vti_file, DataArray};

/// Reads, scales and checks a mesh; prints the repairs as warnings. Exit code 2 on failure.
fn load(path: &Path, scale: f64) -> Result<TriMesh, u8> {
    if !(scale > 0.0 && scale.is_finite()) {
        eprintln!("error: --scale {scale}: must be positive\n  fix: e.g. --scale 0.001 for a file in mm");
        return Err(2);
    }
    let (mesh, warnings) = talus_io::stl::read_mesh(path, scale).map_err(|e| {
        eprintln!("error: {e}");
        2u8
    })?;
    for w in warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(mesh)
}

fn fmt3(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

pub fn mass(path: &Path, density: f64, scale: f64, json: bool) -> u8 {
    if !(density > 0.0 && density.is_finite()) {
        eprintln!("error: --density {density}: must be positive\n  fix: give the density in kg/m3");
        return 2;
    }
    let mesh = match load(path, scale) {
        Ok(m) => m,
        Err(c) => return c,
    };
    let mp = mass_properties(&mesh);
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
    }
    0
}

/// Parses "x,y,z".
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not x,y,z"))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("'{s}' is not three finite numbers x,y,z"));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// Parses "ax,ay,az,deg" into a rotation.
pub fn parse_rotation(s: &str) -> Result<Quat, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not ax,ay,az,deg"))?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("'{s}' is not four finite numbers ax,ay,az,deg"));
    }
    let axis = Vec3::new(v[0], v[1], v[2]);
    if axis.length() == 0.0 {
        return Err(format!("'{s}': the rotation axis is zero"));
    }
    Ok(Quat::from_axis_angle(axis.normalize(), v[3].to_radians()))
}

pub fn lambda(path: &Path, cell: f64, scale: f64, translate: Vec3, rotate: Quat, out: &Path, json: bool) -> u8 {
    if !(cell > 0.0 && cell.is_finite()) {
        eprintln!(
            "error: --cell {cell}: must be positive\n  fix: give the grid cell size in the units of the (scaled) mesh"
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
    let grid = Grid::covering(lo, hi, cell);
    let n = grid.cell_count();
    if n > 200_000_000 {
        eprintln!("error: --cell {cell}: the grid would have {n} cells\n  fix: use a larger cell size");
        return 2;
    }
    let lam = volume_fractions(&posed, &grid);
    let h3 = cell * cell * cell;
    let sum: f64 = lam.iter().sum::<f64>() * h3;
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
        eprintln!(
            "error: cannot write {}: {e}\n  fix: choose a writable --out path",
            out.display()
        );
        return 2;
    }
    let rel = (sum - mp.volume) / mp.volume;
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
            let v: Vec<f64> = rest
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("'{s}' is not plane:nx,ny,nz,d"))?;
            if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
                return Err(format!("'{s}' is not plane:nx,ny,nz,d with four finite numbers"));
            }
            let n = Vec3::new(v[0], v[1], v[2]);
            let len = n.length();
            if len == 0.0 {
                return Err(format!("'{s}': the plane normal is zero"));
            }
            Ok(OverlapA::Plane(n / len, v[3] / len))
        }
    }
}

fn convex(path: &Path, mesh: &TriMesh) -> Result<ConvexPolyhedron, u8> {
    ConvexPolyhedron::from_mesh(mesh).map_err(|why| {
        eprintln!(
            "error: {}: {why}\n  fix: talus overlap and the contact model need convex shapes",
            path.display()
        );
        2
    })
}

pub fn overlap(a: &OverlapA, b_path: &Path, scale: f64, translate: Vec3, rotate: Quat, json: bool) -> u8 {
    let b_mesh = match load(b_path, scale) {
        Ok(m) => m,
        Err(c) => return c,
    };
    let b = match convex(b_path, &b_mesh) {
        Ok(c) => c,
        Err(c) => return c,
    };
    // B is rotated about its centre of mass, then translated: y ↦ q y + t
    let c = mass_properties(&b_mesh).centroid;
    let t = c + translate - rotate * c;
    // (volume, centroid, normal from A toward B, area), all in the common (A's file) frame
    let scratch = &mut ClipScratch::default();
    let region = match a {
        OverlapA::Plane(n, d) => {
            let inv = rotate.inverse();
            overlap_halfspace(&b, inv * *n, *d - n.dot(t), scratch).map(|o| {
                let s = rotate * o.area_vector;
                (o.volume, rotate * o.centroid + t, s.normalize(), s.length())
            })
        }
        OverlapA::Mesh(path) => {
            let a_mesh = match load(path, scale) {
                Ok(m) => m,
                Err(c) => return c,
            };
            let a = match convex(path, &a_mesh) {
                Ok(c) => c,
                Err(c) => return c,
            };
            // S points from B into A (the force on A): the force on B is −S
            overlap_convex(&a, &b, rotate, t, scratch)
                .map(|o| (o.volume, o.centroid, -o.area_vector.normalize(), o.area_vector.length()))
        }
    };
    let regions: Vec<_> = region.into_iter().filter(|r| r.0 > 0.0 && r.3 > 0.0).collect();
    if json {
        let list: Vec<_> = regions
            .iter()
            .map(|(v, c, n, a)| serde_json::json!({"volume": v, "centroid": c.to_array(), "normal": n.to_array(), "area": a}))
            .collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "regions": list })).unwrap_or_default()
        );
    } else if regions.is_empty() {
        outln!("no overlap");
    } else {
        for (v, c, n, a) in &regions {
            outln!("volume={v:?} centroid={} normal={} area={a:?}", fmt3(*c), fmt3(*n));
        }
    }
    0
}
