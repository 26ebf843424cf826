//! Fuzz loops (fixed seeds) over what the equipment and production features read and run:
//!
//! * scenes with a wall mesh, moving walls, a stream with a size distribution and a shape
//!   mixture, spheres mixed with mesh particles, and checkpoints, also in a box periodic in x
//!   and z: parsed, built and, when they
//!   build, stepped 200 times; nothing may panic or leave a non-finite position unflagged;
//! * checkpoints of such a run with their bytes mutated (decoded as they are, and with the
//!   checksum made to match so that the decoder and `Simulation::restore` see the damage):
//!   decode and restore return errors, never panic, and a state they accept runs;
//! * the VTK readers `talus drum` uses, on mutated files and series.
//!
//! Every panic fails (these are new readers: none is known and left). The default run takes a
//! few seconds; the `#[ignore]`d `_long` tests run 20 times as many cases (`cargo test --release
//! -p talus-io --test fuzz_state -- --ignored --nocapture`).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use talus_core::rng::Rng;

/// Cases that got as far as running steps (printed: a loop whose cases all stop at the parser
/// tests little).
static STEPPED: AtomicUsize = AtomicUsize::new(0);
use talus_io::checkpoint::{self, Checkpoint, OutputPosition, HEADER_LEN};
use talus_io::{build, scene, vtk, vtk_read};

mod fuzz_support;
use fuzz_support::*;

fn fixtures() -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-fuzz-state-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::copy(root.join("shapes/icosahedron.stl"), d.join("ico.stl")).unwrap();
    // a tray: the box 0.1 × 0.06 × 0.1 m without its top
    let mut tray = talus_core::mesh::primitives::cuboid(0.1, 0.06, 0.1);
    tray.triangles.retain(|t| {
        let top = |k: u32| tray.vertices[k as usize].y > 0.05;
        !(top(t[0]) && top(t[1]) && top(t[2]))
    });
    let tris: Vec<[talus_core::Vec3; 3]> = (0..tray.triangles.len()).map(|t| tray.corners(t)).collect();
    talus_io::stl::write_stl_binary(&d.join("tray.stl"), &tris).unwrap();
    d
}

const EQUIPMENT: &str = r#"
[simulation]
dt = 1e-5
end_time = 0.01
gravity = [0.0, -9.81, 0.0]
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.15, 0.2, 0.15]
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.4
rolling_friction = 0.01
[shapes.ball]
kind = "sphere"
diameter = 0.006
[shapes.ico]
kind = "mesh"
file = "ico.stl"
scale = 4.0
[particles.bed]
kind = "pack"
region = { box = { min = [0.01, 0.01, 0.01], max = [0.09, 0.05, 0.09] } }
count = 30
shape = "ball"
diameter = { uniform = [0.004, 0.007] }
material = "glass"
seed = 2
[particles.bodies]
kind = "pack"
region = { box = { min = [0.01, 0.01, 0.01], max = [0.09, 0.05, 0.09] } }
count = 6
shape = "ico"
scale = { uniform = [0.8, 1.2] }
material = "glass"
random_orientation = true
[particles.pour]
kind = "stream"
inlet = { disc = { center = [0.05, 0.1, 0.05], normal = [0.0, -1.0, 0.0], radius = 0.03 } }
rate = 2000.0
shape = { names = ["ball", "ico"], weights = [0.8, 0.2] }
scale = { values = [0.9, 1.0, 1.1] }
material = "glass"
velocity = [0.0, -0.5, 0.0]
stop = 0.005
seed = 4
[walls.tray]
kind = "mesh"
file = "tray.stl"
material = "glass"
curvature = 0.3
motion = { oscillate = { direction = [0.0, 1.0, 0.0], amplitude = 0.001, frequency = 20.0 }, start = 0.001 }
[walls.lid]
kind = "plane"
point = [0.0, 0.18, 0.0]
normal = [0.0, -1.0, 0.0]
material = "glass"
motion = { rotate = { origin = [0.05, 0.18, 0.05], axis = [0.0, 1.0, 0.0], period = 0.5 } }
[output]
every = 0.002
vtk = false
checkpoint_every = 0.005
"#;

/// parse + build + 200 steps of one scene text; Err for a non-finite position that the run did
/// not flag as unstable.
fn build_and_step(text: &str, dir: &Path) -> Result<(), String> {
    let Ok(ls) = scene::parse(text, &dir.join("scene.toml"), &[]) else {
        return Ok(());
    };
    let Ok(mut b) = build::build(&ls) else {
        return Ok(());
    };
    if b.sim.particles().len() > 400 {
        return Ok(());
    }
    b.sim.advance(200);
    STEPPED.fetch_add(1, Ordering::Relaxed);
    let p = b.sim.particles();
    if b.sim.instability().is_none() && !p.pos.iter().all(|x| x.is_finite()) {
        return Err("a non-finite position without an instability".into());
    }
    Ok(())
}

fn equipment_fuzz(n: usize) {
    let dir = fixtures();
    // the base builds and runs
    build_and_step(EQUIPMENT, &dir).unwrap();
    let ls = scene::parse(EQUIPMENT, &dir.join("scene.toml"), &[]).unwrap();
    assert!(build::build(&ls).is_ok());
    // the same periodic in x and z (the lid faces y only)
    let periodic = EQUIPMENT.replace(
        "max = [0.15, 0.2, 0.15]\n",
        "max = [0.15, 0.2, 0.15]\nperiodic = [true, false, true]\n",
    );
    assert_ne!(periodic, EQUIPMENT);
    build_and_step(&periodic, &dir).unwrap();
    let before = STEPPED.load(Ordering::Relaxed);
    let mut failures = cases(
        "equipment scene",
        n,
        31,
        |rng| mutate_scene(rng, EQUIPMENT),
        |t| build_and_step(t, &dir),
    );
    failures.extend(cases(
        "periodic equipment scene",
        n / 2,
        37,
        |rng| mutate_scene(rng, &periodic),
        |t| build_and_step(t, &dir),
    ));
    println!(
        "equipment scenes: {} cases built and ran",
        STEPPED.load(Ordering::Relaxed) - before
    );
    fail_on_any(failures);
}

/// Fails on every failure, panics in talus-core included.
fn fail_on_any(failures: Vec<Failure>) {
    if let Some(f) = failures.first() {
        panic!(
            "{} failing cases; the first: {}\ninput:\n{}",
            failures.len(),
            f.what,
            f.case
                .lines()
                .take(60)
                .map(|l| format!("    {l}\n"))
                .collect::<String>()
        );
    }
}

#[test]
fn equipment_scenes_survive_mutation_build_and_steps() {
    equipment_fuzz(150);
}

#[test]
#[ignore]
fn equipment_scenes_survive_mutation_build_and_steps_long() {
    equipment_fuzz(3000);
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn unhex(h: &str) -> Vec<u8> {
    (0..h.len() / 2)
        .map(|k| u8::from_str_radix(&h[2 * k..2 * k + 2], 16).unwrap())
        .collect()
}

/// The equipment scene run 300 steps: its loaded scene and a checkpoint of it.
fn a_checkpoint(dir: &Path) -> (scene::LoadedScene, Vec<u8>) {
    let ls = scene::parse(EQUIPMENT, &dir.join("scene.toml"), &[]).unwrap();
    let mut b = build::build(&ls).unwrap();
    b.sim.advance(300);
    let c = Checkpoint {
        talus_version: env!("CARGO_PKG_VERSION").into(),
        scene: checkpoint::scene_key(&ls),
        state: b.sim.state(),
        output: OutputPosition::default(),
    };
    (ls, checkpoint::encode(&c))
}

/// Mutates a checkpoint: flips, overwrites or deletes bytes, or overwrites an 8-byte word with
/// a special value (a count, a float); with `reseal` the checksum and length are made to match.
fn mutate_checkpoint(rng: &mut Rng, base: &[u8], reseal: bool) -> String {
    let mut b = base.to_vec();
    for _ in 0..1 + below(rng, 3) {
        let at = HEADER_LEN + below(rng, b.len() - HEADER_LEN);
        match below(rng, 6) {
            0 => b[at] ^= 1 << below(rng, 8),
            1 => b[at] = rng.next_u64() as u8,
            2 => {
                let end = (at + 1 + below(rng, 16)).min(b.len());
                b.drain(at..end);
            }
            3 => {
                let end = (at + 1 + below(rng, 16)).min(b.len());
                let piece: Vec<u8> = b[at..end].to_vec();
                b.splice(at..at, piece);
            }
            _ => {
                let words: [u64; 8] = [
                    u64::MAX,
                    1 << 40,
                    0,
                    3,
                    f64::NAN.to_bits(),
                    f64::INFINITY.to_bits(),
                    (-1.0f64).to_bits(),
                    1e300f64.to_bits(),
                ];
                let w = words[below(rng, words.len())].to_le_bytes();
                let end = (at + 8).min(b.len());
                b[at..end].copy_from_slice(&w[..end - at]);
            }
        }
    }
    if reseal && b.len() >= HEADER_LEN {
        let len = (b.len() - HEADER_LEN) as u64;
        let sum = checkpoint::crc64(&b[HEADER_LEN..]);
        b[12..20].copy_from_slice(&len.to_le_bytes());
        b[20..28].copy_from_slice(&sum.to_le_bytes());
    }
    hex(&b)
}

/// Decodes a mutated checkpoint and, when that succeeds, restores it into a fresh build of the
/// scene and runs 50 steps.
fn restore_case(h: &str, ls: &scene::LoadedScene) -> Result<(), String> {
    let Ok(c) = checkpoint::decode(&unhex(h)) else {
        return Ok(());
    };
    let mut b = build::build(ls).map_err(|e| format!("{e:?}"))?;
    if b.sim.restore(&c.state).is_err() {
        return Ok(());
    }
    if b.sim.particles().len() > 2000 {
        return Ok(());
    }
    b.sim.advance(50);
    STEPPED.fetch_add(1, Ordering::Relaxed);
    let p = b.sim.particles();
    if b.sim.instability().is_none() && !p.pos.iter().all(|x| x.is_finite()) {
        return Err("a restored state ran to a non-finite position without an instability".into());
    }
    Ok(())
}

fn checkpoint_fuzz(n: usize) {
    let dir = fixtures();
    let (ls, base) = a_checkpoint(&dir);
    // the checkpoint itself restores
    restore_case(&hex(&base), &ls).unwrap();
    let mut failures = cases(
        "checkpoint bytes",
        n / 4,
        41,
        |rng| mutate_checkpoint(rng, &base, false),
        |h| restore_case(h, &ls),
    );
    let before = STEPPED.load(Ordering::Relaxed);
    failures.extend(cases(
        "checkpoint resealed",
        n,
        43,
        |rng| mutate_checkpoint(rng, &base, true),
        |h| restore_case(h, &ls),
    ));
    println!(
        "checkpoint resealed: {} restored and ran",
        STEPPED.load(Ordering::Relaxed) - before
    );
    fail_on_any(failures);
}

#[test]
fn checkpoints_with_damaged_data_are_refused_or_restored_never_a_panic() {
    checkpoint_fuzz(200);
}

#[test]
#[ignore]
fn checkpoints_with_damaged_data_are_refused_or_restored_never_a_panic_long() {
    checkpoint_fuzz(4000);
}

/// A valid VTU of a few particles, as `talus run` writes them.
fn a_vtu() -> Vec<u8> {
    let pts = [[0.0, 0.1, 0.2], [1.0, -2.0, 3.5], [0.25, 0.5, 0.75]];
    let r = [0.001, 0.002, 0.0015];
    let id = [1u64, 2, 3];
    let mut out = Vec::new();
    vtk::write_points_vtu(
        &mut out,
        &pts,
        &[
            vtk::DataArray::U64 { name: "id", data: &id },
            vtk::DataArray::F64 {
                name: "radius",
                data: &r,
            },
        ],
    )
    .unwrap();
    out
}

fn vtk_case(h: &str) -> Result<(), String> {
    let b = unhex(h);
    if let Ok(arrays) = vtk_read::read_f64_arrays(&b) {
        for (name, comps, data) in &arrays {
            if *comps == 0 || data.len() % comps != 0 {
                return Err(format!("array {name}: {} values in {comps} components", data.len()));
            }
        }
    }
    if let Ok(text) = std::str::from_utf8(&b) {
        let _ = vtk_read::read_pvd(text);
    }
    Ok(())
}

fn vtk_fuzz(n: usize) {
    let vtu = a_vtu();
    vtk_case(&hex(&vtu)).unwrap();
    let mut pvd = Vec::new();
    vtk::write_pvd(
        &mut pvd,
        &[(0.0, "particles_000000.vtu", 0), (0.05, "walls_000001.vtp", 1)],
    )
    .unwrap();
    let bases = [vtu, pvd];
    let failures = cases(
        "vtk readers",
        n,
        47,
        |rng| {
            let mut b = bases[below(rng, 2)].clone();
            for _ in 0..1 + below(rng, 4) {
                if b.is_empty() {
                    break;
                }
                let at = below(rng, b.len());
                match below(rng, 4) {
                    0 => b[at] = b"<>\"=/ 0123456789.-eE\n"[below(rng, 21)],
                    1 => b[at] = rng.next_u64() as u8,
                    2 => {
                        let end = (at + 1 + below(rng, 40)).min(b.len());
                        b.drain(at..end);
                    }
                    _ => b.truncate(at),
                }
            }
            hex(&b)
        },
        vtk_case,
    );
    fail_on_any(failures);
}

#[test]
fn vtk_readers_survive_mutated_files() {
    vtk_fuzz(1000);
}

#[test]
#[ignore]
fn vtk_readers_survive_mutated_files_long() {
    vtk_fuzz(50_000);
}
