//! Chung & Ooi (2011), "Benchmark tests for verifying discrete element modelling codes at
//! particle impact level", Granular Matter 13:643–656: tests 1–8 through the public core API.
//!
//! Parameters and expected values: `docs/benchmarks.md` §5.1 and
//! `docs/validation.md` ("Acceptance criteria"). Where the published value is a closed form (Hertz, rigid-body
//! gross sliding) the bound is the paper's own 1 %. Where it was read off a figure (the digitised
//! curves `benchmark{4,5,6,8}_graph*.dat` of the Kratos DEMApplication reproduction), each test
//! states the reading precision it assumes.
//!
//! Where the LIGGGHTS model that Talus implements (sphere-physics.md) differs from the codes in
//! the paper (the partial-slip regime of tests 5, 6 and 8 and, for test 6, the Coulomb bound),
//! the test says so, checks the engine instead against [`spec_plane_impact`], a separate scalar
//! re-implementation of sphere-physics.md §4, §6.2–6.3 and §7.1 written for this file, and checks
//! the paper's numbers with the engine options under which they are the model's answer.
//!
//! Conventions of every sphere–plane case: the plane is y = 0 with normal +y; the sphere comes
//! down (−y) and, when it has one, moves along +x; spins are about z. The contact point is then
//! at −R ŷ from the centre and its tangential velocity is `v_x + R ω_z` (rigid-body arm R, as in
//! the paper). Run with `--nocapture` to see the tables.

use std::f64::consts::PI;
use std::time::Instant;
use talus_core::contact::{ContactOptions, MeshModel};
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::particles::{ParticleInit, Particles};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

// ---------------------------------------------------------------------------------------------
// helpers
// ---------------------------------------------------------------------------------------------

fn material(name: &str, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> Material {
    Material {
        name: name.into(),
        density,
        youngs_modulus,
        poisson_ratio,
    }
}

/// A wall material of infinite stiffness (its density and Poisson ratio are never used).
fn rigid() -> Material {
    material("rigid", 1.0, f64::INFINITY, 0.3)
}

fn interaction(restitution: f64, friction: f64) -> Interaction {
    Interaction {
        restitution,
        friction,
        rolling_friction: 0.0,
    }
}

/// LIGGGHTS defaults: attractive normal force kept, viscous tangential damping in stick.
const LIGGGHTS: ContactOptions = ContactOptions {
    limit_force: false,
    tangential_damping: true,
    mesh_model: MeshModel::Volumetric,
};

/// The options under which the tangential impulse obeys |J_t| ≤ μ J_n (see test 6).
const COULOMB: ContactOptions = ContactOptions {
    limit_force: true,
    tangential_damping: false,
    mesh_model: MeshModel::Volumetric,
};

fn sphere_mass(r: f64, rho: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r * rho
}

/// `E* = [(1-ν1²)/E1 + (1-ν2²)/E2]⁻¹`; E2 = ∞ gives the rigid-wall value.
fn e_star(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus)
}

/// The closed form of benchmarks.md §5.1 for an elastic head-on impact: (δ_max, F_max, t_c).
fn hertz(es: f64, rs: f64, ms: f64, v: f64) -> (f64, f64, f64) {
    let d = (15.0 * ms * v * v / (16.0 * es * rs.sqrt())).powf(0.4);
    (d, 4.0 / 3.0 * es * rs.sqrt() * d.powf(1.5), 2.943920 * d / v)
}

fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// Collects failed checks so that a test prints its whole table before it fails.
#[derive(Default)]
struct Checks(Vec<String>, f64);

impl Checks {
    /// The engine's final (v_x, v_y, ω_z) against [`spec_plane_impact`]: 1e-9 relative (the same
    /// algorithm with other rounding; a wrong variant of the model differs by far more).
    fn spec(&mut self, what: &str, o: &Outcome, c: &PlaneCase) {
        let (vx, vy, wz) = spec_plane_impact(c);
        for (name, got, want) in [
            ("v_x", o.vel[0].x, vx),
            ("v_y", o.vel[0].y, vy),
            ("ω_z", o.omega[0].z, wz),
        ] {
            self.1 = self.1.max(rel(got, want));
            self.rel(&format!("{what}: {name} vs spec model"), got, want, 1e-9);
        }
    }

    fn rel(&mut self, what: &str, got: f64, want: f64, tol: f64) {
        let r = rel(got, want);
        if r.is_nan() || r > tol {
            self.0.push(format!(
                "{what}: got {got:.6e}, want {want:.6e}, relative error {r:.3e} > {tol:.1e}"
            ));
        }
    }

    fn abs(&mut self, what: &str, got: f64, want: f64, tol: f64) {
        let d = (got - want).abs();
        if d.is_nan() || d > tol {
            self.0.push(format!(
                "{what}: got {got:.6}, want {want:.6}, |difference| {d:.3e} > {tol:.1e}"
            ));
        }
    }

    fn truth(&mut self, what: &str, ok: bool) {
        if !ok {
            self.0.push(what.to_string());
        }
    }

    #[track_caller]
    fn finish(self) {
        assert!(
            self.0.is_empty(),
            "{} check(s) failed:\n  {}",
            self.0.len(),
            self.0.join("\n  ")
        );
    }
}

/// One sphere of a scenario.
struct Body {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    radius: f64,
    mat: u32,
}

/// What one impact produced.
struct Outcome {
    /// Final velocities and spins, per body.
    vel: Vec<Vec3>,
    omega: Vec<Vec3>,
    /// Contact duration from the linearly interpolated zero crossings of the gap [s].
    t_contact: f64,
    /// Contact duration as (steps with a contact) × dt [s].
    t_contact_steps: f64,
    /// Largest overlap reported by the engine [m].
    max_overlap: f64,
    /// Largest |force| on body 0 [N].
    max_force: f64,
    /// Linear and angular momentum (about the origin, spin included), before and after.
    momentum: [Vec3; 2],
    angular_momentum: [Vec3; 2],
    /// Neighbour-list builds, including the first.
    rebuilds: u64,
}

fn momenta(sim: &Simulation) -> (Vec3, Vec3) {
    let p = &sim.particles();
    let mut lin = Vec3::ZERO;
    let mut ang = Vec3::ZERO;
    for i in 0..p.len() {
        let m = p.mass[i];
        lin += m * p.vel[i];
        ang += m * p.pos[i].cross(p.vel[i]) + 0.4 * m * p.radius[i] * p.radius[i] * p.omega[i];
    }
    (lin, ang)
}

/// The gap between the bodies: against the single wall if there is one, else between
/// particles 0 and 1. The engine's contact is gap ≤ 0 (walls) or gap < 0 (pairs).
fn gap(sim: &Simulation) -> f64 {
    let p = &sim.particles();
    match sim.walls().first() {
        Some(w) => w.signed_distance(p.pos[0]) - p.radius[0],
        None => (p.pos[0] - p.pos[1]).length() - p.radius[0] - p.radius[1],
    }
}

/// Runs one impact from first touch to separation. `coeff` applies to every material pair.
/// The caller places the bodies a couple of steps away from touching.
fn impact(
    materials: Vec<Material>,
    coeff: Interaction,
    opt: ContactOptions,
    bodies: &[Body],
    walls: Vec<Wall>,
    dt: f64,
    skin: f64,
) -> Outcome {
    let table = PairTable::new(&materials, |_, _| coeff);
    let mut p = Particles::default();
    for (k, b) in bodies.iter().enumerate() {
        p.push(&ParticleInit {
            id: k as u64 + 1,
            pos: b.pos,
            vel: b.vel,
            omega: b.omega,
            orient: Quat::IDENTITY,
            radius: b.radius,
            density: materials[b.mat as usize].density,
            material: b.mat,
            shape: 0,
            fixed: false,
        });
    }
    let cfg = SimConfig {
        dt,
        gravity: Vec3::ZERO,
        skin,
        domain: None,
        contact: opt,
        sort_every: 0,
    };
    let mut sim = Simulation::new(cfg, materials, table, p, walls);
    let (l0, a0) = momenta(&sim);
    let mut prev = gap(&sim);
    assert!(prev > 0.0, "bodies must start apart");
    let (mut t_in, mut t_out) = (f64::NAN, f64::NAN);
    let mut started = false;
    let mut steps_in_contact = 0u64;
    let mut max_overlap: f64 = 0.0;
    let mut max_force: f64 = 0.0;
    // generous cap: every scenario here separates within a few thousand steps
    for _ in 0..200_000 {
        sim.step();
        assert!(sim.instability().is_none(), "{:?}", sim.instability());
        let g = gap(&sim);
        let touching = sim.stats().contacts > 0;
        let t_prev = sim.time() - dt;
        if touching {
            if !started {
                started = true;
                t_in = t_prev + dt * prev / (prev - g);
            }
            steps_in_contact += 1;
            max_overlap = max_overlap.max(sim.stats().max_overlap);
            max_force = max_force.max(sim.particles().force[0].length());
        } else if started {
            t_out = t_prev + dt * prev / (prev - g);
            break;
        }
        prev = g;
    }
    assert!(t_out.is_finite(), "the bodies did not separate");
    let (l1, a1) = momenta(&sim);
    Outcome {
        vel: sim.particles().vel.clone(),
        omega: sim.particles().omega.clone(),
        t_contact: t_out - t_in,
        t_contact_steps: steps_in_contact as f64 * dt,
        max_overlap,
        max_force,
        momentum: [l0, l1],
        angular_momentum: [a0, a1],
        rebuilds: sim.counters().rebuilds,
    }
}

/// A sphere-on-plane scenario: sphere material, wall material, coefficients, options, radius,
/// velocity (v.y < 0), spin about z, and the time step as t_c / `steps`, t_c the elastic Hertz
/// contact time at the normal speed.
#[derive(Clone)]
struct PlaneCase {
    sphere: Material,
    wall: Material,
    coeff: Interaction,
    opt: ContactOptions,
    radius: f64,
    vel: Vec3,
    spin: f64,
    steps: f64,
}

impl PlaneCase {
    fn dt(&self) -> f64 {
        let vn = -self.vel.y;
        assert!(vn > 0.0);
        let m = sphere_mass(self.radius, self.sphere.density);
        hertz(e_star(&self.sphere, &self.wall), self.radius, m, vn).2 / self.steps
    }

    /// Starting height: touching after about two steps.
    fn y0(&self) -> f64 {
        self.radius + 2.3 * (-self.vel.y) * self.dt()
    }

    fn run(&self) -> Outcome {
        self.run_with_skin(0.1 * self.radius)
    }

    fn run_with_skin(&self, skin: f64) -> Outcome {
        let body = Body {
            pos: Vec3::new(0.0, self.y0(), 0.0),
            vel: self.vel,
            omega: Vec3::new(0.0, 0.0, self.spin),
            radius: self.radius,
            mat: 0,
        };
        impact(
            vec![self.sphere.clone(), self.wall.clone()],
            self.coeff,
            self.opt,
            &[body],
            vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
            self.dt(),
            skin,
        )
    }
}

/// A separate re-implementation of the sphere–plane contact of sphere-physics.md (§2 mixing,
/// §4.1 setup without history update, §4.2 velocity Verlet order, §6.2 Hertz with damping from
/// restitution, §6.3 history with projection and the Coulomb cap on k_t|s|, the viscous term only
/// in stick, §7.1–7.2 wall kernel with arm r − δ/2 and history zeroed off contact), reduced to
/// the x–y plane with spin about z: the reference for the engine where the paper's codes use
/// another tangential model. Returns the final (v_x, v_y, ω_z).
fn spec_plane_impact(c: &PlaneCase) -> (f64, f64, f64) {
    let (s, w) = (&c.sphere, &c.wall);
    let yeff = e_star(s, w);
    let geff = 1.0
        / (2.0 * (2.0 - s.poisson_ratio) * (1.0 + s.poisson_ratio) / s.youngs_modulus
            + 2.0 * (2.0 - w.poisson_ratio) * (1.0 + w.poisson_ratio) / w.youngs_modulus);
    let le = c.coeff.restitution.ln();
    let beta = le / (le * le + PI * PI).sqrt();
    let mu = c.coeff.friction;
    let r = c.radius;
    let m = sphere_mass(r, s.density);
    let inertia = 0.4 * m * r * r;
    let dt = c.dt();
    let sqrt56 = (5.0f64 / 6.0).sqrt();
    // state
    let (mut y, mut vx, mut vy, mut wz, mut shear) = (c.y0(), c.vel.x, c.vel.y, c.spin, 0.0f64);
    // force and torque on the sphere; `shear` is advanced only when `update`
    let force = |y: f64, vx: f64, vy: f64, wz: f64, shear: &mut f64, update: bool| -> Option<(f64, f64, f64)> {
        if y > r {
            *shear = 0.0;
            return None;
        }
        let delta = r - y;
        let arm = r - 0.5 * delta;
        let vtr = vx + arm * wz; // contact point at −arm ŷ: (ω ẑ) × (−arm ŷ) = arm ω x̂
        let a = (r * delta).sqrt();
        let (sn, st) = (2.0 * yeff * a, 8.0 * geff * a);
        let kn = 4.0 / 3.0 * yeff * a;
        let gamman = -2.0 * sqrt56 * beta * (sn * m).sqrt();
        let gammat = if c.opt.tangential_damping {
            -2.0 * sqrt56 * beta * (st * m).sqrt()
        } else {
            0.0
        };
        let mut fnorm = kn * delta - gamman * vy;
        if c.opt.limit_force && fnorm < 0.0 {
            fnorm = 0.0;
        }
        let mut sh = *shear;
        if update {
            sh += vtr * dt;
        }
        let cap = mu * fnorm.abs();
        let ft = if st * sh.abs() > cap {
            if sh != 0.0 {
                let ft = -st * sh * (cap / (st * sh.abs()));
                if update {
                    sh = -ft / st;
                }
                ft
            } else {
                0.0
            }
        } else {
            -st * sh - gammat * vtr
        };
        if update {
            *shear = sh;
        }
        // torque (−arm ŷ) × (F_t x̂) = arm F_t ẑ
        Some((ft, fnorm, arm * ft))
    };
    let (mut fx, mut fy, mut tz) = force(y, vx, vy, wz, &mut shear, false).unwrap_or((0.0, 0.0, 0.0));
    let mut started = false;
    for _ in 0..200_000 {
        vx += 0.5 * dt / m * fx;
        vy += 0.5 * dt / m * fy;
        y += dt * vy;
        wz += 0.5 * dt / inertia * tz;
        let f = force(y, vx, vy, wz, &mut shear, true);
        (fx, fy, tz) = f.unwrap_or((0.0, 0.0, 0.0));
        vx += 0.5 * dt / m * fx;
        vy += 0.5 * dt / m * fy;
        wz += 0.5 * dt / inertia * tz;
        match f {
            Some(_) => started = true,
            None if started => return (vx, vy, wz),
            None => {}
        }
    }
    panic!("spec model: no separation");
}

/// Linear interpolation of the first upward zero crossing of y(x), over sorted x.
fn first_upward_zero(xs: &[f64], ys: &[f64]) -> Option<f64> {
    (1..xs.len())
        .find(|&k| ys[k - 1] < 0.0 && ys[k] >= 0.0)
        .map(|k| xs[k - 1] + (xs[k] - xs[k - 1]) * (-ys[k - 1]) / (ys[k] - ys[k - 1]))
}

/// Linear interpolation in a table of (x, y) sorted by x.
fn interp(table: &[(f64, f64)], x: f64) -> f64 {
    let k = table.iter().position(|q| q.0 >= x).unwrap_or(table.len() - 1).max(1);
    let ((x0, y0), (x1, y1)) = (table[k - 1], table[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

// ---------------------------------------------------------------------------------------------
// Test 1: elastic normal impact of two identical spheres
// ---------------------------------------------------------------------------------------------

#[test]
fn test1_two_identical_spheres_elastic_normal_impact() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    // (name, E, ν, ρ, published δ_max [m], F_max [N], t_c [s])
    let cases = [
        ("glass", 48e9, 0.20, 2800.0, 274.1e-6, 10.70e3, 40.35e-6),
        ("limestone", 20e9, 0.25, 2500.0, 368.3e-6, 7.108e3, 54.21e-6),
    ];
    let (r, v) = (0.010, 10.0);
    println!("T1  two spheres R = {r} m, ±{v} m/s, e = 1, dt = t_c/1000");
    println!(
        "{:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "material", "δmax µm", "Hertz", "Fmax kN", "Hertz", "tc µs", "Hertz"
    );
    for (name, y, nu, rho, d_pub, f_pub, t_pub) in cases {
        let m = material(name, rho, y, nu);
        let (d, f, tc) = hertz(e_star(&m, &m), 0.5 * r, 0.5 * sphere_mass(r, rho), 2.0 * v);
        // the closed form reproduces the published (4-digit) numbers
        ck.rel(&format!("T1 {name} closed-form δ_max vs published"), d, d_pub, 1e-3);
        ck.rel(&format!("T1 {name} closed-form F_max vs published"), f, f_pub, 1e-3);
        ck.rel(&format!("T1 {name} closed-form t_c vs published"), tc, t_pub, 1e-3);
        let dt = tc / 1000.0;
        let g0 = 2.3 * 2.0 * v * dt;
        let bodies = [
            Body {
                pos: Vec3::new(-r - 0.5 * g0, 0.0, 0.0),
                vel: Vec3::new(v, 0.0, 0.0),
                omega: Vec3::ZERO,
                radius: r,
                mat: 0,
            },
            Body {
                pos: Vec3::new(r + 0.5 * g0, 0.0, 0.0),
                vel: Vec3::new(-v, 0.0, 0.0),
                omega: Vec3::ZERO,
                radius: r,
                mat: 0,
            },
        ];
        let o = impact(vec![m], interaction(1.0, 0.0), LIGGGHTS, &bodies, vec![], dt, 0.1 * r);
        println!(
            "{:<10} {:>9.3} {:>9.3} {:>9.4} {:>9.4} {:>9.3} {:>9.3}",
            name,
            o.max_overlap * 1e6,
            d * 1e6,
            o.max_force * 1e-3,
            f * 1e-3,
            o.t_contact * 1e6,
            tc * 1e6
        );
        ck.rel(&format!("T1 {name} δ_max"), o.max_overlap, d, 0.01);
        ck.rel(&format!("T1 {name} F_max"), o.max_force, f, 0.01);
        ck.rel(&format!("T1 {name} t_c"), o.t_contact, tc, 0.01);
        ck.rel(&format!("T1 {name} t_c (step count)"), o.t_contact_steps, tc, 0.01);
        // elastic: both leave with their approach speed
        ck.rel(&format!("T1 {name} rebound velocity"), o.vel[0].x, -v, 1e-6);
        ck.rel(&format!("T1 {name} rebound velocity"), o.vel[1].x, v, 1e-6);
    }
    println!("T1 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 2: elastic normal impact of a sphere on a plane
// ---------------------------------------------------------------------------------------------

#[test]
fn test2_sphere_on_plane_elastic_normal_impact() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r, v) = (0.10, 0.2);
    let al = material("Al alloy", 2699.0, 70e9, 0.30);
    let mg = material("Mg alloy", 1800.0, 40e9, 0.35);
    // (sphere, wall, published δ_max, F_max, t_c): the paper's rigid plane, then the
    // same-material deformable plane listed in benchmarks.md (3 significant figures there).
    let cases = [
        (&al, rigid(), 49.72e-6, 11.37e3, 731.8e-6, "rigid"),
        (&mg, rigid(), 52.12e-6, 7.233e3, 767.2e-6, "rigid"),
        (&al, al.clone(), 65.6e-6, 8.62e3, 966e-6, "same"),
        (&mg, mg.clone(), 68.8e-6, 5.48e3, 1012e-6, "same"),
    ];
    println!("T2  sphere R = {r} m on a plane at {v} m/s, e = 1, dt = t_c/1000");
    println!(
        "{:<9} {:<6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "material", "wall", "δmax µm", "Hertz", "Fmax kN", "Hertz", "tc µs", "Hertz"
    );
    for (s, w, d_pub, f_pub, t_pub, wname) in cases {
        let (d, f, tc) = hertz(e_star(s, &w), r, sphere_mass(r, s.density), v);
        let what = format!("T2 {} on {wname} plane", s.name);
        let pub_tol = if wname == "rigid" { 1e-3 } else { 5e-3 };
        ck.rel(&format!("{what}: closed-form δ_max vs published"), d, d_pub, pub_tol);
        ck.rel(&format!("{what}: closed-form F_max vs published"), f, f_pub, pub_tol);
        ck.rel(&format!("{what}: closed-form t_c vs published"), tc, t_pub, pub_tol);
        let o = PlaneCase {
            sphere: s.clone(),
            wall: w.clone(),
            coeff: interaction(1.0, 0.0),
            opt: LIGGGHTS,
            radius: r,
            vel: Vec3::new(0.0, -v, 0.0),
            spin: 0.0,
            steps: 1000.0,
        }
        .run();
        println!(
            "{:<9} {:<6} {:>9.3} {:>9.3} {:>9.4} {:>9.4} {:>9.2} {:>9.2}",
            s.name,
            wname,
            o.max_overlap * 1e6,
            d * 1e6,
            o.max_force * 1e-3,
            f * 1e-3,
            o.t_contact * 1e6,
            tc * 1e6
        );
        ck.rel(&format!("{what}: δ_max"), o.max_overlap, d, 0.01);
        ck.rel(&format!("{what}: F_max"), o.max_force, f, 0.01);
        ck.rel(&format!("{what}: t_c"), o.t_contact, tc, 0.01);
        ck.rel(&format!("{what}: t_c (step count)"), o.t_contact_steps, tc, 0.01);
        ck.rel(&format!("{what}: rebound velocity"), o.vel[0].y, v, 1e-6);
    }
    println!("T2 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 3: normal sphere–plane impact with different coefficients of restitution
// ---------------------------------------------------------------------------------------------

#[test]
fn test3_restitution_sweep() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r, v) = (2.5e-3, 3.9);
    let alumina = material("Al oxide", 4000.0, 380e9, 0.23);
    let iron = material("cast iron", 7000.0, 100e9, 0.25);
    // elastic limit on the rigid plane (benchmarks.md, 3–4 digits): δ_max, F_max, t_c
    let elastic = [(&alumina, 8.09e-6, 615.0, 6.11e-6), (&iron, 17.19e-6, 507.0, 12.98e-6)];
    let e_in = [0.1, 0.3, 0.5, 0.7, 0.9, 1.0];
    println!("T3  sphere R = {r} m on a rigid plane at {v} m/s, dt = t_c/1000: e_out = v'_n / v_n");
    println!(
        "{:<10} {:>5} {:>9} {:>9} {:>8} {:>8} {:>8}",
        "material", "e_in", "e_out", "rel.err", "tc µs", "δmax µm", "Fmax N"
    );
    for (s, d_pub, f_pub, t_pub) in elastic {
        let (d, f, tc) = hertz(e_star(s, &rigid()), r, sphere_mass(r, s.density), v);
        ck.rel(&format!("T3 {} closed-form δ_max vs published", s.name), d, d_pub, 2e-3);
        ck.rel(&format!("T3 {} closed-form F_max vs published", s.name), f, f_pub, 2e-3);
        ck.rel(&format!("T3 {} closed-form t_c vs published", s.name), tc, t_pub, 2e-3);
        for &e in &e_in {
            let o = PlaneCase {
                sphere: s.clone(),
                wall: rigid(),
                coeff: interaction(e, 0.0),
                opt: LIGGGHTS,
                radius: r,
                vel: Vec3::new(0.0, -v, 0.0),
                spin: 0.0,
                steps: 1000.0,
            }
            .run();
            let e_out = o.vel[0].y / v;
            println!(
                "{:<10} {:>5.2} {:>9.5} {:>9.2e} {:>8.3} {:>8.3} {:>8.1}",
                s.name,
                e,
                e_out,
                rel(e_out, e),
                o.t_contact * 1e6,
                o.max_overlap * 1e6,
                o.max_force
            );
            ck.rel(&format!("T3 {} e_out for e_in = {e}", s.name), e_out, e, 0.01);
            if e == 1.0 {
                ck.rel(&format!("T3 {} elastic δ_max", s.name), o.max_overlap, d, 0.01);
                ck.rel(&format!("T3 {} elastic F_max", s.name), o.max_force, f, 0.01);
                ck.rel(&format!("T3 {} elastic t_c", s.name), o.t_contact, tc, 0.01);
            }
        }
    }
    // The remaining error is the time step's: at e = 0.1 it falls with dt (first order, from the
    // end of the contact), so e_out → e_in, i.e. the LIGGGHTS damping mapping is exact for Hertz.
    let errs: Vec<f64> = [1000.0, 4000.0, 16000.0]
        .iter()
        .map(|&steps| {
            let o = PlaneCase {
                sphere: alumina.clone(),
                wall: rigid(),
                coeff: interaction(0.1, 0.0),
                opt: LIGGGHTS,
                radius: r,
                vel: Vec3::new(0.0, -v, 0.0),
                spin: 0.0,
                steps,
            }
            .run();
            rel(o.vel[0].y / v, 0.1)
        })
        .collect();
    println!(
        "T3  Al oxide e_in = 0.1: relative error {:.2e} / {:.2e} / {:.2e} at dt = t_c/1000, /4000, /16000",
        errs[0], errs[1], errs[2]
    );
    ck.truth(
        &format!("T3 e_out must converge to e_in as dt → 0: {errs:?}"),
        errs[1] < 0.35 * errs[0] && errs[2] < 0.35 * errs[1] && errs[2] < 3e-4,
    );
    println!("T3 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 4: oblique impact at constant speed, varying incidence (Kharaz, Gorham & Salman 2001)
// ---------------------------------------------------------------------------------------------

#[test]
fn test4_oblique_impact_constant_speed() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r, v, mu, e) = (2.5e-3, 3.9, 0.092, 0.98);
    let alumina = material("Al oxide", 4000.0, 380e9, 0.23);
    // the plate is the Al alloy (deformable): E* and G* mix both materials
    let plate = material("Al alloy", 2700.0, 70e9, 0.33);
    let angles: [f64; 18] = [
        5.0, 10.0, 15.0, 17.5, 20.0, 22.5, 25.0, 27.5, 30.0, 32.5, 35.0, 40.0, 45.0, 50.0, 60.0, 70.0, 80.0, 85.0,
    ];
    let case = |th: f64, wall: &Material| {
        let t = th.to_radians();
        PlaneCase {
            sphere: alumina.clone(),
            wall: wall.clone(),
            coeff: interaction(e, mu),
            opt: LIGGGHTS,
            radius: r,
            vel: Vec3::new(v * t.sin(), -v * t.cos(), 0.0),
            spin: 0.0,
            steps: 2000.0,
        }
    };
    // (e_t, ω', contact-point rebound angle [deg]) of an outcome
    let measure = |o: &Outcome, vt: f64| {
        let w = o.omega[0].z;
        (
            o.vel[0].x / vt,
            w,
            ((o.vel[0].x + r * w) / o.vel[0].y).atan().to_degrees(),
        )
    };
    println!("T4  alumina R = {r} m on an Al alloy plate at {v} m/s, μ = {mu}, e = {e}, dt = t_c/2000");
    println!(
        "{:>5} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8}",
        "θ°", "e_t", "rigid", "ω' rad/s", "rigid", "γ' deg", "rigid"
    );
    let mut rows = Vec::new();
    for &th in &angles {
        let t = th.to_radians();
        let (vt, vn) = (v * t.sin(), v * t.cos());
        let (et, w, reb) = measure(&case(th, &plate).run(), vt);
        // rigid-body gross sliding (valid above tan θ = 3.5 μ (1+e), θ = 32.5°)
        let et_rb = 1.0 - mu * (1.0 + e) / t.tan();
        let w_rb = -2.5 * mu * (1.0 + e) * vn / r;
        let reb_rb = ((vt - 3.5 * mu * (1.0 + e) * vn) / (e * vn)).atan().to_degrees();
        println!("{th:>5.1} {et:>8.4} {et_rb:>8.4} {w:>9.1} {w_rb:>9.1} {reb:>8.2} {reb_rb:>8.2}");
        rows.push((th, et, w, reb, et_rb, w_rb, reb_rb));
    }
    let row = |th: f64| *rows.iter().find(|q| q.0 == th).unwrap();
    ck.abs(
        "T4 gross-sliding onset [deg]",
        (3.5 * mu * (1.0 + e)).atan().to_degrees(),
        32.5,
        0.05,
    );
    // Above the limit: the rigid-body table of benchmarks.md (3 digits there) agrees with the
    // formulas, and the engine agrees with them to 1 % (the lever arm r − δ/2 costs ~1e-3). The
    // rebound angle at 35–40° is a small difference of large numbers (3.7° from
    // v_t − 3.5 μ (1+e) v_n), so there it gets an absolute bound of 0.3° instead.
    let table = [
        (35.0, 0.740, -582.0, 3.7),
        (45.0, 0.818, -502.0, 20.3),
        (50.0, 0.847, -457.0, 29.5),
        (60.0, 0.895, -355.0, 48.2),
        (70.0, 0.934, -243.0, 65.1),
        (80.0, 0.968, -123.0, 79.0),
        (85.0, 0.984, -62.0, 84.8),
    ];
    for (th, et_tab, w_tab, reb_tab) in table {
        let q = row(th);
        ck.abs(&format!("T4 table e_t at {th}°"), q.4, et_tab, 6e-4);
        ck.abs(&format!("T4 table ω' at {th}°"), q.5, w_tab, 0.6);
        ck.abs(&format!("T4 table rebound angle at {th}°"), q.6, reb_tab, 0.06);
    }
    for th in angles.into_iter().filter(|&th| th >= 35.0) {
        let q = row(th);
        ck.rel(&format!("T4 e_t at {th}°"), q.1, q.4, 0.01);
        ck.rel(&format!("T4 ω' at {th}°"), q.2, q.5, 0.01);
        if th >= 45.0 {
            ck.rel(&format!("T4 rebound angle at {th}°"), q.3, q.6, 0.01);
        } else {
            ck.abs(&format!("T4 rebound angle at {th}°"), q.3, q.6, 0.3);
        }
    }
    // Below the limit, the paper's DEM curves (benchmark4_graph1–3.dat) hold two series,
    // "Al. alloy" and "Al. oxide"; the benchmarks.md numbers 0.948 / 0.687 / 0.624 / 0.616 /
    // 0.684 are the second. The first is this alumina-on-Al-alloy case. The second is reproduced
    // by the same sphere on an alumina plate (a rigid plate gives the same to 1e-3); that this is
    // the paper's set-up for it is our reading of the curves, not documented. The rebound-angle
    // file holds one curve twice, so it is compared with the Al alloy case only. Reading
    // precision assumed: ±0.02 in e_t (2 % of the 0–1 axis), ±12 rad/s in ω' (1.7 % of the
    // 0…−700 axis), ±0.5° in the rebound angle (0.5 % of the −10…90° axis): a digitised point of
    // a printed figure plus the scatter between the codes the paper compares (the largest
    // deviations seen are 0.013, 10.4 rad/s and 0.39°).
    let dig_alloy = [
        (5.0, 0.8987, -35.3, 3.76),
        (10.0, 0.6713, -223.7, -1.56),
        (15.0, 0.6129, -389.6, -5.54),
        (20.0, 0.6087, -519.1, -7.54),
        (25.0, 0.6334, -599.4, -7.54),
        (30.0, 0.6829, -617.6, -3.55),
    ];
    let dig_oxide = [
        (5.0, 0.9481, -19.3),
        (10.0, 0.6870, -213.0),
        (15.0, 0.6244, -377.8),
        (20.0, 0.6161, -510.6),
        (25.0, 0.6343, -599.4),
        (30.0, 0.6837, -616.5),
    ];
    println!("T4  below the gross-sliding limit against the digitised paper DEM");
    println!(
        "{:>5} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} | {:>8} {:>8} {:>9} {:>9}",
        "θ°", "e_t", "paper", "ω'", "paper", "γ'", "paper", "e_t Al2O3", "paper", "ω' Al2O3", "paper"
    );
    for (&(th, et_p, w_p, reb_p), &(_, et_po, w_po)) in dig_alloy.iter().zip(&dig_oxide) {
        let q = row(th);
        let (et_o, w_o, _) = measure(&case(th, &alumina).run(), v * th.to_radians().sin());
        println!(
            "{th:>5.1} {:>8.4} {et_p:>8.4} {:>9.1} {w_p:>9.1} {:>8.2} {reb_p:>8.2} | {et_o:>8.4} {et_po:>8.4} {w_o:>9.1} {w_po:>9.1}",
            q.1, q.2, q.3
        );
        ck.abs(
            &format!("T4 e_t at {th}° vs digitised (Al alloy plate)"),
            q.1,
            et_p,
            0.02,
        );
        ck.abs(&format!("T4 ω' at {th}° vs digitised (Al alloy plate)"), q.2, w_p, 12.0);
        ck.abs(
            &format!("T4 rebound angle at {th}° vs digitised (Al alloy plate)"),
            q.3,
            reb_p,
            0.5,
        );
        ck.abs(
            &format!("T4 e_t at {th}° vs digitised (alumina plate)"),
            et_o,
            et_po,
            0.02,
        );
        ck.abs(&format!("T4 ω' at {th}° vs digitised (alumina plate)"), w_o, w_po, 12.0);
    }
    // The shape: minimum of e_t near 20° (paper ≈ 0.616–0.62, ±0.03) and of ω' near 30°
    // (paper ≈ −617 rad/s, ±5 %), on the 2.5° grid of the sweep.
    let lowest = |k: usize| {
        rows.iter()
            .map(|q| (q.0, [q.1, q.2][k]))
            .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    };
    let (th_et, et_min) = lowest(0);
    let (th_w, w_min) = lowest(1);
    println!(
        "T4  min e_t = {et_min:.4} at {th_et}° (paper ≈ 0.616 at 20°); min ω' = {w_min:.1} rad/s at {th_w}° (paper ≈ −617 at 30°)"
    );
    ck.abs("T4 min e_t", et_min, 0.62, 0.03);
    ck.truth(
        &format!("T4 min e_t at {th_et}°, paper ≈ 20° (15–25°)"),
        (15.0..=25.0).contains(&th_et),
    );
    ck.rel("T4 min ω'", w_min, -617.0, 0.05);
    ck.truth(
        &format!("T4 min ω' at {th_w}°, paper ≈ 30° (25–35°)"),
        (25.0..=35.0).contains(&th_w),
    );
    // and the engine is the LIGGGHTS model in this regime too (same algorithm, different
    // rounding: 1e-9 relative)
    for th in [5.0, 15.0, 25.0] {
        let c = case(th, &plate);
        ck.spec(&format!("T4 {th}°"), &c.run(), &c);
    }
    println!("T4  largest relative difference engine vs spec model: {:.1e}", ck.1);
    println!("T4 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 5: constant normal velocity, varying tangential velocity
// ---------------------------------------------------------------------------------------------

#[test]
fn test5_oblique_constant_normal_velocity() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r, vn, mu, e) = (10e-6, 5.0, 0.3, 1.0);
    let steel = material("steel", 7850.0, 208e9, 0.30);
    let pe = material("polyethylene", 1400.0, 1e9, 0.40);
    // The plane is rigid, as in the paper's test ("impact with a rigid plane"). A plane of the
    // sphere's own material gives the same normalised curves: G*/E* = (1−ν)/(2(2−ν)) either way,
    // so only the time scale changes, and the overlap (δ_max × 2^0.4), which enters through the
    // arm r − δ/2 at the 1e-3 level (checked below for steel, to 0.01).
    let case = |s: &Material, wall: &Material, psi: f64| PlaneCase {
        sphere: s.clone(),
        wall: wall.clone(),
        coeff: interaction(e, mu),
        opt: LIGGGHTS,
        radius: r,
        vel: Vec3::new(psi * mu * vn, -vn, 0.0),
        spin: 0.0,
        steps: 1000.0,
    };
    // (normalised spin R ω'/(μ V_cn), normalised recoil ψ2 = V'_st/(μ V'_cn)) of an outcome
    let measure = |o: &Outcome| {
        (
            r * o.omega[0].z / (mu * vn),
            (o.vel[0].x + r * o.omega[0].z) / (mu * o.vel[0].y),
        )
    };
    // ψ1 = V_st / (μ V_cn); v_t = 0.1 … 70 m/s is ψ1 = 0.0667 … 46.7
    let psi = [
        0.0667, 0.333, 0.667, 1.0, 1.333, 1.667, 2.0, 2.333, 3.0, 3.333, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0, 20.0, 30.0,
        46.67,
    ];
    // digitised paper DEM (benchmark5_graph1/2.dat): ψ1 → spin, ψ1 → ψ2
    let dig_spin: [&[(f64, f64)]; 2] = [
        &[
            (1.0, -1.250),
            (2.0, -2.524),
            (3.0, -3.904),
            (4.0, -4.837),
            (5.0, -5.007),
            (6.0, -5.006),
            (10.0, -5.004),
            (20.0, -4.991),
        ],
        &[
            (1.0, -1.331),
            (2.0, -2.670),
            (3.0, -4.050),
            (4.0, -4.934),
            (5.0, -4.966),
            (6.0, -4.958),
            (10.0, -4.963),
            (20.0, -4.942),
        ],
    ];
    let dig_recoil: [&[(f64, f64)]; 2] = [
        &[
            (1.0, -0.747),
            (2.0, -1.533),
            (3.0, -2.440),
            (4.0, -2.787),
            (5.0, -2.0),
            (6.0, -1.013),
            (10.0, 3.013),
            (12.96, 6.013),
        ],
        &[
            (1.0, -0.880),
            (2.0, -1.760),
            (3.0, -2.680),
            (4.0, -2.933),
            (5.0, -2.0),
            (6.0, -1.0),
            (10.0, 3.0),
            (12.96, 6.013),
        ],
    ];
    println!("T5  R = {r} m on a rigid plane, v_n = {vn} m/s, μ = {mu}, e = {e}, dt = t_c/1000");
    println!(
        "{:<13} {:>7} {:>8} {:>9} {:>8} {:>9} {:>8} {:>9}",
        "material", "ψ1", "v_t m/s", "Rω'/μVcn", "paper", "ψ2", "paper", "ψ1−7"
    );
    for (k, s) in [&steel, &pe].into_iter().enumerate() {
        let d_max = hertz(e_star(s, &rigid()), r, sphere_mass(r, s.density), vn).0;
        println!("{:<13} δ_max / R = {:.4}", s.name, d_max / r);
        for &p in &psi {
            let c = case(s, &rigid(), p);
            let o = c.run();
            let (spin, psi2) = measure(&o);
            let (ds, dr) = if (1.0..=12.96).contains(&p) {
                (interp(dig_spin[k], p), interp(dig_recoil[k], p))
            } else {
                (f64::NAN, f64::NAN)
            };
            println!(
                "{:<13} {p:>7.3} {:>8.3} {spin:>9.4} {ds:>8.3} {psi2:>9.4} {dr:>8.3} {:>9.3}",
                s.name,
                p * mu * vn,
                p - 7.0
            );
            let what = format!("T5 {} at ψ1 = {p}", s.name);
            if p >= 8.0 {
                // Gross sliding: J_t = μ J_n, so the centre loses μ (1+e) V_cn and ψ2 = ψ1 − 3.5 (1+e)
                // (a difference of two numbers of size ψ1: its 1 % is taken of ψ1), and the spin
                // is R ω'/(μ V_cn) = −2.5 (1+e) = −5 with the rigid-body arm R. LIGGGHTS applies
                // the friction at the arm r − δ/2, which lowers the plateau to
                // −5 (1 − ⟨δ⟩_F / 2R), ⟨δ⟩_F the force-weighted mean overlap of a Hertz impact,
                // = δ_max B(1.4, ½)/B(1, ½) = 0.81758 δ_max. With δ_max / R = 0.65 % (steel) and
                // 2.7 % (polyethylene, E = 1 GPa) that is −4.987 and −4.946: the engine is
                // checked against this to 0.1 %, and against −5 to 1 % where the arm allows it
                // (steel; polyethylene is 1.09 % off, and the paper's digitised −4.96 is 0.7 % off).
                ck.abs(&format!("{what}: recoil ψ1 − 7"), psi2, p - 7.0, 0.01 * p);
                let plateau = -5.0 * (1.0 - 0.5 * 0.817575 * d_max / r);
                ck.rel(&format!("{what}: spin plateau with arm r − δ/2"), spin, plateau, 1e-3);
                if d_max / r < 0.02 {
                    ck.rel(&format!("{what}: spin plateau"), spin, -5.0, 0.01);
                }
            }
            if p <= 10.0 {
                // the published recoil curve stays within −4 … 6 over its range (ψ1 ≤ 13)
                ck.truth(
                    &format!("{what}: ψ2 = {psi2} outside −4 … 6"),
                    (-4.0..=6.0).contains(&psi2),
                );
            }
            if (6.0..=12.96).contains(&p) {
                // digitised paper values where the contact slides: spin to 1 %, recoil to ±0.1
                // (1 % of the −4 … 6 axis, the reading precision assumed)
                ck.rel(&format!("{what}: spin vs digitised"), spin, ds, 0.01);
                ck.abs(&format!("{what}: recoil vs digitised"), psi2, dr, 0.1);
            }
            // Below ψ1 ≈ 6 the contact sticks for part of the impact, and there the LIGGGHTS
            // tangential model (total-displacement spring F_t = −k_t(δ) s, k_t ∝ √δ) differs
            // from the paper's codes: at small ψ1 the tangential spring goes through almost a
            // full oscillation during the contact, so the spin stays near 0 and ψ2 ≈ +0.95 ψ1,
            // where the paper has ψ2 ≈ −0.75 ψ1 and spin ≈ −1.25 ψ1. That regime is checked
            // against the separate implementation of the model instead (1e-9).
            if p < 6.0 {
                ck.spec(&what, &o, &c);
            }
        }
    }
    println!(
        "T5  largest relative difference engine vs spec model (ψ1 < 6): {:.1e}",
        ck.1
    );
    // v_t = 70 m/s moves the sphere by 0.27 R during the contact, several times the skin/2 =
    // 0.05 R: the contact lives through neighbour-list rebuilds. A skin of 1e-3 R rebuilds every
    // few steps; the contact history must survive that bit for bit.
    for p in [0.333, 2.0, 46.67] {
        let c = case(&steel, &rigid(), p);
        let (a, b) = (c.run(), c.run_with_skin(1e-3 * r));
        println!(
            "T5  steel ψ1 = {p}: {} / {} list builds (skin 0.1 R / 1e-3 R), ω' {:.15e} / {:.15e}",
            a.rebuilds, b.rebuilds, a.omega[0].z, b.omega[0].z
        );
        ck.truth(
            &format!("T5 ψ1 = {p}: the small skin must rebuild during the contact"),
            b.rebuilds > 20,
        );
        ck.truth(
            &format!("T5 ψ1 = {p}: rebuilds during the contact changed the result"),
            a.vel[0] == b.vel[0] && a.omega[0] == b.omega[0],
        );
    }
    // the same-material plane gives the same normalised results
    for p in [1.0, 4.0, 10.0] {
        let (s_r, p_r) = measure(&case(&steel, &rigid(), p).run());
        let (s_s, p_s) = measure(&case(&steel, &steel, p).run());
        println!("T5  steel ψ1 = {p}: rigid plane ({s_r:.5}, {p_r:.5}), steel plane ({s_s:.5}, {p_s:.5})");
        ck.abs(
            &format!("T5 steel plane vs rigid plane, spin at ψ1 = {p}"),
            s_s,
            s_r,
            0.01,
        );
        ck.abs(
            &format!("T5 steel plane vs rigid plane, recoil at ψ1 = {p}"),
            p_s,
            p_r,
            0.01,
        );
    }
    println!("T5 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 6: constant normal velocity, varying spin (centre v_t = 0)
// ---------------------------------------------------------------------------------------------

/// The sphere of test 6 (R = 0.1 m, v_n = 0.2 m/s, μ = 0.4, e = 0.5 on a rigid plane), with its
/// spin set by x = 3.5 μ (1+e) V_cn / V_ct.
fn test6_case(s: &Material, x: f64, opt: ContactOptions) -> PlaneCase {
    let (r, vn, mu, e) = (0.1, 0.2, 0.4, 0.5);
    PlaneCase {
        sphere: s.clone(),
        wall: rigid(),
        coeff: interaction(e, mu),
        opt,
        radius: r,
        vel: Vec3::new(0.0, -vn, 0.0),
        spin: 3.5 * mu * (1.0 + e) * vn / x / r,
        steps: 1000.0,
    }
}

/// β = −V'_ct / V_ct and e_out of a test-6 outcome.
fn test6_measure(c: &PlaneCase, o: &Outcome) -> (f64, f64) {
    let vct = c.radius * c.spin;
    (-(o.vel[0].x + c.radius * o.omega[0].z) / vct, o.vel[0].y / -c.vel.y)
}

/// The x values of the digitised curves (benchmark6_graph1.dat, benchmark8_graph1.dat).
const T6_X: [f64; 17] = [
    0.176, 0.352, 0.551, 0.771, 0.969, 1.189, 1.454, 1.740, 2.093, 2.489, 2.996, 3.634, 4.515, 5.749, 7.819, 11.894,
    24.009,
];

/// Digitised paper β at T6_X: Al alloy, nylon.
const T6_PAPER: [[f64; 17]; 2] = [
    [
        -0.820, -0.633, -0.445, -0.243, -0.028, 0.097, 0.119, 0.100, 0.058, 0.005, -0.050, -0.100, -0.140, -0.175,
        -0.208, -0.258, -0.342,
    ],
    [
        -0.824, -0.638, -0.443, -0.243, -0.026, 0.093, 0.119, 0.117, 0.095, 0.056, 0.007, -0.056, -0.120, -0.159,
        -0.118, -0.113, -0.116,
    ],
];

#[test]
fn test6_spinning_sphere_on_plane() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let al = material("Al alloy", 2700.0, 70e9, 0.33);
    let nylon = material("nylon", 1000.0, 2.5e9, 0.40);
    // Each point runs under four option sets: the LIGGGHTS defaults, COULOMB, and each of the
    // two options alone.
    //
    // COULOMB (`limit_force` on, `tangential_damping` off, both LIGGGHTS options): then
    // |J_t| ≤ μ J_n holds and the rigid-body gross-sliding result β = −1 + 3.5 μ (1+e_out) V_cn/V_ct
    // is the model's answer. Clamping the attraction raises e_out to 0.550, so the branch is
    // checked with the measured e_out, i.e. against −1 + x (1+e_out)/(1+e): 1 % for x < 0.6.
    //
    // LIGGGHTS defaults: the sliding branch lies above −1 + x, by 4 % at x = 0.176 (−0.794 against
    // −0.824) to 21 % at x = 0.551, for two documented properties of the model (sphere-physics.md
    // §6.2–6.3), not of its implementation: (1) in stick the viscous term −γ_t v_tr is added
    // after the Coulomb test on k_t |s| and is not capped; early in the contact k_t |s| is still
    // small while γ_t |v_tr| ≫ μ |F_n| (v_tr is the large spin-driven slip), so |F_t| exceeds
    // μ |F_n| for a while; (2) the cap μ |F_n| also acts while F_n is attractive at the end of
    // the contact, adding tangential impulse beyond μ J_n. The columns "no γt" (tangential
    // damping off) and "clamp" (attraction clamped) switch off one of the two each. For the
    // default runs the engine is checked against the separate implementation of the model (1e-9).
    //
    // The digitised paper curve is printed for comparison; past x ≈ 1 (partial slip) neither
    // variant follows it (the paper peaks at +0.12 near x = 1.45 and ends at −0.34 / −0.12 at
    // x = 24; the default model stays within ±0.05 there), so it is asserted only through the
    // sign change near x = 1: the digitised curve crosses 0 at x = 1.02; a point of the figure
    // (x axis 0–25) reads to about ±0.05 in x, hence 0.95 … 1.10.
    println!("T6  R = 0.1 m, v_n = 0.2 m/s, μ = 0.4, e = 0.5, rigid plane, centre v_t = 0, dt = t_c/1000");
    println!(
        "{:<9} {:>7} {:>8} {:>8} {:>8} {:>8} | {:>8} {:>8} {:>6} | {:>7}",
        "material", "x", "β LIGG", "no γt", "clamp", "−1+x", "β Coul", "−1+x'", "e_out", "paper"
    );
    for (k, s) in [&al, &nylon].into_iter().enumerate() {
        let mut b_coul = Vec::new();
        let mut x_coul = Vec::new();
        let mut b_lig = Vec::new();
        for (j, &x) in T6_X.iter().enumerate() {
            let c = test6_case(s, x, LIGGGHTS);
            let o = c.run();
            let (bl, _) = test6_measure(&c, &o);
            ck.spec(&format!("T6 {} x = {x}", s.name), &o, &c);
            let cc = test6_case(s, x, COULOMB);
            let oc = cc.run();
            ck.spec(&format!("T6 {} x = {x} (Coulomb options)", s.name), &oc, &cc);
            let (bc, e_out) = test6_measure(&cc, &oc);
            let xe = x * (1.0 + e_out) / 1.5;
            let variant = |limit_force, tangential_damping| {
                let opt = ContactOptions {
                    limit_force,
                    tangential_damping,
                    mesh_model: MeshModel::Volumetric,
                };
                let c = test6_case(s, x, opt);
                test6_measure(&c, &c.run()).0
            };
            let (b_nodamp, b_clamp) = (variant(false, false), variant(true, true));
            println!(
                "{:<9} {x:>7.3} {bl:>8.4} {b_nodamp:>8.4} {b_clamp:>8.4} {:>8.4} | {bc:>8.4} {:>8.4} {e_out:>6.4} | {:>7.3}",
                s.name,
                x - 1.0,
                xe - 1.0,
                T6_PAPER[k][j]
            );
            if x < 0.6 {
                ck.rel(&format!("T6 {} gross-sliding β at x = {x}", s.name), bc, xe - 1.0, 0.01);
            }
            b_coul.push(bc);
            x_coul.push(xe);
            b_lig.push(bl);
        }
        let x0 = first_upward_zero(&x_coul, &b_coul).unwrap_or(f64::NAN);
        let x0_lig = first_upward_zero(&T6_X, &b_lig).unwrap_or(f64::NAN);
        let x0_paper = first_upward_zero(&T6_X, &T6_PAPER[k]).unwrap_or(f64::NAN);
        println!(
            "{:<9} β = 0 at x = {x0:.3} (Coulomb, x with e_out), {x0_lig:.3} (LIGGGHTS defaults), paper {x0_paper:.3}",
            s.name
        );
        ck.truth(
            &format!("T6 {} sign change at x = {x0} (Coulomb), paper {x0_paper:.3}", s.name),
            (0.95..=1.10).contains(&x0),
        );
        ck.truth(
            &format!("T6 {} digitised sign change {x0_paper}", s.name),
            (0.95..=1.10).contains(&x0_paper),
        );
    }
    println!("T6  largest relative difference engine vs spec model: {:.1e}", ck.1);
    println!("T6 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 7: two identical spheres, equal and opposite spins, zero contact slip
// ---------------------------------------------------------------------------------------------

#[test]
fn test7_two_spheres_spinning_without_slip() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r, vn, mu, e) = (0.1, 0.2, 0.4, 0.5);
    let al = material("Al alloy", 2700.0, 70e9, 0.33);
    let cu = material("copper", 8900.0, 120e9, 0.35);
    // ω of benchmark7_graph1.dat: (v_n / R) tan(k · 5°), 0.175 … 22.9 rad/s. Sphere 1 spins +ω ẑ,
    // sphere 2 −ω ẑ: the contact points move together (zero slip), as in the Kratos set-up.
    let omegas: Vec<f64> = (1..=17).map(|k| vn / r * (5.0 * k as f64).to_radians().tan()).collect();
    println!("T7  two spheres R = {r} m, ±{vn} m/s, μ = {mu}, e = {e}, ω1 = +ω ẑ, ω2 = −ω ẑ, dt = t_c/1000");
    println!(
        "{:<9} {:>8} {:>12} {:>12} {:>9}",
        "material", "ω", "|ω'/ω − 1|", "|v_t'| m/s", "e_out"
    );
    for m in [&al, &cu] {
        let (_, _, tc) = hertz(e_star(m, m), 0.5 * r, 0.5 * sphere_mass(r, m.density), 2.0 * vn);
        let dt = tc / 1000.0;
        for &w in &omegas {
            let g0 = 2.3 * 2.0 * vn * dt;
            let bodies = [
                Body {
                    pos: Vec3::new(-r - 0.5 * g0, 0.0, 0.0),
                    vel: Vec3::new(vn, 0.0, 0.0),
                    omega: Vec3::new(0.0, 0.0, w),
                    radius: r,
                    mat: 0,
                },
                Body {
                    pos: Vec3::new(r + 0.5 * g0, 0.0, 0.0),
                    vel: Vec3::new(-vn, 0.0, 0.0),
                    omega: Vec3::new(0.0, 0.0, -w),
                    radius: r,
                    mat: 0,
                },
            ];
            let o = impact(
                vec![m.clone()],
                interaction(e, mu),
                LIGGGHTS,
                &bodies,
                vec![],
                dt,
                0.1 * r,
            );
            let dw = (o.omega[0] - Vec3::new(0.0, 0.0, w))
                .length()
                .max((o.omega[1] - Vec3::new(0.0, 0.0, -w)).length())
                / w;
            let vt = Vec3::new(0.0, o.vel[0].y, o.vel[0].z)
                .length()
                .max(Vec3::new(0.0, o.vel[1].y, o.vel[1].z).length());
            let e_out = -o.vel[0].x / vn;
            println!("{:<9} {w:>8.3} {dw:>12.2e} {vt:>12.2e} {e_out:>9.5}", m.name);
            ck.truth(
                &format!("T7 {} ω = {w}: spin changed by {dw:e} (relative)", m.name),
                dw <= 1e-12,
            );
            ck.truth(
                &format!("T7 {} ω = {w}: tangential velocity {vt:e}", m.name),
                vt <= 1e-12 * vn,
            );
            ck.rel(&format!("T7 {} ω = {w}: normal restitution", m.name), e_out, e, 0.01);
        }
    }
    println!("T7 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Test 8: two differently sized spheres, constant normal velocity, varying spin
// ---------------------------------------------------------------------------------------------

#[test]
fn test8_two_different_spheres() {
    let clock = Instant::now();
    let mut ck = Checks::default();
    let (r1, vn, mu, e) = (0.1, 0.2, 0.4, 0.5);
    let r2 = 5.0 * r1;
    let al = material("Al alloy", 2700.0, 70e9, 0.33);
    let nylon = material("nylon", 1000.0, 2.5e9, 0.40);
    // Case A: sphere 1 (R1) spins onto sphere 2 (R2 = 5 R1, ρ2 = 1000 ρ1, at rest) of the same
    // material, with the spin of test 6 at the same x. In Hertz–Mindlin the normalised result
    // depends on G*/E*, which is the same for a same-material pair and a rigid plane, and on the
    // tangential inertia, where sphere 2 enters at 1e-5; so case A must give test 6's β (LIGGGHTS
    // defaults in both). The brief's "a few %" would be 0.02 in β (2 % of its range −1 … +0.1);
    // the bound used is 2e-3, since the differences left are the partner's inertia (1e-5) and
    // the arms r − δ/2 at the pair's different overlap (seen: ≤ 1.4e-4).
    // Case B (→ −0.106 in the paper) is not reproduced: its parameters are not in the docs (the
    // PySPH example changes the shear modulus, Kratos does not define it).
    // Momentum: the pair forces are equal and opposite, the torques balance about the contact
    // point (arms r_i − δ/2 meet there), and velocity Verlet kicks with forces and torques of the
    // same configuration, so both are conserved to round-off.
    println!("T8  case A: R1 = {r1} m spinning onto R2 = {r2} m at rest, ρ2 = 1000 ρ1, same material, dt = t_c/1000");
    println!(
        "{:<9} {:>7} {:>9} {:>9} {:>9} {:>8} {:>10} {:>10}",
        "material", "x", "β pair", "β T6", "Δβ", "paper A", "|Δp|/|p|", "|ΔL|/|L|"
    );
    #[allow(clippy::approx_constant)] // digitised values, -0.318 is not 1/π
    let paper_a = [
        -0.815, -0.626, -0.439, -0.238, -0.017, 0.096, 0.111, 0.090, 0.058, 0.006, -0.049, -0.103, -0.139, -0.162,
        -0.204, -0.248, -0.318,
    ];
    for m in [&al, &nylon] {
        let heavy = material("heavy", 1000.0 * m.density, m.youngs_modulus, m.poisson_ratio);
        let m1 = sphere_mass(r1, m.density);
        let m2 = sphere_mass(r2, heavy.density);
        let (_, _, tc) = hertz(e_star(m, m), r1 * r2 / (r1 + r2), m1 * m2 / (m1 + m2), vn);
        let dt = tc / 1000.0;
        let run = |x: f64, skin: f64| {
            let vct = 3.5 * mu * (1.0 + e) * vn / x;
            let bodies = [
                Body {
                    pos: Vec3::new(0.0, r1 + r2 + 2.3 * vn * dt, 0.0),
                    vel: Vec3::new(0.0, -vn, 0.0),
                    omega: Vec3::new(0.0, 0.0, vct / r1),
                    radius: r1,
                    mat: 0,
                },
                Body {
                    pos: Vec3::ZERO,
                    vel: Vec3::ZERO,
                    omega: Vec3::ZERO,
                    radius: r2,
                    mat: 1,
                },
            ];
            impact(
                vec![m.clone(), heavy.clone()],
                interaction(e, mu),
                LIGGGHTS,
                &bodies,
                vec![],
                dt,
                skin,
            )
        };
        let mut b_pair = Vec::new();
        for (j, &x) in T6_X.iter().enumerate() {
            let vct = 3.5 * mu * (1.0 + e) * vn / x;
            let o = run(x, 0.1 * r1);
            // contact-point slip of 1 relative to 2 (contact at −R1 ŷ of 1 and +R2 ŷ of 2)
            let vct_out = (o.vel[0].x + r1 * o.omega[0].z) - (o.vel[1].x - r2 * o.omega[1].z);
            let beta = -vct_out / vct;
            let c6 = test6_case(m, x, LIGGGHTS);
            let (beta6, _) = test6_measure(&c6, &c6.run());
            let dp = (o.momentum[1] - o.momentum[0]).length() / o.momentum[0].length();
            let dl = (o.angular_momentum[1] - o.angular_momentum[0]).length() / o.angular_momentum[0].length();
            println!(
                "{:<9} {x:>7.3} {beta:>9.4} {beta6:>9.4} {:>9.1e} {:>8.3} {dp:>10.1e} {dl:>10.1e}",
                m.name,
                beta - beta6,
                paper_a[j]
            );
            ck.abs(&format!("T8 {} β at x = {x} vs T6", m.name), beta, beta6, 2e-3);
            ck.truth(&format!("T8 {} x = {x}: momentum drift {dp:e}", m.name), dp <= 1e-12);
            ck.truth(
                &format!("T8 {} x = {x}: angular momentum drift {dl:e}", m.name),
                dl <= 1e-10,
            );
            b_pair.push(beta);
        }
        // pair histories survive neighbour-list rebuilds during the contact bit for bit (a skin
        // of 1e-6 R1 rebuilds every few steps; 0.1 R1 never does here)
        for x in [0.176, 1.454, 24.009] {
            let (a, b) = (run(x, 0.1 * r1), run(x, 1e-6 * r1));
            ck.truth(
                &format!("T8 {} x = {x}: small skin must rebuild ({} builds)", m.name, b.rebuilds),
                b.rebuilds > 20,
            );
            ck.truth(
                &format!("T8 {} x = {x}: rebuilds during the contact changed the result", m.name),
                a.vel == b.vel && a.omega == b.omega,
            );
            println!(
                "T8  {} x = {x}: {} / {} list builds (skin 0.1 / 1e-6 R1), identical",
                m.name, a.rebuilds, b.rebuilds
            );
        }
        // the sliding branch is test 6's: LIGGGHTS defaults lie above −1 + x by the same
        // amount (see test 6); the digitised case A equals the paper's test 6 there as well
        ck.truth(
            &format!("T8 {} β must rise through 0 near x ≈ 1", m.name),
            first_upward_zero(&T6_X, &b_pair).is_some_and(|x0| (0.8..=1.1).contains(&x0)),
        );
    }
    println!("T8 took {:.3} s", clock.elapsed().as_secs_f64());
    ck.finish();
}
