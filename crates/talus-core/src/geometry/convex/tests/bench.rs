//! The icosahedra bench's recorded contact poses: sanity, remembered faces, and timing tools.

use super::*;

/// The bench's real contact poses (`bench/icosahedra/poses.txt`) and its shape.
fn bench_poses() -> (ConvexPolyhedron, Vec<(Quat, Vec3)>) {
    let shape = crate::shape::MeshShape::new(&read_stl("icosahedron.stl").map(|v| v * 2.0), 4.0);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../bench/icosahedra/poses.txt");
    let poses = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (Quat::from_xyzw(v[0], v[1], v[2], v[3]), Vec3::new(v[4], v[5], v[6]))
        })
        .collect();
    (shape.convex.unwrap(), poses)
}

#[test]
fn bench_poses_overlap_as_bodies_in_a_bed() {
    let sc = &mut ClipScratch::default();
    // Sanity of the replay file: about half the listed pairs of a settled bed touch, with
    // overlaps far below a body's volume, and either order of the bodies agrees.
    let (p, poses) = bench_poses();
    let vol = mass_properties(&read_stl("icosahedron.stl").map(|v| v * 2.0)).volume;
    let mut n = 0;
    for &(q, t) in &poses {
        let qi = q.inverse();
        let (x, y) = (
            overlap_convex(&p, &p, q, t, sc),
            overlap_convex(&p, &p, qi, -(qi * t), sc),
        );
        assert_eq!(x.is_some(), y.is_some());
        if let (Some(x), Some(y)) = (x, y) {
            n += 1;
            assert!(x.volume < 0.01 * vol && rel(x.volume, y.volume) < 1e-9);
        }
    }
    assert!(n > poses.len() / 4 && n < poses.len(), "{n} of {}", poses.len());
}

#[test]
fn a_remembered_face_changes_no_result() {
    let sc = &mut ClipScratch::default();
    // Each of the bench's poses reached from a farther one (as a pair closes in between two
    // steps), then again (it has not moved), and with the witness left by the previous,
    // unrelated pose: the same result as without a witness (bit for bit where they are
    // apart; to round-off where a remembered reference face leads the clipping).
    let (p, poses) = bench_poses();
    let vol = mass_properties(&read_stl("icosahedron.stl").map(|v| v * 2.0)).volume;
    let (mut kept, mut apart, mut worst) = (0, 0, 0.0f64);
    let mut stale = NO_WITNESS;
    let mut same = |x: Option<Overlap>, y: Option<Overlap>| match (x, y) {
        (Some(x), Some(y)) => {
            let e = rel(x.volume, y.volume)
                .max((x.centroid - y.centroid).length() / p.bounding_radius)
                .max((x.area_vector - y.area_vector).length() / y.area_vector.length());
            worst = worst.max(e);
        }
        (None, None) => {}
        // only at a vanishing overlap (within the clipping tolerance)
        (x, y) => assert!(x.or(y).unwrap().volume < 1e-12 * vol, "{x:?} vs {y:?}"),
    };
    for &(q, t) in &poses {
        let exact = overlap_convex(&p, &p, q, t, sc);
        let mut w = NO_WITNESS;
        overlap_convex_with(&p, &p, q, t * 1.02, &mut w, sc);
        same(overlap_convex_with(&p, &p, q, t, &mut w, sc), exact);
        let before = w;
        same(overlap_convex_with(&p, &p, q, t, &mut w, sc), exact);
        if exact.is_none() {
            apart += 1;
            // a face that separates them still does
            kept += (before != NO_WITNESS && w == before) as usize;
            assert_eq!(overlap_convex_with(&p, &p, q, t, &mut w, sc), None);
        }
        same(overlap_convex_with(&p, &p, q, t, &mut stale, sc), exact);
    }
    println!("remembered faces: {kept} of {apart} separations kept, worst rel difference {worst:e}");
    // most separations are found by a face (the rest by clipping to nothing)
    assert!(kept * 10 > apart * 6 && worst < 1e-9, "{kept} of {apart}, {worst:e}");
    // a witness that is not a face of the body is ignored
    let (q, t) = poses[0];
    assert_eq!(
        overlap_convex_with(&p, &p, q, t, &mut 12345, sc),
        overlap_convex(&p, &p, q, t, sc)
    );
}

/// Replays the bench's poses: time per call, overlapping and apart. A measuring tool, not
/// a check: `cargo test --release -p talus-core replay_bench_poses -- --ignored --nocapture`;
/// for instruction and branch-miss counts, which the shared machine's load does not move,
/// run the test binary under `valgrind --tool=cachegrind --branch-sim=yes` with
/// `REPLAY_ROUNDS=0` and `=5` and take the difference (`REPLAY_SET=some` or `none`: only the
/// overlapping or the separated poses; `REPLAY_WITNESS=1`: each pose keeps what it remembered
/// from the last round, as a pair between steps).
#[test]
#[ignore]
fn replay_bench_poses() {
    let sc = &mut ClipScratch::default();
    let (p, poses) = bench_poses();
    let rounds: usize = std::env::var("REPLAY_ROUNDS").map_or(300, |v| v.parse().unwrap());
    let some: Vec<_> = poses
        .iter()
        .copied()
        .filter(|&(q, t)| overlap_convex(&p, &p, q, t, sc).is_some())
        .collect();
    let none: Vec<_> = poses
        .iter()
        .copied()
        .filter(|&(q, t)| overlap_convex(&p, &p, q, t, sc).is_none())
        .collect();
    // REPLAY_SET=some or none times only that set (for instruction counts of one kind)
    let only = std::env::var("REPLAY_SET").ok();
    let mut time = |set: &[(Quat, Vec3)], name: &str| {
        // the fastest of many short rounds: the least disturbed by other tenants
        let mut best = f64::INFINITY;
        let rounds = if only.as_deref().is_some_and(|o| o != name) {
            0
        } else {
            rounds
        };
        // REPLAY_WITNESS=1: each pose keeps its witness from round to round (as a pair from
        // step to step; a first, uncounted, call seeds it)
        let remember = std::env::var("REPLAY_WITNESS").is_ok_and(|v| v == "1");
        let mut witness = vec![NO_WITNESS; set.len()];
        if remember {
            for (&(q, t), w) in set.iter().zip(witness.iter_mut()) {
                overlap_convex_with(&p, &p, q, t, w, sc);
            }
        }
        for _ in 0..rounds {
            if !remember {
                witness.fill(NO_WITNESS);
            }
            let start = std::time::Instant::now();
            let mut acc = 0.0;
            for (&(q, t), w) in set.iter().zip(witness.iter_mut()) {
                acc += overlap_convex_with(&p, &p, q, std::hint::black_box(t), w, sc).map_or(0.0, |o| o.volume);
            }
            std::hint::black_box(acc);
            best = best.min(start.elapsed().as_secs_f64() / set.len() as f64);
        }
        best * 1e9
    };
    println!(
        "replay: {} poses; overlapping ({}) {:.0} ns per call, apart ({}) {:.0} ns per call",
        poses.len(),
        some.len(),
        time(&some, "some"),
        none.len(),
        time(&none, "none")
    );
}

#[test]
fn cost_per_call() {
    let sc = &mut ClipScratch::default();
    use std::time::Instant;
    let cases = [
        ("icosahedron.stl", read_stl("icosahedron.stl")),
        ("polyhedron.stl", read_stl("polyhedron.stl")),
    ];
    for (name, m) in &cases {
        let p = poly(m);
        let r = p.bounding_radius;
        for (what, gap) in [("in contact (δ = 2% r)", -0.02), ("near miss (gap 2% r)", 0.02)] {
            // Contact along a generic direction: find the touching distance by bisection.
            let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
            let q = rot(0.3, 0.5, 0.7);
            let (mut lo, mut hi) = (0.0, 2.0 * r);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if overlap_convex(&p, &p, q, axis * mid, sc).is_some() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let t = axis * (lo + gap * r);
            // Best of 7 rounds (the machine is shared).
            let n = 4000;
            let mut dt = f64::INFINITY;
            let mut v = 0.0;
            for _ in 0..7 {
                let start = Instant::now();
                let mut acc = 0.0;
                for _ in 0..n {
                    acc += overlap_convex(&p, &p, q, std::hint::black_box(t), sc).map_or(0.0, |o| o.volume);
                }
                dt = dt.min(start.elapsed().as_secs_f64() / n as f64);
                v = acc / n as f64;
            }
            println!(
                "cost: {name} ({} faces) {what}: {:.2} us per overlap_convex (V/r³ = {:.3e})",
                p.faces.len(),
                dt * 1e6,
                v / r.powi(3)
            );
        }
    }
}
