//! Walls in prescribed motion (planes and meshes): the wall's velocity at the contact enters the
//! relative velocity, the neighbour lists follow the wall, and a restored run keeps the bits.
//! Analytic cases: a sphere dropped on a conveyor belt rolls off at 2/7 of the belt speed; a
//! piston hitting a sphere at rest sends it off at (1 + e) times its speed.

use talus_core::contact::ContactOptions;
use talus_core::geometry::sphere_trimesh::CURVATURE;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::primitives::flat_grid;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::wall::{Motion, Wall, WallMotion};
use talus_core::{Quat, SimConfig, Simulation, Vec3};

fn sphere(pos: Vec3, r: f64) -> ParticleInit {
    ParticleInit {
        id: 1,
        pos,
        vel: Vec3::ZERO,
        omega: Vec3::ZERO,
        orient: Quat::IDENTITY,
        radius: r,
        density: 2500.0,
        material: 0,
        shape: 0,
        fixed: false,
    }
}

fn sim(gravity: Vec3, part: ParticleInit, wall: Wall, motion: Motion, e: f64, mu: f64) -> Simulation {
    let mats: Vec<Material> = ["ball", "wall"]
        .iter()
        .map(|n| Material {
            name: n.to_string(),
            density: 2500.0,
            youngs_modulus: 5e9,
            poisson_ratio: 0.3,
        })
        .collect();
    let table = PairTable::new(&mats, |_, _| Interaction {
        restitution: e,
        friction: mu,
        rolling_friction: 0.0,
    });
    let mut p = Particles::default();
    p.push(&part);
    let cfg = SimConfig {
        dt: 2e-6,
        gravity,
        skin: 0.001,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    let mut s = Simulation::new(cfg, mats, table, p, vec![wall]);
    s.set_wall_motion(
        0,
        Some(WallMotion {
            motion,
            start: 0.0,
            stop: f64::INFINITY,
        }),
    )
    .unwrap();
    s
}

fn walls() -> [(&'static str, Wall); 2] {
    [
        ("plane", Wall::plane(Vec3::ZERO, Vec3::Y, 1)),
        ("mesh", Wall::mesh(&flat_grid(0.2, 40, |_, _| true), CURVATURE, 1)),
    ]
}

#[test]
fn a_sphere_on_a_conveyor_belt_rolls_at_two_sevenths_of_its_speed() {
    let (r, belt) = (0.005, 0.2);
    let mut ends = Vec::new();
    for (name, wall) in walls() {
        let g = Vec3::new(0.0, -9.81, 0.0);
        let mut s = sim(
            g,
            sphere(Vec3::new(0.0, r * 0.9999, 0.0), r),
            wall,
            Motion::Translate {
                velocity: Vec3::new(belt, 0.0, 0.0),
            },
            0.3,
            0.5,
        );
        s.advance(50_000);
        let p = s.particles();
        let v = p.vel[0];
        // slip ends after 2 V / (7 μ g) = 12 ms; then it rolls without slipping
        assert!((v.x / (belt * 2.0 / 7.0) - 1.0).abs() < 5e-3, "{name}: {v}");
        assert!(
            (p.omega[0].z * r / (belt * 5.0 / 7.0) - 1.0).abs() < 5e-3,
            "{name}: {}",
            p.omega[0]
        );
        ends.push((p.pos[0], v));
    }
    let (a, b) = (ends[0], ends[1]);
    assert!(
        (a.0 - b.0).length() < 1e-9 * a.0.length() && (a.1 - b.1).length() < 1e-9 * a.1.length(),
        "{ends:?}"
    );
}

#[test]
fn a_piston_sends_a_sphere_off_at_one_plus_e_times_its_speed() {
    // no gravity; the wall starts 15 mm below the sphere (far outside the 1 mm skin) and comes
    // at 0.5 m/s: the lists must follow the wall, or it would pass through
    let (r, v) = (0.005, 0.5);
    for (name, wall) in walls() {
        let mut s = sim(
            Vec3::ZERO,
            sphere(Vec3::new(0.01, 0.02, 0.0), r),
            wall,
            Motion::Translate {
                velocity: Vec3::new(0.0, v, 0.0),
            },
            0.7,
            0.0,
        );
        for _ in 0..30 {
            s.advance(1000);
            let gap = s.particles().pos[0].y - s.wall_pose(0).to_world(Vec3::ZERO).y;
            assert!(
                gap > 0.9 * r,
                "{name}: the sphere is {gap} above the wall at t = {}",
                s.time()
            );
        }
        let out = s.particles().vel[0];
        assert!((out.y / (1.7 * v) - 1.0).abs() < 1e-2, "{name}: {out}");
        assert!(out.x.abs() < 1e-12 && out.z.abs() < 1e-12, "{name}: {out}");
    }
}

#[test]
fn a_turning_plate_is_the_same_as_a_plane_turning_about_its_normal() {
    // the plate turns about the vertical axis at 3 rad/s; the sphere starts at rest 30 mm off it
    let r = 0.004;
    let turn = Motion::Rotate {
        origin: Vec3::ZERO,
        axis: Vec3::Y,
        omega: 3.0,
    };
    let mut ends = Vec::new();
    for (name, wall) in walls() {
        let mut s = sim(
            Vec3::new(0.0, -9.81, 0.0),
            sphere(Vec3::new(0.03, r * 0.9999, 0.0), r),
            wall,
            turn,
            0.3,
            0.4,
        );
        s.advance(100_000);
        let p = s.particles();
        assert!(p.vel[0].length() > 0.01, "{name}: the plate drags it ({})", p.vel[0]);
        ends.push((p.pos[0], p.vel[0], p.omega[0]));
    }
    let (a, b) = (ends[0], ends[1]);
    for (x, y) in [(a.0, b.0), (a.1, b.1), (a.2, b.2)] {
        assert!((x - y).length() < 1e-9 * x.length(), "{ends:?}");
    }
}

#[test]
fn a_restored_run_with_moving_walls_keeps_the_bits() {
    let r = 0.004;
    let turn = Motion::Rotate {
        origin: Vec3::new(0.001, 0.0, -0.002),
        axis: Vec3::new(0.1, 1.0, 0.0).normalize(),
        omega: 3.0,
    };
    let make = || {
        let wall = Wall::mesh(&flat_grid(0.2, 20, |_, _| true), CURVATURE, 1);
        sim(
            Vec3::new(0.0, -9.81, 0.0),
            sphere(Vec3::new(0.03, r * 0.9999, 0.0), r),
            wall,
            turn,
            0.3,
            0.4,
        )
    };
    let mut whole = make();
    whole.advance(40_000);
    let mut first = make();
    first.advance(17_000);
    let saved = first.state();
    let mut resumed = make();
    resumed.restore(&saved).unwrap();
    resumed.advance(23_000);
    assert_eq!(whole.state(), resumed.state());
    assert!(whole.counters().rebuilds > 5, "the wall's motion rebuilt the lists");
    let w = &saved.neighbors.as_ref().unwrap().walls;
    assert!(w.iter().any(|c| c.active), "in contact at the restore");
}

#[test]
fn a_resting_sphere_loads_the_wall_with_its_weight_and_its_moment() {
    let r = 0.005;
    for (name, wall) in walls() {
        let mut s = sim(
            Vec3::new(0.0, -9.81, 0.0),
            sphere(Vec3::new(0.03, r * 0.9999, 0.01), r),
            wall,
            Motion::Translate { velocity: Vec3::ZERO },
            0.3,
            0.5,
        );
        s.advance(20_000);
        let p = s.particles();
        let weight = p.mass[0] * 9.81;
        let load = s.wall_loads()[0];
        assert!(
            (load.force - Vec3::new(0.0, -weight, 0.0)).length() < 1e-6 * weight,
            "{name}: {load:?}"
        );
        // about the plane's point (the origin) or the floor's centre (the origin too)
        let moment = Vec3::new(0.03, 0.0, 0.01).cross(Vec3::new(0.0, -weight, 0.0));
        assert!(
            (load.torque - moment).length() < 1e-6 * moment.length(),
            "{name}: {load:?} vs {moment}"
        );
    }
}
