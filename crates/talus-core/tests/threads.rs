//! One thread and several give the same bits. The scenes are large enough that every loop of
//! the step takes its parallel form on a multi-thread pool (4 force blocks, more particles than
//! `tuning::STREAM_MIN` for the integration loops), so this compares the serial
//! and the parallel execution of every stage, with the batched sphere kernel (no rolling
//! resistance) and with the scalar one (EPSD2).

use talus_core::contact::ContactOptions;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

/// A jittered lattice of 17 280 spheres of two sizes and materials, spaced so that most
/// neighbours overlap slightly, with random velocities and spins, in a box of planes.
fn scene(rolling: f64) -> Simulation {
    scene_with(rolling, true)
}

/// [`scene`], with or without its walls.
fn scene_with(rolling: f64, with_walls: bool) -> Simulation {
    let mats = vec![
        Material {
            name: "glass".into(),
            density: 2500.0,
            youngs_modulus: 5e7,
            poisson_ratio: 0.25,
        },
        Material {
            name: "steel".into(),
            density: 7800.0,
            youngs_modulus: 2e8,
            poisson_ratio: 0.3,
        },
    ];
    let table = PairTable::new(&mats, |a, b| Interaction {
        restitution: if a == b { 0.5 } else { 0.3 },
        friction: 0.4,
        rolling_friction: rolling,
    });
    let mut rng = Rng::new(11);
    let mut u = |a: f64, b: f64| a + (b - a) * rng.uniform();
    let mut p = Particles::default();
    let (nx, ny, nz) = (36, 15, 32);
    let h = 0.0099; // lattice spacing against diameters up to 0.01
    let mut id = 0;
    for ix in 0..nx {
        for iy in 0..ny {
            for iz in 0..nz {
                id += 1;
                let small = u(0.0, 1.0) < 0.3;
                p.push(&ParticleInit {
                    id: 1000 + 7 * id, // ids unrelated to storage order
                    pos: Vec3::new(
                        (ix as f64 + 0.5) * h + u(-1e-5, 1e-5),
                        (iy as f64 + 0.5) * h + u(-1e-5, 1e-5),
                        (iz as f64 + 0.5) * h + u(-1e-5, 1e-5),
                    ),
                    vel: Vec3::new(u(-0.5, 0.5), u(-0.5, 0.5), u(-0.5, 0.5)),
                    omega: Vec3::new(u(-20.0, 20.0), u(-20.0, 20.0), u(-20.0, 20.0)),
                    orient: Quat::IDENTITY,
                    radius: if small { 0.0047 } else { 0.005 },
                    density: if small { 7800.0 } else { 2500.0 },
                    material: small as u32,
                    shape: 0,
                    fixed: iy == 0 && ix % 3 == 0,
                });
            }
        }
    }
    let plane = |point: Vec3, normal: Vec3| Wall::Plane {
        point,
        normal,
        material: 1,
    };
    let mut walls = vec![
        plane(Vec3::ZERO, Vec3::Y),
        plane(Vec3::ZERO, Vec3::X),
        plane(Vec3::new(nx as f64 * h, 0.0, 0.0), -Vec3::X),
        plane(Vec3::ZERO, Vec3::Z),
        plane(Vec3::new(0.0, 0.0, nz as f64 * h), -Vec3::Z),
    ];
    if !with_walls {
        walls.clear();
    }
    let cfg = SimConfig {
        dt: 2e-6,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        skin: 0.0003,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 50,
    };
    Simulation::new(cfg, mats, table, p, walls)
}

/// Every particle's state as bits, in id order.
fn state(sim: &Simulation) -> Vec<(u64, [u64; 9])> {
    let p = &sim.particles();
    let mut rows: Vec<_> = (0..p.len())
        .map(|i| {
            let (x, v, w) = (p.pos[i], p.vel[i], p.omega[i]);
            (p.id[i], [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z].map(f64::to_bits))
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    rows
}

/// 400 steps on `threads` threads, by single steps or in uneven batches through
/// `Simulation::advance` (fused kicks).
fn run(threads: usize, rolling: f64, batched: bool) -> (Vec<(u64, [u64; 9])>, u64, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = scene(rolling);
        if batched {
            for n in [1, 150, 7, 242] {
                sim.advance(n);
            }
        } else {
            for _ in 0..400 {
                sim.step();
            }
        }
        assert_eq!(sim.step, 400);
        assert!(sim.instability().is_none());
        (state(&sim), sim.counters().rebuilds, sim.stats().contacts)
    })
}

/// One thread by single steps against two threads in fused batches: the same bits.
#[test]
fn one_and_two_threads_agree_bit_for_bit() {
    for rolling in [0.0, 0.05] {
        let (a, ra, ca) = run(1, rolling, false);
        let (b, rb, cb) = run(2, rolling, true);
        // the scene must exercise what it claims: contacts by the thousand, rebuilds and sorts
        assert!(ca > 10_000, "only {ca} contacts");
        assert!(ra >= 3, "only {ra} rebuilds");
        assert!(
            a.len() > talus_core::tuning::STREAM_MIN,
            "too few particles for the parallel loops"
        );
        assert_eq!((ra, ca), (rb, cb));
        let diff = a.iter().zip(&b).filter(|(x, y)| x != y).count();
        assert_eq!(
            diff, 0,
            "rolling {rolling}: {diff} particles differ between 1 and 2 threads"
        );
    }
}

/// Every overlapping pair is evaluated, and its force reaches both of its particles, also
/// across force blocks (the scene has 4 blocks, so cross-block sums are taken at every level of
/// the task tree): without walls the contact forces cancel, and the particles' forces add up to
/// their weight.
#[test]
fn every_contact_is_evaluated_and_reaches_both_particles() {
    let mut sim = scene_with(0.0, false);
    sim.setup();
    let p = &sim.particles();
    let g = sim.config().gravity;
    let (mut sum, mut scale, mut weight) = (Vec3::ZERO, 0.0, Vec3::ZERO);
    for i in 0..p.len() {
        sum += p.force[i];
        scale += p.force[i].length();
        weight += p.mass[i] * g;
    }
    assert!(
        (sum - weight).length() < 1e-12 * scale,
        "{sum:?} against {weight:?} (scale {scale})"
    );
    // and every overlapping pair was evaluated: the force stage's contact count against a
    // separate search (the candidate scan works through the pair list in runs of 1024)
    let touching = sim.initial_overlaps(0.0).len();
    assert!(touching > 10_000, "only {touching} contacts");
    assert_eq!(sim.stats().contacts, touching);
}
