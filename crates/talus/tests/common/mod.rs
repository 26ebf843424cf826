//! Test support shared by the `talus` binary's integration tests: running the binary, scratch
//! directories, and input files built in code.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `talus` binary under test.
pub fn talus() -> Command {
    Command::new(env!("CARGO_BIN_EXE_talus"))
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty scratch directory for one test (named by process id and `name`).
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `talus ARGS` and waits for it.
pub fn run(args: &[&str]) -> Output {
    talus().args(args).output().expect("talus runs")
}

/// Runs `talus ARGS` in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    talus().current_dir(dir).args(args).output().expect("talus runs")
}

/// A command's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A run directory's `summary.json`.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// An ASCII STL of the box [0,a]^3.
pub fn cube_stl(a: f64) -> String {
    let v = |k: usize| [a * (k & 1) as f64, a * ((k >> 1) & 1) as f64, a * ((k >> 2) & 1) as f64];
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut out = String::from("solid box\n");
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            out += "facet normal 0 0 0\nouter loop\n";
            for k in t {
                let p = v(k);
                out += &format!("vertex {} {} {}\n", p[0], p[1], p[2]);
            }
            out += "endloop\nendfacet\n";
        }
    }
    out + "endsolid box\n"
}
