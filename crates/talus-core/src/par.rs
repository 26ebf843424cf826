//! When to run a chunked loop on the thread pool.
//!
//! Every parallel loop of the time step works on fixed chunks whose results are combined in
//! chunk order, so a loop gives the same bits serially or in parallel. Handing work to rayon
//! costs microseconds per loop, which at a few thousand particles is a good part of a step,
//! and waking a pool thread that fell asleep between two loops costs 15–25 µs on a virtual
//! machine (measured: a 2 × 10 000-element loop takes 3.6 µs back to back, 16–26 µs after 20 µs
//! or more of serial work). [`serial`] says when to skip it: the loop is one chunk, the pool has
//! one thread, or the whole loop is cheaper than a wake-up (`min_len` items).

/// True when a loop over `len` items should run on the calling thread: `len <= min_len` or a
/// one-thread pool.
#[inline]
pub fn serial(len: usize, min_len: usize) -> bool {
    len <= min_len || rayon::current_num_threads() == 1
}

/// Items up to which a streaming per-particle loop (a few ns per item) stays on the calling
/// thread: one sphere force block (`neighbor::verlet::BLOCK`), so that the integration loops go
/// parallel exactly when the force stage does. A parallel kick wakes the second thread, which is
/// then still awake when the force stage starts; with a serial kick it slept through it and
/// woke too late to take the second force block (1e4 spheres, a timeline of the force blocks:
/// one thread did both blocks in most steps). At 1e4, alternating, best of 5: two threads
/// 0.99–1.07× with 16 384 here, 1.39× with 8192 (same bits).
pub const STREAM_MIN: usize = crate::neighbor::verlet::BLOCK;
