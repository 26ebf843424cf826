//! The colour function: the exact solid volume fraction λ of a closed triangle mesh in every cell
//! of a Cartesian grid.
//!
//! # Method
//!
//! Cell `k` of a row of cells (fixed `j`, `k` in y and z) spans `[x_k, x_k + h]` along x. Apply
//! the divergence theorem to the field `F = (x − x_k, 0, 0)` (divergence 1) on the closed region
//! `solid ∩ cell`. Its boundary consists of the pieces of the mesh surface inside the cell and
//! the pieces of the cell's six faces inside the solid. `F·n` vanishes on the ±y and ±z faces and
//! on the −x face (where `x = x_k`); on the +x face it is `h`, times `a_{k+1}`, the area of the
//! solid's cross-section on the plane `x = x_{k+1}` within the cell's y–z square. So
//!
//! ```text
//! V_k = I_k + h a_{k+1},   I_k = ∫_{surface ∩ cell} (x − x_k) n_x dA = Σ_pieces S_x (c_x − x_k),
//! ```
//!
//! with `S` the vector area and `c` the centroid of each clipped surface polygon. The
//! cross-sections follow from the closed-surface identity `∮ n_x dA = 0` on the same region:
//! `a_{k+1} = a_k − N_k`, `N_k = Σ_pieces S_x`. The part of the row left of the grid is one more
//! "cell" whose left end is outside the body, so `a_0 = −Σ S_x` over the surface pieces with
//! `x < x_0` inside the row's y–z square; nothing right of the grid is needed.
//!
//! Every triangle is clipped into the cells it overlaps — by x-slabs, then each piece by
//! y-slabs, then z-slabs (Sutherland–Hodgman against axis-aligned planes, never triangle
//! against cell) — and contributes one record `(cell, S_x, S_x (c_x − x_k))` per cell. The
//! records are bucketed by row with a stable counting sort (so every sum runs in triangle order
//! and the result does not depend on the number of threads) and each row is swept once. The
//! cost is proportional to the number of (triangle, cell) pieces plus the number of cells.
//!
//! # Exactness
//!
//! The work is done in grid coordinates `u = (v − origin) / h`, where the cutting planes are the
//! integers. Plane intersections of an edge are computed from its endpoints in a fixed order, so
//! neighbouring triangles share bitwise identical clipped edges. A polygon with no vertex
//! strictly on one side of a plane goes entirely to the other side, and a polygon lying in a
//! cutting plane goes to the cell above it, so every bit of surface is counted exactly once
//! (either side would be correct for such a polygon; counting it twice would not). Cells crossed
//! by no surface piece are entirely inside or outside: their λ is rounded to exactly 0 or 1 and
//! the running cross-section is reset, so round-off does not drift along a row. The remaining
//! error is round-off, of the order of `ε × (coordinate magnitude in cells)`.

use rayon::prelude::*;

use super::TriMesh;
use crate::{Real, Vec3};

/// A Cartesian grid of cubic cells (VTK ImageData cell order: x fastest, then y, then z).
///
/// Cell `(i, j, k)` spans `origin + [i, i + 1] × [j, j + 1] × [k, k + 1] · cell`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Lower corner of cell `(0, 0, 0)`.
    pub origin: Vec3,
    /// Edge length of the cubic cells.
    pub cell: Real,
    /// Number of cells along x, y and z.
    pub dims: [usize; 3],
}

impl Grid {
    /// The smallest grid of cells of size `cell`, aligned to integer multiples of `cell`, covering
    /// `[lo, hi]` (at least one cell along each axis).
    ///
    /// # Panics
    /// If `cell` is not positive and finite, or `lo`, `hi` are not finite with `lo <= hi`.
    pub fn covering(lo: Vec3, hi: Vec3, cell: Real) -> Grid {
        assert!(
            cell > 0.0 && cell.is_finite(),
            "grid cell size must be positive and finite, got {cell}"
        );
        assert!(
            lo.is_finite() && hi.is_finite() && lo.cmple(hi).all(),
            "invalid box to cover: {lo} .. {hi}"
        );
        let mut origin = Vec3::ZERO;
        let mut dims = [0usize; 3];
        for a in 0..3 {
            let mut i0 = (lo[a] / cell).floor();
            while i0 * cell > lo[a] {
                i0 -= 1.0;
            }
            let o = i0 * cell;
            let mut n = ((hi[a] / cell).ceil() - i0).max(1.0);
            while o + n * cell < hi[a] {
                n += 1.0;
            }
            origin[a] = o;
            dims[a] = n as usize;
        }
        Grid { origin, cell, dims }
    }

    /// Total number of cells.
    pub fn cell_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Linear index `i + nx (j + ny k)` of cell `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Centre of cell `(i, j, k)`.
    pub fn cell_centre(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.origin + (Vec3::new(i as Real, j as Real, k as Real) + 0.5) * self.cell
    }
}

/// Solid volume fraction λ in [0, 1] of `mesh` in every cell of `grid` (exact up to round-off),
/// at index `i + nx (j + ny k)`.
///
/// `mesh` must be closed and outward-oriented (the [`TriMesh`] invariants). The grid may cover
/// only part of the body (the covered cells are still exact) or extend beyond it (cells outside
/// get exactly 0, cells inside and crossed by no surface exactly 1).
///
/// # Panics
/// If the grid's cell size is not positive and finite.
pub fn volume_fractions(mesh: &TriMesh, grid: &Grid) -> Vec<Real> {
    let (lambda, excess, scale) = fractions_and_excess(mesh, grid);
    // Round-off is of order ε × (coordinate magnitude in cells); anything larger is a bug (or an
    // open mesh).
    debug_assert!(
        excess <= (64.0 * Real::EPSILON * scale).max(1e-12),
        "volume fraction off [0, 1] (or a surface-free cell off 0/1) by {excess:e}"
    );
    lambda
}

/// One clipped surface polygon in one cell: its row `j + ny k`, its slot `i + 1` along the row
/// (slot 0 is the part of the row left of the grid), `S_x` and `S_x (c_x − x_i)` in cell units.
#[derive(Clone, Copy, Debug)]
struct Piece {
    row: usize,
    slot: usize,
    n: Real,
    m: Real,
}

/// [`volume_fractions`] plus the largest amount by which a raw value left `[0, 1]` (or a cell
/// without surface differed from 0 or 1) before clamping, and the largest vertex coordinate
/// magnitude in cells (the scale of the round-off).
fn fractions_and_excess(mesh: &TriMesh, grid: &Grid) -> (Vec<Real>, Real, Real) {
    assert!(
        grid.cell > 0.0 && grid.cell.is_finite(),
        "grid cell size must be positive and finite, got {}",
        grid.cell
    );
    let [nx, ny, nz] = grid.dims;
    let mut lambda = vec![0.0; grid.cell_count()];
    if lambda.is_empty() {
        return (lambda, 0.0, 0.0);
    }
    let (origin, h) = (grid.origin, grid.cell);
    let local: Vec<Vec3> = mesh.vertices.par_iter().map(|v| (*v - origin) / h).collect();
    let scale = local.iter().fold(1.0, |s: Real, u| s.max(u.abs().max_element()));

    let per_chunk: Vec<Vec<Piece>> = mesh
        .triangles
        .par_chunks(crate::tuning::LAMBDA_CHUNK)
        .map(|tris| {
            let mut out = Vec::new();
            let mut scratch = [[Poly::EMPTY; 3]; 3];
            for t in tris {
                let tri = [local[t[0] as usize], local[t[1] as usize], local[t[2] as usize]];
                clip_triangle(tri, grid.dims, &mut scratch, &mut out);
            }
            out
        })
        .collect();

    // Counting sort by row, stable: within a row, and so within a cell, the pieces stay in
    // triangle order whatever the number of threads.
    let rows = ny * nz;
    let mut start = vec![0usize; rows + 1];
    for p in per_chunk.iter().flatten() {
        start[p.row + 1] += 1;
    }
    for r in 0..rows {
        start[r + 1] += start[r];
    }
    let mut next = start.clone();
    let mut pieces = vec![
        Piece {
            row: 0,
            slot: 0,
            n: 0.0,
            m: 0.0
        };
        start[rows]
    ];
    for p in per_chunk.into_iter().flatten() {
        pieces[next[p.row]] = p;
        next[p.row] += 1;
    }
    drop(next);

    let excess = lambda
        .par_chunks_mut(nx)
        .enumerate()
        .map_init(
            || (vec![0.0; nx + 1], vec![0.0; nx + 1], vec![false; nx + 1]),
            |acc, (row, out)| sweep_row(&pieces[start[row]..start[row + 1]], acc, out),
        )
        .reduce(|| 0.0, Real::max);
    (lambda, excess, scale)
}

/// Per-slot sums `(Σ S_x, Σ S_x (c_x − x_i), any piece)` of one row (`nx + 1` slots each).
type RowSums = (Vec<Real>, Vec<Real>, Vec<bool>);

/// Sweeps one row along x: `a` is the solid cross-section (in cell areas) on the left face of
/// the current cell. Returns the largest excess of a raw value outside `[0, 1]`. `acc` is
/// scratch, all zero on entry and on return.
fn sweep_row(pieces: &[Piece], acc: &mut RowSums, out: &mut [Real]) -> Real {
    if pieces.is_empty() {
        return 0.0; // no surface left of or in the row: all outside
    }
    let (n_sum, m_sum, hit) = acc;
    for p in pieces {
        n_sum[p.slot] += p.n;
        m_sum[p.slot] += p.m;
        hit[p.slot] = true;
    }
    let mut a = -n_sum[0];
    let mut excess: Real = 0.0;
    for (i, lam) in out.iter_mut().enumerate() {
        if hit[i + 1] {
            a -= n_sum[i + 1];
            let v = m_sum[i + 1] + a;
            excess = excess.max(-v).max(v - 1.0);
            *lam = v.clamp(0.0, 1.0);
        } else {
            // No surface in the cell: entirely inside or outside.
            let s = if a > 0.5 { 1.0 } else { 0.0 };
            excess = excess.max((a - s).abs());
            a = s;
            *lam = s;
        }
    }
    n_sum.fill(0.0);
    m_sum.fill(0.0);
    hit.fill(false);
    excess
}

/// Vertex capacity of a clipped polygon. A triangle cut by six planes has at most nine vertices
/// (a convex polygon gains at most one vertex per cut); the rest is headroom for round-off.
const CAP: usize = 24;

/// A small convex polygon on the stack.
#[derive(Clone, Copy)]
struct Poly {
    v: [Vec3; CAP],
    n: usize,
}

impl Poly {
    const EMPTY: Poly = Poly {
        v: [Vec3::ZERO; CAP],
        n: 0,
    };

    #[inline]
    fn push(&mut self, p: Vec3) {
        assert!(self.n < CAP, "clipped polygon exceeds {CAP} vertices");
        self.v[self.n] = p;
        self.n += 1;
    }

    #[inline]
    fn copy_from(&mut self, other: &Poly) {
        self.v[..other.n].copy_from_slice(other.verts());
        self.n = other.n;
    }

    #[inline]
    fn verts(&self) -> &[Vec3] {
        &self.v[..self.n]
    }

    /// (min, max) of coordinate `axis`.
    fn range(&self, axis: usize) -> (Real, Real) {
        self.verts()
            .iter()
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[axis]), hi.max(v[axis]))
            })
    }
}

/// The point where edge `a`–`b` crosses the plane `u[axis] = c` (the endpoints lie strictly on
/// opposite sides). Computed from the endpoint with the smaller coordinate, so both triangles
/// sharing the edge get the same bits.
#[inline]
fn intersect(a: Vec3, b: Vec3, axis: usize, c: Real) -> Vec3 {
    let (lo, hi) = if a[axis] < b[axis] { (a, b) } else { (b, a) };
    let t = ((c - lo[axis]) / (hi[axis] - lo[axis])).clamp(0.0, 1.0);
    let mut p = lo + (hi - lo) * t;
    p[axis] = c;
    p
}

/// Splits `p` by the plane `u[axis] = c` into the parts below and above. A polygon with no vertex
/// strictly below goes entirely above (this includes a polygon lying in the plane), and vice
/// versa; degenerate leftovers (fewer than three vertices) are left for the caller to drop.
fn split(p: &Poly, axis: usize, c: Real, below: &mut Poly, above: &mut Poly) {
    below.n = 0;
    above.n = 0;
    let any_below = p.verts().iter().any(|v| v[axis] < c);
    let any_above = p.verts().iter().any(|v| v[axis] > c);
    if !any_below {
        above.copy_from(p);
        return;
    }
    if !any_above {
        below.copy_from(p);
        return;
    }
    for i in 0..p.n {
        let a = p.v[i];
        let b = p.v[(i + 1) % p.n];
        let (da, db) = (a[axis] - c, b[axis] - c);
        if da <= 0.0 {
            below.push(a);
        }
        if da >= 0.0 {
            above.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            let x = intersect(a, b, axis, c);
            below.push(x);
            above.push(x);
        }
    }
}

/// Cuts `poly` into the slabs `[s, s + 1]` along `axis` and calls `f(s, piece)` for every
/// non-degenerate piece; `s = −1` collects everything below 0 and `s = n` everything above `n`.
fn slice(poly: &Poly, axis: usize, n: usize, scratch: &mut [Poly; 3], mut f: impl FnMut(isize, &Poly)) {
    let (lo, hi) = poly.range(axis);
    let n = n as isize;
    // Only the planes strictly inside (lo, hi) cut; a polygon lying in a plane goes to the slab
    // above it (`last = floor(lo)`), as in `split`.
    let (fl, ce) = (lo.floor() as isize, hi.ceil() as isize);
    let first = (fl + 1).clamp(0, n);
    let last = (ce - 1).max(fl).clamp(-1, n);
    let [rest, below, above] = scratch;
    rest.copy_from(poly);
    for plane in first..=last {
        split(rest, axis, plane as Real, below, above);
        if below.n >= 3 {
            f(plane - 1, below);
        }
        if above.n < 3 {
            return;
        }
        std::mem::swap(rest, above);
    }
    f(last, rest);
}

/// Clips one triangle (in grid coordinates) into the cells of a grid of `dims` cells and appends
/// one [`Piece`] per cell it crosses (x slot 0 for the part left of the grid). `scratch` holds
/// the polygons of the three slicing levels.
fn clip_triangle(tri: [Vec3; 3], dims: [usize; 3], scratch: &mut [[Poly; 3]; 3], out: &mut Vec<Piece>) {
    let [nx, ny, nz] = dims;
    let lo = tri[0].min(tri[1]).min(tri[2]);
    let hi = tri[0].max(tri[1]).max(tri[2]);
    if lo.x >= nx as Real || hi.y <= 0.0 || lo.y >= ny as Real || hi.z <= 0.0 || lo.z >= nz as Real {
        return; // right of the grid, or outside its y–z extent: never needed
    }
    let mut poly = Poly::EMPTY;
    for v in tri {
        poly.push(v);
    }
    let [sx, sy, sz] = scratch;
    slice(&poly, 0, nx, sx, |i, px| {
        if i >= nx as isize {
            return;
        }
        slice(px, 1, ny, sy, |j, py| {
            if j < 0 || j >= ny as isize {
                return;
            }
            slice(py, 2, nz, sz, |k, pz| {
                if k < 0 || k >= nz as isize {
                    return;
                }
                let (n, m) = moments(pz, i as Real);
                out.push(Piece {
                    row: k as usize * ny + j as usize,
                    slot: (i + 1) as usize,
                    n,
                    m,
                });
            });
        });
    });
}

/// `(S_x, S_x (c_x − x0))` of a planar polygon: its signed area projected on the y–z plane and
/// `∫ (x − x0) n_x dA`, by a fan of triangles from the first vertex.
fn moments(p: &Poly, x0: Real) -> (Real, Real) {
    let v = p.verts();
    let o = v[0];
    let ox = o.x - x0;
    let (mut s, mut m) = (0.0, 0.0);
    for w in v[1..].windows(2) {
        let (a, b) = (w[0] - o, w[1] - o);
        let sx = 0.5 * (a.y * b.z - a.z * b.y);
        s += sx;
        m += sx * (ox + (w[0].x - x0) + (w[1].x - x0)) / 3.0;
    }
    (s, m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Quat;
    use std::collections::HashMap;
    use std::time::Instant;

    const SHAPES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shapes"); // the project's shapes/ directory

    // ----- meshes -----------------------------------------------------------------------------

    /// Orients every triangle of a convex mesh outward (away from the vertex centroid).
    fn orient_convex(vertices: Vec<Vec3>, mut triangles: Vec<[u32; 3]>) -> TriMesh {
        let c = vertices.iter().copied().sum::<Vec3>() / vertices.len() as Real;
        for t in &mut triangles {
            let [a, b, d] = t.map(|i| vertices[i as usize]);
            if (b - a).cross(d - a).dot(a + b + d - 3.0 * c) < 0.0 {
                t.swap(1, 2);
            }
        }
        TriMesh { vertices, triangles }
    }

    fn box_mesh(lo: Vec3, hi: Vec3) -> TriMesh {
        let v: Vec<Vec3> = (0..8)
            .map(|b| {
                Vec3::new(
                    if b & 1 == 0 { lo.x } else { hi.x },
                    if b & 2 == 0 { lo.y } else { hi.y },
                    if b & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let t = vec![
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
        ];
        orient_convex(v, t)
    }

    fn tetrahedron() -> TriMesh {
        let v = vec![
            Vec3::new(0.1, -0.2, 0.05),
            Vec3::new(1.3, 0.1, -0.1),
            Vec3::new(0.4, 1.1, 0.2),
            Vec3::new(0.5, 0.3, 0.97),
        ];
        orient_convex(v, vec![[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    }

    fn icosahedron(centre: Vec3, r: Real) -> TriMesh {
        crate::mesh::primitives::icosphere(0, r).map(|p| centre + p)
    }

    /// The L-shaped prism `[0,2]×[0,1]×[0,dz] ∪ [0,1]×[1,2]×[0,dz]`, scaled by `s` and shifted by
    /// `o`; returns the mesh and its two disjoint boxes.
    fn l_shape(o: Vec3, s: Real, dz: Real) -> (TriMesh, [(Vec3, Vec3); 2]) {
        let mesh = crate::mesh::primitives::l_prism(dz).map(|v| o + Vec3::new(v.x * s, v.y * s, v.z));
        let boxes = [
            (o, o + Vec3::new(2.0 * s, s, dz)),
            (o + Vec3::new(0.0, s, 0.0), o + Vec3::new(s, 2.0 * s, dz)),
        ];
        (mesh, boxes)
    }

    /// Minimal STL reader (binary or ASCII) merging bit-identical vertices; test-only.
    fn load_stl(name: &str) -> TriMesh {
        let path = format!("{SHAPES}/{name}");
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut corners: Vec<Vec3> = Vec::new();
        let binary = bytes.len() >= 84 && {
            let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
            bytes.len() == 84 + 50 * n
        };
        if binary {
            let f = |b: &[u8]| f32::from_le_bytes(b.try_into().unwrap()) as Real;
            for rec in bytes[84..].chunks_exact(50) {
                for c in 0..3 {
                    let o = 12 + 12 * c;
                    corners.push(Vec3::new(
                        f(&rec[o..o + 4]),
                        f(&rec[o + 4..o + 8]),
                        f(&rec[o + 8..o + 12]),
                    ));
                }
            }
        } else {
            let text = std::str::from_utf8(&bytes).expect("ASCII STL");
            for line in text.lines() {
                let mut w = line.split_whitespace();
                if w.next() == Some("vertex") {
                    let c: Vec<Real> = w.map(|s| s.parse().expect("vertex coordinate")).collect();
                    assert_eq!(c.len(), 3);
                    corners.push(Vec3::new(c[0], c[1], c[2]));
                }
            }
        }
        assert!(!corners.is_empty() && corners.len() % 3 == 0);
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut ids = Vec::with_capacity(corners.len());
        for c in corners {
            let c = c + Vec3::ZERO; // −0 → +0
            let key = [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()];
            let id = *index.entry(key).or_insert_with(|| {
                vertices.push(c);
                (vertices.len() - 1) as u32
            });
            ids.push(id);
        }
        let triangles = ids
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        TriMesh { vertices, triangles }
    }

    /// Every directed edge once, and its reverse once: closed and consistently oriented.
    fn assert_closed(mesh: &TriMesh) {
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &mesh.triangles {
            for e in 0..3 {
                *edges.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}->{b} has no opposite");
        }
        assert!(mesh_volume(mesh) > 0.0, "mesh is inside out");
    }

    /// Volume by the divergence theorem, Σ a·(b×c)/6.
    fn mesh_volume(mesh: &TriMesh) -> Real {
        (0..mesh.triangles.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// λ of every cell plus a check that the raw values stayed within 1e-12 of [0, 1].
    fn fractions(mesh: &TriMesh, grid: &Grid) -> Vec<Real> {
        let (l, excess, _) = fractions_and_excess(mesh, grid);
        assert!(excess <= 1e-12, "raw value outside [0, 1] by {excess:e}");
        assert_eq!(l, volume_fractions(mesh, grid));
        l
    }

    /// Exact overlap fraction of the axis-aligned box [lo, hi] with each cell.
    fn box_fractions(grid: &Grid, lo: Vec3, hi: Vec3) -> Vec<Real> {
        let h = grid.cell;
        let mut out = vec![0.0; grid.cell_count()];
        let [nx, ny, nz] = grid.dims;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c0 = grid.origin + Vec3::new(i as Real, j as Real, k as Real) * h;
                    let c1 = c0 + Vec3::splat(h);
                    let d = (hi.min(c1) - lo.max(c0)).max(Vec3::ZERO);
                    out[grid.index(i, j, k)] = d.x * d.y * d.z / (h * h * h);
                }
            }
        }
        out
    }

    fn max_diff(a: &[Real], b: &[Real]) -> Real {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, Real::max)
    }

    fn check_volume(name: &str, mesh: &TriMesh, cell: Real) -> (Grid, Vec<Real>) {
        assert_closed(mesh);
        let (lo, hi) = mesh.bounds();
        let grid = Grid::covering(lo - 0.7 * cell, hi + 1.3 * cell, cell);
        let l = fractions(mesh, &grid);
        let v = l.iter().sum::<Real>() * cell.powi(3);
        let exact = mesh_volume(mesh);
        let rel = (v - exact).abs() / exact;
        println!(
            "{name:>16}: {:>4} tris, grid {:?}, Σλh³ rel. error {rel:.2e}",
            mesh.triangles.len(),
            grid.dims
        );
        assert!(rel < 1e-12, "{name}: Σλh³ = {v}, volume {exact}, rel {rel:e}");
        (grid, l)
    }

    /// Deterministic uniform numbers in [0, 1) (splitmix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> Real {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as Real / (1u64 << 53) as Real
        }
    }

    // ----- tests ------------------------------------------------------------------------------

    #[test]
    fn covering_grid() {
        let g = Grid::covering(Vec3::new(-0.3, 0.0, 0.25), Vec3::new(0.3, 1.0, 0.26), 0.25);
        assert_eq!(g.origin, Vec3::new(-0.5, 0.0, 0.25));
        assert_eq!(g.dims, [4, 4, 1]); // -0.5 + 3 × 0.25 < 0.3
        assert_eq!(g.cell_count(), 16);
        assert_eq!(g.cell_centre(1, 2, 0), Vec3::new(-0.125, 0.625, 0.375));
        assert_eq!(g.index(2, 3, 0), 14);
        let g = Grid::covering(Vec3::new(0.3, 0.3, 0.3), Vec3::new(0.7, 0.7, 0.7), 0.1);
        for a in 0..3 {
            assert!(g.origin[a] <= 0.3 && g.origin[a] + g.dims[a] as Real * 0.1 >= 0.7);
            assert!(g.dims[a] <= 5, "{:?}", g.dims);
        }
        let g = Grid::covering(Vec3::ONE, Vec3::ONE, 0.5);
        assert_eq!(g.dims, [1, 1, 1]);
        assert!(volume_fractions(&box_mesh(Vec3::ZERO, Vec3::ONE), &Grid { dims: [0, 3, 3], ..g }).is_empty());
    }

    #[test]
    fn aligned_cube_is_exactly_zero_or_one() {
        let cube = box_mesh(Vec3::ZERO, Vec3::ONE);
        assert_closed(&cube);
        let h = 0.25;
        let grid = Grid::covering(Vec3::splat(-0.5), Vec3::splat(1.75), h);
        assert_eq!(grid.dims, [9, 9, 9]);
        let l = fractions(&cube, &grid);
        let [nx, ny, nz] = grid.dims;
        let mut inside = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = grid.cell_centre(i, j, k);
                    let want = if c.cmpgt(Vec3::ZERO).all() && c.cmplt(Vec3::ONE).all() {
                        1.0
                    } else {
                        0.0
                    };
                    inside += want as usize;
                    assert_eq!(l[grid.index(i, j, k)], want, "cell ({i}, {j}, {k})");
                }
            }
        }
        assert_eq!(inside, 64);
    }

    #[test]
    fn shifted_cube_partial_fractions() {
        let h = 0.25;
        let s = 0.3 * h;
        let cube = box_mesh(Vec3::splat(s), Vec3::splat(1.0 + s));
        let grid = Grid::covering(Vec3::splat(-0.5), Vec3::splat(1.75), h);
        let l = fractions(&cube, &grid);
        let want = box_fractions(&grid, Vec3::splat(s), Vec3::splat(1.0 + s));
        let err = max_diff(&l, &want);
        assert!(err < 1e-14, "max error {err:e}");
        // The cube starts 0.3 h into cell 2 and ends 0.3 h into cell 6.
        let at = |i, j, k| l[grid.index(i, j, k)];
        assert_eq!(at(4, 4, 4), 1.0);
        assert!((at(2, 4, 4) - 0.7).abs() < 1e-14 && (at(6, 4, 4) - 0.3).abs() < 1e-14);
        assert!((at(6, 6, 4) - 0.09).abs() < 1e-14 && (at(2, 6, 4) - 0.21).abs() < 1e-14);
        assert!((at(6, 6, 6) - 0.027).abs() < 1e-14 && (at(2, 2, 2) - 0.343).abs() < 1e-14);
        assert_eq!(at(7, 4, 4), 0.0);
        assert_eq!(at(1, 4, 4), 0.0);
    }

    #[test]
    fn volume_sums_match_mesh_volume() {
        let q = Quat::from_axis_angle(Vec3::new(0.3, -0.8, 0.52).normalize(), 0.913);
        let t = Vec3::new(0.123, -0.456, 0.789);
        let cube = box_mesh(Vec3::splat(-0.5), Vec3::splat(0.5)).map(|v| q * v + t);
        check_volume("rotated cube", &cube, 0.0937);
        check_volume("tetrahedron", &tetrahedron(), 0.071);
        check_volume("icosahedron", &icosahedron(Vec3::new(0.31, 0.17, -0.23), 1.0), 0.113);
        let (l, _) = l_shape(Vec3::new(0.017, -0.033, 0.051), 0.61, 0.43);
        check_volume("L-shape", &l, 0.0613);
        check_volume("L-shape rotated", &l.map(|v| q * v), 0.0613);
        for name in ["Alumina.stl", "Rock.stl"] {
            let mesh = load_stl(name);
            let (lo, hi) = mesh.bounds();
            check_volume(name, &mesh, (hi - lo).max_element() / 37.3);
        }
    }

    #[test]
    fn partial_grids_agree_with_full_grid() {
        for name in ["Alumina.stl", "Rock.stl"] {
            let mesh = load_stl(name);
            let (lo, hi) = mesh.bounds();
            let full = Grid::covering(lo, hi, (hi - lo).max_element() / 31.0);
            let lf = fractions(&mesh, &full);
            let [nx, ny, nz] = full.dims;
            // Right half in x (the left-of-grid cross-section matters), a y–z window, the left half.
            let subs = [
                ([nx / 2, 0, 0], [nx - nx / 2, ny, nz]),
                ([0, ny / 3, nz / 4], [nx, ny / 2, nz / 2]),
                ([0, 0, 0], [nx / 2, ny, nz]),
            ];
            for (off, dims) in subs {
                let sub = Grid {
                    origin: full.origin + Vec3::new(off[0] as Real, off[1] as Real, off[2] as Real) * full.cell,
                    cell: full.cell,
                    dims,
                };
                let ls = fractions(&mesh, &sub);
                let mut err: Real = 0.0;
                for k in 0..dims[2] {
                    for j in 0..dims[1] {
                        for i in 0..dims[0] {
                            let f = lf[full.index(i + off[0], j + off[1], k + off[2])];
                            err = err.max((ls[sub.index(i, j, k)] - f).abs());
                        }
                    }
                }
                println!("{name}: sub-grid at {off:?} of {dims:?}: max |Δλ| = {err:.1e}");
                assert!(err <= 1e-14, "{name}: sub-grid {off:?} {dims:?} differs by {err:e}");
            }
        }
    }

    #[test]
    fn l_shape_per_cell_exact() {
        let (mesh, boxes) = l_shape(Vec3::new(0.017, -0.033, 0.051), 0.61, 0.43);
        assert_closed(&mesh);
        let (lo, hi) = mesh.bounds();
        for cell in [0.0613, 0.1, 0.25] {
            let grid = Grid::covering(lo - 0.3, hi + 0.2, cell);
            let l = fractions(&mesh, &grid);
            let b0 = box_fractions(&grid, boxes[0].0, boxes[0].1);
            let b1 = box_fractions(&grid, boxes[1].0, boxes[1].1);
            let want: Vec<Real> = b0.iter().zip(&b1).map(|(a, b)| a + b).collect();
            let err = max_diff(&l, &want);
            let partial = want.iter().filter(|&&w| w > 0.0 && w < 1.0).count();
            println!(
                "L-shape h = {cell}: {} cells, {partial} partial, max error {err:.1e}",
                l.len()
            );
            assert!(err < 1e-12, "h = {cell}: max error {err:e}");
            assert!(partial > 20);
        }
    }

    #[test]
    fn independent_of_thread_count() {
        let mesh = load_stl("Rock.stl");
        let (lo, hi) = mesh.bounds();
        let grid = Grid::covering(lo, hi, (hi - lo).max_element() / 23.0);
        let run = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| volume_fractions(&mesh, &grid))
        };
        let one = run(1);
        for n in [2, 3, 7] {
            assert!(
                one.iter().zip(run(n)).all(|(a, b)| a.to_bits() == b.to_bits()),
                "{n} threads"
            );
        }
    }

    #[test]
    fn moments_converge_quadratically() {
        let (a, b, c) = (1.0, 0.7, 0.45);
        let q = Quat::from_axis_angle(Vec3::new(0.41, 0.29, -0.86).normalize(), 1.234);
        let t = Vec3::new(0.0317, -0.0213, 0.0119);
        let half = Vec3::new(a, b, c) / 2.0;
        let mesh = box_mesh(-half, half).map(|v| q * v + t);
        let vol = a * b * c;
        let rot = glam::DMat3::from_quat(q);
        let cov_exact =
            rot * glam::DMat3::from_diagonal(Vec3::new(a * a, b * b, c * c) * (vol / 12.0)) * rot.transpose();
        let norm =
            |m: glam::DMat3| (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt();
        let (lo, hi) = mesh.bounds();
        let mut rows = Vec::new();
        println!("      h    centroid err  ratio   2nd-moment rel err  ratio");
        for level in 0..4 {
            let h = 0.125 / (1 << level) as Real;
            let grid = Grid::covering(lo, hi, h);
            let l = fractions(&mesh, &grid);
            let [nx, ny, nz] = grid.dims;
            let (mut m0, mut m1) = (0.0, Vec3::ZERO);
            let mut m2 = glam::DMat3::ZERO;
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let w = l[grid.index(i, j, k)] * h * h * h;
                        if w > 0.0 {
                            let p = grid.cell_centre(i, j, k) - t;
                            m0 += w;
                            m1 += w * p;
                            m2 += glam::DMat3::from_cols(p * p.x, p * p.y, p * p.z) * w;
                        }
                    }
                }
            }
            assert!((m0 - vol).abs() < 1e-12 * vol);
            let centroid = m1 / m0;
            let cov =
                m2 - glam::DMat3::from_cols(centroid * centroid.x, centroid * centroid.y, centroid * centroid.z) * m0;
            let e1 = centroid.length();
            let e2 = norm(cov - cov_exact) / norm(cov_exact);
            let r = |e: Real, k: usize| {
                rows.last().map_or(String::from("    -"), |p: &(Real, Real)| {
                    format!("{:5.2}", [p.0, p.1][k] / e)
                })
            };
            println!("{h:9.5}  {e1:12.3e}  {}   {e2:18.3e}  {}", r(e1, 0), r(e2, 1));
            rows.push((e1, e2));
        }
        for w in rows.windows(2) {
            let r2 = w[0].1 / w[1].1;
            assert!((3.0..5.5).contains(&r2), "second-moment error ratio {r2}");
        }
        let r1 = rows[0].0 / rows[3].0;
        assert!(r1 > 16.0, "centroid error fell only by {r1} over three halvings");
    }

    #[test]
    fn alumina_monte_carlo_cross_check() {
        let mesh = load_stl("Alumina.stl");
        let (lo, hi) = mesh.bounds();
        let grid = Grid::covering(lo, hi, (hi - lo).max_element() / 17.0);
        let l = fractions(&mesh, &grid);
        let mut partial: Vec<usize> = (0..l.len()).filter(|&c| l[c] > 0.15 && l[c] < 0.85).collect();
        partial.sort_by(|&a, &b| l[a].total_cmp(&l[b]));
        let picks: Vec<usize> = (0..5).map(|s| partial[s * (partial.len() - 1) / 4]).collect();
        let [nx, ny, _] = grid.dims;
        let mut rng = Rng(12345);
        let n = 20_000;
        for c in picks {
            let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
            let corner = grid.origin + Vec3::new(i as Real, j as Real, k as Real) * grid.cell;
            let hits = (0..n)
                .filter(|_| {
                    let u = Vec3::new(rng.next(), rng.next(), rng.next());
                    mesh.contains(corner + u * grid.cell)
                })
                .count();
            let p = hits as Real / n as Real;
            let se = (l[c] * (1.0 - l[c]) / n as Real).sqrt();
            println!(
                "cell ({i:2}, {j:2}, {k:2}): λ = {:.5}, Monte Carlo {p:.5} ± {se:.5} ({:+.2} σ)",
                l[c],
                (p - l[c]) / se
            );
            assert!((p - l[c]).abs() < 4.0 * se, "cell {c}: λ {} vs Monte Carlo {p}", l[c]);
        }
    }

    /// A benchmark, not a test: `cargo test --release -p talus-core rock_timing -- --ignored --nocapture`.
    #[test]
    #[ignore = "benchmark"]
    fn rock_timing() {
        let mesh = load_stl("Rock.stl");
        let (lo, hi) = mesh.bounds();
        let grid = Grid::covering(lo, hi, (hi - lo).max_element() / 50.0);
        let _ = volume_fractions(&mesh, &grid); // warm up
        let reps = 20;
        let start = Instant::now();
        let mut total = 0.0;
        for _ in 0..reps {
            total += volume_fractions(&mesh, &grid).iter().sum::<Real>();
        }
        let dt = start.elapsed().as_secs_f64() / reps as Real;
        println!(
            "Rock.stl: {} triangles, grid {:?} = {} cells: {:.3} ms per call ({} threads), Σλ = {:.3}",
            mesh.triangles.len(),
            grid.dims,
            grid.cell_count(),
            dt * 1e3,
            rayon::current_num_threads(),
            total / reps as Real
        );
    }
}
