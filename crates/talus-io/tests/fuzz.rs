//! Fuzz loops (fixed seeds, so every run tries the same cases) over the readers: the scene
//! parser and build (`scene::parse` + `build::build` on mutated valid scenes), the particle
//! CSV parser, the STL reader with the mesh check, and the end-state reader. No case may
//! panic outside talus-core, hang, or give a non-finite number in what it returns; panics
//! inside talus-core are listed (they are the core's to fix: issue 13) and fail the test only
//! with TALUS_FUZZ_STRICT=1. The default run is a few seconds; the `#[ignore]`d `*_long`
//! tests run 20 times as many cases (`cargo test --release -p talus-io --test fuzz --
//! --ignored --nocapture`).

use std::path::{Path, PathBuf};
use talus_core::rng::Rng;
use talus_core::Vec3;
use talus_io::{build, csv, scene, state, stl, text};

mod fuzz_support;
use fuzz_support::*;

fn fixtures() -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("p.csv"), "id,x,y,z,vx\n1,0.2,0.1,0.2,0\n2,0.2,0.2,0.2,1\n").unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shapes/icosahedron.stl"),
        d.join("ico.stl"),
    )
    .unwrap();
    d
}

const SPHERES: &str = r#"
[simulation]
dt = 1e-5
end_time = 0.01
gravity = [0.0, -9.81, 0.0]
[domain]
min = [-0.5, -0.5, -0.5]
max = [0.5, 0.5, 0.5]
[neighbor]
skin = 0.001
sort_every = 100
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.3
rolling_friction = 0.01
[shapes.ball]
kind = "sphere"
diameter = 0.01
[particles.col]
kind = "file"
file = "p.csv"
shape = "ball"
material = "glass"
[particles.pour]
kind = "pack"
region = { box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] } }
count = 20
shape = "ball"
material = "glass"
seed = 3
velocity = [0.0, -1.0, 0.0]
[particles.jar]
kind = "pack"
region = { cylinder = { base = [0.3, -0.4, 0.0], axis = [0.0, 1.0, 0.0], radius = 0.05, height = 0.1 } }
count = 10
shape = "ball"
material = "glass"
[walls.floor]
kind = "plane"
point = [0.0, -0.45, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"
[output]
every = 0.001
vtk = false
trace = { ids = [1, 2], every_steps = 10 }
"#;

const MESHES: &str = r#"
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
[contact]
mesh_model = "volumetric_hertz"
[shapes.ico]
kind = "mesh"
file = "ico.stl"
scale = 1.0
curvature_factor = 4.0
[particles.a]
kind = "pack"
region = { box = { min = [0.0, 0.0, 0.0], max = [0.03, 0.03, 0.03] } }
count = 8
shape = "ico"
material = "m"
seed = 3
random_orientation = true
[walls.floor]
kind = "plane"
point = [0.0, -0.01, 0.0]
normal = [0.0, 1.0, 0.0]
material = "m"
"#;

/// parse + build of one scene text; Err for a non-finite number in what build returns.
fn parse_and_build(text: &str, dir: &Path) -> Result<(), String> {
    let Ok(ls) = scene::parse(text, &dir.join("scene.toml"), &[]) else {
        return Ok(());
    };
    let Ok(b) = build::build(&ls) else {
        return Ok(());
    };
    let p = b.sim.particles();
    for i in 0..p.len() {
        if !(p.pos[i].is_finite() && p.vel[i].is_finite() && p.radius[i].is_finite() && p.radius[i] > 0.0) {
            return Err(format!(
                "particle {} built with a non-finite value: pos {:?} vel {:?} radius {}",
                p.id[i], p.pos[i], p.vel[i], p.radius[i]
            ));
        }
    }
    if !(b.skin.is_finite() && b.skin > 0.0) {
        return Err(format!("skin {}", b.skin));
    }
    if b.rayleigh_time.is_nan() || b.rayleigh_time <= 0.0 {
        return Err(format!("Rayleigh time {}", b.rayleigh_time));
    }
    if b.warnings.iter().any(|w| w.contains("NaN")) {
        return Err(format!("warning with NaN: {:?}", b.warnings));
    }
    Ok(())
}

fn scene_fuzz(n: usize) {
    let dir = fixtures();
    let mut failures = Vec::new();
    for (k, base) in [SPHERES, MESHES].iter().enumerate() {
        // the bases themselves build
        parse_and_build(base, &dir).unwrap();
        assert!(build::build(&scene::parse(base, &dir.join("scene.toml"), &[]).unwrap()).is_ok());
        let per = if k == 0 { n } else { n / 4 };
        failures.extend(cases(
            &format!("scene {}", ["spheres", "meshes"][k]),
            per,
            11 + k as u64,
            |rng| mutate_scene(rng, base),
            |t| parse_and_build(t, &dir),
        ));
    }
    check(failures);
}

#[test]
fn scene_parser_and_build_survive_mutated_scenes() {
    scene_fuzz(400);
}

#[test]
#[ignore = "long fuzz run: cargo test --release -p talus-io --test fuzz -- --ignored"]
fn scene_parser_and_build_survive_mutated_scenes_long() {
    scene_fuzz(8000);
}

/// A valid CSV mutated: numbers, separators, bytes, lines.
fn mutate_csv(rng: &mut Rng) -> String {
    let mut t = String::from(
        "# particles\nid,x,y,z,vx,vy,vz,wx,wy,wz,diameter,fixed,qw,qx,qy,qz,shape\n\
         1,0.1,0.2,0.3,0,0,0,0,0,0,0.01,0,1,0,0,0,ball\n2,1e-3,0,0,1,2,3,0,0,0,0.02,1,0.5,0.5,0.5,0.5,ball\n",
    );
    for _ in 0..1 + below(rng, 4) {
        match below(rng, 6) {
            0 | 1 => {
                let spans = number_spans(&t.replace('"', " "));
                if !spans.is_empty() {
                    let (span, _) = spans[below(rng, spans.len())].clone();
                    t.replace_range(span, pick(rng, &NUMBERS));
                }
            }
            2 => {
                let at = below(rng, t.len());
                if t.is_char_boundary(at) {
                    t.insert(at, [',', '\n', ' ', '#', '\u{feff}', 'é'][below(rng, 6)]);
                }
            }
            3 => {
                let at = below(rng, t.len());
                if t.is_char_boundary(at) && t.is_char_boundary(at + 1) {
                    t.remove(at);
                }
            }
            4 => t = t.replace("diameter", pick(rng, &["radius", "d", "", "diameter,diameter"])),
            _ => {
                let cut = below(rng, t.len());
                if t.is_char_boundary(cut) {
                    t.truncate(cut);
                }
            }
        }
    }
    t
}

fn csv_case(t: &str) -> Result<(), String> {
    // through the decoder as bytes too (a BOM, Latin-1)
    let bytes: Vec<u8> = t.bytes().map(|b| if b == b'~' { 0xE9 } else { b }).collect();
    let Ok(text) = text::decode(bytes, Path::new("p.csv")) else {
        return Ok(());
    };
    if let Ok(rows) = csv::parse(&text, Path::new("p.csv")) {
        for r in rows {
            let finite = r.pos.iter().chain(&r.vel).chain(&r.omega).all(|x| x.is_finite());
            if !finite || r.diameter.is_some_and(|d| !(d > 0.0 && d.is_finite())) {
                return Err(format!("row {:?}", r));
            }
            if r.quat.is_some_and(|q| q.iter().any(|x| !x.is_finite())) {
                return Err(format!("quaternion {:?}", r.quat));
            }
        }
    }
    Ok(())
}

#[test]
fn csv_parser_survives_mutated_files() {
    check(cases("csv", 3000, 21, mutate_csv, csv_case));
}

#[test]
#[ignore = "long fuzz run"]
fn csv_parser_survives_mutated_files_long() {
    check(cases("csv", 60000, 22, mutate_csv, csv_case));
}

/// STL bytes, hex-encoded in the case text so that failures print: random bytes, a valid
/// binary or ASCII file truncated, bytes flipped, numbers of the ASCII form replaced.
fn gen_stl(rng: &mut Rng) -> String {
    let ico = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shapes/icosahedron.stl")).unwrap();
    let raw = stl::parse_stl(&ico, Path::new("ico.stl")).unwrap();
    let mut ascii = String::from("solid ico\n");
    for t in &raw {
        ascii += "facet normal 0 0 0\nouter loop\n";
        for v in t {
            ascii += &format!("vertex {:e} {:e} {:e}\n", v.x, v.y, v.z);
        }
        ascii += "endloop\nendfacet\n";
    }
    ascii += "endsolid ico\n";
    let mut bytes: Vec<u8> = match below(rng, 6) {
        5 => {
            // every corner jittered by up to ~1e-7..1e-2 of the size (float32 folds to dents),
            // the same jitter for a corner wherever it appears: the hull path of convexity
            let amp = 10f64.powi(-(1 + below(rng, 7) as i32));
            let mut moved: Vec<(Vec3, Vec3)> = Vec::new();
            let jittered: Vec<[Vec3; 3]> = raw
                .iter()
                .map(|t| {
                    t.map(|v| {
                        if let Some(m) = moved.iter().find(|m| m.0 == v) {
                            return m.1;
                        }
                        let r = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
                        let w = v + amp * r;
                        moved.push((v, w));
                        w
                    })
                })
                .collect();
            stl::encode_stl_binary(&jittered)
        }
        0 => (0..below(rng, 400)).map(|_| rng.next_u64() as u8).collect(),
        1 => {
            let b = stl::encode_stl_binary(&raw);
            b[..below(rng, b.len() + 1)].to_vec()
        }
        2 => {
            let mut b = stl::encode_stl_binary(&raw);
            for _ in 0..1 + below(rng, 8) {
                let k = below(rng, b.len());
                b[k] = rng.next_u64() as u8;
            }
            b
        }
        3 => {
            let mut t = ascii.clone();
            for _ in 0..1 + below(rng, 4) {
                let spans = number_spans(&t);
                let (span, _) = spans[below(rng, spans.len())].clone();
                t.replace_range(span, pick(rng, &NUMBERS));
            }
            t.into_bytes()
        }
        _ => {
            let b = ascii.as_bytes();
            b[..below(rng, b.len() + 1)].to_vec()
        }
    };
    if bytes.len() > 84 && below(rng, 4) == 0 {
        bytes[..5].copy_from_slice(b"solid");
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn stl_case(hex: &str) -> Result<(), String> {
    let bytes: Vec<u8> = (0..hex.len() / 2)
        .map(|k| u8::from_str_radix(&hex[2 * k..2 * k + 2], 16).unwrap())
        .collect();
    let Ok((raw, precision)) = stl::parse_stl_with_precision(&bytes, Path::new("x.stl")) else {
        return Ok(());
    };
    if !(precision.is_finite() && precision > 0.0) {
        return Err(format!("precision {precision}"));
    }
    if raw.iter().flatten().any(|v| !v.is_finite()) {
        return Err("non-finite vertex returned".into());
    }
    for scale in [1.0, 1e-3, 1e-80] {
        if stl::scale_problem(&raw, scale).is_some() {
            continue;
        }
        let scaled: Vec<_> = raw.iter().map(|t| t.map(|v| v * scale)).collect();
        if let Ok((mesh, _)) = talus_core::mesh::repair::build(&scaled) {
            if let Some(x) = talus_io::intersect::self_intersection(&mesh) {
                if !x.point.is_finite() {
                    return Err(format!("crossing at a non-finite point: {x:?}"));
                }
            }
            let mp = talus_core::mesh::mass::mass_properties(&mesh);
            if !(mp.volume.is_finite() && mp.centroid.is_finite()) {
                return Err(format!("mass properties not finite: {mp:?}"));
            }
            // convexity, exact or to the file's precision through the hull
            let largest = raw.iter().flatten().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            let shape = talus_core::shape::MeshShape::with_precision(&mesh, 4.0, precision * largest * scale);
            if let Some(why) = &shape.not_convex {
                if why.contains("NaN") || why.contains("inf") {
                    return Err(format!("convexity message with a non-finite number: {why}"));
                }
            }
            if let Some(p) = &shape.convex {
                if !(p.bounding_radius.is_finite() && p.vertices.iter().all(|v| v.is_finite())) {
                    return Err("convex polyhedron not finite".into());
                }
            }
        }
    }
    Ok(())
}

#[test]
fn stl_reader_survives_random_truncated_and_mutated_files() {
    check(cases("stl", 1500, 31, gen_stl, stl_case));
}

#[test]
#[ignore = "long fuzz run"]
fn stl_reader_survives_random_truncated_and_mutated_files_long() {
    check(cases("stl", 30000, 32, gen_stl, stl_case));
}

/// End states: a LIGGGHTS dump or a final.csv, mutated.
fn gen_state(rng: &mut Rng) -> String {
    let mut t = if below(rng, 2) == 0 {
        String::from(
            "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n\
             ITEM: ATOMS id x y z vx vy vz radius\n1 0 0.1 0 0.01 0 0 0.0125\n2 0 0.0125 0 0 0 0 0.0125\n3 0.1 0.3 0 0 0 0 0.0125\n",
        )
    } else {
        String::from(
            "id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius\n\
             1,ball,1,0.0,0.0125,0.0,0,0,0,0,0,0,1,0,0,0,0.0125\n2,ball,0,0.02,0.0125,0.0,0,0,0,0,0,0,1,0,0,0,0.0125\n",
        )
    };
    for _ in 0..1 + below(rng, 3) {
        match below(rng, 4) {
            0 | 1 => {
                let spans = number_spans(&t);
                if !spans.is_empty() {
                    let (span, _) = spans[below(rng, spans.len())].clone();
                    t.replace_range(span, pick(rng, &NUMBERS));
                }
            }
            2 => {
                let lines: Vec<&str> = t.lines().collect();
                let k = below(rng, lines.len());
                t = lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| format!("{l}\n"))
                    .collect();
            }
            _ => {
                let cut = below(rng, t.len());
                t.truncate(cut);
            }
        }
    }
    t
}

#[test]
fn end_state_reader_survives_mutated_dumps_and_final_csv() {
    let dir = fixtures();
    let file = dir.join("state.txt");
    check(cases("end state", 600, 41, gen_state, |t| {
        std::fs::write(&file, t).unwrap();
        if let Ok((parts, _)) = state::read_heap(&file) {
            if parts
                .iter()
                .any(|p| !(p.pos.iter().all(|x| x.is_finite()) && p.radius > 0.0))
            {
                return Err("non-finite or non-positive particle returned".into());
            }
        }
        Ok(())
    }));
}
