//! When to run a chunked loop on the thread pool.
//!
//! Every parallel loop of the time step works on fixed chunks whose results are combined in
//! chunk order, so a loop gives the same bits serially or in parallel. Handing work to rayon
//! costs microseconds per loop, which at a few thousand particles is a good part of a step;
//! [`serial`] says when to skip it (one chunk, or a one-thread pool).

/// True when a loop over `len` items in chunks of `chunk` should run on the calling thread.
#[inline]
pub fn serial(len: usize, chunk: usize) -> bool {
    len <= chunk || rayon::current_num_threads() == 1
}
