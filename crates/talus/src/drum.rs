//! `talus drum`: the dynamic angle of repose of a rotating drum (talus_core::analysis::drum),
//! averaged over a run's steady-state snapshots, its spread, the Froude number and the flow
//! regime, and a profile plot.

use crate::plot::{plot_profiles_with, ProfileSeries};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use talus_core::analysis::drum::{free_surface, regime, Drum};
use talus_core::Vec3;
use talus_io::scene::{LoadedScene, WallSec};

/// The drum of a scene: its one rotating wall mesh (axis, ω) and its radius (the farthest corner
/// from the axis), and gravity.
fn drum_of(ls: &LoadedScene) -> Result<(Drum, f64), String> {
    let mut found = Vec::new();
    for (name, w) in &ls.scene.walls {
        let (motion, mesh) = match w {
            WallSec::Mesh {
                motion, file, scale, ..
            } => (motion, Some((file, *scale))),
            WallSec::Plane { motion, .. } => (motion, None),
        };
        if let Some(r) = motion.as_ref().and_then(|m| m.rotate.as_ref()) {
            found.push((name.clone(), r.clone(), mesh));
        }
    }
    let (name, rot, mesh) = match found.len() {
        1 => found.remove(0),
        0 => {
            return Err("the scene has no rotating wall (a drum is a wall mesh with motion = { rotate = ... })".into())
        }
        n => return Err(format!("the scene has {n} rotating walls; a drum has one")),
    };
    let Some((file, scale)) = mesh else {
        return Err(format!("the rotating wall '{name}' is a plane, not a drum"));
    };
    let axis = Vec3::from_array(rot.axis).normalize_or_zero();
    let origin = Vec3::from_array(rot.origin);
    if axis == Vec3::ZERO {
        return Err(format!("wall '{name}': the rotation axis is zero"));
    }
    let omega = match (rot.omega, rot.period) {
        (Some(w), _) => w,
        (None, Some(t)) => std::f64::consts::TAU / t,
        (None, None) => return Err(format!("wall '{name}': the rotation has neither omega nor period")),
    };
    let (mesh, _) = talus_io::stl::read_wall_mesh(&ls.resolve(file), scale, &format!("walls.{name}.scale"))
        .map_err(|e| e.to_string())?;
    let radius = mesh
        .vertices
        .iter()
        .map(|v| (*v - origin).reject_from_normalized(axis).length())
        .fold(0.0, f64::max);
    let g = Vec3::from_array(ls.scene.simulation.gravity);
    Ok((
        Drum {
            origin,
            axis,
            radius,
            gravity: g,
        },
        omega,
    ))
}

/// The snapshots to analyse: (time, positions, radii). A run directory gives its VTK series
/// from time `from` on (default: its second half); files (particle CSVs, LIGGGHTS dumps) are
/// taken as they are, time unknown (NaN).
type Snapshot = (f64, Vec<Vec3>, Vec<f64>);

fn snapshots(inputs: &[PathBuf], from: Option<f64>, to: Option<f64>) -> Result<Vec<Snapshot>, String> {
    if let [dir] = inputs {
        if dir.is_dir() {
            let vdir = dir.join("vtk");
            let pvd = std::fs::read_to_string(vdir.join("particles.pvd")).map_err(|e| {
                format!(
                    "{}: cannot read vtk/particles.pvd ({e}); run with [output] vtk = true",
                    dir.display()
                )
            })?;
            let entries: Vec<(f64, String)> = talus_io::vtk_read::read_pvd(&pvd)?
                .into_iter()
                .filter(|e| e.2 == 0)
                .map(|e| (e.0, e.1))
                .collect();
            let last = entries.last().map_or(0.0, |e| e.0);
            let t0 = from.unwrap_or(0.5 * last);
            let mut out = Vec::new();
            let t1 = to.unwrap_or(f64::INFINITY);
            for (t, f) in entries.into_iter().filter(|e| e.0 >= t0 && e.0 <= t1) {
                let bytes = std::fs::read(vdir.join(&f)).map_err(|e| format!("vtk/{f}: {e}"))?;
                let arrays = talus_io::vtk_read::read_f64_arrays(&bytes).map_err(|e| format!("vtk/{f}: {e}"))?;
                let get = |n: &str| arrays.iter().find(|a| a.0 == n).map(|a| a.2.clone());
                let (Some(p), Some(r)) = (get("Points"), get("radius")) else {
                    return Err(format!("vtk/{f}: no Points or radius array"));
                };
                let pos = p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
                out.push((t, pos, r));
            }
            if out.is_empty() {
                return Err(format!("no snapshot between t = {t0} and {t1} (the last is at {last})"));
            }
            return Ok(out);
        }
    }
    let mut out = Vec::new();
    for f in inputs {
        let (parts, _) = talus_io::state::read_heap(f).map_err(|e| e.to_string())?;
        let pos = parts.iter().map(|p| Vec3::from_array(p.pos)).collect();
        let r = parts.iter().map(|p| p.radius).collect();
        out.push((f64::NAN, pos, r));
    }
    Ok(out)
}

/// The angles and the mean profile of a set of snapshots.
struct Analysis {
    angles: Vec<(f64, f64)>,
    mean: f64,
    std: f64,
    profile: Vec<(f64, f64)>,
}

fn analyse(drum: &Drum, snaps: &[Snapshot]) -> Result<Analysis, String> {
    let mut angles = Vec::new();
    let mut columns: BTreeMap<i64, (f64, f64, usize)> = BTreeMap::new();
    for (t, pos, r) in snaps {
        let s = free_surface(drum, pos, r).map_err(|e| format!("the snapshot at t = {t}: {e}"))?;
        angles.push((*t, s.angle_deg));
        for (u, v) in s.profile {
            let c = columns.entry((u * 1e9).round() as i64).or_insert((u, 0.0, 0));
            c.1 += v;
            c.2 += 1;
        }
    }
    let n = angles.len() as f64;
    let mean = angles.iter().map(|a| a.1).sum::<f64>() / n;
    let std = if angles.len() > 1 {
        (angles.iter().map(|a| (a.1 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    let profile = columns.values().map(|c| (c.0, c.1 / c.2 as f64)).collect();
    Ok(Analysis {
        angles,
        mean,
        std,
        profile,
    })
}

fn to_json(r: &Analysis) -> serde_json::Value {
    serde_json::json!({
        "angle_deg": r.mean,
        "std_deg": r.std,
        "snapshots": r.angles.len(),
        "times": r.angles.iter().map(|a| if a.0.is_finite() { serde_json::json!(a.0) } else { serde_json::Value::Null }).collect::<Vec<_>>(),
        "angles_deg": r.angles.iter().map(|a| a.1).collect::<Vec<_>>(),
        "profile": r.profile.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
    })
}

/// The plot's series: the mean profile and the line of the mean angle through its centre.
fn series(drum: &Drum, r: &Analysis, label: String) -> ProfileSeries {
    let span = talus_core::analysis::drum::FIT_SPAN * drum.radius;
    let fit_pts: Vec<&(f64, f64)> = r.profile.iter().filter(|q| q.0.abs() <= span).collect();
    let fit = (!fit_pts.is_empty()).then(|| {
        let m = fit_pts.len() as f64;
        let (cu, cv) = fit_pts.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0 / m, a.1 + q.1 / m));
        let s = r.mean.to_radians().tan();
        (cu - span, cv - s * span, cu + span, cv + s * span)
    });
    ProfileSeries {
        label: format!("{label} ({} snapshots)", r.angles.len()),
        points: r.profile.clone(),
        fit,
        angle_deg: r.mean,
        flank_deg: f64::NAN,
        cone: None,
    }
}

/// What `talus drum` is asked.
pub struct DrumArgs<'a> {
    pub inputs: &'a [PathBuf],
    pub scene: Option<&'a Path>,
    pub from: Option<f64>,
    /// The last snapshot time to use [s].
    pub to: Option<f64>,
    pub json: bool,
    pub plot: Option<&'a Path>,
    /// Snapshots of another code (particle files) to compare with, and their label.
    pub vs: &'a [PathBuf],
    pub vs_label: &'a str,
}

pub fn drum(a: &DrumArgs) -> u8 {
    for (name, t) in [("--from", a.from), ("--to", a.to)] {
        if let Some(t) = t.filter(|t| !t.is_finite()) {
            errln!("error: {name} {t}: must be a finite time\n  fix: e.g. {name} 1.0 (s)");
            return 2;
        }
    }
    let scene_path = match (a.scene, a.inputs) {
        (Some(s), _) => s.to_path_buf(),
        (None, [dir]) if dir.is_dir() => dir.join("scene.toml"),
        _ => {
            errln!("error: the drum's geometry is not known\n  fix: give a run directory, or --scene SCENE.toml with particle files");
            return 2;
        }
    };
    let ls = match talus_io::scene::load(&scene_path, &[]) {
        Ok(l) => l,
        Err(e) => {
            errln!("error: {e}");
            return 2;
        }
    };
    let (drum, omega) = match drum_of(&ls) {
        Ok(d) => d,
        Err(e) => {
            errln!(
                "error: {}: {e}\n  fix: give the scene of a rotating drum",
                scene_path.display()
            );
            return 2;
        }
    };
    let mut results = Vec::new();
    for (inputs, from, to) in [(a.inputs, a.from, a.to), (a.vs, None, None)] {
        if inputs.is_empty() {
            continue;
        }
        match snapshots(inputs, from, to).and_then(|s| analyse(&drum, &s)) {
            Ok(r) => results.push(r),
            Err(e) => {
                errln!("error: {e}");
                return 2;
            }
        }
    }
    let fr = omega * omega * drum.radius / drum.gravity.length();
    if a.json {
        let mut v = to_json(&results[0]);
        v["radius"] = serde_json::json!(drum.radius);
        v["omega"] = serde_json::json!(omega);
        v["froude"] = serde_json::json!(fr);
        v["regime"] = serde_json::json!(regime(fr));
        if let Some(o) = results.get(1) {
            v["vs"] = to_json(o);
            v["vs"]["label"] = serde_json::json!(a.vs_label);
        }
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        for (k, r) in results.iter().enumerate() {
            let who = if k == 0 {
                String::new()
            } else {
                format!("{} ", a.vs_label)
            };
            outln!(
                "{who}dynamic_angle_deg={:.2} std_deg={:.2} snapshots={} froude={fr:.4} regime={} radius={:.4} omega={omega:.4}",
                r.mean,
                r.std,
                r.angles.len(),
                regime(fr),
                drum.radius
            );
        }
    }
    if let Some(p) = a.plot {
        let own = match a.inputs {
            [dir] if dir.is_dir() => format!("Talus, {}", dir.display()),
            _ => a.inputs[0].display().to_string(),
        };
        let mut all = vec![series(&drum, &results[0], own)];
        if let Some(o) = results.get(1) {
            all.push(series(&drum, o, a.vs_label.to_string()));
        }
        let title = "Drum: mean free surface and the line of the mean angle";
        let axes = (
            "across the drum u [m] (the bottom moves to +u)",
            "height v above the axis [m]",
        );
        if let Err(e) = plot_profiles_with(p, &all, title, axes) {
            errln!("error: {e}\n  fix: choose a writable --plot path on a disk with free space");
            return 2;
        }
    }
    0
}
