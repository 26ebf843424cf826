//! One validator per kind of scene part: each returns the problems it finds, with the part's
//! scene path, what is wrong and how to fix it.

use super::{BuildError, PackSpec, Settings};
use crate::material::{Interaction, Material};
use crate::pack::Region;

/// `[simulation]`, `[domain]` and `[neighbor]` values.
pub fn settings(s: &Settings) -> Vec<BuildError> {
    let mut e = Vec::new();
    if !(s.dt > 0.0 && s.dt.is_finite()) {
        e.push(BuildError::new(
            "simulation.dt",
            format!("time step {} must be positive", s.dt),
            "set dt to a positive value such as 1e-6",
        ));
    }
    if !s.gravity.is_finite() {
        e.push(BuildError::new(
            "simulation.gravity",
            "gravity must be finite",
            "give three finite numbers, e.g. [0.0, -9.81, 0.0]",
        ));
    }
    if let Some(d) = &s.domain {
        if !(d.min.is_finite() && d.max.is_finite() && d.min.cmplt(d.max).all()) {
            e.push(BuildError::new(
                "domain",
                "min must be below max on every axis",
                "give domain.min and domain.max as finite [x, y, z] with min < max",
            ));
        }
    }
    if let Some(sk) = s.skin {
        if !(sk > 0.0 && sk.is_finite()) {
            e.push(BuildError::new(
                "neighbor.skin",
                format!("skin {sk} must be positive"),
                "a skin of 10–20 % of the particle diameter is typical",
            ));
        }
    }
    e
}

/// `[materials.NAME]`.
pub fn material(m: &Material) -> Vec<BuildError> {
    let key = |k: &str| format!("materials.{}.{k}", m.name);
    let mut e = Vec::new();
    if !(m.density > 0.0 && m.density.is_finite()) {
        e.push(BuildError::new(
            key("density"),
            format!("density {} must be positive", m.density),
            "give the density in kg/m3, e.g. 2650.0",
        ));
    }
    if m.youngs_modulus.is_nan() || m.youngs_modulus <= 0.0 {
        e.push(BuildError::new(
            key("youngs_modulus"),
            format!("Young's modulus {} must be positive", m.youngs_modulus),
            "give the modulus in Pa, e.g. 5e8 (inf makes a rigid wall material)",
        ));
    }
    if !(0.0..=0.5).contains(&m.poisson_ratio) {
        e.push(BuildError::new(
            key("poisson_ratio"),
            format!("Poisson ratio {} is outside [0, 0.5]", m.poisson_ratio),
            "use a value between 0 and 0.5, e.g. 0.3",
        ));
    }
    e
}

/// `[interactions.NAME]` (`key` is `interactions.NAME`).
pub fn interaction(key: &str, c: &Interaction) -> Vec<BuildError> {
    let mut e = Vec::new();
    if !(c.restitution > 0.0 && c.restitution <= 1.0) {
        e.push(BuildError::new(
            format!("{key}.restitution"),
            format!("restitution {} is outside (0, 1]", c.restitution),
            "use a value above 0 and at most 1 (1: elastic)",
        ));
    }
    if !(c.friction >= 0.0 && c.friction.is_finite()) {
        e.push(BuildError::new(
            format!("{key}.friction"),
            format!("friction {} must be >= 0", c.friction),
            "use a finite value >= 0",
        ));
    }
    if !(c.rolling_friction >= 0.0 && c.rolling_friction.is_finite()) {
        e.push(BuildError::new(
            format!("{key}.rolling_friction"),
            format!("rolling friction {} must be >= 0", c.rolling_friction),
            "use a finite value >= 0 (0: none)",
        ));
    }
    e
}

/// `[particles.NAME]` of kind pack: region and velocity.
pub fn pack(group: &str, p: &PackSpec) -> Vec<BuildError> {
    let mut e = Vec::new();
    let key = format!("particles.{group}.region");
    match &p.region {
        Region::Box { min, max } => {
            if !(min.is_finite() && max.is_finite() && min.cmplt(*max).all() && (*max - *min).is_finite()) {
                e.push(BuildError::new(
                    key,
                    "box min must be below max on every axis, with a finite extent",
                    "give finite min and max corners",
                ));
            }
        }
        Region::Cylinder {
            base,
            axis,
            radius,
            height,
        } => {
            let finite = radius.is_finite() && height.is_finite() && (base + *axis * *height).is_finite();
            if !(base.is_finite()
                && axis.is_finite()
                && axis.length() > 0.0
                && *radius > 0.0
                && *height > 0.0
                && finite)
            {
                e.push(BuildError::new(
                    key,
                    "the cylinder needs a finite base, a non-zero axis and positive, finite radius and height",
                    "e.g. { cylinder = { base = [0, 0, 0], axis = [0, 1, 0], radius = 0.1, height = 0.5 } }",
                ));
            }
        }
    }
    if !p.velocity.is_finite() {
        e.push(BuildError::new(
            format!("particles.{group}.velocity"),
            "velocity must be finite",
            "give three finite numbers",
        ));
    }
    e
}

/// What a pack or stream draws: known shapes with weights that sum to more than 0, a valid
/// size distribution, a diameter distribution only with sphere shapes, and a valid scale
/// distribution (not with a diameter one).
pub fn draw(group: &str, d: &crate::dist::Draw, shapes: &[crate::shape::Shape]) -> Vec<BuildError> {
    let mut e = Vec::new();
    let weights: Vec<crate::Real> = d.shapes.iter().map(|s| s.1).collect();
    if d.shapes.is_empty() {
        e.push(BuildError::new(
            format!("particles.{group}.shape"),
            "no shape given",
            "e.g. shape = \"ball\"",
        ));
    } else if let Err(w) = crate::dist::check_weights(&weights, d.shapes.len()) {
        e.push(BuildError::new(
            format!("particles.{group}.shape.weights"),
            w.message,
            w.hint,
        ));
    }
    if let Some(s) = &d.diameter {
        if let Err(w) = s.dist.check() {
            let key = if w.key.is_empty() {
                format!("particles.{group}.diameter")
            } else {
                format!("particles.{group}.diameter.{}", w.key)
            };
            e.push(BuildError::new(key, w.message, w.hint));
        }
        if d.shapes
            .iter()
            .any(|s| matches!(shapes.get(s.0 as usize), Some(crate::shape::Shape::Mesh(_))))
        {
            e.push(BuildError::new(
                format!("particles.{group}.diameter"),
                "a diameter distribution is for sphere shapes; a mesh shape takes its size from its STL and scale",
                "give mesh shapes a scale distribution instead, e.g. scale = { uniform = [0.8, 1.25] }",
            ));
        }
        if d.scale.is_some() {
            e.push(BuildError::new(
                format!("particles.{group}.scale"),
                "both diameter and scale are given",
                "keep one: diameter sets sphere diameters, scale multiplies the shapes' sizes",
            ));
        }
    }
    if let Some(s) = &d.scale {
        let bad = s.sizes.dist.check_as(crate::dist::Quantity::Scale).err();
        if let Some(w) = bad {
            let key = if w.key.is_empty() {
                format!("particles.{group}.scale")
            } else {
                format!("particles.{group}.scale.{}", w.key)
            };
            e.push(BuildError::new(key, w.message, w.hint));
        } else if s.values.is_empty() {
            e.push(BuildError::new(
                format!("particles.{group}.scale"),
                "the scale distribution gives no factor",
                "give positive factors, e.g. scale = { uniform = [0.8, 1.25] }",
            ));
        } else if let Some(why) = scale_out_of_range(s, d, shapes) {
            e.push(BuildError::new(
                format!("particles.{group}.scale"),
                why,
                "give factors that keep the shapes' sizes physical, e.g. scale = { uniform = [0.8, 1.25] }",
            ));
        }
    }
    e
}

/// Why the smallest or largest factor of `s` makes a shape of `d` whose volume or moment of
/// inertia (× s³, × s⁵) is no longer a positive, finite, normal number; `None` when both ends
/// keep every shape usable.
fn scale_out_of_range(s: &crate::dist::Scale, d: &crate::dist::Draw, shapes: &[crate::shape::Shape]) -> Option<String> {
    let (lo, hi) = (s.values[0], s.values[s.values.len() - 1]);
    for &(si, _) in &d.shapes {
        let (volume, inertia) = match shapes.get(si as usize)? {
            crate::shape::Shape::Mesh(m) => (m.volume, m.unit_inertia.min_element()),
            crate::shape::Shape::Sphere { radius } => {
                let v = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
                (v, 0.4 * v * radius * radius)
            }
        };
        for f in [lo, hi] {
            let (v, i) = (volume * f.powi(3), inertia * f.powi(5));
            if !(v.is_normal() && i.is_normal()) {
                return Some(format!(
                    "the scale factor {f:e} makes a particle of volume {v:e} m³ (moment of inertia per density {i:e} m⁵)"
                ));
            }
        }
    }
    None
}
