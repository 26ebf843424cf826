//! The cut on the vertex graph: one plane keeps the vertices behind it, puts a new vertex on
//! each edge it crosses and links the new vertices into the cap (r3d's rule, Powell & Abel
//! 2015), touching nothing else.

use super::polyhedron::ConvexPolyhedron;
use crate::{Real, Vec3};

/// Vertex graph of a convex polyhedron (any vertex degree; the representation of Powell & Abel's
/// r3d, "An exact, conservative remapping scheme", J. Comput. Phys. 2015, extended to vertices of
/// any degree and with face labels). Vertex v's neighbours are `nbr[start[v]..start[v + 1]]`,
/// ordered so that walking along a face from neighbour i into v leaves v towards neighbour i + 1
/// (cyclically), and `lab[start[v] + i]` is that face's label (in a body's own graph, the index
/// of the face; in the working polyhedron, the index of its plane in the clipper's plane
/// table). Each face is thus walked counter-clockwise seen from outside, and the directed edge
/// v → `nbr[start[v] + i]` lies on face `lab[start[v] + i − 1]`. Clipping never splits a vertex:
/// a kept vertex keeps its degree (a removed neighbour becomes the new vertex on that edge), a
/// new vertex has degree 3.
///
/// The buffers only grow: the graph is the first `nv` vertices (and `nv + 1` starts) and the
/// first `ns` slots.
#[derive(Clone, Debug, Default)]
pub(super) struct Graph {
    pub(super) pos: Vec<Vec3>,
    pub(super) start: Vec<u32>,
    pub(super) nbr: Vec<u32>,
    pub(super) lab: Vec<u32>,
    pub(super) nv: usize,
    pub(super) ns: usize,
}

impl Graph {
    pub(super) fn pos(&self) -> &[Vec3] {
        &self.pos[..self.nv]
    }

    /// Room for `nv` vertices and `ns` slots.
    pub(super) fn reserve(&mut self, nv: usize, ns: usize) {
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
    pub(super) fn assign(&mut self, src: Src) {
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
pub(super) struct Src<'a> {
    pos: &'a [Vec3],
    start: &'a [u32],
    nbr: &'a [u32],
    lab: &'a [u32],
}

impl<'a> Src<'a> {
    pub(super) fn of_body(a: &'a ConvexPolyhedron) -> Self {
        Src {
            pos: &a.vertices,
            start: &a.start,
            nbr: &a.nbr,
            lab: &a.lab,
        }
    }

    pub(super) fn of_graph(g: &'a Graph) -> Self {
        Src {
            pos: &g.pos[..g.nv],
            start: &g.start[..=g.nv],
            nbr: &g.nbr[..g.ns],
            lab: &g.lab[..g.ns],
        }
    }
}

/// Scratch of [`cut`] (only grown).
#[derive(Default)]
pub(super) struct CutScratch {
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
pub(super) fn cut(src: Src, d: &[Real], cap: u32, n_labels: usize, dst: &mut Graph, sc: &mut CutScratch) -> bool {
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
pub(super) fn cut_general(
    src: Src,
    d: &[Real],
    cap: u32,
    n_labels: usize,
    dst: &mut Graph,
    sc: &mut CutScratch,
) -> bool {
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
pub(super) fn cut_to_cone(src: Src, d: &[Real], v: usize, cap: u32, dst: &mut Graph) {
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
