//! A sphere against a convex mesh particle: the contact of LIGGGHTS's mesh walls
//! (docs/sphere-physics.md §7.4) on the body's surface, which moves with the body. For a convex
//! body the nearest surface point to the sphere's centre is unique, so a pair has one contact
//! whatever the triangulation: face, edge or corner of the polygon faces (coplanar triangles
//! merged, `convex::ConvexPolyhedron`), each shared edge and corner once by construction.

use super::convex::ConvexPolyhedron;
use crate::{Real, Vec3};

/// The point of the surface of `a` (in its frame) nearest to `y`, and whether `y` lies outside
/// the body. Outside, the nearest point lies on a face whose plane `y` is in front of: its foot
/// when that falls inside the face (then no other point is nearer, the body lying behind the
/// plane), else the nearest point of the face's boundary. Inside (a centre that went through
/// the surface), the foot on the nearest face plane.
pub fn nearest(a: &ConvexPolyhedron, y: Vec3) -> (Vec3, bool) {
    let (mut best, mut best_d2) = (y, Real::INFINITY);
    let (mut deepest, mut deepest_s) = (y, Real::NEG_INFINITY);
    for f in &a.faces {
        let s = f.normal.dot(y) - f.offset;
        let foot = y - f.normal * s;
        if s <= 0.0 {
            if s > deepest_s {
                (deepest, deepest_s) = (foot, s);
            }
            continue;
        }
        let corner = |k: usize| a.vertices[f.vertices[k % f.vertices.len()] as usize];
        let inside = (0..f.vertices.len()).all(|k| {
            let (u, v) = (corner(k), corner(k + 1));
            (v - u).cross(foot - u).dot(f.normal) >= 0.0
        });
        if inside {
            return (foot, true);
        }
        for k in 0..f.vertices.len() {
            let (_, q) = super::nearest_on_segment(corner(k), corner(k + 1), y);
            let d2 = q.distance_squared(y);
            if d2 < best_d2 {
                (best, best_d2) = (q, d2);
            }
        }
    }
    if best_d2.is_finite() {
        (best, true)
    } else {
        (deepest, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::cuboid;

    fn unit_box() -> ConvexPolyhedron {
        // the box [0, 2] × [0, 1] × [0, 1] about its centre
        let mut m = cuboid(2.0, 1.0, 1.0);
        for v in &mut m.vertices {
            *v -= Vec3::new(1.0, 0.5, 0.5);
        }
        ConvexPolyhedron::from_mesh(&m).unwrap()
    }

    #[test]
    fn faces_edges_corners_and_inside() {
        let b = unit_box();
        // above the top face: its foot
        assert_eq!(nearest(&b, Vec3::new(0.3, 2.0, 0.1)), (Vec3::new(0.3, 0.5, 0.1), true));
        // beyond an edge: the edge point
        let (q, out) = nearest(&b, Vec3::new(2.0, 1.5, 0.2));
        assert!(out && (q - Vec3::new(1.0, 0.5, 0.2)).length() < 1e-15, "{q}");
        // beyond a corner: the corner
        let (q, out) = nearest(&b, Vec3::new(3.0, 3.0, 3.0));
        assert!(out && (q - Vec3::new(1.0, 0.5, 0.5)).length() < 1e-15, "{q}");
        // inside, nearest the top: the foot on the top
        let (q, out) = nearest(&b, Vec3::new(0.2, 0.4, 0.0));
        assert!(!out && (q - Vec3::new(0.2, 0.5, 0.0)).length() < 1e-15, "{q}");
    }
}
