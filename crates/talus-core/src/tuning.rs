//! Every tuning constant of the engine in one place: the units of work the stages hand to
//! threads and the sizes below which a loop stays on the calling thread. None of them depends
//! on the number of threads, so none changes results with it; the force-block sizes fix the
//! order in which contact forces are summed, so changing them changes results at round-off
//! (and the reference md5s of `bench/bits.sh`). `docs/performance.md` has the measurements
//! behind the values.

/// Most sphere particles per block of the force stage: each block's forces are summed by one
/// task; pairs reaching into a later block hand their force over through their slot. Large
/// enough that few pairs cross blocks.
pub const FORCE_BLOCK: usize = 8192;

/// Particles per force block when the scene has mesh bodies: a mesh contact costs about a
/// hundred sphere contacts, so blocks of a few dozen bodies already outweigh a task's cost.
pub const MESH_FORCE_BLOCK: usize = 64;

/// Listed pairs tested for contact at a time (the candidate list of one run stays in the
/// first-level cache).
pub const CANDIDATE_RUN: usize = 1024;

/// Particles per task in the streaming per-particle loops (kicks and drift).
pub const PARTICLE_CHUNK: usize = 2048;

/// Rigid bodies per task in the rotation pass (a rotation costs far more than a kick).
pub const ROTATION_CHUNK: usize = 64;

/// Items up to which a streaming per-particle loop stays on the calling thread: one sphere
/// force block, so that the integration loops go parallel exactly when the force stage does
/// (a parallel kick leaves the second thread awake for the force stage that follows).
pub const STREAM_MIN: usize = FORCE_BLOCK;

/// Items up to which the rotation pass stays on the calling thread.
pub const ROTATION_MIN: usize = 4 * ROTATION_CHUNK;

/// Fewest particles per task in the neighbour-list build.
pub const LIST_MIN: usize = 256;

/// Triangles per task in the exact colour function.
pub const LAMBDA_CHUNK: usize = 128;
