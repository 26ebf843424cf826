//! The input and output rules of issue 13 (interface.md): a run directory holds one run and
//! never an input, `summary.json` says `running` from the start, SIGINT/SIGTERM stop at a step
//! boundary with the state written, zero-step and truncated inputs are refused, and every
//! message of a bad input or option says what and where.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::*;

/// 300 spheres falling in a box of planes, for `end_time` seconds (20 000 steps per second).
fn box_scene(dir: &Path, end_time: &str, output: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
dt = 5e-5
end_time = {end_time}
gravity = [0.0, -9.81, 0.0]
[materials.glass]
density = 2500.0
youngs_modulus = 1e6
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.4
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
[walls.floor]
kind = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "glass"
[output]
{output}
"#
    );
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A scene of two spheres read from `csv` (relative to the scene file).
fn file_scene(dir: &Path, name: &str, csv: &str, extra: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
dt = 1e-6
end_time = 1e-5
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
file = "{csv}"
shape = "ball"
material = "glass"
{extra}
"#
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const CSV: &str = "id,x,y,z\n1,0,0.1,0\n2,0,0.2,0\n";

#[test]
fn a_rerun_clears_the_previous_run_and_says_so() {
    let d = tmp("rerun");
    let scene = box_scene(&d, "0.01", "every = 0.005\ntrace = { ids = [1], every_steps = 10 }");
    let s = scene.to_str().unwrap();
    let o = run_in(&d, &["run", s, "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("out");
    assert!(out.join("trace.csv").exists() && out.join("vtk/particles_000002.vtu").exists());
    assert!(out.join(".talus-run").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // the rerun writes no VTK and no trace: nothing of the first run may be left
    let o = run_in(
        &d,
        &[
            "run",
            s,
            "--out",
            "out",
            "--quiet",
            "--set",
            "output.vtk=false",
            "--set",
            "output.every=0.01",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("held an earlier run") && msg.contains("trace.csv"),
        "{msg}"
    );
    assert!(!out.join("vtk").exists(), "the old vtk/ survived");
    // the scene's trace table is still there: remove it through a scene without one
    let scene2 = box_scene(&d, "0.01", "every = 0.01\nvtk = false");
    let o = run_in(&d, &["run", scene2.to_str().unwrap(), "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("trace.csv").exists(), "the old trace.csv survived");
    assert!(out.join("notes.txt").exists(), "a file Talus did not write was removed");
    assert_eq!(summary(&out)["status"], "completed");
    let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    assert_eq!(stats.lines().count(), 1 + 2, "{stats}");
}

#[test]
fn a_directory_that_talus_did_not_write_is_not_overwritten() {
    let d = tmp("foreign");
    let scene = box_scene(&d, "0.001", "vtk = false");
    let out = d.join("results");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("final.csv"), "precious").unwrap();
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("not a Talus run directory")
            && msg.contains("final.csv")
            && msg.contains("fix:")
            && msg.contains("--out"),
        "{msg}"
    );
    assert_eq!(std::fs::read_to_string(out.join("final.csv")).unwrap(), "precious");
    // the same through output.dir: the message names the key
    let o = run_in(
        &d,
        &["run", scene.to_str().unwrap(), "--quiet", "--set", "output.dir=results"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("output.dir"), "{}", stderr(&o));
    // an empty output.dir
    let o = run_in(&d, &["check", scene.to_str().unwrap(), "--set", "output.dir=\"\""]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("output.dir") && stderr(&o).contains("empty"),
        "{}",
        stderr(&o)
    );
    // a file where the directory should be
    std::fs::write(d.join("afile"), "x").unwrap();
    let o = run_in(&d, &["run", scene.to_str().unwrap(), "--out", "afile", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
}

#[test]
fn a_run_never_writes_over_its_inputs() {
    let d = tmp("inputs");
    std::fs::write(d.join("p.csv"), CSV).unwrap();
    let scene = file_scene(&d, "scene.toml", "p.csv", "");
    let before = std::fs::read_to_string(&scene).unwrap();
    // --out . next to scene.toml: the run would write scene.toml
    let o = run_in(&d, &["run", "scene.toml", "--out", ".", "--quiet"]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("write over its input") && msg.contains("scene.toml") && msg.contains("fix:"),
        "{msg}"
    );
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), before);
    assert!(!d.join("final.csv").exists());
    // stage 2 reads stage1/final.csv and writes into stage1 (under other spellings, too)
    let o = run_in(&d, &["run", "scene.toml", "--out", "stage1", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stage1 = std::fs::read_to_string(d.join("stage1/final.csv")).unwrap();
    file_scene(&d, "stage2.toml", "stage1/final.csv", "");
    for out in ["stage1", "stage1/", "./stage1/../stage1"] {
        let o = run_in(&d, &["run", "stage2.toml", "--out", out, "--quiet"]);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--out {out}: {msg}");
        assert!(
            msg.contains("final.csv") && msg.contains("write over its input"),
            "--out {out}: {msg}"
        );
    }
    assert_eq!(std::fs::read_to_string(d.join("stage1/final.csv")).unwrap(), stage1);
    assert_eq!(summary(&d.join("stage1"))["status"], "completed");
    // the scene written into the run directory is an input too when run again in place
    let o = run_in(&d, &["run", "stage1/scene.toml", "--out", "stage1", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // into another directory it is fine
    let o = run_in(&d, &["run", "stage2.toml", "--out", "stage2", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // a truncated stage1/final.csv is refused as input, an interrupted one gets a warning
    let full = std::fs::read_to_string(d.join("stage1/final.csv")).unwrap();
    let first: String = full.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("stage1/final.csv"), first).unwrap();
    let o = run_in(&d, &["check", "stage2.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("has 1 particles but its summary.json says the run ended with 2"),
        "{}",
        stderr(&o)
    );
    std::fs::write(d.join("stage1/final.csv"), &full).unwrap();
    let sj = std::fs::read_to_string(d.join("stage1/summary.json")).unwrap();
    std::fs::write(
        d.join("stage1/summary.json"),
        sj.replace("\"completed\"", "\"interrupted\""),
    )
    .unwrap();
    let o = run_in(&d, &["check", "stage2.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("was interrupted"), "{}", stderr(&o));
}

#[test]
fn an_stl_input_inside_the_output_directory_is_not_touched() {
    let d = tmp("stl-input");
    let out = d.join("out");
    std::fs::create_dir_all(out.join("vtk")).unwrap();
    std::fs::copy(root().join("shapes/icosahedron.stl"), out.join("vtk/walls.vtp")).unwrap();
    std::fs::write(out.join(".talus-run"), "").unwrap();
    let scene = "[simulation]\ndt = 1e-5\nend_time = 1e-4\n[materials.m]\ndensity = 2500.0\nyoungs_modulus = 1e7\n\
                 poisson_ratio = 0.3\n[interactions.default]\nrestitution = 0.5\nfriction = 0.3\n[shapes.ico]\nkind = \"mesh\"\n\
                 file = \"out/vtk/walls.vtp\"\n[particles.a]\nkind = \"pack\"\n\
                 region = { box = { min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] } }\ncount = 5\nshape = \"ico\"\n\
                 material = \"m\"\n";
    std::fs::write(d.join("mesh.toml"), scene).unwrap();
    let o = run_in(&d, &["run", "mesh.toml", "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("walls.vtp"), "{}", stderr(&o));
    assert!(out.join("vtk/walls.vtp").exists());
}

/// Spawns a long run into `out` and waits until its time loop is writing snapshots (the
/// caller waits for the child: `wait_for`). Snapshots every 245 steps, more than a batch
/// of the time loop, so that a signal may stop the run between two.
#[allow(clippy::zombie_processes)]
fn start_long_run(d: &Path, out: &Path) -> std::process::Child {
    let scene = box_scene(d, "1000.0", "every = 0.01225\nvtk = true");
    let mut child = talus()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    let mut problem = None;
    loop {
        let summary = std::fs::read_to_string(out.join("summary.json")).ok();
        let parsed = summary
            .as_deref()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(t).ok());
        if let Some(v) = &parsed {
            if v["status"] != "running" || v["planned_steps"] != 20_000_000u64 {
                problem = Some(format!("summary.json during the run: {v}"));
            }
        }
        let rows = std::fs::read_to_string(out.join("stats.csv")).map_or(0, |s| s.lines().count());
        if problem.is_none() && parsed.is_some() && rows >= 4 {
            return child;
        }
        if problem.is_none() && t.elapsed() > Duration::from_secs(120) {
            problem = Some("the run did not start within 120 s".into());
        }
        if let Some(p) = problem {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{p}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn wait_for(mut child: std::process::Child, limit: Duration) -> Output {
    let t = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!("talus did not stop within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigint_and_sigterm_stop_at_a_step_boundary_and_write_the_state_reached() {
    let d = tmp("signal");
    for sig in ["INT", "TERM"] {
        let out = d.join(format!("out-{sig}"));
        let child = start_long_run(&d, &out);
        let pid = child.id().to_string();
        // a second run into the same directory while the first one writes it is refused
        let scene = d.join("scene.toml");
        let o = run(&[
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{msg}");
        assert!(msg.contains("another talus run") && msg.contains(&pid), "{msg}");
        let k = Command::new("bash")
            .args(["-c", &format!("kill -{sig} {pid}")])
            .status()
            .unwrap();
        assert!(k.success());
        let o = wait_for(child, Duration::from_secs(30));
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(130), "SIG{sig}: {msg}");
        assert!(
            msg.contains("interrupted") && msg.contains(&format!("SIG{sig}")),
            "{msg}"
        );
        let s = summary(&out);
        assert_eq!(s["status"], "interrupted", "{s}");
        assert!(s["message"].as_str().unwrap().contains(&format!("SIG{sig}")), "{s}");
        let steps = s["steps"].as_u64().unwrap();
        assert!(steps > 0 && steps < 20_000_000, "{s}");
        assert!(s["wall_seconds"].as_f64().unwrap() >= 0.0);
        let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
        assert_eq!(fin.lines().count(), 301, "final.csv of the state reached");
        // the last snapshot is the state reached
        let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
        let last: Vec<&str> = stats.lines().last().unwrap().split(',').collect();
        assert_eq!(last[1].parse::<u64>().unwrap(), steps, "{stats}");
        let pvd = std::fs::read_to_string(out.join("vtk/particles.pvd")).unwrap();
        let n = stats.lines().count() - 1;
        assert!(pvd.contains(&format!("particles_{:06}.vtu", n - 1)), "{pvd}");
        // repose refuses the run directory, and measures its final.csv with a warning
        let o = run(&["repose", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("interrupted") && stderr(&o).contains("fix:"),
            "{}",
            stderr(&o)
        );
        let o = run(&["repose", out.join("final.csv").to_str().unwrap()]);
        assert!(
            stderr(&o).contains("warning") && stderr(&o).contains("interrupted"),
            "{}",
            stderr(&o)
        );
        resume_after_signal(&d, &out, sig, steps, &msg);
    }
}

/// The checkpoint a signal wrote continues the run in its directory: with a later end time
/// the directory ends as that of a run straight to the same end time (the last snapshot the
/// signal added is taken back).
fn resume_after_signal(d: &Path, out: &Path, sig: &str, steps: u64, msg: &str) {
    let ckpt = out.join(format!("checkpoints/step-{steps:09}.ckpt"));
    assert!(
        ckpt.is_file() && msg.contains(&format!("checkpoint: {}", ckpt.display())),
        "{msg}"
    );
    assert!(msg.contains("--resume"), "{msg}");
    let scene = d.join("scene.toml");
    let end = format!("simulation.end_time={:e}", (steps + 150) as f64 * 5e-5);
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--resume",
        ckpt.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        &end,
        "--quiet",
    ]);
    assert!(o.status.success(), "SIG{sig}: {}", stderr(&o));
    let straight = d.join(format!("straight-{sig}"));
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        straight.to_str().unwrap(),
        "--set",
        &end,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["final.csv", "stats.csv", "vtk/particles.pvd"] {
        let (a, b) = (
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(straight.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "SIG{sig}: {f} of the resumed run differs from the straight run's"
        );
    }
    assert_eq!(summary(out)["status"], "completed");
    assert_eq!(summary(out)["resumed_at_step"], steps);
}

#[test]
fn repose_never_measures_a_stale_or_truncated_heap() {
    let d = tmp("stale");
    let out = d.join("out");
    let scene = box_scene(&d, "0.002", "vtk = false");
    let o = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["repose", out.to_str().unwrap()]);
    assert!(!stderr(&o).contains("summary.json"), "{}", stderr(&o));
    // a run that is still going (or was killed): summary.json says running
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    std::fs::write(out.join("summary.json"), s.replace("\"completed\"", "\"running\"")).unwrap();
    let o = run(&["repose", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("still running"), "{}", stderr(&o));
    // a final.csv cut short at a line boundary
    std::fs::write(out.join("summary.json"), &s).unwrap();
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let cut: String = fin.lines().take(200).map(|l| format!("{l}\n")).collect();
    std::fs::write(out.join("final.csv"), cut).unwrap();
    let o = run(&["repose", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("199 particles") && stderr(&o).contains("300"),
        "{}",
        stderr(&o)
    );
    // a LIGGGHTS dump cut short at a line boundary: file named, what is missing said
    let dump =
        std::fs::read_to_string(root().join("validation/liggghts/heap/final/final_heap_mu0.3_s1_dt1e-5.txt")).unwrap();
    let keep = dump.lines().count() - 100;
    let cut: String = dump.lines().take(keep).map(|l| format!("{l}\n")).collect();
    let f = d.join("cut_dump.txt");
    std::fs::write(&f, cut).unwrap();
    let o = run(&["repose", f.to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("cut_dump.txt") && msg.contains("truncated") && msg.contains("atoms"),
        "{msg}"
    );
    // --plot onto an input
    let o = run(&[
        "repose",
        out.to_str().unwrap(),
        "--plot",
        out.join("final.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn end_time_below_dt_is_refused_and_wall_seconds_is_never_negative() {
    let d = tmp("steps");
    std::fs::write(d.join("p.csv"), CSV).unwrap();
    let scene = file_scene(&d, "scene.toml", "p.csv", "");
    let s = scene.to_str().unwrap();
    for cmd in ["check", "run"] {
        let o = run_in(&d, &[cmd, s, "--set", "simulation.end_time=4e-7"]);
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {msg}");
        assert!(
            msg.contains("simulation.end_time")
                && msg.contains("4e-7")
                && msg.contains("1e-6")
                && msg.contains("0 steps")
                && msg.contains("fix:"),
            "{msg}"
        );
    }
    // not a multiple of dt: a warning says what the run does
    let o = run(&["check", s, "--set", "simulation.end_time=2.5e-6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a multiple of dt"), "{}", stderr(&o));
    // end_time = 0 writes the initial state; every timing in the summary is >= 0
    for end in ["0.0", "1e-6"] {
        let out = d.join(format!("out{end}"));
        let o = run(&[
            "run",
            s,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--set",
            &format!("simulation.end_time={end}"),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = summary(&out);
        assert!(v["wall_seconds"].as_f64().unwrap() >= 0.0, "{v}");
        assert!(v["particle_steps_per_second"].as_f64().unwrap() >= 0.0, "{v}");
        assert!(v["stage_seconds"]["output"].as_f64().unwrap() >= 0.0, "{v}");
        assert_eq!(
            std::fs::read_to_string(out.join("final.csv")).unwrap().lines().count(),
            3
        );
    }
    // a step count beyond the limit
    let o = run(&["check", s, "--set", "simulation.end_time=1e300"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("above the limit"), "{}", stderr(&o));
}

#[test]
fn check_prints_no_infinity_for_a_scene_without_particles() {
    let d = tmp("empty");
    let text = std::fs::read_to_string(file_scene(&d, "s.toml", "p.csv", "")).unwrap();
    let cut = &text[..text.find("[particles.col]").unwrap()];
    std::fs::write(d.join("empty.toml"), cut).unwrap();
    let o = run(&["check", d.join("empty.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("ok: 0 particles") && !out.contains("inf") && !out.contains("NaN"),
        "{out}"
    );
}

#[test]
fn text_files_with_a_bom_are_read_and_other_encodings_are_named() {
    let d = tmp("encoding");
    std::fs::write(d.join("bom.csv"), format!("\u{feff}{CSV}")).unwrap();
    let scene = file_scene(&d, "bom.toml", "bom.csv", "");
    let o = run(&["check", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(d.join("latin1.csv"), b"id,x,y,z\n1,0,0.1,0\n# caf\xE9\n2,0,0.2,0\n").unwrap();
    let scene = file_scene(&d, "latin1.toml", "latin1.csv", "");
    let o = run(&["check", scene.to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("latin1.csv") && msg.contains("line 3, byte 6") && msg.contains("UTF-8"),
        "{msg}"
    );
    let mut toml = std::fs::read(d.join("bom.toml")).unwrap();
    let line = String::from_utf8_lossy(&toml).lines().count() + 1;
    toml.extend(b"# r\xE9sum\xE9\n");
    std::fs::write(d.join("bad.toml"), toml).unwrap();
    let o = run(&["check", d.join("bad.toml").to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("bad.toml")
            && msg.contains(&format!("line {line}, byte 4"))
            && msg.contains("save the file as UTF-8"),
        "{msg}"
    );
    // a repose input, too
    std::fs::write(d.join("final.csv"), b"\xEF\xBB\xBFid,x,y,z,radius\n1,0,0.01,0,0.01\n").unwrap();
    let o = run(&["repose", d.join("final.csv").to_str().unwrap()]);
    assert!(!stderr(&o).contains("unknown column"), "{}", stderr(&o));
}

#[test]
fn whole_numbers_written_as_floats_name_the_key_and_the_number_to_write() {
    let d = tmp("count");
    let scene = box_scene(&d, "0.001", "vtk = false").to_str().unwrap().to_string();
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, text.replace("count = 300", "count = 1e9")).unwrap();
    let o = run(&["check", &scene]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    let line = 1 + text.lines().position(|l| l.starts_with("count")).unwrap();
    assert!(
        msg.contains(&format!("line {line}"))
            && msg.contains("particles.pour.count = 1e9")
            && msg.contains("count = 1000000000"),
        "{msg}"
    );
    std::fs::write(&scene, &text).unwrap();
    let o = run(&["check", &scene, "--set", "particles.pour.seed=-3"]);
    assert!(
        stderr(&o).contains("particles.pour.seed = -3 is negative"),
        "{}",
        stderr(&o)
    );
    let o = run(&["check", &scene, "--set", "neighbor.sort_every=1.5"]);
    // [neighbor] does not exist in this scene: add it
    assert_eq!(o.status.code(), Some(2));
    std::fs::write(&scene, format!("{text}\n[neighbor]\nsort_every = 1.5\n")).unwrap();
    let o = run(&["check", &scene]);
    assert!(
        stderr(&o).contains("neighbor.sort_every = 1.5") && stderr(&o).contains("whole number"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn negative_and_absurd_numbers_on_the_command_line_say_what_is_wrong() {
    let d = tmp("numbers");
    std::fs::write(d.join("cube.stl"), cube_stl(0.01)).unwrap();
    std::fs::write(d.join("p.csv"), CSV).unwrap();
    let scene = file_scene(&d, "scene.toml", "p.csv", "");
    let (c, s) = (d.join("cube.stl"), scene);
    let (c, s) = (c.to_str().unwrap(), s.to_str().unwrap());
    let vti = d.join("x.vti");
    let vti = vti.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", s, "--threads", "-1"], "at least 1"),
        (vec!["run", s, "--threads", "1.5"], "whole number"),
        (vec!["run", s, "--threads", "100000"], "at most 1024"),
        (vec!["mass", c, "--density", "-1"], "must be positive"),
        (vec!["mass", c, "--density", "-inf"], "not a finite number"),
        (vec!["mass", c, "--density", "1e300"], "at most"),
        (vec!["mass", c, "--scale", "-1"], "must be positive"),
        (vec!["mass", c, "--scale", "-1e-80"], "must be positive"),
        (vec!["mass", c, "--scale", "1e-80"], "--scale"),
        (vec!["mass", c, "--scale", "1e300"], "--scale"),
        (vec!["overlap", c, c, "--scale", "-2"], "must be positive"),
        (vec!["overlap", c, c, "--translate", "1e300,0,0"], "--translate"),
        (vec!["overlap", "plane:0,1,0,-1e300", c], "beyond"),
        (vec!["lambda", c, "--cell", "-1", "--out", vti], "must be positive"),
        (vec!["lambda", c, "--cell", "0", "--out", vti], "must be positive"),
        (vec!["lambda", c, "--cell", "1e-21", "--out", vti], "limit of 2e8"),
        (vec!["lambda", c, "--cell", "1e-9", "--out", vti], "limit of 2e8"),
        (vec!["lambda", c, "--cell", "1e300", "--out", vti], "1000 times"),
        (
            vec!["lambda", c, "--cell", "0.001", "--scale", "-1", "--out", vti],
            "must be positive",
        ),
        (
            vec!["lambda", c, "--cell", "1e-4", "--translate", "2e11,0,0", "--out", vti],
            "1e15 cells",
        ),
        (vec!["repose", s, "--base-radius", "-1"], "must be positive"),
        (vec!["repose", s, "--base-radius", "nan"], "not a finite number"),
    ];
    for (args, needle) in cases {
        let t = Instant::now();
        let o = talus().args(&args).stdout(Stdio::piped()).output().unwrap();
        let msg = stderr(&o);
        assert!(t.elapsed() < Duration::from_secs(20), "{args:?} took {:?}", t.elapsed());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
        assert!(msg.contains(needle), "{args:?}: message lacks '{needle}': {msg}");
        assert!(
            msg.contains("fix:") || msg.contains("For more information"),
            "{args:?}: {msg}"
        );
        assert!(!msg.contains("use '--"), "{args:?}: clap's '-- -1' advice: {msg}");
        assert!(!msg.contains("panicked"), "{args:?}: {msg}");
        let out = String::from_utf8_lossy(&o.stdout).to_lowercase();
        assert!(!out.contains("nan") && !out.contains("inf"), "{args:?}: {out}");
    }
    // --scale 1e-80 blames the scale, not the file
    let o = run(&["mass", c, "--scale", "1e-80"]);
    let msg = stderr(&o);
    assert!(
        msg.contains("makes the mesh") && !msg.contains("encloses no volume"),
        "{msg}"
    );
    // negative values where negative is fine
    let o = run(&[
        "overlap",
        c,
        c,
        "--translate",
        "-0.005,0,0",
        "--rotate",
        "-1,0,0,-30",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // a huge rotation axis keeps its direction
    let o = run(&[
        "overlap",
        c,
        c,
        "--translate",
        "0.005,0,0",
        "--rotate",
        "1e308,1e308,0,10",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("null") && out.contains("volume"), "{out}");
}

#[test]
fn write_errors_name_the_file() {
    let d = tmp("writes");
    std::fs::write(d.join("cube.stl"), cube_stl(0.01)).unwrap();
    let c = d.join("cube.stl");
    // files that cannot grow past 1 KiB ("disk full"): the message names the file
    let vti = d.join("x.vti");
    let script = format!(
        "ulimit -f 1; trap '' XFSZ; exec '{}' lambda '{}' --cell 0.0005 --out '{}'",
        env!("CARGO_BIN_EXE_talus"),
        c.display(),
        vti.display()
    );
    let o = Command::new("bash").args(["-c", &script]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("x.vti") && stderr(&o).contains("fix:"),
        "{}",
        stderr(&o)
    );
    // lambda never writes over its input mesh
    let o = run(&[
        "lambda",
        c.to_str().unwrap(),
        "--cell",
        "0.002",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&c).unwrap().starts_with("solid"));
    // a run whose files cannot grow past 16 KiB ("disk full"): the file is named, the summary
    // says the run failed
    let scene = box_scene(&d, "0.05", "vtk = false");
    let out = d.join("out");
    let script = format!(
        "ulimit -f 16; trap '' XFSZ; exec '{}' run '{}' --out '{}' --quiet",
        env!("CARGO_BIN_EXE_talus"),
        scene.display(),
        out.display()
    );
    let o = Command::new("bash").args(["-c", &script]).output().unwrap();
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("final.csv") && msg.contains("fix:"), "{msg}");
    assert_eq!(summary(&out)["status"], "failed");
}

#[test]
fn self_intersecting_meshes_are_not_said_to_fold_back() {
    // a prism over a bow-tie quadrilateral: closed, oriented, self-intersecting, no volume
    let p = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
    let v = |i: usize, z: f64| [p[i % 4][0] * 0.01, p[i % 4][1] * 0.01, z * 0.01];
    let mut tris = vec![
        [v(0, 0.0), v(2, 0.0), v(1, 0.0)],
        [v(0, 0.0), v(3, 0.0), v(2, 0.0)],
        [v(0, 1.0), v(1, 1.0), v(2, 1.0)],
        [v(0, 1.0), v(2, 1.0), v(3, 1.0)],
    ];
    for i in 0..4 {
        tris.push([v(i, 0.0), v(i + 1, 0.0), v(i + 1, 1.0)]);
        tris.push([v(i, 0.0), v(i + 1, 1.0), v(i, 1.0)]);
    }
    let mut stl = String::from("solid bowtie\n");
    for t in tris {
        stl += "facet normal 0 0 0\nouter loop\n";
        for c in t {
            stl += &format!("vertex {} {} {}\n", c[0], c[1], c[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    let d = tmp("bowtie");
    std::fs::write(d.join("bowtie.stl"), stl + "endsolid bowtie\n").unwrap();
    let o = run(&["mass", d.join("bowtie.stl").to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("bowtie.stl") && msg.contains("intersects itself") && !msg.contains("folds back"),
        "{msg}"
    );
}

#[test]
fn a_mesh_that_crosses_itself_is_refused_with_the_place() {
    // the cube's corner (a, a, a) pushed through the opposite face: closed, oriented, with a
    // volume, but not the boundary of a solid
    let a = 0.01;
    let text = cube_stl(a).replace(
        &format!("vertex {a} {a} {a}"),
        &format!("vertex {} {} {}", a / 2.0, a / 2.0, -a / 2.0),
    );
    let d = tmp("crossing");
    std::fs::write(d.join("dent.stl"), text).unwrap();
    let dent = d.join("dent.stl");
    for args in [
        vec!["mass"],
        vec!["lambda", "--cell", "0.001", "--out", "/tmp/unused.vti"],
    ] {
        let mut a = vec![args[0]];
        a.push(dent.to_str().unwrap());
        a.extend(&args[1..]);
        let o = talus().args(&a).output().unwrap();
        let msg = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {msg}");
        assert!(
            msg.contains("dent.stl") && msg.contains("intersects itself near") && msg.contains("fix:"),
            "{msg}"
        );
    }
}

#[test]
fn a_scene_scale_that_makes_an_absurd_mesh_blames_the_scale() {
    let d = tmp("scene-scale");
    std::fs::copy(root().join("shapes/icosahedron.stl"), d.join("ico.stl")).unwrap();
    let scene = "[simulation]\ndt = 1e-5\nend_time = 1e-4\n[materials.m]\ndensity = 2500.0\nyoungs_modulus = 1e7\n\
                 poisson_ratio = 0.3\n[interactions.default]\nrestitution = 0.5\nfriction = 0.3\n[shapes.ico]\nkind = \"mesh\"\n\
                 file = \"ico.stl\"\nscale = 1e-80\n[particles.a]\nkind = \"pack\"\n\
                 region = { box = { min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] } }\ncount = 5\nshape = \"ico\"\n\
                 material = \"m\"\n";
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = run(&["check", d.join("s.toml").to_str().unwrap()]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("shapes.ico.scale") && msg.contains("makes the mesh") && !msg.contains("encloses no volume"),
        "{msg}"
    );
}

#[test]
fn rolling_friction_on_mesh_particles_is_not_ignored_silently() {
    let d = tmp("rolling");
    let ico = root().join("shapes/icosahedron.stl");
    let scene = format!(
        "[simulation]\ndt = 1e-5\nend_time = 1e-4\n[materials.m]\ndensity = 2500.0\nyoungs_modulus = 1e7\npoisson_ratio = 0.3\n\
         [interactions.default]\nrestitution = 0.5\nfriction = 0.3\nrolling_friction = 0.05\n[shapes.ico]\nkind = \"mesh\"\n\
         file = \"{}\"\n[particles.a]\nkind = \"pack\"\nregion = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }} }}\n\
         count = 5\nshape = \"ico\"\nmaterial = \"m\"\n",
        ico.display()
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = run(&["check", d.join("s.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("interactions.default.rolling_friction = 0.05 has no effect on mesh particles"),
        "{}",
        stderr(&o)
    );
}

/// Binary STL bytes (float32 corners) of a cube of side `a` centred at the origin, its corner 7
/// pushed in along the diagonal by `dent` (relative), turned by `angle` about (1, 2, 3).
fn turned_cube_stl(a: f64, angle: f64, dent: f64) -> Vec<u8> {
    use talus_core::{Quat, Vec3};
    let turn = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), angle);
    let mut m = talus_core::mesh::primitives::cuboid(a, a, a).map(|v| v - Vec3::splat(0.5 * a));
    m.vertices[7] *= 1.0 - dent;
    let m = m.map(|v| turn * v);
    let tris: Vec<[Vec3; 3]> = (0..m.triangles.len()).map(|t| m.corners(t)).collect();
    talus_io::stl::encode_stl_binary(&tris)
}

#[test]
fn convex_meshes_exported_in_float32_are_accepted_and_dents_located() {
    let d = tmp("float32-cubes");
    let scene = |file: &str| {
        format!(
            "[simulation]\ndt = 1e-6\nend_time = 1e-5\n[materials.m]\ndensity = 2500.0\nyoungs_modulus = 1e7\n\
             poisson_ratio = 0.3\n[interactions.default]\nrestitution = 0.5\nfriction = 0.3\n[shapes.cube]\n\
             kind = \"mesh\"\nfile = \"{file}\"\nscale = 0.001\n[particles.a]\nkind = \"pack\"\n\
             region = {{ box = {{ min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }} }}\ncount = 5\nshape = \"cube\"\n\
             material = \"m\"\n"
        )
    };
    // turned cubes whose faces fold inward by a float32 step: all accepted, some through the hull
    let mut hulls = 0;
    for k in 0..8 {
        std::fs::write(
            d.join(format!("cube{k}.stl")),
            turned_cube_stl(10.0, 0.3 + 0.41 * k as f64, 0.0),
        )
        .unwrap();
        std::fs::write(d.join(format!("cube{k}.toml")), scene(&format!("cube{k}.stl"))).unwrap();
        let o = run_in(&d, &["check", &format!("cube{k}.toml")]);
        assert!(o.status.success(), "cube {k}: {}", stderr(&o));
        if stderr(&o).contains("convex only to its coordinates' precision") {
            hulls += 1;
        }
    }
    assert!(hulls > 0, "no turned cube needed the hull: the test does not test it");
    // a corner pushed in by 1 % of the diagonal: not convex, said with how far and where, and
    // taken through its convex decomposition
    std::fs::write(d.join("dent.stl"), turned_cube_stl(10.0, 0.3, 0.01)).unwrap();
    std::fs::write(d.join("dent.toml"), scene("dent.stl")).unwrap();
    let o = run_in(&d, &["check", "dent.toml"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("shape 'cube' is not convex") && e.contains("of its size") && e.contains("decomposition into"),
        "{e}"
    );
    // `talus mass` says it of the file before any scene is written
    let o = run_in(&d, &["mass", "dent.stl", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["convex"]["status"] == "no", "{v}");
    assert!(v["convex"]["detail"].as_str().unwrap().contains("of its size"), "{v}");
    let statuses: Vec<String> = (0..8)
        .map(|k| {
            let o = run_in(&d, &["mass", &format!("cube{k}.stl"), "--json"]);
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            v["convex"]["status"].as_str().unwrap().to_string()
        })
        .collect();
    assert!(statuses.iter().any(|s| s == "to_file_precision"), "{statuses:?}");
    assert!(statuses.iter().all(|s| s != "no"), "{statuses:?}");
    let o = run_in(&d, &["mass", "cube0.stl"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("convex = "), "{o:?}");
    assert!(v["convex"]["parts"].as_u64().unwrap() >= 2, "{v}");
    // and `talus overlap` takes it through its parts
    let o = run_in(&d, &["overlap", "plane:0,0,1,0", "dent.stl", "--scale", "0.001"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
