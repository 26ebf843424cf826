//! Physics validation of the volumetric contact model for mesh particles
//! (`docs/volumetric-model.md`, docs/validation.md "Meshes and the volumetric model"), through
//! the public core API only:
//!
//! 1. a cube at rest on a plane: the equilibrium overlap solves k* δ = m g;
//! 2. a cube on a plane under tilted gravity: sticks for tan θ < μ, slides with
//!    a = g (sin θ − μ cos θ) beyond;
//! 3. restitution of a cube dropped flat, both mesh models, against the closed form of a clamped
//!    linear spring–dashpot;
//! 4. restitution of two icospheres head-on, both mesh models, against the same laws integrated
//!    for an ideal sphere;
//! 5. icospheres (C_l = 0.55) against Hertz (Chung & Ooi closed forms) over 0.1–5 m/s,
//!    sphere–plane and sphere–sphere, elastic and damped, 320, 1280 and 5120 faces;
//! 6. determinism and containment of a small pile of icosahedra.
//!
//! Conventions: the plane is y = 0 with normal +y, walls are rigid (Y = ∞), so that
//! Y* = Y/(1 − ν²) against a wall and Y/(2(1 − ν²)) between two equal particles. Run with
//! `--nocapture` for the tables.

use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Instant;
use talus_core::contact::{ContactOptions, MeshModel};
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::TriMesh;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::shape::{MeshShape, Shape};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

mod support;
use support::{cube_mesh, icosphere};

/// Appends a line to a test's report. Each test prints its report in one piece at the end, so
/// that the tables of tests running in parallel do not interleave.
macro_rules! say {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        writeln!($out, $($arg)*).unwrap();
    }};
}

// ---------------------------------------------------------------------------------------------
// helpers: meshes, materials, set-up
// ---------------------------------------------------------------------------------------------

const NU: f64 = 0.3;
const RHO: f64 = 2500.0;

fn material(youngs_modulus: f64) -> Material {
    Material {
        name: "particle".into(),
        density: RHO,
        youngs_modulus,
        poisson_ratio: NU,
    }
}

fn rigid_wall() -> Material {
    Material {
        name: "wall".into(),
        density: 1.0,
        youngs_modulus: f64::INFINITY,
        poisson_ratio: NU,
    }
}

/// The damping factor d = |ln e| / sqrt(ln² e + π²) of every damping coefficient of the model.
fn damp(e: f64) -> f64 {
    let l = e.ln();
    l.abs() / (l * l + PI * PI).sqrt()
}

fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

fn prepare(mesh: &TriMesh, curvature_factor: f64) -> Arc<MeshShape> {
    let s = MeshShape::new(mesh, curvature_factor);
    assert!(s.convex.is_some(), "test shape must take the exact convex path");
    Arc::new(s)
}

/// One mesh body: centre of mass, velocity, spin and file-frame orientation.
#[derive(Clone, Copy)]
struct Body {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    q_file: Quat,
}

impl Body {
    fn at(pos: Vec3, vel: Vec3) -> Self {
        Body {
            pos,
            vel,
            omega: Vec3::ZERO,
            q_file: Quat::IDENTITY,
        }
    }
}

/// Everything but the bodies and walls of one run.
#[derive(Clone, Copy)]
struct Setup {
    youngs_modulus: f64,
    restitution: f64,
    friction: f64,
    model: MeshModel,
    dt: f64,
    gravity: Vec3,
    skin: f64,
}

/// A simulation of mesh bodies of one shape (material 0) and rigid walls (material 1).
fn mesh_sim(shape: &Arc<MeshShape>, bodies: &[Body], s: &Setup, walls: Vec<Wall>) -> Simulation {
    let materials = vec![material(s.youngs_modulus), rigid_wall()];
    let inter = Interaction {
        restitution: s.restitution,
        friction: s.friction,
        rolling_friction: 0.0,
    };
    let table = PairTable::new(&materials, |_, _| inter);
    let mut p = Particles::default();
    for (k, b) in bodies.iter().enumerate() {
        let init = ParticleInit {
            id: k as u64 + 1,
            pos: b.pos,
            vel: b.vel,
            omega: b.omega,
            orient: shape.body_orientation(b.q_file),
            radius: shape.bounding_radius,
            density: RHO,
            material: 0,
            shape: 0,
            fixed: false,
        };
        p.push_rigid(&init, RHO * shape.volume, RHO * shape.unit_inertia);
    }
    let cfg = SimConfig {
        dt: s.dt,
        gravity: s.gravity,
        skin: s.skin,
        domain: None,
        contact: ContactOptions {
            mesh_model: s.model,
            ..Default::default()
        },
        sort_every: 0,
    };
    Simulation::new(cfg, materials, table, p, walls).with_shapes(vec![Shape::Mesh(shape.clone())])
}

/// A box open at the top: the floor y = 0 and side walls at x, z = ±half (material 1).
fn open_box(half: f64) -> Vec<Wall> {
    vec![
        Wall::plane(Vec3::ZERO, Vec3::Y, 1),
        Wall::plane(Vec3::new(-half, 0.0, 0.0), Vec3::X, 1),
        Wall::plane(Vec3::new(half, 0.0, 0.0), -Vec3::X, 1),
        Wall::plane(Vec3::new(0.0, 0.0, -half), Vec3::Z, 1),
        Wall::plane(Vec3::new(0.0, 0.0, half), -Vec3::Z, 1),
    ]
}

fn floor() -> Vec<Wall> {
    vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)]
}

/// World positions of particle `i`'s vertices.
fn world_vertices<'a>(sim: &'a Simulation, shape: &'a MeshShape, i: usize) -> impl Iterator<Item = Vec3> + 'a {
    let (x, q) = (sim.particles().pos[i], sim.particles().orient[i]);
    shape.body_mesh.vertices.iter().map(move |v| x + q * *v)
}

/// Largest extent of the shape along `dir` from its centre of mass, at file orientation identity.
fn support(shape: &MeshShape, dir: Vec3) -> f64 {
    let q = shape.body_orientation(Quat::IDENTITY);
    shape
        .body_mesh
        .vertices
        .iter()
        .map(|v| (q * *v).dot(dir))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Collects failed checks so that a test prints its whole table before it fails.
#[derive(Default)]
struct Checks(Vec<String>);

impl Checks {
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

// ---------------------------------------------------------------------------------------------
// 1. cube at rest on a plane
// ---------------------------------------------------------------------------------------------

/// A cube of side a lying flat on the plane. Its overlap is the slab −δ < y < 0 under the bottom
/// face: V° = a² δ, A_c = a², δ° = δ; the contact centre is the slab's centroid, at
/// l = a/2 − δ/2 from the centre of mass, so l_c = C_l (a − δ)/2 and
/// k* = Y* a² / (C_l (a − δ)/2). k* δ = m g then gives δ = C_l m g a / (2 Y* a² + C_l m g).
/// The material is soft (Y = 10 kPa) so that δ/a is a few per cent: the lever's −δ/2 is then
/// visible at 1 % (the solution with l = a/2 is printed next to it and must be off).
#[test]
fn cube_at_rest_on_a_plane_settles_at_the_analytic_overlap() {
    let t0 = Instant::now();
    let mut out = String::new();
    let a = 0.01;
    let g = 9.81;
    let y = 1e4;
    let (dt, t_end) = (1e-4, 1.5);
    say!(
        out,
        "\n1. cube at rest on a plane: a = {a} m, rho = {RHO}, Y = {y} Pa, nu = {NU}, e = 0.5, mu = 0.5"
    );
    say!(
        out,
        "   dt = {dt} s, {t_end} s (settled: the vertical oscillation decays as exp(-zeta w t) < 1e-15)"
    );
    say!(
        out,
        "   C_l   delta_analytic   delta_measured  rel.err   delta°(engine) rel.err  delta(l=a/2)  its err"
    );
    let mut c = Checks::default();
    for c_l in [4.0, 8.0] {
        let shape = prepare(&cube_mesh(a), c_l);
        let s = Setup {
            youngs_modulus: y,
            restitution: 0.5,
            friction: 0.5,
            model: MeshModel::Volumetric,
            dt,
            gravity: Vec3::new(0.0, -g, 0.0),
            skin: 0.1 * a,
        };
        let mut sim = mesh_sim(
            &shape,
            &[Body::at(Vec3::new(0.0, 0.5 * a, 0.0), Vec3::ZERO)],
            &s,
            floor(),
        );
        let ystar = sim.pair_params().get(0, 1).yeff;
        let m = sim.particles().mass[0];
        let steps = (t_end / dt).round() as u64;
        for _ in 0..steps {
            sim.step();
        }
        let measured = 0.5 * a - sim.particles().pos[0].y;
        let want = c_l * m * g * a / (2.0 * ystar * a * a + c_l * m * g);
        let naive = c_l * m * g / (2.0 * ystar * a);
        let engine = sim.stats().max_overlap;
        say!(
            out,
            "   {c_l:<4}  {want:.6e}     {measured:.6e}    {:.1e}   {engine:.6e}   {:.1e}  {naive:.6e}  {:.1e}",
            rel(measured, want),
            rel(engine, want),
            rel(naive, want)
        );
        // asked: 1 %; the overlap geometry is exact and the cube fully settled, so it holds to rounding
        c.rel(
            &format!("C_l = {c_l}: delta from the centre-of-mass height"),
            measured,
            want,
            1e-9,
        );
        c.rel(&format!("C_l = {c_l}: delta° = V°/A_c"), engine, want, 1e-9);
        c.truth(
            &format!("C_l = {c_l}: the l = a/2 solution must be distinguishable at 1 %"),
            rel(naive, want) > 0.02,
        );
        c.truth(
            &format!("C_l = {c_l}: cube at rest"),
            sim.particles().vel[0].length() < 1e-9,
        );
    }
    say!(out, "   runtime {:.2} s", t0.elapsed().as_secs_f64());
    print!("{out}");
    c.finish();
}

// ---------------------------------------------------------------------------------------------
// 2. cube on a plane under tilted gravity
// ---------------------------------------------------------------------------------------------

/// Gravity tilted by θ in the x–y plane, g (sin θ, −cos θ, 0), on a cube lying flat on the plane
/// y = 0, μ = 0.5, e = 0.5, starting at rest and touching. Below tan θ = μ the tangential spring
/// holds it: after the transient it must not move (bounds printed); above, it slides with
/// a = g (sin θ − μ cos θ), fitted by least squares to v_x(t) after the transient. tan θ < 1, so
/// the overlap centroid can shift far enough forward (at most a/2 against the needed l tan θ) to
/// balance the friction torque and the cube does not tip.
///
/// The static cases run longer: the cube's rocking on its bottom face, excited by the start, is
/// only weakly damped (measured: its amplitude falls by a factor e per ≈ 0.08 s, against
/// ≈ 1 ms for the normal and sliding modes; the normal damping acts at x_c, where a rocking
/// about a point near the contact centre makes almost no normal velocity), and the bounds are
/// checked over the last quarter of 1 s.
#[test]
fn cube_on_an_incline_sticks_below_tan_theta_mu_and_slides_above() {
    let t0 = Instant::now();
    let mut out = String::new();
    let a = 0.01;
    let g = 9.81;
    let mu = 0.5;
    let y = 1e6;
    let (dt, t_slide, t_stick, t_transient) = (1e-5, 0.25, 1.0, 0.05);
    say!(
        out,
        "\n2. cube on an incline: a = {a} m, Y = {y} Pa, nu = {NU}, C_l = 4, e = 0.5, mu = {mu}"
    );
    say!(
        out,
        "   dt = {dt} s; sliding runs {t_slide} s (fit after {t_transient} s), sticking runs {t_stick} s (x and v checked over the last quarter)"
    );
    say!(out, "   tan(theta)  a_analytic [m/s2]  a_fit [m/s2]  rel.err  |x(T)-x(3T/4)| [m] |x(T)-x(0)| [m]  |v(T)| [m/s]  tilt [rad]");
    let shape = prepare(&cube_mesh(a), 4.0);
    let mut c = Checks::default();
    for tan in [0.2f64, 0.4, 0.45, 0.55, 0.7, 0.9] {
        let th: f64 = tan.atan();
        let s = Setup {
            youngs_modulus: y,
            restitution: 0.5,
            friction: mu,
            model: MeshModel::Volumetric,
            dt,
            gravity: g * Vec3::new(th.sin(), -th.cos(), 0.0),
            skin: 0.1 * a,
        };
        let want = g * (th.sin() - mu * th.cos());
        let t_end = if want > 0.0 { t_slide } else { t_stick };
        let x0 = Vec3::new(0.0, 0.5 * a, 0.0);
        let mut sim = mesh_sim(&shape, &[Body::at(x0, Vec3::ZERO)], &s, floor());
        let steps = (t_end / dt).round() as u64;
        let (mut n, mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut x_late = Vec3::ZERO;
        let mut tilt: f64 = 0.0;
        for k in 1..=steps {
            sim.step();
            let t = sim.time();
            if t > t_transient {
                let v = sim.particles().vel[0].x;
                n += 1.0;
                st += t;
                sv += v;
                stt += t * t;
                stv += t * v;
                let (_, angle) = shape.file_orientation(sim.particles().orient[0]).to_axis_angle();
                tilt = tilt.max(angle.abs().min((2.0 * PI - angle).abs()));
            }
            if k == 3 * steps / 4 {
                x_late = sim.particles().pos[0];
            }
        }
        let fit = (n * stv - st * sv) / (n * stt - st * st);
        let drift = (sim.particles().pos[0] - x_late).length();
        let moved = (sim.particles().pos[0] - x0).length();
        let speed = sim.particles().vel[0].length();
        say!(
            out,
            "   {tan:<5}       {:>9.5}          {fit:>9.5}     {}  {drift:.2e}           {moved:.2e}        {speed:.2e}      {tilt:.1e}",
            want.max(0.0),
            if want > 0.0 { format!("{:.1e}", rel(fit, want)) } else { "   -   ".into() }
        );
        c.truth(
            &format!("tan θ = {tan}: cube tipped (tilt {tilt:.3e} rad)"),
            tilt < 0.05,
        );
        if want > 0.0 {
            c.rel(&format!("tan θ = {tan}: sliding acceleration"), fit, want, 0.01);
        } else {
            // stays put: over the last quarter it moves by less than 1e-7 a = 1 nm, its speed is
            // below 1 µm/s, and its whole displacement (the settling into the plane, some slip
            // while the normal force builds up from zero at the start, the elastic stretch of the
            // tangential spring and the small tilt) stays below 1 % of a
            c.truth(
                &format!("tan θ = {tan}: drift {drift:.3e} m over the last quarter"),
                drift < 1e-7 * a,
            );
            c.truth(&format!("tan θ = {tan}: speed {speed:.3e} m/s"), speed < 1e-6);
            c.truth(&format!("tan θ = {tan}: displacement {moved:.3e} m"), moved < 0.01 * a);
        }
    }
    say!(out, "   runtime {:.2} s", t0.elapsed().as_secs_f64());
    print!("{out}");
    c.finish();
}

// ---------------------------------------------------------------------------------------------
// impacts: engine runner and the scalar reference
// ---------------------------------------------------------------------------------------------

/// What one head-on impact produced.
#[derive(Clone, Copy, Debug, Default)]
struct Impact {
    /// Coefficient of restitution: separation speed over approach speed.
    e: f64,
    /// Contact time: (steps with a non-zero contact force) × dt [s].
    tc: f64,
    /// Peak of δ_eq = 2 V°/A_c (twice the engine's δ° = V°/A_c) [m].
    d_eq: f64,
    /// Peak approach: decrease of the centre-of-mass distance since first touch, i.e. the mesh's
    /// own penetration depth [m].
    d_app: f64,
    /// Peak contact force [N].
    fmax: f64,
    /// Largest |ω| r_bound / v seen (engine runs; the symmetric set-ups must not spin).
    spin: f64,
}

/// An impact in the engine, no gravity. `pair`: two identical bodies approach along x, each at
/// v/2 (relative speed v), body 0 from −x; otherwise one body falls on the plane y = 0 at v.
/// Both start touching (zero gap) with file orientation identity, so that the coordinate axes,
/// 2-fold symmetry axes of the shapes here, are the line of impact: the force stays on it and
/// nothing spins. Runs until the force has returned to zero with the bodies separating.
fn engine_impact(shape: &Arc<MeshShape>, pair: bool, v: f64, s: &Setup) -> Impact {
    let (dir, bodies, walls) = if pair {
        let (hp, hm) = (support(shape, Vec3::X), support(shape, -Vec3::X));
        let x = 0.5 * (hp + hm);
        (
            Vec3::X,
            vec![
                Body::at(Vec3::new(-x, 0.0, 0.0), Vec3::new(0.5 * v, 0.0, 0.0)),
                Body::at(Vec3::new(x, 0.0, 0.0), Vec3::new(-0.5 * v, 0.0, 0.0)),
            ],
            vec![],
        )
    } else {
        let h = support(shape, -Vec3::Y);
        (
            -Vec3::Y,
            vec![Body::at(Vec3::new(0.0, h, 0.0), Vec3::new(0.0, -v, 0.0))],
            floor(),
        )
    };
    let mut sim = mesh_sim(shape, &bodies, s, walls);
    // approach speed along `dir`, and the centre-of-mass gap along it
    let closing = |sim: &Simulation| {
        let p = &sim.particles();
        if pair {
            (p.vel[0] - p.vel[1]).dot(dir)
        } else {
            p.vel[0].dot(dir)
        }
    };
    let distance = |sim: &Simulation| {
        let p = &sim.particles();
        if pair {
            (p.pos[1] - p.pos[0]).dot(dir)
        } else {
            -p.pos[0].dot(dir)
        }
    };
    let (v0, x0) = (closing(&sim), distance(&sim));
    let mut out = Impact::default();
    let mut started = false;
    let mut n = 0u64;
    let cap = 1_000_000u64;
    while sim.step < cap {
        sim.step();
        let f = sim.particles().force[0].length();
        if f > 0.0 {
            started = true;
            n += 1;
            out.fmax = out.fmax.max(f);
            out.d_eq = out.d_eq.max(2.0 * sim.stats().max_overlap);
            out.d_app = out.d_app.max(x0 - distance(&sim));
            out.spin = out
                .spin
                .max(sim.particles().omega[0].length() * shape.bounding_radius / v0);
        } else if started && closing(&sim) < 0.0 {
            break;
        }
    }
    assert!(sim.step < cap, "impact did not end");
    assert!(sim.instability().is_none(), "{:?}", sim.instability());
    assert!(
        out.spin < 1e-9,
        "a symmetric impact made the body spin: |ω| r/v = {:.3e}",
        out.spin
    );
    out.e = -closing(&sim) / v0;
    out.tc = n as f64 * s.dt;
    out
}

/// Head-on impact of one coordinate δ (the overlap), m* δ̈ = −max(0, F(δ, δ̇)), from δ = 0 at
/// δ̇ = v, by RK4 with `n` steps per `t_scale`; ends when δ̇ < 0 and the force is zero
/// (afterwards it stays zero: the elastic part falls and the damping part is negative).
fn ode_impact(ms: f64, v: f64, t_scale: f64, n: u32, f: impl Fn(f64, f64) -> f64) -> Impact {
    let h = t_scale / n as f64;
    let force = |d: f64, w: f64| if d > 0.0 { f(d, w).max(0.0) } else { 0.0 };
    let acc = |d: f64, w: f64| -force(d, w) / ms;
    let (mut d, mut w, mut t) = (0.0f64, v, 0.0);
    let mut out = Impact::default();
    loop {
        let (k1d, k1w) = (w, acc(d, w));
        let (k2d, k2w) = (w + 0.5 * h * k1w, acc(d + 0.5 * h * k1d, w + 0.5 * h * k1w));
        let (k3d, k3w) = (w + 0.5 * h * k2w, acc(d + 0.5 * h * k2d, w + 0.5 * h * k2w));
        let (k4d, k4w) = (w + h * k3w, acc(d + h * k3d, w + h * k3w));
        d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
        w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        t += h;
        let fv = force(d, w);
        out.fmax = out.fmax.max(fv);
        out.d_app = out.d_app.max(d);
        if w < 0.0 && fv == 0.0 {
            break;
        }
        assert!(t < 100.0 * t_scale, "reference impact did not end");
    }
    out.tc = t;
    out.e = -w / v;
    out.d_eq = out.d_app;
    out
}

// ---------------------------------------------------------------------------------------------
// 3. restitution of a cube dropped flat
// ---------------------------------------------------------------------------------------------

/// e_out of a linear spring–dashpot m δ̈ + c δ̇ + k δ = 0 with damping ratio ζ = c/(2√(km)),
/// (a) unclamped: exp(−π ζ/√(1−ζ²)); (b) with the force clamped at zero: the contact ends when
/// k δ + c δ̇ = 0, i.e. at ω_d t = π − φ with tan φ = 2ζ√(1−ζ²)/(1 − 2ζ²), and
/// e = e^{−ζω₀t}(ζ/√(1−ζ²) sin ω_d t − cos ω_d t).
fn linear_restitution(zeta: f64) -> (f64, f64) {
    let s = (1.0 - zeta * zeta).sqrt();
    let free = (-PI * zeta / s).exp();
    let psi = PI - (2.0 * zeta * s).atan2(1.0 - 2.0 * zeta * zeta);
    let clamped = (-zeta * psi / s).exp() * (zeta / s * psi.sin() - psi.cos());
    (free, clamped)
}

/// A cube of side a falls flat (no rotation, no gravity) on the plane at v = 0.1 m/s.
///
/// How e_out relates to e_in here. The overlap is the slab under the face: A_c = a², δ° = δ, and
/// l_c = C_l (a − δ)/2 ≈ C_l a/2 (δ/a ≈ 2e-3), so the Volumetric law is a linear spring–dashpot,
/// k = Y* a²/l_c, c = √5 d √(k m) with d = |ln e|/√(ln²e + π²), clamped at F ≥ 0. A linear
/// spring–dashpot returns exactly e_in when c = 2 d √(k m) (damping ratio ζ = d) and the force is
/// not clamped; the model's √5 makes ζ = (√5/2) d, 12 % more damping, so e_out < e_in before the
/// clamp; the clamp then ends the contact early, where k δ = −c δ̇ > 0 is reached with the body
/// still inside the plane and moving out faster than it would at δ = 0, which raises e_out. The
/// first effect wins at high e, the second at low e: e = 0.9 → 0.891, e = 0.1 → 0.224.
///
/// VolumetricHertz maps the slab to δ_eq = 2δ and R*_eq = a²/(4πδ): the force
/// (4/3) Y* √(R*_eq δ_eq) δ_eq = (8/(3√(2π))) Y* a δ is linear too, with stiffness (4/3) S_n
/// (S_n = 2 Y* a/√(2π)) and the LIGGGHTS damping 2√(5/6) d √(S_n m): ζ = √(5/8) d, 21 % less
/// damping than the exact linear value, so e_out > e_in before the clamp and more after it.
/// Both are checked against [`linear_restitution`] (clamped) to 1e-3 (what is left is the
/// δ/a variation of l_c and the time step).
#[test]
fn cube_dropped_flat_restitution_against_the_clamped_linear_spring_dashpot() {
    let t0 = Instant::now();
    let mut out = String::new();
    let a = 0.01;
    let y = 1e7;
    let v = 0.1;
    let dt = 5e-7;
    let shape = prepare(&cube_mesh(a), 4.0);
    say!(out, "\n3. cube dropped flat: a = {a} m, Y = {y} Pa, nu = {NU}, C_l = 4, v = {v} m/s, dt = {dt} s (> 900 steps per contact)");
    say!(out, "   e_in   | Volumetric: e_out  linear(zeta=sqrt5/2 d) clamped / unclamped | VolumetricHertz: e_out  linear(zeta=sqrt(5/8) d) clamped / unclamped");
    let mut c = Checks::default();
    let mut prev = [0.0f64; 2];
    for e in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let mut row = format!("   {e:<5}  |");
        for (k, (model, zeta)) in [
            (MeshModel::Volumetric, 0.5 * 5f64.sqrt() * damp(e)),
            (MeshModel::VolumetricHertz, (5.0f64 / 8.0).sqrt() * damp(e)),
        ]
        .into_iter()
        .enumerate()
        {
            let s = Setup {
                youngs_modulus: y,
                restitution: e,
                friction: 0.5,
                model,
                dt,
                gravity: Vec3::ZERO,
                skin: 0.1 * a,
            };
            let got = engine_impact(&shape, false, v, &s);
            let (free, clamped) = linear_restitution(zeta);
            row += &format!(
                "             {:.5}     {clamped:.5} / {free:.5}                  |",
                got.e
            );
            c.abs(
                &format!("{model:?}, e = {e}: e_out vs clamped linear"),
                got.e,
                clamped,
                1e-3,
            );
            if e == 1.0 {
                c.abs(&format!("{model:?}: elastic e_out"), got.e, 1.0, 1e-3);
            }
            c.truth(&format!("{model:?}: e_out not increasing at e = {e}"), got.e > prev[k]);
            prev[k] = got.e;
        }
        say!(out, "{row}");
    }
    say!(out, "   runtime {:.2} s", t0.elapsed().as_secs_f64());
    print!("{out}");
    c.finish();
}

// ---------------------------------------------------------------------------------------------
// the contact laws for an ideal (smooth) sphere, for the references of tests 4 and 5
// ---------------------------------------------------------------------------------------------

/// Which law a reference integrates.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Law {
    /// Hertz–Mindlin with the LIGGGHTS damping on the true overlap δ and R*.
    Hertz,
    /// The engine's two mesh laws, fed with the exact cap (sphere–plane) or lens (sphere–sphere)
    /// geometry of a smooth sphere.
    Mesh(MeshModel),
}

/// Smooth-sphere contact of radius r at overlap δ (the centre-distance decrease):
/// (V°, A_c, l_c/C_l). Sphere–plane: the cap of height δ, centroid at 3(2r−δ)²/(4(3r−δ)) from
/// the centre; sphere–sphere (equal radii): the lens of two caps of height δ/2, centroid on the
/// contact plane at l = r − δ/2 from both centres, l_c = C_l l/2.
fn sphere_geometry(r: f64, pair: bool, d: f64) -> (f64, f64, f64) {
    if pair {
        let h = 0.5 * d;
        (
            2.0 * PI * h * h * (3.0 * r - h) / 3.0,
            PI * (2.0 * r * h - h * h),
            0.5 * (r - h),
        )
    } else {
        let l = 3.0 * (2.0 * r - d).powi(2) / (4.0 * (3.0 * r - d));
        (PI * d * d * (3.0 * r - d) / 3.0, PI * d * (2.0 * r - d), l)
    }
}

/// Parameters of one reference impact.
#[derive(Clone, Copy)]
struct Reference {
    law: Law,
    pair: bool,
    /// Sphere radius r and effective mass m*.
    r: f64,
    ms: f64,
    ystar: f64,
    c_l: f64,
    restitution: f64,
}

impl Reference {
    /// Normal force (unclamped) at overlap δ and approach speed w = δ̇.
    fn force(&self, d: f64, w: f64) -> f64 {
        let (ys, ms, dmp) = (self.ystar, self.ms, damp(self.restitution));
        let hertz = |a: f64, d_eq: f64| {
            4.0 / 3.0 * ys * a * d_eq + 2.0 * (5.0f64 / 6.0).sqrt() * dmp * (2.0 * ys * a * ms).sqrt() * w
        };
        match self.law {
            Law::Hertz => {
                let rs = if self.pair { 0.5 * self.r } else { self.r };
                hertz((rs * d).sqrt(), d)
            }
            Law::Mesh(model) => {
                let (vol, area, lc) = sphere_geometry(self.r, self.pair, d);
                let lc = self.c_l * lc;
                match model {
                    MeshModel::Volumetric => {
                        let kn = ys * area / lc;
                        kn * (vol / area) + 5f64.sqrt() * dmp * (kn * ms).sqrt() * w
                    }
                    MeshModel::VolumetricHertz => {
                        let d_eq = 2.0 * vol / area;
                        let r_eq = area * area / (4.0 * PI * vol);
                        hertz((r_eq * d_eq).sqrt(), d_eq)
                    }
                }
            }
        }
    }

    /// The impact at approach speed v; `t_scale` ~ the contact time.
    fn impact(&self, v: f64, t_scale: f64) -> Impact {
        let mut out = ode_impact(self.ms, v, t_scale, 20_000, |d, w| self.force(d, w));
        if let Law::Mesh(MeshModel::VolumetricHertz) = self.law {
            // the engine's δ_eq at the peak
            let (vol, area, _) = sphere_geometry(self.r, self.pair, out.d_app);
            out.d_eq = 2.0 * vol / area;
        }
        out
    }
}

/// Chung & Ooi's closed forms for an elastic Hertz impact: (δ_max, F_max, t_c).
fn hertz_closed(es: f64, rs: f64, ms: f64, v: f64) -> (f64, f64, f64) {
    let d = (15.0 * ms * v * v / (16.0 * es * rs.sqrt())).powf(0.4);
    (d, 4.0 / 3.0 * es * rs.sqrt() * d.powf(1.5), 2.943920 * d / v)
}

// ---------------------------------------------------------------------------------------------
// 4. restitution of two icospheres head-on
// ---------------------------------------------------------------------------------------------

/// Two equal icospheres (r = 1 cm, C_l = 0.55) collide head-on at 1 m/s relative (peak overlap
/// ≈ 0.08 r*), with 1280 and 5120 faces.
///
/// How e_out relates to e_in. For a sphere the Volumetric elastic force is Y* V°/l_c ≈
/// (π/C_l) Y* δ² and its damping √5 d √(k_n m*) with k_n = Y* A_c/l_c ≈ (2π/C_l) Y* δ = dF/dδ:
/// a power law with a damping ∝ √(dF/dδ), for which e_out depends on e_in only (scaling δ and t
/// removes v, m and Y), but is not e_in: in scaled form δ'' = −δ² − √10 d √δ δ' (clamped),
/// whereas Hertz with the LIGGGHTS damping 2√(5/6) d √(S_n m*), S_n = dF/dδ, reads
/// δ'' = −δ^1.5 − √5 d δ^(1/4) δ' — so the model's √5 on the quadratic law damps more than
/// LIGGGHTS does on Hertz (e = 0.5 → 0.475 against 0.550, e = 0.9 → 0.876 against 0.902), and
/// the clamp at zero force again raises e_out at low e (e = 0.1 → 0.19). VolumetricHertz on a
/// sphere is that Hertz law; its clamped restitution is, to 5 digits, that of the clamped linear
/// spring–dashpot with ζ = d of test 3 (0.2527 for e = 0.1, 0.5503 for 0.5, 0.9020 for 0.9):
/// close to e_in at high e, above it at low e.
/// Both are checked against the same laws integrated for a smooth sphere ([`Reference`]):
/// to 0.006 on the 5120-face mesh. On 1280 faces the facets still cost up to 0.024 (at e = 0.1:
/// the early, edge-on part of the contact is softer than a sphere's and damps differently;
/// test 5 quantifies that error).
#[test]
fn icospheres_head_on_restitution_against_the_smooth_sphere_laws() {
    let t0 = Instant::now();
    let mut out = String::new();
    let (r, y, v, c_l) = (0.01, 4e7, 1.0, 0.55);
    let shapes = [prepare(&icosphere(3, r), c_l), prepare(&icosphere(4, r), c_l)];
    let ystar = 1.0 / (2.0 * (1.0 - NU * NU) / y);
    let ms = |shape: &MeshShape| 0.5 * RHO * shape.volume;
    let (_, _, tc_h) = hertz_closed(ystar, 0.5 * r, ms(&shapes[1]), v);
    let dt = tc_h / 500.0;
    say!(out, "\n4. two icospheres head-on: r = {r} m, Y = {y} Pa, C_l = {c_l}, v_rel = {v} m/s, dt = t_c(Hertz)/500 = {dt:.3e} s");
    say!(
        out,
        "   e_in   | Volumetric e_out: 1280    5120   smooth sphere | VolumetricHertz e_out: 1280  5120   smooth sphere"
    );
    let mut c = Checks::default();
    let mut prev = [0.0f64; 2];
    for e in [0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        let mut row = format!("   {e:<5}  |");
        for (k, model) in [MeshModel::Volumetric, MeshModel::VolumetricHertz]
            .into_iter()
            .enumerate()
        {
            let s = Setup {
                youngs_modulus: y,
                restitution: e,
                friction: 0.5,
                model,
                dt,
                gravity: Vec3::ZERO,
                skin: 0.1 * r,
            };
            let coarse = engine_impact(&shapes[0], true, v, &s);
            let fine = engine_impact(&shapes[1], true, v, &s);
            let reference = Reference {
                law: Law::Mesh(model),
                pair: true,
                r,
                ms: ms(&shapes[1]),
                ystar,
                c_l,
                restitution: e,
            }
            .impact(v, tc_h);
            row += &format!(
                "                  {:.5}  {:.5}  {:.5}    |",
                coarse.e, fine.e, reference.e
            );
            c.abs(
                &format!("{model:?}, e = {e}: e_out vs smooth sphere"),
                fine.e,
                reference.e,
                0.006,
            );
            if e == 1.0 {
                c.abs(&format!("{model:?}: elastic e_out (1280)"), coarse.e, 1.0, 1e-3);
                c.abs(&format!("{model:?}: elastic e_out (5120)"), fine.e, 1.0, 1e-3);
            }
            c.truth(&format!("{model:?}: e_out not increasing at e = {e}"), fine.e > prev[k]);
            prev[k] = fine.e;
        }
        say!(out, "{row}");
    }
    say!(out, "   runtime {:.2} s", t0.elapsed().as_secs_f64());
    print!("{out}");
    c.finish();
}

// ---------------------------------------------------------------------------------------------
// 5. icospheres against Hertz over 0.1–5 m/s
// ---------------------------------------------------------------------------------------------

/// The mesh's largest deviation inward from its circumscribed sphere of radius r: r minus the
/// smallest distance from the centre to a face plane (the facets' sagitta).
fn sagitta(shape: &MeshShape, r: f64) -> f64 {
    let m = &shape.body_mesh;
    let inner = (0..m.triangles.len())
        .map(|t| {
            let [a, b, c] = m.corners(t);
            (b - a).cross(c - a).normalize().dot(a)
        })
        .fold(f64::INFINITY, f64::min);
    r - inner
}

/// Largest of the relative errors of t_c, peak overlap and peak force, and of |Δe|.
fn impact_error(got: &Impact, d_got: f64, want: &Impact, d_want: f64) -> f64 {
    [
        rel(got.tc, want.tc),
        rel(d_got, d_want),
        rel(got.fmax, want.fmax),
        (got.e - want.e).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn ratios(got: &Impact, d: f64, hz: &Impact) -> String {
    format!(
        " {:.3}  {:.3} {:.3} {:.3} |",
        got.e,
        got.tc / hz.tc,
        d / hz.d_app,
        got.fmax / hz.fmax
    )
}

/// Icospheres (r = 1 cm, C_l = 0.55, Y = 40 MPa, ν = 0.3, ρ = 2500) hit a rigid plane at v or
/// each other head-on at relative speed v, v = 0.1 … 5 m/s, e = 1 and e = 0.5, meshes of 320,
/// 1280 and 5120 faces; both mesh models against Hertz (r* = r or r/2, m* = m or m/2, E* = Y*,
/// with each mesh's own mass). Reference: Chung & Ooi's closed forms for e = 1; for e = 0.5,
/// Hertz with the LIGGGHTS damping and the same clamp at zero force, integrated as a scalar ODE
/// (checked against the closed forms at e = 1). Y is chosen so that the peak overlap spans
/// 0.005–0.13 r* (plane) and 0.013–0.29 r* (pair), across the point where the two laws' impact
/// energies cross. Ratios in the tables are to Hertz; "smooth" is the model's own law fed with
/// the exact cap/lens of a smooth sphere ([`Reference`]), i.e. the mesh-converged answer.
///
/// Overlaps reported: VolumetricHertz, δ_eq = 2 V°/A_c (twice the engine's δ°); Volumetric, the
/// approach (decrease of the centre distance since first touch, i.e. the mesh's penetration
/// depth), which is what Hertz's δ is.
///
/// What the tables show.
/// * VolumetricHertz is Hertz up to the mesh. The smooth-sphere mapping is within ~2 % of Hertz
///   over the whole range (δ_eq = 2V/A = δ(6r−2δ)/(6r−3δ) for a cap, so δ_eq/δ − 1 ≈ δ/6r shows
///   at 5 m/s; the force is ≈ (1 + δ/12r) Hertz). The mesh results converge to it: the error is
///   set by ε = s/δ_body, the facets' sagitta s (largest face: 0.018 r, 0.0045 r, 0.0011 r for
///   320, 1280, 5120 faces) over the peak penetration of one body (δ, or δ/2 for a pair). The
///   first contact is an edge (the impact axes are 2-fold axes through edge midpoints), a line
///   contact lying inside the sphere, softer at first than the sphere; the error is ≈ 0.4 ε, so
///   it is largest at 0.1 m/s (70 %, 35 %, 9 % on the plane) and a few per cent at 1–5 m/s.
///   Checked: |mesh − smooth| ≤ 0.01 + ε for t_c, δ, F_max (relative) and e_out (absolute), for
///   every case, and the worst error over the speeds shrinking with each refinement.
/// * Volumetric follows its own law, elastic part Y* V°/l_c ≈ (π/C_l) Y* δ² against Hertz
///   (4/3) Y* √r* δ^1.5: the forces cross at δ ≈ 0.054 r*, the impact energies (∫F dδ) at
///   δ ≈ 0.078 r*, and the peak overlaps then scale as δ_vol/δ_H = (0.078 r*/δ_H)^(1/6) (last
///   column; the smooth-sphere law follows it until the δ/r corrections of the lens show). At
///   0.1 m/s it is softer than Hertz (longer contact, deeper, lower peak force: t_c up to
///   1.5× and δ 1.6× Hertz on the plane), at 5 m/s stiffer (shorter, shallower, higher force:
///   F 1.3–1.5× Hertz); checked on the two finer meshes and the smooth sphere. Its restitution
///   at e = 0.5 is 0.475, not Hertz's 0.550 (test 4). The mesh converges to the smooth law as
///   VolumetricHertz does, and is checked the same way.
#[test]
fn icospheres_against_hertz_over_impact_speeds() {
    let t0 = Instant::now();
    let mut out = String::new();
    let (r, y, c_l) = (0.01, 4e7, 0.55);
    let speeds = [0.1, 0.3, 1.0, 3.0, 5.0];
    let shapes: Vec<Arc<MeshShape>> = [2u32, 3, 4].iter().map(|&k| prepare(&icosphere(k, r), c_l)).collect();
    let faces: Vec<usize> = shapes.iter().map(|s| s.body_mesh.triangles.len()).collect();
    let sag: Vec<f64> = shapes.iter().map(|s| sagitta(s, r)).collect();
    let steps_per_tc = 400.0;
    let models = [MeshModel::VolumetricHertz, MeshModel::Volumetric];
    say!(
        out,
        "\n5. icospheres against Hertz: r = {r} m, Y = {y} Pa, nu = {NU}, rho = {RHO}, C_l = {c_l}; dt = t_c(Hertz)/{steps_per_tc} per speed"
    );
    say!(
        out,
        "   meshes: {faces:?} faces, sagitta s/r = {:?}",
        sag.iter().map(|x| format!("{:.5}", x / r)).collect::<Vec<_>>()
    );
    say!(
        out,
        "   columns per mesh: e_out, then t_c, delta_max, F_max as ratios to Hertz (with that mesh's mass)"
    );
    let mut c = Checks::default();
    for pair in [false, true] {
        for e in [1.0, 0.5] {
            let geometry = if pair { "sphere-sphere" } else { "sphere-plane" };
            let ystar = if pair {
                1.0 / (2.0 * (1.0 - NU * NU) / y)
            } else {
                y / (1.0 - NU * NU)
            };
            let rs = if pair { 0.5 * r } else { r };
            say!(out, "\n   {geometry}, e = {e} (Hertz columns: with the 1280-face mass)");
            say!(
                out,
                "   v [m/s] | Hertz e_out  t_c [s]   delta/r*  F_max [N] | VolumetricHertz (delta_eq) {:>4} | {:>27} | {:>27} | {:>27} | eps = s/delta_body",
                faces[0], faces[1], faces[2], "smooth"
            );
            let mut vol_rows = Vec::new();
            // worst error against the smooth law over the speeds, per model and mesh
            let mut worst = [[0.0f64; 3]; 2];
            for &v in &speeds {
                let mut rows = [String::new(), String::new()];
                let mut hertz_1280 = Impact::default();
                let mut eps_row = Vec::new();
                for (k, shape) in shapes.iter().enumerate() {
                    let m = RHO * shape.volume;
                    let ms = if pair { 0.5 * m } else { m };
                    let (dh, fh, th) = hertz_closed(ystar, rs, ms, v);
                    let reference = |law| {
                        Reference {
                            law,
                            pair,
                            r,
                            ms,
                            ystar,
                            c_l,
                            restitution: e,
                        }
                        .impact(v, th)
                    };
                    let hz = reference(Law::Hertz);
                    if e == 1.0 {
                        for (name, got, want) in
                            [("delta_max", hz.d_app, dh), ("F_max", hz.fmax, fh), ("t_c", hz.tc, th)]
                        {
                            c.rel(
                                &format!("{geometry}, v = {v}: Hertz ODE {name} vs closed form"),
                                got,
                                want,
                                1e-3,
                            );
                        }
                    }
                    if k == 1 {
                        hertz_1280 = hz;
                    }
                    let eps = sag[k] / if pair { 0.5 * hz.d_app } else { hz.d_app };
                    eps_row.push(format!("{eps:.3}"));
                    for (n, model) in models.into_iter().enumerate() {
                        let s = Setup {
                            youngs_modulus: y,
                            restitution: e,
                            friction: 0.5,
                            model,
                            dt: th / steps_per_tc,
                            gravity: Vec3::ZERO,
                            skin: 0.1 * r,
                        };
                        let got = engine_impact(shape, pair, v, &s);
                        let smooth = reference(Law::Mesh(model));
                        let what = format!("{geometry}, e = {e}, v = {v}, {} faces, {model:?}", faces[k]);
                        if e == 1.0 {
                            c.abs(&format!("{what}: elastic e_out"), got.e, 1.0, 1e-3);
                        }
                        let vh = model == MeshModel::VolumetricHertz;
                        let (d, d_smooth) = if vh {
                            (got.d_eq, smooth.d_eq)
                        } else {
                            (got.d_app, smooth.d_app)
                        };
                        rows[n] += &ratios(&got, d, &hz);
                        // discretisation error
                        let err = impact_error(&got, d, &smooth, d_smooth);
                        worst[n][k] = worst[n][k].max(err);
                        c.truth(
                            &format!(
                                "{what}: off the smooth-sphere law by {err:.3e} > 0.01 + eps = {:.3e}",
                                0.01 + eps
                            ),
                            err <= 0.01 + eps,
                        );
                        // the direction of Volumetric's deviation from Hertz at both ends
                        let ends = v == speeds[0] || v == speeds[speeds.len() - 1];
                        let mut cases = vec![];
                        if !vh && ends && k >= 1 {
                            cases.push((format!("{} faces", faces[k]), got, d));
                        }
                        if k == shapes.len() - 1 {
                            rows[n] += &ratios(&smooth, d_smooth, &hz);
                            if vh {
                                let err = impact_error(&smooth, d_smooth, &hz, hz.d_app);
                                c.truth(
                                    &format!("{geometry}, e = {e}, v = {v}: smooth-sphere VolumetricHertz off Hertz by {err:.3e}"),
                                    err < 0.03,
                                );
                            } else {
                                rows[n] += &format!(" {:.3}", (0.078 * rs / hz.d_app).powf(1.0 / 6.0));
                                if ends {
                                    cases.push(("smooth sphere".into(), smooth, d_smooth));
                                }
                            }
                        }
                        for (label, got, d) in cases {
                            let soft = v == speeds[0];
                            let ok = if soft {
                                got.tc > hz.tc && d > hz.d_app && got.fmax < hz.fmax
                            } else {
                                got.tc < hz.tc && d < hz.d_app && got.fmax > hz.fmax
                            };
                            c.truth(
                                &format!(
                                    "{geometry}, e = {e}, v = {v}, {label}: Volumetric should be {} than Hertz (t_c {:.3}, delta {:.3}, F {:.3} of Hertz)",
                                    if soft { "softer" } else { "stiffer" },
                                    got.tc / hz.tc,
                                    d / hz.d_app,
                                    got.fmax / hz.fmax
                                ),
                                ok,
                            );
                        }
                    }
                }
                let h = hertz_1280;
                say!(
                    out,
                    "   {v:<7} |    {:.4}   {:.4e}  {:.4}   {:.4e} |{} {}",
                    h.e,
                    h.tc,
                    h.d_app / rs,
                    h.fmax,
                    rows[0],
                    eps_row.join(" / ")
                );
                vol_rows.push(format!("   {v:<7} |{}", rows[1]));
            }
            say!(
                out,
                "   Volumetric (approach)    {:>4} | {:>27} | {:>27} | {:>27} | (0.078r*/delta_H)^(1/6)",
                faces[0],
                faces[1],
                faces[2],
                "smooth"
            );
            for row in vol_rows {
                say!(out, "{row}");
            }
            for (n, model) in models.into_iter().enumerate() {
                say!(
                    out,
                    "   {model:?}: worst error against the smooth law over the speeds: {}",
                    faces
                        .iter()
                        .zip(&worst[n])
                        .map(|(f, w)| format!("{f} faces {w:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                c.truth(
                    &format!(
                        "{geometry}, e = {e}, {model:?}: error must shrink with refinement: {:?}",
                        worst[n]
                    ),
                    worst[n].windows(2).all(|w| w[1] < w[0]),
                );
            }
        }
    }
    say!(out, "   runtime {:.2} s", t0.elapsed().as_secs_f64());
    print!("{out}");
    c.finish();
}

// ---------------------------------------------------------------------------------------------
// 6. a small pile of icosahedra: determinism and containment
// ---------------------------------------------------------------------------------------------

/// Runs the pile: 20 icosahedra (circumradius r) with random orientations, velocities and spins,
/// dropped into a box of five planes, by single steps or (`batched`) through
/// `Simulation::advance`, which fuses the kicks. Returns the simulation at the end.
fn icosahedron_pile(shape: &Arc<MeshShape>, r: f64, half: f64, s: &Setup, steps: u64, batched: bool) -> Simulation {
    let mut rng = Rng::new(20240611);
    let mut sym = |a: f64| a * (2.0 * rng.uniform() - 1.0);
    let mut bodies = Vec::new();
    let pitch = 2.4 * r;
    'fill: for layer in 0..3 {
        for ix in -1..=1 {
            for iz in -1..=1 {
                if bodies.len() == 20 {
                    break 'fill;
                }
                let pos = Vec3::new(ix as f64 * pitch, 1.1 * r + layer as f64 * pitch, iz as f64 * pitch);
                // uniform random rotation: a normalised 4-vector of Gaussians ≈ of uniforms in the
                // ball (rejection keeps it uniform)
                let q = loop {
                    let q = Quat::from_xyzw(sym(1.0), sym(1.0), sym(1.0), sym(1.0));
                    let n = q.length();
                    if n > 0.1 && n <= 1.0 {
                        break q.normalize();
                    }
                };
                bodies.push(Body {
                    pos,
                    vel: Vec3::new(sym(0.2), sym(0.2), sym(0.2)),
                    omega: Vec3::new(sym(20.0), sym(20.0), sym(20.0)),
                    q_file: q,
                });
            }
        }
    }
    let mut sim = mesh_sim(shape, &bodies, s, open_box(half));
    if batched {
        while sim.step < steps {
            sim.advance(137.min(steps - sim.step));
        }
    } else {
        for _ in 0..steps {
            sim.step();
        }
    }
    sim
}

/// Two runs of the pile, one by single steps and one in batches with fused kicks, give
/// bit-identical states; nothing is non-finite; at the end
/// every vertex of every particle is on the particle side of every wall up to a tolerance (the
/// elastic penetration of a vertex contact, which goes far deeper than a face-down one: the
/// depth of a vertex carrying 8 particles' weight, 0.06 r here; a body that escaped would be a
/// whole radius out), and no two centres are closer than the inradius (no particle passed
/// through another).
#[test]
fn icosahedron_pile_is_deterministic_and_contained() {
    let t0 = Instant::now();
    let mut out = String::new();
    let r = 0.005;
    let half = 0.02;
    let shape = prepare(&icosphere(0, r), 4.0);
    // the stiffest contact (a face on a wall) has ω dt ≈ 0.05; halving dt changes nothing checked
    let (dt, t_end): (f64, f64) = (1e-5, 0.3);
    let steps = (t_end / dt).round() as u64;
    let s = Setup {
        youngs_modulus: 2e7,
        restitution: 0.5,
        friction: 0.5,
        model: MeshModel::Volumetric,
        dt,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        skin: 0.2 * r,
    };
    say!(
        out,
        "\n6. pile of 20 icosahedra: r = {r} m, box {:.0} mm wide, Y = {} Pa, C_l = 4, e = 0.5, mu = 0.5, dt = {dt} s, {t_end} s ({steps} steps), twice",
        2e3 * half,
        s.youngs_modulus
    );
    let a = icosahedron_pile(&shape, r, half, &s, steps, false);
    let t1 = t0.elapsed().as_secs_f64();
    let b = icosahedron_pile(&shape, r, half, &s, steps, true);
    let mut c = Checks::default();
    let (pa, pb) = (&a.particles(), &b.particles());
    c.truth("same particles", pa.id == pb.id && pa.len() == 20);
    let bits = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let mut differ = 0;
    for i in 0..pa.len() {
        let qa = pa.orient[i];
        let qb = pb.orient[i];
        if bits(pa.pos[i]) != bits(pb.pos[i])
            || bits(pa.vel[i]) != bits(pb.vel[i])
            || bits(pa.omega[i]) != bits(pb.omega[i])
            || qa.to_array().map(f64::to_bits) != qb.to_array().map(f64::to_bits)
        {
            differ += 1;
        }
    }
    c.truth(
        &format!("{differ} particles differ between single steps and fused batches"),
        differ == 0,
    );
    c.truth(
        &format!("instability: {:?}", a.instability()),
        a.instability().is_none(),
    );
    let finite = (0..pa.len())
        .all(|i| pa.pos[i].is_finite() && pa.vel[i].is_finite() && pa.omega[i].is_finite() && pa.orient[i].is_finite());
    c.truth("non-finite state", finite);
    // deepest vertex behind any wall
    let mut depth: f64 = 0.0;
    for i in 0..pa.len() {
        for x in world_vertices(&a, &shape, i) {
            for w in a.walls() {
                depth = depth.max(-w.signed_distance(x));
            }
        }
    }
    // A vertex pressed into a plane: the overlap is a pentagonal pyramid of depth δ (edges at
    // atan φ from the axis), V° = (5/6) sin 72° φ² δ³ ≈ 2.075 δ³, l ≈ r, F = Y* V°/(C_l r).
    // Tolerance: the depth under the weight of 8 particles (a vertex pressed by a pile).
    let ystar = a.pair_params().get(0, 1).yeff;
    let vertex_depth = |n: f64| (n * pa.mass[0] * 9.81 * 4.0 * r / (ystar * 2.075)).cbrt();
    let tol = vertex_depth(8.0);
    c.truth(
        &format!("a vertex is {depth:.3e} m behind a wall (tolerance {tol:.1e})"),
        depth <= tol,
    );
    let inradius = r - sagitta(&shape, r);
    let mut closest = f64::INFINITY;
    for i in 0..pa.len() {
        for j in i + 1..pa.len() {
            closest = closest.min(pa.pos[i].distance(pa.pos[j]));
        }
    }
    c.truth(
        &format!("two centres {closest:.3e} m apart (inradius {inradius:.3e})"),
        closest > inradius,
    );
    let top = (0..pa.len()).map(|i| pa.pos[i].y).fold(f64::NEG_INFINITY, f64::max);
    say!(
        out,
        "   identical: {}; deepest vertex behind a wall {depth:.2e} m = {:.4} r (a vertex under its own weight: {:.4} r; tolerance, under 8: {:.4} r); closest centres {:.3} r",
        differ == 0,
        depth / r,
        vertex_depth(1.0) / r,
        tol / r,
        closest / r
    );
    say!(
        out,
        "   end: contacts {}, kinetic energy {:.3e} J, highest centre {:.3} r, neighbour rebuilds {}",
        a.stats().contacts,
        pa.kinetic_energy(),
        top / r,
        a.counters().rebuilds
    );
    say!(
        out,
        "   runtime {:.2} s ({t1:.2} s per run)",
        t0.elapsed().as_secs_f64()
    );
    print!("{out}");
    c.finish();
}

/// 144 icosahedra in a lattice, nearly touching, thrown at each other inside a box: one thread
/// by single steps and two threads in fused batches end in the same bits. With mesh bodies the
/// force stage works in blocks of `MESH_BLOCK` bodies, so this runs three blocks in parallel,
/// with pairs crossing between them.
#[test]
fn icosahedron_bed_gives_the_same_bits_on_one_and_two_threads() {
    let r = 0.005;
    let shape = prepare(&icosphere(0, r), 4.0);
    let s = Setup {
        youngs_modulus: 2e7,
        restitution: 0.5,
        friction: 0.5,
        model: MeshModel::Volumetric,
        dt: 1e-5,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        skin: 0.2 * r,
    };
    let (n, pitch) = ([6, 4, 6], 1.9 * r);
    let half = 0.5 * n[0] as f64 * pitch;
    let run = |threads: usize, batched: bool| {
        let mut rng = Rng::new(7);
        let mut sym = |a: f64| a * (2.0 * rng.uniform() - 1.0);
        let mut bodies = Vec::new();
        for ix in 0..n[0] {
            for iy in 0..n[1] {
                for iz in 0..n[2] {
                    let pos = Vec3::new(
                        (ix as f64 + 0.5) * pitch - half,
                        (iy as f64 + 0.5) * pitch,
                        (iz as f64 + 0.5) * pitch - half,
                    );
                    let q = Quat::from_xyzw(sym(1.0), sym(1.0), sym(1.0), 1.0).normalize();
                    bodies.push(Body {
                        pos,
                        vel: Vec3::new(sym(0.3), sym(0.3), sym(0.3)),
                        omega: Vec3::new(sym(30.0), sym(30.0), sym(30.0)),
                        q_file: q,
                    });
                }
            }
        }
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = mesh_sim(&shape, &bodies, &s, open_box(half));
            let mut contacts = 0;
            if batched {
                for k in [1, 90, 13, 196] {
                    sim.advance(k);
                    contacts += sim.stats().contacts;
                }
            } else {
                for _ in 0..300 {
                    sim.step();
                    contacts += sim.stats().contacts;
                }
            }
            assert!(sim.instability().is_none());
            let p = &sim.particles();
            let bits: Vec<Vec<u64>> = (0..p.len())
                .map(|i| {
                    let (x, v, w, q) = (p.pos[i], p.vel[i], p.omega[i], p.orient[i]);
                    [x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, q.x, q.y, q.z, q.w]
                        .map(f64::to_bits)
                        .to_vec()
                })
                .collect();
            (bits, p.id.clone(), contacts, sim.stats().contacts)
        })
    };
    let (a, ida, total, last_a) = run(1, false);
    println!("{total} contacts over the run, {last_a} at the end");
    let (b, idb, _, last_b) = run(2, true);
    assert!(
        a.len() > 2 * talus_core::tuning::MESH_FORCE_BLOCK,
        "too few bodies for several blocks"
    );
    assert!(
        total > 10_000 && last_a > 100,
        "only {total} contacts over the run, {last_a} at the end"
    );
    assert_eq!((ida, last_a), (idb, last_b));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "{differ} bodies differ between 1 thread and 2");
}
