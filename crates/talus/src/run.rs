//! `talus run` and `talus check`: load, validate, build, step, write.

use crate::resume::{self, Checkpointer};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;
use talus_core::Simulation;
use talus_io::build::{build, Built};
use talus_io::checkpoint::OutputPosition;
use talus_io::output::{self, Output, RunInfo, RunStatus};
use talus_io::rundir;
use talus_io::scene::{self, LoadedScene};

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
            let ns = b.sim.streams().len();
            let streams = match ns {
                0 => String::new(),
                1 => " (and a stream inserting more)".to_string(),
                n => format!(" (and {n} streams inserting more)"),
            };
            outln!(
                "ok: {} particles{streams}, {} walls, {} steps of dt = {:e} s ({rayleigh}), skin {:.3e} m",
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
    s.map_input_files(|p| std::fs::canonicalize(ls.resolve(p)).unwrap_or_else(|_| ls.resolve(p)));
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
    v.extend(ls.scene.input_files().iter().map(|f| ls.resolve(f)));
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

/// A run continued from a checkpoint: the file, where the outputs stood, its step, and whether
/// the run goes on in the checkpoint's own run directory.
struct Resumed {
    path: PathBuf,
    output: OutputPosition,
    step: u64,
    in_place: bool,
}

pub fn run(
    scene_path: &Path,
    out: Option<PathBuf>,
    sets: &[String],
    threads: Option<usize>,
    quiet: bool,
    resume: Option<PathBuf>,
) -> u8 {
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
    // walls.vtp is drawn from the scene as built, also when resumed
    let walls_box = output::walls_box(&b.sim);
    // a checkpoint is read, checked and restored before the output directory is touched
    let resumed = match resume.map(|p| start_resume(&p, &ls, &mut b, &out_dir)).transpose() {
        Ok(r) => r,
        Err(c) => return c,
    };
    if let Err(c) = prepare_dir(&ls, &out_dir, option, resumed.as_ref()) {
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
    let (every, every_steps, checkpoint_every) = intervals(&ls);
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
        resumed_from: resumed.as_ref().map(|r| (r.path.display().to_string(), r.step)),
        last_checkpoint: None,
        stream_names: b.stream_names.clone(),
    };
    let (vtk, names) = (ls.scene.output.vtk, &b.shape_names);
    let created = match &resumed {
        None => Output::create(&out_dir, &text, &b.sim, names, trace, vtk, &info),
        Some(r) => Output::resume(
            &out_dir, &text, &b.sim, walls_box, names, trace, vtk, &info, &r.output, r.in_place,
        ),
    };
    let wall_names: Vec<String> = ls.scene.walls.keys().cloned().collect();
    let keep_walls = resumed.as_ref().filter(|r| r.in_place).and_then(|r| r.output.walls_len);
    let mut output = match created.and_then(|o| o.with_wall_loads(&wall_names, keep_walls)) {
        Ok(o) => o,
        Err(e) => {
            errln!("error: cannot write the output directory: {e}\n  fix: choose a writable --out directory with free space");
            return 2;
        }
    };
    let mut ckpt = Checkpointer::new(
        &out_dir,
        &ls,
        checkpoint_every,
        resumed.as_ref().map(|r| (r.step, r.path.clone())),
    );
    let show = !quiet && std::io::stderr().is_terminal();
    let bar = progress_bar(nsteps, show);
    let plan = Plan {
        nsteps,
        every_steps,
        trace_every: trace.map(|t| t.1).unwrap_or(u64::MAX),
        show,
        resumed: resumed.is_some(),
    };
    let result = pool.install(|| time_loop(&mut b.sim, &mut output, &mut ckpt, &plan, &bar, &stop));
    bar.finish_and_clear();
    info.wall_seconds = result.wall;
    info.output_seconds = result.out_secs;
    info.last_checkpoint = ckpt
        .last_written(resumed.as_ref().map(|r| r.path.as_path()))
        .map(|p| p.display().to_string());
    let how = How {
        quiet,
        dt,
        out_dir: &out_dir,
        scene: scene_path,
    };
    finish(&b, &mut output, result.end, info, &how, &stop)
}

/// The snapshot interval in seconds and in steps, and the checkpoint interval in steps
/// (`u64::MAX` without `checkpoint_every`).
fn intervals(ls: &LoadedScene) -> (f64, u64, u64) {
    let (o, dt) = (&ls.scene.output, ls.scene.simulation.dt);
    let every = o.every.unwrap_or(ls.scene.simulation.end_time / 20.0).max(dt);
    let steps = |t: f64| ((t / dt).round() as u64).max(1);
    (every, steps(every), o.checkpoint_every.map_or(u64::MAX, steps))
}

/// The progress bar on stderr (hidden unless `show`).
fn progress_bar(nsteps: u64, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(nsteps), ProgressDrawTarget::stderr());
    pb.set_style(
        ProgressStyle::with_template("{bar:30} {percent:>3}% t={msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb
}

/// `--resume FILE`: reads and checks the checkpoint, restores it into `b.sim`; the exit code on
/// refusal. A run into the checkpoint's own run directory continues its files, which must then
/// be as they were at the checkpoint.
fn start_resume(path: &Path, ls: &LoadedScene, b: &mut Built, out_dir: &Path) -> Result<Resumed, u8> {
    let c = resume::open(path, ls, b)?;
    if let Err(e) = b.sim.restore(&c.state) {
        errln!(
            "error: {}: {e}\n  fix: resume from another checkpoint of the run, or run the scene from its start",
            path.display()
        );
        return Err(2);
    }
    let in_place = resume::continues_in_place(out_dir, path);
    if in_place {
        if let Err(why) = output::check_continuable(out_dir, &c.output, ls.scene.output.vtk) {
            errln!(
                "error: {}: cannot continue the run there from {}: {why}\n  fix: resume into a new --out directory (it then holds the files from the checkpoint on)",
                out_dir.display(),
                path.display()
            );
            return Err(2);
        }
    }
    Ok(Resumed {
        path: path.to_path_buf(),
        output: c.output,
        step: c.state.step,
        in_place,
    })
}

/// Makes `out_dir` ready for this run (`rundir::prepare`, or `rundir::prepare_continue` for a
/// run resumed in its own directory) and says what was cleared or kept; the exit code on
/// refusal.
fn prepare_dir(ls: &LoadedScene, out_dir: &Path, option: &str, resumed: Option<&Resumed>) -> Result<(), u8> {
    let mut inputs = inputs(ls);
    let prepared = match resumed {
        Some(r) if r.in_place => {
            rundir::prepare_continue(out_dir, &inputs, option, &r.path, r.step, r.output.snapshots)
        }
        other => {
            // the checkpoint is an input too: never inside what the run clears
            inputs.extend(other.map(|r| r.path.clone()));
            rundir::prepare(out_dir, &inputs, option)
        }
    };
    let prepared = match prepared {
        Ok(p) => p,
        Err(e) => {
            errln!("error: {e}");
            return Err(2);
        }
    };
    let list = |v: &[String]| {
        format!(
            "{}{}",
            v.iter().take(6).cloned().collect::<Vec<_>>().join(", "),
            if v.len() > 6 { ", ..." } else { "" }
        )
    };
    if let Some(r) = resumed.filter(|r| r.in_place) {
        let removed = if prepared.cleared.is_empty() {
            String::new()
        } else {
            format!(
                ": removed the {} file(s) written after it ({})",
                prepared.cleared.len(),
                list(&prepared.cleared)
            )
        };
        errln!(
            "note: {}: continuing the run from {} (step {}){removed}",
            out_dir.display(),
            r.path.display(),
            r.step
        );
    } else if !prepared.cleared.is_empty() {
        errln!(
            "note: {} held an earlier run: removed its {} file(s) ({})",
            out_dir.display(),
            prepared.cleared.len(),
            list(&prepared.cleared)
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
    /// A signal asked to stop; the checkpoint of the state reached.
    Interrupted(PathBuf),
    /// An output file could not be written.
    WriteError(std::io::Error),
}

/// The time loop's result: how it ended, loop seconds without output, output seconds.
struct LoopResult {
    end: LoopEnd,
    wall: f64,
    out_secs: f64,
}

/// What the closing messages need: `--quiet`, the time step, the output directory, the scene.
struct How<'a> {
    quiet: bool,
    dt: f64,
    out_dir: &'a Path,
    scene: &'a Path,
}

/// After the time loop: the last snapshot of a stopped run, `final.csv`, `summary.json`, the
/// closing message; returns the exit code.
fn finish(b: &Built, output: &mut Output, end: LoopEnd, mut info: RunInfo, how: &How, stop: &StopFlag) -> u8 {
    let &How {
        quiet,
        dt,
        out_dir,
        scene,
    } = how;
    let sim = &b.sim;
    if let LoopEnd::WriteError(e) = end {
        // keep what can be kept: the state reached, and a summary that says why it stopped
        let _ = output.write_final(sim);
        return write_failed(output, sim, info, &e);
    }
    let unstable = sim.instability().cloned();
    let stop_checkpoint = match end {
        LoopEnd::Interrupted(p) => Some(p),
        _ => None,
    };
    let interrupted = stop_checkpoint.is_some();
    // a resumed run that took no step has no force evaluation of its own to report
    let stepped = info.resumed_from.as_ref().is_none_or(|r| r.1 != sim.step);
    if (unstable.is_some() || interrupted) && stepped && output.last_snapshot_step() != Some(sim.step) {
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
    if let Some(c) = stop_checkpoint {
        errln!(
            "interrupted by {} at step {} of {} (t = {} s): the state reached is in {} (final.csv; summary.json status \"interrupted\")\n  checkpoint: {}\n  continue with: talus run {} --resume {} --out {}",
            stop.name(),
            sim.step,
            info.planned_steps,
            seconds(sim.time()),
            out_dir.display(),
            c.display(),
            scene.display(),
            c.display(),
            out_dir.display()
        );
        return 130;
    }
    stream_warnings(b);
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

/// A warning for each stream whose inlet was blocked: it could not keep up with the rate or
/// mass flow asked for.
fn stream_warnings(b: &Built) {
    for (k, r) in b.sim.stream_reports().iter().enumerate().filter(|(_, r)| r.blocked > 0) {
        let unit = if r.by_mass { "kg" } else { "particles" };
        let inserted = if r.by_mass { r.inserted_mass } else { r.inserted as f64 };
        errln!(
            "warning: particles.{}: the inlet was blocked in {} of {} insertions: inserted {:.4e} of the {:.4e} {unit} asked for ({} particles; summary.json \"streams\")\n  fix: clear the inlet (move it up or away from the heap), give the particles a faster velocity along its normal, enlarge it, or lower the rate",
            b.stream_names.get(k).map_or("?", String::as_str),
            r.blocked,
            r.batches,
            inserted,
            r.requested,
            r.inserted
        );
    }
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

/// What the time loop does: steps, snapshot and trace intervals (in steps), progress bar,
/// whether the run continues from a checkpoint (whose step's outputs are written already).
struct Plan {
    nsteps: u64,
    every_steps: u64,
    trace_every: u64,
    show: bool,
    resumed: bool,
}

/// The time loop: steps in batches up to the next output (snapshot, trace, end), at most
/// `BATCH` long so that the progress bar moves and a signal is seen soon; within a batch the
/// kicks are fused (`Simulation::advance`: the same bits as single steps). Checkpoints are
/// written after the step's other outputs. Stops at a batch boundary when `stop` is set (with a
/// checkpoint of the state reached) or an output file cannot be written.
fn time_loop(
    sim: &mut Simulation,
    output: &mut Output,
    ckpt: &mut Checkpointer,
    plan: &Plan,
    bar: &ProgressBar,
    stop: &StopFlag,
) -> LoopResult {
    const BATCH: u64 = 200;
    let &Plan {
        nsteps,
        every_steps,
        trace_every,
        show,
        resumed,
    } = plan;
    let mut out_secs = 0.0;
    sim.setup();
    let t_out = Instant::now();
    let first = if resumed {
        Ok(())
    } else {
        output.snapshot(sim).and_then(|_| output.trace(sim))
    };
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
            let to = Instant::now();
            end = match ckpt.write(sim, output) {
                Ok(p) => LoopEnd::Interrupted(p),
                Err(e) => LoopEnd::WriteError(e),
            };
            loop_out += to.elapsed().as_secs_f64();
            break;
        }
        let until = nsteps
            .min(next_multiple(sim.step, every_steps))
            .min(next_multiple(sim.step, trace_every))
            .min(next_multiple(sim.step, ckpt.every_steps))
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
        if r.is_ok() && ckpt.due(sim.step) {
            r = ckpt.write(sim, output).map(|_| ());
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
