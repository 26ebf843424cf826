//! A fuzz loop (fixed seed) over the numeric command-line arguments of every subcommand: the
//! binary is spawned with random values (special values, random magnitudes and signs, text)
//! and must exit 0 or 2 within a time limit, never panic, and never print NaN or infinity
//! (the documented `flank_angle_deg=nan` of `repose` excepted); `drum` reads a small
//! rotating-box run. The default run is about three hundred executions; the `#[ignore]`d
//! `_long` test runs 2000.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use talus_core::rng::Rng;

mod common;
use common::*;

const SPECIAL: [&str; 26] = [
    "0",
    "-0",
    "-1",
    "1",
    "0.5",
    "1e308",
    "-1e308",
    "1e-300",
    "-1e-300",
    "1e-80",
    "1e300",
    "nan",
    "inf",
    "-inf",
    "NaN",
    "1e999",
    "x",
    "",
    "1e",
    "--",
    "-",
    "18446744073709551616",
    "9999999999",
    "1,2",
    "0x10",
    "2",
];

fn below(rng: &mut Rng, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

/// A random number as text: special, or sign × 10^[-40, 40] × [1, 10).
fn value(rng: &mut Rng) -> String {
    if below(rng, 3) == 0 {
        return SPECIAL[below(rng, SPECIAL.len())].to_string();
    }
    let sign = if below(rng, 3) == 0 { "-" } else { "" };
    let e = below(rng, 81) as i32 - 40;
    format!("{sign}{:.3}e{e}", 1.0 + 9.0 * rng.uniform())
}

fn vector(rng: &mut Rng, n: usize) -> String {
    (0..n).map(|_| value(rng)).collect::<Vec<_>>().join(",")
}

/// One random command line (without the binary).
fn command(rng: &mut Rng, d: &Path) -> Vec<String> {
    let cube = d.join("cube.stl").display().to_string();
    let scene = d.join("scene.toml").display().to_string();
    let fin = d.join("final.csv").display().to_string();
    let out = d.join(format!("out{}", rng.next_u64() % 4)).display().to_string();
    let vti = d.join("x.vti").display().to_string();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let drum = d.join("drum_run").display().to_string();
    let png = d.join("drum.png").display().to_string();
    match below(rng, 7) {
        6 => {
            // the drum analysis over a small rotating-box run: random window ends and options
            let mut a = s(&["drum", &drum]);
            for opt in ["--from", "--to"] {
                if below(rng, 3) > 0 {
                    a.push(opt.into());
                    a.push(value(rng));
                }
            }
            a.push(if below(rng, 2) == 0 {
                "--json".into()
            } else {
                "--plot".into()
            });
            if a.last().is_some_and(|x| x == "--plot") {
                a.push(png);
            }
            a
        }
        0 => {
            let mut a = s(&["run", &scene, "--out", &out, "--quiet", "--threads"]);
            let ok = ["1", "2", "3"][below(rng, 3)].to_string();
            a.push(if below(rng, 3) == 0 { ok } else { value(rng) });
            a
        }
        1 => {
            let mut a = s(&["mass", &cube, "--json"]);
            for opt in ["--density", "--scale"] {
                if below(rng, 3) > 0 {
                    a.push(opt.into());
                    a.push(value(rng));
                }
            }
            a
        }
        2 => {
            let a_arg = if below(rng, 2) == 0 {
                cube.clone()
            } else {
                format!("plane:{}", vector(rng, 4))
            };
            let mut a = vec!["overlap".to_string(), a_arg, cube.clone(), "--json".into()];
            if below(rng, 2) == 0 {
                a.extend(["--scale".into(), value(rng)]);
            }
            if below(rng, 2) == 0 {
                a.extend(["--translate".into(), vector(rng, 3)]);
            }
            if below(rng, 2) == 0 {
                a.extend(["--rotate".into(), vector(rng, 4)]);
            }
            a
        }
        3 | 4 => {
            // cells from 1e-6 to 1e2 (cube 0.01 across), but not grids between 1e6 and 2e8
            // cells, which are valid and only slow
            let mut cell = if below(rng, 2) == 0 {
                format!("{:.5}", 0.0008 + 0.02 * rng.uniform())
            } else {
                value(rng)
            };
            if let Ok(h) = cell.parse::<f64>() {
                let n = (0.0173 / h).powi(3);
                if h > 0.0 && (1e6..4e8).contains(&n) {
                    cell = "0.002".into();
                }
            }
            let mut a = vec![
                "lambda".to_string(),
                cube.clone(),
                "--out".into(),
                vti,
                "--json".into(),
                "--cell".into(),
                cell,
            ];
            if below(rng, 2) == 0 {
                a.extend(["--translate".into(), vector(rng, 3)]);
            }
            if below(rng, 2) == 0 {
                a.extend(["--rotate".into(), vector(rng, 4)]);
            }
            if below(rng, 3) == 0 {
                // only scales that keep the grid small
                a.extend([
                    "--scale".into(),
                    ["1", "0.5", "-1", "0", "1e-80", "1e300", "nan"][below(rng, 7)].into(),
                ]);
            }
            a
        }
        _ => {
            let mut a = s(&["repose", &fin, "--json", "--base-radius"]);
            let ok = format!("{:.4}", 0.01 + 0.1 * rng.uniform());
            a.push(if below(rng, 3) == 0 { ok } else { value(rng) });
            a
        }
    }
}

fn fixtures(d: &Path) {
    std::fs::write(d.join("cube.stl"), cube_stl(0.01)).unwrap();
    std::fs::write(d.join("p.csv"), "id,x,y,z\n1,0,0.1,0\n2,0,0.2,0\n").unwrap();
    std::fs::write(
        d.join("scene.toml"),
        "[simulation]\ndt = 1e-6\nend_time = 1e-5\n[materials.glass]\ndensity = 2500.0\nyoungs_modulus = 1e8\n\
         poisson_ratio = 0.3\n[interactions.default]\nrestitution = 0.5\nfriction = 0.3\n[shapes.ball]\nkind = \"sphere\"\n\
         diameter = 0.01\n[particles.col]\nkind = \"file\"\nfile = \"p.csv\"\nshape = \"ball\"\nmaterial = \"glass\"\n\
         [output]\nvtk = false\n",
    )
    .unwrap();
    let mut fin = String::from("id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius\n");
    let mut id = 1;
    for i in -6i32..=6 {
        fin += &format!(
            "{id},ball,1,{},0.005,0,0,0,0,0,0,0,1,0,0,0,0.005\n",
            f64::from(i) * 0.01
        );
        id += 1;
    }
    for (x, y) in [
        (0.0, 0.015),
        (0.01, 0.015),
        (-0.01, 0.015),
        (0.0, 0.025),
        (0.005, 0.032),
        (0.02, 0.015),
    ] {
        fin += &format!("{id},ball,0,{x},{y},0,0,0,0,0,0,0,1,0,0,0,0.005\n");
        id += 1;
    }
    std::fs::write(d.join("final.csv"), fin).unwrap();
    // a "drum": a closed box mesh turning about the z axis through its centre, a lattice of
    // spheres filling its lower half, three snapshots
    std::fs::write(d.join("drum.stl"), box_stl(0.1, 0.1, 0.02, &[], false)).unwrap();
    let mut bed = String::from("id,x,y,z\n");
    for (k, (i, j)) in (0..18).flat_map(|i| (0..9).map(move |j| (i, j))).enumerate() {
        bed += &format!(
            "{},{},{},0.01\n",
            k + 1,
            0.0055 + 0.00505 * i as f64,
            0.0055 + 0.00505 * j as f64
        );
    }
    std::fs::write(d.join("bed.csv"), bed).unwrap();
    std::fs::write(
        d.join("drum.toml"),
        "[simulation]\ndt = 1e-5\nend_time = 0.002\ngravity = [0.0, -9.81, 0.0]\n[materials.glass]\ndensity = 2500.0\n\
         youngs_modulus = 1e7\npoisson_ratio = 0.3\n[interactions.default]\nrestitution = 0.5\nfriction = 0.5\n\
         [shapes.ball]\nkind = \"sphere\"\ndiameter = 0.005\n[particles.bed]\nkind = \"file\"\nfile = \"bed.csv\"\nshape = \"ball\"\n\
         material = \"glass\"\n[walls.drum]\nkind = \"mesh\"\nfile = \"drum.stl\"\nmaterial = \"glass\"\n\
         motion = { rotate = { origin = [0.05, 0.05, 0.0], axis = [0.0, 0.0, 1.0], period = 3.0 } }\n\
         [output]\nevery = 0.001\nvtk = true\n",
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["run", d.join("drum.toml").to_str().unwrap(), "--out"])
        .arg(d.join("drum_run"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the drum fixture: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fuzz(n: usize, seed: u64) {
    let d = tmp(&format!("s{seed}"));
    fixtures(&d);
    let mut rng = Rng::new(seed);
    let mut codes = std::collections::BTreeMap::new();
    for _ in 0..n {
        let args = command(&mut rng, &d);
        let t = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_talus"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t.elapsed() > Duration::from_secs(60) {
                let _ = child.kill();
                let _ = child.wait();
                panic!("hang: talus {args:?}");
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        let o = child.wait_with_output().unwrap();
        let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(!err.contains("panicked"), "panic: talus {args:?}\n{err}");
        let code = status.code();
        assert!(
            matches!(code, Some(0) | Some(2)),
            "exit {code:?}: talus {args:?}\n{err}"
        );
        assert!(!err.contains("use '--"), "clap's '-- -1' advice: talus {args:?}\n{err}");
        if code == Some(2) {
            assert!(err.contains("error"), "exit 2 without a message: talus {args:?}");
        }
        let lower = out.to_lowercase().replace("flank_angle_deg=nan", "");
        // nulls that mean "undefined" by the interface: a flank angle without flanks, the normal
        // of an engulfed overlap; any other null is serde's NaN
        let json_nulls = out
            .replace("\"flank_angle_deg\": null", "")
            .replace("\"normal\": null", "")
            .contains("null");
        assert!(
            !lower.contains("nan") && !lower.contains("inf") && !json_nulls,
            "non-finite output: talus {args:?}\n{out}"
        );
        *codes.entry((args[0].clone(), code)).or_insert(0) += 1;
    }
    println!("CLI numeric arguments: {n} executions, none panicked or hung; by (command, exit): {codes:?}");
}

#[test]
fn numeric_arguments_of_every_command_never_panic_hang_or_print_nan() {
    fuzz(300, 7);
}

#[test]
#[ignore = "long fuzz run: cargo test --release -p talus --test fuzz_cli -- --ignored --nocapture"]
fn numeric_arguments_of_every_command_never_panic_hang_or_print_nan_long() {
    fuzz(2000, 8);
}
