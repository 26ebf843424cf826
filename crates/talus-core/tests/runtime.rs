//! Run-time changes and state()/restore(): a resumed run has the same bits as the
//! uninterrupted one (spheres and mesh bodies, 1 and 2 threads, at points where the lists are
//! stale or fresh); external loads act as F = m a from the moment they are set; added
//! particles join the contact search; removed ones leave it; every bad request is refused
//! with an error and changes nothing.

mod support;

use std::sync::Arc;
use support::icosphere;
use talus_core::builder::{PackSpec, SceneBuilder, Settings};
use talus_core::material::Interaction;
use talus_core::pack::Region;
use talus_core::shape::MeshShape;
use talus_core::simulation::{ParticleSpec, RuntimeError};
use talus_core::{Simulation, Vec3};

const G: Vec3 = Vec3::new(0.0, -9.81, 0.0);

/// A box of side 0.1 m with `n` packed particles: spheres of 1 cm, or icosahedra of radius
/// 6 mm (`mesh`).
fn boxed(n: usize, mesh: bool, dt: f64) -> Simulation {
    let mut b = SceneBuilder::new(Settings::new(dt).with_gravity(G));
    let glass = b.material("glass", 2500.0, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.5,
        friction: 0.4,
        rolling_friction: 0.0,
    });
    let shape = if mesh {
        b.mesh_shape("ico", Arc::new(MeshShape::new(&icosphere(0, 0.006), 4.0)))
    } else {
        b.sphere_shape("ball", 0.01)
    };
    let l = 0.1;
    b.plane_wall("floor", Vec3::ZERO, Vec3::Y, glass);
    b.plane_wall("left", Vec3::ZERO, Vec3::X, glass);
    b.plane_wall("right", Vec3::new(l, 0.0, 0.0), -Vec3::X, glass);
    b.plane_wall("back", Vec3::ZERO, Vec3::Z, glass);
    b.plane_wall("front", Vec3::new(0.0, 0.0, l), -Vec3::Z, glass);
    b.pack(
        "bed",
        PackSpec {
            // meshes start low, so that they touch within a few thousand steps
            region: Region::Box {
                min: Vec3::ZERO,
                max: Vec3::new(l, if mesh { 0.3 * l } else { l }, l),
            },
            count: n,
            shape,
            material: glass,
            seed: 3,
            velocity: Vec3::ZERO,
            random_orientation: true,
        },
    );
    b.build().expect("valid scene").sim
}

fn bits(s: &Simulation) -> Vec<u64> {
    let p = s.particles();
    let v3 = p.pos.iter().chain(&p.vel).chain(&p.omega).chain(&p.angmom);
    v3.flat_map(|v| v.to_array())
        .chain(p.orient.iter().flat_map(|q| q.to_array()))
        .map(f64::to_bits)
        .collect()
}

/// Runs `steps` in segments; before segment k runs `change(k, sim)`. Returns the final bits
/// and the state saved before each segment.
fn run_segments(
    mut sim: Simulation,
    segments: &[u64],
    change: &dyn Fn(usize, &mut Simulation),
) -> (Vec<u64>, Vec<talus_core::simulation::SimState>) {
    let mut saved = Vec::new();
    for (k, &n) in segments.iter().enumerate() {
        change(k, &mut sim);
        saved.push(sim.state());
        sim.advance(n);
        assert!(sim.instability().is_none(), "{:?}", sim.instability());
    }
    (bits(&sim), saved)
}

fn changes(k: usize, s: &mut Simulation) {
    match k {
        1 => {
            let top = Vec3::new(0.05, 0.14, 0.05);
            s.add_particles(&[ParticleSpec::new(9001, 0, 0, top).with_velocity(Vec3::new(0.0, -0.5, 0.0))])
                .unwrap();
            s.set_external_load(2, Vec3::new(0.0, 0.02, 0.0), Vec3::new(0.0, 0.0, 1e-5))
                .unwrap();
        }
        2 => s.remove_particles(&[5, 9]).unwrap(),
        _ => {}
    }
}

fn resume_equals_uninterrupted(mesh: bool, n: usize, dt: f64, segments: &[u64]) {
    let scene = || boxed(n, mesh, dt);
    let (want, saved) = run_segments(scene(), segments, &changes);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        for (k, st) in saved.iter().enumerate().skip(1) {
            let got = pool.install(|| {
                let mut sim = scene();
                sim.restore(st).unwrap();
                // the change of segment k was made before its state was saved
                let (b, _) = run_segments(sim, &segments[k..], &|j, s| {
                    if j > 0 {
                        changes(j + k, s)
                    }
                });
                b
            });
            assert!(
                got == want,
                "mesh {mesh}: resumed at segment {k} on {threads} thread(s) differs"
            );
        }
    }
    // the comparison can fail: a state without its contact histories gives other bits
    let mut st = saved[3].clone();
    let nb = st.neighbors.as_mut().unwrap();
    assert!(nb.pairs.iter().any(|c| c.touched) || nb.walls.iter().any(|c| c.active));
    for c in &mut nb.pairs {
        c.history = Default::default();
    }
    for c in &mut nb.walls {
        c.history = Default::default();
    }
    let mut sim = scene();
    sim.restore(&st).unwrap();
    let (b, _) = run_segments(sim, &segments[3..], &|_, _| {});
    assert!(b != want, "mesh {mesh}: histories make no difference");
}

#[test]
fn spheres_resume_with_the_same_bits() {
    resume_equals_uninterrupted(false, 100, 1e-5, &[3000, 1500, 1500, 1500]);
}

#[test]
fn icosahedra_resume_with_the_same_bits() {
    resume_equals_uninterrupted(true, 40, 1e-5, &[8000, 2000, 2000, 2000]);
}

/// A free sphere without gravity or contacts under a constant external force: velocity Verlet
/// is exact for constant forces, v = F t / m, x = x₀ + F t² / (2m); the spin follows the torque
/// with I = 0.4 m r².
#[test]
fn external_load_accelerates_as_newton_says() {
    let mut b = SceneBuilder::new(Settings::new(1e-4));
    let m = b.material("m", 1000.0, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.5,
        friction: 0.0,
        rolling_friction: 0.0,
    });
    let s = b.sphere_shape("s", 0.02);
    b.particles("one", vec![ParticleSpec::new(7, s, m, Vec3::ZERO)]);
    let mut sim = b.build().unwrap().sim;
    sim.advance(10);
    assert_eq!(sim.particles().vel[0], Vec3::ZERO);
    let (f, t) = (Vec3::new(1e-3, -2e-3, 5e-4), Vec3::new(0.0, 0.0, 1e-7));
    sim.set_external_load(7, f, t).unwrap();
    sim.advance(1000);
    let p = sim.particles();
    let (mass, r, time) = (p.mass[0], p.radius[0], 1000.0 * 1e-4);
    let want_v = f / mass * time;
    let want_x = 0.5 * f / mass * time * time;
    let want_w = t / (0.4 * mass * r * r) * time;
    assert!(
        (p.vel[0] - want_v).length() < 1e-12 * want_v.length(),
        "{:?} {want_v:?}",
        p.vel[0]
    );
    assert!(
        (p.pos[0] - want_x).length() < 1e-9 * want_x.length(),
        "{:?} {want_x:?}",
        p.pos[0]
    );
    assert!((p.omega[0] - want_w).length() < 1e-12 * want_w.length());
    // released: the velocity stays
    sim.set_external_load(7, Vec3::ZERO, Vec3::ZERO).unwrap();
    let v = sim.particles().vel[0];
    sim.advance(10);
    assert!((sim.particles().vel[0] - v).length() < 1e-15);
}

#[test]
fn added_particles_fall_and_land_and_removed_ones_leave() {
    let mut sim = boxed(20, false, 1e-5);
    sim.advance(20_000);
    let spec = ParticleSpec::new(500, 0, 0, Vec3::new(0.05, 0.3, 0.05));
    sim.add_particles(&[spec]).unwrap();
    assert_eq!(sim.particles().len(), 21);
    // free fall until it meets the bed (nothing near it at first)
    sim.advance(1000);
    let i = sim.index_of(500).unwrap();
    let t = 1000.0 * 1e-5;
    assert!((sim.particles().vel[i].y - G.y * t).abs() < 1e-12);
    sim.advance(40_000);
    let i = sim.index_of(500).unwrap();
    let y = sim.particles().pos[i].y;
    assert!(y > 0.0 && y < 0.1, "landed on the bed: y = {y}");
    // stopped by the bed (it arrived at about 2.2 m/s)
    let v = sim.particles().vel[i].length();
    assert!(v < 1.0 && y > 0.004, "held by the bed: |v| = {v}, y = {y}");
    sim.remove_particles(&[500, 1]).unwrap();
    sim.advance(1);
    assert_eq!(sim.particles().len(), 19);
    assert!(sim.index_of(500).is_none() && sim.index_of(1).is_none());
}

#[test]
fn bad_changes_are_refused_and_change_nothing() {
    let mut sim = boxed(10, false, 1e-5);
    sim.advance(10);
    let before = sim.state();
    let at = |id| ParticleSpec::new(id, 0, 0, Vec3::new(0.05, 0.2, 0.05));
    assert_eq!(sim.add_particles(&[at(3)]), Err(RuntimeError::DuplicateId(3)));
    assert_eq!(sim.add_particles(&[at(50), at(50)]), Err(RuntimeError::DuplicateId(50)));
    assert_eq!(
        sim.add_particles(&[ParticleSpec { shape: 4, ..at(51) }]),
        Err(RuntimeError::UnknownShape(4))
    );
    assert_eq!(
        sim.add_particles(&[ParticleSpec { material: 2, ..at(52) }]),
        Err(RuntimeError::BadMaterial(2))
    );
    let nan = ParticleSpec {
        pos: Vec3::new(f64::NAN, 0.0, 0.0),
        ..at(53)
    };
    assert!(matches!(
        sim.add_particles(&[at(60), nan]),
        Err(RuntimeError::BadValue { id: 53, .. })
    ));
    let tiny = ParticleSpec {
        radius: Some(-1.0),
        ..at(54)
    };
    assert!(matches!(
        sim.add_particles(&[tiny]),
        Err(RuntimeError::BadValue { id: 54, .. })
    ));
    assert_eq!(sim.remove_particles(&[1, 77]), Err(RuntimeError::UnknownId(77)));
    assert_eq!(
        sim.set_external_load(77, Vec3::ZERO, Vec3::ZERO),
        Err(RuntimeError::UnknownId(77))
    );
    assert!(sim
        .set_external_load(1, Vec3::new(f64::INFINITY, 0.0, 0.0), Vec3::ZERO)
        .is_err());
    assert!(sim.state() == before, "a refused change altered the state");
    // restore: another time step, or a state that names a wall the scene lacks
    let mut other = boxed(10, false, 2e-5);
    assert!(other.restore(&before).unwrap_err().to_string().contains("dt"));
    let mut bad = before.clone();
    bad.neighbors
        .as_mut()
        .unwrap()
        .walls
        .push(talus_core::simulation::state::WallContact {
            id: 1,
            wall: 99,
            feature: 0,
            history: Default::default(),
            active: false,
        });
    let mut same = boxed(10, false, 1e-5);
    assert!(same.restore(&bad).is_err());
    assert!(same.restore(&before).is_ok());
}
