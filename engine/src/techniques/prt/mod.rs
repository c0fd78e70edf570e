//! Precomputed radiance transfer (the talk's "PRT with dynamic SH lighting"): the offline baker
//! of per-vertex transfer vectors, the per-frame cube capture of the lighting, its projection to
//! SH (`sh_project`), and the transfer dot products of the shading.
pub mod bake;
pub mod cube_capture;
pub mod run;
pub mod sh_project;
pub mod sh_twin;
pub mod transfer;
pub mod passes;
pub use passes::{PrtOutputs, PrtPasses};
