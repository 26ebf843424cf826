//! Engulfed and nearly engulfed overlaps: one body inside the other, or poking out by a hair.
//! The vector area is then a small cap (or nothing); it must come from the cap itself, not from
//! the cancelling sum over the nearly closed rest of the surface.

use super::*;

/// A cube of edge `a` centred at the origin, turned so that its corner (1, 1, 1)·a/2 points
/// along +z.
fn corner_up(a: f64) -> (ConvexPolyhedron, Quat) {
    let q = Quat::from_rotation_arc(Vec3::ONE.normalize(), Vec3::Z);
    (poly(&box_mesh(a, a, a).map(|v| v - Vec3::splat(0.5 * a))), q)
}

#[test]
fn a_body_inside_another_is_one_region_without_area() {
    let sc = &mut ClipScratch::default();
    let big = poly(&box_mesh(1.0, 1.0, 1.0));
    let (small, q) = corner_up(0.1);
    for t in [Vec3::splat(0.5), Vec3::new(0.3, 0.6, 0.45)] {
        // small inside big, either way round
        let o = overlap_convex(&big, &small, q, t, sc).unwrap();
        assert!(rel(o.volume, 1e-3) < 1e-12, "{o:?}");
        assert!(vrel(o.centroid, t, 1.0) < 1e-14);
        assert!(o.area_vector.length() < 1e-15, "{o:?}");
        let o = overlap_convex(&small, &big, q.inverse(), q.inverse() * -t, sc).unwrap();
        assert!(rel(o.volume, 1e-3) < 1e-12, "{o:?}");
        assert!(o.area_vector.length() < 1e-15, "{o:?}");
    }
    // a body wholly inside a wall's solid
    let o = overlap_halfspace(&small, Vec3::Z, 1.0, sc).unwrap();
    assert!(rel(o.volume, 1e-3) < 1e-12 && o.area_vector.length() < 1e-15, "{o:?}");
}

#[test]
fn a_corner_poking_out_gives_the_cap_exactly() {
    let sc = &mut ClipScratch::default();
    let big = poly(&box_mesh(1.0, 1.0, 1.0));
    let (small, q) = corner_up(0.1);
    let reach = 0.05 * 3f64.sqrt(); // centre to corner
    let mut worst: f64 = 0.0;
    for eps in [1e-2, 1e-4, 1e-6, 1e-8] {
        // the corner eps above big's top face z = 1: the cap is an equilateral triangle of
        // side √6 eps, area (3√3/2) eps². S points from B (the small cube) into A: the force
        // on A pushes it down, away from the corner sticking out of its top, so S = −z × cap.
        let t = Vec3::new(0.5, 0.5, 1.0 + eps - reach);
        let o = overlap_convex(&big, &small, q, t, sc).unwrap();
        let cap = 1.5 * 3f64.sqrt() * eps * eps;
        let err = (o.area_vector - Vec3::new(0.0, 0.0, -cap)).length() / cap;
        worst = worst.max(err);
        // positions are known to ~1e-16 absolute, so the cap (side ~eps) to ~1e-16/eps
        // the cap's corners carry the rounding of coordinates of size 1 (~1e-16), so S is
        // known to ~1e-16/eps relative; the cancelling sum over the rest gave 1e-19 absolute,
        // 7e-8 relative at eps = 1e-6 and noise with a random direction below
        assert!(
            err < 1e-12 + 2e-15 / eps,
            "eps {eps}: S {:?}, cap {cap}, error {err}",
            o.area_vector
        );
        assert!(rel(o.volume, 1e-3 - cap * eps / 3.0) < 1e-12, "eps {eps}: {o:?}");
        // and the other way round (A the small cube): the same cap with the sign flipped
        let o = overlap_convex(&small, &big, q.inverse(), q.inverse() * -t, sc).unwrap();
        let s = q * o.area_vector;
        assert!(
            (s - Vec3::new(0.0, 0.0, cap)).length() / cap < 1e-12 + 2e-15 / eps,
            "eps {eps}: {s:?}"
        );
    }
    println!("nearly engulfed corner: worst relative error of S {worst:e}");
}
