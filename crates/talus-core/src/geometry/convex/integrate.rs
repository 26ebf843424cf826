//! Integration of the clipped piece: its volume, centroid and B-side vector area, face by face
//! as pyramids from an interior point.

use super::clip::ClipScratch;
use super::polyhedron::FacePlane;
use super::Overlap;
use crate::{Real, Vec3};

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
