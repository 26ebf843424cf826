//! End-to-end tests of the `talus` binary through the public interface (interface.md):
//! exit codes, messages for bad input, output files, determinism, and the heap against
//! LIGGGHTS.

use std::path::{Path, PathBuf};

mod common;
use common::*;

/// A small scene: spheres packed in a box of planes, falling under gravity.
fn box_scene(dir: &Path, extra: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
dt = 2e-5
end_time = 0.2
gravity = [0.0, -9.81, 0.0]

[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3

[interactions.default]
restitution = 0.5
friction = 0.4
rolling_friction = 0.02

[shapes.ball]
kind = "sphere"
diameter = 0.01

[particles.pour]
kind = "pack"
region = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }} }}
count = 300
shape = "ball"
material = "glass"
seed = 4
velocity = [0.1, 0.0, 0.0]

[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"

[walls.left]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
material = "glass"

[walls.right]
kind = "plane"
point = [0.1, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
material = "glass"

[output]
every = 0.01
trace = {{ ids = [1, 2], every_steps = 50 }}
{extra}
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn run_writes_every_output_file_of_the_contract() {
    let d = tmp("files");
    let scene = box_scene(&d, "");
    let out = d.join("out");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "final.csv",
        "stats.csv",
        "trace.csv",
        "summary.json",
        "scene.toml",
        "vtk/particles.pvd",
        "vtk/walls.vtp",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    assert!(fin.starts_with("id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius\n"));
    assert_eq!(fin.lines().count(), 301);
    let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    assert!(stats.starts_with("time,step,particles,removed,contacts,kinetic_energy,max_overlap\n"));
    assert_eq!(stats.lines().count(), 1 + 21, "t = 0, 0.01, ..., 0.2");
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(trace.starts_with("time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz\n"));
    assert_eq!(trace.lines().count(), 1 + 2 * (10000 / 50 + 1));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "steps",
        "particles",
        "removed",
        "wall_seconds",
        "particle_steps_per_second",
        "threads",
        "version",
    ] {
        assert!(summary.get(k).is_some(), "summary.json lacks {k}");
    }
    assert_eq!(summary["steps"], 10000);
    let pvd = std::fs::read_to_string(out.join("vtk/particles.pvd")).unwrap();
    assert_eq!(pvd.matches("particles_").count(), 21);
    let vtu = std::fs::read(out.join("vtk/particles_000020.vtu")).unwrap();
    let head = String::from_utf8_lossy(&vtu[..600.min(vtu.len())]);
    assert!(
        head.contains("UnstructuredGrid") && head.contains("NumberOfPoints=\"300\""),
        "{head}"
    );
    // the scene as run, with defaults filled in, runs again to the same end state
    let again = d.join("again");
    let o = run(&[
        "run",
        out.join("scene.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(fin, std::fs::read_to_string(again.join("final.csv")).unwrap());
    let text = std::fs::read_to_string(out.join("scene.toml")).unwrap();
    assert!(
        text.contains("skin") && text.contains("tangential_damping = true"),
        "{text}"
    );
}

#[test]
fn same_input_same_bits_and_thread_count_does_not_matter() {
    let d = tmp("determinism");
    let scene = box_scene(&d, "");
    let files = ["final.csv", "stats.csv", "trace.csv", "vtk/particles_000020.vtu"];
    let mut results = Vec::new();
    for (k, threads) in ["2", "2", "1"].iter().enumerate() {
        let out = d.join(format!("out{k}"));
        let o = run(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        results.push(files.map(|f| std::fs::read(out.join(f)).unwrap()));
    }
    for (k, f) in files.iter().enumerate() {
        assert!(results[0][k] == results[1][k], "{f}: two runs with 2 threads differ");
        assert!(results[0][k] == results[2][k], "{f}: 1 and 2 threads differ");
    }
    // the run did something: particles fell and touched
    let stats = String::from_utf8(results[0][1].clone()).unwrap();
    let last: Vec<&str> = stats.lines().last().unwrap().split(',').collect();
    assert!(last[4].parse::<usize>().unwrap() > 100, "contacts: {stats}");
}

#[test]
fn heap_first_tenth_of_a_second_matches_liggghts_trajectories() {
    // validation.md: heap, dt = 1e-5, mu = 0.3, seed 1, 10000 steps: positions to 1e-9 m.
    let d = tmp("heapcheck");
    let scene = root().join("examples/repose/scene.toml");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
        "--quiet",
        "--set",
        "simulation.dt=1e-5",
        "--set",
        "simulation.end_time=0.1",
        "--set",
        "output.vtk=false",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let reference =
        std::fs::read_to_string(root().join("validation/liggghts/heap/heapcheck_mu0.3_s1_10000.txt")).unwrap();
    let mut rows = reference.lines().skip_while(|l| !l.starts_with("ITEM: ATOMS")).skip(1);
    let mut refmap = std::collections::HashMap::new();
    for l in rows.by_ref() {
        let f: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        if !f.is_empty() {
            refmap.insert(f[0] as u64, f);
        }
    }
    assert_eq!(refmap.len(), 2217);
    let fin = std::fs::read_to_string(d.join("final.csv")).unwrap();
    let (mut dx, mut dv, mut dw) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0;
    for l in fin.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let id: u64 = f[0].parse().unwrap();
        let v: Vec<f64> = f[3..12].iter().map(|x| x.parse().unwrap()).collect();
        let r = &refmap[&id];
        for k in 0..3 {
            dx = dx.max((v[k] - r[1 + k]).abs());
            dv = dv.max((v[3 + k] - r[4 + k]).abs());
            dw = dw.max((v[6 + k] - r[7 + k]).abs());
        }
        n += 1;
    }
    println!("heap 0.1 s vs LIGGGHTS: max |dx| {dx:.2e} m, |dv| {dv:.2e} m/s, |dw| {dw:.2e} rad/s over {n}");
    assert_eq!(n, 2217);
    assert!(dx < 1e-9, "positions differ by {dx:e} m");
    // round-off level (sphere-physics.md §13.5 reports 1.4e-17 m, 4.2e-14 m/s, 1e-11 rad/s)
    assert!(dx < 1e-15 && dv < 1e-12 && dw < 1e-9, "dx {dx:e} dv {dv:e} dw {dw:e}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    // LIGGGHTS does 24 rebuilds after setup; we count the setup build too
    assert_eq!(summary["neighbor_rebuilds"], 25);
    let stats = std::fs::read_to_string(d.join("stats.csv")).unwrap();
    let last: Vec<&str> = stats.lines().last().unwrap().split(',').collect();
    assert_eq!(last[4], "48", "LIGGGHTS has 48 contacts at 0.1 s");
}

#[test]
fn repose_reproduces_the_reference_metrics_of_liggghts_end_states() {
    // summary.txt of the reference runs: (file, retained, height, repose angle, flank angle)
    let summary = std::fs::read_to_string(root().join("validation/liggghts/heap/summary.txt")).unwrap();
    let mut checked = 0;
    for l in summary.lines().filter(|l| !l.starts_with('#') && l.contains("dt1e-5")) {
        let f: Vec<&str> = l.split_whitespace().collect();
        let file = root().join(format!("validation/liggghts/heap/final/final_{}.txt", f[0]));
        if !file.exists() {
            continue;
        }
        let o = run(&["repose", file.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["retained"].as_u64().unwrap().to_string(), f[1], "{}", f[0]);
        assert!(
            (v["height"].as_f64().unwrap() - f[2].parse::<f64>().unwrap()).abs() < 6e-5,
            "{}",
            f[0]
        );
        assert!(
            (v["repose_angle_deg"].as_f64().unwrap() - f[3].parse::<f64>().unwrap()).abs() < 0.006,
            "{}",
            f[0]
        );
        assert!(
            (v["flank_angle_deg"].as_f64().unwrap() - f[4].parse::<f64>().unwrap()).abs() < 0.006,
            "{}",
            f[0]
        );
        checked += 1;
    }
    assert!(checked >= 7, "checked {checked}");
    // the one-line form and the plot
    let d = tmp("repose");
    let f = root().join("validation/liggghts/heap/final/final_heap_mu0.3_s1_dt1e-5.txt");
    let png = d.join("heap.png");
    let o = run(&["repose", f.to_str().unwrap(), "--plot", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "repose_angle_deg=15.92 height=0.1142 retained=812 flank_angle_deg=19.28"
    );
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
}

/// Runs `check` and `run` on a scene and expects exit 2 with all `needles` in the message.
fn expect_input_error(name: &str, scene_text: &str, files: &[(&str, &str)], needles: &[&str]) {
    let d = tmp(name);
    for (f, t) in files {
        std::fs::write(d.join(f), t).unwrap();
    }
    let scene = d.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    for cmd in ["check", "run"] {
        let mut args = vec![cmd, scene.to_str().unwrap()];
        let out = d.join("out");
        if cmd == "run" {
            args.extend(["--out", out.to_str().unwrap(), "--quiet"]);
        }
        let o = run(&args);
        let msg = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{name} ({cmd}): expected exit 2, got {:?}: {msg}",
            o.status.code()
        );
        for n in needles {
            assert!(msg.contains(n), "{name} ({cmd}): message lacks '{n}':\n{msg}");
        }
        assert!(msg.contains("fix:"), "{name}: message gives no fix:\n{msg}");
        assert!(!msg.contains("panicked"), "{name}: panic:\n{msg}");
        if cmd == "run" {
            assert!(!out.join("final.csv").exists(), "{name}: partial output written");
        }
    }
}

const BASE: &str = r#"
[simulation]
dt = 1e-6
end_time = 1e-5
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
[particles.col]
kind = "file"
file = "p.csv"
shape = "ball"
material = "glass"
"#;

const CSV: &str = "id,x,y,z\n1,0,0.1,0\n2,0,0.2,0\n";

#[test]
fn bad_scenes_exit_2_with_a_message_naming_the_key_and_the_fix() {
    let c = [("p.csv", CSV)];
    expect_input_error(
        "unknown_key",
        &BASE.replace("friction = 0.3", "friction = 0.3\nfricton = 1"),
        &c,
        &["scene.toml", "line", "fricton"],
    );
    expect_input_error(
        "missing_material",
        &BASE.replace("material = \"glass\"", "material = \"steel\""),
        &c,
        &["particles.col.material", "steel"],
    );
    expect_input_error(
        "zero_modulus",
        &BASE.replace("1e8", "0.0"),
        &c,
        &["materials.glass.youngs_modulus"],
    );
    expect_input_error(
        "negative_modulus",
        &BASE.replace("1e8", "-1e8"),
        &c,
        &["materials.glass.youngs_modulus"],
    );
    expect_input_error(
        "poisson",
        &BASE.replace("0.3\n[inter", "0.7\n[inter"),
        &c,
        &["materials.glass.poisson_ratio", "0.7"],
    );
    expect_input_error(
        "restitution_zero",
        &BASE.replace("restitution = 0.5", "restitution = 0.0"),
        &c,
        &["interactions.default.restitution"],
    );
    expect_input_error(
        "restitution_big",
        &BASE.replace("restitution = 0.5", "restitution = 1.5"),
        &c,
        &["interactions.default.restitution"],
    );
    expect_input_error(
        "negative_friction",
        &BASE.replace("friction = 0.3", "friction = -0.3"),
        &c,
        &["interactions.default.friction"],
    );
    expect_input_error(
        "dt_rayleigh",
        &BASE.replace("dt = 1e-6", "dt = 1e-3"),
        &c,
        &["simulation.dt", "Rayleigh"],
    );
    expect_input_error(
        "dt_zero",
        &BASE.replace("dt = 1e-6", "dt = 0.0"),
        &c,
        &["simulation.dt"],
    );
    expect_input_error(
        "no_interaction",
        &BASE.replace(
            "[interactions.default]",
            "[interactions.x]\npair = [\"glass\", \"glass2\"]",
        ),
        &c,
        &["glass2"],
    );
    expect_input_error(
        "missing_pair",
        &BASE.replace("[interactions.default]\nrestitution = 0.5\nfriction = 0.3\n", ""),
        &c,
        &["no coefficients", "(glass, glass)"],
    );
    expect_input_error(
        "unknown_shape",
        &BASE.replace("shape = \"ball\"", "shape = \"cube\""),
        &c,
        &["particles.col.shape", "cube"],
    );
    expect_input_error(
        "bad_kind",
        &BASE.replace("kind = \"file\"", "kind = \"files\""),
        &c,
        &["files"],
    );
    expect_input_error("unreadable_csv", BASE, &[], &["p.csv", "cannot read"]);
    expect_input_error(
        "nan_csv",
        BASE,
        &[("p.csv", "id,x,y,z\n1,0,0.1,0\n2,0,NaN,0\n")],
        &["p.csv", "line 3", "not finite"],
    );
    expect_input_error(
        "duplicate_ids",
        BASE,
        &[("p.csv", "id,x,y,z\n1,0,0.1,0\n1,0,0.2,0\n")],
        &["p.csv", "duplicate id 1"],
    );
    expect_input_error(
        "overlap",
        BASE,
        &[("p.csv", "id,x,y,z\n1,0,0.1,0\n2,0,0.105,0\n")],
        &["particles 1 and 2 overlap"],
    );
    expect_input_error("wall_overlap", &format!("{BASE}\n[walls.floor]\nkind = \"plane\"\npoint = [0.0, 0.1, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"glass\"\n"), &c, &["overlaps wall 'floor'"]);
    expect_input_error("zero_normal", &format!("{BASE}\n[walls.floor]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\nmaterial = \"glass\"\n"), &c, &["walls.floor.normal"]);
    expect_input_error(
        "outside_domain",
        &format!("{BASE}\n[domain]\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 0.15, 1.0]\n"),
        &c,
        &["outside the domain"],
    );
    expect_input_error(
        "pack_overfull",
        &BASE.replace(
            "kind = \"file\"\nfile = \"p.csv\"",
            "kind = \"pack\"\ncount = 100000\nregion = { box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] } }",
        ),
        &c,
        &["particles.col", "placed only"],
    );
    expect_input_error(
        "trace_id",
        &format!("{BASE}\n[output]\ntrace = {{ ids = [99] }}\n"),
        &c,
        &["output.trace.ids", "99"],
    );
    expect_input_error("toml_syntax", "[simulation\ndt = 1", &c, &["not valid TOML"]);
    expect_input_error(
        "mesh_shape",
        &BASE.replace(
            "kind = \"sphere\"\ndiameter = 0.01",
            "kind = \"mesh\"\nfile = \"x.stl\"",
        ),
        &c,
        &["x.stl", "cannot read"],
    );
}

#[test]
fn bad_options_exit_2() {
    let d = tmp("options");
    std::fs::write(d.join("p.csv"), CSV).unwrap();
    let scene = d.join("scene.toml");
    std::fs::write(&scene, BASE).unwrap();
    let s = scene.to_str().unwrap();
    for (args, needle) in [
        (vec!["run", s, "--set", "simulaton.dt=1"], "unknown path"),
        (vec!["run", s, "--set", "simulation.dt"], "KEY=VALUE"),
        (vec!["run", s, "--set", "simulation.dt=fast"], "simulation"),
        (vec!["run", s, "--threads", "0"], "--threads"),
        (vec!["run", "/nonexistent/scene.toml"], "cannot read"),
        (vec!["run", s, "--bogus"], "--bogus"),
        (vec!["repose", "/nonexistent/final.csv"], "cannot read"),
        (vec!["repose", s, "--axis", "w"], "--axis"),
    ] {
        let o = run(&args);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
        assert!(msg.contains(needle), "{args:?}: {msg}");
        assert!(!msg.contains("panicked"), "{args:?}: {msg}");
    }
    // a valid --set changes the run
    let o = run(&["check", s, "--set", "simulation.dt=2e-6"]);
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("5 steps"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn unstable_run_exits_3_after_writing_what_it_had() {
    // two soft spheres thrown at each other at 300 m/s: they pass into each other
    let d = tmp("unstable");
    std::fs::write(d.join("p.csv"), "id,x,y,z,vy\n1,0,0.1,0,-300\n2,0,0.088,0,300\n").unwrap();
    let scene = d.join("scene.toml");
    std::fs::write(
        &scene,
        BASE.replace("end_time = 1e-5", "end_time = 1e-3").replace("1e8", "1e6"),
    )
    .unwrap();
    let out = d.join("out");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{msg}");
    assert!(msg.contains("unstable") && msg.contains("step"), "{msg}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "unstable");
    assert!(out.join("final.csv").exists());
}

#[test]
fn mass_prints_exact_properties_and_rejects_broken_meshes() {
    let d = tmp("mass");
    let (a, b, c) = (0.01, 0.02, 0.005);
    std::fs::write(d.join("box.stl"), box_stl(a, b, c, &[], false)).unwrap();
    let o = run(&[
        "mass",
        d.join("box.stl").to_str().unwrap(),
        "--density",
        "2000",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = 2000.0 * a * b * c;
    let close = |x: &serde_json::Value, want: f64| (x.as_f64().unwrap() - want).abs() <= 1e-12 * want.abs().max(1e-30);
    assert!(close(&v["volume"], a * b * c) && close(&v["mass"], m), "{v}");
    assert!(v["convex"]["status"] == "exact" && v["convex"]["faces"] == 6, "{v}");
    for (k, want) in [a / 2.0, b / 2.0, c / 2.0].iter().enumerate() {
        assert!(close(&v["center_of_mass"][k], *want), "{v}");
    }
    let ix = m * (b * b + c * c) / 12.0;
    assert!(close(&v["inertia"][0][0], ix), "{v}");
    assert!(v["inertia"][0][1].as_f64().unwrap().abs() < 1e-12 * ix);
    // ascending principal moments: about z (m(a²+b²)/12) is not the smallest
    let pm: Vec<f64> = (0..3).map(|k| v["principal_moments"][k].as_f64().unwrap()).collect();
    assert!(pm[0] <= pm[1] && pm[1] <= pm[2]);
    assert!((pm[2] - m * (a * a + b * b) / 12.0).abs() < 1e-12 * pm[2]);
    // --scale: volume scales with s³
    let o = run(&["mass", d.join("box.stl").to_str().unwrap(), "--scale", "1000", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(close(&v["volume"], a * b * c * 1e9), "{v}");
    // an inverted mesh is fixed with a warning
    std::fs::write(d.join("inv.stl"), box_stl(a, b, c, &[], true)).unwrap();
    let o = run(&["mass", d.join("inv.stl").to_str().unwrap(), "--json"]);
    assert!(o.status.success() && stderr(&o).contains("inverted"), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(close(&v["volume"], a * b * c));
    // broken meshes: exit 2, file named, a fix given, no panic
    std::fs::write(d.join("open.stl"), box_stl(a, b, c, &[3], false)).unwrap();
    let mut nan = box_stl(a, b, c, &[], false);
    nan = nan.replacen("vertex 0.01 0 0", "vertex NaN 0 0", 1);
    std::fs::write(d.join("nan.stl"), nan).unwrap();
    // a binary STL cut short
    let mut bin = vec![0u8; 80];
    bin.extend(12u32.to_le_bytes());
    bin.extend(vec![0u8; 50 * 12 - 7]);
    std::fs::write(d.join("trunc.stl"), bin).unwrap();
    std::fs::write(d.join("junk.stl"), "hello world\n").unwrap();
    for (f, needle) in [
        ("open.stl", "not closed"),
        ("nan.stl", "line"),
        ("trunc.stl", "truncated"),
        ("junk.stl", "junk.stl"),
        ("missing.stl", "missing.stl"),
    ] {
        let o = run(&["mass", d.join(f).to_str().unwrap()]);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{f}: {msg}");
        assert!(
            msg.contains(f) && msg.contains(needle) && msg.contains("fix") && !msg.contains("panicked"),
            "{f}: {msg}"
        );
    }
}

#[test]
fn mesh_particles_move_as_rigid_bodies_and_are_written_in_the_interface_frames() {
    let d = tmp("meshrun");
    std::fs::write(d.join("box.stl"), box_stl(0.01, 0.02, 0.005, &[], false)).unwrap();
    // the file frame's centre of mass is (0.005, 0.01, 0.0025); spin about the file's z axis
    std::fs::write(
        d.join("p.csv"),
        "id,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz\n1,0,0,0,0.1,0,0,0,0,2,1,0,0,0\n",
    )
    .unwrap();
    let scene = format!(
        "{}\n[shapes.brick]\nkind = \"mesh\"\nfile = \"box.stl\"\n[particles.bricks]\nkind = \"file\"\nfile = \"p.csv\"\nshape = \"brick\"\nmaterial = \"glass\"\n",
        BASE.replace("[particles.col]\nkind = \"file\"\nfile = \"p.csv\"\nshape = \"ball\"\nmaterial = \"glass\"\n", "")
            .replace("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, 0.0, 0.0]")
            .replace("end_time = 1e-5", "end_time = 0.5")
            .replace("dt = 1e-6", "dt = 1e-4")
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
    // time-step guidance from the stiffest contact the volumetric model can produce
    assert!(stderr(&o).contains("shortest mesh contact"), "{}", stderr(&o));
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let row: Vec<f64> = fin
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(3)
        .map(|x| x.parse().unwrap())
        .collect();
    // x, y, z, vx, vy, vz, wx, wy, wz, qw, qx, qy, qz, radius
    assert!((row[0] - 0.05).abs() < 1e-12, "moved {}", row[0]);
    // spin about the file z axis, a principal axis: a rotation by 2 rad/s × 0.5 s = 1 rad about z
    assert!((row[8] - 2.0).abs() < 1e-9 && row[6].abs() < 1e-9, "omega {row:?}");
    let (qw, qz) = (row[9], row[12]);
    assert!(
        (qw - 0.5f64.cos()).abs() < 1e-9 && (qz - 0.5f64.sin()).abs() < 1e-9,
        "orientation {row:?}"
    );
    let r_eq = (3.0 * 1e-6 / (4.0 * std::f64::consts::PI)).cbrt();
    assert!((row[13] - r_eq).abs() < 1e-12, "radius {}", row[13]);
    // a mesh final.csv reads back as it is (with its radius column), also next to a wall the
    // body touches: the wall check uses the body's vertices, not its bounding sphere
    let again = d.join("again.toml");
    let scene2 = std::fs::read_to_string(d.join("scene.toml")).unwrap().replace("file = \"p.csv\"", &format!("file = \"{}\"", out.join("final.csv").display()))
        + "[walls.floor]\nkind = \"plane\"\npoint = [0.0, -0.0096, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"glass\"\n";
    std::fs::write(&again, scene2).unwrap();
    let o = run(&["check", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // (its lowest vertex is at y = -0.00961: a wall at -0.005 cuts 4.6 mm deep and is refused)
    let sunk = std::fs::read_to_string(&again)
        .unwrap()
        .replace("-0.0096, 0.0]", "-0.005, 0.0]");
    std::fs::write(&again, sunk).unwrap();
    let o = run(&["check", again.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("overlaps wall 'floor'"), "{}", stderr(&o));
    // the surfaces are in the VTK series, one file per snapshot
    let pvd = std::fs::read_to_string(out.join("vtk/particles.pvd")).unwrap();
    assert!(
        pvd.contains("bodies_000000.vtp") && out.join("vtk/bodies_000020.vtp").exists(),
        "{pvd}"
    );
}

#[test]
fn lambda_writes_image_data_that_sums_to_the_volume() {
    let d = tmp("lambda");
    std::fs::write(d.join("box.stl"), box_stl(0.01, 0.02, 0.005, &[], false)).unwrap();
    let out = d.join("box.vti");
    let o = run(&[
        "lambda",
        d.join("box.stl").to_str().unwrap(),
        "--cell",
        "0.0013",
        "--rotate",
        "1,2,3,40",
        "--translate",
        "-0.01,0,0.5",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["relative_difference"].as_f64().unwrap().abs() < 1e-12, "{v}");
    assert!((v["mesh_volume"].as_f64().unwrap() - 1e-6).abs() < 1e-18);
    let head = String::from_utf8_lossy(&std::fs::read(&out).unwrap()[..400]).into_owned();
    assert!(head.contains("ImageData") && head.contains("lambda"), "{head}");
    let stl = d.join("box.stl");
    let stl = stl.to_str().unwrap();
    for (args, needle) in [
        (vec!["--cell", "0"], "--cell"),
        (vec!["--cell", "0.001", "--rotate", "0,0,0,10"], "axis"),
        (vec!["--cell", "0.001", "--translate", "1,2"], "x,y,z"),
    ] {
        let mut a = vec!["lambda", stl, "--out", "/tmp/x.vti"];
        a.extend(args);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{a:?}: {}", stderr(&o));
    }
}

#[test]
fn mesh_packs_have_seeded_random_orientations_and_mix_with_spheres() {
    let d = tmp("mixed");
    let ico = root().join("shapes/icosahedron.stl");
    let scene = format!(
        r#"
[simulation]
dt = 1e-5
end_time = 0.01
gravity = [0.0, -9.81, 0.0]
[materials.m]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.3
[shapes.ico]
kind = "mesh"
file = "{}"
[shapes.ball]
kind = "sphere"
diameter = 0.002
[particles.a]
kind = "pack"
region = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }} }}
count = 50
shape = "ico"
material = "m"
seed = 3
random_orientation = true
"#,
        ico.display()
    );
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let mut finals = Vec::new();
    for k in 0..2 {
        let out = d.join(format!("out{k}"));
        let o = run(&[
            "run",
            d.join("scene.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        finals.push(std::fs::read_to_string(out.join("final.csv")).unwrap());
    }
    assert_eq!(finals[0], finals[1]);
    let (mut ico_rows, mut ball_rows, mut distinct) = (0, 0, std::collections::HashSet::new());
    for l in finals[0].lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let q: Vec<f64> = f[12..16].iter().map(|x| x.parse().unwrap()).collect();
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{l}");
        if f[1] == "ico" {
            ico_rows += 1;
            distinct.insert(f[12].to_string());
            let r: f64 = f[16].parse().unwrap();
            let r_eq = (3.0 * 2.536618e-9 / (4.0 * std::f64::consts::PI)).cbrt();
            assert!((r / r_eq - 1.0).abs() < 1e-6, "{l}");
        } else {
            ball_rows += 1;
            assert_eq!(&f[12..16], ["1.0", "0.0", "0.0", "0.0"], "{l}");
        }
    }
    assert_eq!((ico_rows, ball_rows), (50, 0));
    assert!(distinct.len() > 45, "orientations are not random: {}", distinct.len());
    // spheres and meshes in one scene: spheres meet the icosahedra on their faces, edges and
    // corners (sphere_body.rs); the scene runs and nothing leaves the box
    let mixed = std::fs::read_to_string(d.join("scene.toml")).unwrap()
        + "[particles.b]\nkind = \"pack\"\nregion = { box = { min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] } }\ncount = 50\nshape = \"ball\"\nmaterial = \"m\"\n";
    std::fs::write(d.join("mixed.toml"), mixed).unwrap();
    let o = run(&["check", d.join("mixed.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("mixed_out");
    let o = run(&[
        "run",
        d.join("mixed.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "simulation.end_time=0.01",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    assert_eq!(
        fin.lines().skip(1).filter(|l| l.contains(",ball,")).count(),
        50,
        "{fin}"
    );
    assert_eq!(fin.lines().skip(1).filter(|l| l.contains(",ico,")).count(), 50);
}

#[test]
fn overlap_reports_the_exact_region_with_the_normal_from_a_toward_b() {
    let d = tmp("overlap");
    std::fs::write(d.join("cube.stl"), box_stl(0.01, 0.01, 0.01, &[], false)).unwrap();
    let cube = d.join("cube.stl");
    let c = cube.to_str().unwrap();
    let json = |args: &[&str]| -> serde_json::Value {
        let o = run(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let close = |v: &serde_json::Value, want: f64, scale: f64| (v.as_f64().unwrap() - want).abs() < 1e-9 * scale;
    // B = A moved 9 mm along x: a 1 × 10 × 10 mm slab, force on B along +x
    let v = json(&["overlap", c, c, "--translate", "0.009,0,0", "--json"]);
    let r = &v["regions"][0];
    assert!(close(&r["volume"], 1e-7, 1e-7) && close(&r["area"], 1e-4, 1e-4), "{v}");
    assert!(
        close(&r["centroid"][0], 0.0095, 0.01) && close(&r["normal"][0], 1.0, 1.0),
        "{v}"
    );
    // B sunk 2 mm into the half-space y < 0
    let v = json(&["overlap", "plane:0,1,0,0", c, "--translate", "0,-0.002,0", "--json"]);
    let r = &v["regions"][0];
    assert!(
        close(&r["volume"], 2e-7, 2e-7) && close(&r["normal"][1], 1.0, 1.0) && close(&r["centroid"][1], -0.001, 0.01),
        "{v}"
    );
    // the vector area is listed too
    assert!(close(&r["vector_area"][1], 1e-4, 1e-4), "{v}");
    // apart: no regions
    let v = json(&["overlap", c, c, "--translate", "0.02,0,0", "--json"]);
    assert_eq!(v["regions"].as_array().unwrap().len(), 0);
    // engulfed: a box wholly inside the plane's solid, or two coincident boxes, is one region
    // with the whole volume, no area and no normal (it used to be dropped: "no overlap")
    for args in [
        vec!["overlap", "plane:0,1,0,0.5", c, "--json"],
        vec!["overlap", c, c, "--json"],
    ] {
        let v = json(&args);
        let r = &v["regions"][0];
        assert!(
            close(&r["volume"], 1e-6, 1e-6) && r["area"].as_f64().unwrap() < 1e-15,
            "{args:?}: {v}"
        );
        assert!(r["normal"].is_null(), "{args:?}: {v}");
    }
    let o = run(&["overlap", c, c]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("normal=none (engulfed"),
        "{o:?}"
    );
    // a bad plane and a non-convex B: exit 2
    for args in [
        vec!["overlap", "plane:0,0,0,1", c],
        vec!["overlap", c, "shapes-missing.stl"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    // non-convex shapes: every region. A U 30 mm wide (prongs [0, 10] and [20, 30] mm in x,
    // up to y = 30 mm, 10 mm deep) and a bar 40 mm long pressed 3 mm into both prong tops,
    // reaching past the U's faces z = 0 and 10 mm: two regions, each 10 × 3 × 10 mm
    let u = talus_core::mesh::primitives::u_prism(1.0).map(|v| v * 0.01);
    let tris: Vec<[talus_core::Vec3; 3]> = (0..u.triangles.len()).map(|t| u.corners(t)).collect();
    talus_io::stl::write_stl_binary(&d.join("u.stl"), &tris).unwrap();
    std::fs::write(d.join("bar.stl"), box_stl(0.04, 0.01, 0.014, &[], false)).unwrap();
    let (us, bar) = (d.join("u.stl"), d.join("bar.stl"));
    let v = json(&[
        "overlap",
        us.to_str().unwrap(),
        bar.to_str().unwrap(),
        "--translate",
        "-0.005,0.027,-0.002",
        "--json",
    ]);
    let mut r = v["regions"].as_array().unwrap().clone();
    assert_eq!(r.len(), 2, "{v}");
    r.sort_by(|a, b| {
        a["centroid"][0]
            .as_f64()
            .partial_cmp(&b["centroid"][0].as_f64())
            .unwrap()
    });
    // the U's corners went through float32 (binary STL): 1e-6 relative
    let near = |v: &serde_json::Value, want: f64, scale: f64| (v.as_f64().unwrap() - want).abs() < 1e-6 * scale;
    for (reg, x) in r.iter().zip([0.005, 0.025]) {
        assert!(
            near(&reg["volume"], 3e-7, 3e-7) && near(&reg["area"], 1e-4, 1e-4),
            "{v}"
        );
        assert!(
            near(&reg["centroid"][0], x, 0.01) && near(&reg["centroid"][1], 0.0285, 0.01),
            "{v}"
        );
        assert!(near(&reg["normal"][1], 1.0, 1.0), "force on B up: {v}");
    }
    let o = run(&[
        "overlap",
        us.to_str().unwrap(),
        bar.to_str().unwrap(),
        "--translate",
        "-0.005,0.027,-0.002",
    ]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 2, "{o:?}");
    // the scanned rock against the plane: a region, through its decomposition
    let rock = root().join("shapes/Rock.stl");
    let v = json(&["overlap", "plane:0,0,1,0", rock.to_str().unwrap(), "--json"]);
    assert!(!v["regions"].as_array().unwrap().is_empty(), "{v}");
}
