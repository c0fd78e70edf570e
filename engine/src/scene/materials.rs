//! The scene file's `[materials]` block: how glTF material textures are filtered
//! (engine::geometry::textured).
use super::error::SceneError;
use super::prt::Err;
use serde::Deserialize;
use toml::Spanned;

/// The `[materials]` block: how glTF textures are filtered (`geometry::textured`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialsDef {
    /// Added to every texture lookup's level of detail (negative: sharper, aliasing; positive:
    /// blurrier); default 0.
    #[serde(default)]
    pub lod_bias: f32,
    /// Whether textures are sampled through their mip chains (default true; false: level 0
    /// only, whatever the glTF sampler asks).
    #[serde(default = "super::check::yes")]
    pub mipmaps: bool,
}

/// Texture filtering for glTF materials (see [`MaterialsDef`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureFiltering {
    pub lod_bias: f32,
    pub mipmaps: bool,
}

impl Default for TextureFiltering {
    fn default() -> Self {
        TextureFiltering { lod_bias: 0.0, mipmaps: true }
    }
}

/// The largest |lod_bias| accepted (Vulkan guarantees maxSamplerLodBias ≥ 2; more is clamped
/// by the device).
pub const MAX_LOD_BIAS: f32 = 4.0;

// Range checks are written `!(x <= hi)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(m: &Spanned<MaterialsDef>, err: &Err) -> Result<TextureFiltering, SceneError> {
    let d = m.get_ref();
    if !(d.lod_bias.abs() <= MAX_LOD_BIAS) {
        return Err(err(m.span(), format!("[materials] lod_bias must be within ±{MAX_LOD_BIAS}, got {}", d.lod_bias)));
    }
    Ok(TextureFiltering { lod_bias: d.lod_bias, mipmaps: d.mipmaps })
}
