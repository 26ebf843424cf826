//! Spheres against convex mesh particles (docs/sphere-physics.md §7.4 on the body's surface,
//! `simulation/forces/sphere_body.rs`): a sphere rolling over a flat face of a large fixed body
//! is the sphere on a plane (the face's two triangles are one polygon, so crossing the diagonal
//! is invisible); a sphere striking a free cube conserves momentum and angular momentum and
//! rebounds with the restitution of the pair's masses; a mixed bed is contained, comes to rest,
//! and has the same bits on one and two threads.

use std::sync::Arc;
use talus_core::contact::ContactOptions;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::primitives::{cuboid, icosphere};
use talus_core::mesh::TriMesh;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::shape::{MeshShape, Shape};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

const RHO: f64 = 2500.0;

fn materials() -> Vec<Material> {
    vec![
        Material {
            name: "glass".into(),
            density: RHO,
            youngs_modulus: 5e7,
            poisson_ratio: 0.3,
        },
        Material {
            name: "steel".into(),
            density: 7800.0,
            youngs_modulus: 2e11,
            poisson_ratio: 0.3,
        },
    ]
}

/// One particle: a sphere of `radius` (shape 0), or a body of mesh shape `shape` ≥ 1.
#[derive(Clone, Copy)]
struct Part {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    radius: f64,
    shape: u32,
    material: u32,
    fixed: bool,
}

fn sphere(pos: Vec3, vel: Vec3, radius: f64) -> Part {
    Part {
        pos,
        vel,
        omega: Vec3::ZERO,
        radius,
        shape: 0,
        material: 0,
        fixed: false,
    }
}

fn build(
    shapes: &[Arc<MeshShape>],
    parts: &[Part],
    walls: Vec<Wall>,
    gravity: Vec3,
    (e, mu): (f64, f64),
    dt: f64,
) -> Simulation {
    let mats = materials();
    let inter = Interaction {
        restitution: e,
        friction: mu,
        rolling_friction: 0.0,
    };
    let table = PairTable::new(&mats, |_, _| inter);
    let mut p = Particles::default();
    for (k, q) in parts.iter().enumerate() {
        let rho = mats[q.material as usize].density;
        let mut init = ParticleInit {
            id: k as u64 + 1,
            pos: q.pos,
            vel: q.vel,
            omega: q.omega,
            orient: Quat::IDENTITY,
            radius: q.radius,
            density: rho,
            material: q.material,
            shape: q.shape,
            fixed: q.fixed,
        };
        if q.shape == 0 {
            p.push(&init);
        } else {
            let s = &shapes[q.shape as usize - 1];
            init.orient = s.body_orientation(Quat::IDENTITY);
            init.radius = s.bounding_radius;
            p.push_rigid(&init, rho * s.volume, rho * s.unit_inertia);
        }
    }
    let cfg = SimConfig {
        dt,
        gravity,
        skin: 0.001,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    let mut all = vec![Shape::Sphere { radius: 0.004 }];
    all.extend(shapes.iter().map(|s| Shape::Mesh(s.clone())));
    Simulation::new(cfg, mats, table, p, walls).with_shapes(all)
}

fn shape(mesh: &TriMesh) -> Arc<MeshShape> {
    let s = MeshShape::new(mesh, 4.0);
    assert!(s.convex.is_some());
    Arc::new(s)
}

#[test]
fn a_sphere_rolling_over_a_large_fixed_body_is_the_sphere_on_a_plane() {
    // a fixed steel slab 0.3 × 0.04 × 0.3 m whose top face is y = 0; the sphere rolls down a
    // 15° slope (tilted gravity) across the face's diagonal
    let slab = shape(&cuboid(0.3, 0.04, 0.3));
    let th: f64 = 15f64.to_radians();
    let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
    let r = 0.005;
    for mu in [0.5, 0.1] {
        let ball = sphere(Vec3::new(-0.006, r, 0.0007), Vec3::new(0.0, 0.0, 0.004), r);
        let body = Part {
            pos: Vec3::new(0.0, -0.02, 0.0),
            vel: Vec3::ZERO,
            omega: Vec3::ZERO,
            radius: 0.0,
            shape: 1,
            material: 1,
            fixed: true,
        };
        let mut on_body = build(std::slice::from_ref(&slab), &[ball, body], vec![], g, (0.5, mu), 1e-6);
        let mut on_plane = build(
            &[],
            &[ball],
            vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
            g,
            (0.5, mu),
            1e-6,
        );
        let (mut diff, mut peak) = ([0.0f64; 2], [0.0f64; 2]);
        let mut crossed = false;
        for _ in 0..100_000 {
            on_body.step();
            on_plane.step();
            let (a, b) = (on_body.particles(), on_plane.particles());
            // the body is stored second or first: find the sphere by id
            let ia = (0..a.len()).find(|&k| a.id[k] == 1).unwrap();
            for (k, (u, v)) in [(a.pos[ia], b.pos[0]), (a.vel[ia], b.vel[0])].into_iter().enumerate() {
                diff[k] = diff[k].max((u - v).length());
                peak[k] = peak[k].max(v.length());
            }
            // through the face's centre, where its diagonals cross (its two triangles meet
            // along one of them)
            crossed |= a.pos[ia].x > a.pos[ia].z.abs();
        }
        let d = (diff[0] / peak[0]).max(diff[1] / peak[1]);
        let x = on_plane.particles().pos[0];
        println!("mu {mu}: body against plane {d:.2e} of the peaks; the sphere ends at {x:?}");
        assert!(crossed, "the path crosses the face's diagonal");
        assert!(x.x > 0.0, "it rolled: {x:?}");
        assert!(
            d < 1e-9,
            "mu {mu}: a large fixed body's face differs from the plane by {d:e}"
        );
    }
}

/// Total momentum and angular momentum about the origin (spheres: I ω; bodies: L).
fn momenta(s: &Simulation) -> (Vec3, Vec3) {
    let p = s.particles();
    let (mut lin, mut ang) = (Vec3::ZERO, Vec3::ZERO);
    for i in 0..p.len() {
        lin += p.mass[i] * p.vel[i];
        let spin = if p.rigid[i] {
            p.angmom[i]
        } else {
            p.inertia[i].x * p.omega[i]
        };
        ang += p.pos[i].cross(p.mass[i] * p.vel[i]) + spin;
    }
    (lin, ang)
}

#[test]
fn a_sphere_striking_a_free_cube_conserves_momentum_and_rebounds_with_the_restitution() {
    let cube = shape(&cuboid(0.02, 0.02, 0.02));
    let r = 0.004;
    for (offset, mu) in [(0.0, 0.0), (0.006, 0.5)] {
        let e = 0.6;
        let ball = sphere(
            Vec3::new(-0.0102 - r, offset, offset / 6.0),
            Vec3::new(0.5, 0.0, 0.0),
            r,
        );
        let body = Part {
            pos: Vec3::ZERO,
            vel: Vec3::ZERO,
            omega: Vec3::ZERO,
            radius: 0.0,
            shape: 1,
            material: 0,
            fixed: false,
        };
        let mut s = build(
            std::slice::from_ref(&cube),
            &[ball, body],
            vec![],
            Vec3::ZERO,
            (e, mu),
            1e-7,
        );
        let (l0, h0) = momenta(&s);
        let mut touched = false;
        for _ in 0..40_000 {
            s.step();
            touched |= s.stats().contacts > 0;
        }
        assert!(touched && s.stats().contacts == 0, "one collision, over");
        let (l1, h1) = momenta(&s);
        let p = s.particles();
        let (is, ib) = if p.rigid[0] { (1, 0) } else { (0, 1) };
        println!(
            "offset {offset}: momentum {:.1e}, angular momentum {:.1e} (relative), body spin {:?}",
            (l1 - l0).length() / l0.length(),
            (h1 - h0).length() / h0.length().max(l0.length() * 0.01),
            p.omega[ib]
        );
        assert!((l1 - l0).length() <= 1e-12 * l0.length(), "momentum");
        assert!((h1 - h0).length() <= 1e-12 * l0.length() * 0.01, "angular momentum");
        if offset == 0.0 {
            // head on through the centre, no friction: the normal velocities part with e
            let v_rel = p.vel[ib].x - p.vel[is].x;
            assert!(
                (v_rel / 0.5 - e).abs() < 0.03,
                "restitution {} against {e}",
                v_rel / 0.5
            );
            assert!(p.omega[ib].length() < 1e-9, "no spin from a central blow");
        } else {
            assert!(
                p.omega[ib].z.abs() > 1.0,
                "an eccentric blow spins the cube: {:?}",
                p.omega[ib]
            );
        }
    }
}

fn mixed_bed(threads_batches: u64) -> Simulation {
    let ico = shape(&icosphere(0, 0.005));
    let mut rng = Rng::new(7);
    let mut parts = Vec::new();
    for k in 0..40 {
        let (ix, iz, iy) = (k % 4, (k / 4) % 4, k / 16);
        let pos = Vec3::new(
            -0.018 + 0.012 * ix as f64 + 0.001 * rng.uniform(),
            0.008 + 0.012 * iy as f64,
            -0.018 + 0.012 * iz as f64 + 0.001 * rng.uniform(),
        );
        let vel = Vec3::new(rng.uniform() - 0.5, 0.0, rng.uniform() - 0.5) * 0.2;
        if k % 2 == 0 {
            parts.push(sphere(pos, vel, 0.004));
        } else {
            parts.push(Part {
                pos,
                vel,
                omega: Vec3::new(3.0, -2.0, 1.0),
                radius: 0.0,
                shape: 1,
                material: 0,
                fixed: false,
            });
        }
    }
    let h = 0.03;
    let walls = vec![
        Wall::plane(Vec3::ZERO, Vec3::Y, 1),
        Wall::plane(Vec3::new(-h, 0.0, 0.0), Vec3::X, 1),
        Wall::plane(Vec3::new(h, 0.0, 0.0), -Vec3::X, 1),
        Wall::plane(Vec3::new(0.0, 0.0, -h), Vec3::Z, 1),
        Wall::plane(Vec3::new(0.0, 0.0, h), -Vec3::Z, 1),
    ];
    let mut s = build(&[ico], &parts, walls, Vec3::new(0.0, -9.81, 0.0), (0.3, 0.5), 5e-6);
    let steps = 60_000;
    while s.step < steps {
        s.advance(threads_batches.min(steps - s.step));
    }
    s
}

#[test]
fn a_bed_of_spheres_and_icosahedra_settles_contained_with_the_same_bits_on_two_threads() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| mixed_bed(1));
    let b = two.install(|| mixed_bed(977));
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.particles().angmom, b.particles().angmom);
    assert!(a.instability().is_none());
    let p = a.particles();
    // each particle's start height, from its id (the lattice's layers)
    let start = |i: usize| 0.008 + 0.012 * ((p.id[i] - 1) / 16) as f64;
    let (mut mixed, mut ke, mut drop) = (0, 0.0, 0.0);
    for i in 0..p.len() {
        assert!(p.pos[i].is_finite());
        assert!(
            p.pos[i].y > 0.002 && p.pos[i].x.abs() < 0.03 && p.pos[i].z.abs() < 0.03,
            "contained: {}",
            p.pos[i]
        );
        mixed += (!p.rigid[i]) as usize;
        ke += 0.5 * p.mass[i] * p.vel[i].length_squared();
        drop += p.mass[i] * 9.81 * (start(i) - p.pos[i].y);
    }
    // what is left moving is spheres rolling on the floor (no rolling resistance)
    assert!(
        ke < 1e-3 * drop,
        "settling: kinetic energy {ke:e} J of {drop:e} J released"
    );
    assert_eq!(mixed, 20);
    println!(
        "contacts at the end {}, largest overlap {:.2e}",
        a.stats().contacts,
        a.stats().max_overlap
    );
}
