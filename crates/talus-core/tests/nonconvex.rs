//! Non-convex mesh particles in a running simulation (`geometry::nonconvex`, `contact::regions`,
//! `simulation/forces`): a box sliding across both prongs of a U makes two contacts whose
//! tangential forces grow without a jump, and one sliding under the U's base keeps its history
//! as the overlap moves from part to part of the decomposition; a sphere rolling on a flat face
//! of a non-convex body, across the edges between its coplanar triangles, is the sphere on a
//! plane; a bed of U-shaped bodies and spheres settles contained with the same bits on one and
//! two threads.

use std::sync::Arc;
use talus_core::contact::{ContactOptions, History};
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::mesh::primitives::{cuboid, flat_grid, u_prism};
use talus_core::mesh::TriMesh;
use talus_core::particles::{ParticleInit, Particles};
use talus_core::rng::Rng;
use talus_core::shape::{MeshShape, Shape};
use talus_core::simulation::state::RegionContact;
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

fn materials() -> Vec<Material> {
    vec![
        Material {
            name: "glass".into(),
            density: 2500.0,
            youngs_modulus: 5e7,
            poisson_ratio: 0.3,
        },
        // a slider so heavy that the contacts do not change its motion: it moves as driven
        Material {
            name: "driver".into(),
            density: 1e12,
            youngs_modulus: 5e7,
            poisson_ratio: 0.3,
        },
    ]
}

#[derive(Clone, Copy)]
struct Part {
    pos: Vec3,
    vel: Vec3,
    omega: Vec3,
    radius: f64,
    /// 0: a sphere of `radius`; k ≥ 1: mesh shape k − 1.
    shape: u32,
    material: u32,
    fixed: bool,
    /// File-frame orientation of a mesh body.
    q: Quat,
}

fn body(shape: u32, pos: Vec3, vel: Vec3, material: u32, fixed: bool) -> Part {
    Part {
        pos,
        vel,
        omega: Vec3::ZERO,
        radius: 0.0,
        shape,
        material,
        fixed,
        q: Quat::IDENTITY,
    }
}

fn build(
    shapes: &[Arc<MeshShape>],
    parts: &[Part],
    walls: Vec<Wall>,
    gravity: Vec3,
    inter: Interaction,
    dt: f64,
) -> Simulation {
    let mats = materials();
    let table = PairTable::new(&mats, |_, _| inter);
    let mut p = Particles::default();
    for (k, q) in parts.iter().enumerate() {
        let rho = mats[q.material as usize].density;
        let mut init = ParticleInit {
            id: k as u64 + 1,
            pos: q.pos,
            vel: q.vel,
            omega: q.omega,
            orient: Quat::IDENTITY,
            radius: q.radius,
            density: rho,
            material: q.material,
            shape: q.shape,
            fixed: q.fixed,
        };
        if q.shape == 0 {
            p.push(&init);
        } else {
            let s = &shapes[q.shape as usize - 1];
            init.orient = s.body_orientation(q.q);
            init.radius = s.bounding_radius;
            // the file origin lands at `pos`: the centroid at `pos` + R(q) (the file centroid)
            init.pos = q.pos + q.q * s.file_centroid;
            p.push_rigid(&init, rho * s.volume, rho * s.unit_inertia);
        }
    }
    let cfg = SimConfig {
        dt,
        gravity,
        skin: 0.001,
        domain: None,
        contact: ContactOptions::default(),
        sort_every: 0,
    };
    let mut all = vec![Shape::Sphere { radius: 0.004 }];
    all.extend(shapes.iter().map(|s| Shape::Mesh(s.clone())));
    Simulation::new(cfg, mats, table, p, walls).with_shapes(all)
}

fn shape(mesh: &TriMesh) -> Arc<MeshShape> {
    Arc::new(MeshShape::new(mesh, 4.0))
}

/// The U of `u_prism`, `s` times its size (3 s wide, `s` deep): not convex, decomposed.
fn u_body(s: f64) -> Arc<MeshShape> {
    let m = shape(&u_prism(1.0).map(|v| v * s));
    assert!(m.convex.is_none() && m.nonconvex.is_some(), "{:?}", m.not_convex);
    m
}

/// A box with corners `lo`, `hi` as a shape centred on the origin, and its centre.
fn box_body(lo: Vec3, hi: Vec3) -> (Arc<MeshShape>, Vec3) {
    let d = hi - lo;
    let m = shape(&cuboid(d.x, d.y, d.z));
    assert!(m.convex.is_some());
    let at = 0.5 * (lo + hi) - m.file_centroid;
    (m, at)
}

/// The pair's contact regions (of particles 1 and 2) at the last force evaluation.
fn pair_regions(s: &Simulation) -> Vec<RegionContact> {
    let st = s.state();
    let nb = st.neighbors.unwrap();
    nb.regions.into_iter().filter(|r| !r.wall).collect()
}

/// High friction (the contacts stick: the stored tangential force grows step by step), no
/// damping to speak of.
fn sticky() -> Interaction {
    Interaction {
        restitution: 0.99,
        friction: 1e4,
        rolling_friction: 0.0,
    }
}

/// The force on the U (particle id 1) along `axis` after each of `steps` steps, with the pair's
/// regions' tag sets seen along the way.
/// Each region's tags, for each change of the pair's regions.
type TagHistory = Vec<Vec<Vec<[u32; 2]>>>;

fn drive(s: &mut Simulation, steps: usize, axis: Vec3) -> (Vec<f64>, TagHistory) {
    let (mut f, mut tags) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        s.step();
        let p = s.particles();
        let u = (0..p.len()).find(|&k| p.id[k] == 1).unwrap();
        f.push(p.force[u].dot(axis));
        let t: Vec<Vec<[u32; 2]>> = pair_regions(s).into_iter().map(|r| r.tags).collect();
        if tags.last() != Some(&t) {
            tags.push(t);
        }
    }
    (f, tags)
}

/// The largest jump of the force's step-to-step increment against the smallest increment: a
/// history lost between two steps shows as a jump as large as the force itself.
fn roughness(f: &[f64]) -> (f64, f64) {
    let inc: Vec<f64> = f.windows(2).map(|w| w[1] - w[0]).collect();
    let jump = inc.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    let least = inc.iter().map(|d| d.abs()).fold(f64::INFINITY, f64::min);
    (jump, least)
}

#[test]
fn a_box_across_both_prongs_of_a_u_makes_two_contacts_that_keep_their_histories_as_it_slides() {
    let s = 0.01;
    let u = u_body(s);
    // 0.3 mm into the tops of both prongs (y = 3 s), sliding along x by 4 mm
    let (b, at) = box_body(Vec3::new(-0.005, 0.0297, 0.002), Vec3::new(0.030, 0.04, 0.008));
    let v = Vec3::new(0.1, 0.0, 0.0);
    let parts = [body(1, Vec3::ZERO, Vec3::ZERO, 0, true), body(2, at, v, 1, false)];
    let mut sim = build(&[u, b], &parts, vec![], Vec3::ZERO, sticky(), 1e-5);
    let (f, tags) = drive(&mut sim, 4000, Vec3::X);
    // two regions all along, one per prong
    assert!(tags.iter().all(|t| t.len() == 2), "{tags:?}");
    let r = pair_regions(&sim);
    assert_eq!(r.len(), 2);
    // each prong's contact drags the U along +x (their stiffnesses differ: eq. 7's length
    // counts each region's distance from the two centres of mass)
    let (h0, h1): (History, History) = (r[0].history, r[1].history);
    println!("stored tangential forces {:.4e}, {:.4e} N", h0.shear.x, h1.shear.x);
    assert!(h0.shear.x.abs() > 0.0 && h1.shear.x.abs() > 0.0 && h0.shear.x * h1.shear.x > 0.0);
    let (jump, least) = roughness(&f);
    println!(
        "two prongs: tangential force on the U {:.4e} N after 4000 steps, increments ≥ {least:.3e}, largest change of one {jump:.3e}",
        f.last().unwrap()
    );
    assert!(f.last().unwrap() > &0.0, "dragged along +x: {:?}", f.last());
    assert!(
        jump < 1e-3 * least,
        "a history jumped: {jump:e} against increments of {least:e}"
    );
}

#[test]
fn a_box_sliding_under_the_base_of_a_u_keeps_its_history_from_part_to_part() {
    let s = 0.01;
    let u = u_body(s);
    // 0.3 mm up into the base's underside (y = 0), 4 mm wide, sliding along x by 24 mm across
    // the decomposition's cuts
    let (b, at) = box_body(Vec3::new(0.001, -0.01, 0.002), Vec3::new(0.005, 0.0003, 0.008));
    let v = Vec3::new(0.1, 0.0, 0.0);
    let parts = [body(1, Vec3::ZERO, Vec3::ZERO, 0, true), body(2, at, v, 1, false)];
    let mut sim = build(&[u, b], &parts, vec![], Vec3::ZERO, sticky(), 1e-5);
    let (f, tags) = drive(&mut sim, 24_000, Vec3::X);
    assert!(tags.iter().all(|t| t.len() == 1), "one region: {tags:?}");
    let distinct: std::collections::BTreeSet<_> = tags.iter().flat_map(|t| t[0].iter().map(|p| p[0])).collect();
    println!(
        "parts of the U the region covered: {distinct:?}; {} changes of its tags",
        tags.len() - 1
    );
    // it entered a part and left the one it started on
    let first = &tags[0][0];
    let last = &tags[tags.len() - 1][0];
    assert!(
        distinct.len() >= 2 && !first.iter().any(|p| last.contains(p)),
        "the overlap moved across parts: {tags:?}"
    );
    let (jump, least) = roughness(&f);
    println!(
        "under the base: tangential force {:.4e} N, increments ≥ {least:.3e}, largest change of one {jump:.3e}",
        f.last().unwrap()
    );
    assert!(
        jump < 1e-3 * least,
        "the history jumped: {jump:e} against increments of {least:e}"
    );
}

#[test]
fn a_sphere_rolling_over_a_flat_face_of_a_non_convex_body_is_the_sphere_on_a_plane() {
    // the U 0.3 m wide lying on its back, its face z = 0.1 up: the sphere rolls along x on the
    // base's part of that face, across the edges between the face's triangles (the ears
    // (0, 1, 4), (0, 4, 5), (1, 2, 4) meet along the lines from (0, 0) to (0.2, 0.1) and from
    // (0.3, 0) to (0.2, 0.1))
    let s = 0.1;
    let u = u_body(s);
    let top = s;
    let th: f64 = 10f64.to_radians();
    let g = Vec3::new(th.sin(), 0.0, -th.cos()) * 9.81;
    let r = 0.005;
    for mu in [0.5, 0.05] {
        let inter = Interaction {
            restitution: 0.5,
            friction: mu,
            rolling_friction: 0.0,
        };
        let ball = Part {
            pos: Vec3::new(0.08, 0.05, top + r),
            vel: Vec3::new(0.65, 0.02, 0.0),
            omega: Vec3::ZERO,
            radius: r,
            shape: 0,
            material: 0,
            fixed: false,
            q: Quat::IDENTITY,
        };
        let mut on_body = build(
            std::slice::from_ref(&u),
            &[ball, body(1, Vec3::ZERO, Vec3::ZERO, 0, true)],
            vec![],
            g,
            inter,
            1e-5,
        );
        let mut on_plane = build(
            &[],
            &[ball],
            vec![Wall::plane(Vec3::new(0.0, 0.0, top), Vec3::Z, 0)],
            g,
            inter,
            1e-5,
        );
        let (mut diff, mut peak) = ([0.0f64; 2], [0.0f64; 2]);
        let mut crossed = 0;
        let side = |x: Vec3| ((x.y > 0.5 * x.x) as u8) + 2 * ((x.y > 0.3 - x.x) as u8);
        let mut last = side(ball.pos);
        // until it nears the face's far edge (x = 0.3)
        while on_plane.particles().pos[0].x < 0.27 && on_plane.step < 30_000 {
            on_body.step();
            on_plane.step();
            let (a, b) = (on_body.particles(), on_plane.particles());
            let ia = (0..a.len()).find(|&k| a.id[k] == 1).unwrap();
            for (k, (x, y)) in [(a.pos[ia], b.pos[0]), (a.vel[ia], b.vel[0])].into_iter().enumerate() {
                diff[k] = diff[k].max((x - y).length());
                peak[k] = peak[k].max(y.length());
            }
            let now = side(a.pos[ia]);
            crossed += (now != last) as usize;
            last = now;
        }
        let d = (diff[0] / peak[0]).max(diff[1] / peak[1]);
        let x = on_plane.particles().pos[0];
        println!("mu {mu}: body against plane {d:.2e} of the peaks, {crossed} edges crossed; ends at {x:?}");
        assert!(crossed >= 2, "the path crosses the face's inner edges: {crossed}");
        assert!(x.y < 0.1 - r && x.x < 0.3 - r, "it stayed on the base's face: {x:?}");
        assert!(d < 1e-9, "mu {mu}: the body's face differs from the plane by {d:e}");
    }
}

/// U-shaped bodies (2 cm) and spheres poured into a box of planes, run in batches of `batch`
/// steps; with `resume_at`, stopped there and its state restored into a new simulation of the
/// same scene, which runs on.
fn u_bed(batch: u64, resume_at: Option<u64>) -> Simulation {
    let u = u_body(0.006);
    let mut rng = Rng::new(11);
    let mut parts = Vec::new();
    for k in 0..36 {
        let (ix, iz, iy) = (k % 3, (k / 3) % 3, k / 9);
        // where the centre of mass goes
        let pos = Vec3::new(
            -0.022 + 0.022 * ix as f64 + 0.001 * rng.uniform(),
            0.012 + 0.024 * iy as f64,
            -0.022 + 0.022 * iz as f64 + 0.001 * rng.uniform(),
        );
        let vel = Vec3::new(rng.uniform() - 0.5, 0.0, rng.uniform() - 0.5) * 0.2;
        if k % 3 == 0 {
            parts.push(Part {
                pos,
                vel,
                omega: Vec3::ZERO,
                radius: 0.004,
                shape: 0,
                material: 0,
                fixed: false,
                q: Quat::IDENTITY,
            });
        } else {
            parts.push(Part {
                omega: Vec3::new(rng.uniform() - 0.5, 2.0, rng.uniform()) * 4.0,
                ..body(1, pos - u.file_centroid, vel, 0, false)
            });
        }
    }
    let h = 0.036;
    let walls = vec![
        Wall::plane(Vec3::ZERO, Vec3::Y, 0),
        Wall::plane(Vec3::new(-h, 0.0, 0.0), Vec3::X, 0),
        Wall::plane(Vec3::new(h, 0.0, 0.0), -Vec3::X, 0),
        Wall::plane(Vec3::new(0.0, 0.0, -h), Vec3::Z, 0),
        Wall::plane(Vec3::new(0.0, 0.0, h), -Vec3::Z, 0),
    ];
    let inter = Interaction {
        restitution: 0.3,
        friction: 0.5,
        rolling_friction: 0.0,
    };
    let new = || {
        build(
            std::slice::from_ref(&u),
            &parts,
            walls.clone(),
            Vec3::new(0.0, -9.81, 0.0),
            inter,
            1e-5,
        )
    };
    let mut s = new();
    let steps = 40_000;
    let stop = resume_at.unwrap_or(steps);
    while s.step < stop {
        s.advance(batch.min(stop - s.step));
    }
    if resume_at.is_some() {
        let state = s.state();
        s = new();
        s.restore(&state).unwrap();
    }
    while s.step < steps {
        s.advance(batch.min(steps - s.step));
    }
    s
}

#[test]
fn a_bed_of_u_shaped_bodies_and_spheres_settles_contained_with_the_same_bits_on_two_threads() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| u_bed(1, None));
    let b = two.install(|| u_bed(997, None));
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.particles().angmom, b.particles().angmom);
    assert_eq!(a.state(), b.state());
    // resumed from its state halfway (regions and their histories included): the same bits
    let c = two.install(|| u_bed(997, Some(17_321)));
    assert_eq!(a.state(), c.state());
    assert!(a.instability().is_none(), "{:?}", a.instability());
    let p = a.particles();
    let (mut ke, mut pe) = (0.0, 0.0);
    for i in 0..p.len() {
        assert!(p.pos[i].is_finite());
        assert!(
            p.pos[i].y > 0.0 && p.pos[i].x.abs() < 0.036 && p.pos[i].z.abs() < 0.036,
            "contained: {}",
            p.pos[i]
        );
        ke += 0.5 * p.mass[i] * p.vel[i].length_squared();
        pe += p.mass[i] * 9.81 * p.pos[i].y;
    }
    let st = a.state();
    let regions = st.neighbors.as_ref().unwrap().regions.len();
    println!(
        "contacts {}, regions {regions}, largest overlap {:.2e} m, kinetic energy {ke:.3e} J (potential {pe:.3e} J)",
        a.stats().contacts,
        a.stats().max_overlap
    );
    assert!(regions > 0, "the bodies touch through regions");
    assert!(a.stats().max_overlap < 0.05 * 0.006 * 3.0, "{}", a.stats().max_overlap);
}

#[test]
fn a_u_standing_on_its_prongs_on_a_flat_wall_mesh_is_the_u_on_a_plane() {
    // the U (3 cm) upside down, its prong tips (two regions) on the floor y = 0, gravity tilted
    // so that it slides (μ 0.2) or sticks (μ 0.8); the floor a plane, or a fine mesh of 2 × 40²
    // triangles over the square of 0.2 m
    let s = 0.01;
    let u = u_body(s);
    let th: f64 = 20f64.to_radians();
    let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
    let flip = Quat::from_rotation_z(std::f64::consts::PI);
    // the tips at y = 3 s go to −3 s: lift the file origin so they sit 10 µm into the floor
    let start = Part {
        q: flip,
        ..body(1, Vec3::new(0.0, 3.0 * s - 1e-5, 0.0), Vec3::ZERO, 0, false)
    };
    for mu in [0.2, 0.8] {
        let inter = Interaction {
            restitution: 0.3,
            friction: mu,
            rolling_friction: 0.0,
        };
        let grid = flat_grid(0.1, 40, |i, k| (i * 3 + k) % 4 < 2);
        let mut on_mesh = build(
            std::slice::from_ref(&u),
            &[start],
            vec![Wall::mesh(&grid, 0.99999, 0)],
            g,
            inter,
            1e-5,
        );
        let mut on_plane = build(
            std::slice::from_ref(&u),
            &[start],
            vec![Wall::plane(Vec3::ZERO, Vec3::Y, 0)],
            g,
            inter,
            1e-5,
        );
        let (mut diff, mut peak) = ([0.0f64; 2], [0.0f64; 2]);
        let mut two = 0;
        for _ in 0..20_000 {
            on_mesh.step();
            on_plane.step();
            let (a, b) = (on_mesh.particles(), on_plane.particles());
            for (k, (x, y)) in [(a.pos[0], b.pos[0]), (a.vel[0], b.vel[0])].into_iter().enumerate() {
                diff[k] = diff[k].max((x - y).length());
                peak[k] = peak[k].max((y - [start.pos + flip * u.file_centroid, Vec3::ZERO][k]).length());
            }
            let st = on_plane.state();
            two += (st.neighbors.unwrap().regions.iter().filter(|r| r.wall).count() == 2) as usize;
        }
        let d = (diff[0] / peak[0]).max(diff[1] / peak[1]);
        let x = on_plane.particles().pos[0];
        println!("mu {mu}: wall mesh against plane {d:.2e} of the motion; two regions on {two} of 20000 steps; ends at {x:?}");
        assert!(two > 19_000, "it stands on both prongs: {two}");
        assert!(d < 1e-9, "mu {mu}: the flat mesh differs from the plane by {d:e}");
    }
}
