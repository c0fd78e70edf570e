//! One module per technique (design.md): its knobs, the passes it adds to the frame graph, and
//! the f64 CPU twin of what those passes compute.
#![deny(unsafe_code)]
pub mod cloth;
pub mod forward;
pub mod frustum_view;
pub mod ice;
pub mod morph;
pub mod hdr;
pub mod particles;
pub mod prt;
pub mod shadow;
pub mod skinning;
pub mod sky;
pub mod snow;
pub mod terrain;
pub mod tonemap;

/// Every technique the frame can have, in the order their passes are declared at each stage
/// (`seam::STAGES`). Adding a technique is one line here; its module says when the scene calls
/// for it (`make` returns `None` otherwise).
pub const REGISTRY: &[(&str, crate::seam::Make)] = &[
    ("morph", morph::make),
    ("skinning", skinning::make),
    ("shadow", shadow::make),
    ("sky", sky::make),
    ("terrain", terrain::make),
    ("cloth", cloth::make),
    ("ice", ice::make),
    ("prt", prt::passes::make),
    ("hair", particles::hair::make),
    ("particles", particles::passes::make),
    ("forward", forward::make),
    ("shadow_frustum", frustum_view::make),
    ("tonemap", tonemap::make),
];
