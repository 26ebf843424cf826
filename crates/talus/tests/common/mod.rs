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
    box_stl(a, a, a, &[], false)
}

/// An ASCII STL of the box [0,a]×[0,b]×[0,c] (`talus_core::mesh::primitives::cuboid`), outward
/// triangles, or inward with `flip`; `drop` leaves out triangles by index.
pub fn box_stl(a: f64, b: f64, c: f64, drop: &[usize], flip: bool) -> String {
    let mut m = talus_core::mesh::primitives::cuboid(a, b, c);
    m.triangles = m
        .triangles
        .iter()
        .enumerate()
        .filter(|(n, _)| !drop.contains(n))
        .map(|(_, t)| if flip { [t[0], t[2], t[1]] } else { *t })
        .collect();
    mesh_stl(&m)
}

/// An ASCII STL of a triangle mesh as it is.
pub fn mesh_stl(m: &talus_core::mesh::TriMesh) -> String {
    let mut out = String::from("solid box\n");
    for t in &m.triangles {
        out += "facet normal 0 0 0\nouter loop\n";
        for k in t {
            let p = m.vertices[*k as usize];
            out += &format!("vertex {} {} {}\n", p.x, p.y, p.z);
        }
        out += "endloop\nendfacet\n";
    }
    out + "endsolid box\n"
}
