//! Real spherical harmonics, shared by the techniques that produce SH lighting (`prt`) and those
//! that read it (particles' ambient). Everything here is the f64 reference: the GPU passes'
//! twins call it. Conventions (shared/conventions.md): real basis with the Condon–Shortley phase
//! as in DirectXMath SHMath, index i = l(l+1)+m, "order" = number of bands, polar axis z.
#![deny(unsafe_code)]
pub mod aperture;
pub mod basis;
pub mod cube;
pub mod light;
pub mod project;
pub mod rotate;
pub mod window;

pub use basis::{eval_basis, coefficient_count, MAX_ORDER};

/// RGB coefficients, `order²` of them.
pub type ShRgb = Vec<[f64; 3]>;
