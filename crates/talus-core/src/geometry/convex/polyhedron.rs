//! Construction of a [`ConvexPolyhedron`] from a closed triangle mesh: coplanar triangles merged
//! into polygon faces, corners on straight edges dropped, convexity checked, the face planes and
//! the vertex graph the clipper works on built once.

use crate::mesh::mass::mass_properties;
use crate::mesh::TriMesh;
use crate::{Real, Vec3};

/// Default convexity tolerance of [`ConvexPolyhedron::from_mesh`], relative to the bounding
/// radius: a vertex more than this in front of a face plane makes the mesh non-convex, and
/// adjacent triangles whose corners lie within it of each other's plane are merged into one face.
pub const CONVEX_TOLERANCE: Real = 1e-9;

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
    /// Vertex graph (see [`super::cut::Graph`]): the neighbours of vertex v are
    /// `nbr[start[v]..start[v + 1]]` and `lab` holds the face between consecutive ones (the
    /// faces around v).
    pub(super) start: Vec<u32>,
    pub(super) nbr: Vec<u32>,
    pub(super) lab: Vec<u32>,
    /// The face planes as the clipper's plane table starts: [weight 0 (the body is A), weight 1
    /// (it is B)]; see [`Self::planes`].
    pub(super) planes_as: [Vec<FacePlane>; 2],
}

/// The plane of a face of the working polyhedron, in its frame (A's, or B's when B is clipped),
/// and its weight in S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FacePlane {
    pub(super) normal: Vec3,
    pub(super) offset: Real,
    /// Weight of the face's area in S: 0 for a face of A, 1 for a face of B (or a wall's plane),
    /// 1/2 for a face coplanar with one of the other body with the same orientation (on both
    /// surfaces).
    pub(super) weight: Real,
}

impl ConvexPolyhedron {
    /// The polyhedron scaled by `s` > 0 about its frame's origin (same faces and graph).
    pub fn scaled(&self, s: Real) -> Self {
        let planes = |t: &[FacePlane]| -> Vec<FacePlane> {
            t.iter()
                .map(|p| FacePlane {
                    offset: p.offset * s,
                    ..*p
                })
                .collect()
        };
        ConvexPolyhedron {
            vertices: self.vertices.iter().map(|v| *v * s).collect(),
            faces: self
                .faces
                .iter()
                .map(|f| Face {
                    offset: f.offset * s,
                    ..f.clone()
                })
                .collect(),
            bounding_radius: self.bounding_radius * s,
            centre: self.centre * s,
            origin_radius: self.origin_radius * s,
            start: self.start.clone(),
            nbr: self.nbr.clone(),
            lab: self.lab.clone(),
            planes_as: [planes(&self.planes_as[0]), planes(&self.planes_as[1])],
        }
    }

    /// From a closed mesh (as checked by `mesh::repair::build`); `Err(reason)` if the mesh is
    /// not convex (some vertex more than [`CONVEX_TOLERANCE`] × the bounding radius in front of a
    /// face plane).
    pub fn from_mesh(mesh: &TriMesh) -> Result<Self, String> {
        Self::from_mesh_with_tolerance(mesh, CONVEX_TOLERANCE)
    }

    /// The face planes (normals and offsets; the weights are those of the body as A).
    pub(super) fn planes(&self) -> &[FacePlane] {
        &self.planes_as[0]
    }

    /// True when [`Self::from_mesh`] succeeds.
    pub fn is_convex(mesh: &TriMesh) -> bool {
        Self::from_mesh(mesh).is_ok()
    }

    /// [`Self::from_mesh`] with a chosen relative tolerance (for meshes whose coordinates were
    /// rounded, e.g. an STL file with 6 decimals, where flat faces are flat only to ~1e-6).
    pub fn from_mesh_with_tolerance(mesh: &TriMesh, rel_tol: Real) -> Result<Self, String> {
        let hull = crate::mesh::hull::convex_hull(&mesh.vertices).ok();
        Self::build(mesh, rel_tol, hull.as_deref())
    }

    /// [`Self::from_mesh_with_tolerance`] given the convex hull of the mesh's vertices (its
    /// triangles, indices into the mesh's vertices), or `None` when there is none.
    pub(super) fn build(mesh: &TriMesh, rel_tol: Real, hull: Option<&[[u32; 3]]>) -> Result<Self, String> {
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

        let edges = Edges::of(mesh)?;
        let (group, groups) = planar_regions(mesh, &edges, tol)?;
        let mut loops = boundary_loops(mesh, &edges, &group, &groups)?;
        drop_straight_corners(&mut loops, mesh.vertices.len())?;
        let (vertices, from) = compact_corners(mesh, &mut loops);
        let support = Support::of(mesh, hull);
        let faces = face_planes(mesh, loops, &groups, (&vertices, &from), (centre, tol), &support)?;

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

/// The triangle across each edge of each triangle, found once: `opp[3 t + k]` is across edge
/// k (corner k to corner k + 1) of triangle t, or `u32::MAX` if none.
struct Edges {
    opp: Vec<u32>,
}

impl Edges {
    /// `Err` if an edge is used twice in one direction.
    fn of(mesh: &TriMesh) -> Result<Self, String> {
        let sides = crate::mesh::edge_sides(&mesh.triangles);
        let mut opp = vec![u32::MAX; sides.len()];
        for group in sides.chunk_by(crate::mesh::EdgeSide::same_edge) {
            for (i, a) in group.iter().enumerate() {
                if let Some(b) = group[i + 1..].iter().find(|b| b.forward == a.forward) {
                    return Err(format!("edge {}-{} is used twice in one direction", b.from(), b.to()));
                }
            }
            if let [a, b] = group {
                opp[3 * a.tri as usize + a.k as usize] = b.tri;
                opp[3 * b.tri as usize + b.k as usize] = a.tri;
            }
        }
        Ok(Edges { opp })
    }

    /// The triangle across edge k of triangle t (from `mesh.triangles[t][k]` to the next corner).
    fn across(&self, mesh: &TriMesh, t: usize, k: usize) -> Result<u32, String> {
        match self.opp[3 * t + k] {
            u32::MAX => {
                let tri = mesh.triangles[t];
                Err(format!(
                    "edge {}-{} has no opposite edge: the mesh is not closed",
                    tri[k],
                    tri[(k + 1) % 3]
                ))
            }
            u => Ok(u),
        }
    }
}

/// Planar regions of triangles, grown from seeds in order of decreasing area (a good triangle's
/// plane, never a sliver's, decides), against the seed's plane (no drift along curved surfaces):
/// (region of each triangle, triangles of each region, the seed first).
fn planar_regions(mesh: &TriMesh, edges: &Edges, tol: Real) -> Result<(Vec<u32>, Vec<Vec<u32>>), String> {
    let nt = mesh.triangles.len();
    // Triangle planes.
    let mut tri_n = Vec::with_capacity(nt);
    let mut tri_area = Vec::with_capacity(nt);
    for t in 0..nt {
        let [a, b, c] = mesh.corners(t);
        let cr = (b - a).cross(c - a);
        tri_area.push(0.5 * cr.length());
        tri_n.push(cr.normalize_or_zero());
    }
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
            for k in 0..3 {
                let u = edges.across(mesh, t, k)? as usize;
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
    Ok((group, groups))
}

/// The boundary loop of each region (mesh vertex indices in order): its directed edges whose
/// opposite lies in another region; `Err` unless that is one simple closed polygon.
fn boundary_loops(mesh: &TriMesh, edges: &Edges, group: &[u32], groups: &[Vec<u32>]) -> Result<Vec<Vec<u32>>, String> {
    let mut loops: Vec<Vec<u32>> = Vec::with_capacity(groups.len());
    let mut bnd: Vec<(u32, u32)> = Vec::new();
    for (g, members) in groups.iter().enumerate() {
        bnd.clear();
        for &t in members {
            let tri = mesh.triangles[t as usize];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if group[edges.across(mesh, t as usize, k)? as usize] != g as u32 {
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
    Ok(loops)
}

/// Corners shared by exactly two faces lie on a straight edge between them: drops them from
/// both (keeps the two faces' shared edge identical).
fn drop_straight_corners(loops: &mut [Vec<u32>], nv: usize) -> Result<(), String> {
    let mut face_count = vec![0u32; nv];
    for lp in loops.iter() {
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
    Ok(())
}

/// Compacts the corners in order of first appearance: their positions and mesh indices, and the
/// loops renumbered.
fn compact_corners(mesh: &TriMesh, loops: &mut [Vec<u32>]) -> (Vec<Vec3>, Vec<u32>) {
    let mut remap = vec![u32::MAX; mesh.vertices.len()];
    let (mut vertices, mut from) = (Vec::new(), Vec::new());
    for lp in loops.iter_mut() {
        for v in lp.iter_mut() {
            if remap[*v as usize] == u32::MAX {
                remap[*v as usize] = vertices.len() as u32;
                vertices.push(mesh.vertices[*v as usize]);
                from.push(*v);
            }
            *v = remap[*v as usize];
        }
    }
    (vertices, from)
}

/// The faces with their planes (Newell's normal of the loop; offset: mean over its corners),
/// then convexity: every mesh vertex behind or within tol of every face plane, every face flat
/// within tol. `corners` holds the corners' positions and their mesh indices.
fn face_planes(
    mesh: &TriMesh,
    loops: Vec<Vec<u32>>,
    groups: &[Vec<u32>],
    corners: (&[Vec3], &[u32]),
    (centre, tol): (Vec3, Real),
    support: &Support,
) -> Result<Vec<Face>, String> {
    let (vertices, from) = corners;
    let mut hint = 0;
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
        let (i, top) = support.farthest(mesh, normal, from[lp[0] as usize], hint);
        hint = i;
        let d = top - offset;
        if d > tol {
            return Err(format!(
                "vertex {i} lies {d:e} in front of the plane of face {f} (tolerance {tol:e}): the mesh is not convex"
            ));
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
    Ok(faces)
}

/// The farthest mesh vertex along a direction, found by climbing the vertex graph of the convex
/// hull of the mesh's vertices (on a convex polytope a vertex no neighbour of which is farther is
/// the farthest): a few steps from a corner of the face being checked instead of a pass over
/// every vertex, which made meshes of 1e6 triangles take hours.
enum Support {
    /// Neighbours of hull corner v (mesh indices): `nbr[start[v]..start[v + 1]]`; `start` has
    /// an entry per mesh vertex (none for vertices inside the hull).
    Hull { start: Vec<u32>, nbr: Vec<u32> },
    /// No hull (flat or non-finite points): every vertex is tried.
    All,
}

impl Support {
    fn of(mesh: &TriMesh, hull: Option<&[[u32; 3]]>) -> Self {
        let Some(tris) = hull else {
            return Support::All;
        };
        let mut pairs: Vec<(u32, u32)> = tris
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
            .collect();
        pairs.sort_unstable();
        let mut start = vec![0u32; mesh.vertices.len() + 1];
        for &(a, _) in &pairs {
            start[a as usize + 1] += 1;
        }
        for v in 0..mesh.vertices.len() {
            start[v + 1] += start[v];
        }
        Support::Hull {
            start,
            nbr: pairs.into_iter().map(|p| p.1).collect(),
        }
    }

    /// (index, n · position) of a vertex farthest along n, starting the climb at `first` when it
    /// is a hull corner, else at `hint`.
    fn farthest(&self, mesh: &TriMesh, n: Vec3, first: u32, hint: usize) -> (usize, Real) {
        let at = |i: usize| n.dot(mesh.vertices[i]);
        match self {
            Support::All => (0..mesh.vertices.len())
                .map(|i| (i, at(i)))
                .fold((0, Real::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b }),
            Support::Hull { start, nbr } => {
                let is_corner = |v: usize| start[v + 1] > start[v];
                let mut cur = if is_corner(first as usize) {
                    first as usize
                } else {
                    hint
                };
                if !is_corner(cur) {
                    cur = (0..mesh.vertices.len()).find(|&v| is_corner(v)).unwrap_or(0);
                }
                let mut best = at(cur);
                loop {
                    let mut next = cur;
                    for &w in &nbr[start[cur] as usize..start[cur + 1] as usize] {
                        let d = at(w as usize);
                        if d > best {
                            (best, next) = (d, w as usize);
                        }
                    }
                    if next == cur {
                        return (cur, best);
                    }
                    cur = next;
                }
            }
        }
    }
}

/// (start, nbr, lab) of a [`super::cut::Graph`].
type Adjacency = (Vec<u32>, Vec<u32>, Vec<u32>);

/// The vertex graph of a polyhedron from its faces (corners counter-clockwise seen from outside),
/// as (start, nbr, lab) of a [`super::cut::Graph`]; `Err` if the faces around some corner do not
/// close into one fan (not a closed 2-manifold).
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
