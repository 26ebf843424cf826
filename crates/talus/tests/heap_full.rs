//! The full heap benchmark (2 s at dt = 1e-5, mu = 0, 0.3, 1.0, seeds 1–5) against LIGGGHTS's
//! seed-to-seed spread (validation.md). Long: about 10 minutes on 2 cores, so it is ignored by
//! default. Run with `cargo test --release -p talus --test heap_full -- --ignored --nocapture`.
//! `examples/repose/sweep.sh --dt 1e-5 --seeds "1 2 3 4 5"` makes the same runs and a table.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// (retained, repose angle) from `talus repose --json`.
fn metrics(path: &std::path::Path) -> (f64, f64) {
    let o = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["repose", path.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (v["retained"].as_f64().unwrap(), v["repose_angle_deg"].as_f64().unwrap())
}

fn range(v: &[f64]) -> (f64, f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi, v.iter().sum::<f64>() / v.len() as f64)
}

#[test]
#[ignore = "long validation (about 10 minutes): run with --ignored"]
fn full_heap_lands_within_the_liggghts_seed_spread() {
    let out = std::env::temp_dir().join(format!("talus-heap-full-{}", std::process::id()));
    let mut failures = Vec::new();
    for mu in ["0.0", "0.3", "1.0"] {
        let (mut tr, mut ta, mut lr, mut la) = (vec![], vec![], vec![], vec![]);
        for seed in 1..=5 {
            let run = out.join(format!("mu{mu}_s{seed}"));
            let o = Command::new(env!("CARGO_BIN_EXE_talus"))
                .args([
                    "run",
                    root().join("examples/repose/scene.toml").to_str().unwrap(),
                    "--quiet",
                    "--out",
                ])
                .arg(&run)
                .args(["--set", "simulation.dt=1e-5", "--set", "output.vtk=false"])
                .args(["--set", &format!("interactions.default.friction={mu}")])
                .args(["--set", &format!("particles.heap.file=heap_s{seed}.csv")])
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let (r, a) = metrics(&run);
            tr.push(r);
            ta.push(a);
            let reference = root().join(format!(
                "validation/liggghts/heap/final/final_heap_mu{mu}_s{seed}_dt1e-5.txt"
            ));
            let (r, a) = metrics(&reference);
            lr.push(r);
            la.push(a);
        }
        let (t_r, t_a, l_r, l_a) = (range(&tr), range(&ta), range(&lr), range(&la));
        println!(
            "mu {mu}: retained Talus {:.0}-{:.0} (mean {:.1}), LIGGGHTS {:.0}-{:.0} (mean {:.1}); \
             repose angle Talus {:.2}-{:.2} (mean {:.2}), LIGGGHTS {:.2}-{:.2} (mean {:.2})",
            t_r.0, t_r.1, t_r.2, l_r.0, l_r.1, l_r.2, t_a.0, t_a.1, t_a.2, l_a.0, l_a.1, l_a.2
        );
        if !(l_r.0 <= t_r.2 && t_r.2 <= l_r.1) {
            failures.push(format!(
                "mu {mu}: mean retained {:.1} outside LIGGGHTS {:.0}-{:.0}",
                t_r.2, l_r.0, l_r.1
            ));
        }
        if !(l_a.0 <= t_a.2 && t_a.2 <= l_a.1) {
            failures.push(format!(
                "mu {mu}: mean angle {:.2} outside LIGGGHTS {:.2}-{:.2}",
                t_a.2, l_a.0, l_a.1
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(failures.is_empty(), "{failures:#?}");
}
