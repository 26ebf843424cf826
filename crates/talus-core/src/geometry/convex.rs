//! Exact overlap geometry of convex polyhedra: the heart of the volumetric contact model
//! (`shared/docs/volumetric-model.md`, "Geometry of one contact" and "Computing V°, x_c and S").
//!
//! A body's closed triangle mesh becomes a [`ConvexPolyhedron`] once (coplanar triangles merged
//! into polygon faces, convexity checked, and its vertex graph built). For one contact,
//! [`overlap_convex`] clips one body (in its own frame) by the face planes of the other
//! (transformed into that frame), remembering for each face of the clipped polyhedron which body
//! it lies on, and integrates over the result:
//!
//! - the overlap volume `V°` and its centroid `x_c`, as pyramids from an interior point over the
//!   faces;
//! - the vector area `S` = Σ over the faces on B's surface of (area × B's outward normal), which
//!   points from B into A. Faces lying on both surfaces at once (coplanar faces of A and B with
//!   the same orientation, e.g. the flush side faces of two stacked equal cubes) count half: the
//!   mean of the two one-sided limits, which keeps `S(A, B) = −S(B, A)` exact.
//!
//! [`overlap_halfspace`] does the same for a body against a solid half-space (a plane wall).
//!
//! The clipping works on the polyhedron's vertex graph (each vertex with its neighbours in order
//! around it and the faces between them; see [`Graph`]), the representation of r3d (Powell &
//! Abel 2015) for vertices of any degree: a cut keeps the vertices behind the plane, puts a new
//! vertex on each edge it crosses and links the new vertices into the cap, touching nothing else.
//! There are no face lists to rebuild.
//!
//! Cost: one body is cut by the reference face plane of the other first, which leaves the
//! small piece of it beyond that face, then only by those planes of the other that reach the
//! piece (see [`overlap_convex`]); two icosahedra in a settled bed clip a piece of about 6
//! vertices by one more plane.
//!
//! Robustness: a vertex closer to a cutting plane than [`CLIP_TOLERANCE`] × the size counts as
//! lying on it (kept, and the new vertex on an edge from it to a removed one is itself: near-
//! parallel faces and touching vertices or edges snap instead of making slivers); any set of kept
//! vertices gives a closed, consistent graph, so the clipped polyhedron stays closed whatever the
//! round-off; a contact of zero volume returns `None`. All loops run in index order (no hash
//! maps), so results are deterministic. Scratch buffers are kept per thread: a call allocates
//! nothing once they have grown.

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
    /// Largest distance from the origin of the frame (a body's centre of mass) to a vertex.
    pub origin_radius: Real,
    /// Vertex graph (see [`Graph`]): the neighbours of vertex v are `nbr[start[v]..start[v + 1]]`
    /// and `lab` holds the face between consecutive ones (the faces around v).
    start: Vec<u32>,
    nbr: Vec<u32>,
    lab: Vec<u32>,
    /// The face planes as the clipper's plane table starts: [weight 0 (the body is A), weight 1
    /// (it is B)]; see [`Self::planes`].
    planes_as: [Vec<FacePlane>; 2],
}

impl ConvexPolyhedron {
    /// From a closed mesh (as checked by `mesh::repair::build`); `Err(reason)` if the mesh is
    /// not convex (some vertex more than [`CONVEX_TOLERANCE`] × the bounding radius in front of a
    /// face plane).
    pub fn from_mesh(mesh: &TriMesh) -> Result<Self, String> {
        Self::from_mesh_with_tolerance(mesh, CONVEX_TOLERANCE)
    }

    /// The face planes (normals and offsets; the weights are those of the body as A).
    fn planes(&self) -> &[FacePlane] {
        &self.planes_as[0]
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
        let origin_radius = vertices.iter().map(|v| v.length()).fold(0.0, Real::max);
        let (start, nbr, lab) = vertex_graph(vertices.len(), &faces)?;
        let planes_as = [0.0, 1.0].map(|weight| {
            faces
                .iter()
                .map(|f| FacePlane {
                    normal: f.normal,
                    offset: f.offset,
                    weight,
                })
                .collect::<Vec<_>>()
        });
        Ok(ConvexPolyhedron {
            vertices,
            faces,
            bounding_radius,
            centre,
            origin_radius,
            start,
            nbr,
            lab,
            planes_as,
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
/// Early exits, in order: bounding spheres; each body's bounding sphere against every face plane
/// of the other; the exact depth of each body below the face plane of the other that faces it
/// most (separating-axis tests on those two normals). Of those two faces, the one the other body
/// reaches least below is the reference face (as in polyhedral contact clipping): the other body
/// is cut by its plane first, straight from its own graph, which for a corner or an edge into a
/// face leaves only a small piece; then by those of the reference body's other planes that reach
/// the piece's bounding sphere, the deepest first, each re-tested as the piece shrinks, ending
/// the search when the piece lies wholly outside one. Edge–edge axes are not tested apart: the
/// clipping finds those separations itself (the piece vanishes). When the reference face is
/// A's, B is clipped in B's frame and the results are turned into A's.
pub fn overlap_convex(a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3) -> Option<Overlap> {
    overlap_convex_with(a, b, q, t, &mut { NO_WITNESS })
}

/// No separating face remembered (see [`overlap_convex_with`]).
pub const NO_WITNESS: u32 = u32::MAX;

/// [`overlap_convex`] with a face remembered between calls for the same pair of bodies (in the
/// same order): `witness` holds the face of A (its index) or of B (index | 1 << 31) that
/// separated them, or served as the reference face, at the last call; or [`NO_WITNESS`]. If the
/// other body still does not reach below that face's plane (its exact depth, within the
/// clipping tolerance), the call ends there (about 15 dot products); if it does, the face is the
/// reference face again and both bodies' face scans are skipped. Otherwise (no witness) the whole
/// test runs and remembers the face that separated them or the reference face; a pair found
/// apart only by clipping remembers nothing. Bodies move little between steps, so most
/// separated pairs of a settling bed end at once. Apart, the result is the same either way (a
/// face the other body does not reach below leaves no overlap whatever the other planes do);
/// touching, it is the same polyhedron clipped in another order: equal to round-off.
pub fn overlap_convex_with(
    a: &ConvexPolyhedron,
    b: &ConvexPolyhedron,
    q: Quat,
    t: Vec3,
    witness: &mut u32,
) -> Option<Overlap> {
    CLIPPER.with(|c| {
        let mut c = c.borrow_mut();
        if !c.clip_pair(a, b, q, t, witness) {
            return None;
        }
        let o = c.integrate()?;
        Some(if c.in_b {
            // back from B's frame
            Overlap {
                volume: o.volume,
                centroid: q * o.centroid + t,
                area_vector: q * o.area_vector,
            }
        } else {
            o
        })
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

/// (start, nbr, lab) of a [`Graph`].
type Adjacency = (Vec<u32>, Vec<u32>, Vec<u32>);

/// The vertex graph of a polyhedron from its faces (corners counter-clockwise seen from outside),
/// as (start, nbr, lab) of a [`Graph`]; `Err` if the faces around some corner do not close into
/// one fan (not a closed 2-manifold).
fn vertex_graph(nv: usize, faces: &[Face]) -> Result<Adjacency, String> {
    // (v, p, w, f): face f passes p → v → w.
    let mut rec: Vec<(u32, u32, u32, u32)> = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        let c = &face.vertices;
        let m = c.len();
        for k in 0..m {
            rec.push((c[k], c[(k + m - 1) % m], c[(k + 1) % m], f as u32));
        }
    }
    rec.sort_unstable();
    let (mut start, mut nbr, mut lab) = (vec![0u32], Vec::with_capacity(rec.len()), Vec::with_capacity(rec.len()));
    let mut i = 0;
    for v in 0..nv as u32 {
        let s = i;
        while i < rec.len() && rec[i].0 == v {
            i += 1;
        }
        let around = &rec[s..i];
        if around.len() < 3 {
            return Err(format!("corner {v} lies on {} faces", around.len()));
        }
        // Around v, the face after f is the one entered from f's exit.
        let first = around[0];
        let mut cur = first;
        for step in 0..around.len() {
            if step > 0 && cur == first {
                return Err(format!("the faces around corner {v} form more than one fan"));
            }
            nbr.push(cur.1);
            lab.push(cur.3);
            cur = match around.binary_search_by(|r| r.1.cmp(&cur.2)) {
                Ok(j) => around[j],
                Err(_) => return Err(format!("the faces around corner {v} do not close")),
            };
        }
        if cur != first {
            return Err(format!("the faces around corner {v} do not close"));
        }
        start.push(nbr.len() as u32);
    }
    Ok((start, nbr, lab))
}

/// Vertex graph of a convex polyhedron (any vertex degree; the representation of Powell & Abel's
/// r3d, "An exact, conservative remapping scheme", J. Comput. Phys. 2015, extended to vertices of
/// any degree and with face labels). Vertex v's neighbours are `nbr[start[v]..start[v + 1]]`,
/// ordered so that walking along a face from neighbour i into v leaves v towards neighbour i + 1
/// (cyclically), and `lab[start[v] + i]` is that face's label (in a body's own graph, the index
/// of the face; in the working polyhedron, the index of its plane in `Clipper::tab`). Each face is thus walked
/// counter-clockwise seen from outside, and the directed edge v → `nbr[start[v] + i]` lies on
/// face `lab[start[v] + i − 1]`. Clipping never splits a vertex: a kept vertex keeps its degree
/// (a removed neighbour becomes the new vertex on that edge), a new vertex has degree 3.
///
/// The buffers only grow: the graph is the first `nv` vertices (and `nv + 1` starts) and the
/// first `ns` slots.
#[derive(Clone, Debug, Default)]
struct Graph {
    pos: Vec<Vec3>,
    start: Vec<u32>,
    nbr: Vec<u32>,
    lab: Vec<u32>,
    nv: usize,
    ns: usize,
}

impl Graph {
    fn pos(&self) -> &[Vec3] {
        &self.pos[..self.nv]
    }

    /// Room for `nv` vertices and `ns` slots.
    fn reserve(&mut self, nv: usize, ns: usize) {
        if self.pos.len() < nv {
            self.pos.resize(nv, Vec3::ZERO);
            self.start.resize(nv + 1, 0);
        }
        if self.nbr.len() < ns {
            self.nbr.resize(ns, 0);
            self.lab.resize(ns, 0);
        }
    }

    /// A copy of `src`.
    fn assign(&mut self, src: Src) {
        let (nv, ns) = (src.pos.len(), src.nbr.len());
        self.reserve(nv, ns);
        self.pos[..nv].copy_from_slice(src.pos);
        self.start[..=nv].copy_from_slice(src.start);
        self.nbr[..ns].copy_from_slice(src.nbr);
        self.lab[..ns].copy_from_slice(src.lab);
        (self.nv, self.ns) = (nv, ns);
    }
}

/// A graph to clip from: the working polyhedron or a body's own (its vertices and adjacency).
#[derive(Clone, Copy)]
struct Src<'a> {
    pos: &'a [Vec3],
    start: &'a [u32],
    nbr: &'a [u32],
    lab: &'a [u32],
}

impl<'a> Src<'a> {
    fn of_body(a: &'a ConvexPolyhedron) -> Self {
        Src {
            pos: &a.vertices,
            start: &a.start,
            nbr: &a.nbr,
            lab: &a.lab,
        }
    }

    fn of_graph(g: &'a Graph) -> Self {
        Src {
            pos: &g.pos[..g.nv],
            start: &g.start[..=g.nv],
            nbr: &g.nbr[..g.ns],
            lab: &g.lab[..g.ns],
        }
    }
}

/// The plane of a face of the working polyhedron, in its frame (A's, or B's when B is clipped),
/// and its weight in S.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FacePlane {
    normal: Vec3,
    offset: Real,
    /// Weight of the face's area in S: 0 for a face of A, 1 for a face of B (or a wall's plane),
    /// 1/2 for a face coplanar with one of the other body with the same orientation (on both
    /// surfaces).
    weight: Real,
}

enum Clip {
    /// The plane cuts nothing away.
    Unchanged,
    /// Part of the polyhedron was cut away.
    Cut,
    /// Nothing (of positive volume) is left.
    Empty,
}

/// Scratch of [`cut`] (only grown).
#[derive(Default)]
struct CutScratch {
    kept: Vec<u32>,
    remap: Vec<u32>,
    /// New vertices: (kept vertex, removed vertex, slot of the edge).
    fresh: Vec<[u32; 3]>,
    /// Per face label: the new vertex where the face's kept part ends.
    exit: Vec<u32>,
}

/// Keeps the part of `src` where `d ≤ 0` (`d`: snapped signed distances to the cutting plane),
/// writing it, compacted, into `dst`; labels are kept (all below `n_labels`), the cap gets label
/// `cap`. Every edge from a kept vertex to a removed one gets a new vertex (at the kept vertex
/// itself when that lies on the plane, so the graph never changes shape), and the new vertices
/// are linked into the cap: along each cut face, from the new vertex where its kept part begins
/// to the one where it ends. Those are matched by face label; should a face's kept part come in
/// several pieces (possible only through the tolerance), walking each face from one new vertex
/// through the kept ones to the next does it instead (r3d's rule). Any kept subset gives a
/// consistent closed graph. Returns whether it had to walk.
fn cut(src: Src, d: &[Real], cap: u32, n_labels: usize, dst: &mut Graph, sc: &mut CutScratch) -> bool {
    // how many vertices are kept, and the last of them (branch-free: which is unpredictable)
    let (mut n_kept, mut v) = (0usize, 0usize);
    for (i, &x) in d[..src.pos.len()].iter().enumerate() {
        let keep = x <= 0.0;
        n_kept += keep as usize;
        v ^= (v ^ i) & 0usize.wrapping_sub(keep as usize);
    }
    if n_kept == 1 {
        cut_to_cone(src, d, v, cap, dst);
        return false;
    }
    cut_general(src, d, cap, n_labels, dst, sc)
}

/// [`cut`] for any kept subset.
fn cut_general(src: Src, d: &[Real], cap: u32, n_labels: usize, dst: &mut Graph, sc: &mut CutScratch) -> bool {
    let (nv, m) = (src.pos.len(), src.nbr.len());
    let CutScratch {
        kept,
        remap,
        fresh,
        exit,
    } = sc;
    if kept.len() < nv {
        kept.resize(nv, 0);
        remap.resize(nv, 0);
    }
    if fresh.len() < m {
        fresh.resize(m, [0; 3]);
    }
    if exit.len() < n_labels {
        exit.resize(n_labels, 0);
    }
    // At most every kept slot gets a new vertex, of 3 slots.
    dst.reserve(nv + m, 4 * m);
    // Compaction: kept vertices in order, their new indices and slot starts.
    let mut nk = 0usize;
    let mut acc = 0u32;
    for (v, &dv) in d[..nv].iter().enumerate() {
        let keep = dv <= 0.0;
        kept[nk] = v as u32;
        remap[v] = nk as u32;
        dst.start[nk] = acc;
        acc += (src.start[v + 1] - src.start[v]) * keep as u32;
        nk += keep as usize;
    }
    // The kept vertices' slots, in order.
    let (mut ns, mut nf) = (0usize, 0usize);
    for (k, &v) in kept[..nk].iter().enumerate() {
        let v = v as usize;
        dst.pos[k] = src.pos[v];
        for i in src.start[v] as usize..src.start[v + 1] as usize {
            let w = src.nbr[i];
            let out = d[w as usize] > 0.0;
            // remap[w], or the next new vertex where w is removed (branch-free select).
            let (r, x) = (remap[w as usize], (nk + nf) as u32);
            dst.nbr[ns] = r ^ ((r ^ x) & 0u32.wrapping_sub(out as u32));
            dst.lab[ns] = src.lab[i];
            ns += 1;
            fresh[nf] = [v as u32, w, i as u32];
            nf += out as usize;
        }
    }
    exit[..n_labels].fill(u32::MAX);
    let mut pieces = false;
    for (j, &[v, w, i]) in fresh[..nf].iter().enumerate() {
        let (v, w, i) = (v as usize, w as usize, i as usize);
        let (dv, dw) = (d[v], d[w]);
        let (pv, pw) = (src.pos[v], src.pos[w]);
        let x = nk + j;
        let base = ns + 3 * j;
        dst.pos[x] = pv + (pw - pv) * (dv / (dv - dw));
        dst.start[x] = base as u32;
        // Slot 0: the kept end; 1 and 2: the cap neighbours (linked below). Faces: entered from
        // the kept end, the one before the edge at v (its kept part ends here); from the cap,
        // the one after it (its kept part begins here).
        let (s, e) = (src.start[v] as usize, src.start[v + 1] as usize);
        let prev = i.wrapping_sub(1).wrapping_add((i == s) as usize * (e - s));
        let (ends, begins) = (src.lab[prev], src.lab[i]);
        dst.nbr[base..base + 3].copy_from_slice(&[remap[v], u32::MAX, u32::MAX]);
        dst.lab[base..base + 3].copy_from_slice(&[ends, cap, begins]);
        let slot = &mut exit[ends as usize];
        pieces |= *slot != u32::MAX;
        *slot = x as u32;
    }
    let (nv2, ns2) = (nk + nf, ns + 3 * nf);
    dst.start[nv2] = ns2 as u32;
    (dst.nv, dst.ns) = (nv2, ns2);
    let nk = nk as u32;
    if !pieces {
        for x in nk..dst.nv as u32 {
            let sx = dst.start[x as usize] as usize;
            let z = exit[dst.lab[sx + 2] as usize];
            dst.nbr[sx + 2] = z;
            dst.nbr[dst.start[z as usize] as usize + 1] = x;
        }
        return false;
    }
    for x in nk..dst.nv as u32 {
        let (mut prev, mut cur) = (x, dst.nbr[dst.start[x as usize] as usize]);
        while cur < nk {
            let (s, e) = (dst.start[cur as usize] as usize, dst.start[cur as usize + 1] as usize);
            let mut j = s;
            while dst.nbr[j] != prev {
                j += 1;
            }
            let next = if j + 1 == e { dst.nbr[s] } else { dst.nbr[j + 1] };
            prev = cur;
            cur = next;
        }
        dst.nbr[dst.start[x as usize] as usize + 2] = cur;
        dst.nbr[dst.start[cur as usize] as usize + 1] = x;
    }
    true
}

/// [`cut`] when only vertex `v` is kept (a corner poking through a face: nearly every first cut of
/// a settled bed, and most later ones): the piece is the cone from v to one new vertex on each
/// of its edges, the same graph, vertex for vertex and bit for bit, as the general cut makes.
/// New vertex i (on the edge to neighbour i) has the slots (v, new i − 1, new i + 1) with the
/// faces (before edge i, the cap, after edge i).
fn cut_to_cone(src: Src, d: &[Real], v: usize, cap: u32, dst: &mut Graph) {
    let (s, e) = (src.start[v] as usize, src.start[v + 1] as usize);
    let k = e - s;
    dst.reserve(k + 1, 4 * k);
    let (pv, dv) = (src.pos[v], d[v]);
    dst.pos[0] = pv;
    dst.start[0] = 0;
    for i in 0..k {
        let w = src.nbr[s + i] as usize;
        let (pw, dw) = (src.pos[w], d[w]);
        let (x, base) = (i + 1, k + 3 * i);
        dst.nbr[i] = x as u32;
        dst.lab[i] = src.lab[s + i];
        dst.pos[x] = pv + (pw - pv) * (dv / (dv - dw));
        dst.start[x] = base as u32;
        let prev = if i == 0 { k - 1 } else { i - 1 };
        let next = if i + 1 == k { 0 } else { i + 1 };
        dst.nbr[base..base + 3].copy_from_slice(&[0, prev as u32 + 1, next as u32 + 1]);
        dst.lab[base..base + 3].copy_from_slice(&[src.lab[s + prev], cap, src.lab[s + i]]);
    }
    dst.start[k + 1] = (4 * k) as u32;
    (dst.nv, dst.ns) = (k + 1, 4 * k);
}

/// Scratch buffers of the clipping (reused between calls).
#[derive(Default)]
struct Clipper {
    /// The polyhedron being clipped, and the buffer the next cut writes into.
    g: Graph,
    spare: Graph,
    /// Planes of the working polyhedron's faces (its labels index this).
    tab: Vec<FacePlane>,
    /// Snapped signed distances of the vertices to the cutting plane.
    d: Vec<Real>,
    scratch: CutScratch,
    /// Planes of the cutting body to clip by: (depth of the piece's centre, index).
    order: Vec<(Real, u32)>,
    /// Weight in S of the clipped body's own faces: 0 when it is A, 1 when it is B (the cutting
    /// planes then weigh 1 − this).
    wy: Real,
    /// Whether the working polyhedron is B, in B's frame, cut by A's planes (else A in A's).
    in_b: bool,
}

impl Clipper {
    /// The plane table starts with `y`'s own faces, of weight `wy` (0 or 1) in S.
    fn own_planes(&mut self, y: &ConvexPolyhedron, wy: Real) {
        self.wy = wy;
        self.tab.clear();
        self.tab.extend_from_slice(&y.planes_as[(wy != 0.0) as usize]);
    }

    /// Loads `y` whole as the polyhedron to clip, its faces of weight `wy`.
    fn load(&mut self, y: &ConvexPolyhedron, wy: Real) {
        self.g.assign(Src::of_body(y));
        self.own_planes(y, wy);
    }

    /// Snapped signed distances of `pos` to the plane n·x = o into `self.d`: (inside, outside)
    /// counts.
    fn distances(d: &mut Vec<Real>, pos: &[Vec3], n: Vec3, o: Real, eps: Real) -> (usize, usize) {
        d.clear();
        let (mut n_in, mut n_out) = (0usize, 0usize);
        for p in pos {
            let x = n.dot(*p) - o;
            let x = if x.abs() <= eps { 0.0 } else { x };
            n_in += (x < 0.0) as usize;
            n_out += (x > 0.0) as usize;
            d.push(x);
        }
        (n_in, n_out)
    }

    /// Loads `y` (faces of weight `wy`) cut by the plane n·x = o (keeping n·x ≤ o) in one pass
    /// from its own graph.
    fn load_cut(&mut self, y: &ConvexPolyhedron, n: Vec3, o: Real, wy: Real, eps: Real) -> Clip {
        let (n_in, n_out) = Self::distances(&mut self.d, &y.vertices, n, o, eps);
        if n_out == 0 {
            self.load(y, wy);
            if n_in < y.vertices.len() {
                self.mark_shared(n);
            }
            return Clip::Unchanged;
        }
        if n_in == 0 {
            return Clip::Empty;
        }
        // y's planes keep their indices; the cap comes after them.
        self.own_planes(y, wy);
        self.tab.push(FacePlane {
            normal: n,
            offset: o,
            weight: 1.0 - wy,
        });
        let cap = y.planes().len() as u32;
        let _walked = cut(
            Src::of_body(y),
            &self.d,
            cap,
            self.tab.len(),
            &mut self.g,
            &mut self.scratch,
        );
        Clip::Cut
    }

    /// Clips the current polyhedron by a plane n·x = o of the cutting body (keeping n·x ≤ o).
    fn clip(&mut self, n: Vec3, o: Real, eps: Real) -> Clip {
        let (n_in, n_out) = Self::distances(&mut self.d, self.g.pos(), n, o, eps);
        if n_out == 0 {
            if n_in < self.g.nv {
                self.mark_shared(n);
            }
            return Clip::Unchanged;
        }
        if n_in == 0 {
            return Clip::Empty;
        }
        let cap = self.tab.len() as u32;
        self.tab.push(FacePlane {
            normal: n,
            offset: o,
            weight: 1.0 - self.wy,
        });
        let _walked = cut(
            Src::of_graph(&self.g),
            &self.d,
            cap,
            self.tab.len(),
            &mut self.spare,
            &mut self.scratch,
        );
        std::mem::swap(&mut self.g, &mut self.spare);
        Clip::Cut
    }

    /// After a plane that cut nothing but touched vertices (`self.d` zero there): faces of the
    /// clipped body lying in it with the same orientation are on both surfaces (weight 1/2).
    fn mark_shared(&mut self, n: Vec3) {
        let g = &self.g;
        for v in 0..g.nv {
            if self.d[v] != 0.0 {
                continue;
            }
            for i in g.start[v] as usize..g.start[v + 1] as usize {
                let l = g.lab[i];
                let f = self.tab[l as usize];
                if f.weight != self.wy || f.normal.dot(n) <= 0.0 {
                    continue;
                }
                // All corners of face l on the plane?
                let on = (0..g.nv)
                    .all(|w| self.d[w] == 0.0 || !g.lab[g.start[w] as usize..g.start[w + 1] as usize].contains(&l));
                if on {
                    self.tab[l as usize].weight = 0.5;
                }
            }
        }
    }

    /// The face of `x` whose plane the sphere (c, r) reaches least into (largest n·c − o), and
    /// whether the sphere lies wholly outside that plane (a separating plane).
    fn facing(x: &ConvexPolyhedron, c: Vec3, r: Real) -> (usize, bool) {
        let (mut best_s, mut best) = (Real::NEG_INFINITY, 0usize);
        for (k, f) in x.planes().iter().enumerate() {
            let s = f.normal.dot(c) - f.offset;
            // branch-free: where the maximum lies is unpredictable
            let better = s > best_s;
            best_s = if better { s } else { best_s };
            best = if better { k } else { best };
        }
        (best, best_s >= r)
    }

    /// min over `pos` of m·p, plus `shift`: the signed depth of a body's lowest point below a
    /// plane (m: the plane's normal in the body's frame, shift: its offset term).
    fn lowest(pos: &[Vec3], m: Vec3, shift: Real) -> Real {
        pos.iter().map(|p| m.dot(*p)).fold(Real::INFINITY, Real::min) + shift
    }

    /// Clips one body by the other's planes, leaving P = A ∩ B as the working polyhedron (in A's
    /// frame, or in B's when `self.in_b`); false when the overlap is empty.
    fn clip_pair(&mut self, a: &ConvexPolyhedron, b: &ConvexPolyhedron, q: Quat, t: Vec3, witness: &mut u32) -> bool {
        let (ra, rb) = (a.bounding_radius, b.bounding_radius);
        let cb = q * b.centre + t;
        if (cb - a.centre).length_squared() >= (ra + rb) * (ra + rb) {
            return false;
        }
        let eps = CLIP_TOLERANCE * ra.min(rb);
        // Poses: B in A's frame x_A = q x_B + t; A in B's frame x_B = qi x_A + ti.
        let qi = q.inverse();
        let ti = -(qi * t);
        // The depth of B below A's face k, and of A below B's face k.
        let below_a = |k: usize| {
            let p = a.planes()[k];
            Self::lowest(&b.vertices, qi * p.normal, p.normal.dot(t) - p.offset)
        };
        let below_b = |k: usize| {
            let p = b.planes()[k];
            Self::lowest(&a.vertices, q * p.normal, p.normal.dot(ti) - p.offset)
        };
        const OF_B: u32 = 1 << 31;
        // The face remembered from the last call: if the other body still does not reach
        // below its plane, they are apart; if it does, the face serves as the reference again.
        let mut remembered = None;
        if *witness != NO_WITNESS {
            let (k, of_b) = ((*witness & !OF_B) as usize, *witness & OF_B != 0);
            if k < if of_b { b.planes().len() } else { a.planes().len() } {
                if (if of_b { below_b(k) } else { below_a(k) }) >= -eps {
                    return false;
                }
                remembered = Some((!of_b, k));
            }
        }
        let (a_ref, fx) = match remembered {
            Some(r) => r,
            None => {
                // Each body's face planes against the other's bounding sphere; for the face of
                // each that faces the other most, the other's exact depth below its plane
                // (separating-axis tests on both normals). (No further axis is tested apart: the
                // line of centres separated only 4 of the bench's 335 separated poses that these
                // two missed, and the clipping finds those empty itself.)
                let (fa, apart) = Self::facing(a, cb, rb);
                if apart {
                    *witness = fa as u32;
                    return false;
                }
                let (fb, apart) = Self::facing(b, qi * a.centre + ti, ra);
                if apart {
                    *witness = fb as u32 | OF_B;
                    return false;
                }
                let sep_a = below_a(fa);
                if sep_a >= -eps {
                    *witness = fa as u32;
                    return false;
                }
                let sep_b = below_b(fb);
                if sep_b >= -eps {
                    *witness = fb as u32 | OF_B;
                    return false;
                }
                // The reference face: of those two, the one the other body reaches least below
                // (a reference face as in polyhedral contact clipping).
                if sep_a >= sep_b {
                    (true, fa)
                } else {
                    (false, fb)
                }
            }
        };
        *witness = if a_ref { fx as u32 } else { fx as u32 | OF_B };
        let touching = self.clip_by_reference(a, b, (q, t), (qi, ti), a_ref, fx, eps);
        if !touching {
            // found apart only by clipping: test every face again next time
            *witness = NO_WITNESS;
        }
        touching
    }

    /// The rest of [`Self::clip_pair`]: the other body Y is cut by the plane of the reference
    /// face `fx` (of A when `a_ref`, else of B) first, straight from Y's own graph: for a corner
    /// or an edge into a face, that leaves only the small piece of Y beyond the face; then by the
    /// reference body's other planes that reach it. The work is in Y's frame; X's pose there is
    /// (qx, tx), Y's in X's frame (qy, ty). `(q, t)`: B's pose in A's frame, `(qi, ti)` A's in B's.
    #[allow(clippy::too_many_arguments)]
    fn clip_by_reference(
        &mut self,
        a: &ConvexPolyhedron,
        b: &ConvexPolyhedron,
        (q, t): (Quat, Vec3),
        (qi, ti): (Quat, Vec3),
        a_ref: bool,
        fx: usize,
        eps: Real,
    ) -> bool {
        let (x, y, wy) = if a_ref { (a, b, 1.0) } else { (b, a, 0.0) };
        let ((qx, tx), (qy, ty)) = if a_ref { ((qi, ti), (q, t)) } else { ((q, t), (qi, ti)) };
        self.in_b = a_ref;
        let f = x.planes()[fx];
        let n = qx * f.normal;
        if let Clip::Empty = self.load_cut(y, n, f.offset + n.dot(tx), wy, eps) {
            return false;
        }

        // X's other planes that reach the piece's bounding sphere (tested in X's frame, only
        // those that pass rotated), listed branch-free, the deepest first; the sphere shrinks
        // with every cut. A plane the sphere lies wholly outside of leaves nothing.
        let (mut cc, mut cr) = self.bounding_sphere();
        let mut cc_x = qy * cc + ty;
        if self.order.len() < x.planes().len() {
            self.order.resize(x.planes().len(), (0.0, 0));
        }
        let (mut m, mut outside) = (0usize, false);
        let (mut deepest, mut depth) = (0usize, Real::NEG_INFINITY);
        for (k, p) in x.planes().iter().enumerate() {
            let s = p.normal.dot(cc_x) - p.offset;
            outside |= s - cr > eps;
            let reaches = (s + cr >= -eps) & (k != fx);
            self.order[m] = (s, k as u32);
            let deeper = reaches & (s > depth);
            depth = if deeper { s } else { depth };
            deepest = if deeper { m } else { deepest };
            m += reaches as usize;
        }
        if outside {
            return false;
        }
        self.order.swap(0, deepest);
        let rot = DMat3::from_quat(qx);
        for i in 0..m {
            let k = self.order[i].1 as usize;
            let p = x.planes()[k];
            if i > 0 {
                // the sphere may have shrunk
                let s = p.normal.dot(cc_x) - p.offset;
                if s - cr > eps {
                    return false;
                }
                if s + cr < -eps {
                    continue;
                }
            }
            let n = rot * p.normal;
            match self.clip(n, p.offset + n.dot(tx), eps) {
                Clip::Empty => return false,
                Clip::Unchanged => {}
                Clip::Cut => {
                    (cc, cr) = self.bounding_sphere();
                    cc_x = qy * cc + ty;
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
        self.in_b = false;
        if s + a.bounding_radius < -eps {
            self.load(a, 0.0);
            return true;
        }
        !matches!(self.load_cut(a, n, d, 0.0, eps), Clip::Empty)
    }

    /// Centre (vertex mean) and radius of a sphere holding the current polyhedron.
    fn bounding_sphere(&self) -> (Vec3, Real) {
        // Around the bounding box: one pass of min/max.
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for v in self.g.pos() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        (0.5 * (lo + hi), 0.5 * (hi - lo).length())
    }

    /// Calls `f(label, v, w)` for every directed edge v → w of the current polyhedron, with the
    /// label of the face it bounds (each face's edges counter-clockwise seen from outside).
    fn for_each_edge(&self, mut f: impl FnMut(u32, Vec3, Vec3)) {
        let g = &self.g;
        for v in 0..g.nv {
            let (s, e) = (g.start[v] as usize, g.start[v + 1] as usize);
            let mut l = g.lab[e - 1];
            for i in s..e {
                f(l, g.pos[v], g.pos[g.nbr[i] as usize]);
                l = g.lab[i];
            }
        }
    }

    /// Volume, centroid and B-side vector area of the current polyhedron, face by face as
    /// pyramids from an interior point r: over each face's edges, tetrahedra (r, c, v, w) with c
    /// the foot of r on the face's plane.
    fn integrate(&self) -> Option<Overlap> {
        if self.g.nv == 0 {
            return None;
        }
        let r = self.g.pos().iter().copied().sum::<Vec3>() / self.g.nv as Real;
        let mut vol6 = 0.0;
        let mut moment = Vec3::ZERO;
        let mut s = Vec3::ZERO;
        self.for_each_edge(|l, v, w| {
            let FacePlane {
                normal: n,
                offset: o,
                weight,
            } = self.tab[l as usize];
            let (pv, pw) = (v - r, w - r);
            // c = h n, the foot of r on the plane; 6 × the tetrahedron's volume is c·(pv × pw)
            let h = o - n.dot(r);
            let cr = pv.cross(pw);
            let e = n.dot(cr);
            let v6 = h * e;
            vol6 += v6;
            moment += v6 * (n * h + pv + pw);
            // Σ over a face's edges of n·(v × w) is twice its area.
            s += n * (weight * e);
        });
        let s = 0.5 * s;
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
        c.for_each_edge(|l, v, w| {
            let FacePlane { normal: n, weight, .. } = c.tab[l as usize];
            let a = n * (0.5 * n.dot(v.cross(w)));
            match weight {
                0.0 => sa += a,
                1.0 => sb += a,
                _ => ss += a,
            }
        });
        (sa, sb, ss)
    }

    /// The graph's invariants: every edge has its reverse, every face walk closes and carries
    /// one label along its edges, and V − E + F = 2 per connected piece (closed surfaces of
    /// genus 0).
    fn check_graph(g: &Graph) {
        let (nv, ns) = (g.nv, g.ns);
        assert_eq!(g.start[nv] as usize, ns);
        let slot_of = |v: usize, w: u32| {
            (g.start[v] as usize..g.start[v + 1] as usize)
                .find(|&i| g.nbr[i] == w)
                .unwrap_or_else(|| panic!("edge {v} -> {w} has no reverse"))
        };
        for v in 0..nv {
            for i in g.start[v] as usize..g.start[v + 1] as usize {
                let w = g.nbr[i] as usize;
                assert!(w < nv && w != v, "slot {i} of {v} points to {w}");
                slot_of(w, v as u32);
            }
        }
        // Faces: from slot i of v (face lab[i], entered from nbr i), leave to nbr i + 1.
        let mut seen = vec![false; ns];
        let mut faces = 0;
        for v0 in 0..nv {
            for i0 in g.start[v0] as usize..g.start[v0 + 1] as usize {
                if seen[i0] {
                    continue;
                }
                faces += 1;
                let l = g.lab[i0];
                let (mut v, mut i) = (v0, i0);
                for _ in 0..=ns {
                    seen[i] = true;
                    assert_eq!(g.lab[i], l, "one face walk with two labels");
                    let (s, e) = (g.start[v] as usize, g.start[v + 1] as usize);
                    let w = g.nbr[if i + 1 == e { s } else { i + 1 }] as usize;
                    i = slot_of(w, v as u32);
                    v = w;
                    if i == i0 {
                        break;
                    }
                }
                assert_eq!(i, i0, "a face walk does not close");
            }
        }
        // connected components (a kept subset may fall apart into several pieces)
        let mut comp = vec![usize::MAX; nv];
        let mut n_comp = 0;
        for v0 in 0..nv {
            if comp[v0] != usize::MAX {
                continue;
            }
            let mut stack = vec![v0];
            comp[v0] = n_comp;
            while let Some(v) = stack.pop() {
                for i in g.start[v] as usize..g.start[v + 1] as usize {
                    let w = g.nbr[i] as usize;
                    if comp[w] == usize::MAX {
                        comp[w] = n_comp;
                        stack.push(w);
                    }
                }
            }
            n_comp += 1;
        }
        assert_eq!(nv as i64 - ns as i64 / 2 + faces, 2 * n_comp as i64, "V - E + F");
    }

    #[test]
    fn every_kept_subset_cuts_into_a_closed_graph() {
        // All 254 proper subsets of a cube's corners kept (d = -1 kept, +1 removed, whatever the
        // geometry), and an icosahedron's with up to 4 corners removed: the cut graph is closed
        // and consistent. Subsets that keep two separate runs of one face (opposite corners of
        // a square) take the walking fallback, the others the label matching; both are checked.
        let mut walked = [0, 0];
        for (p, max_removed) in [(poly(&cube()), 8), (poly(&icosahedron()), 4)] {
            let nv = p.vertices.len();
            for mask in 1u32..(1 << nv) - 1 {
                if (mask.count_ones() as usize) > max_removed {
                    continue;
                }
                let d: Vec<Real> = (0..nv).map(|v| if mask >> v & 1 == 1 { 1.0 } else { -1.0 }).collect();
                let (mut g, mut sc) = (Graph::default(), CutScratch::default());
                let w = cut(
                    Src::of_body(&p),
                    &d,
                    p.faces.len() as u32,
                    p.faces.len() + 1,
                    &mut g,
                    &mut sc,
                );
                walked[w as usize] += 1;
                check_graph(&g);
                // and a second cut of the result, through the working-graph path
                let d2: Vec<Real> = (0..g.nv).map(|v| if v % 3 == 0 { 1.0 } else { -1.0 }).collect();
                if d2.iter().any(|&x| x < 0.0) {
                    let mut g2 = Graph::default();
                    cut(
                        Src::of_graph(&g),
                        &d2,
                        p.faces.len() as u32 + 1,
                        p.faces.len() + 2,
                        &mut g2,
                        &mut sc,
                    );
                    check_graph(&g2);
                }
            }
        }
        println!("kept subsets: {} linked by label, {} by walking", walked[0], walked[1]);
        assert!(walked[0] > 100 && walked[1] > 10, "{walked:?}");
    }

    #[test]
    fn a_corner_cut_off_is_the_general_cut_bit_for_bit() {
        // Each corner of a cube, an icosahedron and an icosphere kept alone by a plane across
        // its edges (and by one through it): the cone is the general cut's graph exactly.
        let mut n = 0;
        for p in [poly(&cube()), poly(&icosahedron()), poly(&icosphere(2, 1.0))] {
            for v in 0..p.vertices.len() {
                let dir = (p.vertices[v] - p.centre).normalize();
                let top = dir.dot(p.vertices[v]);
                for depth in [0.0, 1e-3, 0.05] {
                    let d: Vec<Real> = p.vertices.iter().map(|&x| top - depth - dir.dot(x)).collect();
                    let d: Vec<Real> = d.iter().map(|&x| if x.abs() < 1e-15 { 0.0 } else { x }).collect();
                    if d.iter().filter(|&&x| x <= 0.0).count() != 1 {
                        continue;
                    }
                    let (mut g1, mut g2, mut sc) = (Graph::default(), Graph::default(), CutScratch::default());
                    let cap = p.faces.len() as u32;
                    let v = d.iter().position(|&x| x <= 0.0).unwrap();
                    cut_to_cone(Src::of_body(&p), &d, v, cap, &mut g1);
                    cut_general(Src::of_body(&p), &d, cap, p.faces.len() + 1, &mut g2, &mut sc);
                    check_graph(&g1);
                    let bits = |g: &Graph| {
                        g.pos()
                            .iter()
                            .map(|x| x.to_array().map(f64::to_bits))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&g1), bits(&g2));
                    assert_eq!(g1.start[..=g1.nv], g2.start[..=g2.nv]);
                    assert_eq!(g1.nbr[..g1.ns], g2.nbr[..g2.ns]);
                    assert_eq!(g1.lab[..g1.ns], g2.lab[..g2.ns]);
                    n += 1;
                }
            }
        }
        assert!(n > 100, "{n}");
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
                if c.clip_pair(&cubep, b, q, t, &mut { NO_WITNESS }) {
                    let (sa, sb, ss) = per_kind_areas(&c);
                    let s = c.integrate().unwrap().area_vector;
                    assert!(vrel(s, sb + 0.5 * ss, 1.0) < 1e-15);
                    worst = worst.max((s + sa + 0.5 * ss).length());
                    n += 1;
                }
            }
        }
        // Cubes face to face with coincident side faces (shared faces present).
        assert!(
            c.clip_pair(&cubep, &cubep, Quat::IDENTITY, Vec3::new(0.3, 0.0, 0.9), &mut {
                NO_WITNESS
            })
        );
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
                if cl.clip_pair(a, b, q, t, &mut { NO_WITNESS }) {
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
        c.load(a, 0.0);
        let eps = CLIP_TOLERANCE * a.bounding_radius.min(b.bounding_radius);
        for f in &b.faces {
            let n = q * f.normal;
            if let Clip::Empty = c.clip(n, f.offset + n.dot(t), eps) {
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

    /// The bench's real contact poses (`bench/icosahedra/poses.txt`) and its shape.
    fn bench_poses() -> (ConvexPolyhedron, Vec<(Quat, Vec3)>) {
        let shape = crate::shape::MeshShape::new(&read_stl("icosahedron.stl").map(|v| v * 2.0), 4.0);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../bench/icosahedra/poses.txt");
        let poses = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                (Quat::from_xyzw(v[0], v[1], v[2], v[3]), Vec3::new(v[4], v[5], v[6]))
            })
            .collect();
        (shape.convex.unwrap(), poses)
    }

    #[test]
    fn bench_poses_overlap_as_bodies_in_a_bed() {
        // Sanity of the replay file: about half the listed pairs of a settled bed touch, with
        // overlaps far below a body's volume, and either order of the bodies agrees.
        let (p, poses) = bench_poses();
        let vol = mass_properties(&read_stl("icosahedron.stl").map(|v| v * 2.0)).volume;
        let mut n = 0;
        for &(q, t) in &poses {
            let qi = q.inverse();
            let (x, y) = (overlap_convex(&p, &p, q, t), overlap_convex(&p, &p, qi, -(qi * t)));
            assert_eq!(x.is_some(), y.is_some());
            if let (Some(x), Some(y)) = (x, y) {
                n += 1;
                assert!(x.volume < 0.01 * vol && rel(x.volume, y.volume) < 1e-9);
            }
        }
        assert!(n > poses.len() / 4 && n < poses.len(), "{n} of {}", poses.len());
    }

    #[test]
    fn a_remembered_face_changes_no_result() {
        // Each of the bench's poses reached from a farther one (as a pair closes in between two
        // steps), then again (it has not moved), and with the witness left by the previous,
        // unrelated pose: the same result as without a witness (bit for bit where they are
        // apart; to round-off where a remembered reference face leads the clipping).
        let (p, poses) = bench_poses();
        let vol = mass_properties(&read_stl("icosahedron.stl").map(|v| v * 2.0)).volume;
        let (mut kept, mut apart, mut worst) = (0, 0, 0.0f64);
        let mut stale = NO_WITNESS;
        let mut same = |x: Option<Overlap>, y: Option<Overlap>| match (x, y) {
            (Some(x), Some(y)) => {
                let e = rel(x.volume, y.volume)
                    .max((x.centroid - y.centroid).length() / p.bounding_radius)
                    .max((x.area_vector - y.area_vector).length() / y.area_vector.length());
                worst = worst.max(e);
            }
            (None, None) => {}
            // only at a vanishing overlap (within the clipping tolerance)
            (x, y) => assert!(x.or(y).unwrap().volume < 1e-12 * vol, "{x:?} vs {y:?}"),
        };
        for &(q, t) in &poses {
            let exact = overlap_convex(&p, &p, q, t);
            let mut w = NO_WITNESS;
            overlap_convex_with(&p, &p, q, t * 1.02, &mut w);
            same(overlap_convex_with(&p, &p, q, t, &mut w), exact);
            let before = w;
            same(overlap_convex_with(&p, &p, q, t, &mut w), exact);
            if exact.is_none() {
                apart += 1;
                // a face that separates them still does
                kept += (before != NO_WITNESS && w == before) as usize;
                assert_eq!(overlap_convex_with(&p, &p, q, t, &mut w), None);
            }
            same(overlap_convex_with(&p, &p, q, t, &mut stale), exact);
        }
        println!("remembered faces: {kept} of {apart} separations kept, worst rel difference {worst:e}");
        // most separations are found by a face (the rest by clipping to nothing)
        assert!(kept * 10 > apart * 6 && worst < 1e-9, "{kept} of {apart}, {worst:e}");
        // a witness that is not a face of the body is ignored
        let (q, t) = poses[0];
        assert_eq!(
            overlap_convex_with(&p, &p, q, t, &mut 12345),
            overlap_convex(&p, &p, q, t)
        );
    }

    /// Replays the bench's poses: time per call, overlapping and apart. A measuring tool, not
    /// a check: `cargo test --release -p talus-core replay_bench_poses -- --ignored --nocapture`;
    /// for instruction and branch-miss counts, which the shared machine's load does not move,
    /// run the test binary under `valgrind --tool=cachegrind --branch-sim=yes` with
    /// `REPLAY_ROUNDS=0` and `=5` and take the difference (`REPLAY_SET=some` or `none`: only the
    /// overlapping or the separated poses; `REPLAY_WITNESS=1`: each pose keeps what it remembered
    /// from the last round, as a pair between steps).
    #[test]
    #[ignore]
    fn replay_bench_poses() {
        let (p, poses) = bench_poses();
        let rounds: usize = std::env::var("REPLAY_ROUNDS").map_or(300, |v| v.parse().unwrap());
        let some: Vec<_> = poses
            .iter()
            .copied()
            .filter(|&(q, t)| overlap_convex(&p, &p, q, t).is_some())
            .collect();
        let none: Vec<_> = poses
            .iter()
            .copied()
            .filter(|&(q, t)| overlap_convex(&p, &p, q, t).is_none())
            .collect();
        // REPLAY_SET=some or none times only that set (for instruction counts of one kind)
        let only = std::env::var("REPLAY_SET").ok();
        let time = |set: &[(Quat, Vec3)], name: &str| {
            // the fastest of many short rounds: the least disturbed by other tenants
            let mut best = f64::INFINITY;
            let rounds = if only.as_deref().is_some_and(|o| o != name) {
                0
            } else {
                rounds
            };
            // REPLAY_WITNESS=1: each pose keeps its witness from round to round (as a pair from
            // step to step; a first, uncounted, call seeds it)
            let remember = std::env::var("REPLAY_WITNESS").is_ok_and(|v| v == "1");
            let mut witness = vec![NO_WITNESS; set.len()];
            if remember {
                for (&(q, t), w) in set.iter().zip(witness.iter_mut()) {
                    overlap_convex_with(&p, &p, q, t, w);
                }
            }
            for _ in 0..rounds {
                if !remember {
                    witness.fill(NO_WITNESS);
                }
                let start = std::time::Instant::now();
                let mut acc = 0.0;
                for (&(q, t), w) in set.iter().zip(witness.iter_mut()) {
                    acc += overlap_convex_with(&p, &p, q, std::hint::black_box(t), w).map_or(0.0, |o| o.volume);
                }
                std::hint::black_box(acc);
                best = best.min(start.elapsed().as_secs_f64() / set.len() as f64);
            }
            best * 1e9
        };
        println!(
            "replay: {} poses; overlapping ({}) {:.0} ns per call, apart ({}) {:.0} ns per call",
            poses.len(),
            some.len(),
            time(&some, "some"),
            none.len(),
            time(&none, "none")
        );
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
