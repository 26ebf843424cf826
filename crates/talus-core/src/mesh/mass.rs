//! Exact mass properties of a closed triangle mesh by the divergence theorem: volume, centre of
//! mass, inertia tensor, principal moments and axes (volumetric-model.md "Rigid-body motion";
//! openhfdib-notes.md §3 for what not to do: the vertex mean is not the centre of mass, and a
//! voxel projection is not exact).
//!
//! Each triangle (a, b, c) and a reference point r0 span a tetrahedron of signed volume
//! d/6, d = (a−r0)·((b−r0)×(c−r0)); its first moment is d/24 (a+b+c−3r0) and its second-moment
//! (covariance) matrix d/120 (Σ v vᵀ + s sᵀ), s = Σ v (Tonon 2004, "Explicit exact formulas
//! for the 3-D tetrahedron inertia tensor"). Summing over the surface gives the solid's
//! integrals; r0 is the bounding-box centre so that far-off meshes keep full precision.

use super::TriMesh;
use crate::{Real, Vec3};
use glam::DMat3;

/// Mass properties per unit density (multiply by the density for mass and inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume.
    pub volume: Real,
    /// Centre of mass (centroid of the solid).
    pub centroid: Vec3,
    /// Inertia tensor about the centroid, per unit density, in the mesh's frame.
    pub inertia: DMat3,
    /// Principal moments, ascending.
    pub principal_moments: Vec3,
    /// Principal axes as the columns of a proper rotation (det = +1), in the order of the moments.
    pub principal_axes: DMat3,
}

/// Computes the mass properties of a closed, outward-oriented mesh.
pub fn mass_properties(mesh: &TriMesh) -> MassProperties {
    let (lo, hi) = mesh.bounds();
    let r0 = 0.5 * (lo + hi);
    let mut vol6 = 0.0;
    let mut first = Vec3::ZERO; // × 24
    let mut cov = [[0.0; 3]; 3]; // × 120
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let (a, b, c) = (a - r0, b - r0, c - r0);
        let d = a.dot(b.cross(c));
        vol6 += d;
        let s = a + b + c;
        first += d * s;
        let (av, bv, cv, sv) = (a.to_array(), b.to_array(), c.to_array(), s.to_array());
        for i in 0..3 {
            for j in i..3 {
                cov[i][j] += d * (av[i] * av[j] + bv[i] * bv[j] + cv[i] * cv[j] + sv[i] * sv[j]);
            }
        }
    }
    let volume = vol6 / 6.0;
    let g = first / (24.0 * volume); // centroid relative to r0
    let gv = g.to_array();
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            // covariance about the centroid: parallel-axis shift
            c[i][j] = cov[i][j] / 120.0 - volume * gv[i] * gv[j];
            c[j][i] = c[i][j];
        }
    }
    let tr = c[0][0] + c[1][1] + c[2][2];
    let inertia = DMat3::from_cols_array_2d(&[
        [tr - c[0][0], -c[1][0], -c[2][0]],
        [-c[0][1], tr - c[1][1], -c[2][1]],
        [-c[0][2], -c[1][2], tr - c[2][2]],
    ]);
    let (principal_moments, principal_axes) = symmetric_eigen(inertia);
    MassProperties {
        volume,
        centroid: r0 + g,
        inertia,
        principal_moments,
        principal_axes,
    }
}

/// Eigenvalues (ascending) and eigenvectors (columns of a proper rotation) of a symmetric 3×3
/// matrix, by cyclic Jacobi rotations (robust for repeated eigenvalues).
#[allow(clippy::needless_range_loop)] // index notation mirrors the Jacobi formulas
pub fn symmetric_eigen(m: DMat3) -> (Vec3, DMat3) {
    let mut a = m.to_cols_array_2d(); // a[col][row]; symmetric, so a[i][j] is element (i, j)
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; // v[col] = eigenvector
    let scale = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| a[i][j].abs())
        .fold(0.0, Real::max);
    for _sweep in 0..64 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= 1e-17 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let cs = 1.0 / (t * t + 1.0).sqrt();
            let sn = t * cs;
            // A ← Jᵀ A J with the rotation in the (p, q) plane
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = cs * akp - sn * akq;
                a[k][q] = sn * akp + cs * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = cs * apk - sn * aqk;
                a[q][k] = sn * apk + cs * aqk;
            }
            for k in 0..3 {
                let (vkp, vkq) = (v[p][k], v[q][k]);
                v[p][k] = cs * vkp - sn * vkq;
                v[q][k] = sn * vkp + cs * vkq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&x, &y| a[x][x].total_cmp(&a[y][y]));
    let vals = Vec3::new(a[order[0]][order[0]], a[order[1]][order[1]], a[order[2]][order[2]]);
    let c0 = Vec3::from_array(v[order[0]]).normalize();
    let c1 = Vec3::from_array(v[order[1]]).normalize();
    let mut c2 = Vec3::from_array(v[order[2]]).normalize();
    if c0.cross(c1).dot(c2) < 0.0 {
        c2 = -c2;
    }
    (vals, DMat3::from_cols(c0, c1, c2))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::Quat;

    /// An axis-aligned box [0,a]×[0,b]×[0,c] as 12 outward triangles.
    pub(crate) fn box_mesh(a: f64, b: f64, c: f64) -> TriMesh {
        crate::mesh::primitives::cuboid(a, b, c)
    }

    /// Triangles of the convex hull of points whose faces are equilateral with edge `edge`,
    /// oriented outward (for the Platonic solids below).
    fn platonic(points: Vec<Vec3>, edge: f64) -> TriMesh {
        let n = points.len();
        let centre = points.iter().copied().sum::<Vec3>() / n as f64;
        let close = |i: usize, j: usize| (points[i].distance(points[j]) - edge).abs() < 1e-9 * edge;
        let mut triangles = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    if close(i, j) && close(j, k) && close(i, k) {
                        let nrm = (points[j] - points[i]).cross(points[k] - points[i]);
                        let out = nrm.dot(points[i] - centre) > 0.0;
                        triangles.push(if out {
                            [i as u32, j as u32, k as u32]
                        } else {
                            [i as u32, k as u32, j as u32]
                        });
                    }
                }
            }
        }
        TriMesh {
            vertices: points,
            triangles,
        }
    }

    pub(crate) fn icosahedron() -> TriMesh {
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        let mut p = Vec::new();
        for s1 in [-1.0, 1.0] {
            for s2 in [-1.0, 1.0] {
                p.push(Vec3::new(0.0, s1, s2 * phi));
                p.push(Vec3::new(s1, s2 * phi, 0.0));
                p.push(Vec3::new(s2 * phi, 0.0, s1));
            }
        }
        let m = platonic(p, 2.0);
        assert_eq!(m.triangles.len(), 20);
        m
    }

    fn tetrahedron() -> TriMesh {
        let p = vec![
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ];
        let m = platonic(p, 8f64.sqrt());
        assert_eq!(m.triangles.len(), 4);
        m
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// Checks volume, centroid and inertia (about the centroid, per unit density) against exact
    /// values, for the mesh as given and moved to 3 arbitrary poses.
    fn check(mesh: &TriMesh, volume: f64, centroid: Vec3, inertia: DMat3, tol: f64) {
        let poses = [
            (Quat::IDENTITY, Vec3::ZERO),
            (
                Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
                Vec3::new(10.0, -3.0, 5.5),
            ),
            (
                Quat::from_axis_angle(Vec3::new(-0.3, 0.1, 0.9).normalize(), 2.9),
                Vec3::new(-1e3, 2e3, 0.25),
            ),
            (Quat::from_axis_angle(Vec3::Z, std::f64::consts::FRAC_PI_2), Vec3::ZERO),
        ];
        for (q, t) in poses {
            let m = mesh.map(|v| q * v + t);
            let mp = mass_properties(&m);
            let r = DMat3::from_quat(q);
            let want_i = r * inertia * r.transpose();
            let want_c = q * centroid + t;
            let scale = inertia.abs().to_cols_array().iter().copied().fold(0.0, f64::max);
            assert!(rel(mp.volume, volume) < tol, "volume {} vs {volume}", mp.volume);
            let lsize = volume.cbrt();
            assert!(
                (mp.centroid - want_c).length() < tol * (lsize + t.length()),
                "centroid {:?} vs {want_c:?}",
                mp.centroid
            );
            let di = (mp.inertia - want_i)
                .abs()
                .to_cols_array()
                .iter()
                .copied()
                .fold(0.0, f64::max);
            assert!(di < tol * scale, "inertia off by {di:e} (scale {scale:e})");
            // principal decomposition reproduces the tensor and is a proper rotation
            let a = mp.principal_axes;
            let back = a * DMat3::from_diagonal(mp.principal_moments) * a.transpose();
            let db = (back - mp.inertia)
                .abs()
                .to_cols_array()
                .iter()
                .copied()
                .fold(0.0, f64::max);
            assert!(db < 1e-12 * scale, "eigen decomposition off by {db:e}");
            assert!((a.determinant() - 1.0).abs() < 1e-12);
            assert!(
                mp.principal_moments.x <= mp.principal_moments.y && mp.principal_moments.y <= mp.principal_moments.z
            );
        }
    }

    #[test]
    fn cube_and_box_match_exact_formulas_in_any_pose() {
        let a = 0.37;
        let i = a * a * a * a * a / 6.0; // m a²/6 with m = a³
        check(
            &box_mesh(a, a, a),
            a * a * a,
            Vec3::splat(a / 2.0),
            DMat3::from_diagonal(Vec3::splat(i)),
            1e-12,
        );
        let (x, y, z) = (1.0, 2.5, 0.3);
        let m = x * y * z;
        let inertia = DMat3::from_diagonal(Vec3::new(
            m * (y * y + z * z) / 12.0,
            m * (x * x + z * z) / 12.0,
            m * (x * x + y * y) / 12.0,
        ));
        check(&box_mesh(x, y, z), m, Vec3::new(x, y, z) / 2.0, inertia, 1e-12);
    }

    #[test]
    fn tetrahedron_and_icosahedron_match_exact_formulas() {
        // regular tetrahedron, edge a: V = a³/(6√2), I = m a²/20 about any axis through the centroid
        let a = 8f64.sqrt();
        let v = a * a * a / (6.0 * 2f64.sqrt());
        check(
            &tetrahedron(),
            v,
            Vec3::ZERO,
            DMat3::from_diagonal(Vec3::splat(v * a * a / 20.0)),
            1e-12,
        );
        // regular icosahedron, edge a: V = 5(3+√5)a³/12, I = m a² φ²/10 (φ the golden ratio)
        let a = 2.0;
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        let v = 5.0 * (3.0 + 5f64.sqrt()) * a * a * a / 12.0;
        check(
            &icosahedron(),
            v,
            Vec3::ZERO,
            DMat3::from_diagonal(Vec3::splat(v * a * a * phi * phi / 10.0)),
            1e-12,
        );
    }

    #[test]
    fn eigen_of_a_general_symmetric_matrix() {
        let q = Quat::from_axis_angle(Vec3::new(0.2, -0.5, 0.8).normalize(), 1.1);
        let r = DMat3::from_quat(q);
        let d = Vec3::new(1.0, 3.0, 3.0 + 1e-9);
        let m = r * DMat3::from_diagonal(d) * r.transpose();
        let (vals, axes) = symmetric_eigen(m);
        assert!((vals - d).abs().max_element() < 1e-13, "{vals:?}");
        assert!((axes.col(0).dot(r.col(0)).abs() - 1.0).abs() < 1e-12);
    }
}
