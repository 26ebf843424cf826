//! `talus run` and `talus check`: load, validate, build, step, write.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;
use talus_core::Simulation;
use talus_io::build::{build, Built};
use talus_io::output::{Output, RunInfo, RunStatus};
use talus_io::rundir;
use talus_io::scene::{self, GroupSec, LoadedScene, ShapeSec, WallSec};

fn load_and_build(scene_path: &Path, sets: &[String]) -> Result<(LoadedScene, Built), u8> {
    let ls = scene::load(scene_path, sets).map_err(|e| {
        errln!("error: {e}");
        2u8
    })?;
    let built = build(&ls).map_err(|e| {
        errln!("{e}");
        2u8
    })?;
    Ok((ls, built))
}

pub fn check(scene_path: &Path, sets: &[String]) -> u8 {
    match load_and_build(scene_path, sets) {
        Err(c) => c,
        Ok((ls, b)) => {
            for w in &b.warnings {
                errln!("warning: {w}");
            }
            let dt = ls.scene.simulation.dt;
            // no particle (or none that moves): no Rayleigh time to compare with, and no inf printed
            let rayleigh = if b.rayleigh_time.is_finite() && b.rayleigh_time > 0.0 {
                format!(
                    "{:.1} % of the Rayleigh time {:.3e} s",
                    100.0 * dt / b.rayleigh_time,
                    b.rayleigh_time
                )
            } else {
                "no particle to take a Rayleigh time from".to_string()
            };
            outln!(
                "ok: {} particles, {} walls, {} steps of dt = {:e} s ({rayleigh}), skin {:.3e} m",
                b.sim.particles().len(),
                b.sim.walls().len(),
                b.nsteps,
                dt,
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

/// The files a run reads: the scene, its particle CSVs and STL files (resolved against the
/// scene's directory). The output directory may hold none of them under a name it writes.
fn inputs(ls: &LoadedScene) -> Vec<PathBuf> {
    let mut v = vec![ls.path.clone()];
    for g in ls.scene.particles.values() {
        if let GroupSec::File { file, .. } = g {
            v.push(ls.resolve(file));
        }
    }
    for sh in ls.scene.shapes.values() {
        if let ShapeSec::Mesh { file, .. } = sh {
            v.push(ls.resolve(file));
        }
    }
    for w in ls.scene.walls.values() {
        if let WallSec::Mesh { file, .. } = w {
            v.push(ls.resolve(file));
        }
    }
    v
}

/// Set by SIGINT or SIGTERM: the run stops at the next step boundary. A second signal, once
/// the first is set, exits at once with status 130.
struct StopFlag {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl StopFlag {
    fn install() -> std::io::Result<StopFlag> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        use signal_hook::flag;
        let f = StopFlag {
            stop: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        };
        for sig in [SIGINT, SIGTERM] {
            // order matters: the shutdown sees the flag as it was before this signal
            flag::register_conditional_shutdown(sig, 130, Arc::clone(&f.stop))?;
            flag::register_usize(sig, Arc::clone(&f.signal), sig as usize)?;
            flag::register(sig, Arc::clone(&f.stop))?;
        }
        Ok(f)
    }

    fn is_set(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn name(&self) -> &'static str {
        match self.signal.load(Ordering::Relaxed) as i32 {
            signal_hook::consts::SIGTERM => "SIGTERM",
            _ => "SIGINT",
        }
    }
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
        errln!("error: --resume {}: checkpoints are not supported by this version of Talus yet\n  fix: run the scene from its start", r.display());
        return 2;
    }
    let nthreads = match threads {
        Some(0) => {
            errln!("error: --threads 0: need at least one thread\n  fix: give --threads 1 or more, or leave it out to use all cores");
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
        errln!("warning: {w}");
    }
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(nthreads).build() {
        Ok(p) => p,
        Err(e) => {
            errln!("error: cannot start {nthreads} threads: {e}\n  fix: give a smaller --threads");
            return 2;
        }
    };
    let option = if out.is_some() { "--out" } else { "output.dir" };
    let out_dir = out.unwrap_or_else(|| ls.scene.output.dir.clone());
    if let Err(c) = prepare_dir(&ls, &out_dir, option) {
        return c;
    }
    let stop = match StopFlag::install() {
        Ok(s) => s,
        Err(e) => {
            errln!("error: cannot install the SIGINT/SIGTERM handler: {e}");
            return 2;
        }
    };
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
    let nsteps = b.nsteps;
    let mut info = RunInfo {
        wall_seconds: 0.0,
        threads: nthreads,
        status: RunStatus::Running,
        message: None,
        output_seconds: 0.0,
        planned_steps: nsteps,
    };
    let mut output = match Output::create(
        &out_dir,
        &text,
        &b.sim,
        &b.shape_names,
        trace,
        ls.scene.output.vtk,
        &info,
    ) {
        Ok(o) => o,
        Err(e) => {
            errln!("error: cannot write the output directory: {e}\n  fix: choose a writable --out directory with free space");
            return 2;
        }
    };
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
    let plan = Plan {
        nsteps,
        every_steps,
        trace_every: trace.map(|t| t.1).unwrap_or(u64::MAX),
        show,
    };
    let result = pool.install(|| time_loop(&mut b.sim, &mut output, &plan, &bar, &stop));
    bar.finish_and_clear();
    info.wall_seconds = result.wall;
    info.output_seconds = result.out_secs;
    finish(&b, &mut output, result.end, info, quiet, dt, &out_dir, &stop)
}

/// Makes `out_dir` ready for this run (`rundir::prepare`) and says what was cleared or kept; the
/// exit code on refusal.
fn prepare_dir(ls: &LoadedScene, out_dir: &Path, option: &str) -> Result<(), u8> {
    let prepared = match rundir::prepare(out_dir, &inputs(ls), option) {
        Ok(p) => p,
        Err(e) => {
            errln!("error: {e}");
            return Err(2);
        }
    };
    if !prepared.cleared.is_empty() {
        errln!(
            "note: {} held an earlier run: removed its {} file(s) ({}{})",
            out_dir.display(),
            prepared.cleared.len(),
            prepared.cleared.iter().take(6).cloned().collect::<Vec<_>>().join(", "),
            if prepared.cleared.len() > 6 { ", ..." } else { "" }
        );
    }
    if !prepared.kept.is_empty() {
        errln!(
            "note: {}: kept {} file(s) that Talus did not write ({})",
            out_dir.display(),
            prepared.kept.len(),
            prepared.kept.join(", ")
        );
    }
    Ok(())
}

/// How the time loop ended.
enum LoopEnd {
    /// Every step ran, or the simulation became unstable (see `Simulation::instability`).
    Ran,
    /// A signal asked to stop.
    Interrupted,
    /// An output file could not be written.
    WriteError(std::io::Error),
}

/// The time loop's result: how it ended, loop seconds without output, output seconds.
struct LoopResult {
    end: LoopEnd,
    wall: f64,
    out_secs: f64,
}

/// After the time loop: the last snapshot of a stopped run, `final.csv`, `summary.json`, the
/// closing message; returns the exit code.
#[allow(clippy::too_many_arguments)]
fn finish(
    b: &Built,
    output: &mut Output,
    end: LoopEnd,
    mut info: RunInfo,
    quiet: bool,
    dt: f64,
    out_dir: &Path,
    stop: &StopFlag,
) -> u8 {
    let sim = &b.sim;
    if let LoopEnd::WriteError(e) = end {
        // keep what can be kept: the state reached, and a summary that says why it stopped
        let _ = output.write_final(sim);
        return write_failed(output, sim, info, &e);
    }
    let unstable = sim.instability().cloned();
    let interrupted = matches!(end, LoopEnd::Interrupted);
    if (unstable.is_some() || interrupted) && output.last_snapshot_step() != Some(sim.step) {
        // keep what the run had: one last snapshot of the state it stopped in
        if let Err(e) = output.snapshot(sim) {
            let _ = output.write_final(sim);
            return write_failed(output, sim, info, &e);
        }
    }
    if let Some(u) = &unstable {
        info.status = RunStatus::Unstable;
        info.message = Some(u.reason.clone());
    } else if interrupted {
        info.status = RunStatus::Interrupted;
        info.message = Some(format!(
            "interrupted by {} at step {} of {} (t = {} s)",
            stop.name(),
            sim.step,
            info.planned_steps,
            seconds(sim.time())
        ));
    } else {
        info.status = RunStatus::Completed;
    }
    if let Err(e) = output.finish(sim, &info) {
        return write_failed(output, sim, info, &e);
    }
    if let Some(u) = unstable {
        errln!(
            "error: run aborted as unstable at step {} (t = {} s), particle(s) {:?}: {}\n  the state at that step is in {}\n  fix: lower simulation.dt or check the initial overlaps and velocities",
            u.step,
            seconds(u.step as f64 * dt),
            u.ids,
            u.reason,
            out_dir.display()
        );
        return 3;
    }
    if interrupted {
        errln!(
            "interrupted by {} at step {} of {} (t = {} s): the state reached is in {} (final.csv; summary.json status \"interrupted\")",
            stop.name(),
            sim.step,
            info.planned_steps,
            seconds(sim.time()),
            out_dir.display()
        );
        return 130;
    }
    let wall = info.wall_seconds;
    if !quiet {
        errln!(
            "done: {} steps, {} particles ({} removed), {:.2} s, {:.3e} particle-steps/s, {} thread(s) -> {}",
            sim.step,
            sim.particles().len(),
            sim.counters().removed,
            wall,
            sim.counters().particle_steps as f64 / wall.max(1e-12),
            info.threads,
            out_dir.display()
        );
    }
    0
}

/// A time for messages: step × dt to 12 significant digits (0.99, not 9.900000000000001e-1).
fn seconds(t: f64) -> String {
    let r: f64 = format!("{t:.11e}").parse().unwrap_or(t);
    format!("{r}")
}

/// An output file could not be written: `summary.json` (if it still can be) says so with
/// status `failed`; the message names the file. Exit code 2.
fn write_failed(output: &Output, sim: &Simulation, mut info: RunInfo, e: &std::io::Error) -> u8 {
    info.status = RunStatus::Failed;
    info.message = Some(format!("output could not be written: {e}"));
    let _ = output.summary(sim, &info);
    errln!(
        "error: cannot write {e}\n  the run stopped at step {} of {}\n  fix: free disk space or choose a writable --out directory",
        sim.step, info.planned_steps
    );
    2
}

/// What the time loop does: steps, snapshot and trace intervals (in steps), progress bar.
struct Plan {
    nsteps: u64,
    every_steps: u64,
    trace_every: u64,
    show: bool,
}

/// The time loop: steps in batches up to the next output (snapshot, trace, end), at most
/// `BATCH` long so that the progress bar moves and a signal is seen soon; within a batch the
/// kicks are fused (`Simulation::advance`: the same bits as single steps). Stops at a batch
/// boundary when `stop` is set or an output file cannot be written.
fn time_loop(sim: &mut Simulation, output: &mut Output, plan: &Plan, bar: &ProgressBar, stop: &StopFlag) -> LoopResult {
    const BATCH: u64 = 200;
    let &Plan {
        nsteps,
        every_steps,
        trace_every,
        show,
    } = plan;
    let mut out_secs = 0.0;
    sim.setup();
    let t_out = Instant::now();
    let first = output.snapshot(sim).and_then(|_| output.trace(sim));
    out_secs += t_out.elapsed().as_secs_f64();
    if let Err(e) = first {
        return LoopResult {
            end: LoopEnd::WriteError(e),
            wall: 0.0,
            out_secs,
        };
    }
    // output inside the loop only: the loop's own time is t0.elapsed() less this
    let mut loop_out = 0.0;
    let t0 = Instant::now();
    let mut last_draw = Instant::now();
    let mut last_step = 0u64;
    let mut end = LoopEnd::Ran;
    let next_multiple = |s: u64, every: u64| (s / every + 1).saturating_mul(every);
    while sim.step < nsteps {
        if stop.is_set() {
            end = LoopEnd::Interrupted;
            break;
        }
        let until = nsteps
            .min(next_multiple(sim.step, every_steps))
            .min(next_multiple(sim.step, trace_every))
            .min(sim.step + BATCH);
        sim.advance(until - sim.step);
        if sim.instability().is_some() {
            break;
        }
        let to = Instant::now();
        let mut r = output.trace(sim);
        if r.is_ok() && (sim.step % every_steps == 0 || sim.step == nsteps) {
            r = output.snapshot(sim);
        }
        loop_out += to.elapsed().as_secs_f64();
        if let Err(e) = r {
            end = LoopEnd::WriteError(e);
            break;
        }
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
    let wall = (t0.elapsed().as_secs_f64() - loop_out).max(0.0);
    LoopResult {
        end,
        wall,
        out_secs: out_secs + loop_out,
    }
}
