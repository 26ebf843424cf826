//! Fuzz loops (fixed seeds, so every run tries the same cases) over the readers: the scene
//! parser and build (`scene::parse` + `build::build` on mutated valid scenes), the particle
//! CSV parser, the STL reader with the mesh check, and the end-state reader. No case may
//! panic outside talus-core, hang, or give a non-finite number in what it returns; panics
//! inside talus-core are listed (they are the core's to fix: issue 13) and fail the test only
//! with TALUS_FUZZ_STRICT=1. The default run is a few seconds; the `#[ignore]`d `*_long`
//! tests run 20 times as many cases (`cargo test --release -p talus-io --test fuzz --
//! --ignored --nocapture`).

use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Once;
use talus_core::rng::Rng;
use talus_core::Vec3;
use talus_io::{build, csv, scene, state, stl, text};

thread_local! {
    /// Whether this thread is running a fuzz case (its panics are recorded, not printed).
    static IN_CASE: Cell<bool> = const { Cell::new(false) };
    /// Where this thread's last case panicked, and why.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// A panic hook that records the panics of fuzz cases and passes every other one on.
fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !IN_CASE.with(|c| c.get()) {
                return default(info);
            }
            let loc = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            // a panic in the standard library (a capacity overflow, say) is blamed on the
            // first frame of this workspace that called it
            let loc = if loc.starts_with("crates/") {
                loc
            } else {
                let bt = std::backtrace::Backtrace::force_capture().to_string();
                bt.lines()
                    .map(str::trim)
                    .filter_map(|l| l.strip_prefix("at "))
                    .find(|l| l.contains("/crates/") && !l.contains("tests/fuzz.rs"))
                    .map_or(loc.clone(), |l| {
                        format!("{} (in {loc})", &l[l.find("crates/").unwrap_or(0)..])
                    })
            };
            let msg = info
                .payload()
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            LAST_PANIC.with(|l| *l.borrow_mut() = Some(format!("{loc}: {msg}")));
        }));
    });
}

/// What went wrong in one case.
#[derive(Debug)]
struct Failure {
    case: String,
    what: String,
    in_core: bool,
}

/// Runs `f` on `n` generated inputs; returns the failures. `f` returns Err(reason) for an
/// output that breaks the rules (e.g. a NaN).
fn cases(
    name: &str,
    n: usize,
    seed: u64,
    mut gen: impl FnMut(&mut Rng) -> String,
    f: impl Fn(&str) -> Result<(), String>,
) -> Vec<Failure> {
    install_hook();
    let mut rng = Rng::new(seed);
    let mut failures = Vec::new();
    for _ in 0..n {
        let input = gen(&mut rng);
        IN_CASE.with(|c| c.set(true));
        let r = panic::catch_unwind(AssertUnwindSafe(|| f(&input)));
        IN_CASE.with(|c| c.set(false));
        match r {
            Ok(Ok(())) => {}
            Ok(Err(what)) => failures.push(Failure {
                case: input.clone(),
                what,
                in_core: false,
            }),
            Err(_) => {
                let what = LAST_PANIC.with(|l| l.borrow_mut().take()).unwrap_or_default();
                let in_core = what.contains("talus-core");
                failures.push(Failure {
                    case: input.clone(),
                    what: format!("panic at {what}"),
                    in_core,
                });
            }
        }
    }
    let core = failures.iter().filter(|f| f.in_core).count();
    println!(
        "{name}: {n} executions, {} failures ({core} panics inside talus-core)",
        failures.len()
    );
    failures
}

/// Fails on failures outside talus-core (and on any with TALUS_FUZZ_STRICT=1); prints the rest.
fn check(failures: Vec<Failure>) {
    let strict = std::env::var_os("TALUS_FUZZ_STRICT").is_some();
    let mut seen = std::collections::BTreeSet::new();
    for f in failures.iter().filter(|f| f.in_core) {
        if seen.insert(f.what.split(':').take(2).collect::<Vec<_>>().join(":")) {
            println!(
                "talus-core panic (issue 13, core items): {}\n  input:\n{}",
                f.what,
                indent(&f.case)
            );
        }
    }
    let bad: Vec<&Failure> = failures.iter().filter(|f| strict || !f.in_core).collect();
    assert!(
        bad.is_empty(),
        "{} failing cases; the first: {}\ninput:\n{}",
        bad.len(),
        bad[0].what,
        indent(&bad[0].case)
    );
}

fn indent(s: &str) -> String {
    s.lines().take(60).map(|l| format!("    {l}\n")).collect()
}

fn pick<'a>(rng: &mut Rng, v: &[&'a str]) -> &'a str {
    v[(rng.next_u64() % v.len() as u64) as usize]
}

fn below(rng: &mut Rng, n: usize) -> usize {
    (rng.next_u64() % n.max(1) as u64) as usize
}

/// Replacements for numbers.
const NUMBERS: [&str; 24] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "1e-300",
    "9223372036854775807",
    "-9223372036854775808",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "1e20",
    "-1e20",
    "0.5",
    "1e9",
    "2",
    "-0.0",
    "1e-20",
    "3.0",
    "1e-7",
    "0.0",
];

/// Replacements for strings.
const STRINGS: [&str; 12] = [
    "",
    "x",
    "ball",
    "glass",
    "ico",
    "../nowhere.csv",
    "sphere",
    "mesh",
    "pack",
    "file",
    "plane",
    "hertz_mindlin",
];

/// The spans of number literals outside strings and comments, with the key of their line.
fn number_spans(text: &str) -> Vec<(std::ops::Range<usize>, String)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut in_str, mut line_start) = (0, false, 0);
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            line_start = i + 1;
            in_str = false;
        } else if c == b'"' {
            in_str = !in_str;
        } else if !in_str && c == b'#' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        } else if !in_str
            && (c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(|d| d.is_ascii_digit())))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'))
        {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-._".contains(&b[i])) {
                i += 1;
            }
            let key = text[line_start..s].split('=').next().unwrap_or("").trim().to_string();
            out.push((s..i, key));
            continue;
        }
        i += 1;
    }
    out
}

fn string_spans(text: &str) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        if c == '"' {
            match start.take() {
                None => start = Some(i + 1),
                Some(s) => out.push(s..i),
            }
        } else if c == '\n' {
            start = None;
        }
    }
    out
}

/// A valid scene mutated 1 to 3 times: a number or a string replaced, a line deleted, or a
/// line duplicated.
fn mutate_scene(rng: &mut Rng, base: &str) -> String {
    let mut t = base.to_string();
    for _ in 0..1 + below(rng, 3) {
        match below(rng, 10) {
            0..=5 => {
                let spans = number_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let (span, _) = spans[below(rng, spans.len())].clone();
                // (no integer between 1e8 and 1e17 here: a pack count there makes the core
                // allocate before any check and abort the process, issue 13 item 6; i64::MAX
                // gives a capacity-overflow panic, which is caught and listed)
                let v = pick(rng, &NUMBERS);
                t.replace_range(span, v);
            }
            6 | 7 => {
                let spans = string_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let span = spans[below(rng, spans.len())].clone();
                t.replace_range(span, pick(rng, &STRINGS));
            }
            8 => {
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
                let lines: Vec<&str> = t.lines().collect();
                let k = below(rng, lines.len());
                let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                v.insert(k, lines[k].to_string());
                t = v.join("\n");
            }
        }
    }
    t
}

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
