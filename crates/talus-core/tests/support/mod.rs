//! Test support shared by the integration tests: meshes built in code (no files), and the
//! report helpers. Each test file includes it with `mod support;` and uses what it needs.
#![allow(dead_code, unused_imports)]

use talus_core::mesh::TriMesh;
use talus_core::Vec3;

/// Turns every triangle of a star-shaped (about the origin) mesh outward.
pub fn outward(vertices: Vec<Vec3>, tris: Vec<[u32; 3]>) -> TriMesh {
    let triangles = tris
        .into_iter()
        .map(|[a, b, c]| {
            let (pa, pb, pc) = (vertices[a as usize], vertices[b as usize], vertices[c as usize]);
            if (pb - pa).cross(pc - pa).dot(pa + pb + pc) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    TriMesh { vertices, triangles }
}

/// Axis-aligned cube of side `a` centred at the origin (12 triangles).
pub fn cube_mesh(a: f64) -> TriMesh {
    let h = 0.5 * a;
    let vertices: Vec<Vec3> = (0..8)
        .map(|k| {
            let s = |bit: u32| if k & (1 << bit) == 0 { -h } else { h };
            Vec3::new(s(0), s(1), s(2))
        })
        .collect();
    let mut tris = Vec::new();
    for axis in 0..3u32 {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2u32 {
            // corners of the face in cyclic order in the (u, w) plane
            let idx = |cu: u32, cw: u32| (side << axis) | (cu << u) | (cw << w);
            let q = [idx(0, 0), idx(1, 0), idx(1, 1), idx(0, 1)];
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
        }
    }
    outward(vertices, tris)
}

/// Icosahedron subdivided `k` times (20·4^k faces), vertices on the sphere of radius `r`.
pub use talus_core::mesh::primitives::icosphere;

/// Abramowitz & Stegun 7.1.26: erf to 1.5e-7.
pub fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let p = t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - p * (-x * x).exp();
    if x < 0.0 {
        -y
    } else {
        y
    }
}

/// The standard normal distribution function.
pub fn phi(z: f64) -> f64 {
    0.5 * (1.0 + erf(z / std::f64::consts::SQRT_2))
}

/// The Kolmogorov–Smirnov statistic D = sup |F_n − F| of the sample against `cdf`.
pub fn ks(mut x: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = cdf(v);
            (f - i as f64 / n).max((i + 1) as f64 / n - f)
        })
        .fold(0.0, f64::max)
}

/// The 1 % critical value of D for n samples: sqrt(ln(2 / α) / 2) / sqrt(n) (the asymptotic
/// Kolmogorov distribution; n is in the thousands in these tests).
pub fn ks_critical(n: usize) -> f64 {
    (0.5 * (2.0f64 / 0.01).ln()).sqrt() / (n as f64).sqrt()
}
