//! The f64 CPU twin of the `sky` pass, built from the sky's EXR file alone: its own decode (the
//! exr crate's flat-layer reader, not `assets::load_exr_rgb`), its own float16 rounding of what
//! the upload stores, and its own bilinear sampling by the conventions.md direction → (u, v)
//! mapping. It shares nothing with what the pass uploaded. It is the sky drawn without sun
//! extraction (the painted sky is `lighting::extract_sun`'s, with its own twin).
use std::path::Path;

pub struct SkyTwin {
    width: usize,
    height: usize,
    /// Per texel (top row first), the value the float16 texture holds, in f64.
    texels: Vec<[f64; 3]>,
    intensity: f64,
}

impl SkyTwin {
    /// Decodes `path` (its first layer's R, G and B channels) for a sky of `intensity`.
    pub fn from_exr(path: &Path, intensity: f64) -> Result<Self, String> {
        let image = exr::prelude::read_first_flat_layer_from_file(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let layer = &image.layer_data;
        let (width, height) = (layer.size.width(), layer.size.height());
        let channel = |name: &str| {
            let c = layer.channel_data.list.iter().find(|c| c.name.eq(name)).ok_or_else(|| format!("{}: no {name} channel", path.display()))?;
            Ok::<Vec<f64>, String>(c.sample_data.values_as_f32().map(f64::from).collect())
        };
        let (r, g, b) = (channel("R")?, channel("G")?, channel("B")?);
        let texels = (0..width * height).map(|k| [r[k], g[k], b[k]].map(float16_stored)).collect();
        Ok(SkyTwin { width, height, texels, intensity })
    }

    /// The texture's size in texels.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The radiance the pass stores along `dir`: bilinear filtering with u wrapping and v
    /// clamped, as the equirect sampler does, times the intensity, through `hdr_store`. Also
    /// returns the largest difference between the four texels used, times the intensity (tests
    /// bound the filtering error by it).
    pub fn radiance_f64(&self, dir: glam::DVec3) -> ([f64; 3], f64) {
        let d = dir.normalize();
        let u = 0.5 + d.x.atan2(-d.z) / std::f64::consts::TAU;
        let v = d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        let (x, y) = (u * self.width as f64 - 0.5, v * self.height as f64 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: f64, j: f64| {
            let i = (i as i64).rem_euclid(self.width as i64) as usize;
            let j = (j as i64).clamp(0, self.height as i64 - 1) as usize;
            self.texels[j * self.width + i]
        };
        let (a, b, c, e) = (texel(x0, y0), texel(x0 + 1.0, y0), texel(x0, y0 + 1.0), texel(x0 + 1.0, y0 + 1.0));
        let mut out = [0.0; 3];
        let mut spread = 0.0f64;
        for k in 0..3 {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (e[k] - c[k]) * fx;
            // The pass stores through hdr_store (color.glsl).
            out[k] = crate::color::hdr_store_f64((top + (bottom - top) * fy) * self.intensity);
            let vals = [a[k], b[k], c[k], e[k]];
            let (lo, hi) = vals.iter().fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            spread = spread.max((hi - lo) * self.intensity);
        }
        (out, spread)
    }
}

/// What a float16 texel holds for a decoded value `x`: NaN and ±Inf as 0, clamped to
/// [0, 65504] (the largest float16), rounded to the nearest float16, ties to even — computed on
/// the f64 value's exponent, not by a float16 conversion.
pub fn float16_stored(x: f64) -> f64 {
    if !x.is_finite() || x <= 0.0 {
        return 0.0;
    }
    let x = x.min(65504.0);
    // The f64 exponent, exactly; float16's normal exponents stop at −14 (below it, subnormals
    // share the spacing 2^−24).
    let exponent = (((x.to_bits() >> 52) & 0x7ff) as i64 - 1023).max(-14);
    let step = 2f64.powi(exponent as i32 - 10);
    (x / step).round_ties_even() * step
}
