//! Overlaps against closed forms: boxes, edges and corners into faces, crossed edges, a box
//! against a half-space, tetrahedra, the lens of two faceted spheres.

use super::*;
use std::f64::consts::{FRAC_PI_4, PI};

/// Overlap of two unit cubes, A = [-½,½]³, B = A moved by `t`, against the exact box.
fn check_boxes(t: Vec3, expected_s: Vec3) {
    let sc = &mut ClipScratch::default();
    let a = poly(&cube());
    let ov = overlap_convex(&a, &a, Quat::IDENTITY, t, sc).unwrap();
    let lo = Vec3::splat(-0.5).max(t - 0.5);
    let hi = Vec3::splat(0.5).min(t + 0.5);
    let e = hi - lo;
    let v = e.x * e.y * e.z;
    assert!(rel(ov.volume, v) < 1e-9, "{} vs {v}", ov.volume);
    assert!(
        vrel(ov.centroid, 0.5 * (lo + hi), e.min_element()) < 1e-9,
        "{:?}",
        ov.centroid
    );
    assert!(
        vrel(ov.area_vector, expected_s, expected_s.length()) < 1e-9,
        "{:?}",
        ov.area_vector
    );
}

#[test]
fn cubes_face_to_face() {
    let sc = &mut ClipScratch::default();
    for delta in [0.1, 1e-3, 1e-6] {
        // Straight: the contact face is A's whole top face; the four side faces of P are on
        // both surfaces and cancel. S = −1·ẑ.
        check_boxes(Vec3::new(0.0, 0.0, 1.0 - delta), Vec3::new(0.0, 0.0, -1.0));
        // Shifted by (0.3, 0): contact rectangle 0.7×1; B's side face x = −0.2 lies inside A
        // (area δ·1, normal −x̂); the y faces are shared and cancel. S = (−δ, 0, −0.7).
        check_boxes(Vec3::new(0.3, 0.0, 1.0 - delta), Vec3::new(-delta, 0.0, -0.7));
        // Shifted by (0.3, 0.2): contact rectangle 0.7×0.8, B's faces x = −0.2 (area 0.8δ)
        // and y = −0.3 (area 0.7δ) inside A. S = (−0.8δ, −0.7δ, −0.56).
        check_boxes(
            Vec3::new(0.3, 0.2, 1.0 - delta),
            Vec3::new(-0.8 * delta, -0.7 * delta, -0.56),
        );
        // From below, shifted (−0.25, −0.4): S = (+0.6δ, +0.75δ, +0.45).
        check_boxes(
            Vec3::new(-0.25, -0.4, -1.0 + delta),
            Vec3::new(0.6 * delta, 0.75 * delta, 0.45),
        );
    }
    // A small box (1 × 0.6 × 1) under a big slab: S exactly the contact rectangle × (−ẑ).
    let a = poly(&box_mesh(1.0, 0.6, 1.0));
    let b = poly(&box_mesh(3.0, 3.0, 1.0));
    let delta = 0.05;
    let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(-1.0, -1.0, 1.0 - delta), sc).unwrap();
    assert!(rel(ov.volume, 0.6 * delta) < 1e-9);
    assert!(vrel(ov.centroid, Vec3::new(0.5, 0.3, 1.0 - 0.5 * delta), delta) < 1e-9);
    assert!(vrel(ov.area_vector, Vec3::new(0.0, 0.0, -0.6), 0.6) < 1e-12);
}

#[test]
fn cube_edge_into_face() {
    let sc = &mut ClipScratch::default();
    // B = unit cube rotated 45° about y: its lowest edge runs along y at depth √2/2 below
    // its centre. Centre at (0, 0.25, ½ + √2/2 − δ): the edge is δ inside A's top face
    // (z = ½). P is a prism of length L = 0.75 (y from −0.25 to ½) over a right isosceles
    // triangle of height δ (width 2δ, area δ²): V = δ² L, centroid (0, 0.125, ½ − δ/3).
    // B-faces of P: the two slanted faces, δ√2·L each with normals (±1, 0, −1)/√2, summing
    // to (0, 0, −2δL); B's face y = −0.25 (normal −ŷ) cuts A: the triangle, area δ².
    // S = (0, −δ², −2δL).
    let a = poly(&cube());
    let q = Quat::from_rotation_y(FRAC_PI_4);
    for delta in [0.2, 1e-3, 1e-6] {
        let t = Vec3::new(0.0, 0.25, 0.5 + 0.5 * 2f64.sqrt() - delta);
        let ov = overlap_convex(&a, &a, q, t, sc).unwrap();
        let l = 0.75;
        assert!(rel(ov.volume, delta * delta * l) < 1e-9, "{delta}: {}", ov.volume);
        // Across the prism to 1e-9 δ; along it (length 0.75) to 1e-9 of the size: round-off
        // in the corners (~1e-17 absolute) changes the end faces' areas by ~1e-11 at δ = 1e-6.
        let e = ov.centroid - Vec3::new(0.0, 0.125, 0.5 - delta / 3.0);
        assert!(
            e.x.abs().max(e.z.abs()) < 1e-9 * delta && e.y.abs() < 1e-9,
            "{delta} {ov:?}"
        );
        let s = Vec3::new(0.0, -delta * delta, -2.0 * delta * l);
        assert!(
            vrel(ov.area_vector, s, s.length()) < 1e-9,
            "{:?} vs {s:?}",
            ov.area_vector
        );
    }
}

#[test]
fn cube_vertex_into_face() {
    let sc = &mut ClipScratch::default();
    // B = unit cube turned so that a body diagonal points down, lowest vertex δ (= h) below
    // A's top face. Cut by the plane at distance h from the vertex along the diagonal, the
    // corner is a tetrahedron with three perpendicular edges of length a = √3 h (the plane
    // x + y + z = a is a/√3 from the vertex): V = a³/6 = (√3/2) h³, centroid a/4·(1,1,1) in
    // corner axes, i.e. ¾h up the diagonal: z = ½ − h/4. S = the three right triangles (legs
    // a) with normals −e_i: −(a²/2)(1,1,1)_corner = −(a²/2)√3 ẑ = −(3√3/2) h² ẑ (= minus the
    // equilateral cap of side a√2). Valid while a ≤ 1.
    let a = poly(&cube());
    let q = Quat::from_rotation_z(0.7) * Quat::from_rotation_arc(Vec3::splat(-1.0).normalize(), -Vec3::Z);
    for h in [0.2, 1e-3, 1e-5] {
        let t = Vec3::new(0.05, -0.1, 0.5 + 0.5 * 3f64.sqrt() - h);
        let ov = overlap_convex(&a, &a, q, t, sc).unwrap();
        let v = 0.5 * 3f64.sqrt() * h * h * h;
        assert!(rel(ov.volume, v) < 1e-9, "{h}: {} vs {v}", ov.volume);
        assert!(vrel(ov.centroid, Vec3::new(0.05, -0.1, 0.5 - 0.25 * h), h) < 1e-9);
        let s = Vec3::new(0.0, 0.0, -1.5 * 3f64.sqrt() * h * h);
        assert!(
            vrel(ov.area_vector, s, s.length()) < 1e-9,
            "{:?} vs {s:?}",
            ov.area_vector
        );
    }
}

/// Volume, centroid and section area of {x ∈ [0,a]×[0,b]×[0,c] : n·x < d}, |n| = 1, all
/// n_i ≠ 0, by inclusion–exclusion over the corners of the orthant formulas
/// vol = D³/(6 n₁n₂n₃), ∫x₁ = D⁴/(24 n₁²n₂n₃), area = D²/(2 n₁n₂n₃) (D = (d − n·corner)₊).
fn box_cut(size: Vec3, n: Vec3, d: f64) -> (f64, Vec3, f64) {
    let (mut n, mut d) = (n, d);
    let mut flip = [false; 3];
    for i in 0..3 {
        if n[i] < 0.0 {
            d -= n[i] * size[i];
            n[i] = -n[i];
            flip[i] = true;
        }
    }
    let p = n.x * n.y * n.z;
    let (mut v, mut m, mut area) = (0.0, Vec3::ZERO, 0.0);
    for k in 0..8 {
        let e = Vec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64);
        let corner = e * size;
        let sign = if (k as u32).count_ones() % 2 == 0 { 1.0 } else { -1.0 };
        let dd = (d - n.dot(corner)).max(0.0);
        v += sign * dd.powi(3) / (6.0 * p);
        area += sign * dd * dd / (2.0 * p);
        for i in 0..3 {
            m[i] += sign * (corner[i] * dd.powi(3) / (6.0 * p) + dd.powi(4) / (24.0 * p * n[i]));
        }
    }
    for i in 0..3 {
        if flip[i] {
            m[i] = size[i] * v - m[i];
        }
    }
    (v, m / v, area)
}

#[test]
fn crossed_edges() {
    let sc = &mut ClipScratch::default();
    // A = cube turned 45° about y (an edge along y on top, at height √2/2), B = cube turned
    // 45° about x (an edge along x underneath), B's centre at height √2 − δ: the edges
    // cross. No face normal separates them at a positive gap (only the edge–edge axis ẑ).
    // Overlap: h_B + |y| ≤ z ≤ h_A − |x|, i.e. |x| + |y| ≤ δ with thickness δ − |x| − |y|:
    // V = 4·δ³/6 = (2/3)δ³, centroid (0, 0, (h_A + h_B)/2) = (0, 0, √2/2 − δ/2). B-faces: its
    // two lower faces z = h_B ± y over triangles of projected area δ², normals (0, ±1, −1)/√2
    // and true area √2 δ²: S = (0, 0, −2δ²).
    let a = poly(&cube().map(|v| Quat::from_rotation_y(FRAC_PI_4) * v));
    let b = poly(&cube().map(|v| Quat::from_rotation_x(FRAC_PI_4) * v));
    let h = 2f64.sqrt();
    for gap in [1e-3, 1e-9, 0.0] {
        let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(0.0, 0.0, h + gap), sc);
        assert!(ov.is_none_or(|o| o.volume < 1e-15), "{gap}: {ov:?}");
    }
    for delta in [0.1, 1e-3, 1e-6] {
        let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(0.0, 0.0, h - delta), sc).unwrap();
        assert!(rel(ov.volume, 2.0 / 3.0 * delta.powi(3)) < 1e-9, "{delta}: {ov:?}");
        assert!(vrel(ov.centroid, Vec3::new(0.0, 0.0, 0.5 * h - 0.5 * delta), delta) < 1e-9);
        let s = Vec3::new(0.0, 0.0, -2.0 * delta * delta);
        assert!(vrel(ov.area_vector, s, s.length()) < 1e-9, "{:?}", ov.area_vector);
    }
}

#[test]
fn tilted_box_against_half_space() {
    let sc = &mut ClipScratch::default();
    let size = Vec3::new(1.0, 0.7, 0.4);
    let r = rot(0.4, -0.9, 1.3);
    let tr = Vec3::new(0.3, -0.2, 0.1);
    let posed = box_mesh(size.x, size.y, size.z).map(|v| r * v + tr);
    let a = poly(&posed);
    let n = Vec3::new(0.3, -0.2, 1.0).normalize();
    let (lo, hi) = posed
        .vertices
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(n.dot(*v)), h.max(n.dot(*v)))
        });
    println!("box {size:?} tilted, half-space n·x < d: fraction of depth, V, rel. errors of V, x_c, S");
    for frac in [1e-4, 0.03, 0.2, 0.5, 0.77, 0.999] {
        let d = lo + frac * (hi - lo);
        let ov = overlap_halfspace(&a, n, d, sc).unwrap();
        let nb = r.inverse() * n;
        let (v, c, area) = if frac < 0.5 {
            box_cut(size, nb, d - n.dot(tr))
        } else {
            // Past half: from the smaller complement (no cancellation in the sums).
            let (vc, cc, area) = box_cut(size, -nb, n.dot(tr) - d);
            let vb = size.x * size.y * size.z;
            (vb - vc, (0.5 * size * vb - cc * vc) / (vb - vc), area)
        };
        let c = r * c + tr;
        let ev = rel(ov.volume, v);
        let ec = vrel(ov.centroid, c, v.cbrt());
        let es = vrel(ov.area_vector, n * area, area);
        println!("{frac:8.4} {v:12.5e} {ev:9.2e} {ec:9.2e} {es:9.2e}");
        assert!(ev < 1e-9 && ec < 1e-9 && es < 1e-9);
    }
    assert!(overlap_halfspace(&a, n, lo, sc).is_none());
    assert!(overlap_halfspace(&a, n, lo - 1.0, sc).is_none());
    let all = overlap_halfspace(&a, n, hi + 1.0, sc).unwrap();
    assert!(rel(all.volume, 0.28) < 1e-12 && all.area_vector == Vec3::ZERO);
    // Flush: the plane through a face, the box on the solid side: V = the box, the
    // coincident face on both surfaces counts half.
    let b = poly(&box_mesh(1.0, 1.0, 1.0));
    let ov = overlap_halfspace(&b, Vec3::Z, 1.0, sc).unwrap();
    assert!(rel(ov.volume, 1.0) < 1e-12);
    assert!(vrel(ov.area_vector, Vec3::new(0.0, 0.0, 0.5), 1.0) < 1e-12);
    assert!(overlap_halfspace(&b, Vec3::Z, 0.0, sc).is_none());
    assert!(overlap_halfspace(&b, -Vec3::Z, -1.0, sc).is_none());
}

#[test]
fn two_tetrahedra() {
    let sc = &mut ClipScratch::default();
    // A = {x, y, z ≥ 0, x + y + z ≤ 1}; B = A reflected through the point (0.3, 0.3, 0.3):
    // B = {x, y, z ≤ 0.6, x + y + z ≥ 0.8}. P = {0 ≤ x_i ≤ 0.6, 0.8 ≤ Σx ≤ 1}, V = V(1) −
    // V(0.8) with V(s) = s³/6 − 3(s − 0.6)³/6: V = (1 − 0.192 − 0.512 + 0.024)/6 = 0.32/6,
    // centroid (0.3, 0.3, 0.3) (P is symmetric under the reflection). B-faces: x_i = 0.6,
    // each {0.2 ≤ y + z ≤ 0.4} in the square: 0.08 − 0.02 = 0.06, normal +e_i; Σx = 0.8:
    // projected area 0.36 − 0.02 − 0.08 = 0.26, true area 0.26√3, normal −(1,1,1)/√3.
    // S = 0.06(1,1,1) − 0.26(1,1,1) = −0.2(1,1,1).
    let tet = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
    let raw_a = vec![
        [tet[0], tet[2], tet[1]],
        [tet[0], tet[1], tet[3]],
        [tet[0], tet[3], tet[2]],
        [tet[1], tet[2], tet[3]],
    ];
    let (ma, _) = repair::build(&raw_a).unwrap();
    let a = poly(&ma);
    for (k, q) in [Quat::IDENTITY, rot(0.3, 1.1, -0.4)].into_iter().enumerate() {
        // B in its own frame is −A rotated by q⁻¹; posed by (q, t = 0.6(1,1,1)).
        let raw_b: Vec<[Vec3; 3]> = raw_a
            .iter()
            .map(|t| [q.inverse() * -t[0], q.inverse() * -t[2], q.inverse() * -t[1]])
            .collect();
        let (mb, _) = repair::build(&raw_b).unwrap();
        let b = poly(&mb);
        let ov = overlap_convex(&a, &b, q, Vec3::splat(0.6), sc).unwrap();
        println!("tetrahedra, pose {k}: {ov:?}");
        assert!(rel(ov.volume, 0.32 / 6.0) < 1e-9);
        assert!(vrel(ov.centroid, Vec3::splat(0.3), 1.0) < 1e-9);
        assert!(vrel(ov.area_vector, Vec3::splat(-0.2), 0.2) < 1e-9);
    }
    // Centred reflection (through the centroid ¼(1,1,1)): the octahedron, V = 1/12, S = 0.
    let raw_b: Vec<[Vec3; 3]> = raw_a.iter().map(|t| [-t[0], -t[2], -t[1]]).collect();
    let b = poly(&repair::build(&raw_b).unwrap().0);
    let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::splat(0.5), sc).unwrap();
    assert!(rel(ov.volume, 1.0 / 12.0) < 1e-9);
    assert!(ov.area_vector.length() < 1e-12);
}

#[test]
fn icosphere_lens_converges() {
    let sc = &mut ClipScratch::default();
    // Two equal spheres of radius R at centre distance d: lens volume π(4R + d)(2R − d)²/12,
    // rim disc area πa², a² = R² − d²/4. Faceted spheres are smaller than their circumsphere:
    // compare with spheres of the same volume; average over 6 random pose pairs.
    println!("icosphere lens, d = 1.8 R_eq: k, faces, mean rel. error of V and |S|, max |S×axis|/|S|");
    let mut errs = Vec::new();
    for k in 1..=4 {
        let m = icosphere(k, 1.0);
        let vol = mass_properties(&m).volume;
        let req = (3.0 * vol / (4.0 * PI)).cbrt();
        let d = 1.8 * req;
        let v_exact = PI * (4.0 * req + d) * (2.0 * req - d).powi(2) / 12.0;
        let s_exact = PI * (req * req - 0.25 * d * d);
        let (mut ev, mut es, mut ang) = (0.0, 0.0, 0.0f64);
        let poses = 6;
        for j in 0..poses {
            let f = j as f64;
            let qa = rot(0.3 + f, 1.7 * f, -0.2 * f);
            let p = poly(&m.map(|v| qa * v));
            let axis = Vec3::new(f.sin(), f.cos(), 0.3 * f - 0.7).normalize();
            let q = rot(1.1 * f, 0.4 - f, 0.9 * f + 0.1);
            let ov = overlap_convex(&p, &p, q, axis * d, sc).unwrap();
            ev += rel(ov.volume, v_exact) / poses as f64;
            es += rel(ov.area_vector.length(), s_exact) / poses as f64;
            ang = ang.max(ov.area_vector.normalize().cross(-axis).length());
        }
        println!("{k} {:5} {ev:10.3e} {es:10.3e} {ang:10.3e}", m.triangles.len());
        errs.push((ev, es));
    }
    for w in errs.windows(2) {
        assert!(w[1].0 < w[0].0 && w[1].1 < w[0].1, "{errs:?}");
    }
    assert!(errs[3].0 < 0.01 && errs[3].1 < 0.01, "{errs:?}");
}
