//! Time-step limits: the Rayleigh time (LIGGGHTS `fix check/timestep/gran`, sphere-physics.md
//! §11) and the Hertz contact duration.

use crate::Real;

/// Rayleigh-wave time of a sphere, `π r sqrt(ρ/G) / (0.1631 ν + 0.8766)`, G = Y/(2(1+ν)).
pub fn rayleigh_time(radius: Real, density: Real, youngs: Real, poisson: Real) -> Real {
    let g = youngs / (2.0 * (1.0 + poisson));
    std::f64::consts::PI * radius * (density / g).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Duration of an elastic Hertz impact at relative speed `v`:
/// `2.868 (m*² / (R* E*² v))^(1/5)` (Chung & Ooi 2011, the form LIGGGHTS uses with 2.87).
pub fn hertz_time(meff: Real, reff: Real, yeff: Real, v: Real) -> Real {
    2.868 * (meff * meff / (reff * yeff * yeff * v)).powf(0.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heap_and_impact_values_of_the_spec() {
        // §11: heap T_R = 1.61e-4 s; impact deck T_R = 2.53e-4 s
        let t = rayleigh_time(0.0125, 2650.0, 5e8, 0.4);
        assert!((t - 1.61e-4).abs() < 0.01e-4, "{t}");
        let t = rayleigh_time(0.01, 2500.0, 1e8, 0.0);
        assert!((t - 2.53e-4).abs() < 0.01e-4, "{t}");
    }
}
