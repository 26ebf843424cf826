//! Mesh particles against wall meshes (docs/volumetric-model.md, "Wall meshes"): one volumetric
//! contact per flat patch, its pieces behind each triangle summed, or the plane's contact where
//! only faces of one plane are in reach. A flat mesh of many triangles is the plane it lies in
//! (bit for bit; to round-off across a seam where the triangles are met one by one), also when
//! the mesh moves; a body across coplanar edges makes one contact; an
//! icosahedron in a box's inside corner makes one contact per face it touches, settles, and
//! gains no energy; a state restored mid-run continues with the same bits.

use std::sync::Arc;
use talus_core::contact::{ContactOptions, MeshModel};
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::primitives::{flat_grid, icosphere};
use talus_core::mesh::TriMesh;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::shape::{MeshShape, Shape};
use talus_core::wall::{Motion, Wall, WallMotion};
use talus_core::{Quat, SimConfig, Simulation, Vec3};

const R: f64 = 0.005;
const RHO: f64 = 2500.0;
const G: f64 = 9.81;

fn shape() -> Arc<MeshShape> {
    let s = MeshShape::new(&icosphere(0, R), 4.0);
    assert!(s.convex.is_some());
    Arc::new(s)
}

/// One body, its start.
#[derive(Clone, Copy)]
struct Start {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    turn: Quat,
}

fn sim(shape: &Arc<MeshShape>, bodies: &[Start], walls: Vec<Wall>, model: MeshModel) -> Simulation {
    sim_g(shape, bodies, walls, model, Vec3::new(0.0, -G, 0.0))
}

fn sim_g(shape: &Arc<MeshShape>, bodies: &[Start], walls: Vec<Wall>, model: MeshModel, gravity: Vec3) -> Simulation {
    let materials = vec![
        Material {
            name: "grain".into(),
            density: RHO,
            youngs_modulus: 2e7,
            poisson_ratio: 0.3,
        },
        Material {
            name: "wall".into(),
            density: 1.0,
            youngs_modulus: f64::INFINITY,
            poisson_ratio: 0.3,
        },
    ];
    let inter = Interaction {
        restitution: 0.5,
        friction: 0.5,
        rolling_friction: 0.0,
    };
    let table = PairTable::new(&materials, |_, _| inter);
    let mut p = Particles::default();
    for (k, b) in bodies.iter().enumerate() {
        let init = ParticleInit {
            id: k as u64 + 1,
            pos: b.pos,
            vel: b.vel,
            omega: b.omega,
            orient: shape.body_orientation(b.turn),
            radius: shape.bounding_radius,
            density: RHO,
            material: 0,
            shape: 0,
            fixed: false,
        };
        p.push_rigid(&init, RHO * shape.volume, RHO * shape.unit_inertia);
    }
    let cfg = SimConfig {
        dt: 1e-5,
        gravity,
        skin: 0.2 * R,
        domain: None,
        contact: ContactOptions {
            mesh_model: model,
            ..Default::default()
        },
        sort_every: 0,
    };
    Simulation::new(cfg, materials, table, p, walls).with_shapes(vec![Shape::Mesh(shape.clone())])
}

/// A tumbling icosahedron thrown onto the floor y = 0: it lands on a corner, bounces, slides
/// and rolls some ten diameters.
fn thrown(x: f64, z: f64) -> Start {
    Start {
        pos: Vec3::new(x, 1.6 * R, z),
        vel: Vec3::new(0.35, -0.3, 0.12),
        omega: Vec3::new(12.0, -30.0, 45.0),
        turn: Quat::from_axis_angle(Vec3::new(0.3, 1.0, -0.5).normalize(), 0.7),
    }
}

/// The largest difference of position, velocity and spin over `steps`, each relative to its
/// peak over the run, between two runs stepped side by side; `each` sees both runs after every
/// step.
fn max_rel_diff(
    a: &mut Simulation,
    b: &mut Simulation,
    steps: u64,
    mut each: impl FnMut(&Simulation, &Simulation),
) -> f64 {
    let (mut diff, mut peak) = ([0.0f64; 3], [0.0f64; 3]);
    for _ in 0..steps {
        a.step();
        b.step();
        each(a, b);
        let (p, q) = (a.particles(), b.particles());
        for (k, (u, v)) in [(p.pos[0], q.pos[0]), (p.vel[0], q.vel[0]), (p.omega[0], q.omega[0])]
            .into_iter()
            .enumerate()
        {
            diff[k] = diff[k].max((u - v).length());
            peak[k] = peak[k].max(u.length()).max(v.length());
        }
    }
    (0..3).map(|k| diff[k] / peak[k]).fold(0.0, f64::max)
}

#[test]
fn a_flat_mesh_of_many_triangles_is_the_plane_and_makes_one_contact() {
    let shape = shape();
    // cells of 2.5 mm under a body 10 mm across: it always spans several triangles
    // the flat grid, and the same with its half x > 0 tilted by 1e-13 rad: one patch still, but
    // near the seam the triangles in reach differ in normal, so the body is met triangle by
    // triangle there (the pieces summed) and as the plane elsewhere
    let mut seamed = flat_grid(0.1, 80, |i, k| (i * 7 + k * 3) % 5 < 2);
    for v in &mut seamed.vertices {
        if v.x > 0.0 {
            v.y += 1e-13 * v.x;
        }
    }
    for (model, grid) in [
        (
            MeshModel::Volumetric,
            flat_grid(0.1, 80, |i, k| (i * 7 + k * 3) % 5 < 2),
        ),
        (
            MeshModel::VolumetricHertz,
            flat_grid(0.1, 80, |i, k| (i * 7 + k * 3) % 5 < 2),
        ),
        (MeshModel::Volumetric, seamed.clone()),
    ] {
        let start = [thrown(-0.02, 0.013)];
        let mut plane = sim(&shape, &start, vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)], model);
        let mut mesh = sim(&shape, &start, vec![Wall::mesh(&grid, 0.99999, 1)], model);
        let mut most = 0;
        let mut touched = 0u64;
        let d = max_rel_diff(&mut plane, &mut mesh, 15_000, |a, b| {
            let (a, b) = (a.stats().contacts, b.stats().contacts);
            assert_eq!(a, b, "the mesh makes as many contacts as the plane");
            most = most.max(b);
            touched += (b > 0) as u64;
        });
        assert!(d < 1e-9, "{model:?}: flat mesh against plane differs by {d:e}");
        assert_eq!(most, 1);
        assert!(touched > 1000, "the body rests or rolls on the floor ({touched} steps)");
        let x = mesh.particles().pos[0];
        assert!(x.x > 0.0, "the body rolled across many cells: x = {}", x.x);
        let v = mesh.particles().vel[0].length();
        println!("{model:?}: max rel diff {d:.2e}, in touch {touched} steps, ends at {x:?}, |v| {v:.2e}");
    }
}

#[test]
fn a_body_over_one_triangle_gets_the_plane_bits() {
    let shape = shape();
    // two triangles meeting on the diagonal x = z; the body stays well on one side of it
    let grid = flat_grid(0.5, 1, |_, _| true);
    let start = [thrown(0.1, -0.1)];
    let mut plane = sim(
        &shape,
        &start,
        vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
        MeshModel::Volumetric,
    );
    let mut mesh = sim(
        &shape,
        &start,
        vec![Wall::mesh(&grid, 0.99999, 1)],
        MeshModel::Volumetric,
    );
    let mut touched = 0;
    for _ in 0..4000 {
        plane.step();
        mesh.step();
        let (p, q) = (plane.particles(), mesh.particles());
        assert_eq!((p.pos[0], p.vel[0], p.omega[0]), (q.pos[0], q.vel[0], q.omega[0]));
        touched += mesh.stats().contacts;
    }
    assert!(touched > 500, "in touch for {touched} steps");
}

#[test]
fn a_moving_flat_mesh_is_the_moving_plane() {
    let shape = shape();
    let grid = flat_grid(0.1, 60, |i, k| (i + k) % 2 == 0);
    let start = [thrown(0.0, 0.0)];
    let motions = [
        Motion::Translate {
            velocity: Vec3::new(-0.2, 0.0, 0.05),
        },
        Motion::Rotate {
            origin: Vec3::new(0.01, 0.0, -0.02),
            axis: Vec3::Y,
            omega: 3.0,
        },
    ];
    for motion in motions {
        let mut plane = sim(
            &shape,
            &start,
            vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
            MeshModel::Volumetric,
        );
        let mut mesh = sim(
            &shape,
            &start,
            vec![Wall::mesh(&grid, 0.99999, 1)],
            MeshModel::Volumetric,
        );
        for s in [&mut plane, &mut mesh] {
            s.set_wall_motion(
                0,
                Some(WallMotion {
                    motion,
                    start: 0.0,
                    stop: f64::INFINITY,
                }),
            )
            .unwrap();
        }
        let d = max_rel_diff(&mut plane, &mut mesh, 8000, |a, b| {
            assert_eq!(a.stats().contacts, b.stats().contacts)
        });
        assert!(
            d < 1e-9,
            "{motion:?}: moving flat mesh against moving plane differs by {d:e}"
        );
    }
}

/// The inside corner of a box, x, y, z ≥ 0: the floor y = 0 and the walls x = 0 and z = 0,
/// each a square of side `l` cut into two triangles (normals into the box).
fn inside_corner(l: f64) -> TriMesh {
    let v = |x: f64, y: f64, z: f64| Vec3::new(x * l, y * l, z * l);
    let vertices = vec![
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.0, 1.0, 0.0),
        v(0.0, 0.0, 1.0),
        v(1.0, 1.0, 0.0),
        v(0.0, 1.0, 1.0),
        v(1.0, 0.0, 1.0),
    ];
    // floor: 0 3 6 1; wall x = 0: 0 2 5 3; wall z = 0: 0 1 4 2
    let quads = [[0, 3, 6, 1], [0, 2, 5, 3], [0, 1, 4, 2]];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriMesh { vertices, triangles }
}

/// Kinetic and potential energy of body 0 under gravity `g`.
fn energy(sim: &Simulation, g: Vec3) -> f64 {
    let p = sim.particles();
    let i = 0;
    let w = p.omega[i];
    // the body's inertia in the world frame from the principal moments
    let rot = p.orient[i];
    let wb = rot.inverse() * w;
    let ib = p.inertia[i];
    0.5 * p.mass[i] * p.vel[i].length_squared() + 0.5 * (ib.x * wb.x * wb.x + ib.y * wb.y * wb.y + ib.z * wb.z * wb.z)
        - p.mass[i] * g.dot(p.pos[i])
}

/// An icosahedron thrown into a box's inside corner, gravity pointing into it: with both mesh
/// models the corner mesh gives the three planes' result over the first 1.5 s (the pieces
/// behind each face stop at the other faces, which a body in the corner never reaches past);
/// the body never gains energy, never makes more contacts than the faces it touches, and comes
/// to rest on two or three of them. Under eq. 7 some starts creep along the floor–wall edge for
/// seconds, losing energy all the while, before they stop (docs/volumetric-model.md, "Known
/// limits"): those run on alone up to 10 s.
#[test]
fn an_icosahedron_in_an_inside_corner_settles_with_one_contact_per_face_and_gains_no_energy() {
    let shape = shape();
    let corner = Wall::mesh(&inside_corner(0.05), 0.99999, 1);
    let planes = vec![
        Wall::plane(Vec3::ZERO, Vec3::Y, 1),
        Wall::plane(Vec3::ZERO, Vec3::X, 1),
        Wall::plane(Vec3::ZERO, Vec3::Z, 1),
    ];
    // gravity into the corner, so that the body comes to rest against all three faces
    let g = G * Vec3::new(-0.4, -1.0, -0.3).normalize();
    for model in [MeshModel::Volumetric, MeshModel::VolumetricHertz] {
        for (k, turn) in [0.0, 0.9, 2.1].into_iter().enumerate() {
            let start = [Start {
                pos: Vec3::new(1.3 * R, 2.5 * R, 1.4 * R),
                vel: Vec3::new(-0.2, -0.1, -0.15),
                omega: Vec3::new(5.0, -3.0, 8.0),
                turn: Quat::from_axis_angle(Vec3::new(1.0, 0.4, -0.2).normalize(), turn),
            }];
            let mut s = sim_g(&shape, &start, vec![corner.clone()], model, g);
            let mut three = sim_g(&shape, &start, planes.clone(), model, g);
            let e0 = energy(&s, g);
            let (mut peak, mut most): (f64, usize) = (0.0, 0);
            let d = max_rel_diff(&mut s, &mut three, 150_000, |a, _| {
                most = most.max(a.stats().contacts);
                peak = peak.max(energy(a, g) - e0);
            });
            // at rest: below 1e-4 m/s at every check over 0.1 s
            let (e_mid, mut creep, mut still) = (energy(&s, g), 0.0, 0);
            while still < 10 && s.time() < 10.0 {
                s.advance(1000);
                most = most.max(s.stats().contacts);
                peak = peak.max(energy(&s, g) - e0);
                still = if s.particles().vel[0].length() < 1e-4 {
                    still + 1
                } else {
                    0
                };
                creep = s.time() - 1.5;
            }
            let p = s.particles();
            let (x, v) = (p.pos[0], p.vel[0].length());
            let contacts = s.stats().contacts;
            println!(
                "{model:?} start {k}: rests at {x:?} {creep:.2} s after 1.5 s, |v| {v:.1e}, {contacts} contacts \
                 (at most {most}), energy above start {peak:.2e} J of {e0:.2e}, corner mesh against planes {d:.1e}"
            );
            assert!(s.instability().is_none());
            assert!(d < 1e-9, "the corner mesh is the three planes: {d:e}");
            assert!(most <= 3, "never more contacts than faces: {most}");
            assert!(x.min_element() > 0.5 * R, "the body stays inside the box: {x:?}");
            assert!(peak <= 1e-6 * e0.abs(), "no energy gained: {peak:e} J of {e0:e}");
            assert!(energy(&s, g) <= e_mid + 1e-6 * e0.abs(), "the creep loses energy");
            assert!(still == 10 && v < 1e-4, "settled: |v| = {v:e}");
            assert!((2..=3).contains(&contacts), "one contact per face touched: {contacts}");
        }
    }
}

#[test]
fn a_restored_state_continues_with_the_same_bits_on_a_wall_mesh() {
    let shape = shape();
    let grid = flat_grid(0.1, 40, |i, k| (i * k) % 3 == 0);
    let start = [thrown(-0.01, 0.0), thrown(0.01, 0.004)];
    let mut a = sim(
        &shape,
        &start,
        vec![Wall::mesh(&grid, 0.99999, 1)],
        MeshModel::Volumetric,
    );
    a.advance(3000);
    let mid = a.state();
    a.advance(3000);
    let mut b = sim(
        &shape,
        &start,
        vec![Wall::mesh(&grid, 0.99999, 1)],
        MeshModel::Volumetric,
    );
    b.restore(&mid).unwrap();
    b.advance(3000);
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.particles().omega, b.particles().omega);
    assert!(a.stats().contacts > 0);
}
