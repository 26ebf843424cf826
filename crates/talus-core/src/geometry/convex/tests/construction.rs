//! Building polyhedra from meshes: merged faces, dropped corners, non-convex meshes refused.

use super::*;
use std::f64::consts::FRAC_PI_4;

#[test]
fn faces_are_merged_and_meshes_checked() {
    let c = poly(&box_mesh(1.0, 2.0, 3.0));
    assert_eq!(c.faces.len(), 6);
    assert_eq!(c.vertices.len(), 8);
    assert!(c.faces.iter().all(|f| f.vertices.len() == 4));
    assert!(rel(c.bounding_radius, 0.5 * 14f64.sqrt()) < 1e-12);
    let ico = poly(&icosahedron());
    assert_eq!((ico.faces.len(), ico.vertices.len()), (20, 12));
    let fine = icosphere(0, 1.0); // the icosahedron projected: 20 faces
    assert_eq!(poly(&fine).faces.len(), 20);
    let stl = read_stl("icosahedron.stl");
    let p = poly(&stl);
    assert_eq!(p.faces.len(), 20);
    let p = poly(&read_stl("polyhedron.stl"));
    assert_eq!(p.faces.len(), 320);
    let ico_stl = read_stl("icoSphere.stl");
    println!(
        "icoSphere.stl: {:?}",
        ConvexPolyhedron::from_mesh(&ico_stl).map(|p| p.faces.len())
    );
    for f in &p.faces {
        for v in &p.vertices {
            assert!(f.normal.dot(*v) - f.offset <= 1e-9 * p.bounding_radius);
        }
    }
    // Outward normals: every face plane has the centre behind it.
    assert!(p.faces.iter().all(|f| f.normal.dot(p.centre) < f.offset));
}

#[test]
fn subdivided_flat_faces_merge_and_collinear_corners_go() {
    let sc = &mut ClipScratch::default();
    // A cube whose every face is split into 4 triangles around its centre, plus edge
    // midpoints (each face a fan of 8 triangles around the centre): still 6 faces, 8 corners.
    let mut tris: Vec<[Vec3; 3]> = Vec::new();
    let dirs = [Vec3::X, Vec3::Y, Vec3::Z];
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let n = dirs[axis] * sign;
            let u = dirs[(axis + 1) % 3];
            let w = n.cross(u);
            let c = n * 0.5;
            let ring: Vec<Vec3> = (0..8)
                .map(|k| {
                    let ang = k as f64 * FRAC_PI_4;
                    let (x, y) = (ang.cos(), ang.sin());
                    let s = 0.5 / x.abs().max(y.abs());
                    c + u * (x * s) + w * (y * s)
                })
                .collect();
            for k in 0..8 {
                tris.push([c, ring[k], ring[(k + 1) % 8]]);
            }
        }
    }
    let (m, _) = repair::build(&tris).unwrap();
    let p = poly(&m);
    assert_eq!(p.faces.len(), 6);
    assert_eq!(p.vertices.len(), 8);
    assert!(p.faces.iter().all(|f| f.vertices.len() == 4));
    let ov = overlap_convex(&p, &p, Quat::IDENTITY, Vec3::new(0.0, 0.0, 0.9), sc).unwrap();
    assert!(rel(ov.volume, 0.1) < 1e-12);
}

#[test]
fn l_shape_is_not_convex() {
    let m = crate::mesh::primitives::l_prism(1.0);
    let err = ConvexPolyhedron::from_mesh(&m).unwrap_err();
    assert!(err.contains("not convex"), "{err}");
    assert!(!ConvexPolyhedron::is_convex(&m));
    assert!(ConvexPolyhedron::is_convex(&cube()));
    // Non-convex grains from the project's shapes.
    assert!(!ConvexPolyhedron::is_convex(&read_stl("Rock.stl")));
}
