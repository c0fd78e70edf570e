//! The `[height_fog]` block: exponential height fog that lies in valleys, lit by the sun
//! (Henyey–Greenstein) and the scene's ambient.
use super::twin::G_LIMIT;
use crate::scene::blocks::{BlockCx, BlockDecl, BlockValue};
use crate::scene::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeightFogDef {
    /// Extinction per metre at `base_height` (the fog's density there).
    #[serde(default = "default_density")]
    density: f32,
    /// How fast the density falls with height, per metre: e^(−falloff·(y − base_height)).
    /// 0 is fog of one density everywhere.
    #[serde(default = "default_falloff")]
    height_falloff: f32,
    /// The height (world y, m) at which the density is `density`.
    #[serde(default)]
    base_height: f32,
    /// The fog's single-scattering albedo (linear RGB, each in [0, 1]).
    #[serde(default = "default_color")]
    color: [f32; 3],
    /// Henyey–Greenstein g of the sun's in-scattering: > 0 scatters forward (a glow around
    /// the sun), 0 evenly; |g| < 1.
    #[serde(default = "default_anisotropy")]
    anisotropy: f32,
    /// Distance from the eye (m) before which no fog lies.
    #[serde(default)]
    start: f32,
    /// 0: the closed form of the integral along each ray (default); N > 0: N midpoint steps
    /// instead (the bench's accuracy knob).
    #[serde(default)]
    steps: u32,
}

fn default_density() -> f32 {
    0.02
}
fn default_falloff() -> f32 {
    0.15
}
fn default_color() -> [f32; 3] {
    [0.85, 0.9, 1.0]
}
fn default_anisotropy() -> f32 {
    0.6
}

/// The most march steps a scene may ask for.
pub const MAX_STEPS: u32 = 4096;

/// The fog (see `HeightFogDef`), checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightFog {
    pub density: f32,
    pub height_falloff: f32,
    pub base_height: f32,
    pub color: [f32; 3],
    pub anisotropy: f32,
    pub start: f32,
    pub steps: u32,
}

impl Default for HeightFog {
    fn default() -> Self {
        HeightFog { density: default_density(), height_falloff: default_falloff(), base_height: 0.0, color: default_color(), anisotropy: default_anisotropy(), start: 0.0, steps: 0 }
    }
}

/// Registered with the `height_fog` technique.
pub const SCENE_BLOCK: BlockDecl = BlockDecl { key: "height_fog", needs: &[], resolve };

// Range checks are written `!(x >= lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn resolve(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(b) = cx.pick::<Spanned<HeightFogDef>>("height_fog")? else { return Ok(None) };
    let d = b.get_ref();
    let fail = |m: String| Err(cx.err(b.span(), format!("[height_fog] {m}")));
    if !(d.density >= 0.0 && d.density.is_finite() && d.height_falloff >= 0.0 && d.height_falloff.is_finite()) {
        return fail(format!("density and height_falloff must be finite and >= 0 (per metre), got {} and {}", d.density, d.height_falloff));
    }
    if !(d.base_height.is_finite() && d.start >= 0.0 && d.start.is_finite()) {
        return fail("base_height must be finite and start finite and >= 0 (m)".into());
    }
    if !d.color.iter().all(|c| (0.0..=1.0).contains(c)) {
        return fail(format!("color is an albedo: each channel in [0, 1], got {:?}", d.color));
    }
    if !(f64::from(d.anisotropy).abs() <= G_LIMIT) {
        return fail(format!("anisotropy must be in (-1, 1) (|g| <= {G_LIMIT}), got {}", d.anisotropy));
    }
    if d.steps > MAX_STEPS {
        return fail(format!("steps must be 0 (closed form) to {MAX_STEPS}, got {}", d.steps));
    }
    let fog = HeightFog { density: d.density, height_falloff: d.height_falloff, base_height: d.base_height, color: d.color, anisotropy: d.anisotropy, start: d.start, steps: d.steps };
    Ok(Some(BlockValue::new(fog)))
}
