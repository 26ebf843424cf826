//! The input and run-time checks of the core (the audit's classes 3, 6, 7 and 9): absurd but
//! finite numbers are refused with a message, never a panic or a hang; instability that used to
//! pass unnoticed (a sphere driven through a wall, a time step near the Rayleigh time, energy
//! gained in contacts) stops the run.

mod support;

use std::sync::Arc;
use support::icosphere;
use talus_core::builder::{BuildErrors, PackSpec, SceneBuilder, Settings};
use talus_core::material::Interaction;
use talus_core::neighbor::CellGrid;
use talus_core::pack::Region;
use talus_core::shape::MeshShape;
use talus_core::simulation::ParticleSpec;
use talus_core::timestep::rayleigh_time;
use talus_core::{Simulation, Vec3};

const E: f64 = 1e8;

fn builder(dt: f64, g: Vec3) -> (SceneBuilder, u32, u32) {
    let mut b = SceneBuilder::new(Settings::new(dt).with_gravity(g));
    let m = b.material("glass", 2500.0, E, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.5,
        friction: 0.3,
        rolling_friction: 0.0,
    });
    let s = b.sphere_shape("ball", 0.01);
    (b, m, s)
}

/// A builder with glass and one icosahedron shape (circumradius 5 mm): (builder, material,
/// shape).
fn ico_builder(dt: f64, rolling_friction: f64) -> (SceneBuilder, u32, u32) {
    let mut b = SceneBuilder::new(Settings::new(dt));
    let m = b.material("glass", 2500.0, E, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.5,
        friction: 0.3,
        rolling_friction,
    });
    let ico = b.mesh_shape("ico", Arc::new(MeshShape::new(&icosphere(0, 0.005), 4.0)));
    (b, m, ico)
}

fn messages(e: BuildErrors) -> String {
    e.0.iter().map(|e| format!("{}: {}\n", e.key, e.message)).collect()
}

fn t_rayleigh() -> f64 {
    rayleigh_time(0.005, 2500.0, E, 0.3)
}

#[test]
fn a_far_flung_particle_is_refused_not_a_panic() {
    let (mut b, m, s) = builder(1e-6, Vec3::ZERO);
    let at = |id, x| ParticleSpec::new(id, s, m, Vec3::new(x, 0.0, 0.0));
    b.particles("p", vec![at(1, 0.0), at(2, 0.02), at(3, 1e20)]);
    let msg = messages(b.build().unwrap_err());
    assert!(
        msg.contains("particle 3") && msg.contains("typo") || msg.contains("lies"),
        "{msg}"
    );
    // the grid itself copes with any finite extent
    let mut g = CellGrid::default();
    for far in [1e20, 1e300, f64::MAX, -f64::MAX] {
        g.build(&[Vec3::ZERO, Vec3::splat(0.01), Vec3::new(far, 0.0, far)], 0.01);
        assert_eq!(g.items.len(), 3);
    }
}

#[test]
fn absurd_packs_are_refused_before_anything_is_allocated() {
    for (count, region, needle) in [
        (
            100_000_000_000_000_000usize,
            Region::Box {
                min: Vec3::ZERO,
                max: Vec3::splat(0.1),
            },
            "jams",
        ),
        (
            10,
            Region::Box {
                min: Vec3::splat(-1e308),
                max: Vec3::splat(1e308),
            },
            "finite",
        ),
        (
            10,
            Region::Cylinder {
                base: Vec3::ZERO,
                axis: Vec3::Y,
                radius: f64::INFINITY,
                height: 1.0,
            },
            "finite",
        ),
    ] {
        let (mut b, m, s) = builder(1e-6, Vec3::ZERO);
        b.pack(
            "bed",
            PackSpec {
                region,
                count,
                shape: s,
                material: m,
                seed: 1,
                velocity: Vec3::ZERO,
                random_orientation: false,
            },
        );
        let msg = messages(b.build().unwrap_err());
        assert!(msg.contains("particles.bed") && msg.contains(needle), "{msg}");
    }
}

#[test]
fn pack_ids_do_not_wrap_around() {
    let (mut b, m, s) = builder(1e-6, Vec3::ZERO);
    b.particles("given", vec![ParticleSpec::new(u64::MAX, s, m, Vec3::ZERO)]);
    b.pack(
        "bed",
        PackSpec {
            region: Region::Box {
                min: Vec3::splat(0.1),
                max: Vec3::splat(0.2),
            },
            count: 3,
            shape: s,
            material: m,
            seed: 1,
            velocity: Vec3::ZERO,
            random_orientation: false,
        },
    );
    let msg = messages(b.build().unwrap_err());
    assert!(msg.contains("particles.bed") && msg.contains("no ids left"), "{msg}");
}

#[test]
fn rolling_friction_on_mesh_particles_is_reported() {
    let (mut b, m, ico) = ico_builder(1e-6, 0.1);
    b.particles("p", vec![ParticleSpec::new(1, ico, m, Vec3::ZERO)]);
    let built = b.build().unwrap();
    assert!(
        built
            .warnings
            .iter()
            .any(|w| w.contains("interactions.default.rolling_friction = 0.1 has no effect on mesh particles")),
        "{:?}",
        built.warnings
    );
}

/// 32 000 coincident spheres: the overlap check reports the first pairs and "at least N more"
/// instead of listing half a billion pairs (which took 12 GB).
#[test]
fn coincident_particles_are_reported_in_bounded_work() {
    let (mut b, m, s) = builder(1e-6, Vec3::ZERO);
    let specs = (1..=32_000).map(|id| ParticleSpec::new(id, s, m, Vec3::ZERO)).collect();
    b.particles("heap", specs);
    let e = b.build().unwrap_err();
    let msg = messages(e.clone());
    assert!(msg.contains("particles 1 and 2 overlap"), "{msg}");
    assert!(msg.contains("at least"), "{msg}");
    assert!(e.0.len() <= 11, "{} errors", e.0.len());
}

#[test]
fn a_time_step_near_the_rayleigh_time_is_refused_for_spheres() {
    for (frac, ok) in [(0.45, true), (0.6, false), (0.99, false)] {
        let (mut b, m, s) = builder(frac * t_rayleigh(), Vec3::ZERO);
        b.plane_wall("floor", Vec3::ZERO, Vec3::Y, m);
        b.particles("p", vec![ParticleSpec::new(1, s, m, Vec3::new(0.0, 0.006, 0.0))]);
        match b.build() {
            Ok(built) => {
                assert!(ok, "{frac}: accepted");
                assert!(built.warnings.iter().any(|w| w.contains("Rayleigh")));
            }
            Err(e) => {
                assert!(!ok, "{frac}: {e}");
                let msg = messages(e);
                assert!(msg.contains("simulation.dt") && msg.contains("50 %"), "{msg}");
            }
        }
    }
}

fn drop_sphere(dt: f64, v: f64) -> Simulation {
    let (mut b, m, s) = builder(dt, Vec3::ZERO);
    b.plane_wall("floor", Vec3::ZERO, Vec3::Y, m);
    let start = Vec3::new(0.0, 0.0051 + 2.0 * v * dt, 0.0);
    b.particles(
        "p",
        vec![ParticleSpec::new(1, s, m, start).with_velocity(Vec3::new(0.0, -v, 0.0))],
    );
    b.build().unwrap().sim
}

/// At 45 % of the Rayleigh time (allowed) a sphere hitting a plane at 100 m/s is resolved by
/// about 3 steps per half contact and would rebound faster than it came: the run stops before
/// the contact, naming the speed; at 1 m/s it runs and rebounds slower, as e = 0.5 says.
#[test]
fn unresolved_fast_contacts_stop_the_run() {
    let dt = 0.45 * t_rayleigh();
    let mut sim = drop_sphere(dt, 100.0);
    sim.advance(200);
    let why = sim.instability().expect("flagged").reason.clone();
    assert!(why.contains("m/s") && why.contains("steps"), "{why}");
    let mut sim = drop_sphere(dt, 1.0);
    sim.advance(200);
    assert!(sim.instability().is_none(), "{:?}", sim.instability());
    let v = sim.particles().vel[0].y;
    assert!(v > 0.3 && v < 0.6, "rebound {v}");
}

/// A sphere pushed into a plane by a large external force: the runaway check covers walls too.
#[test]
fn a_sphere_driven_through_a_wall_stops_the_run() {
    let dt = 0.02 * t_rayleigh();
    let (mut b, m, s) = builder(dt, Vec3::ZERO);
    b.plane_wall("floor", Vec3::ZERO, Vec3::Y, m);
    b.particles("p", vec![ParticleSpec::new(1, s, m, Vec3::new(0.0, 0.006, 0.0))]);
    let mut sim = b.build().unwrap().sim;
    // Hertz balances 1e4 N only at an overlap of about twice the radius
    sim.set_external_load(1, Vec3::new(0.0, -1e4, 0.0), Vec3::ZERO).unwrap();
    sim.advance(100_000);
    let u = sim.instability().expect("flagged");
    assert!(u.reason.contains("wall") && u.ids == vec![1], "{u:?}");
    assert!(sim.step < 100_000);
}

/// Energy that appears from nowhere stops the run: a settled bed whose state is given more
/// kinetic energy than its budget allows (standing for any numerical gain) is flagged at the
/// next rebuild; the same bed left alone runs on unflagged.
#[test]
fn energy_gained_from_nowhere_stops_the_run() {
    let bed = || {
        let (mut b, m, s) = builder(0.05 * t_rayleigh(), Vec3::new(0.0, -9.81, 0.0));
        b.plane_wall("floor", Vec3::ZERO, Vec3::Y, m);
        b.pack(
            "bed",
            PackSpec {
                region: Region::Box {
                    min: Vec3::new(0.0, 0.0, 0.0),
                    max: Vec3::new(0.05, 0.05, 0.05),
                },
                count: 30,
                shape: s,
                material: m,
                seed: 5,
                velocity: Vec3::ZERO,
                random_orientation: false,
            },
        );
        b.build().unwrap().sim
    };
    let mut sim = bed();
    sim.advance(5000);
    assert!(sim.instability().is_none(), "{:?}", sim.instability());
    let mut st = sim.state();
    for v in &mut st.particles.vel {
        v.x += 1.0; // far more than the fall from 5 cm could give
    }
    let mut hot = bed();
    hot.restore(&st).unwrap();
    hot.advance(5000);
    let why = hot.instability().map(|u| u.reason.clone()).unwrap_or_default();
    assert!(why.contains("energy grew"), "not flagged: {why}");
    sim.advance(5000);
    assert!(sim.instability().is_none(), "{:?}", sim.instability());
}

/// Mesh particles placed inside each other are refused like spheres (they used to pass and fly
/// apart at 31 m/s): two icosahedra 2 mm apart, centre to centre, against two that only touch.
#[test]
fn overlapping_mesh_particles_are_refused() {
    let scene = |gap: f64| {
        let (mut b, m, ico) = ico_builder(1e-6, 0.0);
        b.particles(
            "p",
            vec![
                ParticleSpec::new(1, ico, m, Vec3::ZERO),
                ParticleSpec::new(2, ico, m, Vec3::new(gap, 0.0, 0.0)),
            ],
        );
        b.build()
    };
    let msg = messages(scene(0.002).unwrap_err());
    assert!(msg.contains("particles 1 and 2 overlap"), "{msg}");
    // more than two circumradii apart: clear
    assert!(scene(0.0101).is_ok());
}

/// A mesh body that jumps wholly into a wall's solid within one step (or sinks into it) is an
/// engulfed contact: it has no area to push across. It used to give no force and no overlap, so
/// the body passed through the wall and the run ended "completed"; now the run stops.
#[test]
fn a_mesh_body_swallowed_by_a_wall_stops_the_run() {
    let (mut b, m, ico) = ico_builder(1e-5, 0.0);
    b.plane_wall("floor", Vec3::ZERO, Vec3::Y, m);
    // 5 mm above the floor at 3000 m/s: 3 cm per step, from clear to wholly behind the plane
    let start = Vec3::new(0.0, 0.0151, 0.0);
    b.particles(
        "p",
        vec![ParticleSpec::new(1, ico, m, start).with_velocity(Vec3::new(0.0, -3000.0, 0.0))],
    );
    let mut sim = b.build().unwrap().sim;
    sim.advance(3);
    let u = sim.instability().expect("an engulfed wall contact is flagged");
    assert!(u.reason.contains("wall") && u.ids == vec![1], "{u:?}");
}
