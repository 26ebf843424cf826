//! Clipping one body by the other's face planes: the early exits (bounding spheres, the faces
//! each body faces the other with), the choice of the reference face, the remembered witness
//! face, and the cuts that leave P = A ∩ B as the working polyhedron.

use super::cut::{cut, CutScratch, Graph, Src};
use super::polyhedron::{ConvexPolyhedron, FacePlane};
use super::{CLIP_TOLERANCE, NO_WITNESS};
use crate::{Quat, Real, Vec3};
use glam::DMat3;

/// What one cut did.
pub(super) enum Clip {
    /// The plane cuts nothing away.
    Unchanged,
    /// Part of the polyhedron was cut away.
    Cut,
    /// Nothing (of positive volume) is left.
    Empty,
}

/// The working space of the clipping: the polyhedron being clipped, its plane table and the cut's
/// buffers, which only grow. The caller owns it (one per thread or task, created once) and
/// passes it to [`super::overlap_convex`], [`super::overlap_convex_with`] and
/// [`super::overlap_halfspace`]; every call overwrites what it reads, so what a scratch holds
/// from earlier calls never changes a result.
#[derive(Default)]
pub struct ClipScratch {
    /// The polyhedron being clipped, and the buffer the next cut writes into.
    pub(super) g: Graph,
    pub(super) spare: Graph,
    /// Planes of the working polyhedron's faces (its labels index this).
    pub(super) tab: Vec<FacePlane>,
    /// Snapped signed distances of the vertices to the cutting plane.
    pub(super) d: Vec<Real>,
    pub(super) scratch: CutScratch,
    /// Planes of the cutting body to clip by: (depth of the piece's centre, index).
    pub(super) order: Vec<(Real, u32)>,
    /// Weight in S of the clipped body's own faces: 0 when it is A, 1 when it is B (the cutting
    /// planes then weigh 1 − this).
    pub(super) wy: Real,
    /// Whether the working polyhedron is B, in B's frame, cut by A's planes (else A in A's).
    pub(super) in_b: bool,
}

impl ClipScratch {
    /// The plane table starts with `y`'s own faces, of weight `wy` (0 or 1) in S.
    fn own_planes(&mut self, y: &ConvexPolyhedron, wy: Real) {
        self.wy = wy;
        self.tab.clear();
        self.tab.extend_from_slice(&y.planes_as[(wy != 0.0) as usize]);
    }

    /// Loads `y` whole as the polyhedron to clip, its faces of weight `wy`.
    pub(super) fn load(&mut self, y: &ConvexPolyhedron, wy: Real) {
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
    pub(super) fn clip(&mut self, n: Vec3, o: Real, eps: Real) -> Clip {
        self.clip_weighted(n, o, eps, 1.0 - self.wy, true)
    }

    /// Clips the current polyhedron by a plane n·x = o that bounds the region but is no
    /// contact surface (the sides of the prism over a wall triangle): its cut face weighs as
    /// the clipped body's own faces in S, and faces lying in it are not shared.
    pub(super) fn clip_side(&mut self, n: Vec3, o: Real, eps: Real) -> Clip {
        self.clip_weighted(n, o, eps, self.wy, false)
    }

    fn clip_weighted(&mut self, n: Vec3, o: Real, eps: Real, weight: Real, share: bool) -> Clip {
        let (n_in, n_out) = Self::distances(&mut self.d, self.g.pos(), n, o, eps);
        if n_out == 0 {
            if share && n_in < self.g.nv {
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
            weight,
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
    pub(super) fn clip_pair(
        &mut self,
        a: &ConvexPolyhedron,
        b: &ConvexPolyhedron,
        q: Quat,
        t: Vec3,
        witness: &mut u32,
    ) -> bool {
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
    pub(super) fn clip_halfspace(&mut self, a: &ConvexPolyhedron, n: Vec3, d: Real) -> bool {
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
}

impl std::fmt::Debug for ClipScratch {
    /// Nothing of the contents: they are leftovers of the last call.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClipScratch").finish_non_exhaustive()
    }
}
