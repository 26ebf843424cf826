//! Periodic boxes (`Simulation::set_periodic`, `[domain] periodic`): pairs meet across the
//! faces through the nearest image and particles that leave come back on the other side.
//! A gas of spheres in a fully periodic box conserves momentum to round-off; a bed periodic in
//! x and z follows the central tile of the same bed tiled 3 × 3 without periodicity, over its
//! first contacts; icosahedra across the faces conserve momentum too; a restored state
//! continues with the same bits; boxes too small or faced by walls are refused.

use std::sync::Arc;
use talus_core::contact::ContactOptions;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::math::Aabb;
use talus_core::mesh::primitives::icosphere;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::shape::{MeshShape, Shape};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

const RHO: f64 = 2500.0;

fn sim(
    parts: &[(Vec3, Vec3)],
    r: f64,
    walls: Vec<Wall>,
    gravity: Vec3,
    domain: Option<Aabb>,
    mesh: Option<&Arc<MeshShape>>,
) -> Simulation {
    let mats = vec![Material {
        name: "glass".into(),
        density: RHO,
        youngs_modulus: 1e7,
        poisson_ratio: 0.3,
    }];
    let inter = Interaction {
        restitution: 0.8,
        friction: 0.4,
        rolling_friction: 0.0,
    };
    let table = PairTable::new(&mats, |_, _| inter);
    let mut p = Particles::default();
    for (k, &(pos, vel)) in parts.iter().enumerate() {
        let mut init = ParticleInit {
            id: k as u64 + 1,
            pos,
            vel,
            omega: Vec3::ZERO,
            orient: Quat::IDENTITY,
            radius: r,
            density: RHO,
            material: 0,
            shape: 0,
            fixed: false,
        };
        match mesh {
            Some(m) => {
                init.orient = m.body_orientation(Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), k as f64));
                init.radius = m.bounding_radius;
                p.push_rigid(&init, RHO * m.volume, RHO * m.unit_inertia);
            }
            None => p.push(&init),
        }
    }
    let cfg = SimConfig {
        dt: 1e-5,
        gravity,
        skin: 0.2 * r,
        domain,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    let s = Simulation::new(cfg, mats, table, p, walls);
    match mesh {
        Some(m) => s.with_shapes(vec![Shape::Mesh(m.clone())]),
        None => s,
    }
}

fn momentum(s: &Simulation) -> Vec3 {
    let p = s.particles();
    (0..p.len()).map(|i| p.mass[i] * p.vel[i]).sum()
}

/// `n` centres on a jittered lattice filling the box [0, l]³ (spacing `pitch`), random
/// velocities of up to `v`.
fn gas(l: f64, pitch: f64, v: f64, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = Rng::new(seed);
    let m = (l / pitch).floor() as usize;
    let mut out = Vec::new();
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                let x = (Vec3::new(i as f64, j as f64, k as f64) + 0.5) * pitch;
                let vel = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * (2.0 * v);
                out.push((x, vel));
            }
        }
    }
    out
}

#[test]
fn a_gas_in_a_periodic_box_conserves_momentum_and_stays_in_the_box() {
    let (l, r) = (0.05, 0.003);
    let parts = gas(l, 0.0071, 0.5, 3);
    let box_ = Aabb {
        min: Vec3::ZERO,
        max: Vec3::splat(l),
    };
    let mut s = sim(&parts, r, vec![], Vec3::ZERO, Some(box_), None);
    s.set_periodic([true, true, true]).unwrap();
    let p0 = momentum(&s);
    let scale: f64 = (0..s.particles().len())
        .map(|i| s.particles().mass[i] * s.particles().vel[i].length())
        .sum();
    let (mut contacts, mut crossed) = (0, 0);
    let first: Vec<Vec3> = s.particles().pos.clone();
    for _ in 0..40 {
        s.advance(100);
        contacts += s.stats().contacts;
    }
    let p = s.particles();
    for i in 0..p.len() {
        let x = p.pos[i];
        assert!(
            x.cmpge(Vec3::splat(-0.2 * r)).all() && x.cmple(Vec3::splat(l + 0.2 * r)).all(),
            "{x}"
        );
        crossed += ((x - first[p.id[i] as usize - 1]).abs().max_element() > 0.5 * l) as usize;
    }
    let drift = (momentum(&s) - p0).length() / scale;
    println!(
        "{} spheres, {contacts} contacts seen, {crossed} wrapped across a face, momentum drift {drift:.1e}",
        p.len()
    );
    assert!(drift < 1e-13, "momentum: {drift:e}");
    assert!(contacts > 100 && crossed > 10, "contacts {contacts}, wrapped {crossed}");
    assert_eq!(p.len(), parts.len(), "nothing removed");
}

#[test]
fn a_bed_periodic_in_x_and_z_is_the_central_tile_of_its_3_by_3_copy() {
    let (l, r) = (0.04, 0.003);
    let g = Vec3::new(0.0, -9.81, 0.0);
    // two layers over a floor, moving sideways so that pairs meet across the faces
    let mut rng = Rng::new(5);
    let mut parts = Vec::new();
    for layer in 0..2 {
        for j in 0..6 {
            for i in 0..6 {
                let x = Vec3::new(
                    (i as f64 + 0.5) * l / 6.0,
                    r * (1.05 + 2.2 * layer as f64),
                    (j as f64 + 0.5) * l / 6.0,
                ) + Vec3::new(rng.uniform() - 0.5, 0.0, rng.uniform() - 0.5) * 0.001;
                let v = Vec3::new(rng.uniform() - 0.5, -0.1, rng.uniform() - 0.5) * 0.4;
                parts.push((x, v));
            }
        }
    }
    let floor = || vec![Wall::plane(Vec3::ZERO, Vec3::Y, 0)];
    let domain = Aabb {
        min: Vec3::new(0.0, -0.01, 0.0),
        max: Vec3::new(l, 0.1, l),
    };
    let mut per = sim(&parts, r, floor(), g, Some(domain), None);
    per.set_periodic([true, false, true]).unwrap();
    // the 3 × 3 copy, the original in the middle (ids 1..=n first)
    let mut tiled = parts.clone();
    for (a, b) in [
        (-1.0, -1.0),
        (-1.0, 0.0),
        (-1.0, 1.0),
        (0.0, -1.0),
        (0.0, 1.0),
        (1.0, -1.0),
        (1.0, 0.0),
        (1.0, 1.0),
    ] {
        tiled.extend(parts.iter().map(|&(x, v)| (x + Vec3::new(a * l, 0.0, b * l), v)));
    }
    let mut big = sim(&tiled, r, floor(), g, None, None);
    let n = parts.len();
    let (mut worst, mut contacts, mut steps): (f64, usize, u64) = (0.0, 0, 0);
    // compared while both runs rebuild their lists at the same steps: the outer tiles' free
    // edges change the tiled run's schedule sooner or later, and a sphere pair keeps its
    // history until the next rebuild (docs/sphere-physics.md §5.2), so the schedules matter
    while per.counters().rebuilds == big.counters().rebuilds && per.step < 3000 {
        per.advance(10);
        big.advance(10);
        contacts += per.stats().contacts;
        let (a, b) = (per.particles(), big.particles());
        for i in 0..a.len() {
            let id = a.id[i] as usize;
            assert!(id <= n);
            let k = (0..b.len()).find(|&k| b.id[k] as usize == id).unwrap();
            // the tiled copy's particle, to the nearest image of the periodic one
            let mut d = a.pos[i] - b.pos[k];
            d.x -= (d.x / l).round() * l;
            d.z -= (d.z / l).round() * l;
            worst = worst.max(d.length()).max((a.vel[i] - b.vel[k]).length() * 1e-3);
        }
        steps = per.step;
    }
    println!("periodic against the central tile over {steps} steps: {worst:.2e} m, {contacts} contacts seen");
    assert!(steps >= 300, "the schedules part early: {steps} steps");
    assert!(contacts > 100, "the bed's particles met: {contacts}");
    assert!(
        worst < 1e-12,
        "the periodic bed departs from the central tile by {worst:e}"
    );
}

#[test]
fn icosahedra_across_the_faces_conserve_momentum_and_restore_with_the_same_bits() {
    let shape = Arc::new(MeshShape::new(&icosphere(0, 0.004), 4.0));
    let l = 0.05;
    let parts = gas(l, 0.0095, 0.3, 9);
    let box_ = Aabb {
        min: Vec3::ZERO,
        max: Vec3::splat(l),
    };
    let make = || {
        let mut s = sim(&parts, 0.004, vec![], Vec3::ZERO, Some(box_), Some(&shape));
        s.set_periodic([true, true, true]).unwrap();
        s
    };
    let mut a = make();
    let p0 = momentum(&a);
    let scale: f64 = (0..a.particles().len())
        .map(|i| a.particles().mass[i] * a.particles().vel[i].length())
        .sum();
    a.advance(1500);
    let mid = a.state();
    a.advance(1500);
    let drift = (momentum(&a) - p0).length() / scale;
    println!(
        "{} icosahedra, momentum drift {drift:.1e}, {} contacts at the end",
        parts.len(),
        a.stats().contacts
    );
    assert!(drift < 1e-13, "momentum: {drift:e}");
    let mut b = make();
    b.restore(&mid).unwrap();
    b.advance(1500);
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.particles().angmom, b.particles().angmom);
}

#[test]
fn boxes_too_small_without_a_domain_or_faced_by_a_wall_are_refused() {
    let parts = gas(0.05, 0.01, 0.1, 1);
    let small = Aabb {
        min: Vec3::ZERO,
        max: Vec3::new(0.05, 0.05, 0.012),
    };
    let mut s = sim(&parts, 0.003, vec![], Vec3::ZERO, None, None);
    assert!(s.set_periodic([true, false, false]).unwrap_err().contains("domain"));
    let mut s = sim(&parts, 0.003, vec![], Vec3::ZERO, Some(small), None);
    let e = s.set_periodic([false, false, true]).unwrap_err();
    assert!(e.contains("periodic z axis") && e.contains("twice"), "{e}");
    assert!(s.set_periodic([true, true, false]).is_ok());
    let walled = Aabb {
        min: Vec3::ZERO,
        max: Vec3::splat(0.05),
    };
    let mut s = sim(
        &parts,
        0.003,
        vec![Wall::plane(Vec3::ZERO, Vec3::X, 0)],
        Vec3::ZERO,
        Some(walled),
        None,
    );
    let e = s.set_periodic([true, false, true]).unwrap_err();
    assert!(e.contains("faces the periodic x axis"), "{e}");
    // the wall faces x only: y and z may repeat
    assert!(s.set_periodic([false, true, true]).is_ok());
}

#[test]
fn overlaps_across_a_periodic_face_are_found() {
    let l = 0.05;
    let box_ = Aabb {
        min: Vec3::ZERO,
        max: Vec3::splat(l),
    };
    let parts = [
        (Vec3::new(0.001, 0.02, 0.02), Vec3::ZERO),
        (Vec3::new(l - 0.001, 0.02, 0.02), Vec3::ZERO),
    ];
    let mut s = sim(&parts, 0.003, vec![], Vec3::ZERO, Some(box_), None);
    assert!(s.initial_overlaps(0.01).is_empty(), "apart inside the box");
    s.set_periodic([true, false, false]).unwrap();
    let o = s.initial_overlaps(0.01);
    assert_eq!(o.len(), 1, "{o:?}");
    assert!((o[0].2 - 0.004).abs() < 1e-12, "{o:?}");
}
