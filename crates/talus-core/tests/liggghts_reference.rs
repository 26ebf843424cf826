//! Talus against LIGGGHTS 3.8.0 on the reference decks in `validation/liggghts/` (copies of
//! `validation/liggghts/` (commands in its README), the oblique files trimmed to every 5th or 4th row).
//!
//! Each case rebuilds the deck's setup through the core API, steps it, and compares every
//! printed column. The bound asserted is a round-off bound of 1e-11 of the column's peak,
//! far inside the tolerances of validation.md (1e-6 relative; 1e-9 for final velocities): the
//! same algorithm agrees to the printed 15 digits, while the plausible wrong variants of the
//! model (sphere-physics.md §13.6, e.g. keeping |s| on projection) differ by 2e-11 and more.

use std::path::PathBuf;
use talus_core::contact::ContactOptions;
use talus_core::material::{Interaction, Material, PairTable};
use talus_core::particles::{ParticleInit, Particles};
use talus_core::wall::Wall;
use talus_core::{Quat, SimConfig, Simulation, Vec3};

const ROUNDOFF: f64 = 1e-11;

fn read_table(rel: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../validation/liggghts")
        .join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split_whitespace().map(String::from).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn material(name: &str, y: f64, nu: f64, rho: f64) -> Material {
    Material {
        name: name.into(),
        density: rho,
        youngs_modulus: y,
        poisson_ratio: nu,
    }
}

fn sphere(id: u64, pos: [f64; 3], vel: [f64; 3], omega: [f64; 3], d: f64, rho: f64, material: u32) -> ParticleInit {
    ParticleInit {
        id,
        pos: Vec3::from_array(pos),
        vel: Vec3::from_array(vel),
        omega: Vec3::from_array(omega),
        orient: Quat::IDENTITY,
        radius: 0.5 * d,
        density: rho,
        material,
        shape: 0,
        fixed: false,
    }
}

fn sim(
    dt: f64,
    gravity: Vec3,
    mats: Vec<Material>,
    coeff: Interaction,
    parts: &[ParticleInit],
    walls: Vec<Wall>,
    opt: ContactOptions,
) -> Simulation {
    let table = PairTable::new(&mats, |_, _| coeff);
    let mut p = Particles::default();
    for q in parts {
        p.push(q);
    }
    // `neighbor 0.004 bin` in every deck
    let cfg = SimConfig {
        dt,
        gravity,
        skin: 0.004,
        domain: None,
        contact: opt,
        sort_every: 0,
    };
    Simulation::new(cfg, mats, table, p, walls)
}

/// Steps `s` through the reference rows (`t` in column 0, every row's step = round(t/dt)),
/// extracts our value of each column with `ours`, and returns per column the largest
/// difference relative to the column's peak.
fn compare(
    name: &str,
    s: &mut Simulation,
    rel: &str,
    ours: impl Fn(&Simulation) -> Vec<f64>,
) -> (Vec<String>, Vec<f64>, Vec<f64>) {
    let (header, rows) = read_table(rel);
    let dt = s.config().dt;
    let ncol = header.len() - 1;
    let mut maxdiff = vec![0.0f64; ncol];
    let mut peak = vec![0.0f64; ncol];
    let mut last = vec![0.0; ncol];
    for row in &rows {
        let step = (row[0] / dt).round() as u64;
        while s.step < step {
            s.step();
        }
        let mine = ours(s);
        assert_eq!(mine.len(), ncol);
        for k in 0..ncol {
            maxdiff[k] = maxdiff[k].max((mine[k] - row[k + 1]).abs());
            peak[k] = peak[k].max(row[k + 1].abs());
        }
        last = mine
            .iter()
            .zip(&row[1..])
            .map(|(a, b)| if *b == 0.0 { (a - b).abs() } else { ((a - b) / b).abs() })
            .collect();
    }
    let rel_to_peak: Vec<f64> = maxdiff
        .iter()
        .zip(&peak)
        .map(|(d, p)| if *p > 0.0 { d / p } else { *d })
        .collect();
    println!("{name}: {} rows", rows.len());
    for k in 0..ncol {
        println!(
            "  {:>6}: max |diff| {:.2e} = {:.2e} of peak {:.4e}; final rel {:.2e}",
            header[k + 1],
            maxdiff[k],
            rel_to_peak[k],
            peak[k],
            last[k]
        );
    }
    (header[1..].to_vec(), rel_to_peak, last)
}

fn assert_all_below(name: &str, cols: &[String], rel: &[f64], tol: f64) {
    for (c, r) in cols.iter().zip(rel) {
        assert!(
            *r <= tol,
            "{name}: column {c} differs by {r:.3e} of its peak (bound {tol:e})"
        );
    }
}

#[test]
fn pair_head_on_impacts() {
    // pair.liggghts: d = 0.02, rho 2500, Y 1e8, nu 0, mu 0, both free, 1 m/s, dt 1e-6
    for (e, tag) in [(0.06, "e0.06"), (0.5, "e0.5"), (1.0, "e1.0")] {
        let mats = vec![material("t1", 1e8, 0.0, 2500.0), material("t2", 1e8, 0.0, 2500.0)];
        let parts = [
            sphere(1, [0.0, 0.0105, 0.0], [0.0, -1.0, 0.0], [0.0; 3], 0.02, 2500.0, 0),
            sphere(2, [0.0, -0.0105, 0.0], [0.0; 3], [0.0; 3], 0.02, 2500.0, 1),
        ];
        let coeff = Interaction {
            restitution: e,
            friction: 0.0,
            rolling_friction: 0.0,
        };
        let mut s = sim(1e-6, Vec3::ZERO, mats, coeff, &parts, vec![], ContactOptions::default());
        let (cols, rel, last) = compare(tag, &mut s, &format!("pair/pair_{tag}.txt"), |s| {
            let p = &s.particles();
            vec![p.pos[0].y, p.pos[1].y, p.vel[0].y, p.vel[1].y, p.force[0].y]
        });
        // validation.md: final velocities 1e-9 relative, force trace 1e-6 of the peak
        assert!(
            last[2] < 1e-9 && last[3] < 1e-9,
            "{tag}: final velocities {:?}",
            &last[2..4]
        );
        assert!(rel[4] < 1e-6, "{tag}: force trace");
        assert_all_below(tag, &cols, &rel, ROUNDOFF);
    }
}

#[test]
fn sphere_rolling_and_sliding_on_a_tilted_plane() {
    // incline.liggghts: d 0.08, rho 2500, Y 1e8, nu 0, e 0.5, plane y = 0, gravity tilted by theta
    for (theta, mu) in [(10.0f64, 1.0), (20.0, 1.0), (30.0, 1.0), (30.0, 0.1)] {
        let tag = format!("incline_th{theta}_mu{mu:.1}");
        let mats = vec![material("t1", 1e8, 0.0, 2500.0), material("t2", 1e8, 0.0, 2500.0)];
        let parts = [sphere(1, [0.0, 0.0399, 0.0], [0.0; 3], [0.0; 3], 0.08, 2500.0, 0)];
        let coeff = Interaction {
            restitution: 0.5,
            friction: mu,
            rolling_friction: 0.0,
        };
        let th = theta * std::f64::consts::PI / 180.0;
        let g = Vec3::new(th.sin(), -th.cos(), 0.0) * 9.81;
        let wall = Wall::plane(Vec3::ZERO, Vec3::Y, 1);
        let mut s = sim(1e-6, g, mats, coeff, &parts, vec![wall], ContactOptions::default());
        let (cols, rel, _) = compare(&tag, &mut s, &format!("incline/{tag}.txt"), |s| {
            let p = &s.particles();
            vec![p.pos[0].x, p.pos[0].y, p.vel[0].x, p.omega[0].z]
        });
        // validation.md: 1e-6 relative in vx(t)
        assert!(rel[2] < 1e-6, "{tag}: vx");
        assert_all_below(&tag, &cols, &rel, ROUNDOFF);
        // and the analytic limits: rolling (5/7) g sin(theta) t, sliding g (sin - mu cos) t,
        // reached to 0.2 % once the sphere has settled into the plane (LIGGGHTS README)
        let t = s.time();
        let a = if mu * th.cos() > (2.0 / 7.0) * th.sin() {
            5.0 / 7.0 * 9.81 * th.sin()
        } else {
            9.81 * (th.sin() - mu * th.cos())
        };
        let vx = s.particles().vel[0].x;
        assert!(
            (vx / (a * t) - 1.0).abs() < 2e-3,
            "{tag}: vx {vx} vs analytic {}",
            a * t
        );
    }
}

fn oblique_wall(tag: &str, ang: f64, w0: f64, limit_force: bool) -> (Vec<String>, Vec<f64>, Vec<f64>) {
    oblique_on(tag, ang, w0, limit_force, Wall::plane(Vec3::ZERO, Vec3::Y, 1))
}

fn oblique_on(tag: &str, ang: f64, w0: f64, limit_force: bool, wall: Wall) -> (Vec<String>, Vec<f64>, Vec<f64>) {
    // wall_oblique.liggghts: sphere d 0.01, rho 2500, Y 4.8e10, nu 0.23 on a plane of Y 7e10, nu 0.3;
    // e 0.7, mu 0.3, dt 1e-7, 1 m/s at `ang` degrees from the normal, spin w0 about z
    let mats = vec![
        material("sphere", 4.8e10, 0.23, 2500.0),
        material("wall", 7e10, 0.30, 2500.0),
    ];
    let a = ang * std::f64::consts::PI / 180.0;
    let parts = [sphere(
        1,
        [0.0, 0.0051, 0.0],
        [a.sin(), -a.cos(), 0.0],
        [0.0, 0.0, w0],
        0.01,
        2500.0,
        0,
    )];
    let coeff = Interaction {
        restitution: 0.7,
        friction: 0.3,
        rolling_friction: 0.0,
    };
    let opt = ContactOptions {
        limit_force,
        ..Default::default()
    };
    let mut s = sim(1e-7, Vec3::ZERO, mats, coeff, &parts, vec![wall], opt);
    compare(tag, &mut s, &format!("oblique/{tag}.txt"), |s| {
        let p = &s.particles();
        vec![
            p.pos[0].x,
            p.pos[0].y,
            p.vel[0].x,
            p.vel[0].y,
            p.omega[0].z,
            p.force[0].x,
            p.force[0].y,
            p.torque[0].z,
        ]
    })
}

#[test]
fn sphere_on_a_two_triangle_mesh_wall() {
    // mesh_oblique.liggghts: the a30 case against plane.stl, the square |x|, |z| <= 0.05 at
    // y = 0 split along a diagonal (normal +y), instead of the primitive plane
    let mesh = talus_core::mesh::TriMesh {
        vertices: vec![
            Vec3::new(-0.05, 0.0, -0.05),
            Vec3::new(-0.05, 0.0, 0.05),
            Vec3::new(0.05, 0.0, 0.05),
            Vec3::new(0.05, 0.0, -0.05),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let wall = Wall::mesh(&mesh, talus_core::geometry::sphere_trimesh::CURVATURE, 1);
    let (cols, rel, _) = oblique_on("mesh_a30", 30.0, 0.0, false, wall);
    assert_all_below("mesh_a30", &cols, &rel, ROUNDOFF);
}

#[test]
fn sphere_on_an_edge_and_a_corner_of_a_box_mesh() {
    // edges/edges.liggghts: d 0.006, rho 2500, Y 4.8e10, nu 0.23 against box.stl (the cube
    // [0, 0.02]^3, triangles as primitives::cuboid) of Y 7e10, nu 0.3; e 0.7, mu 0.3, dt 1e-7
    let mats = vec![
        material("sphere", 4.8e10, 0.23, 2500.0),
        material("wall", 7e10, 0.30, 2500.0),
    ];
    let coeff = Interaction {
        restitution: 0.7,
        friction: 0.3,
        rolling_friction: 0.0,
    };
    let cube = talus_core::mesh::primitives::cuboid(0.02, 0.02, 0.02);
    for (tag, x0, v0, w0) in [
        ("edge", [0.0217, 0.0227, 0.01], [-0.5, -0.8, 0.3], [0.0, 0.0, 50.0]),
        (
            "corner",
            [0.0218, 0.0219, 0.0217],
            [-0.4, -0.7, -0.5],
            [20.0, 0.0, 100.0],
        ),
    ] {
        let wall = Wall::mesh(&cube, talus_core::geometry::sphere_trimesh::CURVATURE, 1);
        let parts = [sphere(1, x0, v0, w0, 0.006, 2500.0, 0)];
        let mut s = sim(
            1e-7,
            Vec3::ZERO,
            mats.clone(),
            coeff,
            &parts,
            vec![wall],
            ContactOptions::default(),
        );
        let (cols, rel, _) = compare(tag, &mut s, &format!("edges/{tag}.txt"), |s| {
            let p = &s.particles();
            let [x, v, w, f] = [p.pos[0], p.vel[0], p.omega[0], p.force[0]];
            vec![x.x, x.y, x.z, v.x, v.y, v.z, w.x, w.y, w.z, f.x, f.y, f.z]
        });
        assert_all_below(tag, &cols, &rel, ROUNDOFF);
    }
}

#[test]
fn sphere_plane_oblique_impacts() {
    for (tag, ang, w0) in [
        ("wall_a30", 30.0, 0.0),
        ("wall_a60", 60.0, 0.0),
        ("wall_a30_spin", 30.0, -300.0),
    ] {
        let (cols, rel, _) = oblique_wall(tag, ang, w0, false);
        assert_all_below(tag, &cols, &rel, ROUNDOFF);
    }
}

#[test]
fn epsd2_rolling_on_an_incline() {
    // wall_oblique.liggghts with gravity tilted 10 deg, dt 1e-6, starts touching at rest
    for (tag, mur) in [("wall_incline_epsd2", 0.05), ("wall_incline_noroll", 0.0)] {
        let mats = vec![
            material("sphere", 4.8e10, 0.23, 2500.0),
            material("wall", 7e10, 0.30, 2500.0),
        ];
        let parts = [sphere(1, [0.0, 0.005, 0.0], [0.0; 3], [0.0; 3], 0.01, 2500.0, 0)];
        let coeff = Interaction {
            restitution: 0.7,
            friction: 0.3,
            rolling_friction: mur,
        };
        let g = Vec3::new(0.17364817766693, -0.98480775301221, 0.0) * 9.81;
        let mut s = sim(
            1e-6,
            g,
            mats,
            coeff,
            &parts,
            vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
            Default::default(),
        );
        let (cols, rel, _) = compare(tag, &mut s, &format!("oblique/{tag}.txt"), |s| {
            let p = &s.particles();
            vec![
                p.pos[0].x,
                p.pos[0].y,
                p.vel[0].x,
                p.vel[0].y,
                p.omega[0].z,
                p.force[0].x,
                p.force[0].y,
                p.torque[0].z,
            ]
        });
        // vy, fy are round-off noise around zero here: compare the moving quantities
        for (k, c) in cols.iter().enumerate() {
            if c == "vy" || c == "fy" {
                continue;
            }
            assert!(rel[k] < ROUNDOFF, "{tag}: {c} differs by {:.3e} of its peak", rel[k]);
        }
    }
}

#[test]
fn limit_force_option_matches_its_reference_value() {
    // sphere-physics.md §13.2: 30 deg with `limitForce on` rebounds with vy = 0.621845573375879
    let mats = vec![
        material("sphere", 4.8e10, 0.23, 2500.0),
        material("wall", 7e10, 0.30, 2500.0),
    ];
    let a = 30f64.to_radians();
    let parts = [sphere(
        1,
        [0.0, 0.0051, 0.0],
        [a.sin(), -a.cos(), 0.0],
        [0.0; 3],
        0.01,
        2500.0,
        0,
    )];
    let coeff = Interaction {
        restitution: 0.7,
        friction: 0.3,
        rolling_friction: 0.0,
    };
    let opt = ContactOptions {
        limit_force: true,
        ..Default::default()
    };
    let mut s = sim(
        1e-7,
        Vec3::ZERO,
        mats,
        coeff,
        &parts,
        vec![Wall::plane(Vec3::ZERO, Vec3::Y, 1)],
        opt,
    );
    for _ in 0..3000 {
        s.step();
    }
    let vy = s.particles().vel[0].y;
    assert!((vy / 0.621845573375879 - 1.0).abs() < 1e-9, "vy {vy}");
}

#[test]
fn pair_oblique_spinning_impacts() {
    // pair_oblique.liggghts: unequal spheres, both free, 3-D spins, dt 1e-7
    for (tag, mur) in [("pair_obl", 0.0), ("pair_obl_epsd2", 0.05)] {
        let mats = vec![material("t1", 4.8e10, 0.23, 2500.0), material("t2", 7e10, 0.30, 7800.0)];
        let parts = [
            sphere(
                1,
                [0.003, 0.0127, 0.001],
                [0.2, -1.0, 0.1],
                [0.0, 30.0, 200.0],
                0.01,
                2500.0,
                0,
            ),
            sphere(2, [0.0; 3], [0.0; 3], [50.0, 0.0, -100.0], 0.016, 7800.0, 1),
        ];
        let coeff = Interaction {
            restitution: 0.7,
            friction: 0.3,
            rolling_friction: mur,
        };
        let mut s = sim(1e-7, Vec3::ZERO, mats, coeff, &parts, vec![], ContactOptions::default());
        let (header, _) = read_table(&format!("oblique/{tag}.txt"));
        assert_eq!(header.len(), 7); // t v1 w1 v2 w2 f1 t2: 18 numbers per row
                                     // the file's header names 6 vectors: compare all 18 numbers
        let (_, rows) = read_table(&format!("oblique/{tag}.txt"));
        let mut maxdiff = [0.0f64; 18];
        let mut peak = [0.0f64; 18];
        for row in &rows {
            let step = (row[0] / 1e-7).round() as u64;
            while s.step < step {
                s.step();
            }
            let p = &s.particles();
            let mine = [p.vel[0], p.omega[0], p.vel[1], p.omega[1], p.force[0], p.torque[1]];
            for k in 0..18 {
                let m = mine[k / 3][k % 3];
                maxdiff[k] = maxdiff[k].max((m - row[k + 1]).abs());
                peak[k] = peak[k].max(row[k + 1].abs());
            }
        }
        let worst = (0..18).map(|k| maxdiff[k] / peak[k]).fold(0.0, f64::max);
        println!(
            "{tag}: worst column differs by {worst:.2e} of its peak over {} rows",
            rows.len()
        );
        assert!(worst < ROUNDOFF, "{tag}: {worst:e}");
    }
}

#[test]
fn stale_pair_history_survives_separation_until_the_next_rebuild() {
    // stale.liggghts: a sphere bouncing on a fixed sphere while moving sideways, dt 1e-6.
    // vx = 0.04: one rebuild after setup (log: "Neighbor list builds = 1"), so most impacts
    // resume the previous shear; vx = 0.15: four rebuilds drop it in between (§5.2).
    // Our count includes the setup build.
    for (vx, tag, builds) in [(0.04, "vx0.04", 1), (0.15, "vx0.15", 4)] {
        let mats = vec![material("t1", 1e8, 0.3, 2500.0), material("t2", 1e8, 0.3, 2500.0)];
        let mut fixed = sphere(2, [0.0; 3], [0.0; 3], [0.0; 3], 0.02, 2500.0, 1);
        fixed.fixed = true;
        let parts = [
            sphere(1, [0.0, 0.0203, 0.0], [vx, 0.0, 0.0], [0.0; 3], 0.02, 2500.0, 0),
            fixed,
        ];
        let coeff = Interaction {
            restitution: 0.6,
            friction: 0.5,
            rolling_friction: 0.0,
        };
        let g = Vec3::new(0.0, -9.81, 0.0);
        let mut s = sim(1e-6, g, mats, coeff, &parts, vec![], ContactOptions::default());
        let (cols, rel, _) = compare(tag, &mut s, &format!("stale/stale_{tag}.txt"), |s| {
            let p = &s.particles();
            vec![
                p.pos[0].x,
                p.pos[0].y,
                p.vel[0].x,
                p.vel[0].y,
                p.omega[0].z,
                p.force[0].x,
                p.force[0].y,
            ]
        });
        assert_all_below(tag, &cols, &rel, ROUNDOFF);
        assert_eq!(
            s.counters().rebuilds,
            builds + 1,
            "{tag}: LIGGGHTS rebuilds the list {builds} time(s) after setup"
        );
    }
}
