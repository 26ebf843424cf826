//! Streams and size distributions through the binary (scene.md, `kind = "stream"` and
//! "Distributions"): every bad value refused with exit 2 naming its key and a fix, the
//! insertion report in `summary.json`, and a stream run resumed from a checkpoint ending with
//! the uninterrupted run's `final.csv`, byte for byte.

use std::path::{Path, PathBuf};

mod common;
use common::*;

/// Beads streamed from a disc into a box of planes for 0.06 s (3000 steps), with `group` the
/// keys of `[particles.pour]`.
fn scene(dir: &Path, group: &str, output: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
dt = 2e-5
end_time = 0.06
gravity = [0.0, -9.81, 0.0]
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.3
friction = 0.5
[shapes.bead]
kind = "sphere"
diameter = 0.005
[shapes.big]
kind = "sphere"
diameter = 0.006
[particles.pour]
{group}
[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"
[output]
vtk = false
{output}
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = r#"kind = "stream"
inlet = { disc = { center = [0.0, 0.05, 0.0], normal = [0.0, -1.0, 0.0], radius = 0.03 } }
mass_flow = 0.5
shape = { names = ["bead", "big"], weights = [0.6, 0.4] }
diameter = { normal = { mean = 0.005, std = 0.0004 } }
material = "glass"
velocity = [0.0, -1.0, 0.0]
seed = 3"#;

#[test]
fn bad_stream_and_distribution_values_name_their_key_and_a_fix() {
    let dir = tmp("stream-bad");
    let cases: &[(&str, &str, &str)] = &[
        ("mass_flow = 0.5", "rate = -10.0", "particles.pour.rate"),
        ("mass_flow = 0.5", "mass_flow = 0.5\nrate = 3.0", "particles.pour.rate"),
        ("mass_flow = 0.5", "mass_flow = 0.0", "particles.pour.mass_flow"),
        (
            "weights = [0.6, 0.4]",
            "weights = [0.0, 0.0]",
            "particles.pour.shape.weights",
        ),
        ("weights = [0.6, 0.4]", "weights = [0.6]", "particles.pour.shape"),
        ("\"big\"]", "\"huge\"]", "particles.pour.shape"),
        (
            "{ normal = { mean = 0.005, std = 0.0004 } }",
            "{ uniform = [-0.001, 0.005] }",
            "particles.pour.diameter.uniform",
        ),
        ("std = 0.0004", "std = -0.0004", "particles.pour.diameter.normal"),
        ("std = 0.0004", "std = 0.002", "particles.pour.diameter.normal.std"),
        (
            "{ normal = { mean = 0.005, std = 0.0004 } }",
            "{ gamma = 2.0 }",
            "gamma",
        ),
        (
            "{ normal = { mean = 0.005, std = 0.0004 } }",
            "{ values = [0.004, 0.005], weights = [1.0, -1.0] }",
            "particles.pour.diameter.weights",
        ),
        (
            "{ normal = { mean = 0.005, std = 0.0004 } }",
            "{ uniform = [0.004, 0.005], values = [0.004] }",
            "particles.pour.diameter",
        ),
        ("radius = 0.03", "radius = 0.0", "particles.pour.inlet"),
        ("{ disc = {", "{ cone = {", "cone"),
        ("seed = 3", "seed = 3\nstop = 0.0", "particles.pour.stop"),
        ("seed = 3", "seed = 3\nevery = -1.0", "particles.pour.every"),
        (
            "material = \"glass\"",
            "material = \"steel\"",
            "particles.pour.material",
        ),
    ];
    for (from, to, key) in cases {
        assert!(GOOD.contains(from), "{from}");
        let p = scene(&dir, &GOOD.replace(from, to), "");
        let o = run(&["check", p.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {e}");
        assert!(
            e.contains(key) && e.contains("fix:"),
            "{to}: wanted {key} and a fix in\n{e}"
        );
    }
    // an inlet the rate overfills, and one narrower than a particle
    let p = scene(&dir, &GOOD.replace("mass_flow = 0.5", "mass_flow = 50.0"), "");
    let e = stderr(&run(&["check", p.to_str().unwrap()]));
    assert!(e.contains("particles.pour.mass_flow") && e.contains("fill"), "{e}");
    let p = scene(&dir, &GOOD.replace("radius = 0.03", "radius = 0.002"), "");
    let e = stderr(&run(&["check", p.to_str().unwrap()]));
    assert!(
        e.contains("particles.pour.inlet") && e.contains("smaller than one particle"),
        "{e}"
    );
}

/// A pack of drawn sizes and shapes.
const PACK: &str = r#"kind = "pack"
region = { box = { min = [-0.05, 0.0, -0.05], max = [0.05, 0.1, 0.05] } }
count = 200
shape = { names = ["bead", "big"], weights = [1.0, 1.0] }
diameter = { values = [0.004, 0.005], weights = [0.5, 0.5], basis = "mass" }
material = "glass""#;

const DIAMETER: &str = r#"diameter = { values = [0.004, 0.005], weights = [0.5, 0.5], basis = "mass" }"#;

#[test]
fn bad_pack_distributions_name_their_key_and_a_fix() {
    let dir = tmp("pack-bad");
    let p = scene(&dir, PACK, "");
    let o = run(&["check", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let cases: &[(&str, &str, &str)] = &[
        (
            "weights = [1.0, 1.0]",
            "weights = [1.0, -1.0]",
            "particles.pour.shape.weights",
        ),
        (
            "values = [0.004, 0.005]",
            "values = [0.004, -0.005]",
            "particles.pour.diameter.values",
        ),
        (
            "weights = [0.5, 0.5], ",
            "weights = [0.5], ",
            "particles.pour.diameter.weights",
        ),
        ("basis = \"mass\"", "basis = \"volume\"", "volume"),
        ("count = 200", "count = 2000000", "particles.pour"),
        (
            DIAMETER,
            "scale = { uniform = [1.2, 0.8] }",
            "particles.pour.scale.uniform",
        ),
        (
            DIAMETER,
            "scale = { uniform = [1e-300, 1e300] }",
            "makes a particle of volume",
        ),
        (
            DIAMETER,
            "scale = { values = [1.0], normal = { mean = 1.0, std = 0.1 } }",
            "e.g. scale = {",
        ),
        (DIAMETER, "scale = \"big\"", "a scale factor, or a distribution"),
    ];
    for (from, to, key) in cases {
        assert!(PACK.contains(from), "{from}");
        let p = scene(&dir, &PACK.replace(from, to), "");
        let o = run(&["check", p.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {e}");
        assert!(
            e.contains(key) && e.contains("fix:"),
            "{to}: wanted {key} and a fix in\n{e}"
        );
    }
}

#[test]
fn a_stream_run_reports_its_insertions_and_resumes_to_the_same_final_csv() {
    // insertions every 310 steps (from the speed: between the checkpoints), and every 250
    // (on them: a checkpoint at a step whose insertion is still to be made)
    for (k, group) in [GOOD.to_string(), format!("{GOOD}\nevery = 0.005")].iter().enumerate() {
        let dir = tmp(&format!("stream-resume-{k}"));
        let p = scene(&dir, group, "checkpoint_every = 0.02\nevery = 0.03");
        let (p, full) = (p.to_str().unwrap(), dir.join("full"));
        let o = run(&["check", p]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("particles (and a stream inserting more), "), "{out}");
        let o = run(&["run", p, "--out", full.to_str().unwrap(), "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let s = summary(&full);
        let st = &s["streams"][0];
        assert_eq!(st["name"], "pour", "{s}");
        assert_eq!(st["unit"], "kg");
        assert_eq!(st["blocked_insertions"], 0);
        let (asked, got) = (st["requested"].as_f64().unwrap(), st["inserted_mass"].as_f64().unwrap());
        // within one particle (at most 6 mm + 3 std: 0.36 g) of what was asked
        assert!(asked > 0.02 && (got - asked).abs() < 4e-4, "{st}");
        assert_eq!(st["inserted"], s["particles"]);
        let final_csv = std::fs::read(full.join("final.csv")).unwrap();
        for step in [1000, 2000] {
            let ck = full.join(format!("checkpoints/step-{step:09}.ckpt"));
            let out = dir.join(format!("from-{step}"));
            let o = run(&[
                "run",
                p,
                "--resume",
                ck.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--threads",
                "2",
                "--quiet",
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
            let same = std::fs::read(out.join("final.csv")).unwrap() == final_csv;
            assert!(same, "case {k}, resumed at {step}: final.csv differs");
            assert_eq!(summary(&out)["streams"], s["streams"]);
        }
    }
}

#[test]
fn a_blocked_inlet_is_reported() {
    let dir = tmp("stream-blocked");
    // the inlet sits on the floor: its particles never leave it, the next insertions find it full
    let g = GOOD
        .replace("center = [0.0, 0.05, 0.0]", "center = [0.0, 0.0, 0.0]")
        .replace("normal = [0.0, -1.0, 0.0]", "normal = [0.0, 1.0, 0.0]")
        .replace(
            "velocity = [0.0, -1.0, 0.0]",
            "velocity = [0.0, 0.0, 0.0]\nevery = 0.005",
        );
    let p = scene(&dir, &g, "");
    let out = dir.join("out");
    let o = run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("warning: particles.pour: the inlet was blocked") && e.contains("fix:"),
        "{e}"
    );
    assert!(summary(&out)["streams"][0]["blocked_insertions"].as_u64().unwrap() > 0);
}
