//! Particles and hair self-shadowing (the talk's "Volume thickness from the light"): GPU
//! particles (snow, smoke) simulated in compute, sorted back to front, their thickness and
//! density seen from the shadow light in one min/max-blend pass (`min_max_depth`), and shaded
//! with Henyey–Greenstein scattering, SH ambient and soft-particle fades.
pub mod draw;
pub mod gpu;
pub mod hair;
pub mod min_max;
pub mod phase;
pub mod sim;
pub mod sort;
pub mod passes;
pub use passes::ParticlePasses;
