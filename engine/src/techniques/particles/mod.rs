//! Particles and hair self-shadowing (the talk's "Volume thickness from the light"): GPU
//! particles (snow, smoke) simulated in compute, sorted back to front, their thickness and
//! density seen from the shadow light in one min/max-blend pass (`min_max_depth`), and shaded
//! with Henyey–Greenstein scattering, SH ambient and soft-particle fades.
pub mod draw;
pub mod gpu;
pub mod hair;
mod hair_block;
pub mod min_max;
pub mod phase;
pub mod sim;
pub mod sort;
pub mod passes;
pub use passes::ParticlePasses;

/// The particles' and hair's self-shadowing term alone (key T in `run`, `--view hair-shadow`):
/// a setting of their draw passes.
pub const SHADOW_TERM_VIEW: crate::seam::ViewDecl =
    crate::seam::ViewDecl { name: "hair-shadow", key: 't', shows: "the particles' and hair's self-shadowing term alone", needs: "a scene with [hair] or [particles]" };
