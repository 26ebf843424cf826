//! What an inserter draws for each new particle (pack groups with a distribution, streams): a
//! shape from a weighted mixture and, for sphere shapes, a diameter from a size distribution.
//! Every draw comes from the caller's seeded [`Rng`], so the same seed gives the same particles
//! on every machine and for any thread count.
//!
//! Size distributions are number distributions by default (the probability that the next
//! particle has a given diameter). With [`Basis::Mass`] the distribution is the one of the
//! *mass* (volume) carried by each size, as LIGGGHTS's `fix particledistribution/discrete`
//! reads its fractions: the number density is then f_n(d) ∝ f_m(d) / d³ (equal density, mass
//! ∝ d³), drawn by rejection: a candidate d from f_m is kept with probability (d_lo / d)³,
//! d_lo the distribution's smallest diameter (von Neumann's acceptance–rejection method).

use crate::rng::Rng;
use crate::Real;

/// Truncation of the normal and lognormal distributions, in standard deviations either side.
pub const TRUNCATE_SIGMAS: Real = 3.0;

/// A distribution of diameters [m].
#[derive(Clone, Debug, PartialEq)]
pub enum SizeDist {
    /// One diameter.
    Fixed(Real),
    /// Uniform in [lo, hi].
    Uniform {
        /// Smallest diameter.
        lo: Real,
        /// Largest diameter.
        hi: Real,
    },
    /// Normal, truncated to mean ± 3 std (the lower end must stay positive).
    Normal {
        /// Mean diameter.
        mean: Real,
        /// Standard deviation.
        std: Real,
    },
    /// Lognormal: ln d normal with mean ln(median) and standard deviation `sigma`, truncated to
    /// ±3 sigma.
    LogNormal {
        /// Median diameter.
        median: Real,
        /// Standard deviation of ln d.
        sigma: Real,
    },
    /// Diameters with weights (any positive scale; normalised by their sum).
    Discrete {
        /// The diameters.
        values: Vec<Real>,
        /// Their weights.
        weights: Vec<Real>,
    },
}

/// Whether a distribution gives the fractions of the particle number or of the mass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Basis {
    /// Number fractions (the default).
    #[default]
    Number,
    /// Mass (volume) fractions.
    Mass,
}

/// A size distribution and the fractions it gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Sizes {
    /// The distribution of diameters.
    pub dist: SizeDist,
    /// Number or mass fractions.
    pub basis: Basis,
}

/// A problem with a distribution: which part (`uniform`, `normal.std`, `weights`, ...), what is
/// wrong, and how to fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct DistError {
    /// The key below the distribution's own (empty: the distribution as a whole).
    pub key: &'static str,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub hint: String,
}

fn err(key: &'static str, message: String, hint: &str) -> Result<(), DistError> {
    Err(DistError {
        key,
        message,
        hint: hint.into(),
    })
}

/// Weights: as many as the items, each finite and ≥ 0, summing to more than 0.
pub fn check_weights(weights: &[Real], items: usize) -> Result<(), DistError> {
    if weights.len() != items {
        return err(
            "weights",
            format!("{} weights for {items} values", weights.len()),
            "give one weight per value",
        );
    }
    if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || weights.iter().sum::<Real>() <= 0.0 {
        return err(
            "weights",
            format!("weights {weights:?} must be finite, >= 0 and sum to more than 0"),
            "e.g. weights = [0.7, 0.3] (any positive scale: they are divided by their sum)",
        );
    }
    Ok(())
}

/// A weighted choice among `n` items: the index whose cumulative weight first exceeds u · sum.
pub fn choose(rng: &mut Rng, weights: &[Real]) -> usize {
    let total: Real = weights.iter().sum();
    let x = rng.uniform() * total;
    let mut acc = 0.0;
    for (k, w) in weights.iter().enumerate() {
        acc += w;
        if x < acc {
            return k;
        }
    }
    // round-off at the top end: the last item with a positive weight
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

/// A standard normal deviate (Box–Muller, Box & Muller 1958; one of the pair is used).
fn std_normal(rng: &mut Rng) -> Real {
    let u1 = 1.0 - rng.uniform(); // (0, 1]
    let u2 = rng.uniform();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A standard normal deviate within ±[`TRUNCATE_SIGMAS`] (drawn again until it is).
fn truncated_normal(rng: &mut Rng) -> Real {
    loop {
        let z = std_normal(rng);
        if z.abs() <= TRUNCATE_SIGMAS {
            return z;
        }
    }
}

/// What a distribution's values are, for its messages: diameters in m, or scale factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Sphere diameters [m].
    Diameter,
    /// Factors multiplying a shape's size.
    Scale,
}

impl SizeDist {
    /// Checks the parameters (all diameters positive and finite).
    pub fn check(&self) -> Result<(), DistError> {
        self.check_as(Quantity::Diameter)
    }

    /// [`check`](Self::check) for values that are `q`: the messages name them so.
    pub fn check_as(&self, q: Quantity) -> Result<(), DistError> {
        let pos = |x: Real| x > 0.0 && x.is_finite();
        let (noun, unit, range) = match q {
            Quantity::Diameter => ("diameter", " in m", "[0.004, 0.006]"),
            Quantity::Scale => ("scale factor", "", "[0.8, 1.25]"),
        };
        match self {
            SizeDist::Fixed(d) if !pos(*d) => err(
                "",
                format!("{noun} {d} must be positive"),
                &format!("give the {noun}{unit}"),
            ),
            SizeDist::Uniform { lo, hi } if !(pos(*lo) && pos(*hi) && lo < hi) => err(
                "uniform",
                format!("uniform = [{lo}, {hi}]: need 0 < a < b"),
                &format!("give the smallest and largest {noun}{unit}, e.g. uniform = {range}"),
            ),
            SizeDist::Normal { mean, std } if !(pos(*mean) && std.is_finite() && *std >= 0.0) => err(
                "normal",
                format!("normal = {{ mean = {mean}, std = {std} }}: the mean must be positive and std >= 0"),
                match q {
                    Quantity::Diameter => "e.g. normal = { mean = 0.005, std = 0.0005 }",
                    Quantity::Scale => "e.g. normal = { mean = 1.0, std = 0.1 }",
                },
            ),
            SizeDist::Normal { mean, std } if mean - TRUNCATE_SIGMAS * std <= 0.0 => err(
                "normal.std",
                format!(
                    "normal = {{ mean = {mean}, std = {std} }}: the distribution is cut at mean - 3 std = {:e} m, \
                     which must be positive",
                    mean - TRUNCATE_SIGMAS * std
                ),
                "lower std below mean / 3, or use a lognormal distribution for wide size ranges",
            ),
            SizeDist::LogNormal { median, sigma } if !(pos(*median) && sigma.is_finite() && *sigma >= 0.0) => err(
                "lognormal",
                format!(
                    "lognormal = {{ median = {median}, sigma = {sigma} }}: the median must be positive and sigma >= 0"
                ),
                match q {
                    Quantity::Diameter => {
                        "e.g. lognormal = { median = 0.005, sigma = 0.2 } (sigma: the standard deviation of ln d)"
                    }
                    Quantity::Scale => {
                        "e.g. lognormal = { median = 1.0, sigma = 0.2 } (sigma: the standard deviation of ln s)"
                    }
                },
            ),
            SizeDist::Discrete { values, weights } => {
                if values.is_empty() || values.iter().any(|d| !pos(*d)) {
                    return err(
                        "values",
                        format!("values {values:?} must be one or more positive {noun}s"),
                        &format!("e.g. values = {range}"),
                    );
                }
                check_weights(weights, values.len())
            }
            _ => Ok(()),
        }
    }

    /// The smallest and largest diameter it can give.
    pub fn bounds(&self) -> (Real, Real) {
        match self {
            SizeDist::Fixed(d) => (*d, *d),
            SizeDist::Uniform { lo, hi } => (*lo, *hi),
            SizeDist::Normal { mean, std } => (mean - TRUNCATE_SIGMAS * std, mean + TRUNCATE_SIGMAS * std),
            SizeDist::LogNormal { median, sigma } => (
                median * (-TRUNCATE_SIGMAS * sigma).exp(),
                median * (TRUNCATE_SIGMAS * sigma).exp(),
            ),
            SizeDist::Discrete { values, weights } => {
                let used = values.iter().zip(weights).filter(|(_, w)| **w > 0.0).map(|(d, _)| *d);
                used.fold((Real::INFINITY, 0.0), |(lo, hi), d| (lo.min(d), hi.max(d)))
            }
        }
    }

    /// One diameter drawn from the distribution as given.
    fn draw(&self, rng: &mut Rng) -> Real {
        match self {
            SizeDist::Fixed(d) => *d,
            SizeDist::Uniform { lo, hi } => lo + (hi - lo) * rng.uniform(),
            SizeDist::Normal { mean, std } => mean + std * truncated_normal(rng),
            SizeDist::LogNormal { median, sigma } => median * (sigma * truncated_normal(rng)).exp(),
            SizeDist::Discrete { values, weights } => values[choose(rng, weights)],
        }
    }
}

impl Sizes {
    /// Number fractions of `dist`.
    pub fn number(dist: SizeDist) -> Self {
        Sizes {
            dist,
            basis: Basis::Number,
        }
    }

    /// One diameter [m]: drawn from the distribution (number basis), or from the mass
    /// distribution by rejection (module docs).
    pub fn sample(&self, rng: &mut Rng) -> Real {
        match self.basis {
            Basis::Number => self.dist.draw(rng),
            Basis::Mass => {
                let lo = self.dist.bounds().0;
                loop {
                    let d = self.dist.draw(rng);
                    if rng.uniform() < (lo / d).powi(3) {
                        return d;
                    }
                }
            }
        }
    }

    /// The mean of d³ over the particles it gives, estimated from 4096 draws of a fixed seed
    /// (sizes the inlet's fill check).
    pub fn mean_cube(&self) -> Real {
        let mut rng = Rng::new(0x51_2E5);
        let n = 4096;
        (0..n).map(|_| self.sample(&mut rng).powi(3)).sum::<Real>() / n as Real
    }
}

/// At most this many scale classes per distribution (see [`Scale`]).
pub const SCALE_CLASSES: usize = 256;

/// Scale classes are no closer than this relative step.
pub const SCALE_STEP: Real = 1e-3;

/// A per-particle scale factor drawn from a distribution. A mesh shape is prepared once per
/// *class* (a value of [`Scale::values`]), when the scene is built, and each drawn factor is
/// snapped to the nearest class in ln s: a discrete distribution's own values, else up to
/// [`SCALE_CLASSES`] values evenly spaced in ln s from the smallest to the largest factor the
/// distribution gives (never closer than [`SCALE_STEP`]). Each class then holds at most about
/// 1/255 of the particles, and no factor moves by more than half a class step. Spheres take
/// the drawn factor as it is (their diameter is per particle).
#[derive(Clone, Debug, PartialEq)]
pub struct Scale {
    /// The distribution of the factor.
    pub sizes: Sizes,
    /// The class values, ascending.
    pub values: Vec<Real>,
    /// Mesh shapes of the draw: (shape index, the shape index of each class), filled by the
    /// builder.
    pub classes: Vec<(u32, Vec<u32>)>,
    /// Sphere shapes of the draw: (shape index, its diameter), filled by the builder.
    pub spheres: Vec<(u32, Real)>,
}

impl Scale {
    /// The classes of `sizes` (none yet made).
    pub fn new(sizes: Sizes) -> Self {
        Scale {
            values: class_values(&sizes.dist),
            sizes,
            classes: Vec::new(),
            spheres: Vec::new(),
        }
    }

    /// The index of the class nearest to factor `s` in ln s.
    pub fn snap(&self, s: Real) -> usize {
        let v = &self.values;
        let k = v.partition_point(|&x| x < s);
        if k == 0 {
            return 0;
        }
        if k == v.len() {
            return v.len() - 1;
        }
        if (s / v[k - 1]).ln() <= (v[k] / s).ln() {
            k - 1
        } else {
            k
        }
    }
}

/// The class values of a scale distribution (ascending; empty for invalid parameters, which
/// [`SizeDist::check_as`] reports).
fn class_values(d: &SizeDist) -> Vec<Real> {
    match d {
        SizeDist::Fixed(s) => vec![*s],
        SizeDist::Discrete { values, weights } => {
            let mut v: Vec<Real> = values
                .iter()
                .zip(weights)
                .filter(|(_, w)| **w > 0.0)
                .map(|(s, _)| *s)
                .collect();
            v.sort_by(Real::total_cmp);
            v.dedup();
            v
        }
        _ => {
            let (lo, hi) = d.bounds();
            if !(lo > 0.0 && hi.is_finite() && hi >= lo) {
                return Vec::new();
            }
            if hi == lo {
                return vec![lo];
            }
            // in logarithms: hi / lo may overflow where ln hi − ln lo does not
            let span = hi.ln() - lo.ln();
            let n = ((span / SCALE_STEP.ln_1p()).ceil() as usize + 1).clamp(2, SCALE_CLASSES);
            (0..n)
                .map(|j| match j {
                    0 => lo,
                    _ if j + 1 == n => hi,
                    _ => (lo.ln() + span * j as Real / (n - 1) as Real).exp(),
                })
                .collect()
        }
    }
}

/// What an inserter gives each new particle: a shape from a weighted mixture and, for sphere
/// shapes, a diameter (`None`: the shape's own).
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// Shape indices with their number weights (one entry with any weight: a single shape).
    pub shapes: Vec<(u32, Real)>,
    /// Diameters of sphere particles.
    pub diameter: Option<Sizes>,
    /// A scale factor for every particle (mesh shapes by class, see [`Scale`]).
    pub scale: Option<Scale>,
}

impl Draw {
    /// One shape.
    pub fn single(shape: u32) -> Self {
        Draw {
            shapes: vec![(shape, 1.0)],
            diameter: None,
            scale: None,
        }
    }

    /// The draw restricted to shape `shape` (same sizes and scales).
    pub fn only(&self, shape: u32) -> Self {
        Draw {
            shapes: vec![(shape, 1.0)],
            ..self.clone()
        }
    }

    /// The smallest and largest scale factor (1 and 1 without a scale).
    pub fn scale_bounds(&self) -> (Real, Real) {
        match &self.scale {
            Some(s) => (
                s.values.first().copied().unwrap_or(Real::NAN),
                s.values.last().copied().unwrap_or(Real::NAN),
            ),
            None => (1.0, 1.0),
        }
    }

    /// The next particle's shape index and, with a diameter distribution or a scaled sphere,
    /// its diameter. A scaled mesh shape gives the index of its class.
    pub fn sample(&self, rng: &mut Rng) -> (u32, Option<Real>) {
        let shape = if self.shapes.len() == 1 {
            self.shapes[0].0
        } else {
            let w: Vec<Real> = self.shapes.iter().map(|s| s.1).collect();
            self.shapes[choose(rng, &w)].0
        };
        let d = self.diameter.as_ref().map(|s| s.sample(rng));
        let Some(sc) = &self.scale else {
            return (shape, d);
        };
        let s = sc.sizes.sample(rng);
        if let Some((_, cls)) = sc.classes.iter().find(|c| c.0 == shape) {
            return (cls[sc.snap(s)], None);
        }
        match sc.spheres.iter().find(|c| c.0 == shape) {
            Some(&(_, d0)) => (shape, Some(d.unwrap_or(d0) * s)),
            None => (shape, d),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_hold_and_bad_parameters_are_named() {
        let mut rng = Rng::new(3);
        let n = Sizes::number(SizeDist::Normal { mean: 1.0, std: 0.2 });
        for _ in 0..10_000 {
            let d = n.sample(&mut rng);
            assert!((0.4..=1.6).contains(&d), "{d}");
        }
        let e = SizeDist::Normal { mean: 1.0, std: 0.5 }.check().unwrap_err();
        assert_eq!(e.key, "normal.std");
        assert_eq!(
            SizeDist::Uniform { lo: -1.0, hi: 1.0 }.check().unwrap_err().key,
            "uniform"
        );
        let bad = SizeDist::Discrete {
            values: vec![1.0, 2.0],
            weights: vec![0.0, 0.0],
        };
        assert_eq!(bad.check().unwrap_err().key, "weights");
    }

    #[test]
    fn scale_classes_cover_the_range_and_snap_to_the_nearest() {
        let u = Scale::new(Sizes::number(SizeDist::Uniform { lo: 0.8, hi: 1.25 }));
        assert_eq!(u.values.len(), SCALE_CLASSES);
        assert_eq!((u.values[0], *u.values.last().unwrap()), (0.8, 1.25));
        let step = (1.25f64 / 0.8).ln() / (SCALE_CLASSES - 1) as Real;
        let mut rng = Rng::new(9);
        for _ in 0..10_000 {
            let s = 0.8 + 0.45 * rng.uniform();
            let k = u.snap(s);
            assert!(
                (s / u.values[k]).ln().abs() <= 0.5 * step * (1.0 + 1e-9),
                "{s} -> {}",
                u.values[k]
            );
        }
        // a narrow range: classes SCALE_STEP apart
        let n = Scale::new(Sizes::number(SizeDist::Uniform { lo: 1.0, hi: 1.01 }));
        assert_eq!(n.values.len(), 11);
        // discrete: the values themselves, sorted, zero weights dropped
        let d = Scale::new(Sizes::number(SizeDist::Discrete {
            values: vec![2.0, 0.5, 1.0],
            weights: vec![1.0, 1.0, 0.0],
        }));
        assert_eq!(d.values, vec![0.5, 2.0]);
        assert_eq!((d.snap(0.5), d.snap(2.0), d.snap(0.9), d.snap(1.1)), (0, 1, 0, 1));
        let e = SizeDist::Uniform { lo: 1.2, hi: 0.8 }
            .check_as(Quantity::Scale)
            .unwrap_err();
        assert!(e.hint.contains("scale factor"), "{}", e.hint);
    }

    #[test]
    fn mass_basis_turns_mass_fractions_into_number_fractions() {
        // equal mass in d = 1 and d = 2: eight times as many of the small ones
        let s = Sizes {
            dist: SizeDist::Discrete {
                values: vec![1.0, 2.0],
                weights: vec![1.0, 1.0],
            },
            basis: Basis::Mass,
        };
        let mut rng = Rng::new(5);
        let n = 90_000;
        let small = (0..n).filter(|_| s.sample(&mut rng) == 1.0).count() as Real / n as Real;
        assert!((small - 8.0 / 9.0).abs() < 0.005, "{small}");
    }
}
