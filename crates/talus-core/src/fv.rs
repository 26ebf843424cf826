//! Finite-volume meshes for the CFD coupling, and the solid fraction λ of a body in their cells.
//!
//! A mesh is OpenFOAM's polyhedral description (docs/cfd-coupling.md): points, faces (point
//! loops, counter-clockwise seen from the owner's outside, i.e. the normal points out of the
//! owner), each face's owner cell, and the neighbour cell of each internal face (the first
//! `neighbour.len()` faces). Cells are arbitrary polyhedra, faces need not be planar.
//!
//! Each cell is cut into tetrahedra (cell centre, face centre, and each edge of the face), as
//! OpenFOAM itself measures cell volumes: the tetrahedra of neighbouring cells meet on the same
//! triangles (both use the face's centre), so together they tile the mesh exactly, and the solid
//! volume a body leaves in each cell sums, over all cells, to the body's volume. A convex body's
//! part in a tetrahedron is the body clipped by the tetrahedron's four planes, exact to round-off
//! (`geometry::convex::overlap_planes`).

use crate::geometry::convex::{overlap_planes, ClipScratch, ConvexPolyhedron};
use crate::{Quat, Real, Vec3};

/// A polyhedral finite-volume mesh.
#[derive(Clone, Debug)]
pub struct PolyMesh {
    /// Point positions.
    pub points: Vec<Vec3>,
    /// Each face's point loop (normal, by the right-hand rule, out of its owner).
    pub faces: Vec<Vec<u32>>,
    /// Owner cell of each face.
    pub owner: Vec<u32>,
    /// Neighbour cell of each internal face (faces `0..neighbour.len()`).
    pub neighbour: Vec<u32>,
    /// Faces of each cell, as (face, whether the cell is its owner).
    cell_faces: Vec<Vec<(u32, bool)>>,
    /// Face centres (mean of the face's points) and cell centres (mean of the face centres).
    face_centre: Vec<Vec3>,
    cell_centre: Vec<Vec3>,
    /// Each cell's volume and volume centroid (from its tetrahedra), and the largest distance
    /// from its centre to one of its points.
    cell_volume: Vec<Real>,
    cell_centroid: Vec<Vec3>,
    cell_reach: Vec<Real>,
    /// The outward face planes (n, n·x) of each convex cell with planar faces,
    /// `planes[plane_start[c]..plane_start[c + 1]]` (empty for other cells): such a cell is
    /// clipped whole, not tetrahedron by tetrahedron.
    plane_start: Vec<u32>,
    planes: Vec<(Vec3, Real)>,
}

/// The solid a body leaves in one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellFraction {
    /// The cell.
    pub cell: u32,
    /// λ: solid volume over cell volume, in [0, 1].
    pub lambda: Real,
    /// Solid volume in the cell [m³].
    pub volume: Real,
    /// Centroid of the solid in the cell.
    pub centroid: Vec3,
}

impl PolyMesh {
    /// A mesh from OpenFOAM's lists; `Err` names the first index out of range or a face with
    /// fewer than 3 points.
    pub fn new(points: Vec<Vec3>, faces: Vec<Vec<u32>>, owner: Vec<u32>, neighbour: Vec<u32>) -> Result<Self, String> {
        if owner.len() != faces.len() {
            return Err(format!("{} faces but {} owners", faces.len(), owner.len()));
        }
        if neighbour.len() > faces.len() {
            return Err(format!("{} neighbours for {} faces", neighbour.len(), faces.len()));
        }
        if let Some(p) = points.iter().position(|p| !p.is_finite()) {
            return Err(format!("point {p} is not finite"));
        }
        let n_cells = owner
            .iter()
            .chain(&neighbour)
            .map(|&c| c as usize + 1)
            .max()
            .unwrap_or(0);
        let mut cell_faces = vec![Vec::new(); n_cells];
        for (f, face) in faces.iter().enumerate() {
            if face.len() < 3 {
                return Err(format!("face {f} has {} points", face.len()));
            }
            if let Some(&p) = face.iter().find(|&&p| p as usize >= points.len()) {
                return Err(format!("face {f} names point {p} of {}", points.len()));
            }
            cell_faces[owner[f] as usize].push((f as u32, true));
            if let Some(&nb) = neighbour.get(f) {
                cell_faces[nb as usize].push((f as u32, false));
            }
        }
        let face_centre: Vec<Vec3> = faces
            .iter()
            .map(|f| f.iter().map(|&p| points[p as usize]).sum::<Vec3>() / f.len() as Real)
            .collect();
        let cell_centre = cell_faces
            .iter()
            .map(|fs| fs.iter().map(|&(f, _)| face_centre[f as usize]).sum::<Vec3>() / fs.len().max(1) as Real)
            .collect();
        let mut m = PolyMesh {
            points,
            faces,
            owner,
            neighbour,
            cell_faces,
            face_centre,
            cell_centre,
            cell_volume: Vec::new(),
            cell_centroid: Vec::new(),
            cell_reach: Vec::new(),
            plane_start: vec![0],
            planes: Vec::new(),
        };
        for c in 0..n_cells {
            let (mut v, mut moment) = (0.0, Vec3::ZERO);
            m.tets(c, |a, b, p, q| {
                let t = tet_volume(a, b, p, q);
                v += t;
                moment += t * 0.25 * (a + b + p + q);
            });
            m.cell_volume.push(v);
            m.cell_centroid
                .push(if v != 0.0 { moment / v } else { m.cell_centre[c] });
            let reach = m
                .cell_points(c)
                .map(|x| x.distance(m.cell_centre[c]))
                .fold(0.0, Real::max);
            m.cell_reach.push(reach);
            let planes = m.convex_planes(c, reach);
            m.planes.extend(planes);
            m.plane_start.push(m.planes.len() as u32);
        }
        Ok(m)
    }

    /// The points of cell `c`'s faces (repeated where faces share them).
    fn cell_points(&self, c: usize) -> impl Iterator<Item = Vec3> + '_ {
        self.cell_faces[c]
            .iter()
            .flat_map(move |&(f, _)| self.faces[f as usize].iter().map(move |&p| self.points[p as usize]))
    }

    /// The outward planes of cell `c` when its faces are planar and the cell convex (to 1e-10
    /// of its reach); empty otherwise.
    fn convex_planes(&self, c: usize, reach: Real) -> Vec<(Vec3, Real)> {
        let tol = 1e-10 * reach;
        let mut out = Vec::with_capacity(self.cell_faces[c].len());
        for &(f, owned) in &self.cell_faces[c] {
            let loop_ = &self.faces[f as usize];
            let b = self.face_centre[f as usize];
            // Newell's normal: out of the owner
            let mut n = Vec3::ZERO;
            for k in 0..loop_.len() {
                let (p, q) = (
                    self.points[loop_[k] as usize],
                    self.points[loop_[(k + 1) % loop_.len()] as usize],
                );
                n += (p - b).cross(q - b);
            }
            let len = n.length();
            if len.is_nan() || len <= 0.0 {
                return Vec::new();
            }
            let n = if owned { n / len } else { -n / len };
            let d = n.dot(b);
            if loop_.iter().any(|&p| (n.dot(self.points[p as usize]) - d).abs() > tol) {
                return Vec::new();
            }
            out.push((n, d));
        }
        if self.cell_points(c).any(|x| out.iter().any(|(n, d)| n.dot(x) - d > tol)) {
            return Vec::new();
        }
        out
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cell_faces.len()
    }

    /// Calls `f(a, b, p, q)` for each tetrahedron of `cell`: its centre a, a face centre b and an
    /// edge p → q of that face, oriented so that the triangle (b, p, q) faces out of the cell (the
    /// signed volume is positive for a cell star-shaped about its centre).
    fn tets(&self, cell: usize, mut f: impl FnMut(Vec3, Vec3, Vec3, Vec3)) {
        let a = self.cell_centre[cell];
        for &(face, owned) in &self.cell_faces[cell] {
            let loop_ = &self.faces[face as usize];
            let b = self.face_centre[face as usize];
            let m = loop_.len();
            for k in 0..m {
                let (p, q) = (self.points[loop_[k] as usize], self.points[loop_[(k + 1) % m] as usize]);
                // the face's normal points out of its owner: seen from outside, p → q turns
                // counter-clockwise, so (b, p, q) winds outward for the owner, inward for the
                // neighbour
                if owned {
                    f(a, b, p, q);
                } else {
                    f(a, b, q, p);
                }
            }
        }
    }

    /// Volume of each cell (the sum of its tetrahedra).
    pub fn cell_volumes(&self) -> &[Real] {
        &self.cell_volume
    }

    /// The largest distance from each cell's centre to one of its points.
    pub fn cell_reaches(&self) -> &[Real] {
        &self.cell_reach
    }

    /// Centre of each cell (the mean of its face centres, the apex of its tetrahedra).
    pub fn cell_centres(&self) -> &[Vec3] {
        &self.cell_centre
    }

    /// The solid fraction of a convex body posed by (`q`, `t`) (a body-frame point p lands at
    /// q p + t) in each of `cells` it reaches, with the solid's volume and centroid; cells it
    /// misses are left out. `scratch`: the clipper's working space. `Err` names a cell index
    /// beyond the mesh.
    pub fn solid_fractions(
        &self,
        body: &ConvexPolyhedron,
        (q, t): (Quat, Vec3),
        cells: impl IntoIterator<Item = u32>,
        scratch: &mut ClipScratch,
    ) -> Result<Vec<CellFraction>, String> {
        let inv = q.inverse();
        let centre = q * body.centre + t;
        let r = body.bounding_radius;
        // the body's inscribed sphere about its centre: what lies within it is solid
        let r_in = body
            .faces
            .iter()
            .map(|f| f.offset - f.normal.dot(body.centre))
            .fold(Real::INFINITY, Real::min)
            .max(0.0)
            * (1.0 - 1e-12);
        let mut out = Vec::new();
        for cell in cells {
            let c = cell as usize;
            if c >= self.n_cells() {
                return Err(format!("cell {cell} is beyond the mesh's {} cells", self.n_cells()));
            }
            let (cell_volume, reach) = (self.cell_volume[c], self.cell_reach[c]);
            let d = self.cell_centre[c].distance(centre);
            if d > r + reach || cell_volume <= 0.0 {
                continue;
            }
            if d + reach <= r_in {
                out.push(CellFraction {
                    cell,
                    lambda: 1.0,
                    volume: cell_volume,
                    centroid: self.cell_centroid[c],
                });
                continue;
            }
            let planes = &self.planes[self.plane_start[c] as usize..self.plane_start[c + 1] as usize];
            let (solid, moment) = if planes.is_empty() {
                self.tet_solid(c, body, (q, t), (centre, r, r_in), scratch)
            } else {
                // a convex cell: the body clipped by its planes, in the body's frame
                let local: Vec<(Vec3, Real)> = planes.iter().map(|&(n, dd)| (inv * n, dd - n.dot(t))).collect();
                match overlap_planes(body, &local, scratch) {
                    Some(o) => (o.volume, o.volume * (q * o.centroid + t)),
                    None => (0.0, Vec3::ZERO),
                }
            };
            if solid > 0.0 {
                out.push(CellFraction {
                    cell,
                    lambda: (solid / cell_volume).min(1.0),
                    volume: solid,
                    centroid: moment / solid,
                });
            }
        }
        Ok(out)
    }
}

impl PolyMesh {
    /// The solid volume and its first moment in cell `c`, tetrahedron by tetrahedron (a cell
    /// that is not convex, or whose faces are not planar). `sphere`: the body's centre in the
    /// world, its bounding and its inscribed radius.
    fn tet_solid(
        &self,
        c: usize,
        body: &ConvexPolyhedron,
        (q, t): (Quat, Vec3),
        (centre, r, r_in): (Vec3, Real, Real),
        scratch: &mut ClipScratch,
    ) -> (Real, Vec3) {
        let inv = q.inverse();
        let (mut solid, mut moment) = (0.0, Vec3::ZERO);
        self.tets(c, |a, b, p, qv| {
            let v = tet_volume(a, b, p, qv);
            // the tetrahedron's bounding sphere against the body's spheres
            let m = 0.25 * (a + b + p + qv);
            let rt = [a, b, p, qv].iter().map(|x| x.distance(m)).fold(0.0, Real::max);
            let dm = m.distance(centre);
            if dm > r + rt || v == 0.0 {
                return;
            }
            if dm + rt <= r_in {
                solid += v;
                moment += v * m;
                return;
            }
            let corners = [a, b, p, qv].map(|x| inv * (x - t));
            // wholly inside the body (every corner behind every face): all of it is solid
            if corners
                .iter()
                .all(|x| body.faces.iter().all(|f| f.normal.dot(*x) <= f.offset))
            {
                solid += v;
                moment += v * m;
                return;
            }
            // wholly in front of one face: none of it is
            if body
                .faces
                .iter()
                .any(|f| corners.iter().all(|x| f.normal.dot(*x) > f.offset))
            {
                return;
            }
            // the tetrahedron's four planes, outward, in the body's frame
            let planes = [[0, 2, 1, 3], [0, 1, 3, 2], [0, 3, 2, 1], [1, 2, 3, 0]].map(|[i, j, k, o]| {
                let n = (corners[j] - corners[i]).cross(corners[k] - corners[i]);
                // outward: away from the opposite corner
                let n = if n.dot(corners[o] - corners[i]) > 0.0 { -n } else { n };
                (n, n.dot(corners[i]))
            });
            // a tetrahedron of negative volume (a cell not star-shaped about its centre)
            // counts negative, as it does in the cell's volume
            if let Some(o) = overlap_planes(body, &planes, scratch) {
                let w = o.volume.copysign(v);
                solid += w;
                moment += w * (q * o.centroid + t);
            }
        });
        (solid, moment)
    }
}

/// Signed volume of the tetrahedron with apex a over the triangle (b, c, d): positive when a
/// lies behind the triangle, seen from the side its normal (c − b) × (d − b) points to.
fn tet_volume(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Real {
    (c - b).cross(d - b).dot(b - a) / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::mass_properties;
    use crate::mesh::primitives::icosphere;
    use crate::rng::Rng;

    /// An n × n × n hex mesh of [0, 1]³ with its inner points moved at random by up to
    /// `jitter` of a cell (so faces are not planar), in OpenFOAM's lists.
    fn hex_mesh(n: usize, jitter: Real, seed: u64) -> PolyMesh {
        let mut rng = Rng::new(seed);
        let id = |i: usize, j: usize, k: usize| (i + (n + 1) * (j + (n + 1) * k)) as u32;
        let h = 1.0 / n as Real;
        let mut points = Vec::new();
        for k in 0..=n {
            for j in 0..=n {
                for i in 0..=n {
                    let inner = |x: usize| x > 0 && x < n;
                    let mut p = Vec3::new(i as Real, j as Real, k as Real) * h;
                    if inner(i) && inner(j) && inner(k) {
                        p += Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * (jitter * h);
                    }
                    points.push(p);
                }
            }
        }
        let cell = |i: usize, j: usize, k: usize| (i + n * (j + n * k)) as u32;
        let (mut internal, mut boundary) = (Vec::new(), Vec::new());
        // faces normal to x, y and z: the loop counter-clockwise seen from +axis
        for k in 0..n {
            for j in 0..n {
                for i in 0..=n {
                    let f = vec![id(i, j, k), id(i, j + 1, k), id(i, j + 1, k + 1), id(i, j, k + 1)];
                    push_face(&mut internal, &mut boundary, f, i, n, |x| cell(x, j, k));
                }
            }
        }
        for k in 0..n {
            for j in 0..=n {
                for i in 0..n {
                    let f = vec![id(i, j, k), id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j, k)];
                    push_face(&mut internal, &mut boundary, f, j, n, |y| cell(i, y, k));
                }
            }
        }
        for k in 0..=n {
            for j in 0..n {
                for i in 0..n {
                    let f = vec![id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k)];
                    push_face(&mut internal, &mut boundary, f, k, n, |z| cell(i, j, z));
                }
            }
        }
        let mut faces = Vec::new();
        let (mut owner, mut neighbour) = (Vec::new(), Vec::new());
        for (f, o, nb) in internal {
            faces.push(f);
            owner.push(o);
            neighbour.push(nb);
        }
        for (f, o) in boundary {
            faces.push(f);
            owner.push(o);
        }
        PolyMesh::new(points, faces, owner, neighbour).unwrap()
    }

    /// A face at layer `l` along its axis (its loop counter-clockwise seen from +axis): between
    /// cells l − 1 (owner, the normal points out of it) and l, or on the boundary (reversed at
    /// l = 0, where the only cell is on the + side).
    #[allow(clippy::type_complexity)]
    fn push_face(
        internal: &mut Vec<(Vec<u32>, u32, u32)>,
        boundary: &mut Vec<(Vec<u32>, u32)>,
        mut f: Vec<u32>,
        l: usize,
        n: usize,
        cell: impl Fn(usize) -> u32,
    ) {
        if l == 0 {
            f.reverse();
            boundary.push((f, cell(0)));
        } else if l == n {
            boundary.push((f, cell(n - 1)));
        } else {
            internal.push((f, cell(l - 1), cell(l)));
        }
    }

    /// On a Cartesian hex mesh, λ per cell from the tetrahedra of the cells equals the colour
    /// function `talus lambda` computes from the surface (`mesh::lambda`) for the same posed
    /// body: two exact methods, one answer.
    #[test]
    fn on_a_cartesian_mesh_the_cells_lambda_is_talus_lambdas() {
        let n = 10;
        let mesh = hex_mesh(n, 0.0, 1);
        let grid = crate::mesh::lambda::Grid {
            origin: Vec3::ZERO,
            cell: 1.0 / n as Real,
            dims: [n, n, n],
        };
        let sc = &mut ClipScratch::default();
        let ico = icosphere(1, 0.31);
        let body = ConvexPolyhedron::from_mesh(&ico).unwrap();
        let q = Quat::from_axis_angle(Vec3::new(0.3, -0.5, 0.8).normalize(), 0.77);
        let t = Vec3::new(0.52, 0.46, 0.49);
        let posed = crate::mesh::TriMesh {
            vertices: ico.vertices.iter().map(|v| q * *v + t).collect(),
            triangles: ico.triangles.clone(),
        };
        let want = crate::mesh::lambda::volume_fractions(&posed, &grid);
        let mut got = vec![0.0; n * n * n];
        for f in mesh
            .solid_fractions(&body, (q, t), 0..mesh.n_cells() as u32, sc)
            .unwrap()
        {
            got[f.cell as usize] = f.lambda;
        }
        let worst = got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
        assert!(worst < 1e-12, "largest λ difference {worst:e}");
        assert!(
            want.iter().filter(|&&l| l > 0.0 && l < 1.0).count() > 50,
            "cut cells are compared"
        );
    }

    #[test]
    fn the_solid_in_the_cells_sums_to_the_body() {
        let mesh = hex_mesh(8, 0.4, 3);
        let vols = mesh.cell_volumes();
        assert!(
            (vols.iter().sum::<Real>() - 1.0).abs() < 1e-14,
            "{}",
            vols.iter().sum::<Real>()
        );
        assert!(vols.iter().all(|&v| v > 0.0));
        let sc = &mut ClipScratch::default();
        let ico = icosphere(2, 0.27);
        let body = ConvexPolyhedron::from_mesh(&ico).unwrap();
        let mp = mass_properties(&ico);
        let mut rng = Rng::new(11);
        for _ in 0..5 {
            let axis = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalize();
            let q = Quat::from_axis_angle(axis, 6.0 * rng.uniform());
            let t = Vec3::new(0.3, 0.3, 0.3) + 0.4 * Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
            let fr = mesh
                .solid_fractions(&body, (q, t), 0..mesh.n_cells() as u32, sc)
                .unwrap();
            let solid: Real = fr.iter().map(|c| c.volume).sum();
            assert!(
                (solid / mp.volume - 1.0).abs() < 1e-12,
                "Σ λV = {solid}, body {}",
                mp.volume
            );
            println!(
                "sum of lambda V over the body volume, less 1: {:e}",
                solid / mp.volume - 1.0
            );
            let lv: Real = fr.iter().map(|c| c.lambda * vols[c.cell as usize]).sum();
            assert!((lv / mp.volume - 1.0).abs() < 1e-12);
            let centroid = fr.iter().map(|c| c.volume * c.centroid).sum::<Vec3>() / solid;
            assert!((centroid - (q * mp.centroid + t)).length() < 1e-12);
            assert!(fr.iter().all(|c| c.lambda > 0.0 && c.lambda <= 1.0));
            // the cells wholly inside are full
            let full = fr.iter().filter(|c| c.lambda > 1.0 - 1e-12).count();
            assert!(full >= 4 && full < fr.len(), "{full} of {} cells full", fr.len());
        }
    }

    /// Cost of λ (a benchmark, not a timed test): a 32³ mesh of jittered hexes and a convex
    /// body of 320 faces covering a tenth of it, every cell tried.
    #[test]
    #[ignore = "benchmark: cargo test --release -p talus-core --lib lambda_cost -- --ignored --nocapture"]
    fn lambda_cost() {
        let mesh = hex_mesh(32, 0.4, 5);
        let body = ConvexPolyhedron::from_mesh(&icosphere(2, 0.3)).unwrap();
        let sc = &mut ClipScratch::default();
        let pose = (
            Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            Vec3::splat(0.5),
        );
        let start = std::time::Instant::now();
        let mut reps = 0;
        let mut fr = Vec::new();
        while start.elapsed().as_secs_f64() < 2.0 {
            fr = mesh.solid_fractions(&body, pose, 0..mesh.n_cells() as u32, sc).unwrap();
            reps += 1;
        }
        let s = start.elapsed().as_secs_f64() / reps as Real;
        let cut = fr.iter().filter(|c| c.lambda < 1.0 - 1e-12).count();
        println!(
            "{} cells, {} with solid ({} cut, {} full): {:.3} ms per evaluation, {:.2} us per cell with solid",
            mesh.n_cells(),
            fr.len(),
            cut,
            fr.len() - cut,
            s * 1e3,
            s * 1e6 / fr.len() as Real
        );
    }

    #[test]
    fn bad_lists_are_refused() {
        let mesh = hex_mesh(2, 0.0, 1);
        let body = ConvexPolyhedron::from_mesh(&icosphere(0, 0.2)).unwrap();
        let err = mesh.solid_fractions(
            &body,
            (Quat::IDENTITY, Vec3::splat(0.5)),
            [3, 8],
            &mut ClipScratch::default(),
        );
        assert!(err.unwrap_err().contains("cell 8"));
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(PolyMesh::new(p.clone(), vec![vec![0, 1]], vec![0], vec![]).is_err());
        assert!(PolyMesh::new(p.clone(), vec![vec![0, 1, 5]], vec![0], vec![]).is_err());
        assert!(PolyMesh::new(p.clone(), vec![vec![0, 1, 2]], vec![], vec![]).is_err());
        assert!(PolyMesh::new(vec![Vec3::NAN; 3], vec![vec![0, 1, 2]], vec![0], vec![]).is_err());
    }
}
