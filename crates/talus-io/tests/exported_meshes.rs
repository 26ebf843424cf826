//! Convex meshes as CAD tools export them (issue "nothing silently wrong", class 1): coordinates
//! rounded to float32 (binary STL) or to 7 significant digits (ASCII STL), so flat faces fold by
//! a rounding step and smooth surfaces are convex only to that precision. They must be accepted,
//! through their convex hull, with the gap reported; a mesh that is truly not convex must still
//! be refused, saying how far from convex it is and where.

use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};
use talus_core::mesh::mass::mass_properties;
use talus_core::mesh::primitives::{cuboid, l_prism};
use talus_core::shape::MeshShape;
use talus_core::{Quat, Vec3};
use talus_io::stl::{encode_stl_binary, read_mesh_file, FLOAT32_PRECISION};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-exported-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A unit cube (side 1, centred), turned by `q` and moved by `t`, as triangles.
fn cube(q: Quat, t: Vec3) -> Vec<[Vec3; 3]> {
    let m = cuboid(1.0, 1.0, 1.0).map(|v| q * (v - Vec3::splat(0.5)) + t);
    (0..m.triangles.len()).map(|k| m.corners(k)).collect()
}

/// A UV sphere of radius r: `nu` segments, `nv` rings, quads split along one diagonal, fans at
/// the poles (2 nu (nv − 1) triangles).
fn uv_sphere(nu: usize, nv: usize, r: f64) -> Vec<[Vec3; 3]> {
    let p = |i: usize, j: usize| {
        let (th, ph) = (PI * j as f64 / nv as f64, 2.0 * PI * (i % nu) as f64 / nu as f64);
        r * Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
    };
    let mut t = Vec::new();
    for i in 0..nu {
        t.push([p(0, 0), p(i, 1), p(i + 1, 1)]);
        t.push([p(0, nv), p(i + 1, nv - 1), p(i, nv - 1)]);
        for j in 1..nv - 1 {
            t.push([p(i, j), p(i, j + 1), p(i + 1, j + 1)]);
            t.push([p(i, j), p(i + 1, j + 1), p(i + 1, j)]);
        }
    }
    t
}

fn write_binary(path: &Path, tris: &[[Vec3; 3]]) {
    std::fs::write(path, encode_stl_binary(tris)).unwrap();
}

/// ASCII STL with 7 significant digits, as `%e` writes.
fn write_ascii7(path: &Path, tris: &[[Vec3; 3]]) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "solid exported").unwrap();
    for t in tris {
        writeln!(f, "facet normal 0 0 0\nouter loop").unwrap();
        for v in t {
            writeln!(f, "vertex {:.6e} {:.6e} {:.6e}", v.x, v.y, v.z).unwrap();
        }
        writeln!(f, "endloop\nendfacet").unwrap();
    }
    writeln!(f, "endsolid exported").unwrap();
}

/// Reads a file as `talus` does and prepares the shape.
fn shape(path: &Path, scale: f64) -> MeshShape {
    let file = read_mesh_file(path, scale, "scale").unwrap();
    MeshShape::with_precision(&file.mesh, 4.0, file.precision)
}

#[test]
fn rotated_cubes_in_float32_and_seven_digits_are_convex() {
    let d = scratch("cube");
    let mut hulls = 0;
    for k in 0..20 {
        let axis = Vec3::new(1.0 + k as f64, 2.0 - 0.3 * k as f64, 0.7).normalize();
        let tris = cube(
            Quat::from_axis_angle(axis, 0.1 + 0.37 * k as f64),
            Vec3::new(3.0, -1.0, 0.5 * k as f64),
        );
        for (name, write) in [
            ("bin", write_binary as fn(&Path, &[[Vec3; 3]])),
            ("ascii", write_ascii7),
        ] {
            let p = d.join(format!("cube{k}_{name}.stl"));
            write(&p, &tris);
            let s = shape(&p, 0.001);
            let poly = s
                .convex
                .as_ref()
                .unwrap_or_else(|| panic!("{name} cube {k}: {:?}", s.not_convex));
            assert!(
                (s.volume / 1e-9 - 1.0).abs() < 1e-5,
                "{name} cube {k}: volume {}",
                s.volume
            );
            // a cube whatever its folds: 6 to 12 faces, 8 corners
            assert_eq!(poly.vertices.len(), 8, "{name} cube {k}");
            assert!(
                (6..=12).contains(&poly.faces.len()),
                "{name} cube {k}: {} faces",
                poly.faces.len()
            );
            if let Some(g) = &s.hull_gap {
                hulls += 1;
                assert!(
                    g.depth <= g.tolerance && g.depth < 1e-6 * 1e-3,
                    "{name} cube {k}: {g:?}"
                );
                assert!(g.describe().contains("more volume"), "{}", g.describe());
            }
        }
    }
    // most of these fold inward somewhere: the hull path is exercised, not only the exact one
    assert!(hulls >= 10, "only {hulls} of 40 cubes needed the hull");
    // far from the file's origin (coordinates ~1000 sizes out) 7 digits resolve 5e-4 of the
    // part: it folds inward by 2e-4 to 4e-4 of its size, convex to the file's precision
    for k in 0..5 {
        let axis = Vec3::new(0.2, 1.0, 0.4 * k as f64).normalize();
        let tris = cube(
            Quat::from_axis_angle(axis, 0.5 + 0.3 * k as f64),
            Vec3::new(1000.0, 370.0, -600.0),
        );
        let p = d.join(format!("far{k}.stl"));
        write_ascii7(&p, &tris);
        let s = shape(&p, 0.001);
        assert!(s.convex.is_some(), "far cube {k}: {:?}", s.not_convex);
        assert!(s.hull_gap.is_some(), "far cube {k} should need the hull");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn uv_spheres_from_400_to_1e5_triangles_are_convex() {
    let d = scratch("uv");
    for (nu, nv) in [(20, 11), (40, 21), (100, 51), (250, 101)] {
        let tris = uv_sphere(nu, nv, 5.0);
        for (name, write) in [
            ("bin", write_binary as fn(&Path, &[[Vec3; 3]])),
            ("ascii", write_ascii7),
        ] {
            let p = d.join(format!("uv{nu}_{name}.stl"));
            write(&p, &tris);
            let s = shape(&p, 0.001);
            assert!(
                s.convex.is_some(),
                "{name} UV sphere of {} triangles: {:?}",
                tris.len(),
                s.not_convex
            );
            let hull_volume = s.hull_gap.as_ref().map_or(s.volume, |g| g.hull_volume);
            assert!((hull_volume / s.volume - 1.0).abs() < 1e-5);
        }
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_dent_is_refused_with_its_depth_and_place() {
    let d = scratch("dent");
    // one vertex of a UV sphere pushed in by 0.2 % of the radius: far above float32 rounding
    let tris = uv_sphere(40, 21, 1.0);
    let dent = tris[300][0];
    let pushed = dent * 0.998;
    let dented: Vec<[Vec3; 3]> = tris
        .iter()
        .map(|t| t.map(|v| if v == dent { pushed } else { v }))
        .collect();
    let p = d.join("dented.stl");
    write_binary(&p, &dented);
    let s = shape(&p, 1.0);
    assert!(s.convex.is_none());
    let why = s.not_convex.unwrap();
    // the dented vertex is still a corner of the hull (the facets around it sag more than
    // 0.2 %), but the surface folds inward at the edges that meet there
    assert!(why.contains("not convex") && why.contains("folds inward by"), "{why}");
    let f = |x: f64| format!("{:.6e}", x as f32 as f64);
    assert!(
        why.contains(&f(pushed.x)) && why.contains(&f(pushed.z)),
        "{why} (dent at {pushed})"
    );
    let fold: f64 = why
        .split("inward by ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap();
    assert!(fold > 1e-4 && fold <= 2e-3, "{why}");
    // pushed in deeper than the hull across the hole it leaves (~1.2 %), it is no longer a corner:
    // its depth is reported
    let deep = dent * 0.97;
    let dented: Vec<[Vec3; 3]> = tris
        .iter()
        .map(|t| t.map(|v| if v == dent { deep } else { v }))
        .collect();
    write_binary(&p, &dented);
    let why = shape(&p, 1.0).not_convex.unwrap();
    assert!(
        why.contains("inside its convex hull") && why.contains(&f(deep.y)),
        "{why}"
    );
    // a float32 L-shaped prism, turned
    let q = Quat::from_axis_angle(Vec3::new(0.3, 1.0, 0.2).normalize(), 0.8);
    let lm = l_prism(1.0).map(|v| q * v);
    let l: Vec<[Vec3; 3]> = (0..lm.triangles.len()).map(|t| lm.corners(t)).collect();
    let p = d.join("l.stl");
    write_binary(&p, &l);
    let s = shape(&p, 1.0);
    // its inner corner lies on the hull (on the plane through the two arms' ends): the fold
    // across the inner edge, 1 deep, says where
    let why = s.not_convex.expect("an L is not convex");
    assert!(why.contains("folds inward by 1.000e0 m"), "{why}");
    let mp = mass_properties(&read_mesh_file(&p, 1.0, "scale").unwrap().mesh);
    assert!((mp.volume - 3.0).abs() < 1e-5);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_precision_of_a_file_is_what_its_numbers_resolve() {
    let d = scratch("precision");
    let tris = cube(Quat::IDENTITY, Vec3::new(10.0, 0.0, 0.0)); // largest coordinate 10.5
    let b = d.join("b.stl");
    write_binary(&b, &tris);
    let f = read_mesh_file(&b, 0.001, "scale").unwrap();
    assert_eq!(f.precision, FLOAT32_PRECISION * 10.5 * 0.001);
    let a = d.join("a.stl");
    write_ascii7(&a, &tris);
    let f = read_mesh_file(&a, 1.0, "scale").unwrap();
    assert!((f.precision / (0.5e-6 * 10.5) - 1.0).abs() < 1e-12, "{}", f.precision);
    std::fs::remove_dir_all(&d).ok();
}
