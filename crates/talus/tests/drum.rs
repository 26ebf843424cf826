//! `talus drum`: the dynamic angle of a drum run, read back from its VTK series and scene, and
//! refusals of what is not a drum.

mod common;
use common::*;
use talus_io::vtk::{write_points_vtu_file, write_pvd_file, DataArray};

/// A run directory as `talus run` leaves it for a drum of radius 0.05 m about z: scene.toml with
/// the rotating wall mesh, and a VTK series of `n` snapshots of a bed tilted by `angle` degrees.
fn fake_run(name: &str, angle: f64, n: usize, motion: &str) -> std::path::PathBuf {
    let d = tmp(name);
    std::fs::create_dir_all(d.join("vtk")).unwrap();
    // a box stands in for the drum: its farthest corner from the axis is at 0.05 m
    let stl = box_stl(0.1, 0.1, 0.01, &[], false);
    let shifted: String = stl
        .lines()
        .map(|l| match l.strip_prefix("vertex ") {
            Some(v) => {
                let c: Vec<f64> = v.split(' ').map(|x| x.parse().unwrap()).collect();
                format!(
                    "vertex {} {} {}\n",
                    0.05 * (c[0] / 0.1 * 2.0 - 1.0) / 2f64.sqrt(),
                    0.05 * (c[1] / 0.1 * 2.0 - 1.0) / 2f64.sqrt(),
                    c[2]
                )
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(d.join("drum.stl"), shifted).unwrap();
    std::fs::write(
        d.join("scene.toml"),
        format!(
            "[simulation]\ndt = 1e-5\nend_time = 1.0\ngravity = [0.0, -9.81, 0.0]\n[materials.m]\ndensity = 2500.0\nyoungs_modulus = 1e7\npoisson_ratio = 0.3\n[shapes.b]\nkind = \"sphere\"\ndiameter = 0.001\n[particles.p]\nkind = \"file\"\nfile = \"p.csv\"\nshape = \"b\"\nmaterial = \"m\"\n\
             [walls.drum]\nkind = \"mesh\"\nfile = \"drum.stl\"\nmaterial = \"m\"\n{motion}\n"
        ),
    )
    .unwrap();
    let (r, big_r) = (0.0005, 0.05);
    let t = angle.to_radians().tan();
    let mut entries = Vec::new();
    for k in 0..n {
        let mut pts = Vec::new();
        let s = 2.0 * r;
        let m = (big_r / s) as i64;
        for i in -m..=m {
            for j in -m..=m {
                let (u, v) = (i as f64 * s, j as f64 * s);
                if u * u + v * v < (big_r - r).powi(2) && v < t * u + 0.002 * (k as f64 - 1.0) {
                    for z in 0..4 {
                        pts.push([u, v, 0.001 + z as f64 * s]);
                    }
                }
            }
        }
        let name = format!("particles_{k:06}.vtu");
        let radius = vec![r; pts.len()];
        write_points_vtu_file(
            d.join("vtk").join(&name),
            &pts,
            &[DataArray::F64 {
                name: "radius",
                data: &radius,
            }],
        )
        .unwrap();
        entries.push((0.1 * k as f64, name, 0));
    }
    let e: Vec<(f64, &str, u32)> = entries.iter().map(|(t, f, p)| (*t, f.as_str(), *p)).collect();
    write_pvd_file(d.join("vtk/particles.pvd"), &e).unwrap();
    d
}

const TURN: &str = "motion = { rotate = { origin = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], period = 2.0 } }";

#[test]
fn the_angle_of_a_drum_run_from_its_snapshots() {
    let d = fake_run("drum-ok", 35.0, 4, TURN);
    let o = run(&[
        "drum",
        d.to_str().unwrap(),
        "--from",
        "0.0",
        "--json",
        "--plot",
        d.join("drum.png").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let a = v["angle_deg"].as_f64().unwrap();
    assert!((a - 35.0).abs() < 2.0, "{v}");
    assert_eq!(v["snapshots"], 4);
    assert!((v["radius"].as_f64().unwrap() - 0.05).abs() < 1e-9, "{v}");
    let fr = v["froude"].as_f64().unwrap();
    assert!((fr - std::f64::consts::PI.powi(2) * 0.05 / 9.81).abs() < 1e-9, "{v}");
    assert_eq!(v["regime"], "cascading");
    assert!(d.join("drum.png").is_file());
    // by default the second half of the series: the snapshots at 0.2 and 0.3 s
    let o = run(&["drum", d.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["snapshots"], 2, "{v}");
}

#[test]
fn what_is_not_a_drum_is_refused() {
    let still = fake_run("drum-still", 30.0, 2, "");
    let o = run(&["drum", still.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no rotating wall"), "{}", stderr(&o));
    let d = fake_run("drum-bad", 30.0, 2, TURN);
    for (args, want) in [
        (vec!["--from", "nan"], "--from"),
        (vec!["--from", "5.0"], "no snapshot"),
    ] {
        let mut a = vec!["drum", d.to_str().unwrap()];
        a.extend(args);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        assert!(stderr(&o).contains(want), "{a:?}: {}", stderr(&o));
    }
    let o = run(&["drum", d.join("scene.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scene"), "{}", stderr(&o));
    std::fs::write(d.join("vtk/particles_000000.vtu"), "not vtk").unwrap();
    let o = run(&["drum", d.to_str().unwrap(), "--from", "0.0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}
