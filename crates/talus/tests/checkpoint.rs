//! Checkpoints and `--resume` through the binary (interface.md, "Checkpoints"): a resumed run
//! writes the same `final.csv`, the same later `stats.csv` rows and VTK snapshots as the
//! uninterrupted one (spheres and icosahedra, three checkpoint times, 1 and 2 threads); resumed
//! in its own run directory it leaves that directory as the uninterrupted run does; a damaged,
//! foreign or unfitting checkpoint is refused with exit 2 and a fix, before anything is written.

use std::path::{Path, PathBuf};

mod common;
use common::*;

/// 150 spheres falling onto a floor in a box: 2000 steps, snapshots every 250, trace every 50,
/// checkpoints every 375 steps (one of them, 750, on a snapshot step).
fn sphere_scene(dir: &Path) -> PathBuf {
    let text = r#"
[simulation]
dt = 2e-5
end_time = 0.04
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
region = { box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.05, 0.1] } }
count = 150
shape = "ball"
material = "glass"
seed = 4
velocity = [0.1, -0.3, 0.0]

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
every = 0.005
checkpoint_every = 0.0075
trace = { ids = [1, 2], every_steps = 50 }
"#;
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// 24 icosahedra (radius 6 mm, from `ico.stl`) poured onto a floor: 1500 steps, checkpoints
/// every 300.
fn ico_scene(dir: &Path) -> PathBuf {
    let ico = talus_core::mesh::primitives::icosphere(0, 0.006);
    std::fs::write(dir.join("ico.stl"), mesh_stl(&ico)).unwrap();
    let text = r#"
[simulation]
dt = 1e-5
end_time = 0.015
gravity = [0.0, -9.81, 0.0]

[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3

[interactions.default]
restitution = 0.5
friction = 0.4

[shapes.ico]
kind = "mesh"
file = "ico.stl"

[particles.pour]
kind = "pack"
region = { box = { min = [0.0, 0.007, 0.0], max = [0.07, 0.03, 0.07] } }
count = 24
shape = "ico"
material = "glass"
seed = 3
velocity = [0.0, -1.5, 0.0]
random_orientation = true

[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"

[output]
every = 0.0025
checkpoint_every = 0.003
"#;
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `talus ARGS --quiet` and asserts that it succeeded.
fn run_ok(args: &[&str]) -> std::process::Output {
    let mut a = args.to_vec();
    a.push("--quiet");
    let o = run(&a);
    assert!(o.status.success(), "talus {args:?}: {}", stderr(&o));
    o
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn ckpt(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("checkpoints/step-{step:09}.ckpt"))
}

/// Every file under `dir` (relative names), sorted.
fn files(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push(p.strip_prefix(base).unwrap().display().to_string());
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

fn copy_dir(from: &Path, to: &Path) {
    for f in files(from) {
        std::fs::create_dir_all(to.join(&f).parent().unwrap()).unwrap();
        std::fs::copy(from.join(&f), to.join(&f)).unwrap();
    }
}

/// The rows of a CSV with a `time,step` or `time,id` layout after the checkpoint's time.
fn rows_after(csv: &[u8], step: u64, dt: f64) -> Vec<String> {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() > (step as f64 + 0.5) * dt)
        .map(str::to_string)
        .collect()
}

/// Runs `scene` uninterrupted, then from each checkpoint in `steps` on 1 and 2 threads into a
/// new directory, and from the middle one in a copy of the run's own directory.
fn resume_equals_uninterrupted(name: &str, scene_of: fn(&Path) -> PathBuf, dt: f64, steps: [u64; 3]) {
    let d = tmp(name);
    let scene = scene_of(&d);
    let sc = scene.to_str().unwrap();
    let full = d.join("full");
    run_ok(&["run", sc, "--out", full.to_str().unwrap(), "--threads", "2"]);
    let fin = read(&full.join("final.csv"));
    for &step in &steps {
        let c = ckpt(&full, step);
        assert!(c.is_file(), "no checkpoint at step {step}: {:?}", files(&full));
        for threads in ["1", "2"] {
            let out = d.join(format!("from-{step}-{threads}"));
            let o = out.to_str().unwrap();
            run_ok(&[
                "run",
                sc,
                "--resume",
                c.to_str().unwrap(),
                "--out",
                o,
                "--threads",
                threads,
            ]);
            let what = format!("{name} resumed at step {step} on {threads} thread(s)");
            assert!(read(&out.join("final.csv")) == fin, "{what}: final.csv differs");
            for f in ["stats.csv", "trace.csv"].iter().filter(|f| full.join(f).exists()) {
                let (a, b) = (read(&out.join(f)), read(&full.join(f)));
                let want = rows_after(&b, step, dt);
                assert!(!want.is_empty(), "{what}: {f} has rows after the checkpoint");
                let got: Vec<String> = String::from_utf8(a)
                    .unwrap()
                    .lines()
                    .skip(1)
                    .map(str::to_string)
                    .collect();
                assert!(got == want, "{what}: {f} differs after the checkpoint");
            }
            // the snapshots after the checkpoint, under the uninterrupted run's names
            let vtk: Vec<String> = files(&out).into_iter().filter(|f| f.starts_with("vtk/")).collect();
            assert!(
                vtk.iter().any(|f| f.ends_with(".vtu")) || !full.join("vtk").exists(),
                "{what}: {vtk:?}"
            );
            for f in vtk.iter().filter(|f| !f.ends_with(".pvd")) {
                assert!(read(&out.join(f)) == read(&full.join(f)), "{what}: {f} differs");
            }
            let s = summary(&out);
            assert_eq!(s["status"], "completed", "{s}");
            assert_eq!(s["resumed_at_step"], step, "{s}");
            assert!(
                s["resumed_from"]
                    .as_str()
                    .unwrap()
                    .ends_with(&format!("step-{step:09}.ckpt")),
                "{s}"
            );
        }
    }
    // resumed in (a copy of) its own run directory: the files up to the checkpoint are kept,
    // the later ones are written again; the directory ends as the uninterrupted run left it
    let own = d.join("own");
    copy_dir(&full, &own);
    let c = ckpt(&own, steps[1]);
    let o = run(&[
        "run",
        sc,
        "--resume",
        c.to_str().unwrap(),
        "--out",
        own.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("continuing the run"), "{}", stderr(&o));
    assert_eq!(files(&own), files(&full));
    for f in files(&full) {
        if !["summary.json", "scene.toml", ".talus-run"].contains(&f.as_str()) {
            assert!(
                read(&own.join(&f)) == read(&full.join(&f)),
                "{name} resumed in place: {f} differs"
            );
        }
    }
}

#[test]
fn a_sphere_heap_resumed_from_a_checkpoint_writes_the_uninterrupted_files() {
    resume_equals_uninterrupted("ckpt-spheres", sphere_scene, 2e-5, [375, 750, 1875]);
}

#[test]
fn an_icosahedron_pour_resumed_from_a_checkpoint_writes_the_uninterrupted_files() {
    resume_equals_uninterrupted("ckpt-ico", ico_scene, 1e-5, [300, 900, 1200]);
    // the mesh pairs were in contact at the checkpoints (their histories and faces mattered)
    let d = std::env::temp_dir().join(format!("talus-test-{}-ckpt-ico", std::process::id()));
    let c = talus_io::checkpoint::read(&ckpt(&d.join("full"), 1200)).unwrap();
    let nb = c.state.neighbors.unwrap();
    assert!(
        nb.pairs.iter().any(|p| p.active),
        "no mesh pair in contact at step 1200"
    );
    // a changed shape file makes it another scene
    std::fs::write(
        d.join("ico.stl"),
        mesh_stl(&talus_core::mesh::primitives::icosphere(0, 0.0061)),
    )
    .unwrap();
    let o = run(&[
        "run",
        d.join("scene.toml").to_str().unwrap(),
        "--resume",
        ckpt(&d.join("full"), 1200).to_str().unwrap(),
        "--out",
        d.join("changed").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("another scene") && stderr(&o).contains("fix:"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("changed").exists());
}

/// Icosahedra of scales 0.7 to 1.3 (`scale = { uniform = ... }`) poured by a stream onto a
/// floor.
fn scaled_scene(dir: &Path) -> PathBuf {
    let p = ico_scene(dir);
    let text = std::fs::read_to_string(&p).unwrap();
    let pack = text.find("[particles.pour]").unwrap();
    let walls = text.find("[walls.floor]").unwrap();
    let stream = r#"[particles.pour]
kind = "stream"
inlet = { box = { min = [0.0, 0.01, 0.0], max = [0.07, 0.04, 0.07] } }
rate = 4000.0
stop = 0.008
every = 0.002
shape = "ico"
scale = { uniform = [0.7, 1.3] }
material = "glass"
seed = 5
velocity = [0.0, -1.0, 0.0]
random_orientation = true

"#;
    let text = format!("{}{}{}", &text[..pack], stream, &text[walls..]);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_pour_of_scaled_icosahedra_resumes_bit_for_bit_and_its_final_csv_reads_back_at_its_sizes() {
    resume_equals_uninterrupted("ckpt-scaled", scaled_scene, 1e-5, [300, 600, 1200]);
    let d = std::env::temp_dir().join(format!("talus-test-{}-ckpt-scaled", std::process::id()));
    // the sizes: many classes, within the range
    let fin = std::fs::read_to_string(d.join("full/final.csv")).unwrap();
    let r0 = {
        let m = talus_core::shape::MeshShape::new(&talus_core::mesh::primitives::icosphere(0, 0.006), 4.0);
        m.equivalent_radius()
    };
    let radii: Vec<f64> = fin
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(radii.len() > 20, "{}", radii.len());
    let mut classes: Vec<u64> = radii.iter().map(|r| r.to_bits()).collect();
    classes.sort();
    classes.dedup();
    assert!(classes.len() > radii.len() / 2, "{} classes", classes.len());
    for r in &radii {
        assert!((0.7 - 1e-12..=1.3 + 1e-12).contains(&(r / r0)), "{}", r / r0);
    }
    // final.csv as a file group: each particle at its size (mass and inertia of its class)
    let full = talus_io::build::build(&talus_io::scene::load(&d.join("scene.toml"), &[]).unwrap()).unwrap();
    let text = std::fs::read_to_string(d.join("scene.toml")).unwrap();
    let pour = text.find("[particles.pour]").unwrap();
    let walls = text.find("[walls.floor]").unwrap();
    let back = format!(
        "{}[particles.pour]\nkind = \"file\"\nfile = \"full/final.csv\"\nshape = \"ico\"\nmaterial = \"glass\"\n\n{}",
        &text[..pour],
        &text[walls..]
    );
    std::fs::write(d.join("back.toml"), back).unwrap();
    // rows spread apart (the run ended mid-impact, which a start refuses), sizes as written
    let head = fin.lines().next().unwrap();
    let y = head.split(',').position(|c| c == "y").unwrap();
    let mut rows = vec![head.to_string()];
    for (k, l) in fin.lines().skip(1).enumerate() {
        let mut c: Vec<String> = l.split(',').map(String::from).collect();
        c[y] = format!("{}", 0.05 + 0.03 * k as f64);
        rows.push(c.join(","));
    }
    std::fs::create_dir_all(d.join("spread")).unwrap();
    std::fs::write(d.join("spread/final.csv"), rows.join("\n") + "\n").unwrap();
    let back = std::fs::read_to_string(d.join("back.toml"))
        .unwrap()
        .replace("full/final.csv", "spread/final.csv");
    std::fs::write(d.join("back.toml"), back).unwrap();
    let ls = talus_io::scene::load(&d.join("back.toml"), &[]).unwrap();
    let read = talus_io::build::build(&ls).unwrap();
    let mut sim = full.sim;
    sim.advance(full.nsteps);
    let (a, b) = (sim.particles(), read.sim.particles());
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        let j = (0..b.len()).find(|&j| b.id[j] == a.id[i]).unwrap();
        assert!(
            (a.mass[i] - b.mass[j]).abs() <= 1e-14 * a.mass[i],
            "{} {}",
            a.mass[i],
            b.mass[j]
        );
        assert!((a.inertia[i] - b.inertia[j]).length() <= 1e-13 * a.inertia[i].length());
    }
}

/// The soak scene: 20 020 spheres of 5 to 7 mm poured by a stream for 0.5 s into a box of
/// planes, settling until 0.9 s, a checkpoint every 0.15 s.
fn soak_scene(dir: &Path) -> PathBuf {
    let text = r#"
[simulation]
dt = 2.5e-5
end_time = 0.9
gravity = [0.0, -9.81, 0.0]
[domain]
min = [-0.11, -0.01, -0.11]
max = [0.11, 0.6, 0.11]
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.3
friction = 0.5
[shapes.bead]
kind = "sphere"
diameter = 0.006
[particles.pour]
kind = "stream"
inlet = { rectangle = { center = [0.0, 0.5, 0.0], normal = [0.0, -1.0, 0.0], size = [0.18, 0.18] } }
rate = 40000.0
shape = "bead"
diameter = { uniform = [0.005, 0.007] }
material = "glass"
velocity = [0.0, -2.0, 0.0]
stop = 0.5
seed = 11
[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"
[walls.left]
kind = "plane"
point = [-0.1, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
material = "glass"
[walls.right]
kind = "plane"
point = [0.1, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]
material = "glass"
[walls.back]
kind = "plane"
point = [0.0, 0.0, -0.1]
normal = [0.0, 0.0, 1.0]
material = "glass"
[walls.front]
kind = "plane"
point = [0.0, 0.0, 0.1]
normal = [0.0, 0.0, -1.0]
material = "glass"
[output]
every = 0.05
vtk = false
checkpoint_every = 0.15
"#;
    let path = dir.join("soak.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The soak test (issue 17; about 4 minutes on 2 cores): the 20 000-sphere pour resumed from
/// a checkpoint during the pour, just after it and while the bed settles, on 1 and 2 threads and
/// in its own directory, writes the uninterrupted run's files; the stream inserted all it was
/// asked for.
#[test]
#[ignore]
fn soak_a_20000_sphere_pour_resumed_midway_writes_the_uninterrupted_files() {
    resume_equals_uninterrupted("ckpt-soak", soak_scene, 2.5e-5, [6000, 24000, 30000]);
    let d = std::env::temp_dir().join(format!("talus-test-{}-ckpt-soak", std::process::id()));
    let s = summary(&d.join("full"));
    let st = &s["streams"][0];
    // 143 insertions of 140: 20 020 asked for
    assert!(st["inserted"].as_u64().unwrap() >= 20_000, "{s}");
    assert_eq!(
        st["inserted"].as_f64().unwrap(),
        st["requested"].as_f64().unwrap(),
        "{s}"
    );
    assert_eq!(s["particles"], st["inserted"], "nothing lost: {s}");
}

/// `talus run SCENE --resume CKPT --out DIR [extra]` exits 2, naming each of `needles` and a
/// fix, and writes nothing into DIR.
fn refused(scene: &Path, ckpt: &Path, out: &Path, extra: &[&str], needles: &[&str]) {
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--resume",
        ckpt.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let o = run(&args);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{needles:?}: {msg}");
    for n in needles {
        assert!(msg.contains(n), "expected {n:?} in: {msg}");
    }
    assert!(
        msg.contains("error:") && msg.contains("fix:") && !msg.contains("panicked"),
        "{msg}"
    );
    assert!(!out.exists(), "{needles:?}: {} was written", out.display());
}

#[test]
fn damaged_foreign_and_unfitting_checkpoints_are_refused_with_a_fix() {
    let d = tmp("ckpt-bad");
    let scene = sphere_scene(&d);
    let full = d.join("full");
    run_ok(&["run", scene.to_str().unwrap(), "--out", full.to_str().unwrap()]);
    let good = read(&ckpt(&full, 750));
    let out = d.join("out");
    let bad = |name: &str, bytes: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let truncated = bad("truncated.ckpt", &good[..good.len() / 2]);
    refused(&scene, &truncated, &out, &[], &["damaged checkpoint", "truncated"]);
    let header_only = bad("header.ckpt", &good[..10]);
    refused(&scene, &header_only, &out, &[], &["damaged checkpoint", "truncated"]);
    let mut flipped = good.clone();
    flipped[good.len() / 3] ^= 0x10;
    refused(
        &scene,
        &bad("flipped.ckpt", &flipped),
        &out,
        &[],
        &["damaged", "checksum"],
    );
    let mut magic = good.clone();
    magic[0] = b'X';
    refused(
        &scene,
        &bad("magic.ckpt", &magic),
        &out,
        &[],
        &["not a Talus checkpoint"],
    );
    let mut future = good.clone();
    future[8..12].copy_from_slice(&7u32.to_le_bytes());
    refused(
        &scene,
        &bad("future.ckpt", &future),
        &out,
        &[],
        &["format version 7", "reads versions 1 and 2"],
    );
    let mut rng = talus_core::rng::Rng::new(9);
    let noise: Vec<u8> = (0..4000).map(|_| (rng.next_u64() & 0xff) as u8).collect();
    refused(
        &scene,
        &bad("noise.ckpt", &noise),
        &out,
        &[],
        &["not a Talus checkpoint"],
    );
    refused(&scene, &d.join("missing.ckpt"), &out, &[], &["cannot read"]);
    let c = ckpt(&full, 750);
    refused(
        &scene,
        &c,
        &out,
        &["--set", "simulation.dt=1e-5"],
        &["dt = 2e-5", "dt = 1e-5", "--set simulation.dt=2e-5"],
    );
    refused(
        &scene,
        &c,
        &out,
        &["--set", "simulation.gravity=[0.0, -5.0, 0.0]"],
        &["another scene", "simulation.gravity"],
    );
    refused(
        &scene,
        &c,
        &out,
        &["--set", "simulation.end_time=0.01"],
        &["beyond the 500 steps", "end_time"],
    );
    // a checkpoint of a run that became unstable (talus run writes none; a tampered one)
    let mut cp = talus_io::checkpoint::read(&c).unwrap();
    cp.state.instability = Some(talus_core::simulation::Instability {
        step: 750,
        ids: vec![3],
        reason: "runaway overlap".into(),
    });
    let unstable = d.join("unstable.ckpt");
    talus_io::checkpoint::write(&unstable, &cp).unwrap();
    refused(
        &scene,
        &unstable,
        &out,
        &[],
        &["became unstable", "smaller simulation.dt"],
    );
    // resumed in its own directory whose files are no longer those of the checkpoint
    let own = d.join("own");
    copy_dir(&full, &own);
    std::fs::write(own.join("stats.csv"), "time,step\n").unwrap();
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--resume",
        ckpt(&own, 750).to_str().unwrap(),
        "--out",
        own.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot continue the run") && stderr(&o).contains("new --out"),
        "{}",
        stderr(&o)
    );
    assert!(
        own.join("final.csv").exists() && ckpt(&own, 1500).exists(),
        "nothing removed"
    );
    // the same checkpoint, intact, still resumes: none of the refusals changed it
    run_ok(&[
        "run",
        scene.to_str().unwrap(),
        "--resume",
        c.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(read(&out.join("final.csv")) == read(&full.join("final.csv")));
}

#[test]
fn a_checkpoint_interval_must_be_positive() {
    let d = tmp("ckpt-every");
    let scene = sphere_scene(&d);
    let o = run(&[
        "check",
        scene.to_str().unwrap(),
        "--set",
        "output.checkpoint_every=-1.0",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("output.checkpoint_every") && stderr(&o).contains("fix:"));
}
