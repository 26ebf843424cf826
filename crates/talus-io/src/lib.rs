//! Talus input and output: scene files, particle CSV, VTK series and result files. This is the
//! only crate that touches files; `talus-core` never does.
#![warn(missing_docs)]

pub mod build;
mod build_insert;
pub mod checkpoint;
pub mod csv;
pub mod error;
pub mod intersect;
pub mod output;
pub mod rundir;
pub mod scene;
pub mod scene_insert;
pub mod state;
pub mod stl;
pub mod text;
pub mod vtk;
pub mod vtk_read;
