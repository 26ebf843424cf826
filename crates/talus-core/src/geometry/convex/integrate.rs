//! Integration of the clipped piece: its volume, centroid and B-side vector area, face by face
//! as pyramids from an interior point.

use super::clip::ClipScratch;
use super::polyhedron::FacePlane;
use super::Overlap;
use crate::{Real, Vec3};

/// S is summed from the A side when the B side of the piece's surface is this many times larger
/// (a shallow lens has both sides alike and keeps the B-side sum).
pub(super) const SIDE_RATIO: Real = 4.0;

impl ClipScratch {
    /// Calls `f(label, v, w)` for every directed edge v → w of the current polyhedron, with the
    /// label of the face it bounds (each face's edges counter-clockwise seen from outside).
    pub(super) fn for_each_edge(&self, mut f: impl FnMut(u32, Vec3, Vec3)) {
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
    ///
    /// The piece's surface is closed, so its B-side vector area S_B equals −S_A, the A-side one.
    /// When the piece is deeper than wide and one side holds more than [`SIDE_RATIO`] times the
    /// other's area (one body nearly inside the other), S comes from the smaller side: S_B over
    /// the larger is the small remainder of a nearly closed surface, rounding noise with a random
    /// direction, while the small side is the cap itself, summed about its own corners.
    pub(super) fn integrate(&self) -> Option<Overlap> {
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
        // deeper than wide (V° > |S|^(3/2)): perhaps one body nearly inside the other
        let a2 = s.length_squared();
        let s = if volume * volume * volume * volume > a2 * a2 * a2 {
            self.smaller_side(s, r)
        } else {
            s
        };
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

    /// S from the smaller side of the surface when one side holds over [`SIDE_RATIO`] times the
    /// other's area; else `s`, the B-side sum.
    #[cold]
    #[inline(never)]
    fn smaller_side(&self, s: Vec3, r: Vec3) -> Vec3 {
        let (mut area_b, mut area_a) = (0.0, 0.0);
        self.for_each_edge(|l, v, w| {
            let FacePlane { normal: n, weight, .. } = self.tab[l as usize];
            let e = n.dot((v - r).cross(w - r));
            area_b += weight * e;
            area_a += (1.0 - weight) * e;
        });
        if area_b > SIDE_RATIO * area_a {
            -self.side_area(false)
        } else if area_a > SIDE_RATIO * area_b {
            self.side_area(true)
        } else {
            s
        }
    }

    /// The vector area of the B side (`b`) or the A side, each face's area summed about one of
    /// its own corners: a small cap far from the piece's centre then keeps the accuracy of its
    /// own coordinates (summed about the centre, each term carries the rounding of the piece's
    /// size). Only for pieces whose two sides differ by over [`SIDE_RATIO`] (one body nearly
    /// inside the other), so the allocation is off the common path.
    fn side_area(&self, b: bool) -> Vec3 {
        let mut origin: Vec<Option<Vec3>> = vec![None; self.tab.len()];
        let mut s = Vec3::ZERO;
        self.for_each_edge(|l, v, w| {
            let FacePlane { normal: n, weight, .. } = self.tab[l as usize];
            let share = if b { weight } else { 1.0 - weight };
            if share > 0.0 {
                let o = *origin[l as usize].get_or_insert(v);
                s += n * (share * n.dot((v - o).cross(w - o)));
            }
        });
        0.5 * s
    }
}
