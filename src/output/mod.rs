//! Output files: VTK frames, the ParaView collection, the diagnostics CSV.
//! Every file is written to a temporary name and renamed into place, so an
//! interrupted run never leaves a truncated file.

pub mod atomic;
pub mod csv;
pub mod pvd;
pub mod vtk;
pub(crate) mod xml;
