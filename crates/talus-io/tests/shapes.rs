//! The mass properties of the five shapes of `shapes/` against two
//! independent estimates: a fine voxel integration with the exact colour function, and Monte
//! Carlo sampling with a ray-parity inside test (validation.md "Meshes": "the shapes in
//! shapes/ against an independent computation"). Prints the table.

use std::path::PathBuf;
use talus_core::mesh::lambda::{volume_fractions, Grid};
use talus_core::mesh::mass::mass_properties;
use talus_core::rng::Rng;
use talus_core::Vec3;

fn shape(name: &str) -> talus_core::mesh::TriMesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shapes")
        .join(format!("{name}.stl"));
    let raw = talus_io::stl::read_stl(&p).unwrap();
    talus_core::mesh::repair::build(&raw).unwrap().0
}

#[test]
fn shared_shapes_agree_with_voxel_and_monte_carlo_estimates() {
    println!("shape        volume            voxel rel.   MC (σ)     centroid voxel/|ext|  MC (σ)   inertia trace voxel rel.");
    for name in ["icosahedron", "polyhedron", "icoSphere", "Alumina", "Rock"] {
        let mesh = shape(name);
        let mp = mass_properties(&mesh);
        let (lo, hi) = mesh.bounds();
        let ext = (hi - lo).max_element();
        // voxel: λ on a grid of ~100 cells across; exact volume (summed over ~1e6 cells, so
        // 1e-10), moments to O(h²) ~ 1e-4
        let h = ext / 100.0;
        let grid = Grid::covering(lo, hi, h);
        let lam = volume_fractions(&mesh, &grid);
        let (mut v, mut m1, mut tr) = (0.0, Vec3::ZERO, 0.0);
        for k in 0..grid.dims[2] {
            for j in 0..grid.dims[1] {
                for i in 0..grid.dims[0] {
                    let l = lam[i + grid.dims[0] * (j + grid.dims[1] * k)];
                    if l == 0.0 {
                        continue;
                    }
                    let c = grid.cell_centre(i, j, k);
                    let w = l * h * h * h;
                    v += w;
                    m1 += w * c;
                    // trace of the inertia about the origin, plus each cell's own h²/6 per axis
                    tr += w * (2.0 * c.length_squared() + 3.0 * h * h / 6.0);
                }
            }
        }
        let c_vox = m1 / v;
        let trace = mp.inertia.x_axis.x + mp.inertia.y_axis.y + mp.inertia.z_axis.z;
        let tr_vox = tr - 2.0 * v * c_vox.length_squared(); // parallel-axis shift of the trace
        let dv = (v / mp.volume - 1.0).abs();
        let dc = (c_vox - mp.centroid).length() / ext;
        let dtr = (tr_vox / trace - 1.0).abs();
        // Monte Carlo with the ray-parity test (no divergence theorem involved)
        let n = 20_000;
        let mut rng = Rng::new(42);
        let box_vol = (hi - lo).x * (hi - lo).y * (hi - lo).z;
        let mut inside = Vec::new();
        for _ in 0..n {
            let p = lo + (hi - lo) * Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
            if mesh.contains(p) {
                inside.push(p);
            }
        }
        let frac = inside.len() as f64 / n as f64;
        let v_mc = frac * box_vol;
        let sv = box_vol * (frac * (1.0 - frac) / n as f64).sqrt();
        let c_mc = inside.iter().copied().sum::<Vec3>() / inside.len() as f64;
        let var = inside.iter().map(|p| (*p - c_mc).length_squared()).sum::<f64>() / inside.len() as f64;
        let sc = (var / inside.len() as f64).sqrt(); // standard error of the mean position (all axes)
        println!(
            "{name:<12} {:.6e}  {dv:.1e}     {:+.2}σ    {dc:.1e}               {:.2}σ    {dtr:.1e}",
            mp.volume,
            (v_mc - mp.volume) / sv,
            (c_mc - mp.centroid).length() / sc
        );
        assert!(dv < 1e-10, "{name}: voxel volume off by {dv:e}");
        assert!(dc < 1e-5, "{name}: voxel centroid off by {dc:e} of the extent");
        assert!(dtr < 2e-3, "{name}: voxel inertia trace off by {dtr:e}");
        assert!(
            (v_mc - mp.volume).abs() < 4.0 * sv,
            "{name}: MC volume {v_mc} vs {}",
            mp.volume
        );
        assert!((c_mc - mp.centroid).length() < 4.0 * sc, "{name}: MC centroid");
    }
}
