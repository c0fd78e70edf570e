//! The HDR scene colour shared by every pass that draws into it (the seed: "render into a
//! multi-sampled float16 buffer, then tone-map into the monitor's range").
//!
//! The scene renders into `R16G16B16A16_SFLOAT` (or, with `[scene] scene_colour = "fp32"`,
//! `R32G32B32A32_SFLOAT`, for measuring what float16 costs) with 4× MSAA (`draw::SAMPLES`), resolved by the graph through a dynamic-rendering resolve attachment. Every
//! pass that writes it stores through `hdr_store` (`glsl/include/color.glsl`), so NaN and
//! negative values become 0 and anything above [`HDR_MAX`] is clamped *before* the resolve
//! averages samples: one NaN or Inf sample would poison the box filter, and fp16 rounds values
//! ≥ 65520 to +Inf.
#![deny(unsafe_code)]

use crate::scene::SceneColour;
use ash::vk;

/// The scene colour's Vulkan format.
pub fn format(c: SceneColour) -> vk::Format {
    match c {
        SceneColour::Fp16 => vk::Format::R16G16B16A16_SFLOAT,
        SceneColour::Fp32 => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// Bytes per texel of the scene colour (its readback).
pub fn bytes(c: SceneColour) -> u64 {
    match c {
        SceneColour::Fp16 => 8,
        SceneColour::Fp32 => 16,
    }
}

/// The largest value passes store into the float16 scene colour (`HDR_MAX` in color.glsl):
/// headroom under fp16's 65504 for blending.
pub const HDR_MAX: f64 = 32000.0;

/// The f64 twin of `hdr_store`.
pub fn hdr_store_f64(x: f64) -> f64 {
    if x > 0.0 {
        x.min(HDR_MAX)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use half::f16;

    #[test]
    fn stored_values_survive_float16() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 1e9, 70000.0, 65504.0, 1.0] {
            let h = f16::from_f64(hdr_store_f64(x));
            assert!(h.is_finite(), "{x} stores as {h}");
            assert!(h.to_f64() >= 0.0);
        }
        // Without the clamp, fp16 overflows: the hazard this guards against.
        assert!(f16::from_f64(65520.0).is_infinite());
    }
}

/// The sRGB transfer function's inverse (IEC 61966-2-1): an encoded value in [0, 1] to linear.
pub fn srgb_to_linear_f64(v: f64) -> f64 {
    if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}
