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

/// Runs `$body(chunk index, (slice chunk, ...))` over the slices cut into chunks of `$chunk`
/// items (nested pairs as `zip` makes them: `(((a, b), c), d)`), on the calling thread when
/// `$serial`, else on the pool, and combines the results with the associative `$op` from
/// `$id` in chunk order. The two forms run the same body on the same chunks, so the results
/// are the same bits.
macro_rules! chunked {
    ($serial:expr, $chunk:expr, [$first:expr $(, $rest:expr)*], $body:expr, $id:expr, $op:expr) => {{
        use rayon::prelude::*;
        if $serial {
            $first
                .chunks_mut($chunk)
                $(.zip($rest.chunks_mut($chunk)))*
                .enumerate()
                .map($body)
                .fold($id, $op)
        } else {
            $first
                .par_chunks_mut($chunk)
                $(.zip($rest.par_chunks_mut($chunk)))*
                .enumerate()
                .map($body)
                .reduce(|| $id, $op)
        }
    }};
}

pub(crate) use chunked;

/// The smaller of two optional indices (`None`: no index).
#[inline]
pub fn min_index(a: Option<usize>, b: Option<usize>) -> Option<usize> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}
