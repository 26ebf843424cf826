//! Properties that hold whatever the pose: closed clipped surfaces, swap symmetry, touching
//! and near-parallel poses, early exits equal to clipping by every plane.

use super::*;
use std::f64::consts::FRAC_PI_4;

#[test]
fn area_vector_closes_the_surface() {
    // S (the B side, shared faces half) = −(A side + half the shared faces), in many poses
    // of two cubes and of a cube with an icosahedron.
    let cubep = poly(&cube());
    let ico = poly(&icosahedron().map(|v| v * 0.4));
    let mut c = ClipScratch::default();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for i in 0..200 {
        let f = i as f64;
        let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
        let t = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()) * 0.9;
        for b in [&cubep, &ico] {
            if c.clip_pair(&cubep, b, q, t, &mut { NO_WITNESS }) {
                let (sa, sb, ss) = per_kind_areas(&c);
                let s = c.integrate().unwrap().area_vector;
                assert!(vrel(s, sb + 0.5 * ss, 1.0) < 1e-15);
                worst = worst.max((s + sa + 0.5 * ss).length());
                n += 1;
            }
        }
    }
    // Cubes face to face with coincident side faces (shared faces present).
    assert!(
        c.clip_pair(&cubep, &cubep, Quat::IDENTITY, Vec3::new(0.3, 0.0, 0.9), &mut {
            NO_WITNESS
        })
    );
    let (sa, sb, ss) = per_kind_areas(&c);
    assert!(ss.length() < 1e-15 && sa.length() > 0.1 && sb.length() > 0.1);
    worst = worst.max((sb + sa + ss).length());
    println!("closedness: {n} overlapping poses, worst |S + S_A| = {worst:e}");
    assert!(n > 100 && worst < 1e-12);
}

#[test]
fn swapping_the_bodies() {
    let sc = &mut ClipScratch::default();
    let shapes = [
        poly(&cube()),
        poly(&icosahedron().map(|v| v * 0.4)),
        poly(&box_mesh(1.2, 0.5, 0.3)),
        poly(&icosphere(2, 0.6)),
    ];
    let mut worst = [0.0f64; 3];
    let mut n = 0;
    for i in 0..300 {
        let f = i as f64;
        let (a, b) = (&shapes[i % 4], &shapes[(i / 4) % 4]);
        let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
        let t = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()) * 0.8;
        let ab = overlap_convex(a, b, q, t, sc);
        let qi = q.inverse();
        let ba = overlap_convex(b, a, qi, -(qi * t), sc);
        match (ab, ba) {
            (Some(x), Some(y)) => {
                n += 1;
                worst[0] = worst[0].max(rel(x.volume, y.volume));
                worst[1] = worst[1].max((x.centroid - (q * y.centroid + t)).length());
                worst[2] = worst[2].max((x.area_vector + q * y.area_vector).length());
            }
            (None, None) => {}
            (x, y) => panic!("pose {i}: {x:?} vs {y:?}"),
        }
    }
    println!(
        "swap symmetry over {n} overlapping poses: worst rel dV {:e}, |dx_c| {:e}, |S_ab + S_ba| {:e}",
        worst[0], worst[1], worst[2]
    );
    assert!(n > 100);
    assert!(worst.iter().all(|&w| w < 1e-12));
    // Cubes with coincident side faces: still exactly opposite (shared faces count half).
    let c = &shapes[0];
    let t = Vec3::new(0.3, 0.0, 0.9);
    let x = overlap_convex(c, c, Quat::IDENTITY, t, sc).unwrap();
    let y = overlap_convex(c, c, Quat::IDENTITY, -t, sc).unwrap();
    assert!((x.area_vector + y.area_vector).length() < 1e-15);
}

#[test]
fn separated_and_touching() {
    let sc = &mut ClipScratch::default();
    let c = poly(&cube());
    let ico = poly(&icosahedron().map(|v| v * 0.4));
    // Far apart; bounding spheres overlapping but separated by a face plane.
    assert!(overlap_convex(&c, &c, Quat::IDENTITY, Vec3::new(3.0, 0.0, 0.0), sc).is_none());
    assert!(overlap_convex(&c, &c, Quat::IDENTITY, Vec3::new(1.05, 0.2, 0.3), sc).is_none());
    // Exactly touching: face on face, face on shifted face, edge on face, vertex on face,
    // edge on edge.
    let s2 = 0.5 * 2f64.sqrt();
    let s3 = 0.5 * 3f64.sqrt();
    let qv = Quat::from_rotation_arc(Vec3::splat(-1.0).normalize(), -Vec3::Z);
    let qe = Quat::from_rotation_y(FRAC_PI_4);
    let qz = Quat::from_rotation_z(FRAC_PI_4);
    let touching = [
        (Quat::IDENTITY, Vec3::new(0.0, 0.0, 1.0)),
        (Quat::IDENTITY, Vec3::new(0.3, 0.7, 1.0)),
        (Quat::IDENTITY, Vec3::new(1.0, 1.0, 1.0)),
        (qe, Vec3::new(0.0, 0.1, 0.5 + s2)),
        (qv, Vec3::new(0.1, 0.2, 0.5 + s3)),
        (qz * qe, Vec3::new(0.5 + s2, 0.0, 0.5 + s2) * 1.0),
    ];
    for (q, t) in touching {
        for (a, b, q, t) in [(&c, &c, q, t), (&c, &c, q.inverse(), -(q.inverse() * t))] {
            let ov = overlap_convex(a, b, q, t, sc);
            assert!(ov.is_none() || ov.unwrap().volume < 1e-14, "{ov:?}");
        }
    }
    // Creeping through contact: continuous, no NaN, zero before.
    let mut last = 0.0;
    for k in 0..200 {
        let gap = 1e-9 * (100.0 - k as f64);
        let t = Vec3::new(0.1, 0.2, 0.4 + 0.4 * 1.902_113_032_590_307 + gap);
        let ov = overlap_convex(&c, &ico, rot(0.2, 0.3, 0.4), t, sc);
        let v = ov.map_or(0.0, |o| {
            assert!(o.volume.is_finite() && o.centroid.is_finite() && o.area_vector.is_finite());
            o.volume
        });
        assert!(v >= last * (1.0 - 1e-9), "{k}: {v} < {last}");
        last = v;
    }
}

#[test]
fn near_parallel_and_degenerate_poses() {
    let sc = &mut ClipScratch::default();
    // Faces tilted by tiny angles, vertices on vertices, edges on edges: finite, close to the
    // aligned result, and the two orders agree.
    let c = poly(&cube());
    let delta = 0.01;
    for ang in [0.0, 1e-15, 1e-12, 1e-9, 1e-6] {
        for q in [Quat::from_rotation_x(ang), rot(ang, -ang, 0.5 * ang)] {
            for t in [
                Vec3::new(0.0, 0.0, 1.0 - delta),
                Vec3::new(1.0, 0.0, 1.0 - delta),
                Vec3::new(1.0 - delta, 1.0 - delta, 1.0 - delta),
            ] {
                let ov = overlap_convex(&c, &c, q, t, sc);
                let qi = q.inverse();
                let o2 = overlap_convex(&c, &c, qi, -(qi * t), sc);
                let e = (Vec3::ONE - t.abs()).max(Vec3::ZERO);
                let v = e.x * e.y * e.z;
                if v == 0.0 {
                    assert!(ov.is_none_or(|o| o.volume < 1e-6 * delta), "{ov:?}");
                    continue;
                }
                let (ov, o2) = (ov.unwrap(), o2.unwrap());
                assert!(
                    rel(ov.volume, v) < 10.0 * ang / delta + 1e-9,
                    "{ang} {t:?}: {}",
                    ov.volume
                );
                assert!(rel(o2.volume, ov.volume) < 1e-9);
                assert!(ov.centroid.is_finite() && ov.area_vector.is_finite());
            }
        }
    }
    // Random fuzz with poses snapped to coarse values (many exact coincidences).
    let ico = poly(&icosahedron().map(|v| v * 0.5));
    let vico = mass_properties(&icosahedron().map(|v| v * 0.5)).volume;
    for i in 0..2000 {
        let f = i as f64;
        let snap = |x: f64| (x * 4.0).round() / 4.0;
        let q = rot(
            snap(f.sin() * 3.0) * FRAC_PI_4,
            snap((0.7 * f).cos() * 2.0) * FRAC_PI_4,
            0.0,
        );
        let t = Vec3::new(snap((0.31 * f).sin()), snap((0.17 * f).cos()), snap((0.53 * f).sin())) * 1.2;
        for (a, b, vmin) in [(&c, &c, 1.0), (&c, &ico, 1.0), (&ico, &c, 1.0), (&ico, &ico, vico)] {
            // Closed clipped surface (no cap lost), and the same volume either way round.
            let mut cl = ClipScratch::default();
            if cl.clip_pair(a, b, q, t, &mut { NO_WITNESS }) {
                let (sa, sb, ss) = per_kind_areas(&cl);
                assert!((sa + sb + ss).length() < 1e-12, "{i}: open clipped surface");
            }
            let qi = q.inverse();
            let (x, y) = (overlap_convex(a, b, q, t, sc), overlap_convex(b, a, qi, -(qi * t), sc));
            let (vx, vy) = (x.map_or(0.0, |o| o.volume), y.map_or(0.0, |o| o.volume));
            assert!((vx - vy).abs() <= 1e-12 * vx.max(vy) + 1e-15, "{i}: {x:?} vs {y:?}");
            if let Some(o) = x {
                assert!(o.volume.is_finite() && o.centroid.is_finite() && o.area_vector.is_finite());
                assert!(o.volume <= vmin * (1.0 + 1e-12), "{i} {q:?} {t:?} {o:?}");
                // The centroid lies inside both bodies.
                let cb = q.inverse() * (o.centroid - t);
                let e = 1e-9;
                assert!(a.faces.iter().all(|fa| fa.normal.dot(o.centroid) - fa.offset < e));
                assert!(b.faces.iter().all(|fb| fb.normal.dot(cb) - fb.offset < e));
            }
        }
    }
}

/// Reference: A clipped by every plane of B, no early exit, no restriction.
fn overlap_by_all_planes(a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3) -> Option<Overlap> {
    let mut c = ClipScratch::default();
    c.load(a, 0.0);
    let eps = CLIP_TOLERANCE * a.bounding_radius.min(b.bounding_radius);
    for f in &b.faces {
        let n = q * f.normal;
        if let Clip::Empty = c.clip(n, f.offset + n.dot(t), eps) {
            return None;
        }
    }
    c.integrate()
}

#[test]
fn early_exits_and_restriction_change_nothing() {
    let sc = &mut ClipScratch::default();
    // The slab restriction (faces of A above B's lowest point along the line of centres,
    // planes of B below A's highest), the virtual first cut and the bounding-sphere skips
    // against plain clipping by all of B's planes, near contact where they matter.
    let shapes = [
        poly(&cube()),
        poly(&icosahedron().map(|v| v * 0.4)),
        poly(&box_mesh(1.2, 0.5, 0.3)),
        poly(&icosphere(2, 0.6)),
        poly(&read_stl("polyhedron.stl").map(|v| v * 700.0)),
    ];
    let (mut n_some, mut n_none, mut worst) = (0, 0, (0.0f64, 0.0));
    for i in 0..1500 {
        let f = i as f64;
        let (a, b) = (&shapes[i % 5], &shapes[(i / 5) % 5]);
        let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
        let dir = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()).normalize();
        // Distances around the touching one (found by bisection on the reference).
        let (mut lo, mut hi) = (0.0, a.bounding_radius + b.bounding_radius);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if overlap_by_all_planes(a, b, q, dir * mid).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t = dir * (lo * (1.0 + 0.02 * ((0.77 * f).sin())));
        let (x, y) = (overlap_convex(a, b, q, t, sc), overlap_by_all_planes(a, b, q, t));
        match (x, y) {
            (Some(x), Some(y)) => {
                n_some += 1;
                let e = rel(x.volume, y.volume)
                    .max((x.centroid - y.centroid).length() / a.bounding_radius)
                    .max((x.area_vector - y.area_vector).length() / y.area_vector.length());
                if e > worst.0 {
                    worst = (e, y.volume / a.bounding_radius.powi(3));
                }
            }
            (None, None) => n_none += 1,
            (x, y) => {
                // Allowed only at a vanishing overlap (within the margins).
                let v = x.or(y).unwrap().volume;
                assert!(v < 1e-12 * a.bounding_radius.powi(3), "pose {i}: {x:?} vs {y:?}");
            }
        }
    }
    println!(
        "restricted vs full clipping: {n_some} overlapping, {n_none} apart, worst rel difference {:e} (at V/r³ = \
         {:e})",
        worst.0, worst.1
    );
    assert!(n_some > 500 && n_none > 300 && worst.0 < 1e-9);
}
