//! Exponential height fog with sun in-scattering (Henyey–Greenstein), a post pass on the
//! resolved scene colour against the scene depth, with a closed form of the exponential
//! integral along each ray. Its f64 twin is [`twin`].
#![deny(unsafe_code)]
pub mod twin;
