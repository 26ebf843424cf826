//! Post-processing of particle states (no I/O).

pub mod drum;
pub mod repose;
