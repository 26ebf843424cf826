//! Materials, per-pair interaction coefficients, and the constants derived from them once per
//! material pair (LIGGGHTS `peratomtype` / `peratomtypepair`, sphere-physics.md §1–2).

use crate::Real;

/// Elastic and inertial properties of one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name as in the scene file.
    pub name: String,
    /// Density [kg/m3].
    pub density: Real,
    /// Young's modulus [Pa]; `f64::INFINITY` makes a rigid material (walls only).
    pub youngs_modulus: Real,
    /// Poisson ratio, in [0, 0.5].
    pub poisson_ratio: Real,
}

/// Coefficients of one material pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// Coefficient of restitution, in (0, 1].
    pub restitution: Real,
    /// Sliding (Coulomb) friction coefficient, >= 0.
    pub friction: Real,
    /// EPSD2 rolling friction coefficient, >= 0 (0: no rolling resistance).
    pub rolling_friction: Real,
}

/// Everything the Hertz–Mindlin law needs for one material pair, computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairParams {
    /// Effective Young's modulus `1/((1-ν_a²)/Y_a + (1-ν_b²)/Y_b)` (§2).
    pub yeff: Real,
    /// Effective shear modulus `1/(2(2-ν_a)(1+ν_a)/Y_a + 2(2-ν_b)(1+ν_b)/Y_b)` (§2).
    pub geff: Real,
    /// Damping exponent `β = ln e / sqrt(ln² e + π²)`, ≤ 0 (§2).
    pub beta: Real,
    /// Sliding friction μ.
    pub friction: Real,
    /// Rolling friction μr (EPSD2).
    pub rolling_friction: Real,
    /// The restitution the damping was derived from (kept for reports).
    pub restitution: Real,
}

impl PairParams {
    /// Mixing rules of LIGGGHTS 3.8 (sphere-physics.md §2).
    pub fn new(a: &Material, b: &Material, ab: &Interaction) -> Self {
        let (ya, na, yb, nb) = (a.youngs_modulus, a.poisson_ratio, b.youngs_modulus, b.poisson_ratio);
        let yeff = 1.0 / ((1.0 - na * na) / ya + (1.0 - nb * nb) / yb);
        let geff = 1.0 / (2.0 * (2.0 - na) * (1.0 + na) / ya + 2.0 * (2.0 - nb) * (1.0 + nb) / yb);
        let le = ab.restitution.ln();
        let beta = le / (le * le + std::f64::consts::PI * std::f64::consts::PI).sqrt();
        PairParams {
            yeff,
            geff,
            beta,
            friction: ab.friction,
            rolling_friction: ab.rolling_friction,
            restitution: ab.restitution,
        }
    }
}

/// A dense symmetric table of [`PairParams`], indexed by two material indices.
#[derive(Clone, Debug)]
pub struct PairTable {
    n: usize,
    data: Vec<PairParams>,
}

impl PairTable {
    /// Builds the table; `interaction(a, b)` gives the coefficients of each unordered pair.
    pub fn new(materials: &[Material], mut interaction: impl FnMut(usize, usize) -> Interaction) -> Self {
        let n = materials.len();
        let mut data = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
                data.push(PairParams::new(&materials[lo], &materials[hi], &interaction(lo, hi)));
            }
        }
        PairTable { n, data }
    }

    /// Parameters of the pair (a, b).
    #[inline]
    pub fn get(&self, a: usize, b: usize) -> &PairParams {
        &self.data[a * self.n + b]
    }

    /// True when some pair has rolling resistance.
    pub fn any_rolling(&self) -> bool {
        self.data.iter().any(|p| p.rolling_friction > 0.0)
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for an empty table.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(y: f64, nu: f64) -> Material {
        Material {
            name: "m".into(),
            density: 1000.0,
            youngs_modulus: y,
            poisson_ratio: nu,
        }
    }

    #[test]
    fn equal_materials_with_zero_poisson() {
        // §2: for ν = 0 and equal materials, Yeff = Y/2 and Geff = Y/8.
        let m = mat(1e8, 0.0);
        let p = PairParams::new(
            &m,
            &m,
            &Interaction {
                restitution: 0.5,
                friction: 0.3,
                rolling_friction: 0.0,
            },
        );
        assert_eq!(p.yeff, 0.5e8);
        assert_eq!(p.geff, 1e8 / 8.0);
        let le = 0.5f64.ln();
        assert!((p.beta - le / (le * le + std::f64::consts::PI.powi(2)).sqrt()).abs() < 1e-16);
        assert!(p.beta < 0.0);
    }

    #[test]
    fn rigid_wall_gives_particle_only_moduli() {
        let p = PairParams::new(
            &mat(70e9, 0.3),
            &mat(f64::INFINITY, 0.3),
            &Interaction {
                restitution: 1.0,
                friction: 0.0,
                rolling_friction: 0.0,
            },
        );
        assert!((p.yeff - 70e9 / (1.0 - 0.09)).abs() < 1e-3);
        assert_eq!(p.beta, 0.0);
    }
}
