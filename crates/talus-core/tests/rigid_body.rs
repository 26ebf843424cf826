//! Free rigid-body rotation: the intermediate-axis (Dzhanibekov) flip against its analytic period,
//! and conservation of energy and angular momentum (validation.md "Meshes and the volumetric model").

use talus_core::contact::ContactOptions;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::particles::{ParticleInit, Particles};
use talus_core::{Quat, SimConfig, Simulation, Vec3};

/// Complete elliptic integral of the first kind K(k), k the modulus, by the AGM.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..60 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Period of the body-frame angular velocity of a torque-free body (Landau & Lifshitz §37).
fn euler_period(i: Vec3, w: Vec3) -> f64 {
    let (i1, i2, i3) = (i.x, i.y, i.z);
    let l = i * w;
    let m2 = l.length_squared();
    let e2 = w.dot(l); // 2E
    if m2 > e2 * i2 {
        let k2 = (i2 - i1) * (e2 * i3 - m2) / ((i3 - i2) * (m2 - e2 * i1));
        4.0 * ellip_k(k2.sqrt()) * (i1 * i2 * i3 / ((i3 - i2) * (m2 - e2 * i1))).sqrt()
    } else {
        let k2 = (i3 - i2) * (m2 - e2 * i1) / ((i2 - i1) * (e2 * i3 - m2));
        4.0 * ellip_k(k2.sqrt()) * (i1 * i2 * i3 / ((i2 - i1) * (e2 * i3 - m2))).sqrt()
    }
}

fn free_body(inertia: Vec3, omega: Vec3, orient: Quat, dt: f64) -> Simulation {
    let mats = vec![Material {
        name: "m".into(),
        density: 1000.0,
        youngs_modulus: 1e7,
        poisson_ratio: 0.3,
    }];
    let table = PairTable::new(&mats, |_, _| Interaction {
        restitution: 0.5,
        friction: 0.5,
        rolling_friction: 0.0,
    });
    let mut p = Particles::default();
    let init = ParticleInit {
        id: 1,
        pos: Vec3::ZERO,
        vel: Vec3::new(0.1, 0.0, 0.0),
        omega,
        orient,
        radius: 1.0,
        density: 1000.0,
        material: 0,
        shape: 0,
        fixed: false,
    };
    p.push_rigid(&init, 1.0, inertia);
    let cfg = SimConfig {
        dt,
        gravity: Vec3::ZERO,
        skin: 0.1,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    Simulation::new(cfg, mats, table, p, vec![])
}

#[test]
fn intermediate_axis_flips_with_the_analytic_period() {
    let inertia = Vec3::new(1.0, 2.0, 3.0);
    let orient = Quat::from_axis_angle(Vec3::new(0.3, -0.2, 0.9).normalize(), 0.8);
    for w_body in [
        Vec3::new(0.01, 1.0, 0.01),
        Vec3::new(0.05, 1.0, -0.02),
        Vec3::new(0.02, 1.0, 0.0),
    ] {
        let period = euler_period(inertia, w_body);
        let dt = period / 50_000.0;
        let mut s = free_body(inertia, orient * w_body, orient, dt);
        let steps = (4.2 * period / dt) as usize;
        // times at which the intermediate component of ω (body frame) changes sign
        let mut crossings = Vec::new();
        let body_w2 = |s: &Simulation| (s.particles().orient[0].inverse() * s.particles().omega[0]).y;
        let mut prev = body_w2(&s);
        let energy = |s: &Simulation| {
            let pi = s.particles().orient[0].inverse() * s.particles().angmom[0];
            0.5 * (pi * pi / inertia).element_sum()
        };
        let (e0, l0) = (energy(&s), s.particles().angmom[0]);
        let (mut de, mut dl) = (0.0f64, 0.0f64);
        for _ in 0..steps {
            s.step();
            de = de.max((energy(&s) / e0 - 1.0).abs());
            dl = dl.max((s.particles().angmom[0] - l0).length() / l0.length());
            let w2 = body_w2(&s);
            if w2.signum() != prev.signum() {
                // linear interpolation inside the step
                crossings.push(s.time() - dt * w2 / (w2 - prev));
            }
            prev = w2;
        }
        assert!(crossings.len() >= 7, "only {} flips", crossings.len());
        let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        println!(
            "ω_body0 = {w_body:?}: analytic period {period:.4} s, measured {:.4} s over {} flips ({:.2e} relative)",
            2.0 * half,
            crossings.len() - 1,
            (2.0 * half / period - 1.0).abs()
        );
        println!("  over {steps} steps: max |ΔE|/E = {de:.2e}, max |ΔL|/|L| = {dl:.2e}");
        assert!((2.0 * half / period - 1.0).abs() < 0.01);
        assert!(
            steps >= 100_000 && de < 1e-8 && dl < 1e-12,
            "energy {de:e}, angular momentum {dl:e}"
        );
        // the centre moves uniformly
        assert!((s.particles().pos[0].x - 0.1 * s.time()).abs() < 1e-9);
    }
}

#[test]
fn energy_and_angular_momentum_are_conserved_over_1e5_steps() {
    let inertia = Vec3::new(0.7, 1.9, 3.1);
    let orient = Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 0.4);
    let w_body = Vec3::new(0.3, 1.0, 0.2);
    let dt = 2e-4;
    let mut s = free_body(inertia, orient * w_body, orient, dt);
    let l0 = s.particles().angmom[0];
    let e0 = 0.5 * s.particles().omega[0].dot(l0);
    let (mut de, mut dl) = (0.0f64, 0.0f64);
    for _ in 0..100_000 {
        s.step();
        let p = &s.particles();
        // energy from the orientation (I in the body frame), not from the stored ω
        let pi = p.orient[0].inverse() * p.angmom[0];
        let e = 0.5 * (pi * pi / inertia).element_sum();
        de = de.max((e / e0 - 1.0).abs());
        dl = dl.max((p.angmom[0] - l0).length() / l0.length());
    }
    let period = euler_period(inertia, w_body);
    println!(
        "1e5 steps of dt = {dt} ({:.1} periods): max |ΔE|/E = {de:.2e}, max |ΔL|/|L| = {dl:.2e}",
        1e5 * dt / period
    );
    assert!(de < 1e-8, "energy drift {de:e}");
    assert!(dl < 1e-12, "angular momentum drift {dl:e}");
    assert!((s.particles().orient[0].length() - 1.0).abs() < 1e-12);
}
