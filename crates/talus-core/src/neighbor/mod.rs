//! Neighbour search: a cell grid builds a Verlet list of candidate pairs within
//! `r_i + r_j + skin`, rebuilt when some particle has moved more than `skin/2` since the last
//! build (LIGGGHTS `neighbor bin`, `neigh_modify delay 0`, sphere-physics.md §5.1). The list
//! owns the per-pair contact history and hands it across rebuilds by particle-id pair (§5.2).

pub mod cell_grid;
pub mod tri_tree;
pub mod verlet;

pub use cell_grid::CellGrid;
pub use verlet::{PairList, WallList};

use std::hash::{BuildHasherDefault, Hasher};

/// A small fast hasher for integer keys (the history maps are rebuilt often and hold only
/// integers; SipHash would dominate).
#[derive(Default, Clone, Copy)]
pub struct IntHasher(u64);

impl Hasher for IntHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A `HashMap` with [`IntHasher`].
pub type IntMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<IntHasher>>;
