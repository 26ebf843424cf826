//! `talus run` and `talus check`: load, validate, build, step, write.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;
use talus_core::Simulation;
use talus_io::build::{build, Built};
use talus_io::output::{Output, RunInfo, RunStatus};
use talus_io::scene::{self, GroupSec, LoadedScene, ShapeSec, WallSec};

fn load_and_build(scene_path: &Path, sets: &[String]) -> Result<(LoadedScene, Built), u8> {
    let ls = scene::load(scene_path, sets).map_err(|e| {
        eprintln!("error: {e}");
        2u8
    })?;
    let built = build(&ls).map_err(|e| {
        eprintln!("{e}");
        2u8
    })?;
    Ok((ls, built))
}

pub fn check(scene_path: &Path, sets: &[String]) -> u8 {
    match load_and_build(scene_path, sets) {
        Err(c) => c,
        Ok((ls, b)) => {
            for w in &b.warnings {
                eprintln!("warning: {w}");
            }
            let dt = ls.scene.simulation.dt;
            outln!(
                "ok: {} particles, {} walls, {} steps of dt = {:e} s ({:.1} % of the Rayleigh time {:.3e} s), skin {:.3e} m",
                b.sim.particles().len(),
                b.sim.walls().len(),
                b.nsteps,
                dt,
                100.0 * dt / b.rayleigh_time,
                b.rayleigh_time,
                b.skin
            );
            0
        }
    }
}

/// The scene as run: `--set` applied, defaults filled in, paths made absolute so that the
/// copy in the output directory runs as it is.
fn scene_as_run(ls: &LoadedScene, b: &Built, out: &Path, every: f64) -> String {
    let mut s = ls.scene.clone();
    let abs = |p: &Path| std::fs::canonicalize(ls.resolve(p)).unwrap_or_else(|_| ls.resolve(p));
    for g in s.particles.values_mut() {
        if let GroupSec::File { file, .. } = g {
            *file = abs(file);
        }
    }
    for sh in s.shapes.values_mut() {
        if let ShapeSec::Mesh { file, .. } = sh {
            *file = abs(file);
        }
    }
    for w in s.walls.values_mut() {
        if let WallSec::Mesh { file, .. } = w {
            *file = abs(file);
        }
    }
    s.neighbor.skin = Some(b.skin);
    s.output.every = Some(every);
    s.output.dir = out.to_path_buf();
    format!(
        "# scene as run by talus {}: --set applied, defaults filled in\n{}",
        env!("CARGO_PKG_VERSION"),
        scene::to_toml(&s)
    )
}

pub fn run(
    scene_path: &Path,
    out: Option<PathBuf>,
    sets: &[String],
    threads: Option<usize>,
    quiet: bool,
    resume: Option<PathBuf>,
) -> u8 {
    if let Some(r) = resume {
        eprintln!("error: --resume {}: checkpoints are not supported by this version of Talus yet\n  fix: run the scene from its start", r.display());
        return 2;
    }
    let nthreads = match threads {
        Some(0) => {
            eprintln!("error: --threads 0: need at least one thread\n  fix: give --threads 1 or more, or leave it out to use all cores");
            return 2;
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let (ls, mut b) = match load_and_build(scene_path, sets) {
        Ok(x) => x,
        Err(c) => return c,
    };
    for w in &b.warnings {
        eprintln!("warning: {w}");
    }
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(nthreads).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: cannot start {nthreads} threads: {e}");
            return 2;
        }
    };
    let out_dir = out.unwrap_or_else(|| ls.scene.output.dir.clone());
    let dt = ls.scene.simulation.dt;
    let every = ls
        .scene
        .output
        .every
        .unwrap_or(ls.scene.simulation.end_time / 20.0)
        .max(dt);
    let every_steps = ((every / dt).round() as u64).max(1);
    let trace = ls
        .scene
        .output
        .trace
        .as_ref()
        .map(|t| (t.ids.as_slice(), t.every_steps));
    let text = scene_as_run(&ls, &b, &out_dir, every);
    let mut output = match Output::create(&out_dir, &text, &b.sim, &b.shape_names, trace, ls.scene.output.vtk) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: cannot write the output directory: {e}\n  fix: choose a writable --out directory");
            return 2;
        }
    };
    let nsteps = b.nsteps;
    let show = !quiet && std::io::stderr().is_terminal();
    let bar = if show {
        let pb = ProgressBar::with_draw_target(Some(nsteps), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template("{bar:30} {percent:>3}% t={msg} ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    let trace_every = trace.map(|t| t.1).unwrap_or(u64::MAX);
    let result = pool.install(|| time_loop(&mut b.sim, &mut output, nsteps, every_steps, trace_every, &bar, show));
    bar.finish_and_clear();
    finish(&b, &mut output, result, nthreads, quiet, dt, &out_dir)
}

/// After the time loop: the last snapshot of an unstable run, summary.json, the closing
/// message; returns the exit code.
fn finish(
    b: &Built,
    output: &mut Output,
    result: std::io::Result<(f64, f64)>,
    nthreads: usize,
    quiet: bool,
    dt: f64,
    out_dir: &Path,
) -> u8 {
    let (wall, out_secs) = match result {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: writing output: {e}");
            return 2;
        }
    };
    let sim = &b.sim;
    let unstable = sim.instability().cloned();
    if unstable.is_some() {
        // keep what the run had: one last snapshot of the state it stopped in
        let _ = output.snapshot(sim);
    }
    let info = RunInfo {
        wall_seconds: wall,
        threads: nthreads,
        status: if unstable.is_some() {
            RunStatus::Unstable
        } else {
            RunStatus::Completed
        },
        message: unstable.as_ref().map(|u| u.reason.clone()),
        output_seconds: out_secs,
    };
    if let Err(e) = output.finish(sim, &info) {
        eprintln!("error: writing output: {e}");
        return 2;
    }
    if let Some(u) = unstable {
        eprintln!(
            "error: run aborted as unstable at step {} (t = {:e} s), particle(s) {:?}: {}\n  the state at that step is in {}\n  fix: lower simulation.dt or check the initial overlaps and velocities",
            u.step,
            u.step as f64 * dt,
            u.ids,
            u.reason,
            out_dir.display()
        );
        return 3;
    }
    if !quiet {
        eprintln!(
            "done: {} steps, {} particles ({} removed), {:.2} s, {:.3e} particle-steps/s, {} thread(s) -> {}",
            sim.step,
            sim.particles().len(),
            sim.counters().removed,
            wall,
            sim.counters().particle_steps as f64 / wall.max(1e-12),
            nthreads,
            out_dir.display()
        );
    }
    0
}

/// The time loop: steps in batches up to the next output (snapshot, trace, end), at most
/// `BATCH` long so that the progress bar moves; within a batch the kicks are fused
/// (`Simulation::advance`: the same bits as single steps). Returns (loop seconds without
/// output, output seconds).
fn time_loop(
    sim: &mut Simulation,
    output: &mut Output,
    nsteps: u64,
    every_steps: u64,
    trace_every: u64,
    bar: &ProgressBar,
    show: bool,
) -> std::io::Result<(f64, f64)> {
    const BATCH: u64 = 200;
    let mut out_secs = 0.0;
    sim.setup();
    let t_out = Instant::now();
    output.snapshot(sim)?;
    output.trace(sim)?;
    out_secs += t_out.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let mut last_draw = Instant::now();
    let mut last_step = 0u64;
    let next_multiple = |s: u64, every: u64| (s / every + 1).saturating_mul(every);
    while sim.step < nsteps {
        let until = nsteps
            .min(next_multiple(sim.step, every_steps))
            .min(next_multiple(sim.step, trace_every))
            .min(sim.step + BATCH);
        sim.advance(until - sim.step);
        if sim.instability().is_some() {
            break;
        }
        let to = Instant::now();
        output.trace(sim)?;
        if sim.step % every_steps == 0 || sim.step == nsteps {
            output.snapshot(sim)?;
        }
        out_secs += to.elapsed().as_secs_f64();
        if show && last_draw.elapsed().as_millis() > 200 {
            let rate = (sim.step - last_step) as f64 / last_draw.elapsed().as_secs_f64();
            bar.set_position(sim.step);
            bar.set_message(format!(
                "{:.4} s, {:.0} steps/s, {} particles, {} contacts",
                sim.time(),
                rate,
                sim.particles().len(),
                sim.stats().contacts
            ));
            last_draw = Instant::now();
            last_step = sim.step;
        }
    }
    let wall = t0.elapsed().as_secs_f64() - out_secs;
    Ok((wall, out_secs))
}
