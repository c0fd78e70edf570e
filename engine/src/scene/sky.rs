//! The `[sky]` block: an HDR equirectangular EXR (the `sky` technique draws it; its sun is
//! extracted into a light), its settings and their validation.
use super::prt::Err;
use super::error::SceneError;
use std::path::PathBuf;
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// An HDR sky: an equirectangular EXR. Its sun is found, painted out of the texture and added
/// back as a directional light (the seed's art pipeline).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkyDef {
    pub exr: Spanned<String>,
    #[serde(default = "super::check::one")]
    pub intensity: f32,
    #[serde(default = "yes")]
    pub extract_sun: bool,
    /// The sun is the region brighter than this many times the sky's median luminance.
    #[serde(default = "default_threshold_k")]
    pub sun_threshold: Spanned<f64>,
}

fn yes() -> bool {
    true
}

fn default_threshold_k() -> Spanned<f64> {
    Spanned::new(0..0, 50.0)
}


#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 1)` rejects NaN too.
pub(super) fn resolve(s: &SkyDef, dir: &Path, err: &Err) -> Result<Sky, SceneError> {
    let exr = dir.join(s.exr.get_ref());
    if !exr.is_file() {
        return Err(err(s.exr.span(), format!("sky EXR {} not found (expected a path relative to the scene file, or absolute)", exr.display()).into()));
    }
    // A broken file is reported at the line that names it.
    if let Err(e) = crate::assets::check_exr(&exr) {
        return Err(err(s.exr.span(), format!("sky: {e}").into()));
    }
    let k = *s.sun_threshold.get_ref();
    if !(k.is_finite() && k > 1.0) {
        return Err(err(s.sun_threshold.span(), "sun_threshold must be a factor above 1 (times the sky's median luminance)".into()));
    }
    if !(s.intensity.is_finite() && s.intensity >= 0.0) {
        return Err(err(s.exr.span(), "sky intensity must be finite and non-negative".into()));
    }
    Ok(Sky { exr, intensity: s.intensity, extract_sun: s.extract_sun, sun_threshold: k })
}

#[derive(Clone, Debug, PartialEq)]
pub struct Sky {
    pub exr: PathBuf,
    pub intensity: f32,
    pub extract_sun: bool,
    pub sun_threshold: f64,
}

