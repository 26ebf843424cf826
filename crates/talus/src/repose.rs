//! `talus repose`: heap metrics (validation.md) of one or more end states, and a profile plot.

use crate::plot::{plot_profiles, ProfileSeries};
use std::path::{Path, PathBuf};
use talus_core::analysis::repose::repose_metrics;
use talus_io::state::read_heap;

pub fn repose(
    inputs: &[PathBuf],
    ax: usize,
    base_radius: Option<f64>,
    json: bool,
    plot: Option<&Path>,
    labels: &[String],
) -> u8 {
    if let Err(c) = check_options(inputs, base_radius, plot, labels) {
        return c;
    }
    let mut series = Vec::new();
    let mut json_out = Vec::new();
    for (k, input) in inputs.iter().enumerate() {
        let parts = match read_heap(input) {
            Ok((p, warnings)) => {
                for w in warnings {
                    errln!("warning: {w}");
                }
                p
            }
            Err(e) => {
                errln!("error: {e}");
                return 2;
            }
        };
        let m = match repose_metrics(&parts, ax, base_radius) {
            Ok(m) => m,
            Err(e) => {
                errln!(
                    "error: {}: {e}\n  fix: the state must hold a heap of free particles above y = 0",
                    input.display()
                );
                return 2;
            }
        };
        let fmt_f = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "nan".into() };
        if json {
            json_out.push(serde_json::json!({
                "input": input.display().to_string(),
                "repose_angle_deg": m.repose_angle_deg,
                "height": m.height,
                "retained": m.retained,
                "flank_angle_deg": if m.flank_angle_deg.is_finite() { serde_json::json!(m.flank_angle_deg) } else { serde_json::Value::Null },
                "base_radius": m.base_radius,
                "base_top": m.base_top,
            }));
        } else {
            let prefix = if inputs.len() > 1 {
                format!("{} ", input.display())
            } else {
                String::new()
            };
            outln!(
                "{prefix}repose_angle_deg={} height={:.4} retained={} flank_angle_deg={}",
                fmt_f(m.repose_angle_deg),
                m.height,
                m.retained,
                fmt_f(m.flank_angle_deg)
            );
        }
        let fit = m.fit.and_then(|(slope, icpt)| {
            let r0 = m.fit_bins.first()?.0;
            let r1 = m.fit_bins.last()?.0;
            Some((r0, slope * r0 + icpt, r1, slope * r1 + icpt))
        });
        series.push(ProfileSeries {
            label: labels.get(k).cloned().unwrap_or_else(|| input.display().to_string()),
            points: m.profile.clone(),
            fit,
            angle_deg: m.repose_angle_deg,
            flank_deg: m.flank_angle_deg,
            cone: Some((0.0, m.height, m.base_radius, m.base_top)),
        });
    }
    if json {
        let v = if json_out.len() == 1 {
            json_out.remove(0)
        } else {
            serde_json::Value::Array(json_out)
        };
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    if let Some(p) = plot {
        if let Err(e) = plot_profiles(
            p,
            &series,
            "Heap profiles: bin tops, fixed-base cone (thin) and flank fit (thick)",
        ) {
            errln!("error: {e}\n  fix: choose a writable --plot path on a disk with free space");
            return 2;
        }
    }
    0
}

/// The options' own checks (a positive base radius, one label per input, a plot path that is
/// not an input); the exit code on failure.
fn check_options(
    inputs: &[PathBuf],
    base_radius: Option<f64>,
    plot: Option<&Path>,
    labels: &[String],
) -> Result<(), u8> {
    if let Some(r) = base_radius {
        if !(r > 0.0 && r.is_finite()) {
            errln!("error: --base-radius {r}: must be a positive length\n  fix: give the base radius in m, e.g. --base-radius 0.3");
            return Err(2);
        }
    }
    if !labels.is_empty() && labels.len() != inputs.len() {
        errln!(
            "error: --label given {} times for {} inputs\n  fix: give one label per input, or none",
            labels.len(),
            inputs.len()
        );
        return Err(2);
    }
    if let Some(p) = plot {
        for input in inputs {
            let file = if input.is_dir() {
                input.join("final.csv")
            } else {
                input.clone()
            };
            if p.exists() && talus_io::rundir::same_file(p, &file) {
                errln!(
                    "error: --plot {}: is the input {}; the plot would write over it\n  fix: choose another --plot path, e.g. heap.png",
                    p.display(),
                    file.display()
                );
                return Err(2);
            }
        }
    }
    Ok(())
}
