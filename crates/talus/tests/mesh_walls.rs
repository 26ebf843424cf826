//! `[walls.NAME] kind = "mesh"` through the CLI: spheres poured into an STL tray stay in it and
//! come to rest, ParaView gets the tray's triangles, and every bad wall input is refused with a
//! message naming the key.

mod common;
use common::*;

const HEAD: &str = r#"
[simulation]
dt = 1e-5
end_time = 0.15
gravity = [0.0, -9.81, 0.0]
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.3
friction = 0.5
[shapes.ball]
kind = "sphere"
diameter = 0.003
[shapes.ico]
kind = "mesh"
file = "ico.stl"
scale = 3.0
"#;

const BALLS: &str = r#"
[particles.balls]
kind = "pack"
region = { box = { min = [0.002, 0.002, 0.002], max = [0.018, 0.028, 0.018] } }
count = 60
shape = "ball"
material = "glass"
seed = 5
"#;

/// A scratch directory with the tray (the box 0.02 × 0.03 × 0.02 m without its top, y = 0.03)
/// and an icosahedron.
fn setup(name: &str) -> std::path::PathBuf {
    let d = tmp(name);
    std::fs::write(d.join("tray.stl"), box_stl(0.02, 0.03, 0.02, &[6, 7], false)).unwrap();
    std::fs::copy(root().join("shapes/icosahedron.stl"), d.join("ico.stl")).unwrap();
    d
}

fn tray(extra: &str) -> String {
    format!("[walls.tray]\nkind = \"mesh\"\nfile = \"tray.stl\"\nmaterial = \"glass\"\n{extra}")
}

/// Runs `d/scene.toml` into `d/out` (with `extra` arguments) and checks that its `count`
/// particles end inside the tray by `margin` and nearly at rest (below 0.05 m/s).
fn run_in_tray(d: &std::path::Path, extra: &[&str], margin: f64, count: usize) {
    let (scene, out) = (d.join("scene.toml"), d.join("out"));
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary(&out)["status"], "completed");
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let mut n = 0;
    for l in fin.lines().skip(1) {
        let f: Vec<f64> = l.split(',').skip(3).take(6).map(|x| x.parse().unwrap()).collect();
        let (x, v) = ([f[0], f[1], f[2]], [f[3], f[4], f[5]]);
        for (k, hi) in [0.02, 0.03, 0.02].into_iter().enumerate() {
            assert!(x[k] > margin && x[k] < hi - margin, "{l}");
        }
        assert!(v.iter().map(|c| c * c).sum::<f64>().sqrt() < 0.05, "settling: {l}");
        n += 1;
    }
    assert_eq!(n, count);
}

#[test]
fn spheres_poured_into_an_stl_tray_stay_in_it_and_settle() {
    let d = setup("tray");
    std::fs::write(d.join("scene.toml"), format!("{HEAD}{BALLS}{}", tray(""))).unwrap();
    let out = d.join("out");
    // inside the tray by at least most of a radius (settled contacts overlap a little)
    run_in_tray(&d, &[], 0.0014, 60);
    let walls = std::fs::read(out.join("vtk/walls.vtp")).unwrap();
    let head = String::from_utf8_lossy(&walls[..400.min(walls.len())]).into_owned();
    assert!(
        head.contains("NumberOfPoints=\"8\"") && head.contains("NumberOfPolys=\"10\""),
        "the tray's 8 corners and 10 triangles: {head}"
    );
}

/// The icosahedra pack of the tray test: mesh particles against the wall mesh.
const ICOS: &str = r#"
[particles.icos]
kind = "pack"
region = { box = { min = [0.0035, 0.0035, 0.0035], max = [0.0165, 0.0265, 0.0165] } }
count = 8
shape = "ico"
material = "glass"
seed = 3
"#;

#[test]
fn icosahedra_poured_into_an_stl_tray_stay_in_it_and_settle() {
    let d = setup("tray_icos");
    std::fs::write(d.join("scene.toml"), format!("{HEAD}{ICOS}{}", tray(""))).unwrap();
    let out = d.join("out");
    // inside the tray by most of the inradius (2.4 mm at this scale)
    run_in_tray(&d, &["--set", "simulation.end_time=0.5"], 0.002, 8);
    let loads = std::fs::read_to_string(out.join("walls.csv")).unwrap();
    let last: Vec<f64> = loads
        .lines()
        .last()
        .unwrap()
        .split(',')
        .skip(3)
        .take(3)
        .map(|x| x.parse().unwrap())
        .collect();
    // at rest, the tray carries the icosahedra's weight: 8 × ρ V g
    let weight = 8.0 * 2500.0 * ico_volume(0.003) * 9.81;
    assert!(
        (last[1] + weight).abs() < 0.05 * weight,
        "tray load {last:?} against weight {weight:e}"
    );
}

/// The volume of a regular icosahedron of circumradius `r`: 5 (3 + √5) a³ / 12, edge
/// a = r / sin(2π/5).
fn ico_volume(r: f64) -> f64 {
    let a = r / (2.0 * std::f64::consts::PI / 5.0).sin();
    5.0 * (3.0 + 5f64.sqrt()) * a * a * a / 12.0
}

#[test]
fn a_sphere_dropped_on_a_conveyor_plane_rolls_at_two_sevenths_of_its_speed() {
    let d = setup("belt");
    let scene = format!(
        "{HEAD}[particles.one]\nkind = \"pack\"\nregion = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.01, 0.0035, 0.01] }} }}\ncount = 1\nshape = \"ball\"\nmaterial = \"glass\"\n\
         [walls.belt]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"glass\"\nmotion = {{ velocity = [0.35, 0.0, 0.0] }}\n"
    );
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let out = d.join("out");
    let o = run(&[
        "run",
        d.join("scene.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let row: Vec<f64> = fin
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(3)
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((row[3] / (0.35 * 2.0 / 7.0) - 1.0).abs() < 1e-2, "vx {}", row[3]);
    // the belt carries the sphere's weight (walls.csv), and ParaView sees it move
    let loads = std::fs::read_to_string(out.join("walls.csv")).unwrap();
    assert!(
        loads.starts_with("time,step,wall,fx,fy,fz,tx,ty,tz,px,py,pz\n"),
        "{loads}"
    );
    let last: Vec<&str> = loads.lines().last().unwrap().split(',').collect();
    assert_eq!(last[2], "belt");
    let weight = 2500.0 * std::f64::consts::PI / 6.0 * 0.003f64.powi(3) * 9.81;
    let fy: f64 = last[4].parse().unwrap();
    assert!((fy / -weight - 1.0).abs() < 1e-3, "{fy} vs {}", -weight);
    assert_eq!(loads.lines().count(), 1 + 21, "a row per snapshot");
    let px: f64 = last[9].parse().unwrap();
    assert!(
        (px - 0.35 * 0.15).abs() < 1e-12,
        "the load point moves with the belt: {px}"
    );
    for k in [0, 20] {
        assert!(out.join(format!("vtk/walls_{k:06}.vtp")).is_file());
    }
    let pvd = std::fs::read_to_string(out.join("vtk/particles.pvd")).unwrap();
    assert!(
        pvd.contains("walls_000020.vtp") && !out.join("vtk/walls.vtp").exists(),
        "{pvd}"
    );
}

#[test]
fn bad_wall_meshes_are_refused_with_the_key() {
    let d = setup("bad-walls");
    std::fs::write(
        d.join("flat.stl"),
        "solid f\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0\nendloop\nendfacet\nendsolid f\n",
    )
    .unwrap();
    let cases = [
        (format!("{BALLS}{}", tray("curvature = 95.0\n")), "walls.tray.curvature"),
        (format!("{BALLS}{}", tray("curvature = -1.0\n")), "walls.tray.curvature"),
        (format!("{BALLS}{}", tray("scale = -2.0\n")), "walls.tray.scale"),
        (format!("{BALLS}{}", tray("scale = 1e-20\n")), "walls.tray.scale"),
        (format!("{BALLS}{}", tray("motion = { velocity = [0.0, 1.0, 0.0], rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 1.0, 0.0], omega = 1.0 } }\n")), "one of velocity, rotate or oscillate"),
        (format!("{BALLS}{}", tray("motion = { }\n")), "one of velocity, rotate or oscillate"),
        (format!("{BALLS}{}", tray("motion = { rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 0.0], omega = 1.0 } }\n")), "axis"),
        (format!("{BALLS}{}", tray("motion = { rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 1.0, 0.0], period = 0.0 } }\n")), "period"),
        (format!("{BALLS}{}", tray("motion = { rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 1.0, 0.0], omega = 1.0, period = 2.0 } }\n")), "either omega"),
        (format!("{BALLS}{}", tray("motion = { oscillate = { direction = [0.0, 1.0, 0.0], amplitude = -1.0, frequency = 2.0 } }\n")), "amplitude"),
        (format!("{BALLS}{}", tray("motion = { velocity = [0.0, 1.0, 0.0], start = 2.0, stop = 1.0 }\n")), "stop"),
        (format!("{BALLS}{}", tray("motion = { velocity = [0.0, 1.0, 0.0], start = -1.0 }\n")), "start"),
        (format!("{BALLS}{}", tray("motion = { speed = [0.0, 1.0, 0.0] }\n")), "speed"),
        (
            format!("{BALLS}[walls.tray]\nkind = \"mesh\"\nfile = \"missing.stl\"\nmaterial = \"glass\"\n"),
            "cannot read STL file",
        ),
        (
            format!("{BALLS}[walls.tray]\nkind = \"mesh\"\nfile = \"flat.stl\"\nmaterial = \"glass\"\n"),
            "zero area",
        ),
        (
            format!("{BALLS}[walls.tray]\nkind = \"mesh\"\nfile = \"tray.stl\"\nmaterial = \"steel\"\n"),
            "walls.tray.material",
        ),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let scene = d.join(format!("s{k}.toml"));
        std::fs::write(&scene, format!("{HEAD}{body}")).unwrap();
        let o = run(&["check", scene.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {e}");
        assert!(e.contains(want), "case {k}: want {want:?} in {e}");
        assert!(!e.contains("panicked"), "case {k}: {e}");
    }
}
