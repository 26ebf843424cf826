//! `[domain] periodic` through the CLI: a bed periodic in x and z on a floor runs, keeps every
//! sphere inside the box, and the same scene with a box too short or a wall across a periodic
//! axis is refused with the key and a fix.

mod common;
use common::*;

const SCENE: &str = r#"
[simulation]
dt = 1e-5
end_time = 0.05
gravity = [0.0, -9.81, 0.0]
[domain]
min = [0.0, -0.01, 0.0]
max = [0.04, 0.2, 0.04]
periodic = [true, false, true]
[materials.glass]
density = 2500.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.5
[shapes.ball]
kind = "sphere"
diameter = 0.004
[particles.bed]
kind = "pack"
region = { box = { min = [0.0, 0.003, 0.0], max = [0.04, 0.03, 0.04] } }
count = 150
shape = "ball"
material = "glass"
velocity = [0.3, 0.0, -0.2]
[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"
"#;

#[test]
fn a_bed_periodic_in_x_and_z_runs_and_stays_in_its_box() {
    let d = tmp("periodic");
    std::fs::write(d.join("scene.toml"), SCENE).unwrap();
    let out = d.join("out");
    let o = run(&[
        "run",
        d.join("scene.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&out);
    assert_eq!(s["particles"], 150, "{s}");
    assert_eq!(s["removed"], 0, "{s}");
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    for l in fin.lines().skip(1) {
        let f: Vec<f64> = l.split(',').skip(3).take(3).map(|x| x.parse().unwrap()).collect();
        // inside the box, up to the skin/2 a centre may cross before the next rebuild
        assert!(f[0] > -0.001 && f[0] < 0.041 && f[2] > -0.001 && f[2] < 0.041, "{l}");
    }
    // the scene as run says periodic
    let as_run = std::fs::read_to_string(out.join("scene.toml")).unwrap();
    let compact: String = as_run.split_whitespace().collect();
    assert!(
        compact.contains("periodic=[true,false,true,]") || compact.contains("periodic=[true,false,true]"),
        "{as_run}"
    );
}

#[test]
fn a_box_too_short_or_a_wall_across_a_periodic_axis_is_refused() {
    let d = tmp("periodic_bad");
    for (k, (scene, want)) in [
        (
            SCENE
                .replace("max = [0.04, 0.2, 0.04]", "max = [0.009, 0.2, 0.04]")
                .replace("max = [0.04, 0.03, 0.04]", "max = [0.009, 0.15, 0.04]"),
            "periodic x axis",
        ),
        (
            SCENE.replace("normal = [0.0, 1.0, 0.0]", "normal = [1.0, 1.0, 0.0]"),
            "faces the periodic x axis",
        ),
        (
            SCENE.replace("periodic = [true, false, true]", "periodic = [true, 3, true]"),
            "periodic",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let p = d.join(format!("s{k}.toml"));
        std::fs::write(&p, scene).unwrap();
        let o = run(&["check", p.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {e}");
        assert!(e.contains(want) && e.contains("fix:"), "case {k}: {e}");
        assert!(!e.contains("panicked"), "case {k}: {e}");
    }
}
