//! Talus for a flow solver: the C interface of a coupled CFD–DEM run (docs/cfd-coupling.md).
//! The solver (OpenFOAM, `coupling/openfoam/`, to come) owns the mesh and the fluid; Talus owns
//! the bodies, their solid fraction λ on the solver's cells, and the DEM sub-steps between two
//! flow steps with the fluid's loads frozen. [`coupling::Coupling`] is the run in safe Rust;
//! [`ffi`] the C functions over it (`include/talus_cfd.h`).

pub mod coupling;
pub mod ffi;
