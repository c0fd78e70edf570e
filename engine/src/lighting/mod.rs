//! Scene lighting derived from assets: sun extraction from HDR skies.
//!
//! - [`equirect`]: direction ↔ pixel, exact texel solid angle, sky energy.
//! - [`sun`]: find the sun, paint it down, return it as a directional light.
#![deny(unsafe_code)]

pub mod equirect;
pub mod sun;

pub use equirect::{sky_energy, EquirectImage};
pub use sun::{extract_sun, SunExtraction, SunSettings};
pub mod lightmap;
