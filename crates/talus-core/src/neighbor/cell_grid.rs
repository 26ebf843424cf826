//! A uniform cell grid built by counting sort (cell key per particle, prefix sum, scatter): the
//! same algorithm ports to a GPU. The grid spans the particles' bounding box; its cell count is
//! capped so that a few far-flung particles cannot blow up memory.

use crate::{Real, Vec3};

/// Particles binned into cubic cells.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    /// Lower corner of cell (0, 0, 0).
    pub origin: Vec3,
    /// Edge length of a cell.
    pub cell: Real,
    /// Number of cells along each axis.
    pub dims: [usize; 3],
    /// `start[c]..start[c+1]` indexes `items` for cell c.
    pub start: Vec<u32>,
    /// Particle indices, grouped by cell, ascending within a cell.
    pub items: Vec<u32>,
    /// Linear cell index of each particle.
    pub cell_of: Vec<u32>,
}

impl CellGrid {
    /// Bins `pos` into cells no smaller than `min_cell`.
    pub fn build(&mut self, pos: &[Vec3], min_cell: Real) {
        let n = pos.len();
        let (mut lo, mut hi) = (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY));
        for p in pos {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if n == 0 {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        let extent = hi - lo;
        let max_cells = (4 * n).max(64) as f64;
        let mut cell = min_cell.max(1e-300);
        let dims = loop {
            // counted in floating point and clamped before the conversion, so that a far-flung
            // particle (or an infinite extent) cannot overflow the count
            let along = |e: Real| (e / cell).floor().clamp(0.0, max_cells) as usize + 1;
            let d = [along(extent.x), along(extent.y), along(extent.z)];
            let total = d[0] as f64 * d[1] as f64 * d[2] as f64;
            if total <= max_cells {
                break d;
            }
            cell *= (total / max_cells).cbrt() * 1.01;
            if !cell.is_finite() {
                break [1, 1, 1];
            }
        };
        self.origin = lo;
        self.cell = cell;
        self.dims = dims;
        let ncell = dims[0] * dims[1] * dims[2];
        let inv = 1.0 / cell;
        self.cell_of.clear();
        self.cell_of.extend(pos.iter().map(|p| {
            let c = ((*p - lo) * inv).floor();
            let cx = (c.x.max(0.0) as usize).min(dims[0] - 1);
            let cy = (c.y.max(0.0) as usize).min(dims[1] - 1);
            let cz = (c.z.max(0.0) as usize).min(dims[2] - 1);
            ((cz * dims[1] + cy) * dims[0] + cx) as u32
        }));
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        let mut fill: Vec<u32> = self.start[..ncell].to_vec();
        self.items.clear();
        self.items.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
    }

    /// Cell coordinates of a linear cell index.
    #[inline]
    pub fn coords(&self, c: u32) -> [usize; 3] {
        let c = c as usize;
        let x = c % self.dims[0];
        let y = (c / self.dims[0]) % self.dims[1];
        let z = c / (self.dims[0] * self.dims[1]);
        [x, y, z]
    }

    /// Calls `f` with each particle index in the 27 cells around cell `c` (inclusive).
    #[inline]
    pub fn for_each_near(&self, c: u32, mut f: impl FnMut(u32)) {
        let [x, y, z] = self.coords(c);
        let [dx, dy, dz] = self.dims;
        for zz in z.saturating_sub(1)..(z + 2).min(dz) {
            for yy in y.saturating_sub(1)..(y + 2).min(dy) {
                let row = (zz * dy + yy) * dx;
                let c0 = row + x.saturating_sub(1);
                let c1 = row + (x + 1).min(dx - 1);
                let (s, e) = (self.start[c0] as usize, self.start[c1 + 1] as usize);
                for &j in &self.items[s..e] {
                    f(j);
                }
            }
        }
    }
}

impl CellGrid {
    /// Calls `f` with every particle that forms a pair with particle `i` (in cell `c`) on the
    /// "forward" half of its neighbourhood: the particles after `i` in its own cell and all
    /// particles of the 13 neighbouring cells with a larger linear index. Over all particles
    /// this visits each unordered pair of particles in the same or adjacent cells exactly once
    /// (half the work of [`for_each_near`](Self::for_each_near) with a `j > i` filter).
    #[inline]
    pub fn for_each_forward(&self, c: u32, i: u32, mut f: impl FnMut(u32)) {
        let [x, y, z] = self.coords(c);
        let [dx, dy, dz] = self.dims;
        let cu = c as usize;
        // own cell: items are ascending within a cell
        for &j in &self.items[self.start[cu] as usize..self.start[cu + 1] as usize] {
            if j > i {
                f(j);
            }
        }
        let mut row = |zz: usize, yy: usize, x0: usize, x1: usize| {
            let r = (zz * dy + yy) * dx;
            let (s, e) = (self.start[r + x0] as usize, self.start[r + x1 + 1] as usize);
            for &j in &self.items[s..e] {
                f(j);
            }
        };
        let (xl, xh) = (x.saturating_sub(1), (x + 1).min(dx - 1));
        if x + 1 < dx {
            row(z, y, x + 1, x + 1);
        }
        if y + 1 < dy {
            row(z, y + 1, xl, xh);
        }
        if z + 1 < dz {
            for yy in y.saturating_sub(1)..(y + 2).min(dy) {
                row(z + 1, yy, xl, xh);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn near_cells_find_every_close_pair() {
        let mut rng = Rng::new(3);
        let pos: Vec<Vec3> = (0..500)
            .map(|_| Vec3::new(rng.uniform(), rng.uniform() * 2.0, rng.uniform() * 0.5))
            .collect();
        let cut = 0.1;
        let mut g = CellGrid::default();
        g.build(&pos, cut);
        let mut found = 0;
        for i in 0..pos.len() {
            g.for_each_near(g.cell_of[i], |j| {
                if (j as usize) > i && pos[i].distance_squared(pos[j as usize]) <= cut * cut {
                    found += 1;
                }
            });
        }
        let mut brute = 0;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if pos[i].distance_squared(pos[j]) <= cut * cut {
                    brute += 1;
                }
            }
        }
        assert!(brute > 100);
        assert_eq!(found, brute);
    }

    #[test]
    fn forward_half_visits_each_near_pair_once() {
        let mut rng = Rng::new(5);
        let pos: Vec<Vec3> = (0..800)
            .map(|_| Vec3::new(rng.uniform(), rng.uniform() * 0.3, rng.uniform() * 0.7))
            .collect();
        let mut g = CellGrid::default();
        g.build(&pos, 0.05);
        let mut near = std::collections::BTreeSet::new();
        let mut fwd = Vec::new();
        for i in 0..pos.len() as u32 {
            g.for_each_near(g.cell_of[i as usize], |j| {
                if j != i {
                    near.insert((i.min(j), i.max(j)));
                }
            });
            g.for_each_forward(g.cell_of[i as usize], i, |j| fwd.push((i.min(j), i.max(j))));
        }
        let n = fwd.len();
        fwd.sort_unstable();
        fwd.dedup();
        assert_eq!(fwd.len(), n, "a pair was visited twice");
        assert_eq!(fwd.into_iter().collect::<std::collections::BTreeSet<_>>(), near);
        assert!(near.len() > 1000);
    }

    #[test]
    fn far_outlier_does_not_blow_up_the_grid() {
        let pos = vec![Vec3::ZERO, Vec3::splat(1e6), Vec3::new(0.01, 0.0, 0.0)];
        let mut g = CellGrid::default();
        g.build(&pos, 0.02);
        assert!(g.start.len() <= 65);
        let mut seen = vec![];
        g.for_each_near(g.cell_of[0], |j| seen.push(j));
        assert!(seen.contains(&2));
    }
}
