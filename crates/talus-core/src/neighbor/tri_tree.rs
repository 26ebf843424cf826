//! A bounding-box tree over the triangles of a wall mesh: which triangles come within a
//! distance of a point, in time that grows with the logarithm of the mesh size. Built once per
//! mesh (walls that move are queried in their own frame), so a wall of 1e5 triangles costs the
//! neighbour build about what a few planes cost.

use crate::{Real, Vec3};

/// Triangles per leaf.
const LEAF: usize = 4;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaf: first index into `order`; inner node: index of the second child (the first one
    /// follows the node).
    first: u32,
    /// Leaf: number of triangles (> 0); inner node: 0.
    count: u32,
}

/// The tree: nodes in depth-first order, triangle indices in leaf order, and each triangle's box.
#[derive(Clone, Debug, Default)]
pub struct TriTree {
    nodes: Vec<Node>,
    order: Vec<u32>,
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
}

/// Squared distance from `x` to the box [lo, hi] (0 inside).
#[inline]
fn box_distance_squared(lo: Vec3, hi: Vec3, x: Vec3) -> Real {
    (lo - x).max(x - hi).max(Vec3::ZERO).length_squared()
}

impl TriTree {
    /// The tree over `tris` (corner indices into `nodes`); triangles for which `skip` is true
    /// (no area) are left out.
    pub fn new(nodes: &[Vec3], tris: &[[u32; 3]], skip: impl Fn(usize) -> bool) -> Self {
        let (mut lo, mut hi) = (Vec::with_capacity(tris.len()), Vec::with_capacity(tris.len()));
        for t in tris {
            let [a, b, c] = t.map(|i| nodes[i as usize]);
            lo.push(a.min(b).min(c));
            hi.push(a.max(b).max(c));
        }
        let mut order: Vec<u32> = (0..tris.len() as u32).filter(|&t| !skip(t as usize)).collect();
        let mut tree = TriTree {
            nodes: Vec::with_capacity(2 * order.len() / LEAF + 1),
            order: Vec::new(),
            lo,
            hi,
        };
        if !order.is_empty() {
            let n = order.len();
            tree.split(&mut order, 0, n);
        }
        tree.order = order;
        tree
    }

    /// Builds the subtree of `order[a..b]` (median split along the widest extent of the
    /// triangles' box centres).
    fn split(&mut self, order: &mut [u32], a: usize, b: usize) {
        let (mut lo, mut hi) = (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY));
        let (mut clo, mut chi) = (lo, hi);
        for &t in &order[a..b] {
            let (l, h) = (self.lo[t as usize], self.hi[t as usize]);
            lo = lo.min(l);
            hi = hi.max(h);
            let c = 0.5 * (l + h);
            clo = clo.min(c);
            chi = chi.max(c);
        }
        let me = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            first: a as u32,
            count: (b - a) as u32,
        });
        if b - a <= LEAF {
            return;
        }
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = (a + b) / 2;
        let key = |t: &u32| {
            let t = *t as usize;
            (self.lo[t][axis] + self.hi[t][axis], t)
        };
        order[a..b].select_nth_unstable_by(mid - a, |x, y| {
            let (kx, ky) = (key(x), key(y));
            kx.0.total_cmp(&ky.0).then(kx.1.cmp(&ky.1))
        });
        self.split(order, a, mid);
        let second = self.nodes.len() as u32;
        self.split(order, mid, b);
        self.nodes[me].first = second;
        self.nodes[me].count = 0;
    }

    /// Appends to `out` every triangle whose bounding box comes within `reach` of `x`, in
    /// ascending order (`out` is cleared first).
    pub fn within(&self, x: Vec3, reach: Real, out: &mut Vec<u32>) {
        out.clear();
        if self.nodes.is_empty() {
            return;
        }
        let r2 = reach * reach;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let k = stack[top] as usize;
            let node = self.nodes[k];
            if box_distance_squared(node.lo, node.hi, x) > r2 {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    if box_distance_squared(self.lo[t as usize], self.hi[t as usize], x) <= r2 {
                        out.push(t);
                    }
                }
            } else {
                // median splits keep the depth at most log2 of the triangle count + 1, well
                // within the stack
                stack[top] = node.first;
                stack[top + 1] = k as u32 + 1;
                top += 2;
            }
        }
        out.sort_unstable();
    }

    /// The smallest `dist2(t)` over the listed triangles (a squared distance from `x` that is at
    /// least the squared distance to t's box), with the triangle; `None` for an empty tree.
    pub fn nearest(&self, x: Vec3, dist2: impl Fn(usize) -> Real) -> Option<(Real, u32)> {
        let mut best: Option<(Real, u32)> = None;
        let mut stack = [0u32; 64];
        let mut top = usize::from(!self.nodes.is_empty());
        while top > 0 {
            top -= 1;
            let k = stack[top] as usize;
            let node = self.nodes[k];
            let bound = best.map_or(Real::INFINITY, |b| b.0);
            if box_distance_squared(node.lo, node.hi, x) >= bound {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    let d = dist2(t as usize);
                    if best.is_none_or(|b| (d, t) < b) {
                        best = Some((d, t));
                    }
                }
            } else {
                // the nearer child last, so that it is taken first
                let (a, b) = (node.first as usize, k + 1);
                let da = box_distance_squared(self.nodes[a].lo, self.nodes[a].hi, x);
                let db = box_distance_squared(self.nodes[b].lo, self.nodes[b].hi, x);
                let (far, near) = if da < db { (b, a) } else { (a, b) };
                stack[top] = far as u32;
                stack[top + 1] = near as u32;
                top += 2;
            }
        }
        best
    }

    /// The listed triangles in leaf order (neighbours in space lie close together).
    pub fn leaf_order(&self) -> &[u32] {
        &self.order
    }

    /// The box holding every listed triangle (`None` for an empty tree).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.nodes.first().map(|n| (n.lo, n.hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives::icosphere;

    #[test]
    fn finds_exactly_the_boxes_within_reach() {
        let m = icosphere(3, 1.0);
        let tree = TriTree::new(&m.vertices, &m.triangles, |_| false);
        let mut out = Vec::new();
        for (x, reach) in [
            (Vec3::new(0.0, 0.0, 1.2), 0.3),
            (Vec3::new(0.7, -0.7, 0.1), 0.05),
            (Vec3::ZERO, 0.5),
            (Vec3::ZERO, 2.0),
            (Vec3::new(3.0, 0.0, 0.0), 0.1),
        ] {
            tree.within(x, reach, &mut out);
            let brute: Vec<u32> = (0..m.triangles.len() as u32)
                .filter(|&t| box_distance_squared(tree.lo[t as usize], tree.hi[t as usize], x) <= reach * reach)
                .collect();
            assert_eq!(out, brute, "{x} {reach}");
        }
        tree.within(Vec3::ZERO, 2.0, &mut out);
        assert_eq!(out.len(), m.triangles.len());
    }

    #[test]
    fn the_nearest_triangle_is_the_brute_force_one() {
        let m = icosphere(2, 1.0);
        let tree = TriTree::new(&m.vertices, &m.triangles, |_| false);
        // the distance to the triangle's centroid, an upper bound of the box distance
        let centre = |t: usize| {
            let [a, b, c] = m.triangles[t].map(|i| m.vertices[i as usize]);
            (a + b + c) / 3.0
        };
        for x in [
            Vec3::new(0.0, 0.0, 1.5),
            Vec3::new(0.3, -0.2, 0.1),
            Vec3::new(-4.0, 2.0, 1.0),
        ] {
            let d2 = |t: usize| centre(t).distance_squared(x);
            let brute = (0..m.triangles.len())
                .map(|t| (d2(t), t as u32))
                .min_by(|a, b| a.partial_cmp(b).unwrap())
                .unwrap();
            assert_eq!(tree.nearest(x, d2), Some(brute), "{x}");
        }
    }

    #[test]
    fn skipped_triangles_are_never_found() {
        let m = icosphere(1, 1.0);
        let tree = TriTree::new(&m.vertices, &m.triangles, |t| t % 2 == 0);
        let mut out = Vec::new();
        tree.within(Vec3::ZERO, 5.0, &mut out);
        assert!(out.iter().all(|t| t % 2 == 1) && out.len() == m.triangles.len() / 2);
        let empty = TriTree::new(&m.vertices, &m.triangles, |_| true);
        empty.within(Vec3::ZERO, 5.0, &mut out);
        assert!(out.is_empty() && empty.bounds().is_none());
    }
}
