//! Talus core: the discrete element engine without any file I/O.
//!
//! The crate owns the particle state (structure of arrays, stable ids separate from storage
//! order), the contact laws (one file per law), contact geometry (one file per shape pair),
//! the neighbour search with its contact-history bookkeeping, and the time step, which reads as
//! one list of stages in [`simulation::Simulation::step`]. Reading scenes and writing results
//! lives in `talus-io`; the command line in `talus`.
//!
//! Sphere physics follows LIGGGHTS-PUBLIC 3.8.0 (`pair gran hertz tangential history`,
//! `fix wall/gran`, `fix nve/sphere`) operation for operation, as specified in the project's
//! `docs/sphere-physics.md`; section numbers in comments refer to that document.
#![warn(missing_docs)]

pub mod analysis;
pub mod builder;
pub mod contact;
pub mod dist;
pub mod fv;
pub mod geometry;
pub mod insert;
pub mod integrate;
pub mod material;
pub mod math;
pub mod mesh;
pub mod neighbor;
pub mod pack;
pub mod par;
pub mod particles;
pub mod rng;
pub mod shape;
pub mod simd;
pub mod simulation;
pub mod timestep;
pub mod tuning;
pub mod wall;

pub use math::{Quat, Real, Vec3};
pub use simulation::{SimConfig, Simulation, StepStats};
