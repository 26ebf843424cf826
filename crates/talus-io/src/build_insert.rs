//! The inserters' keys mapped onto the core (docs/scene.md): shape mixtures and size
//! distributions (`talus_core::dist`) for pack and stream groups, and streams
//! (`talus_core::insert`). Value checks that need the scene (sizes, rates, the inlet) are the
//! core's; this names what the file got wrong in its own terms.

use crate::error::InputError;
use crate::scene::{GroupSec, InletSec, LoadedScene, ScaleSec, ShapeSel, SizeSec};
use crate::scene_insert::{BasisSec, DistSec};
use talus_core::builder::SceneBuilder;
use talus_core::dist::{Basis, Draw, Scale, SizeDist, Sizes};
use talus_core::insert::{Amount, Inlet, StreamSpec};
use talus_core::Vec3;

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::from_array(a)
}

/// What a group draws each particle's shape and size from: `shape`, `diameter` and `scale`.
pub(crate) struct DrawKeys<'a> {
    pub shape: &'a ShapeSel,
    pub diameter: Option<&'a SizeSec>,
    pub scale: Option<&'a ScaleSec>,
}

/// The shapes and sizes group `group` draws from; `None` (with errors) when a name or the
/// distribution's form is wrong. Values are checked by the builder.
pub(crate) fn draw(
    ls: &LoadedScene,
    b: &SceneBuilder,
    group: &str,
    keys: DrawKeys,
    errs: &mut Vec<InputError>,
) -> Option<Draw> {
    let shape = keys.shape;
    let key = format!("particles.{group}.shape");
    let mut shapes = Vec::new();
    if let ShapeSel::Mix(m) = shape {
        if m.names.len() != m.weights.len() || m.names.is_empty() {
            errs.push(InputError::new(
                &ls.path,
                &key,
                format!("{} names and {} weights", m.names.len(), m.weights.len()),
                "give one weight per shape name, e.g. shape = { names = [\"ball\", \"big\"], weights = [0.7, 0.3] }",
            ));
            return None;
        }
    }
    let mut ok = true;
    for (name, w) in shape.entries() {
        match b.shape_names().iter().position(|n| n == name) {
            Some(k) => shapes.push((k as u32, w)),
            None => {
                ok = false;
                errs.push(InputError::new(
                    &ls.path,
                    &key,
                    format!("unknown shape '{name}'"),
                    format!("define [shapes.{name}] or use one of: {}", b.shape_names().join(", ")),
                ));
            }
        }
    }
    let diameter = match keys.diameter {
        None => None,
        Some(d) => Some(sizes(ls, &format!("particles.{group}.diameter"), d, errs)?),
    };
    let scale = match keys.scale {
        None => None,
        Some(s) => Some(Scale::new(sizes(ls, &format!("particles.{group}.scale"), &s.0, errs)?)),
    };
    ok.then_some(Draw {
        shapes,
        diameter,
        scale,
    })
}

/// A `diameter` value as a size distribution: exactly one kind, `weights` only with `values`.
fn sizes(ls: &LoadedScene, key: &str, s: &SizeSec, errs: &mut Vec<InputError>) -> Option<Sizes> {
    let d = match s {
        SizeSec::Fixed(d) => return Some(Sizes::number(SizeDist::Fixed(*d))),
        SizeSec::Dist(d) => d,
    };
    let DistSec {
        uniform,
        normal,
        lognormal,
        values,
        weights,
        basis,
    } = d;
    let kinds = [
        uniform.is_some(),
        normal.is_some(),
        lognormal.is_some(),
        values.is_some(),
    ];
    let mut bad = |m: String, fix: &str| {
        errs.push(InputError::new(&ls.path, key, m, fix));
        None
    };
    if kinds.iter().filter(|k| **k).count() != 1 {
        let fix = if key.ends_with(".scale") {
            "e.g. scale = { uniform = [0.8, 1.25] }, { normal = { mean = 1.0, std = 0.1 } }, \
             { lognormal = { median = 1.0, sigma = 0.2 } } or { values = [0.8, 1.25], weights = [0.5, 0.5] }"
        } else {
            "e.g. diameter = { uniform = [0.004, 0.006] }, { normal = { mean = 0.005, std = 0.0005 } }, \
             { lognormal = { median = 0.005, sigma = 0.2 } } or { values = [0.004, 0.006], weights = [0.5, 0.5] }"
        };
        return bad(
            "a distribution is one of uniform, normal, lognormal or values".into(),
            fix,
        );
    }
    if weights.is_some() && values.is_none() {
        return bad(
            "weights go with values (a discrete distribution)".into(),
            "remove weights, or give values = [d1, d2, ...] with them",
        );
    }
    let dist = if let Some([a, b]) = uniform {
        SizeDist::Uniform { lo: *a, hi: *b }
    } else if let Some(n) = normal {
        SizeDist::Normal {
            mean: n.mean,
            std: n.std,
        }
    } else if let Some(l) = lognormal {
        SizeDist::LogNormal {
            median: l.median,
            sigma: l.sigma,
        }
    } else {
        let v = values.clone().unwrap_or_default();
        let w = weights.clone().unwrap_or_else(|| vec![1.0; v.len()]);
        SizeDist::Discrete { values: v, weights: w }
    };
    let basis = match basis {
        Some(BasisSec::Mass) => Basis::Mass,
        _ => Basis::Number,
    };
    Some(Sizes { dist, basis })
}

/// A `kind = "stream"` group.
pub(crate) fn stream(ls: &LoadedScene, b: &mut SceneBuilder, group: &str, g: &GroupSec, errs: &mut Vec<InputError>) {
    let GroupSec::Stream {
        inlet,
        rate,
        mass_flow,
        shape,
        diameter,
        scale,
        material,
        velocity,
        start,
        stop,
        every,
        seed,
        random_orientation,
    } = g
    else {
        return;
    };
    let key = |k: &str| format!("particles.{group}.{k}");
    let amount = match (rate, mass_flow) {
        (Some(r), None) => Some(Amount::Rate(*r)),
        (None, Some(q)) => Some(Amount::MassFlow(*q)),
        _ => {
            errs.push(InputError::new(
                &ls.path,
                key("rate"),
                "a stream needs either rate (particles/s) or mass_flow (kg/s), not both",
                "give e.g. rate = 500.0 or mass_flow = 0.2",
            ));
            None
        }
    };
    let mat = b.material_index(material);
    if mat.is_none() {
        errs.push(InputError::new(
            &ls.path,
            key("material"),
            format!("unknown material '{material}'"),
            format!(
                "define [materials.{material}] or use one of: {}",
                b.material_names().join(", ")
            ),
        ));
    }
    let keys = DrawKeys {
        shape,
        diameter: diameter.as_ref(),
        scale: scale.as_ref(),
    };
    let draw = draw(ls, b, group, keys, errs);
    let (Some(amount), Some(material), Some(draw)) = (amount, mat, draw) else {
        return;
    };
    let inlet = match *inlet {
        InletSec::Rectangle {
            center,
            normal,
            size,
            along,
        } => {
            let n = v3(normal);
            let along = along
                .map(v3)
                .unwrap_or(if n.x.abs() > 0.9 * n.length() { Vec3::Z } else { Vec3::X });
            Inlet::Rectangle {
                center: v3(center),
                normal: n,
                size,
                along,
            }
        }
        InletSec::Disc { center, normal, radius } => Inlet::Disc {
            center: v3(center),
            normal: v3(normal),
            radius,
        },
        InletSec::Box { min, max } => Inlet::Box {
            min: v3(min),
            max: v3(max),
        },
    };
    b.stream(
        group,
        StreamSpec {
            inlet,
            amount,
            draw,
            material,
            velocity: v3(*velocity),
            start: *start,
            stop: stop.unwrap_or(f64::INFINITY),
            every: *every,
            seed: *seed,
            random_orientation: *random_orientation,
        },
    );
}

/// `summary.json` `streams`: per stream group, what it was asked for and what it inserted.
pub(crate) fn streams_json(sim: &talus_core::Simulation, names: &[String]) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = sim
        .stream_reports()
        .iter()
        .enumerate()
        .map(|(k, r)| {
            serde_json::json!({
                "name": names.get(k).cloned().unwrap_or_default(),
                "unit": if r.by_mass { "kg" } else { "particles" },
                "insertions": r.batches,
                "requested": r.requested,
                "inserted": r.inserted,
                "inserted_mass": r.inserted_mass,
                "blocked_insertions": r.blocked,
                "dropped": r.dropped,
            })
        })
        .collect();
    serde_json::Value::Array(rows)
}
