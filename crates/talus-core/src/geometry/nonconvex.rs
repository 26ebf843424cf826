//! The overlap of two non-convex bodies as a list of connected regions, from their convex parts
//! (`mesh::decompose`): every pair of parts whose bounding spheres meet is clipped exactly
//! (`convex::overlap_convex`), and two part-pair overlaps belong to one region when they touch
//! across a face the parts of one body share — (i, j) and (i', j) when parts i and i' of A share
//! a face that part j of B reaches into with positive area, and likewise across B's shared
//! faces. A region's volume and first moment are the sums over its pairs; its vector area S,
//! summed over the pairs' B-side areas, is exactly that of B's surface inside A there: a face
//! that two parts of B share is crossed by A from both sides within one region and cancels, and
//! A's own faces carry no weight in S (docs/volumetric-model.md, "Geometry of one contact").
//!
//! Each region is one contact of the volumetric law; its identity from step to step is the set
//! of part pairs it covers (`contact::regions`).

use crate::geometry::convex::{overlap_convex, overlap_halfspace, ClipScratch, ConvexPolyhedron, Face, Overlap};
use crate::mesh::decompose::{behind, ConvexParts};
use crate::{Quat, Real, Vec3};

/// A body's convex parts with the faces neighbouring parts share.
#[derive(Clone, Debug)]
pub struct Parts {
    /// The parts, in the body's frame.
    pub parts: Vec<ConvexPolyhedron>,
    /// The faces neighbouring parts share.
    pub shared: Vec<Shared>,
    /// A tree of bounding spheres over the parts.
    pub tree: Vec<SphereNode>,
    /// The parts in the tree's leaf order.
    pub order: Vec<u32>,
    /// The convex hull of the body.
    pub hull: ConvexPolyhedron,
    /// A 26-sided polytope holding the body (n, d: n·x ≤ d).
    pub bound: Vec<(Vec3, Real)>,
    /// Each part's extent along the 13 directions of [`dop_directions`]: (lowest, highest).
    pub slabs: Vec<[(Real, Real); 13]>,
    /// Each part's neighbours: `adj[adj_start[i]..adj_start[i + 1]]` holds (the other part,
    /// the shared face's index in `shared`), ascending.
    pub adj_start: Vec<u32>,
    /// See `adj_start`.
    pub adj: Vec<[u32; 2]>,
    /// The largest part's bounding radius (the scale of the tolerances).
    pub size: Real,
}

/// One connected region of the overlap.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Volume V°.
    pub volume: Real,
    /// Centroid, in A's frame.
    pub centroid: Vec3,
    /// Vector area S of B's surface inside A in this region, pointing from B into A.
    pub area_vector: Vec3,
    /// The part pairs (of A, of B) that make it, ascending.
    pub pairs: Vec<[u32; 2]>,
}

impl Region {
    /// The region's geometry in the world, for a body (whose frame it is given in) at `x`
    /// turned by `q`.
    pub fn posed(&self, x: Vec3, q: Quat) -> crate::geometry::VolumeContact {
        crate::geometry::VolumeContact {
            volume: self.volume,
            centre: x + q * self.centroid,
            area_vector: q * self.area_vector,
        }
    }
}

/// A face two parts share: (part i, part k, the polygon, counter-clockwise about i's outward
/// normal), i < k.
pub type Shared = (u32, u32, Vec<Vec3>);

/// A node of a tree of bounding spheres over a body's parts: a sphere holding its parts'
/// bounding spheres, and either two children or a run of parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereNode {
    /// Centre, in the body's frame.
    pub centre: Vec3,
    /// Radius.
    pub radius: Real,
    /// Leaf: the parts `first..first + count` of [`Parts::order`]; inner node (`count` 0): the
    /// children `first` and `first + 1`.
    pub first: u32,
    /// Parts in a leaf (0 for an inner node).
    pub count: u32,
}

/// Parts per leaf of the sphere tree.
const LEAF_PARTS: usize = 4;

/// A body's parts as the region code reads them (a convex body is its one part).
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// The parts, in the body's frame.
    pub parts: &'a [ConvexPolyhedron],
    /// The faces neighbouring parts share.
    pub shared: &'a [Shared],
    /// The sphere tree over the parts (empty: test every part).
    pub tree: &'a [SphereNode],
    /// The parts in the tree's leaf order.
    pub order: &'a [u32],
    /// The body's convex hull (a convex body: itself).
    pub hull: &'a ConvexPolyhedron,
    /// A bounding polytope of few planes (n, d: n·x ≤ d) holding the body, for the search;
    /// empty: the hull's faces.
    pub bound: &'a [(Vec3, Real)],
    /// Each part's extent along the directions of [`dop_directions`] (empty: none).
    pub slabs: &'a [[(Real, Real); 13]],
    /// `adj[adj_start[i]..adj_start[i + 1]]`: part i's neighbours across shared faces, as
    /// (the other part, the face's index in `shared`), ascending.
    pub adj_start: &'a [u32],
    /// See `adj_start`.
    pub adj: &'a [[u32; 2]],
    /// The largest part's bounding radius (the scale of the tolerances).
    pub size: Real,
}

impl<'a> View<'a> {
    /// A convex body as its one part.
    pub fn convex(p: &'a ConvexPolyhedron) -> Self {
        View {
            parts: std::slice::from_ref(p),
            shared: &[],
            tree: &[],
            order: &[],
            hull: p,
            bound: &[],
            slabs: &[],
            adj_start: &[],
            adj: &[],
            size: p.bounding_radius,
        }
    }

    /// Whether the sphere (`c`, `r`), in this body's frame, may meet the body: false when it
    /// lies wholly beyond one plane of the bounding polytope (a conservative test).
    #[inline]
    fn may_meet(&self, c: Vec3, r: Real) -> bool {
        if self.bound.is_empty() {
            return sphere_may_meet(self.hull, c, r);
        }
        c.distance(self.hull.centre) <= r + self.hull.bounding_radius
            && self.bound.iter().all(|&(n, d)| n.dot(c) - d <= r)
    }

    /// The faces parts `i` and `k` share (indices into `shared`).
    #[inline]
    fn faces_between(&self, i: u32, k: u32) -> impl Iterator<Item = u32> + 'a {
        let list = self.shared_of(i);
        let from = list.partition_point(|e| e[0] < k);
        list[from..].iter().take_while(move |e| e[0] == k).map(|e| e[1])
    }

    /// Part `i`'s neighbours: (the other part, the shared face).
    #[inline]
    fn shared_of(&self, i: u32) -> &'a [[u32; 2]] {
        if self.adj_start.is_empty() {
            return &[];
        }
        &self.adj[self.adj_start[i as usize] as usize..self.adj_start[i as usize + 1] as usize]
    }
}

/// The 13 directions of a 26-sided bounding polytope: the axes, the cube's diagonals and its
/// face diagonals.
fn dop_directions() -> [Vec3; 13] {
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let s3 = 1.0 / (3.0 as Real).sqrt();
    [
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        Vec3::new(s3, s3, s3),
        Vec3::new(s3, s3, -s3),
        Vec3::new(s3, -s3, s3),
        Vec3::new(-s3, s3, s3),
        Vec3::new(s2, s2, 0.0),
        Vec3::new(s2, -s2, 0.0),
        Vec3::new(s2, 0.0, s2),
        Vec3::new(s2, 0.0, -s2),
        Vec3::new(0.0, s2, s2),
        Vec3::new(0.0, s2, -s2),
    ]
}

/// A part's extent along the directions of [`dop_directions`].
fn slabs_of(p: &ConvexPolyhedron) -> [(Real, Real); 13] {
    dop_directions().map(|d| {
        p.vertices
            .iter()
            .map(|v| d.dot(*v))
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)))
    })
}

/// Whether the sphere (`c`, `r`) may meet the slabs `sl`: false when it lies wholly beyond one.
#[inline]
fn sphere_in_slabs(sl: &[(Real, Real); 13], dirs: &[Vec3; 13], c: Vec3, r: Real) -> bool {
    sl.iter().zip(dirs).all(|(&(lo, hi), d)| {
        let x = d.dot(c);
        x - r <= hi && x + r >= lo
    })
}

/// The 26 planes bounding `points` along the directions of [`dop_directions`].
fn dop(points: impl Iterator<Item = Vec3> + Clone) -> Vec<(Vec3, Real)> {
    let mut out = Vec::with_capacity(26);
    for d in dop_directions() {
        let (lo, hi) = points
            .clone()
            .map(|p| d.dot(p))
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        out.push((d, hi));
        out.push((-d, -lo));
    }
    out
}

/// Whether the sphere (`c`, `r`) may meet convex polyhedron `p`: false when it lies wholly
/// beyond one of `p`'s face planes (a conservative test).
#[inline]
fn sphere_may_meet(p: &ConvexPolyhedron, c: Vec3, r: Real) -> bool {
    if c.distance(p.centre) > r + p.bounding_radius {
        return false;
    }
    p.faces.iter().all(|f| f.normal.dot(c) - f.offset <= r)
}

/// The parts of `a` whose bounding spheres come within `margin` of body `other`'s bounding
/// polytope (the map x ↦ `q` x + `t` takes a's frame into other's), found down a's sphere
/// tree, ascending.
fn parts_near(a: View, other: View, (q, t): (Quat, Vec3), margin: Real, out: &mut Vec<u32>) {
    out.clear();
    let may = |c: Vec3, r: Real| other.may_meet(q * c + t, r + margin);
    if a.tree.is_empty() {
        out.extend(
            (0..a.parts.len() as u32).filter(|&i| may(a.parts[i as usize].centre, a.parts[i as usize].bounding_radius)),
        );
        return;
    }
    let mut stack = vec![0u32];
    while let Some(k) = stack.pop() {
        let n = a.tree[k as usize];
        if !may(n.centre, n.radius) {
            continue;
        }
        if n.count == 0 {
            stack.extend([n.first, n.first + 1]);
            continue;
        }
        for &i in &a.order[n.first as usize..(n.first + n.count) as usize] {
            let p = &a.parts[i as usize];
            if may(p.centre, p.bounding_radius) {
                out.push(i);
            }
        }
    }
    out.sort_unstable();
}

/// A tree of bounding spheres over `parts` (median splits of the parts' centres along the
/// widest axis), with the parts in leaf order.
fn sphere_tree(parts: &[ConvexPolyhedron]) -> (Vec<SphereNode>, Vec<u32>) {
    let mut order: Vec<u32> = (0..parts.len() as u32).collect();
    let mut nodes = Vec::new();
    if parts.is_empty() {
        return (nodes, order);
    }
    nodes.push(SphereNode {
        centre: Vec3::ZERO,
        radius: 0.0,
        first: 0,
        count: 0,
    });
    // (node, range of `order`)
    let mut stack = vec![(0usize, 0usize, parts.len())];
    while let Some((k, a, b)) = stack.pop() {
        let members = &order[a..b];
        // a sphere about the centres' bounding box's middle holding every part's sphere
        let (lo, hi) = members.iter().fold(
            (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY)),
            |(l, h), &i| (l.min(parts[i as usize].centre), h.max(parts[i as usize].centre)),
        );
        let centre = 0.5 * (lo + hi);
        let radius = members
            .iter()
            .map(|&i| centre.distance(parts[i as usize].centre) + parts[i as usize].bounding_radius)
            .fold(0.0, Real::max);
        nodes[k].centre = centre;
        nodes[k].radius = radius;
        if b - a <= LEAF_PARTS {
            nodes[k].first = a as u32;
            nodes[k].count = (b - a) as u32;
            continue;
        }
        let d = hi - lo;
        let axis = if d.x >= d.y && d.x >= d.z {
            0
        } else if d.y >= d.z {
            1
        } else {
            2
        };
        let mid = (a + b) / 2;
        order[a..b].sort_by(|&i, &j| {
            parts[i as usize].centre[axis]
                .total_cmp(&parts[j as usize].centre[axis])
                .then(i.cmp(&j))
        });
        let first = nodes.len();
        for _ in 0..2 {
            nodes.push(SphereNode {
                centre: Vec3::ZERO,
                radius: 0.0,
                first: 0,
                count: 0,
            });
        }
        nodes[k].first = first as u32;
        nodes[k].count = 0;
        stack.push((first, a, mid));
        stack.push((first + 1, mid, b));
    }
    (nodes, order)
}

/// Each part's neighbours, as (start per part, (other part, shared-face index) ascending).
fn adjacency(n: usize, shared: &[Shared]) -> (Vec<u32>, Vec<[u32; 2]>) {
    let mut lists: Vec<Vec<[u32; 2]>> = vec![Vec::new(); n];
    for (s, (i, k, _)) in shared.iter().enumerate() {
        lists[*i as usize].push([*k, s as u32]);
        lists[*k as usize].push([*i, s as u32]);
    }
    let mut start = vec![0u32];
    let mut adj = Vec::new();
    for mut l in lists {
        l.sort_unstable();
        adj.extend(l);
        start.push(adj.len() as u32);
    }
    (start, adj)
}

/// The convex hull of the parts' corners (the body's hull).
fn hull_of(parts: &[ConvexPolyhedron]) -> ConvexPolyhedron {
    let corners: Vec<Vec3> = parts.iter().flat_map(|p| p.vertices.iter().copied()).collect();
    match ConvexPolyhedron::hull_of_points(&corners) {
        Ok(h) => h,
        // a decomposition always has a solid hull; should it not be built, a box holding every
        // corner stands in (the search only needs a bound)
        Err(_) => {
            let (lo, hi) = corners.iter().fold(
                (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY)),
                |(l, h), v| (l.min(*v), h.max(*v)),
            );
            let mut m = crate::mesh::primitives::cuboid(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
            for v in &mut m.vertices {
                *v += lo;
            }
            ConvexPolyhedron::from_mesh(&m).expect("a box")
        }
    }
}

/// The part pairs (of A, of B posed by (`q`, `t`)) that may come within `m` of each other,
/// ascending: among A's parts near B's bounding polytope and B's parts near A's (each found
/// down its sphere tree), so that a light contact between two bodies of many parts tests only
/// the parts near it; of those, the pairs whose spheres come within `m` of each other and of
/// the other's face planes, and whose corners lie within `m` of each face plane of the other.
fn candidate_pairs(a: View, b: View, q: Quat, t: Vec3, m: Real, out: &mut Vec<[u32; 2]>) {
    out.clear();
    let (qi, ti) = (q.inverse(), -(q.inverse() * t));
    let (mut la, mut lb) = (Vec::new(), Vec::new());
    // A's parts in B's frame: x ↦ q⁻¹ x − q⁻¹ t
    parts_near(a, b, (qi, ti), m, &mut la);
    if la.is_empty() {
        return;
    }
    parts_near(b, a, (q, t), m, &mut lb);
    if lb.is_empty() {
        return;
    }
    // the near parts' corners in the other body's frame, once: (start per listed part, corners)
    let moved = |list: &[u32], v: View, (q, t): (Quat, Vec3)| {
        let mut start = Vec::with_capacity(list.len() + 1);
        let mut pts = Vec::new();
        start.push(0u32);
        for &i in list {
            pts.extend(v.parts[i as usize].vertices.iter().map(|x| q * *x + t));
            start.push(pts.len() as u32);
        }
        (start, pts)
    };
    let (sa, va) = moved(&la, a, (qi, ti));
    let (sb, vb) = moved(&lb, b, (q, t));
    // separated when the other's corners all lie beyond one face plane
    let apart = |p: &ConvexPolyhedron, corners: &[Vec3]| {
        p.faces
            .iter()
            .any(|f| corners.iter().all(|x| f.normal.dot(*x) - f.offset > m))
    };
    let dirs = dop_directions();
    // and their centres
    let cb: Vec<Vec3> = lb.iter().map(|&j| q * b.parts[j as usize].centre + t).collect();
    let ca_b: Vec<Vec3> = la.iter().map(|&i| qi * a.parts[i as usize].centre + ti).collect();
    for (x, &i) in la.iter().enumerate() {
        let pa = &a.parts[i as usize];
        let ca = &va[sa[x] as usize..sa[x + 1] as usize];
        for (y, &j) in lb.iter().enumerate() {
            let pb = &b.parts[j as usize];
            // the spheres, each part's sphere against the other's planes, then its corners
            if cb[y].distance_squared(pa.centre) > (pa.bounding_radius + pb.bounding_radius + m).powi(2) {
                continue;
            }
            // each part's sphere against the other's slabs (both have them) or face planes
            let (ra, rb) = (pa.bounding_radius + m, pb.bounding_radius + m);
            let near = if !a.slabs.is_empty() && !b.slabs.is_empty() {
                sphere_in_slabs(&a.slabs[i as usize], &dirs, cb[y], rb)
                    && sphere_in_slabs(&b.slabs[j as usize], &dirs, ca_b[x], ra)
            } else {
                pa.faces.iter().all(|f| f.normal.dot(cb[y]) - f.offset <= rb)
                    && pb.faces.iter().all(|f| f.normal.dot(ca_b[x]) - f.offset <= ra)
            };
            if !near {
                continue;
            }
            // the corners against the face planes, for parts of few faces
            let vbj = &vb[sb[y] as usize..sb[y + 1] as usize];
            if (pa.faces.len() <= FEW_FACES && apart(pa, vbj)) || (pb.faces.len() <= FEW_FACES && apart(pb, ca)) {
                continue;
            }
            out.push([i, j]);
        }
    }
}

impl Parts {
    /// The parts of a decomposition with their shared faces (found once: coplanar faces of
    /// opposite normals whose polygons overlap with positive area).
    pub fn new(d: ConvexParts) -> Self {
        let parts = d.parts;
        let size = parts
            .iter()
            .map(|p| p.centre.length() + p.bounding_radius)
            .fold(0.0, Real::max);
        let eps = 1e-10 * size;
        let mut shared = Vec::new();
        for i in 0..parts.len() {
            for k in i + 1..parts.len() {
                let (p, q) = (&parts[i], &parts[k]);
                if p.centre.distance(q.centre) > p.bounding_radius + q.bounding_radius + eps {
                    continue;
                }
                for fp in &p.faces {
                    for fq in &q.faces {
                        if fp.normal.dot(fq.normal) > -1.0 + 1e-9 || (fp.offset + fq.offset).abs() > eps {
                            continue;
                        }
                        let poly = clip_polygon(&polygon(p, fp), q, fq.normal, eps);
                        if polygon_area(&poly, fp.normal) > eps * eps {
                            shared.push((i as u32, k as u32, poly));
                        }
                    }
                }
            }
        }
        let (tree, order) = sphere_tree(&parts);
        let hull = hull_of(&parts);
        let bound = dop(hull.vertices.iter().copied());
        let slabs = parts.iter().map(slabs_of).collect();
        let (adj_start, adj) = adjacency(parts.len(), &shared);
        let size = parts.iter().map(|p| p.bounding_radius).fold(0.0, Real::max);
        Parts {
            parts,
            shared,
            tree,
            order,
            hull,
            bound,
            slabs,
            adj_start,
            adj,
            size,
        }
    }

    /// The parts as the region code reads them.
    pub fn view(&self) -> View<'_> {
        View {
            parts: &self.parts,
            shared: &self.shared,
            tree: &self.tree,
            order: &self.order,
            hull: &self.hull,
            bound: &self.bound,
            slabs: &self.slabs,
            adj_start: &self.adj_start,
            adj: &self.adj,
            size: self.size,
        }
    }

    /// Every length × `s` > 0.
    pub fn scaled(&self, s: Real) -> Self {
        Parts {
            parts: self.parts.iter().map(|p| p.scaled(s)).collect(),
            shared: self
                .shared
                .iter()
                .map(|(i, k, poly)| (*i, *k, poly.iter().map(|v| *v * s).collect()))
                .collect(),
            tree: self
                .tree
                .iter()
                .map(|n| SphereNode {
                    centre: n.centre * s,
                    radius: n.radius * s,
                    ..*n
                })
                .collect(),
            order: self.order.clone(),
            hull: self.hull.scaled(s),
            bound: self.bound.iter().map(|&(n, d)| (n, d * s)).collect(),
            slabs: self
                .slabs
                .iter()
                .map(|sl| sl.map(|(lo, hi)| (lo * s, hi * s)))
                .collect(),
            adj_start: self.adj_start.clone(),
            adj: self.adj.clone(),
            size: self.size * s,
        }
    }
}

/// The corners of face `f` of `p`.
fn polygon(p: &ConvexPolyhedron, f: &Face) -> Vec<Vec3> {
    f.vertices.iter().map(|&v| p.vertices[v as usize]).collect()
}

/// The part of polygon `poly` inside convex polyhedron `q`'s faces other than the one of
/// normal `skip` (the polygon lies in that face's plane).
fn clip_polygon(poly: &[Vec3], q: &ConvexPolyhedron, skip: Vec3, eps: Real) -> Vec<Vec3> {
    let planes = q
        .faces
        .iter()
        .filter(|f| f.normal.dot(skip) <= 1.0 - 1e-9)
        .map(|f| (f.normal, f.offset));
    clip_by(poly, planes, eps)
}

/// The part of polygon `poly` behind every plane (n, d) (n·x ≤ d, to `eps`); empty once fewer
/// than three corners are left.
fn clip_by(poly: &[Vec3], planes: impl Iterator<Item = (Vec3, Real)>, eps: Real) -> Vec<Vec3> {
    let mut out = poly.to_vec();
    for (n, d) in planes {
        let s: Vec<Real> = out.iter().map(|x| n.dot(*x) - d).collect();
        out = behind(&out, &s, eps);
        if out.len() < 3 {
            return Vec::new();
        }
    }
    out
}

/// Area of a planar polygon about normal `n`.
fn polygon_area(poly: &[Vec3], n: Vec3) -> Real {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut s = Vec3::ZERO;
    for i in 1..poly.len() - 1 {
        s += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    0.5 * s.dot(n).abs()
}

/// Whether the shared polygon `poly` (in its body's frame) meets convex polyhedron `other`
/// posed by (`q`, `t`) in that frame with positive area: the polygon is clipped by `other`'s
/// face planes.
fn crosses(poly: &[Vec3], other: &ConvexPolyhedron, (q, t): (Quat, Vec3), eps: Real) -> bool {
    const CAP: usize = 64;
    let slow = || {
        let n = (poly[1] - poly[0]).cross(poly[2] - poly[0]).normalize_or_zero();
        let planes = other.faces.iter().map(|f| {
            let fnrm = q * f.normal;
            (fnrm, f.offset + fnrm.dot(t))
        });
        polygon_area(&clip_by(poly, planes, 0.0), n) > eps * eps
    };
    if poly.len() > CAP / 2 {
        return slow();
    }
    // the polygon in other's frame, clipped there by the face planes that cut it (a plane
    // farther from its centre than its radius leaves it whole or removes it), in two fixed
    // buffers
    let qi = q.inverse();
    let (mut a, mut b) = ([Vec3::ZERO; CAP], [Vec3::ZERO; CAP]);
    let mut n = poly.len();
    for (k, x) in poly.iter().enumerate() {
        a[k] = qi * (*x - t);
    }
    let centre = a[..n].iter().copied().sum::<Vec3>() / n as Real;
    let radius = a[..n].iter().map(|x| x.distance(centre)).fold(0.0, Real::max);
    let mut s = [0.0 as Real; CAP];
    for f in &other.faces {
        let d = f.normal.dot(centre) - f.offset;
        if d < -radius {
            continue;
        }
        if d > radius {
            return false;
        }
        let (mut front, mut back) = (false, false);
        for k in 0..n {
            s[k] = f.normal.dot(a[k]) - f.offset;
            front |= s[k] > 0.0;
            back |= s[k] < 0.0;
        }
        if !back {
            return false;
        }
        if !front {
            continue;
        }
        if n + 1 > CAP {
            return slow();
        }
        let mut m = 0;
        for i in 0..n {
            let j = (i + 1) % n;
            if s[i] <= 0.0 {
                b[m] = a[i];
                m += 1;
            }
            if (s[i] < 0.0 && s[j] > 0.0) || (s[i] > 0.0 && s[j] < 0.0) {
                b[m] = a[i] + (a[j] - a[i]) * (s[i] / (s[i] - s[j]));
                m += 1;
            }
        }
        if m < 3 {
            return false;
        }
        std::mem::swap(&mut a, &mut b);
        n = m;
    }
    let mut area = Vec3::ZERO;
    for i in 1..n - 1 {
        area += (a[i] - a[0]).cross(a[i + 1] - a[0]);
    }
    0.5 * area.length() > eps * eps
}

/// The part pairs of two bodies that may touch, kept from one evaluation to the next while the
/// bodies' relative pose stays within its margin: a cache that saves the search (the pairs
/// clipped are a superset of those that touch, so the regions are the same with or without
/// it, bit for bit).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PairCache {
    /// B's pose in A's frame when the list was made.
    q: Quat,
    t: Vec3,
    /// How far any point of B may move relative to A before the list is made again.
    margin: Real,
    /// The part pairs within `margin` of each other then, ascending.
    pairs: Vec<[u32; 2]>,
    /// Made at least once.
    valid: bool,
}

/// Parts of more faces than this skip the corner test of the search (it costs more than the
/// clipping it would save).
const FEW_FACES: usize = 24;

/// The margin of a [`PairCache`], as a fraction of the smaller body's largest part.
const CACHE_MARGIN: Real = 0.02;

/// The overlap regions of A (in its frame) and B posed by (`q`, `t`): B's point p lands at
/// q p + t in A's frame. Regions in ascending order of their first part pair; empty when the
/// bodies do not overlap.
pub fn overlap_regions(a: View, b: View, q: Quat, t: Vec3, scratch: &mut ClipScratch) -> Vec<Region> {
    let mut cand = Vec::new();
    candidate_pairs(a, b, q, t, 0.0, &mut cand);
    cand.sort_unstable();
    regions_of(a, b, q, t, &cand, scratch)
}

/// [`overlap_regions`] with the pair's [`PairCache`] (the same regions, fewer searches).
pub fn overlap_regions_cached(
    a: View,
    b: View,
    q: Quat,
    t: Vec3,
    cache: &mut PairCache,
    scratch: &mut ClipScratch,
) -> Vec<Region> {
    // the part pairs that may touch, ascending: from the cache while B has moved by less than
    // its margin relative to A (|Δt| + 2 sin(Δθ/2) × B's reach from its origin)
    let moved = if cache.valid {
        let d = q * cache.q.inverse();
        (t - cache.t).length() + 2.0 * Vec3::new(d.x, d.y, d.z).length() * b.hull.origin_radius
    } else {
        Real::INFINITY
    };
    if moved > cache.margin {
        let m = CACHE_MARGIN * a.size.min(b.size);
        candidate_pairs(a, b, q, t, m, &mut cache.pairs);
        cache.pairs.sort_unstable();
        *cache = PairCache {
            q,
            t,
            margin: m,
            pairs: std::mem::take(&mut cache.pairs),
            valid: true,
        };
    }
    regions_of(a, b, q, t, &cache.pairs, scratch)
}

/// The regions from the part pairs `cand` (ascending) that may touch.
fn regions_of(a: View, b: View, q: Quat, t: Vec3, cand: &[[u32; 2]], scratch: &mut ClipScratch) -> Vec<Region> {
    let eps = 1e-10 * a.size.max(b.size);
    let mut hits: Vec<([u32; 2], Overlap)> = Vec::new();
    for &[i, j] in cand {
        let (pa, pb) = (&a.parts[i as usize], &b.parts[j as usize]);
        // a cached pair whose spheres are apart now
        if (q * pb.centre + t).distance_squared(pa.centre) > (pa.bounding_radius + pb.bounding_radius).powi(2) {
            continue;
        }
        if let Some(o) = overlap_convex(pa, pb, q, t, scratch) {
            hits.push(([i, j], o));
        }
    }
    // union–find over the hits, joined across shared faces: (i, j) and (k, j) when A's parts i
    // and k share a face that B's part j crosses; (i, j) and (i, k) likewise across B's
    let mut uf = UnionFind::new(hits.len());
    let (qi, ti) = (q.inverse(), -(q.inverse() * t));
    for h1 in 0..hits.len() {
        for h2 in h1 + 1..hits.len() {
            let ([i1, j1], [i2, j2]) = (hits[h1].0, hits[h2].0);
            if (j1 != j2 && i1 != i2) || uf.find(h1) == uf.find(h2) {
                // no face between them, or joined already (through others)
                continue;
            }
            let joined = if j1 == j2 {
                a.faces_between(i1, i2)
                    .any(|s| crosses(&a.shared[s as usize].2, &b.parts[j1 as usize], (q, t), eps))
            } else if i1 == i2 {
                // B's shared face in B's frame against A's part posed in B's frame
                b.faces_between(j1, j2)
                    .any(|s| crosses(&b.shared[s as usize].2, &a.parts[i1 as usize], (qi, ti), eps))
            } else {
                false
            };
            if joined {
                uf.join(h1, h2);
            }
        }
    }
    gather(&hits, &mut uf)
}

/// The overlap regions of body A (in its frame) with the solid half-space {x : n·x < d}
/// (`n` unit, in A's frame): each part's piece behind the plane (`convex::overlap_halfspace`,
/// S its cap on the plane), joined where two parts share a face that reaches behind the
/// plane with positive area. A region's S is the plane's section of the body there. Region
/// pairs are (part, 0).
pub fn halfspace_regions(a: View, n: Vec3, d: Real, scratch: &mut ClipScratch) -> Vec<Region> {
    let eps = 1e-10 * a.size;
    let mut hits = Vec::new();
    for (i, pa) in a.parts.iter().enumerate() {
        if n.dot(pa.centre) - d >= pa.bounding_radius {
            continue;
        }
        if let Some(o) = overlap_halfspace(pa, n, d, scratch) {
            hits.push(([i as u32, 0], o));
        }
    }
    let mut uf = UnionFind::new(hits.len());
    let index = |part: u32| hits.binary_search_by_key(&part, |h| h.0[0]).ok();
    for (i, k, poly) in a.shared {
        let (Some(x), Some(y)) = (index(*i), index(*k)) else {
            continue;
        };
        let behind = clip_by(poly, std::iter::once((n, d)), 0.0);
        if polygon_area3(&behind) > eps * eps {
            uf.join(x, y);
        }
    }
    gather(&hits, &mut uf)
}

/// Vector-area magnitude of a planar polygon.
fn polygon_area3(poly: &[Vec3]) -> Real {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut s = Vec3::ZERO;
    for i in 1..poly.len() - 1 {
        s += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    0.5 * s.length()
}

/// Disjoint sets over the hits of one overlap.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }

    fn join(&mut self, a: usize, b: usize) {
        let (x, y) = (self.find(a), self.find(b));
        self.0[x] = y;
    }
}

/// The regions of joined hits: volumes, first moments and vector areas summed over each set,
/// in ascending order of each region's first pair.
fn gather(hits: &[([u32; 2], Overlap)], uf: &mut UnionFind) -> Vec<Region> {
    let mut regions: Vec<(usize, Region)> = Vec::new();
    for (h, &(pair, o)) in hits.iter().enumerate() {
        let root = uf.find(h);
        let r = match regions.iter_mut().find(|(r, _)| *r == root) {
            Some((_, r)) => r,
            None => {
                regions.push((
                    root,
                    Region {
                        volume: 0.0,
                        centroid: Vec3::ZERO,
                        area_vector: Vec3::ZERO,
                        pairs: Vec::new(),
                    },
                ));
                &mut regions.last_mut().unwrap().1
            }
        };
        r.volume += o.volume;
        r.centroid += o.volume * o.centroid;
        r.area_vector += o.area_vector;
        r.pairs.push(pair);
    }
    regions
        .into_iter()
        .map(|(_, mut r)| {
            r.centroid /= r.volume;
            r
        })
        .collect()
}

/// Seconds per call, of `reps` calls, spent (finding the part pairs that may touch, clipping
/// them, the whole of [`overlap_regions`] without a cache), for the benchmark's breakdown.
#[doc(hidden)]
pub fn cost_breakdown(a: View, b: View, q: Quat, t: Vec3, reps: usize, scratch: &mut ClipScratch) -> [f64; 3] {
    let mut cand = Vec::new();
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        candidate_pairs(a, b, q, t, 0.0, &mut cand);
    }
    let search = t0.elapsed().as_secs_f64() / reps as f64;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        for [i, j] in &cand {
            std::hint::black_box(overlap_convex(
                &a.parts[*i as usize],
                &b.parts[*j as usize],
                q,
                t,
                scratch,
            ));
        }
    }
    let clip = t0.elapsed().as_secs_f64() / reps as f64;
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(overlap_regions(a, b, q, t, scratch));
    }
    [search, clip, t0.elapsed().as_secs_f64() / reps as f64]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::decompose::{decompose, tests::u_shape};
    use crate::mesh::primitives::{cuboid, icosphere};

    fn box_at(lo: Vec3, hi: Vec3) -> ConvexPolyhedron {
        let mut m = cuboid(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z);
        for v in &mut m.vertices {
            *v += lo;
        }
        ConvexPolyhedron::from_mesh(&m).unwrap()
    }

    /// A box pressed into both prongs of a U (outline (0,0) (3,0) (3,3) (2,3) (2,1) (1,1) (1,3)
    /// (0,3), 1 deep): two regions, each the box's slice of a prong, exact.
    #[test]
    fn a_box_across_both_prongs_of_a_u_makes_two_exact_regions() {
        let u = Parts::new(decompose(&u_shape()).unwrap());
        assert!(
            u.parts.len() >= 3 && !u.shared.is_empty(),
            "{} parts, {} shared",
            u.parts.len(),
            u.shared.len()
        );
        // the box [-0.5, 3.5] × [2.7, 4] × [0.2, 0.8]: 0.3 deep into each prong
        let b = box_at(Vec3::new(-0.5, 2.7, 0.2), Vec3::new(3.5, 4.0, 0.8));
        let sc = &mut ClipScratch::default();
        let r = overlap_regions(u.view(), View::convex(&b), Quat::IDENTITY, Vec3::ZERO, sc);
        assert_eq!(r.len(), 2, "{r:?}");
        let mut r = r;
        r.sort_by(|a, b| a.centroid.x.total_cmp(&b.centroid.x));
        for (reg, x) in r.iter().zip([0.5, 2.5]) {
            let want_v = 1.0 * 0.3 * 0.6;
            assert!((reg.volume - want_v).abs() < 1e-12 * want_v, "{reg:?}");
            assert!((reg.centroid - Vec3::new(x, 2.85, 0.5)).length() < 1e-12, "{reg:?}");
            // S: the box's bottom face inside the prong, 1 × 0.6, pointing from B into A (−y)
            assert!(
                (reg.area_vector - Vec3::new(0.0, -0.6, 0.0)).length() < 1e-12,
                "{reg:?}"
            );
        }
        // moved down into the base (y < 1 under the gap): one region
        let b = box_at(Vec3::new(-0.5, 0.7, 0.2), Vec3::new(3.5, 4.0, 0.8));
        let r = overlap_regions(u.view(), View::convex(&b), Quat::IDENTITY, Vec3::ZERO, sc);
        assert_eq!(r.len(), 1, "{r:?}");
        // both prongs whole in y (1 to 3) and the base's top 0.3
        let want = 2.0 * (1.0 * 2.0 * 0.6) + 3.0 * 0.3 * 0.6;
        assert!((r[0].volume - want).abs() < 1e-12 * want, "{r:?}");
        // S: the box's bottom inside the U, 3 × 0.6 (its faces z = 0.2 and 0.8 cancel, its
        // sides x = −0.5 and 3.5 lie outside, faces B's parts would share cancel)
        assert!(
            (r[0].area_vector - Vec3::new(0.0, -3.0 * 0.6, 0.0)).length() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn convex_pairs_through_the_region_path_equal_the_convex_overlap() {
        let a = ConvexPolyhedron::from_mesh(&icosphere(1, 1.0)).unwrap();
        let b = ConvexPolyhedron::from_mesh(&icosphere(0, 0.8)).unwrap();
        let sc = &mut ClipScratch::default();
        let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.3).normalize(), 0.7);
        let t = Vec3::new(1.2, 0.4, -0.3);
        let direct = overlap_convex(&a, &b, q, t, sc).unwrap();
        let r = overlap_regions(View::convex(&a), View::convex(&b), q, t, sc);
        assert_eq!(r.len(), 1);
        assert!((r[0].volume - direct.volume).abs() <= 1e-12 * direct.volume);
        assert!((r[0].centroid - direct.centroid).length() <= 1e-12);
        assert!((r[0].area_vector - direct.area_vector).length() <= 1e-12 * direct.area_vector.length());
    }
}
