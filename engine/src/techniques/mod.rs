//! One module per technique (design.md): its knobs, the passes it adds to the frame graph, and
//! the f64 CPU twin of what those passes compute.
#![deny(unsafe_code)]
pub mod forward;
pub mod frustum_view;
pub mod hdr;
pub mod particles;
pub mod prt;
pub mod shadow;
pub mod skinning;
pub mod sky;
pub mod tonemap;
