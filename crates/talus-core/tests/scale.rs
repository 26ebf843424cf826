//! Scale distributions (`scale = {...}` in a pack or stream group): every mesh particle is its
//! shape scaled by a factor drawn from the distribution and snapped to one of the classes made
//! at build time (`dist::Scale`). The factors follow the distribution (Kolmogorov–Smirnov at the
//! 1 % level), each particle's mass and inertia are its class's (ρ V s³, ρ I s⁵), spheres take
//! the factor on their diameter, a stream of scaled shapes restores bit for bit, and bad
//! distributions are named.

mod support;

use std::sync::Arc;
use support::{ks, ks_critical, phi};
use talus_core::builder::{PackSpec, SceneBuilder, Settings};
use talus_core::dist::{Draw, Scale, SizeDist, Sizes, SCALE_CLASSES};
use talus_core::insert::{Amount, Inlet, StreamSpec};
use talus_core::material::Interaction;
use talus_core::mesh::primitives::icosphere;
use talus_core::pack::Region;
use talus_core::shape::MeshShape;
use talus_core::{Simulation, Vec3};

const DT: f64 = 1e-5;
const RHO: f64 = 2500.0;

fn builder() -> (SceneBuilder, u32, u32, u32) {
    let mut b = SceneBuilder::new(Settings::new(DT).with_gravity(Vec3::new(0.0, -9.81, 0.0)));
    let glass = b.material("glass", RHO, 1e7, 0.3);
    b.default_interaction(Interaction {
        restitution: 0.3,
        friction: 0.5,
        rolling_friction: 0.0,
    });
    let ico = b.mesh_shape("ico", Arc::new(MeshShape::new(&icosphere(0, 0.002), 4.0)));
    let ball = b.sphere_shape("ball", 0.003);
    (b, glass, ico, ball)
}

fn draw(shapes: Vec<(u32, f64)>, scale: SizeDist) -> Draw {
    Draw {
        shapes,
        diameter: None,
        scale: Some(Scale::new(Sizes::number(scale))),
    }
}

fn pack(shapes: Vec<(u32, f64)>, scale: SizeDist, count: usize) -> Simulation {
    let (mut b, glass, _, _) = builder();
    let spec = PackSpec {
        region: Region::Box {
            min: Vec3::ZERO,
            max: Vec3::splat(0.1),
        },
        count,
        shape: 0,
        material: glass,
        seed: 4,
        velocity: Vec3::ZERO,
        random_orientation: true,
    };
    b.pack_drawn("bed", spec, draw(shapes, scale));
    b.build().expect("a valid scene").sim
}

/// The factor of each mesh particle: the cube root of its mass over the unscaled shape's.
fn factors(s: &Simulation) -> Vec<f64> {
    let base = match &s.shapes()[0] {
        talus_core::shape::Shape::Mesh(m) => RHO * m.volume,
        _ => unreachable!(),
    };
    let p = s.particles();
    (0..p.len())
        .filter(|&i| matches!(s.shapes()[p.shape[i] as usize], talus_core::shape::Shape::Mesh(_)))
        .map(|i| (p.mass[i] / base).cbrt())
        .collect()
}

#[test]
fn a_pack_of_scaled_icosahedra_follows_the_uniform_distribution_with_exact_mass_properties() {
    let (lo, hi) = (0.8, 1.25);
    let s = pack(vec![(0, 1.0)], SizeDist::Uniform { lo, hi }, 2000);
    let f = factors(&s);
    assert_eq!(f.len(), 2000);
    let d = ks(f.clone(), |x| ((x - lo) / (hi - lo)).clamp(0.0, 1.0));
    println!(
        "uniform scales: n = {}, D = {d:.4}, 1 % critical {:.4}",
        f.len(),
        ks_critical(f.len())
    );
    assert!(d < ks_critical(f.len()), "D = {d}, critical {}", ks_critical(f.len()));
    // one shape per class, the same name; each particle's mass and inertia are its class's
    assert!(s.shapes().len() <= 2 + SCALE_CLASSES, "{}", s.shapes().len());
    let talus_core::shape::Shape::Mesh(base) = &s.shapes()[0] else {
        unreachable!()
    };
    let step = (hi / lo).ln() / (SCALE_CLASSES - 1) as f64;
    let p = s.particles();
    let mut classes = std::collections::BTreeSet::new();
    #[allow(clippy::needless_range_loop)] // i indexes the particle arrays and the factors alike
    for i in 0..p.len() {
        let talus_core::shape::Shape::Mesh(m) = &s.shapes()[p.shape[i] as usize] else {
            panic!("a mesh particle became a sphere")
        };
        classes.insert(p.shape[i]);
        let k = (m.volume / base.volume).cbrt();
        assert!((k - f[i]).abs() < 1e-12, "{k} {}", f[i]);
        assert!((lo * (1.0 - 1e-12)..=hi * (1.0 + 1e-12)).contains(&k), "{k}");
        // a class value: lo e^(j step)
        let j = (k / lo).ln() / step;
        assert!((j - j.round()).abs() < 1e-6, "{k} is not a class");
        assert!((p.mass[i] - RHO * base.volume * k.powi(3)).abs() < 1e-12 * p.mass[i]);
        let want = base.unit_inertia * RHO * k.powi(5);
        assert!((p.inertia[i] - want).length() < 1e-12 * want.length());
        assert!((m.bounding_radius - k * base.bounding_radius).abs() < 1e-15);
    }
    assert!(classes.len() > 150, "{} classes used", classes.len());
}

#[test]
fn spheres_take_the_factor_on_their_diameter_and_a_mixture_keeps_its_weights() {
    let s = pack(
        vec![(0, 0.5), (1, 0.5)],
        SizeDist::Discrete {
            values: vec![0.5, 2.0],
            weights: vec![1.0, 1.0],
        },
        1000,
    );
    let p = s.particles();
    let mut n = [0usize; 4];
    for i in 0..p.len() {
        match &s.shapes()[p.shape[i] as usize] {
            talus_core::shape::Shape::Sphere { .. } => {
                let k = p.radius[i] / 0.0015;
                assert!(k == 0.5 || k == 2.0, "{k}");
                n[(k > 1.0) as usize] += 1;
            }
            talus_core::shape::Shape::Mesh(_) => {}
        }
    }
    let f = factors(&s);
    for k in &f {
        assert!((k - 0.5).abs() < 1e-12 || (k - 2.0).abs() < 1e-12, "{k}");
        n[2 + (*k > 1.0) as usize] += 1;
    }
    // two mesh classes, made once
    assert_eq!(s.shapes().len(), 4);
    let sd = (1000.0f64 * 0.25 * 0.75).sqrt();
    for c in n {
        assert!((c as f64 - 250.0).abs() < 4.0 * sd, "{n:?}");
    }
}

fn stream(seed: u64) -> Simulation {
    let (mut b, glass, ico, _) = builder();
    b.stream(
        "pour",
        StreamSpec {
            inlet: Inlet::Disc {
                center: Vec3::new(0.0, 0.3, 0.0),
                normal: -Vec3::Y,
                radius: 0.05,
            },
            amount: Amount::MassFlow(0.3),
            draw: draw(
                vec![(ico, 1.0)],
                SizeDist::LogNormal {
                    median: 1.0,
                    sigma: 0.15,
                },
            ),
            material: glass,
            velocity: Vec3::new(0.0, -2.0, 0.0),
            start: 0.0,
            stop: f64::INFINITY,
            every: None,
            seed,
            random_orientation: true,
        },
    );
    b.build().expect("a valid scene").sim
}

fn bits(s: &Simulation) -> Vec<u64> {
    let p = s.particles();
    let mut v: Vec<u64> = p.id.clone();
    v.extend(p.shape.iter().map(|&k| k as u64));
    v.extend(
        p.pos
            .iter()
            .chain(&p.vel)
            .chain(&p.omega)
            .flat_map(|x| x.to_array())
            .map(f64::to_bits),
    );
    v
}

#[test]
fn a_stream_of_scaled_shapes_meets_its_mass_flow_follows_the_lognormal_and_restores_bit_for_bit() {
    let mut a = stream(1);
    a.advance(20_000);
    let f = factors(&a);
    assert!(f.len() > 500, "{}", f.len());
    let r = &a.stream_reports()[0];
    assert_eq!(r.blocked, 0, "{r:?}");
    // mass flow: what was asked for by now, within one particle
    let largest = RHO * 4.0 * 1.6f64.powi(3) * 0.002f64.powi(3); // above the largest particle's mass
    assert!((r.inserted_mass - r.requested).abs() < largest, "{r:?}");
    let inserted: f64 = a.particles().mass.iter().sum();
    assert!((inserted - r.inserted_mass).abs() < 1e-12 * inserted);
    assert!(
        (inserted / (0.3 * a.time()) - 1.0).abs() < 0.02,
        "{inserted} kg in {} s",
        a.time()
    );
    // ln s: a normal truncated at ±3 sigma
    let (plo, phi_hi) = (phi(-3.0), phi(3.0));
    let d = ks(f.clone(), |x| {
        ((phi(x.ln() / 0.15) - plo) / (phi_hi - plo)).clamp(0.0, 1.0)
    });
    println!(
        "lognormal scales (mass-flow stream): n = {}, D = {d:.4}, 1 % critical {:.4}; mass flow {:+.3} %",
        f.len(),
        ks_critical(f.len()),
        100.0 * (inserted / (0.3 * a.time()) - 1.0)
    );
    assert!(d < ks_critical(f.len()), "D = {d}, critical {}", ks_critical(f.len()));
    // halfway restore on two threads: the same particles, classes and all
    let mut c = stream(1);
    c.advance(9000);
    let saved = c.state();
    let mut e = stream(1);
    e.restore(&saved).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| e.advance(11_000));
    assert_eq!(bits(&a), bits(&e));
    // another seed: other particles
    let mut o = stream(2);
    o.advance(20_000);
    assert_ne!(bits(&a), bits(&o));
}

#[test]
fn bad_scale_distributions_and_scale_with_diameter_are_refused_by_key() {
    let refuse = |d: Draw| {
        let (mut b, glass, _, _) = builder();
        let spec = PackSpec {
            region: Region::Box {
                min: Vec3::ZERO,
                max: Vec3::splat(0.1),
            },
            count: 10,
            shape: 0,
            material: glass,
            seed: 1,
            velocity: Vec3::ZERO,
            random_orientation: false,
        };
        b.pack_drawn("bed", spec, d);
        b.build().unwrap_err().0
    };
    let e = refuse(draw(vec![(0, 1.0)], SizeDist::Uniform { lo: 1.2, hi: 0.8 }));
    assert_eq!(e[0].key, "particles.bed.scale.uniform", "{e:?}");
    assert!(e[0].hint.contains("scale factor"), "{e:?}");
    let e = refuse(draw(vec![(0, 1.0)], SizeDist::Normal { mean: 1.0, std: 0.5 }));
    assert_eq!(e[0].key, "particles.bed.scale.normal.std", "{e:?}");
    let mut both = draw(vec![(1, 1.0)], SizeDist::Fixed(1.1));
    both.diameter = Some(Sizes::number(SizeDist::Fixed(0.003)));
    let e = refuse(both);
    assert!(e.iter().any(|e| e.key == "particles.bed.scale"), "{e:?}");
    let e = refuse(draw(vec![(0, 1.0)], SizeDist::Fixed(f64::NAN)));
    assert_eq!(e[0].key, "particles.bed.scale", "{e:?}");
}
