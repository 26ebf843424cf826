//! Heap ("angle of repose") metrics for a pile of particles.
//!
//! A granular heap poured onto a base settles into a cone; its slope is the
//! angle of repose, the usual validation target for a DEM contact model. This
//! module turns a particle snapshot into the numbers the validation report
//! prints. The definitions are those of the *validation.md heap metrics*;
//! they are restated here and implemented literally:
//!
//! * **Axes.** The support axis (`0` = x, `1` = y, `2` = z; normally y) is the
//!   vertical: a particle's height `h` is that coordinate. The heap stands on
//!   the line where the other two coordinates are zero, and the radial
//!   distance `rho` is measured in those two coordinates.
//! * **Retained** particles: free (non-fixed) particles with `h > 0`.
//! * **Height** `H`: the maximum of `h + r` over the retained particles.
//! * **Base radius** `R_base`: the given value if any; else the outermost fixed
//!   particle's `rho + r`; else the outermost retained particle's `rho + r`.
//! * **Base top** `h_base`: the maximum of `h + r` over the fixed particles
//!   (the top of the base layer); `0` when there are no fixed particles.
//! * **Repose angle**: `atan((H - h_base) / R_base)`, in degrees.
//! * **Flank angle**: `atan(-slope)`, in degrees, of the ordinary least-squares
//!   line through the points `(bin centre, top(bin))`. Radial bins are one
//!   diameter `d` wide, `d` = 2 × the median radius of the retained particles:
//!   bin `k` is `[k d, (k + 1) d)` with centre `(k + 0.5) d`. `top(bin)` is the
//!   maximum `h + r` over retained *and* fixed particles whose `rho` falls in
//!   the bin. Only bins with `0.2 H <= top <= 0.8 H` enter the fit. With fewer
//!   than two such bins the flank angle is **NaN** (the caller prints `nan`)
//!   and [`ReposeMetrics::fit`] is `None`.
//!
//! Particles that are neither retained nor fixed (free particles at `h <= 0`,
//! e.g. ones that rolled off the base) play no part in any metric.
//!
//! Errors: no retained particles, a base radius that is not positive, a
//! non-finite input, a negative particle radius, a median radius of zero
//! (bins would have zero width), or an axis index above 2.

use std::fmt;

/// One particle of the snapshot, as the heap metrics see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeapParticle {
    /// Centre position `[x, y, z]` in metres.
    pub pos: [f64; 3],
    /// Radius in metres.
    pub radius: f64,
    /// `true` for particles of the fixed base layer (they do not move).
    pub fixed: bool,
}

/// The heap metrics of one snapshot. See the module docs for definitions.
#[derive(Debug, Clone)]
pub struct ReposeMetrics {
    /// Number of retained particles (free, `h > 0`).
    pub retained: usize,
    /// Heap height `H` = max `h + r` over retained particles.
    pub height: f64,
    /// Base radius `R_base` used for the repose angle.
    pub base_radius: f64,
    /// Top of the base layer `h_base` (0 without fixed particles).
    pub base_top: f64,
    /// `atan((H - h_base) / R_base)` in degrees.
    pub repose_angle_deg: f64,
    /// `atan(-slope)` of the flank fit in degrees; NaN with fewer than two
    /// fit bins.
    pub flank_angle_deg: f64,
    /// Every radial bin that holds a retained or fixed particle, as
    /// `(bin centre, top)`, sorted by centre.
    pub profile: Vec<(f64, f64)>,
    /// The least-squares line `top = slope * rho + intercept` as
    /// `(slope, intercept)`; `None` with fewer than two fit bins.
    pub fit: Option<(f64, f64)>,
    /// The bins that entered the fit (`0.2 H <= top <= 0.8 H`), as
    /// `(bin centre, top)`, sorted by centre.
    pub fit_bins: Vec<(f64, f64)>,
}

/// Why the heap metrics could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum ReposeError {
    /// The support axis index is not 0, 1 or 2 (or its name not x, y, z).
    InvalidAxis(String),
    /// A particle position or radius, or the given base radius, is NaN or
    /// infinite; `index` is the particle's index (`None` for the base radius).
    NonFinite {
        /// Particle index, `None` for the base radius.
        index: Option<usize>,
        /// Which value.
        what: String,
    },
    /// A particle has a negative radius.
    NegativeRadius {
        /// Particle index.
        index: usize,
        /// The radius.
        radius: f64,
    },
    /// No free particle lies above the base plane (`h > 0`).
    NoRetained,
    /// The base radius (given or derived) is not positive.
    BaseRadiusNotPositive(f64),
    /// The median radius of the retained particles is zero, so the radial
    /// bins would have no width.
    ZeroBinWidth,
}

impl fmt::Display for ReposeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReposeError::InvalidAxis(a) => {
                write!(f, "invalid support axis {a}: expected x, y or z (0, 1 or 2)")
            }
            ReposeError::NonFinite { index: Some(i), what } => write!(f, "particle {i}: {what} is not finite"),
            ReposeError::NonFinite { index: None, what } => write!(f, "{what} is not finite"),
            ReposeError::NegativeRadius { index, radius } => {
                write!(f, "particle {index}: radius {radius} is negative")
            }
            ReposeError::NoRetained => write!(
                f,
                "no retained particles: no free particle has its centre above the base plane (h > 0)"
            ),
            ReposeError::BaseRadiusNotPositive(r) => {
                write!(f, "base radius must be positive, got {r}")
            }
            ReposeError::ZeroBinWidth => write!(
                f,
                "median radius of the retained particles is zero: radial bins would have no width"
            ),
        }
    }
}

impl std::error::Error for ReposeError {}

/// Parses a support-axis name (`"x"`, `"y"` or `"z"`, case-insensitive) into
/// the index [`repose_metrics`] takes.
pub fn axis_index(name: &str) -> Result<usize, ReposeError> {
    match name.trim().to_ascii_lowercase().as_str() {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" => Ok(2),
        _ => Err(ReposeError::InvalidAxis(format!("{name:?}"))),
    }
}

/// Height and radial distance of a particle for the given support axis.
fn height_and_radial(pos: &[f64; 3], axis: usize) -> (f64, f64) {
    let (a, b) = match axis {
        0 => (pos[1], pos[2]),
        1 => (pos[0], pos[2]),
        _ => (pos[0], pos[1]),
    };
    (pos[axis], a.hypot(b))
}

/// Computes the heap metrics of `particles` with vertical axis `axis`
/// (0 = x, 1 = y, 2 = z) and an optional imposed base radius.
///
/// See the module docs for the definitions and the error cases.
pub fn repose_metrics(
    particles: &[HeapParticle],
    axis: usize,
    base_radius: Option<f64>,
) -> Result<ReposeMetrics, ReposeError> {
    if axis > 2 {
        return Err(ReposeError::InvalidAxis(axis.to_string()));
    }
    if let Some(rb) = base_radius {
        if !rb.is_finite() {
            return Err(ReposeError::NonFinite {
                index: None,
                what: format!("base radius {rb}"),
            });
        }
    }
    for (i, p) in particles.iter().enumerate() {
        if !p.pos.iter().all(|c| c.is_finite()) {
            return Err(ReposeError::NonFinite {
                index: Some(i),
                what: format!("position {:?}", p.pos),
            });
        }
        if !p.radius.is_finite() {
            return Err(ReposeError::NonFinite {
                index: Some(i),
                what: format!("radius {}", p.radius),
            });
        }
        if p.radius < 0.0 {
            return Err(ReposeError::NegativeRadius {
                index: i,
                radius: p.radius,
            });
        }
    }

    // (h, rho, r) of the retained and of the fixed particles.
    let mut retained: Vec<(f64, f64, f64)> = Vec::new();
    let mut fixed: Vec<(f64, f64, f64)> = Vec::new();
    for p in particles {
        let (h, rho) = height_and_radial(&p.pos, axis);
        if p.fixed {
            fixed.push((h, rho, p.radius));
        } else if h > 0.0 {
            retained.push((h, rho, p.radius));
        }
    }
    if retained.is_empty() {
        return Err(ReposeError::NoRetained);
    }

    let max_of =
        |set: &[(f64, f64, f64)], f: fn(&(f64, f64, f64)) -> f64| set.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let height = max_of(&retained, |&(h, _, r)| h + r);
    let base_top = if fixed.is_empty() {
        0.0
    } else {
        max_of(&fixed, |&(h, _, r)| h + r)
    };
    let base_radius = match base_radius {
        Some(rb) => rb,
        None if !fixed.is_empty() => max_of(&fixed, |&(_, rho, r)| rho + r),
        None => max_of(&retained, |&(_, rho, r)| rho + r),
    };
    if !base_radius.is_finite() || base_radius <= 0.0 {
        return Err(ReposeError::BaseRadiusNotPositive(base_radius));
    }
    let repose_angle_deg = ((height - base_top) / base_radius).atan().to_degrees();

    // Radial profile: bins one diameter wide.
    let mut radii: Vec<f64> = retained.iter().map(|&(_, _, r)| r).collect();
    radii.sort_by(f64::total_cmp);
    let n = radii.len();
    let median = if n % 2 == 1 {
        radii[n / 2]
    } else {
        0.5 * (radii[n / 2 - 1] + radii[n / 2])
    };
    let d = 2.0 * median;
    if d <= 0.0 {
        return Err(ReposeError::ZeroBinWidth);
    }
    let mut bins: std::collections::BTreeMap<u64, f64> = std::collections::BTreeMap::new();
    for &(h, rho, r) in retained.iter().chain(fixed.iter()) {
        // rho >= 0 and finite, so the floor is a non-negative integer; `as`
        // saturates for absurdly distant particles instead of wrapping.
        let k = (rho / d).floor() as u64;
        let top = bins.entry(k).or_insert(f64::NEG_INFINITY);
        *top = top.max(h + r);
    }
    let profile: Vec<(f64, f64)> = bins.iter().map(|(&k, &top)| ((k as f64 + 0.5) * d, top)).collect();
    let (lo, hi) = (0.2 * height, 0.8 * height);
    let fit_bins: Vec<(f64, f64)> = profile
        .iter()
        .copied()
        .filter(|&(_, top)| lo <= top && top <= hi)
        .collect();
    let fit = least_squares(&fit_bins);
    let flank_angle_deg = match fit {
        Some((slope, _)) => (-slope).atan().to_degrees(),
        None => f64::NAN,
    };

    Ok(ReposeMetrics {
        retained: retained.len(),
        height,
        base_radius,
        base_top,
        repose_angle_deg,
        flank_angle_deg,
        profile,
        fit,
        fit_bins,
    })
}

/// Ordinary least-squares line `y = slope * x + intercept` through `points`;
/// `None` with fewer than two points or when all `x` coincide.
fn least_squares(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.01; // particle radius
    const R_HEAP: f64 = 1.0; // base radius of the cone

    fn free(pos: [f64; 3], radius: f64) -> HeapParticle {
        HeapParticle {
            pos,
            radius,
            fixed: false,
        }
    }

    fn fixed(pos: [f64; 3], radius: f64) -> HeapParticle {
        HeapParticle {
            pos,
            radius,
            fixed: true,
        }
    }

    /// Point at height `h`, radial distance `rho`, azimuth `phi`, y up.
    fn at(h: f64, rho: f64, phi: f64) -> [f64; 3] {
        [rho * phi.cos(), h, rho * phi.sin()]
    }

    /// A flat fixed base (centres at h = 0, tops at R) whose outermost
    /// particle reaches exactly R_HEAP, plus free particles on rings at every
    /// bin centre whose tops lie exactly on a cone of `angle_deg` standing on
    /// the base top, plus one apex particle on the axis.
    fn cone(angle_deg: f64) -> Vec<HeapParticle> {
        let tan = angle_deg.to_radians().tan();
        let d = 2.0 * R;
        let mut ps = Vec::new();
        let mut rho = 0.0;
        while rho <= R_HEAP - R + 1e-12 {
            for j in 0..6 {
                ps.push(fixed(at(0.0, rho, j as f64), R));
            }
            rho += d;
        }
        ps.push(fixed(at(0.0, R_HEAP - R, 0.3), R));
        let surface = |rho: f64| R + (R_HEAP - rho) * tan; // top h + r
        ps.push(free(at(surface(0.0) - R, 0.0, 0.0), R));
        let mut k = 0;
        while (k as f64 + 0.5) * d < R_HEAP {
            let rho = (k as f64 + 0.5) * d;
            for j in 0..8 {
                let phi = j as f64 * std::f64::consts::FRAC_PI_4 + 0.1 * k as f64;
                ps.push(free(at(surface(rho) - R, rho, phi), R));
            }
            k += 1;
        }
        ps
    }

    #[test]
    fn cone_of_30_degrees() {
        let ps = cone(30.0);
        let m = repose_metrics(&ps, 1, None).expect("metrics");
        assert!((m.base_radius - R_HEAP).abs() < 1e-12, "{}", m.base_radius);
        assert!((m.base_top - R).abs() < 1e-12);
        let expected_h = R + R_HEAP * 30f64.to_radians().tan();
        assert!((m.height - expected_h).abs() < 1e-12);
        assert!((m.repose_angle_deg - 30.0).abs() < 1e-9, "{m:?}");
        assert!((m.flank_angle_deg - 30.0).abs() < 1e-9, "{m:?}");
        assert_eq!(m.retained, ps.iter().filter(|p| !p.fixed).count());
        // Fit bins respect the 20 %..80 % window and are a subset of the profile.
        assert!(m.fit_bins.len() >= 20);
        for &(c, top) in &m.fit_bins {
            assert!(top >= 0.2 * m.height && top <= 0.8 * m.height);
            assert!(m.profile.contains(&(c, top)));
        }
        // Profile is sorted and bins are one diameter apart.
        for w in m.profile.windows(2) {
            assert!(w[1].0 > w[0].0);
        }
        assert!((m.profile[0].0 - R).abs() < 1e-12);
        let (slope, _) = m.fit.expect("fit");
        assert!((slope + 30f64.to_radians().tan()).abs() < 1e-9);
    }

    #[test]
    fn cone_of_other_angles() {
        for angle in [20.0, 35.0, 45.0] {
            let m = repose_metrics(&cone(angle), 1, None).expect("metrics");
            assert!((m.repose_angle_deg - angle).abs() < 1e-9, "{angle}: {m:?}");
            assert!((m.flank_angle_deg - angle).abs() < 1e-9, "{angle}: {m:?}");
        }
    }

    /// A rough heap: particles at pseudo-random radii and positions under a
    /// 30° cone surface. Bin tops then sit near each bin's inner edge, which
    /// shifts the fit line but not its slope, so the flank angle stays close.
    #[test]
    fn random_filled_cone_is_close() {
        let tan = 30f64.to_radians().tan();
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut rand = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut ps = Vec::new();
        for _ in 0..20_000 {
            let r = R * (0.9 + 0.2 * rand());
            let rho = R_HEAP * rand().sqrt();
            let top_max = R + (R_HEAP - rho) * tan;
            let top = top_max - 0.5 * R * rand();
            let h = top - r;
            ps.push(free(at(h, rho, std::f64::consts::TAU * rand()), r));
        }
        let m = repose_metrics(&ps, 1, Some(R_HEAP)).expect("metrics");
        assert!((m.flank_angle_deg - 30.0).abs() < 1.0, "{m:?}");
        assert!((m.repose_angle_deg - 30.0).abs() < 1.5, "{m:?}");
    }

    #[test]
    fn base_radius_rules() {
        let ps = vec![
            free([0.0, 0.5, 0.0], 0.1),
            free([0.3, 0.1, 0.4], 0.1),   // rho 0.5 -> 0.6
            fixed([0.0, -0.1, 0.8], 0.1), // rho 0.8 -> 0.9
            fixed([0.6, -0.1, 0.0], 0.05),
        ];
        // Given value wins.
        let m = repose_metrics(&ps, 1, Some(2.0)).expect("given");
        assert_eq!(m.base_radius, 2.0);
        // Otherwise the outermost fixed particle's rho + r.
        let m = repose_metrics(&ps, 1, None).expect("fixed");
        assert!((m.base_radius - 0.9).abs() < 1e-12);
        assert!((m.base_top - 0.0).abs() < 1e-12);
        assert!((m.height - 0.6).abs() < 1e-12);
        assert!((m.repose_angle_deg - (0.6f64 / 0.9).atan().to_degrees()).abs() < 1e-9);
        // Without fixed particles: the outermost retained particle's rho + r,
        // and the base top is 0.
        let free_only: Vec<_> = ps.iter().copied().filter(|p| !p.fixed).collect();
        let m = repose_metrics(&free_only, 1, None).expect("free only");
        assert!((m.base_radius - 0.6).abs() < 1e-12);
        assert_eq!(m.base_top, 0.0);
        assert!((m.repose_angle_deg - 45.0).abs() < 1e-9);
        // Not positive.
        for bad in [0.0, -1.0] {
            assert_eq!(
                repose_metrics(&ps, 1, Some(bad)).unwrap_err(),
                ReposeError::BaseRadiusNotPositive(bad)
            );
        }
        // A single retained particle on the axis with zero radius and no
        // fixed particles derives R_base = 0.
        let err = repose_metrics(&[free([0.0, 1.0, 0.0], 0.0)], 1, None).unwrap_err();
        assert_eq!(err, ReposeError::BaseRadiusNotPositive(0.0));
        assert!(err.to_string().contains("base radius must be positive"));
    }

    #[test]
    fn retention_rules() {
        let ps = vec![
            free([0.0, 0.2, 0.0], 0.1),
            free([0.0, 0.0, 0.0], 0.1),  // h == 0: not retained
            free([5.0, -1.0, 0.0], 0.1), // fell off: ignored everywhere
            fixed([0.0, 3.0, 0.0], 0.1), // fixed: not retained
        ];
        let m = repose_metrics(&ps, 1, Some(1.0)).expect("metrics");
        assert_eq!(m.retained, 1);
        assert!((m.height - 0.3).abs() < 1e-12);
        assert!((m.base_top - 3.1).abs() < 1e-12);
        // The retained and the fixed particle share the bin at rho = 0.
        assert_eq!(m.profile.len(), 1);
    }

    #[test]
    fn empty_or_all_fixed_heap_errors() {
        let err = repose_metrics(&[], 1, Some(1.0)).unwrap_err();
        assert_eq!(err, ReposeError::NoRetained);
        assert!(err.to_string().contains("no retained particles"));
        let all_fixed = [fixed([0.0, 1.0, 0.0], 0.1)];
        assert_eq!(
            repose_metrics(&all_fixed, 1, None).unwrap_err(),
            ReposeError::NoRetained
        );
    }

    #[test]
    fn non_finite_and_invalid_input_errors() {
        let ok = free([0.0, 1.0, 0.0], 0.1);
        let nan_pos = free([0.0, f64::NAN, 0.0], 0.1);
        let inf_r = free([0.0, 1.0, 0.0], f64::INFINITY);
        let neg_r = free([0.0, 1.0, 0.0], -0.1);
        assert!(matches!(
            repose_metrics(&[ok, nan_pos], 1, None),
            Err(ReposeError::NonFinite { index: Some(1), .. })
        ));
        assert!(matches!(
            repose_metrics(&[inf_r], 1, None),
            Err(ReposeError::NonFinite { index: Some(0), .. })
        ));
        assert!(matches!(
            repose_metrics(&[ok], 1, Some(f64::NAN)),
            Err(ReposeError::NonFinite { index: None, .. })
        ));
        assert!(matches!(
            repose_metrics(&[neg_r], 1, None),
            Err(ReposeError::NegativeRadius { index: 0, .. })
        ));
        assert!(matches!(
            repose_metrics(&[ok], 3, None),
            Err(ReposeError::InvalidAxis(_))
        ));
        assert_eq!(
            repose_metrics(&[free([0.0, 1.0, 0.0], 0.0)], 1, Some(1.0)).unwrap_err(),
            ReposeError::ZeroBinWidth
        );
        let msg = repose_metrics(&[ok, nan_pos], 1, None).unwrap_err().to_string();
        assert!(msg.contains("particle 1") && msg.contains("not finite"), "{msg}");
    }

    #[test]
    fn too_few_fit_bins_gives_nan_flank() {
        // One tall column on the axis: its only bin is above 0.8 H.
        let ps = vec![free([0.0, 1.0, 0.0], 0.1), free([0.0, 0.5, 0.0], 0.1)];
        let m = repose_metrics(&ps, 1, Some(1.0)).expect("metrics");
        assert!(m.flank_angle_deg.is_nan());
        assert!(m.fit.is_none());
        assert!(m.fit_bins.len() < 2);
        assert_eq!(format!("{}", m.flank_angle_deg), "NaN");
    }

    #[test]
    fn axis_z_and_x_by_permuting_coordinates() {
        let ps = cone(30.0);
        let reference = repose_metrics(&ps, 1, None).expect("y");
        // y-up [x, y, z] -> z-up [x, z', y] with the vertical in slot 2.
        let z_up: Vec<_> = ps
            .iter()
            .map(|p| HeapParticle {
                pos: [p.pos[2], p.pos[0], p.pos[1]],
                ..*p
            })
            .collect();
        let x_up: Vec<_> = ps
            .iter()
            .map(|p| HeapParticle {
                pos: [p.pos[1], p.pos[2], p.pos[0]],
                ..*p
            })
            .collect();
        for (name, set) in [("z", &z_up), ("x", &x_up)] {
            let axis = axis_index(name).expect("axis");
            let m = repose_metrics(set, axis, None).expect("metrics");
            assert_eq!(m.retained, reference.retained);
            assert!((m.height - reference.height).abs() < 1e-12);
            assert!((m.base_radius - reference.base_radius).abs() < 1e-12);
            assert!((m.repose_angle_deg - 30.0).abs() < 1e-9, "{name}");
            assert!((m.flank_angle_deg - 30.0).abs() < 1e-9, "{name}");
            assert_eq!(m.profile.len(), reference.profile.len());
        }
        // The wrong axis does not reproduce the heap.
        let wrong = repose_metrics(&z_up, 1, None).expect("wrong axis");
        assert!((wrong.repose_angle_deg - 30.0).abs() > 1.0);
    }

    #[test]
    fn axis_names() {
        assert_eq!(axis_index("x"), Ok(0));
        assert_eq!(axis_index("Y"), Ok(1));
        assert_eq!(axis_index(" z "), Ok(2));
        assert!(matches!(axis_index("w"), Err(ReposeError::InvalidAxis(_))));
    }
}
