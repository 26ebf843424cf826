//! The overlap regions of non-convex bodies (`talus_core::geometry::nonconvex`, on the exact
//! convex decomposition) against an independent computation written here: rays along x on a
//! fine grid in (y, z), each cut by both surfaces (every crossing of a triangle, inside where
//! an odd number lie before), the intervals inside both measured exactly; volume, first moment
//! and connected components (intervals of neighbouring rays that overlap) summed over the grid.
//! The rays' quadrature in (y, z) is the midpoint rule: its error is measured by halving the
//! spacing, and the regions must agree to a few times that. Pairs: the scanned grains of
//! `shapes/` (Alumina, Rock) and unions of cubes, in random poses.

use std::path::PathBuf;
use talus_core::geometry::convex::ClipScratch;
use talus_core::geometry::nonconvex::{overlap_regions, Parts, Region};
use talus_core::mesh::decompose::decompose;
use talus_core::mesh::mass::mass_properties;
use talus_core::mesh::TriMesh;
use talus_core::rng::Rng;
use talus_core::{Quat, Vec3};

fn grain(name: &str) -> TriMesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shapes")
        .join(format!("{name}.stl"));
    talus_io::stl::read_mesh_file(&p, 1.0, "scale").unwrap().mesh
}

/// The closed surface of a set of unit cubes (integer corners; no two cubes may meet along an
/// edge only): each face between a cube and empty space, as two outward triangles.
fn cubes(cells: &[[i32; 3]]) -> TriMesh {
    let filled = |c: [i32; 3]| cells.contains(&c);
    let mut vertices: Vec<Vec3> = Vec::new();
    let index = |v: Vec3, vertices: &mut Vec<Vec3>| -> u32 {
        match vertices.iter().position(|w| *w == v) {
            Some(k) => k as u32,
            None => {
                vertices.push(v);
                vertices.len() as u32 - 1
            }
        }
    };
    let mut triangles = Vec::new();
    for &c in cells {
        for axis in 0..3 {
            for side in [-1, 1] {
                let mut n = c;
                n[axis] += side;
                if filled(n) {
                    continue;
                }
                // the face's corners, counter-clockwise seen from outside
                let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = |du: i32, dw: i32| {
                    let mut p = [c[0] as f64, c[1] as f64, c[2] as f64];
                    p[axis] += if side > 0 { 1.0 } else { 0.0 };
                    p[u] += du as f64;
                    p[w] += dw as f64;
                    Vec3::from_array(p)
                };
                let mut q = [base(0, 0), base(1, 0), base(1, 1), base(0, 1)];
                if side < 0 {
                    q.reverse();
                }
                let k = q.map(|v| index(v, &mut vertices));
                triangles.push([k[0], k[1], k[2]]);
                triangles.push([k[0], k[2], k[3]]);
            }
        }
    }
    TriMesh { vertices, triangles }
}

/// A body for the oracle: its triangles, posed.
struct Posed {
    tris: Vec<[Vec3; 3]>,
}

impl Posed {
    fn new(m: &TriMesh, q: Quat, t: Vec3) -> Self {
        Posed {
            tris: (0..m.triangles.len())
                .map(|k| m.corners(k).map(|v| q * v + t))
                .collect(),
        }
    }

    /// The intervals of x inside the body along the line (y, z), sorted.
    fn intervals(&self, y: f64, z: f64, out: &mut Vec<(f64, f64)>) {
        let mut xs: Vec<f64> = Vec::new();
        for [a, b, c] in &self.tris {
            // barycentric coordinates of (y, z) in the triangle's projection on the yz plane
            let d = (b.y - a.y) * (c.z - a.z) - (c.y - a.y) * (b.z - a.z);
            if d == 0.0 {
                continue;
            }
            let s = ((y - a.y) * (c.z - a.z) - (c.y - a.y) * (z - a.z)) / d;
            let t = ((b.y - a.y) * (z - a.z) - (y - a.y) * (b.z - a.z)) / d;
            if s < 0.0 || t < 0.0 || s + t > 1.0 {
                continue;
            }
            xs.push(a.x + s * (b.x - a.x) + t * (c.x - a.x));
        }
        xs.sort_by(f64::total_cmp);
        out.clear();
        for p in xs.chunks(2) {
            if let [x0, x1] = p {
                out.push((*x0, *x1));
            }
        }
    }
}

/// The volume a voxel method finds: the centres of cubic voxels of edge `h` (a grid anchored at
/// `lo`) inside both bodies, times h³ (the authors' octree counts its leaves this way, without
/// sub-voxel correction at walls and with a clipped-box correction between particles).
fn voxel_volume(a: &Posed, b: &Posed, lo: Vec3, hi: Vec3, h: f64) -> f64 {
    let (ny, nz) = (((hi.y - lo.y) / h).ceil() as usize, ((hi.z - lo.z) / h).ceil() as usize);
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    let mut count = 0usize;
    for jy in 0..ny {
        for jz in 0..nz {
            let (y, z) = (lo.y + (jy as f64 + 0.5) * h, lo.z + (jz as f64 + 0.5) * h);
            a.intervals(y, z, &mut ia);
            b.intervals(y, z, &mut ib);
            for &(a0, a1) in &ia {
                for &(b0, b1) in &ib {
                    let (x0, x1) = (a0.max(b0), a1.min(b1));
                    if x1 > x0 {
                        // centres lo.x + (k + 1/2) h inside [x0, x1]
                        let k0 = ((x0 - lo.x) / h - 0.5).ceil().max(0.0) as i64;
                        let k1 = ((x1 - lo.x) / h - 0.5).floor() as i64;
                        count += (k1 - k0 + 1).max(0) as usize;
                    }
                }
            }
        }
    }
    count as f64 * h * h * h
}

/// The oracle's answer: per connected component, volume and first moment.
fn oracle(a: &Posed, b: &Posed, lo: Vec3, hi: Vec3, n: usize) -> Vec<(f64, Vec3)> {
    // the grid's offsets are irrational fractions, so no ray meets an edge or corner exactly
    let (hy, hz) = ((hi.y - lo.y) / n as f64, (hi.z - lo.z) / n as f64);
    let (oy, oz) = (0.5 + 1e-3 * 2f64.sqrt(), 0.5 + 1e-3 * 3f64.sqrt());
    // every interval inside both: (ray, x0, x1)
    let mut segs: Vec<(usize, f64, f64)> = Vec::new();
    let mut start = vec![0usize; n * n + 1];
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    for jy in 0..n {
        for jz in 0..n {
            let (y, z) = (lo.y + (jy as f64 + oy) * hy, lo.z + (jz as f64 + oz) * hz);
            a.intervals(y, z, &mut ia);
            b.intervals(y, z, &mut ib);
            let ray = jy * n + jz;
            for &(a0, a1) in &ia {
                for &(b0, b1) in &ib {
                    let (x0, x1) = (a0.max(b0), a1.min(b1));
                    if x1 > x0 {
                        segs.push((ray, x0, x1));
                    }
                }
            }
            start[ray + 1] = segs.len();
        }
    }
    // components: intervals of neighbouring rays that overlap in x
    let mut parent: Vec<usize> = (0..segs.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for jy in 0..n {
        for jz in 0..n {
            let ray = jy * n + jz;
            for other in [(jy + 1 < n).then(|| ray + n), (jz + 1 < n).then(|| ray + 1)]
                .into_iter()
                .flatten()
            {
                for s in start[ray]..start[ray + 1] {
                    for t in start[other]..start[other + 1] {
                        if segs[s].1 < segs[t].2 && segs[t].1 < segs[s].2 {
                            let (x, y) = (find(&mut parent, s), find(&mut parent, t));
                            parent[x] = y;
                        }
                    }
                }
            }
        }
    }
    let mut comps: Vec<(usize, f64, Vec3)> = Vec::new();
    for (k, &(ray, x0, x1)) in segs.iter().enumerate() {
        let root = find(&mut parent, k);
        let (jy, jz) = (ray / n, ray % n);
        let (y, z) = (lo.y + (jy as f64 + oy) * hy, lo.z + (jz as f64 + oz) * hz);
        let v = (x1 - x0) * hy * hz;
        let m = Vec3::new(0.5 * (x0 + x1), y, z) * v;
        match comps.iter_mut().find(|c| c.0 == root) {
            Some(c) => {
                c.1 += v;
                c.2 += m;
            }
            None => comps.push((root, v, m)),
        }
    }
    comps.into_iter().map(|(_, v, m)| (v, m / v)).collect()
}

/// The overlap's bounding box (that of B's vertices inside A's box, widened a little).
fn bounds(a: &Posed, b: &Posed) -> (Vec3, Vec3) {
    let bx = |p: &Posed| {
        p.tris.iter().flatten().fold(
            (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
            |(l, h), v| (l.min(*v), h.max(*v)),
        )
    };
    let ((la, ha), (lb, hb)) = (bx(a), bx(b));
    let (lo, hi) = (la.max(lb), ha.min(hb));
    let pad = 1e-3 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Regions of A (file frame) and B turned by `q` about its centroid and moved to `at`:
/// (ours, the oracle's at n and 2n rays per side). The oracle sees both bodies turned by
/// `view` too (so that no face lies along its rays); its centroids are turned back.
#[allow(clippy::type_complexity)]
fn compare(
    a: &TriMesh,
    b: &TriMesh,
    (q, at): (Quat, Vec3),
    view: Quat,
    n: usize,
) -> (Vec<Region>, Vec<(f64, Vec3)>, Vec<(f64, Vec3)>) {
    let (pa, pb) = (Parts::new(decompose(a).unwrap()), Parts::new(decompose(b).unwrap()));
    let cb = mass_properties(b).centroid;
    let t = at - q * cb;
    let ours = overlap_regions(pa.view(), pb.view(), q, t, &mut ClipScratch::default());
    let (oa, ob) = (Posed::new(a, view, Vec3::ZERO), Posed::new(b, view * q, view * t));
    let (lo, hi) = bounds(&oa, &ob);
    let back = |c: Vec<(f64, Vec3)>| c.into_iter().map(|(v, x)| (v, view.inverse() * x)).collect();
    (
        ours,
        back(oracle(&oa, &ob, lo, hi, n)),
        back(oracle(&oa, &ob, lo, hi, 2 * n)),
    )
}

/// Our regions against the oracle's at the finer grid (`fine_n` rays a side), matched by
/// centroid: the regions holding more than 1e-3 of the total, in number, volume (within 4× the
/// oracle's change from the coarser grid, with a floor) and centroid.
#[allow(clippy::too_many_arguments)]
fn check(
    label: &str,
    ours: &[Region],
    coarse: &[(f64, Vec3)],
    fine: &[(f64, Vec3)],
    fine_n: usize,
    size: f64,
) -> (f64, f64) {
    let total: f64 = ours.iter().map(|r| r.volume).sum();
    let floor = 1e-3 * total;
    let tv = |c: &[(f64, Vec3)]| c.iter().map(|x| x.0).sum::<f64>();
    let (vc, vf) = (tv(coarse), tv(fine));
    // the quadrature's error at the finer grid is about a quarter of the change (second order);
    // the change can vanish by chance, so a floor of the order of the finer spacing squared
    let tol_v = 4.0 * (vf - vc).abs() + 0.1 * total / (fine_n * fine_n) as f64;
    assert!(
        (total - vf).abs() <= tol_v,
        "{label}: total volume {total:e} against the oracle's {vf:e} (coarse {vc:e})"
    );
    let big: Vec<&Region> = ours.iter().filter(|r| r.volume > floor).collect();
    let fine_big: Vec<&(f64, Vec3)> = fine.iter().filter(|c| c.0 > floor).collect();
    assert_eq!(
        big.len(),
        fine_big.len(),
        "{label}: regions above 1e-3 of the volume, ours {:?} against the oracle's {:?}",
        big.iter().map(|r| r.volume).collect::<Vec<_>>(),
        fine_big.iter().map(|c| c.0).collect::<Vec<_>>()
    );
    let mut worst_c: f64 = 0.0;
    for r in &big {
        let c = fine_big
            .iter()
            .min_by(|x, y| x.1.distance(r.centroid).total_cmp(&y.1.distance(r.centroid)))
            .unwrap();
        // each region's own quadrature error (errors of several regions may cancel in the total)
        let cc = coarse
            .iter()
            .min_by(|x, y| x.1.distance(c.1).total_cmp(&y.1.distance(c.1)))
            .unwrap();
        let tol = tol_v + 4.0 * (c.0 - cc.0).abs();
        let dv = (r.volume - c.0).abs();
        assert!(
            dv <= tol,
            "{label}: region of {:e} against the oracle's {:e} (coarse {:e}, tolerance {tol:e})",
            r.volume,
            c.0,
            cc.0
        );
        worst_c = worst_c.max(r.centroid.distance(c.1) / size);
    }
    assert!(
        worst_c < 1e-3,
        "{label}: a centroid {worst_c:e} of the size from the oracle's"
    );
    ((total - vf).abs() / total, worst_c)
}

fn random_rotation(rng: &mut Rng) -> Quat {
    let axis = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalize();
    Quat::from_axis_angle(axis, std::f64::consts::TAU * rng.uniform())
}

fn run(pairs: &[(&str, TriMesh, TriMesh)], poses: usize, n: usize) {
    let mut rng = Rng::new(2026);
    for (label, a, b) in pairs {
        let ca = mass_properties(a).centroid;
        let ra = a.bounding_radius(ca);
        let rb = b.bounding_radius(mass_properties(b).centroid);
        let mut done = 0;
        let mut tries = 0;
        while done < poses {
            tries += 1;
            assert!(tries < 50 * poses, "{label}: no overlapping pose found");
            let q = random_rotation(&mut rng);
            let dir = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalize();
            let at = ca + dir * (0.45 + 0.3 * rng.uniform()) * (ra + rb);
            let view = random_rotation(&mut rng);
            let (ours, coarse, fine) = compare(a, b, (q, at), view, n);
            if ours.is_empty() {
                continue;
            }
            done += 1;
            let (dv, dc) = check(label, &ours, &coarse, &fine, 2 * n, ra + rb);
            if std::env::var("TALUS_VOXELS").is_ok() {
                // a voxel count at 1/16 and 1/32 of the smaller body's size, as the authors' octree
                let d = 2.0 * ra.min(rb);
                let cb = mass_properties(b).centroid;
                let (oa, ob) = (Posed::new(a, Quat::IDENTITY, Vec3::ZERO), Posed::new(b, q, at - q * cb));
                let (lo, hi) = bounds(&oa, &ob);
                let total: f64 = ours.iter().map(|r| r.volume).sum();
                let e: Vec<f64> = [16.0, 32.0]
                    .iter()
                    .map(|k| (voxel_volume(&oa, &ob, lo, hi, d / k) - total) / total)
                    .collect();
                println!("    voxels of d/16: volume {:+.1e} relative; d/32: {:+.1e}", e[0], e[1]);
            }
            let total: f64 = ours.iter().map(|r| r.volume).sum();
            println!(
                "{label:22} pose {done}: {} region(s), volume {total:.4e}, against the oracle {dv:.1e} relative \
                 (its own change {:.1e}), centroids within {dc:.1e} of the size",
                ours.len(),
                (fine.iter().map(|c| c.0).sum::<f64>() - coarse.iter().map(|c| c.0).sum::<f64>()).abs() / total
            );
        }
    }
}

fn cube_unions() -> Vec<(&'static str, TriMesh, TriMesh)> {
    let plus = cubes(&[
        [0, 0, 0],
        [1, 0, 0],
        [-1, 0, 0],
        [0, 1, 0],
        [0, -1, 0],
        [0, 0, 1],
        [0, 0, -1],
    ]);
    let notch = cubes(&[
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [1, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [0, 1, 1],
    ]);
    let stair = cubes(&[[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 0, 1], [2, 0, 1], [2, 0, 2]]);
    vec![
        ("plus / notched cube", plus.clone(), notch.clone()),
        ("staircase / plus", stair.clone(), plus),
        ("staircase / staircase", stair.clone(), stair),
    ]
}

#[test]
fn unions_of_cubes_in_random_poses_match_the_ray_oracle() {
    run(&cube_unions(), 3, 120);
}

#[test]
fn scanned_grains_in_random_poses_match_the_ray_oracle() {
    let (al, rock) = (grain("Alumina"), grain("Rock"));
    run(
        &[
            ("Alumina / Rock", al.clone(), rock.clone()),
            ("Rock / Rock", rock.clone(), rock),
        ],
        2,
        100,
    );
}

/// More poses, finer grids (`cargo test --release -p talus-io --test nonconvex_oracle -- --ignored --nocapture`).
#[test]
#[ignore]
fn many_poses_match_the_ray_oracle() {
    let (al, rock) = (grain("Alumina"), grain("Rock"));
    let mut pairs = cube_unions();
    pairs.push(("Alumina / Rock", al.clone(), rock.clone()));
    pairs.push(("Alumina / Alumina", al.clone(), al));
    pairs.push(("Rock / Rock", rock.clone(), rock));
    run(&pairs, 10, 300);
}

/// Cost of one region evaluation for touching grains (a benchmark, not a test of speed):
/// `cargo test --release -p talus-io --test nonconvex_oracle region_cost -- --ignored --nocapture`.
/// 200 poses of two Alumina grains touching at 1e-4 of the grain's volume: the cost of
/// [`overlap_regions`] without a cache (every evaluation searches), the fastest of 7 rounds,
/// and its parts (the search for the part pairs that may touch; their clipping and
/// integration; the rest: joining pieces into regions).
#[test]
#[ignore]
fn region_cost() {
    let names: Vec<String> = match std::env::var("TALUS_BENCH_GRAIN") {
        Ok(n) => vec![n],
        Err(_) => vec!["Alumina".into(), "Rock".into()],
    };
    for name in &names {
        let g = grain(name);
        let pa = Parts::new(decompose(&g).unwrap());
        let c = mass_properties(&g).centroid;
        let r = g.bounding_radius(c);
        let vol = mass_properties(&g).volume;
        let mut rng = Rng::new(5);
        let sc = &mut ClipScratch::default();
        // poses touching lightly: B moved along a random direction until the overlap is small
        let mut poses = Vec::new();
        while poses.len() < 200 {
            let q = random_rotation(&mut rng);
            let dir = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalize();
            let (mut lo, mut hi) = (0.0, 2.0 * r);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                let t = c + dir * mid - q * c;
                let v: f64 = overlap_regions(pa.view(), pa.view(), q, t, sc)
                    .iter()
                    .map(|x| x.volume)
                    .sum();
                if v > 1e-4 * vol {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            poses.push((q, c + dir * lo - q * c));
        }
        let mut per = f64::INFINITY;
        let mut regions = 0;
        for _ in 0..7 {
            let t0 = std::time::Instant::now();
            regions = 0;
            for (q, t) in &poses {
                regions += overlap_regions(pa.view(), pa.view(), *q, *t, sc).len();
            }
            per = per.min(t0.elapsed().as_secs_f64() / poses.len() as f64);
        }
        let mut parts = [0.0; 3];
        for (q, t) in &poses {
            let x = talus_core::geometry::nonconvex::cost_breakdown(pa.view(), pa.view(), *q, *t, 5, sc);
            for k in 0..3 {
                parts[k] += x[k] / poses.len() as f64;
            }
        }
        let rpe = regions as f64 / poses.len() as f64;
        println!(
            "{name} ({} parts) pairs at 1e-4 of the volume: {:.1} µs per evaluation, {rpe:.2} regions each, \
             {:.1} µs per region; of a repeated evaluation {:.1} µs: search {:.1}, clipping {:.1}, joining {:.1}",
            pa.parts.len(),
            per * 1e6,
            per * 1e6 / rpe,
            parts[2] * 1e6,
            parts[0] * 1e6,
            parts[1] * 1e6,
            (parts[2] - parts[0] - parts[1]) * 1e6
        );
    }
}
