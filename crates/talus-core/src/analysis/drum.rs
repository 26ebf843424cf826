//! The dynamic angle of repose in a rotating drum: the slope of the bed's free surface in the
//! plane normal to the drum's axis.
//!
//! Definitions (implemented literally):
//! * **Frame.** `axis` is the drum's unit axis through `origin`; "up" is the opposite of
//!   gravity with its component along the axis removed; u = (x − origin)·(up × axis) runs
//!   across the drum, v = (x − origin)·up upwards. A drum turning the right-handed way about
//!   its axis moves its bottom towards +u, so its surface rises towards +u.
//! * **Occupancy.** Columns and rows of square cells of side d = 2 × the median radius cover
//!   [−R, R]² in (u, v). A particle counts wholly in the cell of its centre. A cell's solid
//!   fraction is the particles' volume there over d² × the bed's extent along the axis (the
//!   spread of the centres along the axis plus d). A cell is *full* at a fraction of
//!   [`FULL`] or more (a settled bed holds about 0.6; particles in flight above the surface
//!   rarely fill a cell that far).
//! * **Surface.** In each column, the top of the highest full cell, v_s. Columns enter the fit
//!   when their centre lies within [`FIT_SPAN`] × R of the axis and the surface lies at least
//!   d below the drum's wall there (a column filled to the wall has no free surface).
//! * **Angle.** The angle of the least-squares line through (u, v_s) of those columns, atan of
//!   its slope, in degrees (positive: rising towards +u). At least three columns are needed.
//! * **Regime** by the Froude number Fr = ω² R / g (Mellmann, Powder Technol. 118 (2001)
//!   251–270, figure 6): below 1e-4 slumping, to 1e-2 rolling, to 0.1 cascading, to 1
//!   cataracting, from 1 centrifuging (the boundaries depend on the material; these are the
//!   usual round values).

use crate::{Real, Vec3};

/// A cell's solid fraction from which it counts as full.
pub const FULL: Real = 0.3;
/// The part of the diameter whose columns enter the fit.
pub const FIT_SPAN: Real = 0.6;

/// A drum: its axis and radius, and which way is up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drum {
    /// A point of the axis.
    pub origin: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    /// Inner radius [m].
    pub radius: Real,
    /// Gravity (its direction gives "down").
    pub gravity: Vec3,
}

/// The free surface of one snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The surface height v_s of every column that has one, (u, v_s), across the drum.
    pub profile: Vec<(Real, Real)>,
    /// The columns that entered the fit, (u, v_s).
    pub fitted: Vec<(Real, Real)>,
    /// Slope and intercept of the fitted line v = slope u + intercept.
    pub line: (Real, Real),
    /// atan(slope) in degrees.
    pub angle_deg: Real,
}

/// The flow regime for Froude number `fr` (module docs).
pub fn regime(fr: Real) -> &'static str {
    match fr {
        f if f < 1e-4 => "slumping",
        f if f < 1e-2 => "rolling",
        f if f < 0.1 => "cascading",
        f if f < 1.0 => "cataracting",
        _ => "centrifuging",
    }
}

/// The free surface of the particles at `pos` with radii `radius` in `drum`.
pub fn free_surface(drum: &Drum, pos: &[Vec3], radius: &[Real]) -> Result<Surface, String> {
    if pos.is_empty() || pos.len() != radius.len() {
        return Err("no particles (or radii that do not match them)".into());
    }
    if !(drum.radius > 0.0 && drum.radius.is_finite()) {
        return Err(format!("the drum radius {} is not positive", drum.radius));
    }
    let axis = drum.axis.normalize_or_zero();
    let up = (-drum.gravity).reject_from_normalized(axis).normalize_or_zero();
    if axis == Vec3::ZERO || up == Vec3::ZERO {
        return Err("the axis must be non-zero and not along gravity".into());
    }
    let across = up.cross(axis);
    let mut r: Vec<Real> = radius.to_vec();
    r.sort_by(Real::total_cmp);
    let d = 2.0 * r[r.len() / 2];
    if !(d > 0.0 && d.is_finite()) {
        return Err("the median radius is not positive".into());
    }
    let big_r = drum.radius;
    let n = (2.0 * big_r / d).ceil() as usize;
    if n > 100_000 {
        return Err(format!(
            "{n} cells across the drum: the particles are too small for its radius"
        ));
    }
    let (mut wmin, mut wmax) = (Real::INFINITY, Real::NEG_INFINITY);
    for x in pos {
        let w = (*x - drum.origin).dot(axis);
        wmin = wmin.min(w);
        wmax = wmax.max(w);
    }
    let depth = wmax - wmin + d;
    let mut solid = vec![0.0; n * n];
    for (x, &ri) in pos.iter().zip(radius) {
        let rel = *x - drum.origin;
        let (u, v) = (rel.dot(across), rel.dot(up));
        let (i, j) = (((u + big_r) / d).floor(), ((v + big_r) / d).floor());
        if i >= 0.0 && j >= 0.0 && (i as usize) < n && (j as usize) < n {
            solid[i as usize * n + j as usize] += 4.0 / 3.0 * std::f64::consts::PI * ri * ri * ri;
        }
    }
    let cell = d * d * depth;
    let mut profile = Vec::new();
    let mut fitted = Vec::new();
    for i in 0..n {
        let Some(j) = (0..n).rev().find(|&j| solid[i * n + j] / cell >= FULL) else {
            continue;
        };
        let u = -big_r + (i as Real + 0.5) * d;
        let vs = -big_r + (j as Real + 1.0) * d;
        profile.push((u, vs));
        let wall = (big_r * big_r - u * u).max(0.0).sqrt();
        if u.abs() <= FIT_SPAN * big_r && vs < wall - d {
            fitted.push((u, vs));
        }
    }
    if fitted.len() < 3 {
        return Err(format!(
            "only {} columns show a free surface inside {FIT_SPAN} of the drum's radius (need 3): is the drum filled?",
            fitted.len()
        ));
    }
    let m = fitted.len() as Real;
    let (su, sv) = fitted.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mu, mv) = (su / m, sv / m);
    let (suu, suv) = fitted.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mu).powi(2), a.1 + (p.0 - mu) * (p.1 - mv))
    });
    let slope = suv / suu;
    Ok(Surface {
        profile,
        fitted,
        line: (slope, mv - slope * mu),
        angle_deg: slope.atan().to_degrees(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spheres of radius r on a square lattice filling the disc of radius R below the line
    /// v = tan(a) u, three layers deep along z.
    fn tilted_bed(a_deg: Real, big_r: Real, r: Real) -> Vec<Vec3> {
        let s = 2.0 * r;
        let k = (big_r / s) as i64;
        let t = a_deg.to_radians().tan();
        let mut out = Vec::new();
        for i in -k..=k {
            for j in -k..=k {
                let (u, v) = (i as Real * s, j as Real * s);
                if u * u + v * v < (big_r - r) * (big_r - r) && v < t * u {
                    for z in 0..3 {
                        out.push(Vec3::new(u, v, z as Real * s));
                    }
                }
            }
        }
        out
    }

    #[test]
    fn a_tilted_bed_gives_its_angle() {
        let drum = Drum {
            origin: Vec3::ZERO,
            axis: Vec3::Z,
            radius: 0.1,
            gravity: Vec3::new(0.0, -9.81, 0.0),
        };
        for a in [0.0, 25.0, 35.0, -30.0] {
            let pos = tilted_bed(a, 0.1, 0.0015);
            let s = free_surface(&drum, &pos, &vec![0.0015; pos.len()]).unwrap();
            // the surface follows the lattice's steps: within one cell over the fitted span
            assert!((s.angle_deg - a).abs() < 2.0, "{a}: {}", s.angle_deg);
            assert!(s.fitted.len() > 20, "{a}: {}", s.fitted.len());
        }
        // the axis reversed: the same bed seen from the other end rises the other way
        let pos = tilted_bed(30.0, 0.1, 0.0015);
        let back = Drum { axis: -Vec3::Z, ..drum };
        let s = free_surface(&back, &pos, &vec![0.0015; pos.len()]).unwrap();
        assert!((s.angle_deg + 30.0).abs() < 2.0, "{}", s.angle_deg);
        assert!(free_surface(&drum, &[], &[]).is_err());
        let along_g = Drum { axis: Vec3::Y, ..drum };
        assert!(free_surface(&along_g, &pos, &vec![0.0015; pos.len()]).is_err());
        assert_eq!(regime(0.045), "cascading");
        assert_eq!(regime(2.0), "centrifuging");
    }
}
