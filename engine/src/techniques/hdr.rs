//! HDR rendering (the seed: "render into a multi-sampled float16 buffer, then tone-map into
//! the monitor's range"). The scene colour's format and the `hdr_store` clamp every pass
//! writes through are shared by every technique that draws into it, so they live in
//! [`crate::color`]; this module names them under the technique.
pub use crate::color::{bytes, format, hdr_store_f64, HDR_MAX};
