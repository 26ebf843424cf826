//! Spheres against wall meshes (docs/sphere-physics.md §7.4): a flat mesh of many triangles is
//! the plane it lies in, however the sphere crosses its edges and corners (the history is
//! handed over between coplanar triangles, so there is no force spike); box edges, corners and
//! inside corners; rebuilds and restores keep the bits.

use talus_core::contact::ContactOptions;
use talus_core::geometry::sphere_trimesh::CURVATURE;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::primitives::flat_grid;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

fn material(name: &str, y: f64, nu: f64) -> Material {
    Material {
        name: name.into(),
        density: 2500.0,
        youngs_modulus: y,
        poisson_ratio: nu,
    }
}

fn sphere(id: u64, pos: Vec3, vel: Vec3, r: f64) -> ParticleInit {
    ParticleInit {
        id,
        pos,
        vel,
        omega: Vec3::ZERO,
        orient: Quat::IDENTITY,
        radius: r,
        density: 2500.0,
        material: 0,
        shape: 0,
        fixed: false,
    }
}

fn sim(gravity: Vec3, parts: &[ParticleInit], walls: Vec<Wall>, mu: f64, mur: f64) -> Simulation {
    sim_e(gravity, parts, walls, mu, mur, 0.7)
}

fn sim_e(gravity: Vec3, parts: &[ParticleInit], walls: Vec<Wall>, mu: f64, mur: f64, e: f64) -> Simulation {
    let mats = vec![material("ball", 4.8e10, 0.23), material("wall", 7e10, 0.3)];
    let coeff = Interaction {
        restitution: e,
        friction: mu,
        rolling_friction: mur,
    };
    let table = PairTable::new(&mats, |_, _| coeff);
    let mut p = Particles::default();
    for q in parts {
        p.push(q);
    }
    let cfg = SimConfig {
        dt: 1e-6,
        gravity,
        skin: 0.001,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    Simulation::new(cfg, mats, table, p, walls)
}

/// The largest difference of position, velocity, spin, force and torque over the run,
/// relative to each quantity's peak, between two runs stepped side by side.
fn max_rel_diff(a: &mut Simulation, b: &mut Simulation, steps: u64, every: u64) -> f64 {
    let mut diff = [0.0f64; 5];
    let mut peak = [0.0f64; 5];
    for s in 0..steps {
        a.step();
        b.step();
        if s % every != 0 {
            continue;
        }
        let (p, q) = (a.particles(), b.particles());
        for (k, (x, y)) in [
            (p.pos[0], q.pos[0]),
            (p.vel[0], q.vel[0]),
            (p.omega[0], q.omega[0]),
            (p.force[0], q.force[0]),
            (p.torque[0], q.torque[0]),
        ]
        .into_iter()
        .enumerate()
        {
            diff[k] = diff[k].max((x - y).length());
            peak[k] = peak[k].max(x.length());
        }
    }
    (0..5).map(|k| diff[k] / peak[k].max(1e-300)).fold(0.0, f64::max)
}

#[test]
fn a_sphere_rolling_across_many_triangles_is_the_plane() {
    // r = 5 mm on a tilted floor: 0.1 s of rolling crosses about 25 edges of 0.5 mm cells, and
    // a path along a grid line passes through nodes and along edges
    let th: f64 = 15f64.to_radians();
    let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
    let r = 0.005;
    let checkerboard = flat_grid(0.03, 120, |i, k| (i + k) % 2 == 0);
    let one_way = flat_grid(0.03, 120, |_, _| true);
    for (mesh, z, mu, mur) in [
        (&checkerboard, 0.00013, 0.5, 0.0),
        (&checkerboard, 0.0, 0.5, 0.05),
        (&one_way, 0.00031, 0.1, 0.0),
        (&one_way, 0.0, 1.0, 0.0),
    ] {
        let start = [sphere(1, Vec3::new(-0.002, r, z), Vec3::new(0.0, 0.0, 0.02), r)];
        let mut plane = sim(g, &start, vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)], mu, mur);
        let mut flat = sim(g, &start, vec![Wall::mesh(mesh, CURVATURE, 1)], mu, mur);
        let d = max_rel_diff(&mut plane, &mut flat, 100_000, 50);
        println!("z {z}, mu {mu}, mur {mur}: {d:.3e} of the peaks");
        let p = flat.particles();
        assert!(p.pos[0].x > 0.005, "it rolled: {}", p.pos[0]);
        assert!(flat.counters().rebuilds > 3, "rebuilds carried the history");
        assert!(
            d < 1e-9,
            "z {z}, mu {mu}, mur {mur}: the mesh differs from the plane by {d:.3e}"
        );
    }
}

/// A sphere rolling on a flat mesh past a fin (a separate upright quad, in its reach but never
/// touched): where the fin is near, the list holds the floor's triangles, elsewhere the floor
/// as one flat patch, and the history passes between the two forms at the rebuilds. The plane's
/// result throughout.
#[test]
fn a_sphere_rolling_past_a_fin_is_the_plane() {
    let th: f64 = 15f64.to_radians();
    let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
    let r = 0.005;
    let floor = flat_grid(0.05, 100, |i, k| (i + 2 * k) % 3 == 0);
    let mut mesh = floor.clone();
    let base = mesh.vertices.len() as u32;
    let zf = r + 0.0005;
    mesh.vertices.extend([
        Vec3::new(0.0, 0.0, zf),
        Vec3::new(0.01, 0.0, zf),
        Vec3::new(0.01, 0.008, zf),
        Vec3::new(0.0, 0.008, zf),
    ]);
    mesh.triangles
        .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    for mu in [0.5, 0.1] {
        let start = [sphere(1, Vec3::new(-0.012, r, 0.0), Vec3::new(0.05, 0.0, 0.0), r)];
        let mut plane = sim(g, &start, vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)], mu, 0.0);
        let mut flat = sim(g, &start, vec![Wall::mesh(&mesh, CURVATURE, 1)], mu, 0.0);
        let d = max_rel_diff(&mut plane, &mut flat, 200_000, 50);
        let (cp, cm) = (plane.counters().candidate_checks, flat.counters().candidate_checks);
        let x = flat.particles().pos[0].x;
        println!(
            "mu {mu}: {d:.3e} of the peaks, ends at x = {x:.4}, wall entries tested {cm} against the plane's {cp}"
        );
        assert!(x > 0.02, "it rolled past the fin: x = {x}");
        assert!(cm > cp + 1000, "the fin's neighbourhood lists triangles");
        // without the fin, the floor is one entry all the way, as the plane
        let mut bare = sim(g, &start, vec![Wall::mesh(&floor, CURVATURE, 1)], mu, 0.0);
        bare.advance(200_000);
        assert_eq!(bare.counters().candidate_checks, cp, "the bare floor is one entry");
        assert_eq!(bare.particles().pos, flat.particles().pos);
        assert!(d < 1e-9, "mu {mu}: the mesh differs from the plane by {d:.3e}");
    }
}

#[test]
fn box_edges_and_corners_push_along_the_nearest_point() {
    // the unit box scaled to 0.02 m; a sphere dropped onto its top edge and onto a corner
    // bounces off along the line from the nearest point to its centre (no friction, no spin)
    let b = talus_core::mesh::primitives::cuboid(0.02, 0.02, 0.02);
    let r = 0.003;
    for (start, dir) in [
        (Vec3::new(0.021, 0.021, 0.01), Vec3::new(1.0, 1.0, 0.0)),
        (Vec3::new(0.021, 0.021, 0.021), Vec3::new(1.0, 1.0, 1.0)),
        (Vec3::new(0.01, 0.0205, 0.01), Vec3::new(0.0, 1.0, 0.0)),
    ] {
        let n = dir.normalize();
        let v = -0.5 * n;
        let gap = (start - start.clamp(Vec3::ZERO, Vec3::splat(0.02))).length();
        let from = start + n * (r - gap + 1e-4);
        let mut s = sim(
            Vec3::ZERO,
            &[sphere(1, from, v, r)],
            vec![Wall::mesh(&b, CURVATURE, 1)],
            0.0,
            0.0,
        );
        let mut peak = 0usize;
        for _ in 0..2000 {
            s.step();
            peak = peak.max(s.stats().contacts);
        }
        let p = s.particles();
        assert_eq!(peak, 1, "{start}: one contact at a time");
        let out = p.vel[0];
        assert!(out.dot(n) > 0.5 * 0.5, "{start}: it bounced back ({out})");
        assert!(
            (out - n * out.dot(n)).length() < 1e-9 * out.length(),
            "{start}: along the normal ({out})"
        );
    }
}

#[test]
fn an_inside_corner_holds_a_sphere_with_one_contact_per_face() {
    // the inside of a box (its faces turned inward): a sphere under gravity along the
    // diagonal rests in the corner touching the three walls
    let mut b = talus_core::mesh::primitives::cuboid(0.05, 0.05, 0.05);
    for t in &mut b.triangles {
        t.swap(1, 2);
    }
    let r = 0.004;
    let g = Vec3::new(-1.0, -1.0, -1.0).normalize() * 9.81;
    let walls = vec![Wall::mesh(&b, CURVATURE, 1)];
    let mut s = sim_e(g, &[sphere(1, Vec3::splat(0.01), Vec3::ZERO, r)], walls, 0.5, 0.0, 0.3);
    s.advance(100_000);
    assert_eq!(s.stats().contacts, 3);
    let p = s.particles();
    assert!(p.vel[0].length() < 1e-3, "at rest: {}", p.vel[0]);
    // each face carries a third of the weight: the centre sits at the same overlap from each
    let d = p.pos[0];
    assert!((d.x - d.y).abs() < 1e-9 && (d.y - d.z).abs() < 1e-9, "{d}");
    assert!(d.x < r && d.x > 0.99 * r, "{d}");
}

#[test]
fn a_restored_run_keeps_the_bits() {
    let th: f64 = 20f64.to_radians();
    let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
    let mesh = flat_grid(0.05, 40, |i, k| (i * 7 + k * 3) % 5 < 2);
    let parts: Vec<ParticleInit> = (0..8)
        .map(|k| {
            let x = -0.03 + 0.0075 * k as f64;
            sphere(
                k + 1,
                Vec3::new(x, 0.0031 + 0.0002 * (k % 3) as f64, 0.003 * (k % 2) as f64),
                Vec3::ZERO,
                0.003,
            )
        })
        .collect();
    let make = || sim_e(g, &parts, vec![Wall::mesh(&mesh, CURVATURE, 1)], 0.4, 0.0, 0.3);
    let mut whole = make();
    whole.advance(40_000);
    let mut first = make();
    first.advance(22_000);
    let saved = first.state();
    let mut resumed = make();
    resumed.restore(&saved).unwrap();
    resumed.advance(18_000);
    assert_eq!(whole.particles().pos, resumed.particles().pos);
    assert_eq!(whole.particles().vel, resumed.particles().vel);
    assert_eq!(whole.state(), resumed.state());
    let w = &saved.neighbors.as_ref().unwrap().walls;
    assert!(w.iter().any(|w| w.feature > 0 && w.active));
}
