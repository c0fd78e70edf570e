//! One module per technique (design.md): its knobs, the passes it adds to the frame graph, and
//! the f64 CPU twin of what those passes compute.
pub mod hdr;
pub mod particles;
pub mod prt;
pub mod tonemap;
