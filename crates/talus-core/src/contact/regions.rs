//! Contacts with several regions: a pair of bodies (or a body and a wall) whose overlap falls
//! apart into connected regions, each one contact with its own force, torque and history.
//!
//! Identity (docs/volumetric-model.md, "Several regions"): a region is named by what it covers,
//! the part pairs of the two bodies' convex decompositions (`geometry::nonconvex`), or the
//! triangles of a non-convex body's surface a sphere touches. From one evaluation to the next a
//! region follows those before it that share one of its tags. A region's stored tangential
//! force is handed to the regions that follow it, split in proportion to their contact areas
//! (one region that persists keeps it whole; a region that splits gives each piece its share;
//! regions that merge add their shares), so the pair's total is carried over; a region that
//! shares no tag with the last evaluation starts from zero, and a region with no successor
//! ends its history.

use super::History;
use crate::geometry::nonconvex::Region;
use crate::Real;

/// The tag's second entry for a triangle of a non-convex body's surface touched by a sphere
/// (the first is the triangle).
pub const TRIANGLE: u32 = u32::MAX;

/// One region of a contact with several, as of the last force evaluation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RegionHist {
    /// What the region covered, ascending: (part of i, part of j) for two mesh bodies, (part,
    /// 0) against a plane, (triangle, [`TRIANGLE`]) for a sphere on a non-convex body.
    pub tags: Vec<[u32; 2]>,
    /// Its history, oriented as the pair is stored.
    pub hist: History,
}

impl RegionHist {
    /// The region as seen from the other body of the pair: part pairs swapped, the history
    /// flipped (a sphere's triangles are the body's whichever way the pair is stored).
    pub fn flipped(&self) -> Self {
        let mut tags: Vec<[u32; 2]> = self
            .tags
            .iter()
            .map(|&[a, b]| if b == TRIANGLE { [a, b] } else { [b, a] })
            .collect();
        tags.sort_unstable();
        RegionHist {
            tags,
            hist: self.hist.flipped(),
        }
    }
}

/// Whether two ascending tag lists share an entry.
pub fn share(a: &[[u32; 2]], b: &[[u32; 2]]) -> bool {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => return true,
        }
    }
    false
}

/// The histories the new regions (their tags, ascending, and contact areas) start from, given
/// the regions `old` of the last evaluation: each old region's history split among the new
/// regions sharing one of its tags in proportion to their areas (evenly when they all have
/// none), summed per new region.
pub fn hand_over(old: &[RegionHist], new: &[(&[[u32; 2]], Real)]) -> Vec<History> {
    let mut out = vec![History::default(); new.len()];
    for o in old {
        if o.hist == History::default() {
            continue;
        }
        let heirs = || new.iter().enumerate().filter(|(_, (t, _))| share(&o.tags, t));
        let (count, area) = heirs().fold((0usize, 0.0), |(c, a), (_, (_, ar))| (c + 1, a + ar));
        if count == 0 {
            continue;
        }
        for (k, (_, ar)) in heirs() {
            let w = if area > 0.0 { ar / area } else { 1.0 / count as Real };
            out[k].shear += o.hist.shear * w;
            out[k].roll += o.hist.roll * w;
        }
    }
    out
}

/// One evaluation of a contact with several regions: each region `found` now is passed to
/// `force` with the history [`hand_over`] gives it from `regions` (the last evaluation's); with
/// `update` (the histories advance), `regions` becomes this evaluation's. Returns whether any
/// region was found (none: the regions end).
pub fn evaluate(
    regions: &mut Vec<RegionHist>,
    found: Vec<Region>,
    update: bool,
    mut force: impl FnMut(&Region, &mut History),
) -> bool {
    if found.is_empty() {
        regions.clear();
        return false;
    }
    let heirs: Vec<(&[[u32; 2]], Real)> = found
        .iter()
        .map(|r| (r.pairs.as_slice(), r.area_vector.length()))
        .collect();
    let mut hist = hand_over(regions, &heirs);
    for (r, h) in found.iter().zip(&mut hist) {
        force(r, h);
    }
    if update {
        regions.clear();
        regions.extend(
            found
                .into_iter()
                .zip(hist)
                .map(|(r, hist)| RegionHist { tags: r.pairs, hist }),
        );
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    fn region(tags: &[[u32; 2]], x: Real) -> RegionHist {
        RegionHist {
            tags: tags.to_vec(),
            hist: History {
                shear: Vec3::new(x, 0.0, 0.0),
                roll: Vec3::ZERO,
            },
        }
    }

    #[test]
    fn a_persisting_region_keeps_its_history_whole_and_splits_and_merges_conserve_it() {
        let old = [region(&[[0, 1], [2, 1]], 6.0), region(&[[5, 5]], 1.0)];
        // the first moved on to another part pair it shares one with; the second vanished
        let h = hand_over(&old, &[(&[[2, 1], [3, 1]], 0.4)]);
        assert_eq!(h[0].shear.x, 6.0);
        // split 1 : 2 by area
        let h = hand_over(&old, &[(&[[0, 1]], 1.0), (&[[2, 1]], 2.0)]);
        assert_eq!((h[0].shear.x, h[1].shear.x), (2.0, 4.0));
        // merged: the sum; a new region sharing nothing starts from zero
        let h = hand_over(&old, &[(&[[0, 1], [5, 5]], 1.0), (&[[9, 9]], 1.0)]);
        assert_eq!((h[0].shear.x, h[1].shear.x), (7.0, 0.0));
        // successors without area share evenly
        let h = hand_over(&old, &[(&[[0, 1]], 0.0), (&[[2, 1]], 0.0)]);
        assert_eq!((h[0].shear.x, h[1].shear.x), (3.0, 3.0));
    }

    #[test]
    fn flipping_swaps_part_pairs_but_not_a_spheres_triangles() {
        let r = region(&[[0, 7], [3, 1]], 2.0).flipped();
        assert_eq!(r.tags, vec![[1, 3], [7, 0]]);
        assert_eq!(r.hist.shear.x, -2.0);
        let r = region(&[[4, TRIANGLE]], 1.0).flipped();
        assert_eq!(r.tags, vec![[4, TRIANGLE]]);
        assert!(share(&[[1, 2], [3, 4]], &[[0, 0], [3, 4]]) && !share(&[[1, 2]], &[[2, 1]]));
    }
}
