//! The equipment examples against their references (issue "real equipment"), long, so ignored
//! by default: `cargo test --release -p talus --test equipment_full -- --ignored --nocapture`.
//!
//! * the drum (`examples/drum/scene.toml`, about 10 minutes on 2 cores) against LIGGGHTS 3.8's
//!   run of the same scene (`validation/liggghts/drum/liggghts_angle.json`): the dynamic angle
//!   over t = 1.3 … 2.0 s within 1.5°, and the mean free surface within 3 mm (a diameter) of
//!   LIGGGHTS's in every column of the fitted span;
//! * the hopper (`examples/hopper/scene.toml`, about 2 minutes): the discharge rate from
//!   t = 0.8 s inside Beverloo's band (C = 0.55–0.65, k = 1.3–1.6, ρ_b = 0.6 ρ), and within 3 %
//!   of LIGGGHTS's rate on the same spheres (`validation/liggghts/hopper/stats.csv`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn talus(args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_talus")).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "talus {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
#[ignore = "long validation (about 10 minutes): run with --ignored"]
fn the_drum_example_turns_within_1_5_degrees_of_liggghts() {
    let out = std::env::temp_dir().join(format!("talus-drum-full-{}", std::process::id()));
    let scene = root().join("examples/drum/scene.toml");
    talus(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "simulation.end_time=2.0",
        "--quiet",
    ]);
    let o = talus(&["drum", out.to_str().unwrap(), "--from", "1.3", "--to", "2.0", "--json"]);
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let theirs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("validation/liggghts/drum/liggghts_angle.json")).unwrap(),
    )
    .unwrap();
    let (a, b) = (
        ours["angle_deg"].as_f64().unwrap(),
        theirs["angle_deg"].as_f64().unwrap(),
    );
    println!("dynamic angle: Talus {a:.2}°, LIGGGHTS {b:.2}°");
    assert!((a - b).abs() < 1.5, "Talus {a}° against LIGGGHTS {b}°");
    // the mean free surfaces, column by column (the same 3 mm columns) inside the fitted span
    let profile = |v: &serde_json::Value| -> Vec<(f64, f64)> {
        v["profile"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let (p, q) = (profile(&ours), profile(&theirs));
    let span = 0.6 * ours["radius"].as_f64().unwrap();
    let mut compared = 0;
    for &(u, v) in p.iter().filter(|c| c.0.abs() <= span) {
        if let Some(&(_, w)) = q.iter().find(|c| (c.0 - u).abs() < 1e-6) {
            compared += 1;
            assert!((v - w).abs() < 0.003, "column u = {u}: Talus {v}, LIGGGHTS {w}");
        }
    }
    assert!(compared > 20, "{compared} columns compared");
}

/// The discharge rate [kg/s]: the least-squares slope of the removed mass against time from
/// t = 0.8 s while at most 60 % has left (as examples/hopper/beverloo.py fits it).
fn rate(stats: &Path, n0: f64) -> f64 {
    let m = 2500.0 * std::f64::consts::PI / 6.0 * 0.004f64.powi(3);
    let text = std::fs::read_to_string(stats).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (t, r) = (col("time"), col("removed"));
    let pts: Vec<(f64, f64)> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .map(|f| (f[t].parse::<f64>().unwrap(), f[r].parse::<f64>().unwrap()))
        .filter(|&(time, removed)| time >= 0.8 - 1e-9 && removed <= 0.6 * n0)
        .map(|(time, removed)| (time, removed * m))
        .collect();
    assert!(pts.len() >= 5, "{} points in the window", pts.len());
    let n = pts.len() as f64;
    let (mt, mm) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    pts.iter().map(|p| (p.0 - mt) * (p.1 - mm)).sum::<f64>() / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>()
}

#[test]
#[ignore = "long validation (about 2 minutes): run with --ignored"]
fn the_hopper_discharges_within_beverloos_band_and_as_liggghts() {
    let out = std::env::temp_dir().join(format!("talus-hopper-full-{}", std::process::id()));
    let scene = root().join("examples/hopper/scene.toml");
    talus(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let w = rate(&out.join("stats.csv"), 12_000.0);
    let theirs = rate(&root().join("validation/liggghts/hopper/stats.csv"), 12_000.0);
    let bev = |c: f64, k: f64| c * 0.6 * 2500.0 * 9.81f64.sqrt() * (0.024 - k * 0.004f64).powf(2.5);
    let (lo, hi) = (bev(0.55, 1.6), bev(0.65, 1.3));
    println!("discharge: Talus {w:.4} kg/s, LIGGGHTS {theirs:.4} kg/s, Beverloo band [{lo:.4}, {hi:.4}]");
    assert!(lo <= w && w <= hi, "{w} kg/s outside [{lo}, {hi}]");
    assert!((w / theirs - 1.0).abs() < 0.03, "Talus {w} against LIGGGHTS {theirs}");
}
