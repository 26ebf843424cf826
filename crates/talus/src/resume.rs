//! Checkpoints in `talus run`: writing them during the run (`[output] checkpoint_every`, and
//! on SIGINT/SIGTERM), and reading one back for `--resume` with every check that it fits the
//! scene before anything is written.

use std::path::{Path, PathBuf};
use talus_core::Simulation;
use talus_io::build::Built;
use talus_io::checkpoint::{self, Checkpoint};
use talus_io::output::Output;
use talus_io::rundir;
use talus_io::scene::LoadedScene;

/// Writes the checkpoints of one run into `OUT/checkpoints/`.
pub struct Checkpointer {
    dir: PathBuf,
    /// Steps between checkpoints (`u64::MAX`: none but the one on a signal).
    pub every_steps: u64,
    scene: String,
    /// The step and file of the last checkpoint written (or resumed from).
    last: Option<(u64, PathBuf)>,
}

impl Checkpointer {
    /// Checkpoints of the scene `ls` every `every_steps` into `out_dir/checkpoints`; `resumed`
    /// is the checkpoint the run continues from.
    pub fn new(out_dir: &Path, ls: &LoadedScene, every_steps: u64, resumed: Option<(u64, PathBuf)>) -> Self {
        Checkpointer {
            dir: out_dir.join(checkpoint::DIR),
            every_steps,
            scene: checkpoint::scene_key(ls),
            last: resumed,
        }
    }

    /// Whether a checkpoint is due after `step` (a multiple of the interval not written yet).
    pub fn due(&self, step: u64) -> bool {
        step > 0 && step % self.every_steps == 0 && self.last.as_ref().is_none_or(|l| l.0 != step)
    }

    /// Writes the checkpoint of `sim` now (after the outputs of this step), unless the last one
    /// is of this step; returns its path.
    pub fn write(&mut self, sim: &Simulation, output: &mut Output) -> std::io::Result<PathBuf> {
        if let Some((step, path)) = &self.last {
            if *step == sim.step {
                return Ok(path.clone());
            }
        }
        let c = Checkpoint {
            talus_version: env!("CARGO_PKG_VERSION").to_string(),
            scene: self.scene.clone(),
            state: sim.state(),
            output: output.position()?,
        };
        talus_io::output::named(std::fs::create_dir_all(&self.dir), &self.dir)?;
        let path = self.dir.join(checkpoint::file_name(sim.step));
        checkpoint::write(&path, &c)?;
        self.last = Some((sim.step, path.clone()));
        Ok(path)
    }

    /// The last checkpoint written by this run.
    pub fn last_written(&self, resumed: Option<&Path>) -> Option<&Path> {
        self.last
            .as_ref()
            .map(|l| l.1.as_path())
            .filter(|p| resumed.is_none_or(|r| r != *p))
    }
}

/// Reads the checkpoint at `path` and checks that the run `ls`, `b` can continue from it: the
/// format, the time step, the scene, a stable state, a step within the run. Prints the error
/// and returns exit code 2 when not.
pub fn open(path: &Path, ls: &LoadedScene, b: &Built) -> Result<Checkpoint, u8> {
    let refuse = |msg: String, fix: String| {
        errln!("error: {}: {msg}\n  fix: {fix}", path.display());
        Err(2)
    };
    let c = match checkpoint::read(path) {
        Ok(c) => c,
        Err(e) => {
            errln!("error: {e}");
            return Err(2);
        }
    };
    let st = &c.state;
    let dt = ls.scene.simulation.dt;
    if st.dt.to_bits() != dt.to_bits() {
        return refuse(
            format!("the checkpoint was made with dt = {:e} s, the scene has dt = {dt:e} s", st.dt),
            format!(
                "resume with the time step it was made with (--set simulation.dt={:e}), or run the scene from its start",
                st.dt
            ),
        );
    }
    if let Some(d) = checkpoint::scene_difference(&checkpoint::scene_key(ls), &c.scene) {
        return refuse(
            format!("the checkpoint was made from another scene: {d}"),
            format!(
                "resume with the scene, shape and particle files and --set options it was made with (the run directory's scene.toml holds them), or run {} from its start",
                ls.path.display()
            ),
        );
    }
    if let Some(u) = &st.instability {
        return refuse(
            format!(
                "the checkpoint holds a run that became unstable at step {} (particle(s) {:?}: {})",
                u.step, u.ids, u.reason
            ),
            "run the scene from its start with a smaller simulation.dt".into(),
        );
    }
    if st.step > b.nsteps {
        return refuse(
            format!(
                "the checkpoint is at step {}, beyond the {} steps of the scene (end_time = {} s)",
                st.step, b.nsteps, ls.scene.simulation.end_time
            ),
            format!(
                "give a later end time, e.g. --set simulation.end_time={}",
                st.step as f64 * dt
            ),
        );
    }
    Ok(c)
}

/// Whether `out_dir` is the run directory `checkpoint` lies in (`OUT/checkpoints/FILE`): the
/// resumed run then continues that directory's files.
pub fn continues_in_place(out_dir: &Path, checkpoint: &Path) -> bool {
    let run_dir = checkpoint
        .parent()
        .filter(|p| p.file_name().is_some_and(|n| n == checkpoint::DIR))
        .and_then(Path::parent);
    run_dir.is_some_and(|d| {
        let d = if d.as_os_str().is_empty() { Path::new(".") } else { d };
        rundir::resolve(d) == rundir::resolve(out_dir)
    })
}
