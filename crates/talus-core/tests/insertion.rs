//! Streams and size distributions: the mass flow asked for, the sizes asked for (Kolmogorov–
//! Smirnov at the 1 % level, discrete weights within binomial error), no overlap at insertion,
//! the same particles however `advance` is batched, on any thread count and after a restore.

mod support;

use support::{ks, ks_critical, phi};
use talus_core::builder::{SceneBuilder, Settings};
use talus_core::dist::{Draw, SizeDist, Sizes};
use talus_core::insert::{Amount, Inlet, StreamSpec};
use talus_core::material::Interaction;
use talus_core::{Simulation, Vec3};

const DT: f64 = 1e-5;

/// Glass spheres from a disc inlet 0.3 m up, falling into a box of planes (floor at y = 0,
/// sides at ±0.06); `walls = false`: free fall.
fn scene(amount: Amount, diameter: Option<SizeDist>, walls: bool) -> Simulation {
    let mut b = SceneBuilder::new(Settings::new(DT).with_gravity(Vec3::new(0.0, -9.81, 0.0)));
    let glass = b.material("glass", 2500.0, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.3,
        friction: 0.5,
        rolling_friction: 0.0,
    });
    let ball = b.sphere_shape("ball", 0.004);
    if walls {
        b.plane_wall("floor", Vec3::ZERO, Vec3::Y, glass);
        for (p, n) in [(-0.06, 1.0), (0.06, -1.0)] {
            b.plane_wall("x", Vec3::new(p, 0.0, 0.0), Vec3::new(n, 0.0, 0.0), glass);
            b.plane_wall("z", Vec3::new(0.0, 0.0, p), Vec3::new(0.0, 0.0, n), glass);
        }
    }
    b.stream(
        "pour",
        StreamSpec {
            inlet: Inlet::Disc {
                center: Vec3::new(0.0, 0.3, 0.0),
                normal: -Vec3::Y,
                radius: 0.05,
            },
            amount,
            draw: Draw {
                shapes: vec![(ball, 1.0)],
                diameter: diameter.map(Sizes::number),
                scale: None,
            },
            material: glass,
            velocity: Vec3::new(0.0, -2.0, 0.0),
            start: 0.0,
            stop: f64::INFINITY,
            every: None,
            seed: 11,
            random_orientation: false,
        },
    );
    b.build().expect("a valid scene").sim
}

fn total_mass(s: &Simulation) -> f64 {
    s.particles().mass.iter().sum()
}

#[test]
fn mass_flow_is_met_within_two_percent() {
    let q = 0.3;
    let mut s = scene(
        Amount::MassFlow(q),
        Some(SizeDist::Uniform { lo: 0.002, hi: 0.003 }),
        false,
    );
    let k = s.streams()[0].every_steps;
    // inserted mass at each insertion, against time: the slope of a least-squares line
    let (mut ts, mut ms) = (Vec::new(), Vec::new());
    for _ in 0..40 {
        s.advance(k);
        ts.push(s.time());
        ms.push(total_mass(&s));
    }
    let n = ts.len() as f64;
    let (mt, mm) = (ts.iter().sum::<f64>() / n, ms.iter().sum::<f64>() / n);
    let cov: f64 = ts.iter().zip(&ms).map(|(t, m)| (t - mt) * (m - mm)).sum();
    let var: f64 = ts.iter().map(|t| (t - mt) * (t - mt)).sum();
    let slope = cov / var;
    println!(
        "mass flow {slope:.6} kg/s for {q} ({:+.3} %)",
        100.0 * (slope / q - 1.0)
    );
    assert!((slope / q - 1.0).abs() < 0.02, "flow {slope} kg/s for {q}");
    let r = s.stream_reports()[0];
    assert_eq!(r.blocked, 0);
    assert!((r.inserted_mass - r.requested).abs() < 1e-4, "{r:?}");
    assert_eq!(r.inserted as usize, s.particles().len());
}

#[test]
fn a_number_rate_inserts_that_many() {
    let mut s = scene(Amount::Rate(20_000.0), None, false);
    s.advance(3000);
    let r = s.stream_reports()[0];
    // every insertion pays what it owes, up to one particle
    assert!((r.inserted as f64 - r.requested).abs() <= 1.0, "{r:?}");
    assert!(r.requested > 500.0, "{r:?}");
}

fn inserted_diameters(dist: SizeDist) -> Vec<f64> {
    let mut s = scene(Amount::Rate(30_000.0), Some(dist), false);
    s.advance(8000);
    assert_eq!(s.stream_reports()[0].blocked, 0);
    s.particles().radius.iter().map(|r| 2.0 * r).collect()
}

#[test]
fn inserted_sizes_follow_uniform_and_normal_distributions() {
    let d = inserted_diameters(SizeDist::Uniform { lo: 0.002, hi: 0.003 });
    let n = d.len();
    assert!(n > 1500, "{n}");
    let stat = ks(d, |x| ((x - 0.002) / 0.001).clamp(0.0, 1.0));
    println!(
        "uniform diameters: n = {n}, D = {stat:.4}, 1 % critical {:.4}",
        ks_critical(n)
    );
    assert!(
        stat < ks_critical(n),
        "uniform: D = {stat}, critical {}",
        ks_critical(n)
    );

    let (mean, std) = (0.0025, 0.0002);
    let d = inserted_diameters(SizeDist::Normal { mean, std });
    let n = d.len();
    // the normal truncated at ±3 std
    let (lo, hi) = (phi(-3.0), phi(3.0));
    let stat = ks(d, |x| ((phi((x - mean) / std) - lo) / (hi - lo)).clamp(0.0, 1.0));
    println!(
        "normal diameters: n = {n}, D = {stat:.4}, 1 % critical {:.4}",
        ks_critical(n)
    );
    assert!(stat < ks_critical(n), "normal: D = {stat}, critical {}", ks_critical(n));
}

#[test]
fn discrete_weights_hold_within_binomial_error() {
    let d = inserted_diameters(SizeDist::Discrete {
        values: vec![0.002, 0.003],
        weights: vec![7.0, 3.0],
    });
    let n = d.len() as f64;
    let small = d.iter().filter(|&&x| x == 0.002).count() as f64 / n;
    let sigma = (0.7f64 * 0.3 / n).sqrt();
    assert!((small - 0.7).abs() < 3.0 * sigma, "{small} of {n}, sigma {sigma}");
}

/// No new particle overlaps another particle or a wall, insertion after insertion, into a box
/// that fills up until the inlet is blocked.
#[test]
fn never_inserts_overlapping_particles() {
    let mut s = scene(
        Amount::Rate(40_000.0),
        Some(SizeDist::Uniform { lo: 0.003, hi: 0.005 }),
        true,
    );
    s.setup();
    for _ in 0..60 {
        let next = s.next_insertion().unwrap();
        s.advance(next - s.step);
        let before = s.particles().len();
        s.insert_due();
        let p = s.particles();
        assert!(p.len() > before || s.stream_reports()[0].blocked > 0);
        for i in before..p.len() {
            for (w, wall) in s.walls().iter().enumerate() {
                let d = wall.signed_distance(p.pos[i]);
                assert!(d >= p.radius[i], "particle {} crosses wall {w}", p.id[i]);
            }
            for j in 0..p.len() {
                let gap = p.pos[i].distance(p.pos[j]) - p.radius[i] - p.radius[j];
                assert!(
                    j == i || gap >= 0.0,
                    "particles {} and {} overlap by {}",
                    p.id[i],
                    p.id[j],
                    -gap
                );
            }
        }
    }
    assert!(s.instability().is_none(), "{:?}", s.instability());
}

fn bits(s: &Simulation) -> Vec<u64> {
    let p = s.particles();
    let mut v: Vec<u64> = p.id.clone();
    v.extend(p.pos.iter().chain(&p.vel).flat_map(|x| x.to_array()).map(f64::to_bits));
    v
}

#[test]
fn same_particles_however_advance_is_batched_and_after_a_restore() {
    let make = || {
        scene(
            Amount::MassFlow(0.5),
            Some(SizeDist::Normal {
                mean: 0.004,
                std: 0.0004,
            }),
            true,
        )
    };
    let mut a = make();
    a.advance(4000);
    let mut b = make();
    for n in [1, 7, 333, 1000, 59, 2600] {
        b.advance(n);
    }
    assert_eq!(b.step, 4000);
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.state(), b.state());
    // restored half way into a new simulation of the same scene, on two threads
    let mut c = make();
    c.advance(1700);
    let saved = c.state();
    let mut d = make();
    d.restore(&saved).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| d.advance(2300));
    assert_eq!(bits(&a), bits(&d));
}

/// A box inlet with a wall mesh (a cuboid) and a plane through it: new spheres keep their
/// radius from both, measured as `Wall::signed_distance` does (unsigned for the mesh).
#[test]
fn box_inlet_keeps_clear_of_mesh_and_plane_walls() {
    let mut b = SceneBuilder::new(Settings::new(DT));
    let glass = b.material("glass", 2500.0, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.3,
        friction: 0.5,
        rolling_friction: 0.0,
    });
    let ball = b.sphere_shape("ball", 0.004);
    let mut cube = talus_core::mesh::primitives::cuboid(0.02, 0.02, 0.02);
    cube.vertices.iter_mut().for_each(|v| *v += Vec3::splat(0.01));
    b.mesh_wall("block", &cube, talus_core::geometry::sphere_trimesh::CURVATURE, glass);
    b.plane_wall("cut", Vec3::new(0.0, 0.005, 0.0), Vec3::Y, glass);
    b.stream(
        "fill",
        StreamSpec {
            inlet: Inlet::Box {
                min: Vec3::ZERO,
                max: Vec3::splat(0.04),
            },
            amount: Amount::Rate(2e5),
            draw: Draw {
                shapes: vec![(ball, 1.0)],
                diameter: Some(Sizes::number(SizeDist::Uniform { lo: 0.002, hi: 0.004 })),
                scale: None,
            },
            material: glass,
            velocity: Vec3::ZERO,
            start: 0.0,
            stop: f64::INFINITY,
            every: Some(1e-3),
            seed: 5,
            random_orientation: false,
        },
    );
    let mut s = b.build().expect("a valid scene").sim;
    s.setup();
    s.insert_due();
    let p = s.particles();
    assert!(p.len() > 100, "{}", p.len());
    for i in 0..p.len() {
        for w in s.walls() {
            assert!(
                w.signed_distance(p.pos[i]) >= p.radius[i],
                "particle {} at {}",
                p.id[i],
                p.pos[i]
            );
        }
        for j in i + 1..p.len() {
            assert!(p.pos[i].distance(p.pos[j]) >= p.radius[i] + p.radius[j]);
        }
    }
}

/// A pack of one shape without a distribution places as before; with sizes and a mixture it
/// gives the sizes and shares asked for.
#[test]
fn packs_draw_sizes_and_shapes() {
    use talus_core::builder::PackSpec;
    use talus_core::pack::Region;
    let make = |draw: Option<Draw>| {
        let mut b = SceneBuilder::new(Settings::new(DT));
        let glass = b.material("glass", 2500.0, 1e7, 0.3);
        b.default_interaction(Interaction {
            restitution: 0.3,
            friction: 0.5,
            rolling_friction: 0.0,
        });
        let small = b.sphere_shape("small", 0.003);
        let _big = b.sphere_shape("big", 0.005);
        let spec = PackSpec {
            region: Region::Box {
                min: Vec3::ZERO,
                max: Vec3::splat(0.2),
            },
            count: 3000,
            shape: small,
            material: glass,
            seed: 9,
            velocity: Vec3::ZERO,
            random_orientation: false,
        };
        match draw {
            None => b.pack("bed", spec),
            Some(d) => b.pack_drawn("bed", spec, d),
        }
        b.build().expect("a valid scene").sim
    };
    let plain = make(None);
    let single = make(Some(Draw::single(0)));
    assert_eq!(plain.particles().pos, single.particles().pos);
    let sized = make(Some(Draw {
        shapes: vec![(0, 1.0)],
        diameter: Some(Sizes::number(SizeDist::Uniform { lo: 0.002, hi: 0.006 })),
        scale: None,
    }));
    let d: Vec<f64> = sized.particles().radius.iter().map(|r| 2.0 * r).collect();
    let n = d.len();
    let stat = ks(d, |x| ((x - 0.002) / 0.004).clamp(0.0, 1.0));
    assert!(stat < ks_critical(n), "D = {stat}, critical {}", ks_critical(n));
    let mixed = make(Some(Draw {
        shapes: vec![(0, 0.25), (1, 0.75)],
        diameter: None,
        scale: None,
    }));
    let big = mixed.particles().shape.iter().filter(|&&s| s == 1).count() as f64 / 3000.0;
    assert!((big - 0.75).abs() < 3.0 * (0.75f64 * 0.25 / 3000.0).sqrt(), "{big}");
    assert!(mixed.particles().radius.iter().all(|&r| r == 0.0015 || r == 0.0025));
}
