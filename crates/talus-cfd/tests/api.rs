//! The C interface, called as a flow solver calls it (the `extern "C"` functions, from Rust
//! here and from C in `c_smoke`): a cube body's solid fraction on a hex mesh sums to its volume
//! to 1e-12; the loads of a uniform force density are that density times the body's volume
//! with no torque; loads that cancel gravity hold the body still over the DEM sub-steps, and
//! without them it falls as g t; bad arguments and bad inputs are status codes with a message,
//! never a crash.

#![allow(unsafe_code)] // the test calls the C functions as a C caller would

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use talus_cfd::ffi::*;

/// The scene: one cube of side 0.01 m (a mesh body), density 2000, dt = 1e-5, gravity −9.81 y.
fn scene(dir: &Path, extra: &str) -> PathBuf {
    let mut m = talus_core::mesh::primitives::cuboid(0.01, 0.01, 0.01);
    for v in &mut m.vertices {
        *v -= talus_core::Vec3::splat(0.005);
    }
    let tris: Vec<[talus_core::Vec3; 3]> = (0..m.triangles.len()).map(|t| m.corners(t)).collect();
    talus_io::stl::write_stl_binary(&dir.join("cube.stl"), &tris).unwrap();
    std::fs::write(dir.join("body.csv"), "id,x,y,z,qw,qx,qy,qz\n7,0.0213,0.0187,0.0201,0.9628445935334788,0.10029631182640406,0.2005926236528081,0.15044446773960607\n").unwrap();
    let text = format!(
        r#"
[simulation]
dt = 1e-5
end_time = 1.0
gravity = [0.0, -9.81, 0.0]
[materials.solid]
density = 2000.0
youngs_modulus = 1e7
poisson_ratio = 0.3
[interactions.default]
restitution = 0.5
friction = 0.3
[shapes.cube]
kind = "mesh"
file = "cube.stl"
[particles.body]
kind = "file"
file = "body.csv"
shape = "cube"
material = "solid"
{extra}"#
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The cube scene's material with one sphere of 5 mm radius at (0.0203, 0.0191, 0.0207) in place
/// of the cube.
fn sphere_scene(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(scene(dir, "")).unwrap().replace(
        "[shapes.cube]\nkind = \"mesh\"\nfile = \"cube.stl\"",
        "[shapes.cube]\nkind = \"sphere\"\ndiameter = 0.01",
    );
    std::fs::write(dir.join("body.csv"), "id,x,y,z\n3,0.0203,0.0191,0.0207\n").unwrap();
    let path = dir.join("sphere.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("talus-cfd-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An n³ hex mesh of [0, 0.04]³ in OpenFOAM's lists: points, face offsets and points, owner,
/// neighbour (internal faces first).
struct Lists {
    points: Vec<f64>,
    offsets: Vec<i32>,
    face_points: Vec<i32>,
    owner: Vec<i32>,
    neighbour: Vec<i32>,
    volume: f64,
}

fn hex(n: usize) -> Lists {
    let h = 0.04 / n as f64;
    let id = |i: usize, j: usize, k: usize| (i + (n + 1) * (j + (n + 1) * k)) as i32;
    let cell = |i: usize, j: usize, k: usize| (i + n * (j + n * k)) as i32;
    let mut points = Vec::new();
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                points.extend([i as f64 * h, j as f64 * h, k as f64 * h]);
            }
        }
    }
    let (mut internal, mut boundary) = (Vec::new(), Vec::new());
    let mut push = |mut f: Vec<i32>, l: usize, c: &dyn Fn(usize) -> i32| {
        if l == 0 {
            f.reverse();
            boundary.push((f, c(0)));
        } else if l == n {
            boundary.push((f, c(n - 1)));
        } else {
            internal.push((f, c(l - 1), c(l)));
        }
    };
    for a in 0..n {
        for b in 0..n {
            for l in 0..=n {
                // faces normal to x, y and z, counter-clockwise seen from +axis
                push(
                    vec![id(l, a, b), id(l, a + 1, b), id(l, a + 1, b + 1), id(l, a, b + 1)],
                    l,
                    &|x| cell(x, a, b),
                );
                push(
                    vec![id(a, l, b), id(a, l, b + 1), id(a + 1, l, b + 1), id(a + 1, l, b)],
                    l,
                    &|y| cell(a, y, b),
                );
                push(
                    vec![id(a, b, l), id(a + 1, b, l), id(a + 1, b + 1, l), id(a, b + 1, l)],
                    l,
                    &|z| cell(a, b, z),
                );
            }
        }
    }
    let mut m = Lists {
        points,
        offsets: vec![0],
        face_points: Vec::new(),
        owner: Vec::new(),
        neighbour: Vec::new(),
        volume: h * h * h,
    };
    for (f, o, nb) in internal {
        m.face_points.extend(f);
        m.offsets.push(m.face_points.len() as i32);
        m.owner.push(o);
        m.neighbour.push(nb);
    }
    for (f, o) in boundary {
        m.face_points.extend(f);
        m.offsets.push(m.face_points.len() as i32);
        m.owner.push(o);
    }
    m
}

fn last_error() -> String {
    let mut buf = vec![0 as std::ffi::c_char; 4096];
    let n = unsafe { talus_cfd_last_error(buf.as_mut_ptr(), buf.len()) };
    let bytes: Vec<u8> = buf[..n.min(4095)].iter().map(|&c| c as u8).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

fn create(path: &Path) -> *mut TalusCfd {
    let c = CString::new(path.to_str().unwrap()).unwrap();
    unsafe { talus_cfd_create(c.as_ptr()) }
}

fn set_mesh(h: *mut TalusCfd, m: &Lists) -> i32 {
    unsafe {
        talus_cfd_set_mesh(
            h,
            (m.points.len() / 3) as i32,
            m.points.as_ptr(),
            m.owner.len() as i32,
            m.offsets.as_ptr(),
            m.face_points.as_ptr(),
            m.owner.as_ptr(),
            m.neighbour.len() as i32,
            m.neighbour.as_ptr(),
        )
    }
}

/// λ per cell after the last `begin_step`.
fn lambda_of(h: *mut TalusCfd, n_cells: usize) -> Vec<f64> {
    let mut lambda = vec![0.0; n_cells];
    assert_eq!(
        unsafe { talus_cfd_fill_lambda(h, n_cells as i32, lambda.as_mut_ptr()) },
        TALUS_CFD_OK
    );
    lambda
}

/// The bodies' λ-weighted velocity per cell (3 values each).
fn body_velocity_of(h: *mut TalusCfd, n_cells: usize) -> Vec<f64> {
    let mut ub = vec![0.0; 3 * n_cells];
    assert_eq!(
        unsafe { talus_cfd_body_velocity(h, n_cells as i32, ub.as_mut_ptr()) },
        TALUS_CFD_OK
    );
    ub
}

fn states(h: *mut TalusCfd) -> (Vec<i64>, Vec<f64>, Vec<f64>) {
    let mut ids = vec![0i64; 1];
    let (mut x, mut v, mut w) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
    let s = unsafe { talus_cfd_body_states(h, 1, ids.as_mut_ptr(), x.as_mut_ptr(), v.as_mut_ptr(), w.as_mut_ptr()) };
    assert_eq!(s, TALUS_CFD_OK, "{}", last_error());
    (ids, x, v)
}

#[test]
fn a_cube_on_a_hex_mesh_its_solid_fraction_loads_and_sub_steps() {
    assert_eq!(talus_cfd_abi_version(), TALUS_CFD_ABI_VERSION);
    let d = tmp("cube");
    let h = create(&scene(&d, ""));
    assert!(!h.is_null(), "{}", last_error());
    assert_eq!(unsafe { talus_cfd_body_count(h) }, 1);
    let m = hex(16);
    let n_cells = 16 * 16 * 16;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK, "{}", last_error());
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK, "{}", last_error());
    let n = unsafe { talus_cfd_overlap_count(h) };
    assert!(n > 8, "the cube covers cells: {n}");
    let nu = n as usize;
    let (mut cells, mut bodies) = (vec![0i32; nu], vec![0i32; nu]);
    let (mut lambda, mut vol, mut cen) = (vec![0.0; nu], vec![0.0; nu], vec![0.0; 3 * nu]);
    let s = unsafe {
        talus_cfd_overlap_view(
            h,
            n,
            cells.as_mut_ptr(),
            bodies.as_mut_ptr(),
            lambda.as_mut_ptr(),
            vol.as_mut_ptr(),
            cen.as_mut_ptr(),
        )
    };
    assert_eq!(s, TALUS_CFD_OK, "{}", last_error());
    // Σ λ V_c = Σ solid volume = the cube's volume (1e-6 m³ to the file's float32 rounding)
    let (mut v_body, mut m_body) = (0.0, 0.0);
    assert_eq!(
        unsafe { talus_cfd_body_volumes(h, 1, &mut v_body, &mut m_body) },
        TALUS_CFD_OK
    );
    assert!((v_body / 1e-6 - 1.0).abs() < 1e-6 && (m_body / (2000.0 * v_body) - 1.0).abs() < 1e-12);
    let total: f64 = vol.iter().sum();
    assert!(
        (total / v_body - 1.0).abs() < 1e-12,
        "solid volume {total:e} of {v_body:e}"
    );
    let by_lambda: f64 = lambda.iter().map(|l| l * m.volume).sum();
    assert!((by_lambda / v_body - 1.0).abs() < 1e-12, "Σ λ V = {by_lambda:e}");
    assert!(lambda.iter().all(|&l| l > 0.0 && l <= 1.0 + 1e-12) && bodies.iter().all(|&b| b == 0));
    assert!(
        lambda.iter().any(|&l| l > 1.0 - 1e-12),
        "some cells lie wholly inside the cube"
    );
    // the solid's centroid is the cube's centre
    let c: Vec<f64> = (0..3)
        .map(|k| (0..nu).map(|i| cen[3 * i + k] * vol[i]).sum::<f64>() / total)
        .collect();
    let (_, x0, _) = states(h);
    for k in 0..3 {
        assert!(
            (c[k] - x0[k]).abs() < 1e-14,
            "solid centroid {c:?} against the centre {x0:?}"
        );
    }
    let mut field = vec![0.0; n_cells];
    assert_eq!(
        unsafe { talus_cfd_fill_lambda(h, n_cells as i32, field.as_mut_ptr()) },
        TALUS_CFD_OK
    );
    assert!((field.iter().sum::<f64>() * m.volume / v_body - 1.0).abs() < 1e-12);
    // a uniform force density: the force is density × volume, the torque about the centre 0
    let f: Vec<f64> = (0..n_cells).flat_map(|_| [1.0, -2.0, 3.0]).collect();
    let mut loads = vec![0.0; 6];
    let s = unsafe { talus_cfd_partial_loads(h, n_cells as i32, f.as_ptr(), 1, loads.as_mut_ptr()) };
    assert_eq!(s, TALUS_CFD_OK, "{}", last_error());
    for (k, want) in [v_body, -2.0 * v_body, 3.0 * v_body].into_iter().enumerate() {
        assert!((loads[k] - want).abs() < 1e-18, "force {loads:?}");
        assert!(loads[3 + k].abs() < 1e-20, "torque {loads:?}");
    }
    // loads that cancel gravity: the body stays where it is over 100 sub-steps
    let weight = m_body * 9.81;
    let hold = [0.0, weight, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        unsafe { talus_cfd_set_loads(h, 1, hold.as_ptr()) },
        TALUS_CFD_OK,
        "{}",
        last_error()
    );
    let sum0 = unsafe { talus_cfd_checksum(h) };
    assert_eq!(unsafe { talus_cfd_advance(h, 1e-3) }, TALUS_CFD_OK, "{}", last_error());
    let (ids, x1, v1) = states(h);
    assert_eq!(ids, vec![7]);
    assert!(v1.iter().all(|v| v.abs() < 1e-15), "held: {v1:?}");
    assert!((0..3).all(|k| (x1[k] - x0[k]).abs() < 1e-15), "held: {x1:?}");
    assert_ne!(unsafe { talus_cfd_checksum(h) }, sum0, "the step is in the checksum");
    // released: it falls as g t
    let free = [0.0; 6];
    assert_eq!(unsafe { talus_cfd_set_loads(h, 1, free.as_ptr()) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_advance(h, 2e-3) }, TALUS_CFD_OK);
    let (_, _, v2) = states(h);
    assert!((v2[1] + 9.81 * 2e-3).abs() < 1e-12, "falls: {v2:?}");
    unsafe { talus_cfd_destroy(h) };
}

#[test]
fn two_runs_of_one_scene_have_one_checksum() {
    let d = tmp("twice");
    let path = scene(&d, "");
    let (a, b) = (create(&path), create(&path));
    for h in [a, b] {
        assert_eq!(unsafe { talus_cfd_advance(h, 5e-4) }, TALUS_CFD_OK, "{}", last_error());
    }
    assert_eq!(unsafe { talus_cfd_checksum(a) }, unsafe { talus_cfd_checksum(b) });
    unsafe {
        talus_cfd_destroy(a);
        talus_cfd_destroy(b);
    }
}

#[test]
fn bad_arguments_and_inputs_are_status_codes_with_a_message() {
    let d = tmp("bad");
    // no handle
    assert!(unsafe { talus_cfd_create(null()) }.is_null());
    assert!(last_error().contains("null"), "{}", last_error());
    assert!(create(&d.join("missing.toml")).is_null());
    assert!(last_error().contains("missing.toml"), "{}", last_error());
    assert_eq!(unsafe { talus_cfd_begin_step(null_mut()) }, TALUS_CFD_BAD_ARGUMENT);
    assert_eq!(unsafe { talus_cfd_overlap_count(null()) }, -1);
    assert_eq!(unsafe { talus_cfd_body_count(null()) }, -1);
    assert_eq!(unsafe { talus_cfd_checksum(null()) }, 0);
    unsafe { talus_cfd_destroy(null_mut()) };
    // a scene with streams is refused, saying why
    let streams = scene(
        &d,
        "[shapes.ball]\nkind = \"sphere\"\ndiameter = 0.002\n[particles.pour]\nkind = \"stream\"\ninlet = { box = { min = [0.05, 0.05, 0.05], max = [0.06, 0.06, 0.06] } }\nrate = 100.0\nshape = \"ball\"\nmaterial = \"solid\"\n",
    );
    assert!(create(&streams).is_null());
    assert!(last_error().contains("stream"), "{}", last_error());
    let h = create(&scene(&d, ""));
    assert!(!h.is_null());
    // before a mesh
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_ERROR);
    assert!(last_error().contains("set_mesh"), "{}", last_error());
    // broken meshes
    let mut m = hex(4);
    m.face_points[5] = 10_000;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_ERROR);
    assert!(last_error().contains("10000"), "{}", last_error());
    let mut m = hex(4);
    m.owner[3] = -2;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_ERROR);
    assert!(last_error().contains("negative"), "{}", last_error());
    let mut m = hex(4);
    m.points[7] = f64::NAN;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_ERROR);
    let m = hex(4);
    let s = unsafe {
        talus_cfd_set_mesh(
            h,
            -1,
            m.points.as_ptr(),
            1,
            m.offsets.as_ptr(),
            m.face_points.as_ptr(),
            m.owner.as_ptr(),
            0,
            null(),
        )
    };
    assert_eq!(s, TALUS_CFD_BAD_ARGUMENT);
    let s = unsafe { talus_cfd_set_mesh(h, 10, null(), 0, m.offsets.as_ptr(), null(), null(), 0, null()) };
    assert_eq!(s, TALUS_CFD_BAD_ARGUMENT);
    assert!(last_error().contains("points is null"), "{}", last_error());
    // wrong sizes
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK);
    let mut out = vec![0.0; 10];
    assert_eq!(
        unsafe { talus_cfd_fill_lambda(h, 10, out.as_mut_ptr()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert!(last_error().contains("64 cells"), "{}", last_error());
    let loads = [0.0; 6];
    assert_eq!(
        unsafe { talus_cfd_set_loads(h, 2, loads.as_ptr()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    let nan = [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        unsafe { talus_cfd_set_loads(h, 1, nan.as_ptr()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    // a flow step that is not a whole number of DEM steps, or not positive
    for dt in [1.5e-5, 0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(unsafe { talus_cfd_advance(h, dt) }, TALUS_CFD_ERROR, "dt {dt}");
        assert!(last_error().contains("whole multiple"), "{}", last_error());
    }
    // a short buffer gets the start of the message and its full length
    let mut small = [1 as std::ffi::c_char; 8];
    let full = unsafe { talus_cfd_last_error(small.as_mut_ptr(), small.len()) };
    assert!(full > 8 && small[7] == 0);
    unsafe { talus_cfd_destroy(h) };
}

/// `tests/c/smoke.c` compiled with the system's C compiler (the one cargo links with) against
/// the header and the shared library, and run on the cube scene.
#[test]
fn a_c_program_drives_the_interface_through_the_header_and_the_shared_library() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // the cdylib beside this test's binary (target/<profile>/deps)
    let deps = std::env::current_exe().unwrap().parent().unwrap().to_path_buf();
    let lib = deps.join("libtalus_cfd.so");
    assert!(lib.is_file(), "no shared library at {}", lib.display());
    let d = tmp("c");
    let exe = d.join("smoke");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = std::process::Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(root.join("include"))
        .arg(root.join("tests/c/smoke.c"))
        .arg("-o")
        .arg(&exe)
        .arg(format!("-L{}", deps.display()))
        .args(["-ltalus_cfd", "-lm"])
        .arg(format!("-Wl,-rpath,{}", deps.display()))
        .output()
        .unwrap_or_else(|e| panic!("{cc}: {e} (a C compiler is needed: the one that links Rust)"));
    assert!(
        o.status.success(),
        "compiling smoke.c: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // this build's library, not another one a search path holds (target/<profile> may have an
    // older one from `cargo build`)
    let o = std::process::Command::new(&exe)
        .arg(scene(&d, ""))
        .env("LD_LIBRARY_PATH", &deps)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.starts_with("ok "),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A sphere stands in λ for the volume-matched icosphere of 1280 faces
/// (`coupling::sphere_polytope`): Σ λ V is the sphere's volume to 1e-12, and each cell's λ is
/// within 5e-3 of that of a 20 480-face stand-in (five subdivisions), on a mesh of 8 cells per
/// diameter.
#[test]
fn a_sphere_is_projected_through_its_volume_matched_polytope() {
    let d = tmp("sphere");
    let h = create(&sphere_scene(&d));
    assert!(!h.is_null(), "{}", last_error());
    let m = hex(32); // h = 1.25 mm: 8 cells per diameter
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK, "{}", last_error());
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK, "{}", last_error());
    let n_cells = 32 * 32 * 32;
    let lambda = lambda_of(h, n_cells);
    let (mut v, mut mass) = (0.0, 0.0);
    assert_eq!(unsafe { talus_cfd_body_volumes(h, 1, &mut v, &mut mass) }, TALUS_CFD_OK);
    let v_sphere = 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
    assert!((v / v_sphere - 1.0).abs() < 1e-15 && (mass / (2000.0 * v) - 1.0).abs() < 1e-12);
    let total: f64 = lambda.iter().sum::<f64>() * m.volume;
    assert!(
        (total / v_sphere - 1.0).abs() < 1e-12,
        "Σ λ V = {total:e} of {v_sphere:e}"
    );
    // against a finer stand-in, through the core directly
    let fine = {
        let unit = talus_core::mesh::primitives::icosphere(5, 1.0);
        let vu = talus_core::mesh::mass::mass_properties(&unit).volume;
        let f = 0.005 * (4.0 / 3.0 * std::f64::consts::PI / vu).cbrt();
        let scaled = talus_core::mesh::TriMesh {
            vertices: unit.vertices.iter().map(|x| *x * f).collect(),
            triangles: unit.triangles,
        };
        talus_core::geometry::convex::ConvexPolyhedron::from_mesh(&scaled).unwrap()
    };
    let pts: Vec<talus_core::Vec3> = m
        .points
        .chunks(3)
        .map(|c| talus_core::Vec3::new(c[0], c[1], c[2]))
        .collect();
    let faces: Vec<Vec<u32>> = m
        .offsets
        .windows(2)
        .map(|w| {
            m.face_points[w[0] as usize..w[1] as usize]
                .iter()
                .map(|&x| x as u32)
                .collect()
        })
        .collect();
    let poly = talus_core::fv::PolyMesh::new(
        pts,
        faces,
        m.owner.iter().map(|&x| x as u32).collect(),
        m.neighbour.iter().map(|&x| x as u32).collect(),
    )
    .unwrap();
    let x = talus_core::Vec3::new(0.0203, 0.0191, 0.0207);
    let mut scratch = Default::default();
    let reference = poly
        .solid_fractions(&fine, (talus_core::Quat::IDENTITY, x), 0..n_cells as u32, &mut scratch)
        .unwrap();
    let mut want = vec![0.0; n_cells];
    for f in reference {
        want[f.cell as usize] = f.lambda;
    }
    let worst = lambda.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    println!("sphere: largest λ difference against the 20 480-face stand-in {worst:.2e}");
    assert!(worst < 5e-3, "λ of the 1280-face stand-in off by {worst:e}");
    unsafe { talus_cfd_destroy(h) };
}

/// The rigid velocity of a moving, spinning cube in the cells it covers, and the direct-forcing
/// update: in a cell inside the cube U_b = v + ω × (x_c − x); over all cells Σ f V_c =
/// V v / dt from a fluid at rest (the spin's share sums to zero about the centre of mass).
#[test]
fn the_body_velocity_field_and_the_forcing_update() {
    let d = tmp("forcing");
    let path = scene(&d, "");
    std::fs::write(
        d.join("body.csv"),
        "id,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz\n7,0.0213,0.0187,0.0201,0.1,-0.05,0.02,1.0,-2.0,5.0,0.9628445935334788,0.10029631182640406,0.2005926236528081,0.15044446773960607\n",
    )
    .unwrap();
    let h = create(&path);
    assert!(!h.is_null(), "{}", last_error());
    let m = hex(16);
    let n_cells = 16 * 16 * 16;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK);
    let (_, x, v) = states(h);
    let (mut ids, mut xx, mut vv, mut w) = (vec![0i64], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
    assert_eq!(
        unsafe { talus_cfd_body_states(h, 1, ids.as_mut_ptr(), xx.as_mut_ptr(), vv.as_mut_ptr(), w.as_mut_ptr()) },
        TALUS_CFD_OK
    );
    let ub = body_velocity_of(h, n_cells);
    let lambda = lambda_of(h, n_cells);
    // a cell wholly inside: its centre's rigid velocity
    let h_cell = 0.04 / 16.0;
    let c = (0..n_cells).find(|&c| lambda[c] == 1.0).expect("a covered cell");
    let (i, j, k) = (c % 16, (c / 16) % 16, c / 256);
    let centre = [
        (i as f64 + 0.5) * h_cell,
        (j as f64 + 0.5) * h_cell,
        (k as f64 + 0.5) * h_cell,
    ];
    let r = [centre[0] - x[0], centre[1] - x[1], centre[2] - x[2]];
    let want = [
        v[0] + w[1] * r[2] - w[2] * r[1],
        v[1] + w[2] * r[0] - w[0] * r[2],
        v[2] + w[0] * r[1] - w[1] * r[0],
    ];
    for a in 0..3 {
        assert!(
            (ub[3 * c + a] - want[a]).abs() < 1e-14,
            "cell {c}: {:?} against {want:?}",
            &ub[3 * c..3 * c + 3]
        );
    }
    // the forcing from a fluid at rest over one step
    let (u, mut f) = (vec![0.0; 3 * n_cells], vec![0.0; 3 * n_cells]);
    let dt = 1e-3;
    assert_eq!(
        unsafe { talus_cfd_update_forcing(h, n_cells as i32, u.as_ptr(), f.as_mut_ptr(), 1.0, dt) },
        TALUS_CFD_OK
    );
    let (mut vb, mut mb) = (0.0, 0.0);
    assert_eq!(unsafe { talus_cfd_body_volumes(h, 1, &mut vb, &mut mb) }, TALUS_CFD_OK);
    for a in 0..3 {
        let total: f64 = (0..n_cells).map(|c| f[3 * c + a] * m.volume).sum();
        assert!(
            (total - vb * v[a] / dt).abs() < 1e-12 * vb * 0.1 / dt,
            "axis {a}: {total:e} against {:e}",
            vb * v[a] / dt
        );
    }
    // bad sizes and steps
    assert_eq!(
        unsafe { talus_cfd_update_forcing(h, 5, u.as_ptr(), f.as_mut_ptr(), 1.0, dt) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_update_forcing(h, n_cells as i32, u.as_ptr(), f.as_mut_ptr(), 1.0, 0.0) },
        TALUS_CFD_BAD_ARGUMENT
    );
    unsafe { talus_cfd_destroy(h) };
}

/// The trial velocity of the body equation: with a load that cancels gravity the target is the
/// body's own velocity; with none, v + g dt; a torque turns the spin by I⁻¹ T dt in the world
/// frame (the cube's inertia is isotropic: T dt / I). `advance` clears the targets; the gravity
/// is the scene's.
#[test]
fn the_trial_velocity_follows_the_load_and_advance_clears_it() {
    let d = tmp("trial");
    let path = scene(&d, "");
    let h = create(&path);
    assert!(!h.is_null(), "{}", last_error());
    assert_eq!(set_mesh(h, &hex(8)), TALUS_CFD_OK);
    let mut g = [0.0; 3];
    assert_eq!(unsafe { talus_cfd_gravity(h, g.as_mut_ptr()) }, TALUS_CFD_OK);
    assert_eq!(g, [0.0, -9.81, 0.0]);
    let (mut vb, mut mb) = (0.0, 0.0);
    assert_eq!(unsafe { talus_cfd_body_volumes(h, 1, &mut vb, &mut mb) }, TALUS_CFD_OK);
    let dt = 2e-3;
    let trial = |loads: [f64; 6]| {
        let mut change = f64::NAN;
        assert_eq!(
            unsafe { talus_cfd_set_trial(h, 1, loads.as_ptr(), dt, &mut change) },
            TALUS_CFD_OK,
            "{}",
            last_error()
        );
        let (mut v, mut w) = ([0.0; 3], [0.0; 3]);
        assert_eq!(
            unsafe { talus_cfd_trial_states(h, 1, v.as_mut_ptr(), w.as_mut_ptr()) },
            TALUS_CFD_OK
        );
        (v, w, change)
    };
    // weight held: no change
    let (v, w, _) = trial([0.0, 9.81 * mb, 0.0, 0.0, 0.0, 0.0]);
    assert!(v.iter().chain(&w).all(|x| x.abs() < 1e-15), "{v:?} {w:?}");
    // free: g dt
    let (v, _, change) = trial([0.0; 6]);
    assert!((v[1] + 9.81 * dt).abs() < 1e-15 && v[0] == 0.0 && v[2] == 0.0, "{v:?}");
    assert!((change - 9.81 * dt).abs() < 1e-15, "{change}");
    // a torque about z: I = m a² / 6 for a cube of side a = 0.01 (to the STL's float32 corners)
    let i = mb * 0.01f64.powi(2) / 6.0;
    let (_, w, _) = trial([0.0, 9.81 * mb, 0.0, 0.0, 0.0, 1e-6]);
    assert!((w[2] - 1e-6 * dt / i).abs() < 1e-6 * w[2].abs(), "{w:?}");
    assert!(w[0].abs() + w[1].abs() < 1e-12 * w[2].abs(), "{w:?}");
    // the forcing aims at the trial velocity
    assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK);
    let n_cells = 8 * 8 * 8;
    let _ = trial([0.0; 6]);
    let ub = body_velocity_of(h, n_cells);
    lambda_of(h, n_cells);
    let vol = 0.04f64.powi(3) / n_cells as f64;
    let momentum: f64 = (0..n_cells).map(|c| ub[3 * c + 1] * vol).sum();
    assert!(
        (momentum - vb * -9.81 * dt).abs() < 1e-12 * vb * 9.81 * dt,
        "{momentum:e}"
    );
    // advance clears it: the targets are the body's own velocity again
    let hold = [0.0, 9.81 * mb, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(unsafe { talus_cfd_set_loads(h, 1, hold.as_ptr()) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_advance(h, dt) }, TALUS_CFD_OK);
    let (mut v, mut w) = ([1.0; 3], [1.0; 3]);
    assert_eq!(
        unsafe { talus_cfd_trial_states(h, 1, v.as_mut_ptr(), w.as_mut_ptr()) },
        TALUS_CFD_OK
    );
    assert!(v.iter().chain(&w).all(|x| x.abs() < 1e-15), "{v:?} {w:?}");
    // bad arguments
    let bad = [f64::NAN; 6];
    assert_eq!(
        unsafe { talus_cfd_set_trial(h, 1, bad.as_ptr(), dt, null_mut()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_set_trial(h, 2, hold.as_ptr(), dt, null_mut()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_set_trial(h, 1, hold.as_ptr(), -1.0, null_mut()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_gravity(null(), g.as_mut_ptr()) },
        TALUS_CFD_BAD_ARGUMENT
    );
    unsafe { talus_cfd_destroy(h) };
}

/// The forcing offset: the cube (its faces all 5 mm from its centre) projected inflated by δ
/// has Σ λ V = (a + 2δ)³; 0 puts it back; the bodies' volume stays the true one; a negative or
/// non-finite offset is refused.
#[test]
fn the_forcing_offset_inflates_the_projected_bodies() {
    let d = tmp("offset");
    let path = scene(&d, "");
    let h = create(&path);
    assert!(!h.is_null(), "{}", last_error());
    let m = hex(16);
    let n_cells = 16 * 16 * 16;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK);
    let sum = || {
        assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK);
        let lambda = lambda_of(h, n_cells);
        lambda.iter().sum::<f64>() * m.volume
    };
    let (mut vb, mut mb) = (0.0, 0.0);
    assert_eq!(unsafe { talus_cfd_body_volumes(h, 1, &mut vb, &mut mb) }, TALUS_CFD_OK);
    let plain = sum();
    assert!((plain - vb).abs() < 1e-12 * vb, "{plain} {vb}");
    let delta = 4e-4;
    assert_eq!(unsafe { talus_cfd_set_forcing_offset(h, delta) }, TALUS_CFD_OK);
    let a = vb.cbrt();
    let inflated = sum();
    let want = (a + 2.0 * delta).powi(3);
    assert!((inflated - want).abs() < 1e-9 * want, "{inflated} against {want}");
    let (mut vb2, mut mb2) = (0.0, 0.0);
    assert_eq!(
        unsafe { talus_cfd_body_volumes(h, 1, &mut vb2, &mut mb2) },
        TALUS_CFD_OK
    );
    assert_eq!((vb2, mb2), (vb, mb));
    assert_eq!(unsafe { talus_cfd_set_forcing_offset(h, 0.0) }, TALUS_CFD_OK);
    assert!((sum() - plain).abs() < 1e-15 * plain);
    for bad in [-1e-4, f64::NAN, f64::INFINITY] {
        assert_eq!(unsafe { talus_cfd_set_forcing_offset(h, bad) }, TALUS_CFD_BAD_ARGUMENT);
    }
    unsafe { talus_cfd_destroy(h) };
}

/// Cost of λ through the interface (a benchmark, not a timed test): one sphere of 8 cells'
/// diameter (its 1280-face polytope) on a 63³ hex mesh (250 047 cells), `talus_cfd_begin_step`
/// then `talus_cfd_fill_lambda`, the fastest of 20 calls.
#[test]
#[ignore = "benchmark: cargo test --release -p talus-cfd --test api lambda_cost -- --ignored --nocapture"]
fn lambda_cost() {
    let d = tmp("lambda-cost");
    let path = scene(&d, "");
    let h_cell = 0.04 / 63.0;
    std::fs::write(d.join("ball.csv"), "id,x,y,z\n1,0.0201,0.0199,0.0202\n").unwrap();
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "[particles.body]\nkind = \"file\"\nfile = \"body.csv\"\nshape = \"cube\"",
        &format!(
            "[shapes.ball]\nkind = \"sphere\"\ndiameter = {}\n[particles.body]\nkind = \"file\"\nfile = \"ball.csv\"\nshape = \"ball\"",
            8.0 * h_cell
        ),
    );
    std::fs::write(&path, text).unwrap();
    let h = create(&path);
    assert!(!h.is_null(), "{}", last_error());
    let m = hex(63);
    let n_cells = 63 * 63 * 63;
    assert_eq!(set_mesh(h, &m), TALUS_CFD_OK);
    let mut lambda = vec![0.0; n_cells];
    let mut best = f64::INFINITY;
    for _ in 0..20 {
        let t = std::time::Instant::now();
        assert_eq!(unsafe { talus_cfd_begin_step(h) }, TALUS_CFD_OK);
        assert_eq!(
            unsafe { talus_cfd_fill_lambda(h, n_cells as i32, lambda.as_mut_ptr()) },
            TALUS_CFD_OK
        );
        best = best.min(t.elapsed().as_secs_f64());
    }
    let covered = lambda.iter().filter(|&&l| l > 0.0).count();
    let cut = lambda.iter().filter(|&&l| l > 0.0 && l < 1.0).count();
    println!(
        "{n_cells} cells, {covered} covered ({cut} cut): {:.2} ms per begin_step + fill_lambda",
        best * 1e3
    );
    unsafe { talus_cfd_destroy(h) };
}

/// The DEM's own output: `open_output`, a snapshot, `finish` write a Talus run directory
/// (stats.csv, vtk/ with the body's surface, final.csv with its row); a directory whose files a
/// run would overwrite is refused and left alone; without `open_output`, snapshot and finish are errors.
#[test]
fn the_coupled_run_writes_a_talus_run_directory() {
    let d = tmp("output");
    let path = scene(&d, "");
    let h = create(&path);
    assert!(!h.is_null(), "{}", last_error());
    assert_eq!(unsafe { talus_cfd_snapshot(h) }, TALUS_CFD_ERROR);
    assert_eq!(unsafe { talus_cfd_finish(h) }, TALUS_CFD_ERROR);
    let out = d.join("talus");
    let c = CString::new(out.to_str().unwrap()).unwrap();
    assert_eq!(
        unsafe { talus_cfd_open_output(h, c.as_ptr()) },
        TALUS_CFD_OK,
        "{}",
        last_error()
    );
    assert_eq!(unsafe { talus_cfd_snapshot(h) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_advance(h, 1e-3) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_snapshot(h) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_finish(h) }, TALUS_CFD_OK, "{}", last_error());
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    assert_eq!(fin.lines().count(), 2, "{fin}");
    assert!(fin.lines().nth(1).unwrap().starts_with("7,cube,"), "{fin}");
    let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    assert_eq!(stats.lines().count(), 3, "{stats}");
    assert!(out.join("vtk/bodies_000001.vtp").is_file());
    // a folder holding someone else's file of a run's name
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("stats.csv"), "mine").unwrap();
    let c = CString::new(other.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { talus_cfd_open_output(h, c.as_ptr()) }, TALUS_CFD_ERROR);
    assert!(last_error().contains("not a Talus run directory"), "{}", last_error());
    assert_eq!(std::fs::read_to_string(other.join("stats.csv")).unwrap(), "mine");
    assert_eq!(unsafe { talus_cfd_open_output(h, null()) }, TALUS_CFD_BAD_ARGUMENT);
    unsafe { talus_cfd_destroy(h) };
}

/// `talus_cfd_inside` and `talus_cfd_ray_entry` see the bodies' true surfaces: the rotated cube
/// (its entry points lie on its surface, found again by bisection on `inside`) and a sphere
/// (the entry distance in closed form), a ray that misses, one from inside; bad arguments are
/// refused with a message.
#[test]
fn the_true_surfaces_for_the_sharp_forcing() {
    let d = tmp("surface");
    let h = create(&scene(&d, ""));
    assert!(!h.is_null(), "{}", last_error());
    let c = [0.0213, 0.0187, 0.0201];
    let inside = |p: [f64; 3]| {
        let mut b = 7;
        assert_eq!(
            unsafe { talus_cfd_inside(h, 1, p.as_ptr(), &mut b) },
            TALUS_CFD_OK,
            "{}",
            last_error()
        );
        b
    };
    let entry = |o: [f64; 3], e: [f64; 3], max_t: f64| {
        let (mut t, mut b) = (0.0, 7);
        let s = unsafe { talus_cfd_ray_entry(h, 1, o.as_ptr(), e.as_ptr(), max_t, &mut t, &mut b) };
        assert_eq!(s, TALUS_CFD_OK, "{}", last_error());
        (t, b)
    };
    assert_eq!(inside(c), 0);
    assert_eq!(inside([c[0] + 0.009, c[1], c[2]]), -1); // beyond the half-diagonal
    assert_eq!(inside([c[0] + 0.004, c[1], c[2]]), 0); // within the inradius
                                                       // rays from points around the cube towards its centre (off by a little) enter it where
                                                       // `inside` changes
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for _ in 0..200 {
        let o = [c[0] + 0.03 * next(), c[1] + 0.03 * next(), c[2] + 0.03 * next()];
        if inside(o) == 0 {
            assert_eq!(entry(o, [1.0, 0.0, 0.0], 1.0), (0.0, 0));
            continue;
        }
        let aim = [
            c[0] + 0.004 * next() - o[0],
            c[1] + 0.004 * next() - o[1],
            c[2] + 0.004 * next() - o[2],
        ];
        let l = (aim[0] * aim[0] + aim[1] * aim[1] + aim[2] * aim[2]).sqrt();
        let e = [aim[0] / l, aim[1] / l, aim[2] / l];
        let (t, b) = entry(o, e, 1.0);
        assert_eq!(b, 0);
        let at = |s: f64| [o[0] + s * e[0], o[1] + s * e[1], o[2] + s * e[2]];
        let (mut lo, mut hi) = (0.0, l);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if inside(at(mid)) == 0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        assert!((t - hi).abs() < 1e-12, "entry {t} against bisection {hi}");
        // not reached within a shorter distance; away from the body it misses
        assert_eq!(entry(o, e, 0.99 * t), (0.99 * t, -1));
        assert_eq!(entry(o, [-e[0], -e[1], -e[2]], 1.0), (1.0, -1));
    }
    // bad arguments
    let (mut t, mut b) = (0.0, 0);
    let o = [0.0, 0.0, 0.0];
    for (e, max_t) in [
        ([2.0, 0.0, 0.0], 1.0),
        ([f64::NAN, 0.0, 0.0], 1.0),
        ([1.0, 0.0, 0.0], -1.0),
        ([1.0, 0.0, 0.0], f64::INFINITY),
    ] {
        let s = unsafe { talus_cfd_ray_entry(h, 1, o.as_ptr(), e.as_ptr(), max_t, &mut t, &mut b) };
        assert_eq!(s, TALUS_CFD_BAD_ARGUMENT);
        assert!(!last_error().is_empty());
    }
    assert_eq!(
        unsafe { talus_cfd_ray_entry(h, 1, null(), o.as_ptr(), 1.0, &mut t, &mut b) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_inside(h, 1, null(), &mut b) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_inside(h, -1, o.as_ptr(), &mut b) },
        TALUS_CFD_BAD_ARGUMENT
    );
    let nan = [f64::NAN, 0.0, 0.0];
    assert_eq!(
        unsafe { talus_cfd_inside(h, 1, nan.as_ptr(), &mut b) },
        TALUS_CFD_BAD_ARGUMENT
    );
    assert_eq!(
        unsafe { talus_cfd_inside(null(), 1, o.as_ptr(), &mut b) },
        TALUS_CFD_BAD_ARGUMENT
    );
    unsafe { talus_cfd_destroy(h) };

    // a sphere of radius 5 mm: the entry distance in closed form
    let h = create(&sphere_scene(&d));
    assert!(!h.is_null(), "{}", last_error());
    let o = [0.0203 - 0.02, 0.0191 + 0.003, 0.0207];
    let (mut t, mut b) = (0.0, 7);
    let e = [1.0, 0.0, 0.0];
    assert_eq!(
        unsafe { talus_cfd_ray_entry(h, 1, o.as_ptr(), e.as_ptr(), 1.0, &mut t, &mut b) },
        TALUS_CFD_OK
    );
    let want = 0.02 - (0.005f64 * 0.005 - 0.003 * 0.003).sqrt();
    assert_eq!(b, 0);
    assert!((t - want).abs() < 1e-15, "{t} against {want}");
    let inner = [0.0203 + 0.004, 0.0191, 0.0207];
    assert_eq!(unsafe { talus_cfd_inside(h, 1, inner.as_ptr(), &mut b) }, TALUS_CFD_OK);
    assert_eq!(b, 0);
    unsafe { talus_cfd_destroy(h) };
}

/// The relaxed body iteration: a fluid load −K v on the target velocity v with K dt = 3 m (a
/// numerical added mass three times the body's) makes the plain iteration's error grow
/// threefold per call, while `talus_cfd_set_trial_relaxed` reaches the fixed point
/// v = (v₀ − g dt)/4 to round-off within eight calls; advance starts the next step afresh; a bad
/// first factor is refused.
#[test]
fn the_relaxed_trial_iteration_reaches_the_fixed_point_the_plain_one_misses() {
    let d = tmp("relaxed");
    let h = create(&scene(&d, ""));
    assert!(!h.is_null(), "{}", last_error());
    let (mut vb, mut mb) = (0.0, 0.0);
    assert_eq!(unsafe { talus_cfd_body_volumes(h, 1, &mut vb, &mut mb) }, TALUS_CFD_OK);
    let dt = 2e-3;
    let k = 3.0 * mb / dt;
    let target = || {
        let (mut v, mut w) = ([0.0; 3], [0.0; 3]);
        assert_eq!(
            unsafe { talus_cfd_trial_states(h, 1, v.as_mut_ptr(), w.as_mut_ptr()) },
            TALUS_CFD_OK
        );
        v[1]
    };
    // the fluid load: no gravity compensation (the DEM adds m g), a drag −K v on the target
    let load = |v: f64| [0.0, -k * v, 0.0, 0.0, 0.0, 0.0];
    let fixed = -9.81 * dt / 4.0;
    let mut plain = Vec::new();
    for _ in 0..6 {
        let l = load(target());
        assert_eq!(
            unsafe { talus_cfd_set_trial(h, 1, l.as_ptr(), dt, null_mut()) },
            TALUS_CFD_OK
        );
        plain.push((target() - fixed).abs());
    }
    assert!(
        plain[5] > 100.0 * plain[0],
        "the plain iteration should diverge here: {plain:?}"
    );
    // advance with no load clears the targets; the relaxed iteration from the body's own velocity
    let zero = [0.0; 6];
    assert_eq!(unsafe { talus_cfd_set_loads(h, 1, zero.as_ptr()) }, TALUS_CFD_OK);
    assert_eq!(unsafe { talus_cfd_advance(h, 1e-5) }, TALUS_CFD_OK);
    let (_, _, v) = states(h);
    let v0 = v[1];
    // v = v₀ − g dt − (K dt / m) v
    let fixed = (v0 - 9.81 * dt) / 4.0;
    let mut errors = Vec::new();
    for _ in 0..8 {
        let l = load(target());
        let mut change = f64::NAN;
        let s = unsafe { talus_cfd_set_trial_relaxed(h, 1, l.as_ptr(), dt, 0.5, &mut change) };
        assert_eq!(s, TALUS_CFD_OK, "{}", last_error());
        assert!(change.is_finite());
        errors.push((target() - fixed).abs());
    }
    assert!(
        errors[7] < 1e-12 * fixed.abs(),
        "the relaxed iteration should converge: {errors:?}"
    );
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        let l = load(0.0);
        assert_eq!(
            unsafe { talus_cfd_set_trial_relaxed(h, 1, l.as_ptr(), dt, bad, null_mut()) },
            TALUS_CFD_BAD_ARGUMENT
        );
    }
    unsafe { talus_cfd_destroy(h) };
}
