//! The rules of a run's output directory (interface.md "Output directory"): it holds the files
//! of one run only, and a run never writes over one of its inputs.
//!
//! * A directory that `talus run` writes to is marked by [`MARKER`], written before anything
//!   else. A directory counts as a Talus run directory when it holds the marker, or a
//!   `summary.json` that Talus wrote (runs of versions before the marker).
//! * Reusing a run directory first removes every file a run writes there ([`RUN_FILES`], and
//!   the files Talus writes in [`RUN_DIRS`]), so no file of the previous run survives beside
//!   the new ones; [`Prepared::cleared`] lists them for the message on stderr.
//! * A directory that is not a run directory but holds a file a run would write is refused:
//!   Talus does not overwrite files it did not write.
//! * A run whose output would write over one of its inputs (the scene file, a particle CSV,
//!   an STL file: e.g. `--out .` next to `scene.toml`, or `--out stage1` reading
//!   `stage1/final.csv`) is refused.
//! * A run resumed from a checkpoint in the directory's own `checkpoints/` continues it
//!   ([`prepare_continue`]): only the files written after the checkpoint are removed. Paths are compared after resolving symbolic links, `.`
//!   and `..` (and, on Unix, by device and inode, which also catches hard links).

use crate::error::InputError;
use std::path::{Component, Path, PathBuf};

/// The file that marks a Talus run directory.
pub const MARKER: &str = ".talus-run";

/// Files a run writes at the top of its directory (`*.tmp`: written, then renamed into place).
pub const RUN_FILES: [&str; 9] = [
    MARKER,
    "summary.json",
    "summary.json.tmp",
    "final.csv",
    "final.csv.tmp",
    "stats.csv",
    "trace.csv",
    "walls.csv",
    "scene.toml",
];

/// Directories a run writes: `vtk/` (the VTK series) and `checkpoints/`.
pub const RUN_DIRS: [&str; 2] = ["vtk", "checkpoints"];

/// An output directory made ready for a run.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The directory (as given).
    pub dir: PathBuf,
    /// Files and directories of a previous run that were removed (relative to `dir`), empty
    /// for a new or empty directory.
    pub cleared: Vec<String>,
    /// Files inside the run's subdirectories that Talus did not write and left in place.
    pub kept: Vec<String>,
}

/// Whether `name`, a file inside one of [`RUN_DIRS`], is one that Talus writes there.
fn is_run_subfile(dir: &str, name: &str) -> bool {
    let base = name.strip_suffix(".tmp").unwrap_or(name);
    match dir {
        "vtk" => {
            base == "particles.pvd"
                || base == "walls.vtp"
                || numbered_in(base, "particles_", ".vtu")
                || numbered_in(base, "bodies_", ".vtp")
                || numbered_in(base, "walls_", ".vtp")
        }
        "checkpoints" => numbered_in(base, "step-", ".ckpt"),
        _ => false,
    }
}

fn numbered_in(name: &str, prefix: &str, ext: &str) -> bool {
    name.strip_prefix(prefix)
        .and_then(|r| r.strip_suffix(ext))
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// `path` made absolute, with symbolic links, `.` and `..` resolved as far as it exists (the
/// part that does not exist yet is normalised lexically).
pub fn resolve(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    // the longest existing ancestor, canonicalised, then the rest
    let comps: Vec<Component> = abs.components().collect();
    for k in (0..comps.len()).rev() {
        let head: PathBuf = comps[..k].iter().collect();
        if let Ok(mut p) = std::fs::canonicalize(&head) {
            for c in &comps[k..] {
                match c {
                    Component::ParentDir => {
                        p.pop();
                    }
                    Component::CurDir => {}
                    other => p.push(other.as_os_str()),
                }
            }
            return p;
        }
    }
    abs
}

/// Whether `a` and `b` are the same file: the same resolved path, or (Unix) the same device
/// and inode.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if resolve(a) == resolve(b) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// Whether the `summary.json` at `path` was written by Talus.
fn is_talus_summary(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("version").is_some() && v.get("status").is_some() && v.get("steps").is_some())
}

/// Whether `dir` is a Talus run directory (it holds the marker or a Talus `summary.json`).
pub fn is_run_dir(dir: &Path) -> bool {
    dir.join(MARKER).is_file() || is_talus_summary(&dir.join("summary.json"))
}

/// The entries of `dir` that a run writes: (name relative to `dir`, path).
fn run_entries(dir: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for f in RUN_FILES {
        let p = dir.join(f);
        if p.symlink_metadata().is_ok() {
            out.push((f.to_string(), p));
        }
    }
    for d in RUN_DIRS {
        let p = dir.join(d);
        if p.is_dir() && p.symlink_metadata().is_ok_and(|m| !m.file_type().is_symlink()) {
            let mut names: Vec<String> = std::fs::read_dir(&p)
                .into_iter()
                .flatten()
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| is_run_subfile(d, n))
                .collect();
            names.sort();
            for n in names {
                out.push((format!("{d}/{n}"), p.join(&n)));
            }
        } else if p.symlink_metadata().is_ok() {
            // a file (or a link) where the run puts a directory
            out.push((d.to_string(), p));
        }
    }
    out
}

/// The paths a run in `dir` writes, whether they exist or not (for comparing with inputs).
fn written_paths(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = RUN_FILES.iter().map(|f| dir.join(f)).collect();
    v.extend(RUN_DIRS.iter().map(|d| dir.join(d)));
    v
}

/// Checks that a run writing `dir` would not write over `inputs` (the files it reads), clears
/// the files of a previous run, creates the directory and writes the marker. `option` names
/// where the directory came from in messages (`--out` or `output.dir`).
pub fn prepare(dir: &Path, inputs: &[PathBuf], option: &str) -> Result<Prepared, InputError> {
    let fix = fix_for(option);
    check_inputs(dir, inputs, option)?;
    let mut prepared = Prepared {
        dir: dir.to_path_buf(),
        cleared: Vec::new(),
        kept: Vec::new(),
    };
    if dir.is_dir() {
        let entries = run_entries(dir);
        if !entries.is_empty() {
            if !is_run_dir(dir) {
                let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).take(8).collect();
                return Err(InputError::new(
                    dir,
                    "",
                    format!(
                        "not a Talus run directory (no {MARKER} and no summary.json from Talus), but it holds {}{} that a run would overwrite",
                        names.join(", "),
                        if entries.len() > names.len() { ", ..." } else { "" }
                    ),
                    format!("{fix}, or move those files away"),
                ));
            }
            check_not_running(dir, &fix)?;
            for (name, p) in &entries {
                remove(p, &fix)?;
                if name != MARKER {
                    prepared.cleared.push(name.clone());
                }
            }
            for d in RUN_DIRS {
                let p = dir.join(d);
                if p.is_dir() && std::fs::remove_dir(&p).is_err() {
                    let left: Vec<String> = std::fs::read_dir(&p)
                        .into_iter()
                        .flatten()
                        .flatten()
                        .map(|e| format!("{d}/{}", e.file_name().to_string_lossy()))
                        .collect();
                    prepared.kept.extend(left);
                }
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| io_refusal(dir, &e, &fix))?;
    write_marker(dir, &fix)?;
    Ok(prepared)
}

/// Makes the run directory `dir`, which holds the run that wrote `checkpoint` (in its
/// `checkpoints/`, at `step`, with `snapshots` VTK snapshots written), ready to continue that
/// run: the files written after the checkpoint are removed (later checkpoints, VTK snapshots
/// from index `snapshots` on, `final.csv`), the rest stays for the continued run to extend.
/// The checks of [`prepare`] apply: inputs are never written over, a directory that another
/// run writes now is refused.
pub fn prepare_continue(
    dir: &Path,
    inputs: &[PathBuf],
    option: &str,
    checkpoint: &Path,
    step: u64,
    snapshots: u64,
) -> Result<Prepared, InputError> {
    let fix = fix_for(option);
    check_inputs(dir, inputs, option)?;
    if !is_run_dir(dir) {
        return Err(InputError::new(
            dir,
            "",
            format!("not a Talus run directory (no {MARKER} and no summary.json from Talus)"),
            format!("{fix}: the resumed run then writes the files from the checkpoint on"),
        ));
    }
    check_not_running(dir, &fix)?;
    let index = |name: &str, prefix: &str, ext: &str| -> Option<u64> {
        name.strip_prefix(prefix)?.strip_suffix(ext)?.parse().ok()
    };
    let mut prepared = Prepared {
        dir: dir.to_path_buf(),
        cleared: Vec::new(),
        kept: Vec::new(),
    };
    for (name, p) in run_entries(dir) {
        let after = match name.split_once('/') {
            Some(("checkpoints", f)) => f.ends_with(".tmp") || index(f, "step-", ".ckpt").is_some_and(|k| k > step),
            Some(("vtk", f)) => {
                f.ends_with(".tmp")
                    || index(f, "particles_", ".vtu")
                        .or(index(f, "bodies_", ".vtp"))
                        .or(index(f, "walls_", ".vtp"))
                        .is_some_and(|k| k >= snapshots)
            }
            _ => ["final.csv", "final.csv.tmp", "summary.json.tmp"].contains(&name.as_str()),
        };
        if after && !same_file(&p, checkpoint) {
            remove(&p, &fix)?;
            prepared.cleared.push(name);
        }
    }
    write_marker(dir, &fix)?;
    Ok(prepared)
}

fn fix_for(option: &str) -> String {
    format!("choose another {option} directory (a run writes final.csv, summary.json, stats.csv, trace.csv, scene.toml and vtk/ there)")
}

fn remove(p: &Path, fix: &str) -> Result<(), InputError> {
    let meta = p.symlink_metadata().map_err(|e| io_refusal(p, &e, fix))?;
    let r = if meta.is_dir() {
        std::fs::remove_dir_all(p)
    } else {
        std::fs::remove_file(p)
    };
    r.map_err(|e| io_refusal(p, &e, fix))
}

fn check_not_running(dir: &Path, fix: &str) -> Result<(), InputError> {
    match running_talus(dir) {
        Some(pid) => Err(InputError::new(
            dir,
            "",
            format!("another talus run (process {pid}) is writing to this directory now"),
            format!("wait for it to finish (or stop it with Ctrl-C or kill -INT {pid}), or {fix}"),
        )),
        None => Ok(()),
    }
}

/// Refuses a directory that is a file, or where the run would write over one of `inputs`.
fn check_inputs(dir: &Path, inputs: &[PathBuf], option: &str) -> Result<(), InputError> {
    let fix = fix_for(option);
    let refuse = |msg: String| Err(InputError::new(dir, "", msg, fix.clone()));
    if dir.exists() && !dir.is_dir() {
        return refuse(format!("the {option} path is a file, not a directory"));
    }
    let rdir = resolve(dir);
    // inputs inside the directory under a name the run writes, or the same file as one
    for input in inputs {
        let rin = resolve(input);
        for w in written_paths(dir) {
            let rw = resolve(&w);
            let inside = rin == rw || rin.starts_with(&rw) || same_file(&rin, &w);
            if inside {
                let name = w.strip_prefix(dir).unwrap_or(&w).display().to_string();
                return refuse(format!(
                    "the run would write over its input {} (the output directory {} resolves to {}, where the run writes {name})",
                    input.display(),
                    dir.display(),
                    rdir.display()
                ));
            }
        }
    }
    Ok(())
}

/// Writes the marker that makes `dir` a run directory of this process.
fn write_marker(dir: &Path, fix: &str) -> Result<(), InputError> {
    let marker = dir.join(MARKER);
    std::fs::write(
        &marker,
        format!(
            "This directory holds the output of one `talus run` (talus {}).\n\
             pid = {}\n\
             A new run into it first removes the files the previous run wrote here:\n{}\n",
            env!("CARGO_PKG_VERSION"),
            std::process::id(),
            RUN_FILES
                .iter()
                .chain(RUN_DIRS.iter())
                .map(|f| format!("  {f}"))
                .collect::<Vec<_>>()
                .join("\n")
        ),
    )
    .map_err(|e| io_refusal(&marker, &e, fix))
}

/// The process id of a talus run that is writing to `dir` now: its `summary.json` says
/// `running` and the process named in the marker is alive and is talus (Linux: /proc).
fn running_talus(dir: &Path) -> Option<u32> {
    let summary = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&summary).ok()?;
    if v.get("status")?.as_str()? != "running" {
        return None;
    }
    let marker = std::fs::read_to_string(dir.join(MARKER)).ok()?;
    let pid: u32 = marker
        .lines()
        .find_map(|l| l.strip_prefix("pid = "))
        .and_then(|p| p.trim().parse().ok())?;
    if pid == std::process::id() {
        return None;
    }
    let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
    String::from_utf8_lossy(&cmdline).contains("talus").then_some(pid)
}

fn io_refusal(path: &Path, e: &std::io::Error, fix: &str) -> InputError {
    InputError::new(path, "", format!("cannot write: {e}"), fix.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("talus-rundir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn new_directory_is_created_and_marked() {
        let d = tmp("new");
        let out = d.join("a/b/../c");
        let p = prepare(&out, &[], "--out").unwrap();
        assert!(p.cleared.is_empty());
        assert!(d.join("a/c").join(MARKER).is_file());
        assert_eq!(resolve(&out), resolve(&d.join("a/c")));
    }

    #[test]
    fn previous_run_is_cleared_but_other_files_are_kept() {
        let d = tmp("reuse");
        prepare(&d, &[], "--out").unwrap();
        for f in [
            "final.csv",
            "trace.csv",
            "vtk/particles_000003.vtu",
            "vtk/particles.pvd",
            "vtk/mine.txt",
        ] {
            std::fs::create_dir_all(d.join(f).parent().unwrap()).unwrap();
            std::fs::write(d.join(f), "x").unwrap();
        }
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let p = prepare(&d, &[], "--out").unwrap();
        assert!(p.cleared.contains(&"final.csv".to_string()), "{p:?}");
        assert!(p.cleared.contains(&"vtk/particles_000003.vtu".to_string()), "{p:?}");
        assert_eq!(p.kept, vec!["vtk/mine.txt".to_string()]);
        assert!(!d.join("final.csv").exists() && !d.join("trace.csv").exists());
        assert!(d.join("notes.txt").exists() && d.join("vtk/mine.txt").exists());
        assert!(d.join(MARKER).exists());
    }

    #[test]
    fn foreign_directory_with_run_files_is_refused() {
        let d = tmp("foreign");
        std::fs::write(d.join("final.csv"), "id,x,y,z\n").unwrap();
        let e = prepare(&d, &[], "--out").unwrap_err();
        assert!(
            e.message.contains("not a Talus run directory") && e.message.contains("final.csv"),
            "{e}"
        );
        assert!(e.hint.contains("--out"), "{e}");
        assert!(d.join("final.csv").exists());
        // a summary.json written by an older Talus makes it a run directory
        std::fs::write(
            d.join("summary.json"),
            r#"{"status":"completed","steps":3,"version":"0.1.0"}"#,
        )
        .unwrap();
        prepare(&d, &[], "--out").unwrap();
        assert!(!d.join("final.csv").exists());
    }

    #[test]
    fn inputs_are_never_written_over() {
        let d = tmp("inputs");
        let scene = d.join("scene.toml");
        std::fs::write(&scene, "x").unwrap();
        let e = prepare(&d.join("."), std::slice::from_ref(&scene), "--out").unwrap_err();
        assert!(
            e.message.contains("write over its input") && e.message.contains("scene.toml"),
            "{e}"
        );
        // stage1/final.csv as the input of a run into stage1 (a run directory)
        let stage = d.join("stage1");
        prepare(&stage, &[], "--out").unwrap();
        std::fs::write(stage.join("final.csv"), "x").unwrap();
        let input = d.join("stage1/../stage1/final.csv");
        let e = prepare(&stage, &[input], "--out").unwrap_err();
        assert!(e.message.contains("final.csv"), "{e}");
        assert!(stage.join("final.csv").exists());
        // a symbolic link to the directory, and a hard link to the input
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&stage, d.join("link")).unwrap();
            assert!(prepare(&d.join("link"), &[stage.join("final.csv")], "--out").is_err());
            let other = d.join("other");
            prepare(&other, &[], "--out").unwrap();
            std::fs::hard_link(stage.join("final.csv"), other.join("final.csv")).unwrap();
            assert!(prepare(&other, &[stage.join("final.csv")], "--out").is_err());
        }
        // an input next to the outputs under another name is fine
        std::fs::write(stage.join("p.csv"), "x").unwrap();
        prepare(&stage, &[stage.join("p.csv")], "--out").unwrap();
        assert!(stage.join("p.csv").exists());
    }

    #[test]
    fn a_file_is_not_a_directory() {
        let d = tmp("file");
        std::fs::write(d.join("f"), "x").unwrap();
        let e = prepare(&d.join("f"), &[], "--out").unwrap_err();
        assert!(e.message.contains("not a directory"), "{e}");
    }
}
