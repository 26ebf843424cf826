//! Exact overlap geometry of convex polyhedra: the heart of the volumetric contact model
//! (`shared/docs/volumetric-model.md`, "Geometry of one contact" and "Computing V°, x_c and S").
//!
//! A body's closed triangle mesh becomes a [`ConvexPolyhedron`] once (coplanar triangles merged
//! into polygon faces, convexity checked). For one contact, [`overlap_convex`] clips body A (in
//! its own frame) by the face planes of body B (transformed into A's frame), remembering for each
//! face of the clipped polyhedron which body it lies on, and integrates over the result:
//!
//! - the overlap volume `V°` and its centroid `x_c`, by a fan of tetrahedra from an interior point;
//! - the vector area `S` = Σ over the faces on B's surface of (area × B's outward normal), which
//!   points from B into A. Faces lying on both surfaces at once (coplanar faces of A and B with
//!   the same orientation, e.g. the flush side faces of two stacked equal cubes) count half: the
//!   mean of the two one-sided limits, which keeps `S(A, B) = −S(B, A)` exact.
//!
//! [`overlap_halfspace`] does the same for a body against a solid half-space (a plane wall).
//!
//! Cost: only the faces of either body inside the slab where both reach along the line of
//! centres take part (see [`overlap_convex`]); two 320-face spheres in light contact clip a
//! piece of about ten faces of A by about fifteen planes of B.
//!
//! Robustness: a vertex closer to a cutting plane than [`CLIP_TOLERANCE`] × the size counts as
//! lying on it (so intersection points never come closer than that to kept vertices: near-parallel
//! faces and touching vertices or edges snap instead of making slivers); every crossing edge's
//! intersection point is computed once and shared by both faces that use the edge, so the clipped
//! polyhedron stays closed; faces with fewer than 3 vertices are dropped; a contact of zero volume
//! returns `None`. All loops run in index order (no hash maps), so results are deterministic.
//! Scratch buffers are kept per thread: a call allocates nothing once they have grown.

use crate::mesh::mass::mass_properties;
use crate::mesh::TriMesh;
use crate::{Quat, Real, Vec3};
use glam::DMat3;
use std::cell::RefCell;

/// Default convexity tolerance of [`ConvexPolyhedron::from_mesh`], relative to the bounding
/// radius: a vertex more than this in front of a face plane makes the mesh non-convex, and
/// adjacent triangles whose corners lie within it of each other's plane are merged into one face.
pub const CONVEX_TOLERANCE: Real = 1e-9;

/// Clipping tolerance, relative to the smaller bounding radius of the two bodies: a vertex closer
/// than this to a cutting plane counts as lying on it. Far above f64 round-off at that size
/// (~1e-16), far below any physical overlap.
pub const CLIP_TOLERANCE: Real = 1e-12;

/// Margin (relative to the smaller bounding radius) by which the first, virtual, cutting plane
/// stands off B: far above [`CLIP_TOLERANCE`], far below the size of a contact.
const VIRTUAL_MARGIN: Real = 1e-8;

/// One polygon face of a [`ConvexPolyhedron`].
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Unit outward normal.
    pub normal: Vec3,
    /// Plane offset: `normal · x = offset` on the face.
    pub offset: Real,
    /// Corner indices into [`ConvexPolyhedron::vertices`], counter-clockwise seen from outside,
    /// without collinear corners.
    pub vertices: Vec<u32>,
}

/// A convex polyhedron with coplanar triangles merged into polygon faces (an icosahedron has 20
/// faces whatever its triangulation; a cube 6).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexPolyhedron {
    /// Corner positions (only corners of faces: vertices inside a face or on a straight edge are
    /// dropped).
    pub vertices: Vec<Vec3>,
    /// Polygon faces with their planes.
    pub faces: Vec<Face>,
    /// Largest distance from [`Self::centre`] to a vertex.
    pub bounding_radius: Real,
    /// Centroid of the solid (an interior point; centre of the bounding sphere).
    pub centre: Vec3,
    /// Faces around each vertex: those of vertex v are `vertex_faces[vertex_faces_start[v]..
    /// vertex_faces_start[v + 1]]`, in increasing order.
    vertex_faces: Vec<u32>,
    vertex_faces_start: Vec<u32>,
}

impl ConvexPolyhedron {
    /// From a closed mesh (as checked by `mesh::repair::build`); `Err(reason)` if the mesh is
    /// not convex (some vertex more than [`CONVEX_TOLERANCE`] × the bounding radius in front of a
    /// face plane).
    pub fn from_mesh(mesh: &TriMesh) -> Result<Self, String> {
        Self::from_mesh_with_tolerance(mesh, CONVEX_TOLERANCE)
    }

    /// True when [`Self::from_mesh`] succeeds.
    pub fn is_convex(mesh: &TriMesh) -> bool {
        Self::from_mesh(mesh).is_ok()
    }

    /// [`Self::from_mesh`] with a chosen relative tolerance (for meshes whose coordinates were
    /// rounded, e.g. an STL file with 6 decimals, where flat faces are flat only to ~1e-6).
    pub fn from_mesh_with_tolerance(mesh: &TriMesh, rel_tol: Real) -> Result<Self, String> {
        let nt = mesh.triangles.len();
        if nt < 4 {
            return Err(format!("{nt} triangles cannot close a solid"));
        }
        let mp = mass_properties(mesh);
        if !mp.volume.is_finite() || mp.volume <= 0.0 || !mp.centroid.is_finite() {
            return Err(format!("the mesh encloses no volume (volume {:e})", mp.volume));
        }
        let centre = mp.centroid;
        let size = mesh.bounding_radius(centre);
        let tol = rel_tol * size;

        // Triangle planes.
        let mut tri_n = Vec::with_capacity(nt);
        let mut tri_area = Vec::with_capacity(nt);
        for t in 0..nt {
            let [a, b, c] = mesh.corners(t);
            let cr = (b - a).cross(c - a);
            tri_area.push(0.5 * cr.length());
            tri_n.push(cr.normalize_or_zero());
        }

        // Adjacency: directed edges (from, to, triangle), sorted; the neighbour across a→b is the
        // triangle holding b→a.
        let mut edges: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * nt);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                edges.push((tri[k], tri[(k + 1) % 3], t as u32));
            }
        }
        edges.sort_unstable();
        let across = |from: u32, to: u32| -> Result<u32, String> {
            match edges.binary_search_by(|e| (e.0, e.1).cmp(&(to, from))) {
                Ok(i) => Ok(edges[i].2),
                Err(_) => Err(format!("edge {from}-{to} has no opposite edge: the mesh is not closed")),
            }
        };
        for w in edges.windows(2) {
            if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
                return Err(format!("edge {}-{} is used twice in one direction", w[0].0, w[0].1));
            }
        }

        // Grow planar regions from seeds in order of decreasing area (a good triangle's plane,
        // never a sliver's, decides), against the seed's plane (no drift along curved surfaces).
        let mut order: Vec<u32> = (0..nt as u32).collect();
        order.sort_by(|&i, &j| tri_area[j as usize].total_cmp(&tri_area[i as usize]).then(i.cmp(&j)));
        let mut group = vec![u32::MAX; nt];
        let mut groups: Vec<Vec<u32>> = Vec::new();
        for &seed in &order {
            if group[seed as usize] != u32::MAX {
                continue;
            }
            let g = groups.len() as u32;
            let n = tri_n[seed as usize];
            let o = n.dot(mesh.corners(seed as usize)[0]);
            let mut members = vec![seed];
            group[seed as usize] = g;
            let mut i = 0;
            while i < members.len() {
                let t = members[i] as usize;
                i += 1;
                let tri = mesh.triangles[t];
                for k in 0..3 {
                    let u = across(tri[k], tri[(k + 1) % 3])? as usize;
                    if group[u] == u32::MAX
                        && tri_n[u].dot(n) > 0.0
                        && mesh.corners(u).iter().all(|p| (n.dot(*p) - o).abs() <= tol)
                    {
                        group[u] = g;
                        members.push(u as u32);
                    }
                }
            }
            groups.push(members);
        }

        // Boundary loop of each region: its directed edges whose opposite lies in another region.
        let mut loops: Vec<Vec<u32>> = Vec::with_capacity(groups.len());
        let mut bnd: Vec<(u32, u32)> = Vec::new();
        for (g, members) in groups.iter().enumerate() {
            bnd.clear();
            for &t in members {
                let tri = mesh.triangles[t as usize];
                for k in 0..3 {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    if group[across(a, b)? as usize] != g as u32 {
                        bnd.push((a, b));
                    }
                }
            }
            bnd.sort_unstable();
            if bnd.windows(2).any(|w| w[0].0 == w[1].0) {
                return Err(format!(
                    "the flat face grown from triangle {} is not a simple polygon: the mesh is not convex",
                    members[0]
                ));
            }
            let mut lp = Vec::with_capacity(bnd.len());
            let first = bnd[0].0;
            let mut cur = first;
            loop {
                lp.push(cur);
                let i = bnd
                    .binary_search_by(|e| e.0.cmp(&cur))
                    .map_err(|_| format!("face grown from triangle {} has an open boundary", members[0]))?;
                cur = bnd[i].1;
                if cur == first || lp.len() > bnd.len() {
                    break;
                }
            }
            if lp.len() != bnd.len() {
                return Err(format!(
                    "the flat face grown from triangle {} has a hole or several boundaries: the mesh is not convex",
                    members[0]
                ));
            }
            loops.push(lp);
        }

        // Corners shared by exactly two faces lie on a straight edge between them: drop them
        // from both (keeps the two faces' shared edge identical).
        let nv = mesh.vertices.len();
        let mut face_count = vec![0u32; nv];
        for lp in &loops {
            for &v in lp {
                face_count[v as usize] += 1;
            }
        }
        for lp in loops.iter_mut() {
            lp.retain(|&v| face_count[v as usize] != 2);
            if lp.len() < 3 {
                return Err("a face degenerates to fewer than 3 corners".to_string());
            }
        }

        // Compact the corners, in order of first appearance.
        let mut remap = vec![u32::MAX; nv];
        let mut vertices = Vec::new();
        for lp in loops.iter_mut() {
            for v in lp.iter_mut() {
                if remap[*v as usize] == u32::MAX {
                    remap[*v as usize] = vertices.len() as u32;
                    vertices.push(mesh.vertices[*v as usize]);
                }
                *v = remap[*v as usize];
            }
        }

        // Planes (Newell's normal of the loop; offset: mean over its corners), then convexity:
        // every mesh vertex behind or within tol of every face plane, every face flat within tol.
        let mut faces = Vec::with_capacity(loops.len());
        for (f, lp) in loops.into_iter().enumerate() {
            let mut nrm = Vec3::ZERO;
            for k in 0..lp.len() {
                let p = vertices[lp[k] as usize];
                let q = vertices[lp[(k + 1) % lp.len()] as usize];
                nrm += (p - centre).cross(q - centre);
            }
            let normal = nrm.normalize_or_zero();
            if normal == Vec3::ZERO {
                return Err(format!("face {f} has zero area"));
            }
            let offset = lp.iter().map(|&v| normal.dot(vertices[v as usize])).sum::<Real>() / lp.len() as Real;
            for (i, p) in mesh.vertices.iter().enumerate() {
                let d = normal.dot(*p) - offset;
                if d > tol {
                    return Err(format!(
                        "vertex {i} lies {d:e} in front of the plane of face {f} (tolerance {tol:e}): the mesh is \
                         not convex"
                    ));
                }
            }
            for &v in &groups[f] {
                for p in mesh.corners(v as usize) {
                    let d = (normal.dot(p) - offset).abs();
                    if d > tol {
                        return Err(format!(
                            "face {f} is not flat: a corner is {d:e} off its plane (tolerance {tol:e})"
                        ));
                    }
                }
            }
            faces.push(Face {
                normal,
                offset,
                vertices: lp,
            });
        }
        let bounding_radius = vertices.iter().map(|v| v.distance(centre)).fold(0.0, Real::max);
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (f, face) in faces.iter().enumerate() {
            pairs.extend(face.vertices.iter().map(|&v| (v, f as u32)));
        }
        pairs.sort_unstable();
        let mut vertex_faces_start = vec![0u32; vertices.len() + 1];
        for &(v, _) in &pairs {
            vertex_faces_start[v as usize + 1] += 1;
        }
        for v in 0..vertices.len() {
            vertex_faces_start[v + 1] += vertex_faces_start[v];
        }
        Ok(ConvexPolyhedron {
            vertices,
            faces,
            bounding_radius,
            centre,
            vertex_faces: pairs.into_iter().map(|p| p.1).collect(),
            vertex_faces_start,
        })
    }
}

/// The overlap region P = A ∩ B of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Overlap volume V°.
    pub volume: Real,
    /// Centroid x_c of the overlap region.
    pub centroid: Vec3,
    /// Vector area S = Σ over the faces of P lying on B's surface of (area × B's outward
    /// normal): it points from B into A (the direction of the force on A). |S| = A_c. Faces on
    /// both surfaces (coplanar, same orientation) count half.
    pub area_vector: Vec3,
}

/// Overlap of A (in its own frame) with B posed by (rotation `q`, translation `t`): B's point
/// `p_B` lands at `q·p_B + t` in A's frame. `None` when they do not overlap (or the overlap volume
/// is 0). Results in A's frame.
///
/// Early exits, in order: bounding spheres; B's bounding sphere against every face plane of A,
/// and B's exact support against the face plane of A that faces it most; both bodies' exact
/// supports along the line of centres u (separating-axis tests on those axes). Then P lies in the
/// slab lo ≤ u·x ≤ hi (lo: B's lowest point along u, hi: A's highest): only the faces of A
/// reaching above lo are loaded, and cut first by the plane u·x = lo; only the faces of B reaching
/// below hi are clipped by, the deepest first, each skipped when its plane misses the bounding
/// sphere of the piece left, and ending the search when the piece lies wholly outside it (the
/// face-normal test on B's side). Edge–edge axes are not tested apart: the clipping finds those
/// separations itself (the piece vanishes).
pub fn overlap_convex(a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3) -> Option<Overlap> {
    CLIPPER.with(|c| {
        let mut c = c.borrow_mut();
        if c.clip_pair(a, b, q, t) {
            c.integrate()
        } else {
            None
        }
    })
}

/// Overlap of a convex polyhedron (in its frame) with the solid half-space {x : n·x < d} (`n`
/// unit, given in the same frame): P is the part of the body in the half-space, S = (cap area) ×
/// n.
pub fn overlap_halfspace(a: &ConvexPolyhedron, n: Vec3, d: Real) -> Option<Overlap> {
    CLIPPER.with(|c| {
        let mut c = c.borrow_mut();
        if c.clip_halfspace(a, n, d) {
            c.integrate()
        } else {
            None
        }
    })
}

thread_local! {
    static CLIPPER: RefCell<Clipper> = RefCell::new(Clipper::default());
}

/// Which body's surface a face of the clipped polyhedron lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tag {
    /// Face `k` of A.
    A(u32),
    /// Face `k` of B (0 for a half-space).
    B(u32),
    /// A face of A coplanar with a face of B, same orientation: on both surfaces.
    Shared,
    /// The plane near B's support plane, normal to the line of centres, that bounds the search
    /// first (clipped away by B's planes: no face of P keeps it).
    Virtual,
}

/// A face of the polyhedron being clipped: `len` corner indices from `start` in the index
/// buffer; its plane normal (A's or B's, in A's frame).
#[derive(Clone, Copy, Debug)]
struct WFace {
    start: u32,
    len: u32,
    tag: Tag,
    normal: Vec3,
}

enum Clip {
    /// The plane cuts nothing away.
    Unchanged,
    /// Part of the polyhedron was cut away.
    Cut,
    /// Nothing (of positive volume) is left.
    Empty,
}

/// Scratch buffers of the clipping (double-buffered; reused between calls).
#[derive(Default)]
struct Clipper {
    verts: Vec<Vec3>,
    idx: Vec<u32>,
    faces: Vec<WFace>,
    verts2: Vec<Vec3>,
    idx2: Vec<u32>,
    faces2: Vec<WFace>,
    /// Per new vertex: on the cutting plane.
    on: Vec<bool>,
    dist: Vec<Real>,
    remap: Vec<u32>,
    /// Crossing edges (lo, hi) → new vertex.
    cross: Vec<(u32, u32, u32)>,
    /// Directed boundary edges of the cap.
    cap: Vec<(u32, u32)>,
    cap_used: Vec<bool>,
    /// Faces of B to clip by.
    planes: Vec<u32>,
    /// Faces of A to load.
    cand: Vec<u32>,
    /// Planes of B by depth.
    order: Vec<(Real, u32)>,
}

impl Clipper {
    /// Loads A as the polyhedron to clip.
    fn load(&mut self, a: &ConvexPolyhedron) {
        self.verts.clear();
        self.verts.extend_from_slice(&a.vertices);
        self.idx.clear();
        self.faces.clear();
        for k in 0..a.faces.len() {
            self.push_face_of(a, k);
        }
    }

    /// Loads the faces of A listed in `self.cand`, with just their corners.
    fn load_faces(&mut self, a: &ConvexPolyhedron) {
        self.verts.clear();
        self.idx.clear();
        self.faces.clear();
        self.remap.clear();
        self.remap.resize(a.vertices.len(), u32::MAX);
        for &k in &self.cand {
            let f = &a.faces[k as usize];
            self.faces.push(WFace {
                start: self.idx.len() as u32,
                len: f.vertices.len() as u32,
                tag: Tag::A(k),
                normal: f.normal,
            });
            for &v in &f.vertices {
                let r = &mut self.remap[v as usize];
                if *r == u32::MAX {
                    *r = self.verts.len() as u32;
                    self.verts.push(a.vertices[v as usize]);
                }
                self.idx.push(*r);
            }
        }
    }

    /// Appends face k of A to the polyhedron being clipped.
    fn push_face_of(&mut self, a: &ConvexPolyhedron, k: usize) {
        let f = &a.faces[k];
        self.faces.push(WFace {
            start: self.idx.len() as u32,
            len: f.vertices.len() as u32,
            tag: Tag::A(k as u32),
            normal: f.normal,
        });
        self.idx.extend_from_slice(&f.vertices);
    }

    /// Clips A by all of B's planes; false when the overlap is empty.
    fn clip_pair(&mut self, a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3) -> bool {
        let (ra, rb) = (a.bounding_radius, b.bounding_radius);
        let cb = q * b.centre + t;
        if (cb - a.centre).length_squared() >= (ra + rb) * (ra + rb) {
            return false;
        }
        let eps = CLIP_TOLERANCE * ra.min(rb);
        let qi = q.inverse();

        // A's planes against B's bounding sphere; the exact support of B for the best one.
        let mut best = (Real::NEG_INFINITY, 0usize);
        for (k, f) in a.faces.iter().enumerate() {
            let s = f.normal.dot(cb) - f.offset;
            if s >= rb {
                return false;
            }
            if s > best.0 {
                best = (s, k);
            }
        }
        {
            let f = &a.faces[best.1];
            let m = qi * f.normal;
            let shift = f.normal.dot(t) - f.offset;
            let lowest = b.vertices.iter().map(|v| m.dot(*v)).fold(Real::INFINITY, Real::min) + shift;
            if lowest >= -eps {
                return false;
            }
        }

        // The slab along the line of centres u where both bodies reach: lo = B's lowest point
        // along u, hi = A's highest (a separating-axis test on u too). P lies in lo ≤ u·x ≤ hi.
        // - Only faces of A with a corner above lo can bound P: load just those, and clip first
        //   by the plane u·x = lo (moved VIRTUAL_MARGIN away from B, so that it never passes
        //   through a vertex of P: B's planes then clip its face away entirely). The piece of A
        //   left is small for the planes of B.
        // - Only faces of B with a corner below hi can bound P: clip by just those. (Where B's
        //   face k misses the half-space u·x ≤ hi, its plane is redundant for B ∩ {u·x ≤ hi} as
        //   long as that is not empty, and A lies in it; removing such planes one at a time
        //   keeps the others' faces missing it.)
        let u = match (cb - a.centre).normalize_or_zero() {
            Vec3::ZERO => Vec3::X,
            u => u,
        };
        let margin = VIRTUAL_MARGIN * ra.min(rb);
        let ub = qi * u;
        let ut = u.dot(t);
        self.dist.clear();
        let mut hi = Real::NEG_INFINITY;
        for p in &a.vertices {
            let h = u.dot(*p);
            hi = hi.max(h);
            self.dist.push(h);
        }
        let mut lo = Real::INFINITY;
        self.planes.clear();
        for (v, p) in b.vertices.iter().enumerate() {
            let h = ub.dot(*p) + ut;
            lo = lo.min(h);
            if h <= hi + margin {
                let (s, e) = (b.vertex_faces_start[v] as usize, b.vertex_faces_start[v + 1] as usize);
                self.planes.extend_from_slice(&b.vertex_faces[s..e]);
            }
        }
        if hi - lo <= eps {
            return false;
        }
        self.planes.sort_unstable();
        self.planes.dedup();
        let lo = lo - margin;
        self.cand.clear();
        for v in 0..a.vertices.len() {
            if self.dist[v] >= lo - eps {
                let (s, e) = (a.vertex_faces_start[v] as usize, a.vertex_faces_start[v + 1] as usize);
                self.cand.extend_from_slice(&a.vertex_faces[s..e]);
            }
        }
        self.cand.sort_unstable();
        self.cand.dedup();
        self.load_faces(a);
        if let Clip::Empty = self.clip(-u, -lo, Tag::Virtual, eps) {
            return false;
        }

        // Those planes of B that reach the piece's bounding sphere (tested in B's frame,
        // rotating only those that pass); the sphere shrinks with every cut.
        let (mut cc, mut cr) = self.bounding_sphere();
        let mut cc_b = qi * (cc - t);
        let rot = DMat3::from_quat(q);
        self.order.clear();
        for &k in &self.planes {
            let f = &b.faces[k as usize];
            self.order.push((f.normal.dot(cc_b) - f.offset, k));
        }
        self.order
            .sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        for i in 0..self.order.len() {
            let k = self.order[i].1 as usize;
            let f = &b.faces[k];
            let s = f.normal.dot(cc_b) - f.offset;
            if s - cr > eps {
                return false;
            }
            if s + cr < -eps {
                continue;
            }
            let n = rot * f.normal;
            let o = f.offset + n.dot(t);
            match self.clip(n, o, Tag::B(k as u32), eps) {
                Clip::Empty => return false,
                Clip::Unchanged => {}
                Clip::Cut => {
                    (cc, cr) = self.bounding_sphere();
                    cc_b = qi * (cc - t);
                }
            }
        }
        true
    }

    /// Clips A by the plane n·x = d, keeping n·x < d; false when nothing is left.
    fn clip_halfspace(&mut self, a: &ConvexPolyhedron, n: Vec3, d: Real) -> bool {
        let len = n.length();
        if !len.is_finite() || len <= 0.0 || !d.is_finite() {
            return false;
        }
        let (n, d) = (n / len, d / len);
        let s = n.dot(a.centre) - d;
        let eps = CLIP_TOLERANCE * a.bounding_radius;
        if s - a.bounding_radius > -eps {
            return false;
        }
        if s + a.bounding_radius < -eps {
            self.load(a);
            return true;
        }
        // Only the faces with a corner in the half-space.
        self.cand.clear();
        for (v, p) in a.vertices.iter().enumerate() {
            if n.dot(*p) - d <= eps {
                let (s, e) = (a.vertex_faces_start[v] as usize, a.vertex_faces_start[v + 1] as usize);
                self.cand.extend_from_slice(&a.vertex_faces[s..e]);
            }
        }
        if self.cand.is_empty() {
            return false;
        }
        self.cand.sort_unstable();
        self.cand.dedup();
        self.load_faces(a);
        !matches!(self.clip(n, d, Tag::B(0), eps), Clip::Empty)
    }

    /// Centre (vertex mean) and radius of a sphere holding the current polyhedron.
    fn bounding_sphere(&self) -> (Vec3, Real) {
        // Over all of `verts` (a lingering unused vertex only makes the bound looser).
        let c = self.verts.iter().copied().sum::<Vec3>() / self.verts.len() as Real;
        let mut r2: Real = 0.0;
        for v in &self.verts {
            let d2 = v.distance_squared(c);
            if d2 > r2 {
                r2 = d2;
            }
        }
        (c, r2.sqrt())
    }

    /// Mean of the face corners (with repetition): a point inside the convex polyhedron, so that
    /// the fan of tetrahedra from it has no cancellation (a kept vertex whose faces were all
    /// dropped may linger in `verts`, far away).
    fn corner_mean(&self) -> Vec3 {
        self.idx.iter().map(|&v| self.verts[v as usize]).sum::<Vec3>() / self.idx.len().max(1) as Real
    }

    /// Clips the current polyhedron by the plane n·x = o (keeping n·x ≤ o); the cap gets `tag`.
    fn clip(&mut self, n: Vec3, o: Real, tag: Tag, eps: Real) -> Clip {
        let Clipper {
            verts,
            idx,
            faces,
            verts2,
            idx2,
            faces2,
            on,
            dist,
            remap,
            cross,
            cap,
            cap_used,
            ..
        } = self;
        dist.clear();
        let (mut n_in, mut n_out) = (0usize, 0usize);
        for v in verts.iter() {
            let mut d = n.dot(*v) - o;
            if d.abs() <= eps {
                d = 0.0;
            } else if d < 0.0 {
                n_in += 1;
            } else {
                n_out += 1;
            }
            dist.push(d);
        }
        if n_out == 0 {
            if n_in < verts.len() && tag != Tag::Virtual {
                // Faces of A lying in the plane, same orientation: on both surfaces.
                for f in faces.iter_mut() {
                    if matches!(f.tag, Tag::A(_))
                        && f.normal.dot(n) > 0.0
                        && idx[f.start as usize..(f.start + f.len) as usize]
                            .iter()
                            .all(|&v| dist[v as usize] == 0.0)
                    {
                        f.tag = Tag::Shared;
                    }
                }
            }
            return Clip::Unchanged;
        }
        if n_in == 0 {
            return Clip::Empty;
        }

        // Kept vertices keep their order.
        verts2.clear();
        on.clear();
        remap.clear();
        for (v, &d) in verts.iter().zip(dist.iter()) {
            if d <= 0.0 {
                remap.push(verts2.len() as u32);
                verts2.push(*v);
                on.push(d == 0.0);
            } else {
                remap.push(u32::MAX);
            }
        }

        cross.clear();
        idx2.clear();
        faces2.clear();
        cap.clear();
        for f in faces.iter() {
            let start = idx2.len();
            let face = &idx[f.start as usize..(f.start + f.len) as usize];
            let mut vb = face[face.len() - 1];
            let mut db = dist[vb as usize];
            for &next in face {
                let (va, da) = (vb, db);
                vb = next;
                db = dist[vb as usize];
                if da <= 0.0 {
                    idx2.push(remap[va as usize]);
                }
                if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                    let key = (va.min(vb), va.max(vb));
                    let x = match cross.iter().find(|c| (c.0, c.1) == key) {
                        Some(c) => c.2,
                        None => {
                            let (vi, vo, di, dn) = if da < 0.0 { (va, vb, da, db) } else { (vb, va, db, da) };
                            let (pi, po) = (verts[vi as usize], verts[vo as usize]);
                            let p = pi + (po - pi) * (di / (di - dn));
                            let x = verts2.len() as u32;
                            verts2.push(p);
                            on.push(true);
                            cross.push((key.0, key.1, x));
                            x
                        }
                    };
                    idx2.push(x);
                }
            }
            let m = idx2.len() - start;
            if m < 3 {
                idx2.truncate(start);
                continue;
            }
            let mut tag_f = f.tag;
            let corners = &idx2[start..];
            if matches!(tag_f, Tag::A(_))
                && tag != Tag::Virtual
                && f.normal.dot(n) > 0.0
                && corners.iter().all(|&v| on[v as usize])
            {
                tag_f = Tag::Shared;
            }
            let mut u = corners[m - 1];
            for &w in corners {
                if on[u as usize] && on[w as usize] {
                    cap.push((w, u));
                }
                u = w;
            }
            faces2.push(WFace {
                start: start as u32,
                len: m as u32,
                tag: tag_f,
                normal: f.normal,
            });
        }

        // Cap: the boundary edges in the plane, less pairs used both ways (an edge in the plane
        // between two kept faces, or the rim of a face lying in the plane), chained into loops.
        cap_used.clear();
        cap_used.resize(cap.len(), false);
        for i in 0..cap.len() {
            if cap_used[i] {
                continue;
            }
            let rev = (cap[i].1, cap[i].0);
            if let Some(j) = (i + 1..cap.len()).find(|&j| !cap_used[j] && cap[j] == rev) {
                cap_used[i] = true;
                cap_used[j] = true;
            }
        }
        for s in 0..cap.len() {
            if cap_used[s] {
                continue;
            }
            cap_used[s] = true;
            let start = idx2.len();
            let first = cap[s].0;
            idx2.push(first);
            let mut to = cap[s].1;
            let mut closed = false;
            loop {
                if to == first {
                    closed = true;
                    break;
                }
                idx2.push(to);
                match (0..cap.len()).find(|&j| !cap_used[j] && cap[j].0 == to) {
                    Some(j) => {
                        cap_used[j] = true;
                        to = cap[j].1;
                    }
                    None => break,
                }
            }
            let m = idx2.len() - start;
            if closed && m >= 3 {
                faces2.push(WFace {
                    start: start as u32,
                    len: m as u32,
                    tag,
                    normal: n,
                });
            } else {
                idx2.truncate(start);
            }
        }

        std::mem::swap(verts, verts2);
        std::mem::swap(idx, idx2);
        std::mem::swap(faces, faces2);
        if faces.len() < 4 {
            Clip::Empty
        } else {
            Clip::Cut
        }
    }

    /// Volume, centroid and B-side vector area of the current polyhedron.
    fn integrate(&self) -> Option<Overlap> {
        if self.faces.is_empty() || self.verts.is_empty() {
            return None;
        }
        let r = self.corner_mean();
        let mut vol6 = 0.0;
        let mut moment = Vec3::ZERO;
        let mut s = Vec3::ZERO;
        for f in &self.faces {
            let c = &self.idx[f.start as usize..(f.start + f.len) as usize];
            let p0 = self.verts[c[0] as usize] - r;
            let mut area2 = Vec3::ZERO;
            for k in 1..c.len() - 1 {
                let p1 = self.verts[c[k] as usize] - r;
                let p2 = self.verts[c[k + 1] as usize] - r;
                let cr = p1.cross(p2);
                let v6 = p0.dot(cr);
                vol6 += v6;
                moment += v6 * (p0 + p1 + p2);
                area2 += (p1 - p0).cross(p2 - p0);
            }
            let w = match f.tag {
                Tag::A(_) => continue,
                Tag::B(_) | Tag::Virtual => 0.5,
                Tag::Shared => 0.25,
            };
            s += f.normal * (w * f.normal.dot(area2));
        }
        let volume = vol6 / 6.0;
        if !volume.is_finite() || volume <= 0.0 {
            return None;
        }
        let centroid = r + moment / (4.0 * vol6);
        if !centroid.is_finite() || !s.is_finite() {
            return None;
        }
        Some(Overlap {
            volume,
            centroid,
            area_vector: s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mass::tests::{box_mesh, icosahedron};
    use crate::mesh::repair;
    use std::collections::BTreeMap;
    use std::f64::consts::{FRAC_PI_4, PI};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    fn vrel(a: Vec3, b: Vec3, scale: f64) -> f64 {
        (a - b).length() / scale
    }

    fn poly(m: &TriMesh) -> ConvexPolyhedron {
        ConvexPolyhedron::from_mesh(m).unwrap()
    }

    /// A cube of edge 1 centred at the origin.
    fn cube() -> TriMesh {
        box_mesh(1.0, 1.0, 1.0).map(|v| v - Vec3::splat(0.5))
    }

    fn read_stl(name: &str) -> TriMesh {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shapes/").to_string() + name;
        let text = std::fs::read_to_string(&path).unwrap();
        let mut corners = Vec::new();
        for line in text.lines() {
            if let Some(rest) = line.trim().strip_prefix("vertex") {
                let c: Vec<f64> = rest.split_whitespace().map(|x| x.parse().unwrap()).collect();
                corners.push(Vec3::new(c[0], c[1], c[2]));
            }
        }
        let raw: Vec<[Vec3; 3]> = corners.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        repair::build(&raw).unwrap().0
    }

    /// Icosahedron subdivided `k` times, projected onto the sphere of radius `r`.
    fn icosphere(k: u32, r: f64) -> TriMesh {
        let mut m = icosahedron();
        for _ in 0..k {
            let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
            let mut tris = Vec::new();
            let mut verts = m.vertices.clone();
            let mut midpoint = |a: u32, b: u32, verts: &mut Vec<Vec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    verts.push(0.5 * (verts[a as usize] + verts[b as usize]));
                    verts.len() as u32 - 1
                })
            };
            for &[a, b, c] in &m.triangles {
                let ab = midpoint(a, b, &mut verts);
                let bc = midpoint(b, c, &mut verts);
                let ca = midpoint(c, a, &mut verts);
                tris.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
            }
            m = TriMesh {
                vertices: verts,
                triangles: tris,
            };
        }
        m.map(|v| v.normalize() * r)
    }

    /// A fixed, generic rotation from three numbers.
    fn rot(a: f64, b: f64, c: f64) -> Quat {
        Quat::from_rotation_z(a) * Quat::from_rotation_y(b) * Quat::from_rotation_x(c)
    }

    /// Every face of A∩B with its tag, vector areas summed per kind: (A, B, Shared).
    fn per_kind_areas(c: &Clipper) -> (Vec3, Vec3, Vec3) {
        let (mut sa, mut sb, mut ss) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        for f in &c.faces {
            let ids = &c.idx[f.start as usize..(f.start + f.len) as usize];
            let p0 = c.verts[ids[0] as usize];
            let mut a2 = Vec3::ZERO;
            for k in 1..ids.len() - 1 {
                a2 += (c.verts[ids[k] as usize] - p0).cross(c.verts[ids[k + 1] as usize] - p0);
            }
            let v = f.normal * (0.5 * f.normal.dot(a2));
            match f.tag {
                Tag::A(_) => sa += v,
                Tag::B(_) | Tag::Virtual => sb += v,
                Tag::Shared => ss += v,
            }
        }
        (sa, sb, ss)
    }

    #[test]
    fn faces_are_merged_and_meshes_checked() {
        let c = poly(&box_mesh(1.0, 2.0, 3.0));
        assert_eq!(c.faces.len(), 6);
        assert_eq!(c.vertices.len(), 8);
        assert!(c.faces.iter().all(|f| f.vertices.len() == 4));
        assert!(rel(c.bounding_radius, 0.5 * 14f64.sqrt()) < 1e-12);
        let ico = poly(&icosahedron());
        assert_eq!((ico.faces.len(), ico.vertices.len()), (20, 12));
        let fine = icosphere(0, 1.0); // the icosahedron projected: 20 faces
        assert_eq!(poly(&fine).faces.len(), 20);
        let stl = read_stl("icosahedron.stl");
        let p = poly(&stl);
        assert_eq!(p.faces.len(), 20);
        let p = poly(&read_stl("polyhedron.stl"));
        assert_eq!(p.faces.len(), 320);
        let ico_stl = read_stl("icoSphere.stl");
        println!(
            "icoSphere.stl: {:?}",
            ConvexPolyhedron::from_mesh(&ico_stl).map(|p| p.faces.len())
        );
        for f in &p.faces {
            for v in &p.vertices {
                assert!(f.normal.dot(*v) - f.offset <= 1e-9 * p.bounding_radius);
            }
        }
        // Outward normals: every face plane has the centre behind it.
        assert!(p.faces.iter().all(|f| f.normal.dot(p.centre) < f.offset));
    }

    #[test]
    fn subdivided_flat_faces_merge_and_collinear_corners_go() {
        // A cube whose every face is split into 4 triangles around its centre, plus edge
        // midpoints (each face a fan of 8 triangles around the centre): still 6 faces, 8 corners.
        let mut tris: Vec<[Vec3; 3]> = Vec::new();
        let dirs = [Vec3::X, Vec3::Y, Vec3::Z];
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let n = dirs[axis] * sign;
                let u = dirs[(axis + 1) % 3];
                let w = n.cross(u);
                let c = n * 0.5;
                let ring: Vec<Vec3> = (0..8)
                    .map(|k| {
                        let ang = k as f64 * FRAC_PI_4;
                        let (x, y) = (ang.cos(), ang.sin());
                        let s = 0.5 / x.abs().max(y.abs());
                        c + u * (x * s) + w * (y * s)
                    })
                    .collect();
                for k in 0..8 {
                    tris.push([c, ring[k], ring[(k + 1) % 8]]);
                }
            }
        }
        let (m, _) = repair::build(&tris).unwrap();
        let p = poly(&m);
        assert_eq!(p.faces.len(), 6);
        assert_eq!(p.vertices.len(), 8);
        assert!(p.faces.iter().all(|f| f.vertices.len() == 4));
        let ov = overlap_convex(&p, &p, Quat::IDENTITY, Vec3::new(0.0, 0.0, 0.9)).unwrap();
        assert!(rel(ov.volume, 0.1) < 1e-12);
    }

    #[test]
    fn l_shape_is_not_convex() {
        let l2 = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)];
        let p = |i: usize, z: f64| Vec3::new(l2[i % 6].0, l2[i % 6].1, z);
        let mut tris = Vec::new();
        for k in 1..5 {
            tris.push([p(0, 0.0), p(k + 1, 0.0), p(k, 0.0)]);
            tris.push([p(0, 1.0), p(k, 1.0), p(k + 1, 1.0)]);
        }
        for k in 0..6 {
            tris.push([p(k, 0.0), p(k + 1, 0.0), p(k + 1, 1.0)]);
            tris.push([p(k, 0.0), p(k + 1, 1.0), p(k, 1.0)]);
        }
        let (m, _) = repair::build(&tris).unwrap();
        let err = ConvexPolyhedron::from_mesh(&m).unwrap_err();
        assert!(err.contains("not convex"), "{err}");
        assert!(!ConvexPolyhedron::is_convex(&m));
        assert!(ConvexPolyhedron::is_convex(&cube()));
        // Non-convex grains from the project's shapes.
        assert!(!ConvexPolyhedron::is_convex(&read_stl("Rock.stl")));
    }

    /// Overlap of two unit cubes, A = [-½,½]³, B = A moved by `t`, against the exact box.
    fn check_boxes(t: Vec3, expected_s: Vec3) {
        let a = poly(&cube());
        let ov = overlap_convex(&a, &a, Quat::IDENTITY, t).unwrap();
        let lo = Vec3::splat(-0.5).max(t - 0.5);
        let hi = Vec3::splat(0.5).min(t + 0.5);
        let e = hi - lo;
        let v = e.x * e.y * e.z;
        assert!(rel(ov.volume, v) < 1e-9, "{} vs {v}", ov.volume);
        assert!(
            vrel(ov.centroid, 0.5 * (lo + hi), e.min_element()) < 1e-9,
            "{:?}",
            ov.centroid
        );
        assert!(
            vrel(ov.area_vector, expected_s, expected_s.length()) < 1e-9,
            "{:?}",
            ov.area_vector
        );
    }

    #[test]
    fn cubes_face_to_face() {
        for delta in [0.1, 1e-3, 1e-6] {
            // Straight: the contact face is A's whole top face; the four side faces of P are on
            // both surfaces and cancel. S = −1·ẑ.
            check_boxes(Vec3::new(0.0, 0.0, 1.0 - delta), Vec3::new(0.0, 0.0, -1.0));
            // Shifted by (0.3, 0): contact rectangle 0.7×1; B's side face x = −0.2 lies inside A
            // (area δ·1, normal −x̂); the y faces are shared and cancel. S = (−δ, 0, −0.7).
            check_boxes(Vec3::new(0.3, 0.0, 1.0 - delta), Vec3::new(-delta, 0.0, -0.7));
            // Shifted by (0.3, 0.2): contact rectangle 0.7×0.8, B's faces x = −0.2 (area 0.8δ)
            // and y = −0.3 (area 0.7δ) inside A. S = (−0.8δ, −0.7δ, −0.56).
            check_boxes(
                Vec3::new(0.3, 0.2, 1.0 - delta),
                Vec3::new(-0.8 * delta, -0.7 * delta, -0.56),
            );
            // From below, shifted (−0.25, −0.4): S = (+0.6δ, +0.75δ, +0.45).
            check_boxes(
                Vec3::new(-0.25, -0.4, -1.0 + delta),
                Vec3::new(0.6 * delta, 0.75 * delta, 0.45),
            );
        }
        // A small box (1 × 0.6 × 1) under a big slab: S exactly the contact rectangle × (−ẑ).
        let a = poly(&box_mesh(1.0, 0.6, 1.0));
        let b = poly(&box_mesh(3.0, 3.0, 1.0));
        let delta = 0.05;
        let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(-1.0, -1.0, 1.0 - delta)).unwrap();
        assert!(rel(ov.volume, 0.6 * delta) < 1e-9);
        assert!(vrel(ov.centroid, Vec3::new(0.5, 0.3, 1.0 - 0.5 * delta), delta) < 1e-9);
        assert!(vrel(ov.area_vector, Vec3::new(0.0, 0.0, -0.6), 0.6) < 1e-12);
    }

    #[test]
    fn cube_edge_into_face() {
        // B = unit cube rotated 45° about y: its lowest edge runs along y at depth √2/2 below
        // its centre. Centre at (0, 0.25, ½ + √2/2 − δ): the edge is δ inside A's top face
        // (z = ½). P is a prism of length L = 0.75 (y from −0.25 to ½) over a right isosceles
        // triangle of height δ (width 2δ, area δ²): V = δ² L, centroid (0, 0.125, ½ − δ/3).
        // B-faces of P: the two slanted faces, δ√2·L each with normals (±1, 0, −1)/√2, summing
        // to (0, 0, −2δL); B's face y = −0.25 (normal −ŷ) cuts A: the triangle, area δ².
        // S = (0, −δ², −2δL).
        let a = poly(&cube());
        let q = Quat::from_rotation_y(FRAC_PI_4);
        for delta in [0.2, 1e-3, 1e-6] {
            let t = Vec3::new(0.0, 0.25, 0.5 + 0.5 * 2f64.sqrt() - delta);
            let ov = overlap_convex(&a, &a, q, t).unwrap();
            let l = 0.75;
            assert!(rel(ov.volume, delta * delta * l) < 1e-9, "{delta}: {}", ov.volume);
            // Across the prism to 1e-9 δ; along it (length 0.75) to 1e-9 of the size: round-off
            // in the corners (~1e-17 absolute) changes the end faces' areas by ~1e-11 at δ = 1e-6.
            let e = ov.centroid - Vec3::new(0.0, 0.125, 0.5 - delta / 3.0);
            assert!(
                e.x.abs().max(e.z.abs()) < 1e-9 * delta && e.y.abs() < 1e-9,
                "{delta} {ov:?}"
            );
            let s = Vec3::new(0.0, -delta * delta, -2.0 * delta * l);
            assert!(
                vrel(ov.area_vector, s, s.length()) < 1e-9,
                "{:?} vs {s:?}",
                ov.area_vector
            );
        }
    }

    #[test]
    fn cube_vertex_into_face() {
        // B = unit cube turned so that a body diagonal points down, lowest vertex δ (= h) below
        // A's top face. Cut by the plane at distance h from the vertex along the diagonal, the
        // corner is a tetrahedron with three perpendicular edges of length a = √3 h (the plane
        // x + y + z = a is a/√3 from the vertex): V = a³/6 = (√3/2) h³, centroid a/4·(1,1,1) in
        // corner axes, i.e. ¾h up the diagonal: z = ½ − h/4. S = the three right triangles (legs
        // a) with normals −e_i: −(a²/2)(1,1,1)_corner = −(a²/2)√3 ẑ = −(3√3/2) h² ẑ (= minus the
        // equilateral cap of side a√2). Valid while a ≤ 1.
        let a = poly(&cube());
        let q = Quat::from_rotation_z(0.7) * Quat::from_rotation_arc(Vec3::splat(-1.0).normalize(), -Vec3::Z);
        for h in [0.2, 1e-3, 1e-5] {
            let t = Vec3::new(0.05, -0.1, 0.5 + 0.5 * 3f64.sqrt() - h);
            let ov = overlap_convex(&a, &a, q, t).unwrap();
            let v = 0.5 * 3f64.sqrt() * h * h * h;
            assert!(rel(ov.volume, v) < 1e-9, "{h}: {} vs {v}", ov.volume);
            assert!(vrel(ov.centroid, Vec3::new(0.05, -0.1, 0.5 - 0.25 * h), h) < 1e-9);
            let s = Vec3::new(0.0, 0.0, -1.5 * 3f64.sqrt() * h * h);
            assert!(
                vrel(ov.area_vector, s, s.length()) < 1e-9,
                "{:?} vs {s:?}",
                ov.area_vector
            );
        }
    }

    /// Volume, centroid and section area of {x ∈ [0,a]×[0,b]×[0,c] : n·x < d}, |n| = 1, all
    /// n_i ≠ 0, by inclusion–exclusion over the corners of the orthant formulas
    /// vol = D³/(6 n₁n₂n₃), ∫x₁ = D⁴/(24 n₁²n₂n₃), area = D²/(2 n₁n₂n₃) (D = (d − n·corner)₊).
    fn box_cut(size: Vec3, n: Vec3, d: f64) -> (f64, Vec3, f64) {
        let (mut n, mut d) = (n, d);
        let mut flip = [false; 3];
        for i in 0..3 {
            if n[i] < 0.0 {
                d -= n[i] * size[i];
                n[i] = -n[i];
                flip[i] = true;
            }
        }
        let p = n.x * n.y * n.z;
        let (mut v, mut m, mut area) = (0.0, Vec3::ZERO, 0.0);
        for k in 0..8 {
            let e = Vec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64);
            let corner = e * size;
            let sign = if (k as u32).count_ones() % 2 == 0 { 1.0 } else { -1.0 };
            let dd = (d - n.dot(corner)).max(0.0);
            v += sign * dd.powi(3) / (6.0 * p);
            area += sign * dd * dd / (2.0 * p);
            for i in 0..3 {
                m[i] += sign * (corner[i] * dd.powi(3) / (6.0 * p) + dd.powi(4) / (24.0 * p * n[i]));
            }
        }
        for i in 0..3 {
            if flip[i] {
                m[i] = size[i] * v - m[i];
            }
        }
        (v, m / v, area)
    }

    #[test]
    fn crossed_edges() {
        // A = cube turned 45° about y (an edge along y on top, at height √2/2), B = cube turned
        // 45° about x (an edge along x underneath), B's centre at height √2 − δ: the edges
        // cross. No face normal separates them at a positive gap (only the edge–edge axis ẑ).
        // Overlap: h_B + |y| ≤ z ≤ h_A − |x|, i.e. |x| + |y| ≤ δ with thickness δ − |x| − |y|:
        // V = 4·δ³/6 = (2/3)δ³, centroid (0, 0, (h_A + h_B)/2) = (0, 0, √2/2 − δ/2). B-faces: its
        // two lower faces z = h_B ± y over triangles of projected area δ², normals (0, ±1, −1)/√2
        // and true area √2 δ²: S = (0, 0, −2δ²).
        let a = poly(&cube().map(|v| Quat::from_rotation_y(FRAC_PI_4) * v));
        let b = poly(&cube().map(|v| Quat::from_rotation_x(FRAC_PI_4) * v));
        let h = 2f64.sqrt();
        for gap in [1e-3, 1e-9, 0.0] {
            let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(0.0, 0.0, h + gap));
            assert!(ov.is_none_or(|o| o.volume < 1e-15), "{gap}: {ov:?}");
        }
        for delta in [0.1, 1e-3, 1e-6] {
            let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::new(0.0, 0.0, h - delta)).unwrap();
            assert!(rel(ov.volume, 2.0 / 3.0 * delta.powi(3)) < 1e-9, "{delta}: {ov:?}");
            assert!(vrel(ov.centroid, Vec3::new(0.0, 0.0, 0.5 * h - 0.5 * delta), delta) < 1e-9);
            let s = Vec3::new(0.0, 0.0, -2.0 * delta * delta);
            assert!(vrel(ov.area_vector, s, s.length()) < 1e-9, "{:?}", ov.area_vector);
        }
    }

    #[test]
    fn tilted_box_against_half_space() {
        let size = Vec3::new(1.0, 0.7, 0.4);
        let r = rot(0.4, -0.9, 1.3);
        let tr = Vec3::new(0.3, -0.2, 0.1);
        let posed = box_mesh(size.x, size.y, size.z).map(|v| r * v + tr);
        let a = poly(&posed);
        let n = Vec3::new(0.3, -0.2, 1.0).normalize();
        let (lo, hi) = posed
            .vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(n.dot(*v)), h.max(n.dot(*v)))
            });
        println!("box {size:?} tilted, half-space n·x < d: fraction of depth, V, rel. errors of V, x_c, S");
        for frac in [1e-4, 0.03, 0.2, 0.5, 0.77, 0.999] {
            let d = lo + frac * (hi - lo);
            let ov = overlap_halfspace(&a, n, d).unwrap();
            let nb = r.inverse() * n;
            let (v, c, area) = if frac < 0.5 {
                box_cut(size, nb, d - n.dot(tr))
            } else {
                // Past half: from the smaller complement (no cancellation in the sums).
                let (vc, cc, area) = box_cut(size, -nb, n.dot(tr) - d);
                let vb = size.x * size.y * size.z;
                (vb - vc, (0.5 * size * vb - cc * vc) / (vb - vc), area)
            };
            let c = r * c + tr;
            let ev = rel(ov.volume, v);
            let ec = vrel(ov.centroid, c, v.cbrt());
            let es = vrel(ov.area_vector, n * area, area);
            println!("{frac:8.4} {v:12.5e} {ev:9.2e} {ec:9.2e} {es:9.2e}");
            assert!(ev < 1e-9 && ec < 1e-9 && es < 1e-9);
        }
        assert!(overlap_halfspace(&a, n, lo).is_none());
        assert!(overlap_halfspace(&a, n, lo - 1.0).is_none());
        let all = overlap_halfspace(&a, n, hi + 1.0).unwrap();
        assert!(rel(all.volume, 0.28) < 1e-12 && all.area_vector == Vec3::ZERO);
        // Flush: the plane through a face, the box on the solid side: V = the box, the
        // coincident face on both surfaces counts half.
        let b = poly(&box_mesh(1.0, 1.0, 1.0));
        let ov = overlap_halfspace(&b, Vec3::Z, 1.0).unwrap();
        assert!(rel(ov.volume, 1.0) < 1e-12);
        assert!(vrel(ov.area_vector, Vec3::new(0.0, 0.0, 0.5), 1.0) < 1e-12);
        assert!(overlap_halfspace(&b, Vec3::Z, 0.0).is_none());
        assert!(overlap_halfspace(&b, -Vec3::Z, -1.0).is_none());
    }

    #[test]
    fn two_tetrahedra() {
        // A = {x, y, z ≥ 0, x + y + z ≤ 1}; B = A reflected through the point (0.3, 0.3, 0.3):
        // B = {x, y, z ≤ 0.6, x + y + z ≥ 0.8}. P = {0 ≤ x_i ≤ 0.6, 0.8 ≤ Σx ≤ 1}, V = V(1) −
        // V(0.8) with V(s) = s³/6 − 3(s − 0.6)³/6: V = (1 − 0.192 − 0.512 + 0.024)/6 = 0.32/6,
        // centroid (0.3, 0.3, 0.3) (P is symmetric under the reflection). B-faces: x_i = 0.6,
        // each {0.2 ≤ y + z ≤ 0.4} in the square: 0.08 − 0.02 = 0.06, normal +e_i; Σx = 0.8:
        // projected area 0.36 − 0.02 − 0.08 = 0.26, true area 0.26√3, normal −(1,1,1)/√3.
        // S = 0.06(1,1,1) − 0.26(1,1,1) = −0.2(1,1,1).
        let tet = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let raw_a = vec![
            [tet[0], tet[2], tet[1]],
            [tet[0], tet[1], tet[3]],
            [tet[0], tet[3], tet[2]],
            [tet[1], tet[2], tet[3]],
        ];
        let (ma, _) = repair::build(&raw_a).unwrap();
        let a = poly(&ma);
        for (k, q) in [Quat::IDENTITY, rot(0.3, 1.1, -0.4)].into_iter().enumerate() {
            // B in its own frame is −A rotated by q⁻¹; posed by (q, t = 0.6(1,1,1)).
            let raw_b: Vec<[Vec3; 3]> = raw_a
                .iter()
                .map(|t| [q.inverse() * -t[0], q.inverse() * -t[2], q.inverse() * -t[1]])
                .collect();
            let (mb, _) = repair::build(&raw_b).unwrap();
            let b = poly(&mb);
            let ov = overlap_convex(&a, &b, q, Vec3::splat(0.6)).unwrap();
            println!("tetrahedra, pose {k}: {ov:?}");
            assert!(rel(ov.volume, 0.32 / 6.0) < 1e-9);
            assert!(vrel(ov.centroid, Vec3::splat(0.3), 1.0) < 1e-9);
            assert!(vrel(ov.area_vector, Vec3::splat(-0.2), 0.2) < 1e-9);
        }
        // Centred reflection (through the centroid ¼(1,1,1)): the octahedron, V = 1/12, S = 0.
        let raw_b: Vec<[Vec3; 3]> = raw_a.iter().map(|t| [-t[0], -t[2], -t[1]]).collect();
        let b = poly(&repair::build(&raw_b).unwrap().0);
        let ov = overlap_convex(&a, &b, Quat::IDENTITY, Vec3::splat(0.5)).unwrap();
        assert!(rel(ov.volume, 1.0 / 12.0) < 1e-9);
        assert!(ov.area_vector.length() < 1e-12);
    }

    #[test]
    fn area_vector_closes_the_surface() {
        // S (the B side, shared faces half) = −(A side + half the shared faces), in many poses
        // of two cubes and of a cube with an icosahedron.
        let cubep = poly(&cube());
        let ico = poly(&icosahedron().map(|v| v * 0.4));
        let mut c = Clipper::default();
        let mut worst: f64 = 0.0;
        let mut n = 0;
        for i in 0..200 {
            let f = i as f64;
            let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
            let t = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()) * 0.9;
            for b in [&cubep, &ico] {
                if c.clip_pair(&cubep, b, q, t) {
                    let (sa, sb, ss) = per_kind_areas(&c);
                    let s = c.integrate().unwrap().area_vector;
                    assert!(vrel(s, sb + 0.5 * ss, 1.0) < 1e-15);
                    worst = worst.max((s + sa + 0.5 * ss).length());
                    n += 1;
                }
            }
        }
        // Cubes face to face with coincident side faces (shared faces present).
        assert!(c.clip_pair(&cubep, &cubep, Quat::IDENTITY, Vec3::new(0.3, 0.0, 0.9)));
        let (sa, sb, ss) = per_kind_areas(&c);
        assert!(ss.length() < 1e-15 && sa.length() > 0.1 && sb.length() > 0.1);
        worst = worst.max((sb + sa + ss).length());
        println!("closedness: {n} overlapping poses, worst |S + S_A| = {worst:e}");
        assert!(n > 100 && worst < 1e-12);
    }

    #[test]
    fn swapping_the_bodies() {
        let shapes = [
            poly(&cube()),
            poly(&icosahedron().map(|v| v * 0.4)),
            poly(&box_mesh(1.2, 0.5, 0.3)),
            poly(&icosphere(2, 0.6)),
        ];
        let mut worst = [0.0f64; 3];
        let mut n = 0;
        for i in 0..300 {
            let f = i as f64;
            let (a, b) = (&shapes[i % 4], &shapes[(i / 4) % 4]);
            let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
            let t = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()) * 0.8;
            let ab = overlap_convex(a, b, q, t);
            let qi = q.inverse();
            let ba = overlap_convex(b, a, qi, -(qi * t));
            match (ab, ba) {
                (Some(x), Some(y)) => {
                    n += 1;
                    worst[0] = worst[0].max(rel(x.volume, y.volume));
                    worst[1] = worst[1].max((x.centroid - (q * y.centroid + t)).length());
                    worst[2] = worst[2].max((x.area_vector + q * y.area_vector).length());
                }
                (None, None) => {}
                (x, y) => panic!("pose {i}: {x:?} vs {y:?}"),
            }
        }
        println!(
            "swap symmetry over {n} overlapping poses: worst rel dV {:e}, |dx_c| {:e}, |S_ab + S_ba| {:e}",
            worst[0], worst[1], worst[2]
        );
        assert!(n > 100);
        assert!(worst.iter().all(|&w| w < 1e-12));
        // Cubes with coincident side faces: still exactly opposite (shared faces count half).
        let c = &shapes[0];
        let t = Vec3::new(0.3, 0.0, 0.9);
        let x = overlap_convex(c, c, Quat::IDENTITY, t).unwrap();
        let y = overlap_convex(c, c, Quat::IDENTITY, -t).unwrap();
        assert!((x.area_vector + y.area_vector).length() < 1e-15);
    }

    #[test]
    fn icosphere_lens_converges() {
        // Two equal spheres of radius R at centre distance d: lens volume π(4R + d)(2R − d)²/12,
        // rim disc area πa², a² = R² − d²/4. Faceted spheres are smaller than their circumsphere:
        // compare with spheres of the same volume; average over 6 random pose pairs.
        println!("icosphere lens, d = 1.8 R_eq: k, faces, mean rel. error of V and |S|, max |S×axis|/|S|");
        let mut errs = Vec::new();
        for k in 1..=4 {
            let m = icosphere(k, 1.0);
            let vol = mass_properties(&m).volume;
            let req = (3.0 * vol / (4.0 * PI)).cbrt();
            let d = 1.8 * req;
            let v_exact = PI * (4.0 * req + d) * (2.0 * req - d).powi(2) / 12.0;
            let s_exact = PI * (req * req - 0.25 * d * d);
            let (mut ev, mut es, mut ang) = (0.0, 0.0, 0.0f64);
            let poses = 6;
            for j in 0..poses {
                let f = j as f64;
                let qa = rot(0.3 + f, 1.7 * f, -0.2 * f);
                let p = poly(&m.map(|v| qa * v));
                let axis = Vec3::new(f.sin(), f.cos(), 0.3 * f - 0.7).normalize();
                let q = rot(1.1 * f, 0.4 - f, 0.9 * f + 0.1);
                let ov = overlap_convex(&p, &p, q, axis * d).unwrap();
                ev += rel(ov.volume, v_exact) / poses as f64;
                es += rel(ov.area_vector.length(), s_exact) / poses as f64;
                ang = ang.max(ov.area_vector.normalize().cross(-axis).length());
            }
            println!("{k} {:5} {ev:10.3e} {es:10.3e} {ang:10.3e}", m.triangles.len());
            errs.push((ev, es));
        }
        for w in errs.windows(2) {
            assert!(w[1].0 < w[0].0 && w[1].1 < w[0].1, "{errs:?}");
        }
        assert!(errs[3].0 < 0.01 && errs[3].1 < 0.01, "{errs:?}");
    }

    #[test]
    fn separated_and_touching() {
        let c = poly(&cube());
        let ico = poly(&icosahedron().map(|v| v * 0.4));
        // Far apart; bounding spheres overlapping but separated by a face plane.
        assert!(overlap_convex(&c, &c, Quat::IDENTITY, Vec3::new(3.0, 0.0, 0.0)).is_none());
        assert!(overlap_convex(&c, &c, Quat::IDENTITY, Vec3::new(1.05, 0.2, 0.3)).is_none());
        // Exactly touching: face on face, face on shifted face, edge on face, vertex on face,
        // edge on edge.
        let s2 = 0.5 * 2f64.sqrt();
        let s3 = 0.5 * 3f64.sqrt();
        let qv = Quat::from_rotation_arc(Vec3::splat(-1.0).normalize(), -Vec3::Z);
        let qe = Quat::from_rotation_y(FRAC_PI_4);
        let qz = Quat::from_rotation_z(FRAC_PI_4);
        let touching = [
            (Quat::IDENTITY, Vec3::new(0.0, 0.0, 1.0)),
            (Quat::IDENTITY, Vec3::new(0.3, 0.7, 1.0)),
            (Quat::IDENTITY, Vec3::new(1.0, 1.0, 1.0)),
            (qe, Vec3::new(0.0, 0.1, 0.5 + s2)),
            (qv, Vec3::new(0.1, 0.2, 0.5 + s3)),
            (qz * qe, Vec3::new(0.5 + s2, 0.0, 0.5 + s2) * 1.0),
        ];
        for (q, t) in touching {
            for (a, b, q, t) in [(&c, &c, q, t), (&c, &c, q.inverse(), -(q.inverse() * t))] {
                let ov = overlap_convex(a, b, q, t);
                assert!(ov.is_none() || ov.unwrap().volume < 1e-14, "{ov:?}");
            }
        }
        // Creeping through contact: continuous, no NaN, zero before.
        let mut last = 0.0;
        for k in 0..200 {
            let gap = 1e-9 * (100.0 - k as f64);
            let t = Vec3::new(0.1, 0.2, 0.4 + 0.4 * 1.902_113_032_590_307 + gap);
            let ov = overlap_convex(&c, &ico, rot(0.2, 0.3, 0.4), t);
            let v = ov.map_or(0.0, |o| {
                assert!(o.volume.is_finite() && o.centroid.is_finite() && o.area_vector.is_finite());
                o.volume
            });
            assert!(v >= last * (1.0 - 1e-9), "{k}: {v} < {last}");
            last = v;
        }
    }

    #[test]
    fn near_parallel_and_degenerate_poses() {
        // Faces tilted by tiny angles, vertices on vertices, edges on edges: finite, close to the
        // aligned result, and the two orders agree.
        let c = poly(&cube());
        let delta = 0.01;
        for ang in [0.0, 1e-15, 1e-12, 1e-9, 1e-6] {
            for q in [Quat::from_rotation_x(ang), rot(ang, -ang, 0.5 * ang)] {
                for t in [
                    Vec3::new(0.0, 0.0, 1.0 - delta),
                    Vec3::new(1.0, 0.0, 1.0 - delta),
                    Vec3::new(1.0 - delta, 1.0 - delta, 1.0 - delta),
                ] {
                    let ov = overlap_convex(&c, &c, q, t);
                    let qi = q.inverse();
                    let o2 = overlap_convex(&c, &c, qi, -(qi * t));
                    let e = (Vec3::ONE - t.abs()).max(Vec3::ZERO);
                    let v = e.x * e.y * e.z;
                    if v == 0.0 {
                        assert!(ov.is_none_or(|o| o.volume < 1e-6 * delta), "{ov:?}");
                        continue;
                    }
                    let (ov, o2) = (ov.unwrap(), o2.unwrap());
                    assert!(
                        rel(ov.volume, v) < 10.0 * ang / delta + 1e-9,
                        "{ang} {t:?}: {}",
                        ov.volume
                    );
                    assert!(rel(o2.volume, ov.volume) < 1e-9);
                    assert!(ov.centroid.is_finite() && ov.area_vector.is_finite());
                }
            }
        }
        // Random fuzz with poses snapped to coarse values (many exact coincidences).
        let ico = poly(&icosahedron().map(|v| v * 0.5));
        let vico = mass_properties(&icosahedron().map(|v| v * 0.5)).volume;
        for i in 0..2000 {
            let f = i as f64;
            let snap = |x: f64| (x * 4.0).round() / 4.0;
            let q = rot(
                snap(f.sin() * 3.0) * FRAC_PI_4,
                snap((0.7 * f).cos() * 2.0) * FRAC_PI_4,
                0.0,
            );
            let t = Vec3::new(snap((0.31 * f).sin()), snap((0.17 * f).cos()), snap((0.53 * f).sin())) * 1.2;
            for (a, b, vmin) in [(&c, &c, 1.0), (&c, &ico, 1.0), (&ico, &c, 1.0), (&ico, &ico, vico)] {
                // Closed clipped surface (no cap lost), and the same volume either way round.
                let mut cl = Clipper::default();
                if cl.clip_pair(a, b, q, t) {
                    let (sa, sb, ss) = per_kind_areas(&cl);
                    assert!((sa + sb + ss).length() < 1e-12, "{i}: open clipped surface");
                }
                let qi = q.inverse();
                let (x, y) = (overlap_convex(a, b, q, t), overlap_convex(b, a, qi, -(qi * t)));
                let (vx, vy) = (x.map_or(0.0, |o| o.volume), y.map_or(0.0, |o| o.volume));
                assert!((vx - vy).abs() <= 1e-12 * vx.max(vy) + 1e-15, "{i}: {x:?} vs {y:?}");
                if let Some(o) = x {
                    assert!(o.volume.is_finite() && o.centroid.is_finite() && o.area_vector.is_finite());
                    assert!(o.volume <= vmin * (1.0 + 1e-12), "{i} {q:?} {t:?} {o:?}");
                    // The centroid lies inside both bodies.
                    let cb = q.inverse() * (o.centroid - t);
                    let e = 1e-9;
                    assert!(a.faces.iter().all(|fa| fa.normal.dot(o.centroid) - fa.offset < e));
                    assert!(b.faces.iter().all(|fb| fb.normal.dot(cb) - fb.offset < e));
                }
            }
        }
    }

    /// Reference: A clipped by every plane of B, no early exit, no restriction.
    fn overlap_by_all_planes(a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3) -> Option<Overlap> {
        let mut c = Clipper::default();
        c.load(a);
        let eps = CLIP_TOLERANCE * a.bounding_radius.min(b.bounding_radius);
        for (k, f) in b.faces.iter().enumerate() {
            let n = q * f.normal;
            if let Clip::Empty = c.clip(n, f.offset + n.dot(t), Tag::B(k as u32), eps) {
                return None;
            }
        }
        c.integrate()
    }

    #[test]
    fn early_exits_and_restriction_change_nothing() {
        // The slab restriction (faces of A above B's lowest point along the line of centres,
        // planes of B below A's highest), the virtual first cut and the bounding-sphere skips
        // against plain clipping by all of B's planes, near contact where they matter.
        let shapes = [
            poly(&cube()),
            poly(&icosahedron().map(|v| v * 0.4)),
            poly(&box_mesh(1.2, 0.5, 0.3)),
            poly(&icosphere(2, 0.6)),
            poly(&read_stl("polyhedron.stl").map(|v| v * 700.0)),
        ];
        let (mut n_some, mut n_none, mut worst) = (0, 0, (0.0f64, 0.0));
        for i in 0..1500 {
            let f = i as f64;
            let (a, b) = (&shapes[i % 5], &shapes[(i / 5) % 5]);
            let q = rot(0.37 * f, 1.3 * f.sin(), 0.71 * f);
            let dir = Vec3::new((0.9 * f).sin(), (1.7 * f).cos(), (0.3 * f).sin()).normalize();
            // Distances around the touching one (found by bisection on the reference).
            let (mut lo, mut hi) = (0.0, a.bounding_radius + b.bounding_radius);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if overlap_by_all_planes(a, b, q, dir * mid).is_some() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let t = dir * (lo * (1.0 + 0.02 * ((0.77 * f).sin())));
            let (x, y) = (overlap_convex(a, b, q, t), overlap_by_all_planes(a, b, q, t));
            match (x, y) {
                (Some(x), Some(y)) => {
                    n_some += 1;
                    let e = rel(x.volume, y.volume)
                        .max((x.centroid - y.centroid).length() / a.bounding_radius)
                        .max((x.area_vector - y.area_vector).length() / y.area_vector.length());
                    if e > worst.0 {
                        worst = (e, y.volume / a.bounding_radius.powi(3));
                    }
                }
                (None, None) => n_none += 1,
                (x, y) => {
                    // Allowed only at a vanishing overlap (within the margins).
                    let v = x.or(y).unwrap().volume;
                    assert!(v < 1e-12 * a.bounding_radius.powi(3), "pose {i}: {x:?} vs {y:?}");
                }
            }
        }
        println!(
            "restricted vs full clipping: {n_some} overlapping, {n_none} apart, worst rel difference {:e} (at V/r³ = \
             {:e})",
            worst.0, worst.1
        );
        assert!(n_some > 500 && n_none > 300 && worst.0 < 1e-9);
    }

    #[test]
    fn cost_per_call() {
        use std::time::Instant;
        let cases = [
            ("icosahedron.stl", read_stl("icosahedron.stl")),
            ("polyhedron.stl", read_stl("polyhedron.stl")),
        ];
        for (name, m) in &cases {
            let p = poly(m);
            let r = p.bounding_radius;
            for (what, gap) in [("in contact (δ = 2% r)", -0.02), ("near miss (gap 2% r)", 0.02)] {
                // Contact along a generic direction: find the touching distance by bisection.
                let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
                let q = rot(0.3, 0.5, 0.7);
                let (mut lo, mut hi) = (0.0, 2.0 * r);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if overlap_convex(&p, &p, q, axis * mid).is_some() {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let t = axis * (lo + gap * r);
                // Best of 7 rounds (the machine is shared).
                let n = 4000;
                let mut dt = f64::INFINITY;
                let mut v = 0.0;
                for _ in 0..7 {
                    let start = Instant::now();
                    let mut acc = 0.0;
                    for _ in 0..n {
                        acc += overlap_convex(&p, &p, q, std::hint::black_box(t)).map_or(0.0, |o| o.volume);
                    }
                    dt = dt.min(start.elapsed().as_secs_f64() / n as f64);
                    v = acc / n as f64;
                }
                println!(
                    "cost: {name} ({} faces) {what}: {:.2} us per overlap_convex (V/r³ = {:.3e})",
                    p.faces.len(),
                    dt * 1e6,
                    v / r.powi(3)
                );
            }
        }
    }
}
