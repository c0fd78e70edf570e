//! The `[terrain]` block: procedural mountains (the `terrain` technique): the height map's
//! source (a seed's noise, or a file), the world size, the chunks' levels of detail, where the
//! cheaper background shader takes over, and the slope snow/rock blend.
use super::error::SceneError;
use super::prt::Err;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainDef {
    #[serde(default = "default_seed")]
    pub seed: u32,
    /// Side of the (square) terrain, metres, centred on the origin.
    #[serde(default = "default_size")]
    pub size: f32,
    /// Height of the highest point above the lowest, metres.
    #[serde(default = "default_height")]
    pub height: f32,
    /// Where the terrain's lowest point sits (world y).
    #[serde(default)]
    pub base: f32,
    #[serde(default = "default_octaves")]
    pub octaves: u32,
    /// Features across the terrain at the first octave.
    #[serde(default = "default_frequency")]
    pub frequency: f32,
    /// "ridged" (sharp crests) or "fbm".
    #[serde(default = "default_noise")]
    pub noise: String,
    /// Height samples per side: 2^n + 1.
    #[serde(default = "default_samples")]
    pub samples: u32,
    /// Grid cells per chunk side: a power of two dividing samples − 1.
    #[serde(default = "default_chunk")]
    pub chunk: u32,
    /// A chunk within this distance of the camera is full detail; each doubling halves it.
    #[serde(default = "default_lod_distance")]
    pub lod_distance: f32,
    /// Chunks farther than this use the cheaper background shader.
    #[serde(default = "default_background_distance")]
    pub background_distance: f32,
    /// Normalised height (0..1) above which snow lies, and the fade either side.
    #[serde(default = "default_snow_line")]
    pub snow_line: f32,
    #[serde(default = "default_snow_fade")]
    pub snow_fade: f32,
    /// n·up at and above which the ground is all snow, and at and below which it is all rock.
    #[serde(default = "default_slope_snow")]
    pub slope_snow: f32,
    #[serde(default = "default_slope_rock")]
    pub slope_rock: f32,
    /// A height map instead of noise: a 16-bit greyscale PNG or a float EXR.
    pub heightmap: Option<PathBuf>,
    /// A valley floor around the centre: heights fade to the base within this radius (metres)
    /// and rise to full by twice it, so a scene's set can stand in the mountains. 0: none.
    #[serde(default)]
    pub valley: f32,
    /// A glTF file whose first material (metallic-roughness, with its textures) is drawn on the
    /// rock — the steep and low ground the slope blend leaves bare — in place of the procedural
    /// rock colour; its textures tile the ground every `material_tile` metres (world x, z).
    pub rock_material: Option<Spanned<PathBuf>>,
    #[serde(default = "default_material_tile")]
    pub material_tile: f32,
}

fn default_material_tile() -> f32 {
    8.0
}

fn default_seed() -> u32 {
    1
}
fn default_size() -> f32 {
    400.0
}
fn default_height() -> f32 {
    80.0
}
fn default_octaves() -> u32 {
    6
}
fn default_frequency() -> f32 {
    2.5
}
fn default_noise() -> String {
    "ridged".into()
}
fn default_samples() -> u32 {
    257
}
fn default_chunk() -> u32 {
    32
}
fn default_lod_distance() -> f32 {
    super::defaults::TERRAIN_LOD_DISTANCE
}
fn default_background_distance() -> f32 {
    super::defaults::TERRAIN_BACKGROUND_DISTANCE
}
fn default_snow_line() -> f32 {
    0.35
}
fn default_snow_fade() -> f32 {
    0.08
}
fn default_slope_snow() -> f32 {
    0.8
}
fn default_slope_rock() -> f32 {
    0.55
}

/// The terrain (see [`TerrainDef`] for the fields).
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    pub seed: u32,
    pub size: f32,
    pub height: f32,
    pub base: f32,
    pub octaves: u32,
    pub frequency: f32,
    pub ridged: bool,
    pub samples: u32,
    pub chunk: u32,
    pub lod_distance: f32,
    pub background_distance: f32,
    pub snow_line: f32,
    pub snow_fade: f32,
    pub slope_snow: f32,
    pub slope_rock: f32,
    pub valley: f32,
    /// Resolved against the scene file's directory.
    pub heightmap: Option<PathBuf>,
    /// The rock's glTF material file (its first material), resolved against the scene file's
    /// directory, and the metres its textures repeat over.
    pub rock_material: Option<PathBuf>,
    pub material_tile: f32,
}

/// Whether `samples` is 2^n + 1 with 2 ≤ 2^n ≤ 8192: a height map that chunks of 2^k cells tile.
pub fn valid_samples(samples: usize) -> bool {
    (3..=8193).contains(&samples) && (samples - 1).is_power_of_two()
}

// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(s: &Spanned<TerrainDef>, dir: &Path, err: &Err) -> Result<Terrain, SceneError> {
    let d = s.get_ref();
    let fail = |m: String| Err(err(s.span(), m));
    let ridged = match d.noise.as_str() {
        "ridged" => true,
        "fbm" => false,
        other => return fail(format!("[terrain] noise {other:?}: expected \"ridged\" or \"fbm\"")),
    };
    if !(d.size > 0.0 && d.size.is_finite() && d.height >= 0.0 && d.height.is_finite() && d.base.is_finite()) {
        return fail("[terrain] needs a finite size > 0, height >= 0 and base".into());
    }
    if !(1..=12).contains(&d.octaves) || !(d.frequency > 0.0 && d.frequency.is_finite()) {
        return fail("[terrain] needs 1..=12 octaves and a finite frequency > 0".into());
    }
    let samples = d.samples as usize;
    if !valid_samples(samples) {
        return fail(format!("[terrain] samples {}: expected 2^n + 1 per side (3..=8193), e.g. 257", d.samples));
    }
    if !(d.chunk >= 2 && d.chunk.is_power_of_two() && (samples - 1) % d.chunk as usize == 0) {
        return fail(format!("[terrain] chunk {}: expected a power of two >= 2 dividing samples - 1 = {}", d.chunk, samples - 1));
    }
    if !(d.lod_distance > 0.0 && d.lod_distance.is_finite() && d.background_distance >= 0.0 && d.background_distance.is_finite()) {
        return fail("[terrain] needs lod_distance > 0 and background_distance >= 0 (metres)".into());
    }
    let unit = |v: f32| (0.0..=1.0).contains(&v);
    if !(unit(d.snow_line) && unit(d.snow_fade) && unit(d.slope_snow) && unit(d.slope_rock) && d.slope_rock < d.slope_snow) {
        return fail("[terrain] needs snow_line, snow_fade, slope_snow and slope_rock in 0..=1 with slope_rock < slope_snow".into());
    }
    if !(d.valley >= 0.0 && d.valley.is_finite()) {
        return fail("[terrain] valley must be a finite radius >= 0 (metres)".into());
    }
    let heightmap = d.heightmap.as_ref().map(|p| dir.join(p));
    if let Some(p) = &heightmap {
        if !p.is_file() {
            return fail(format!("[terrain] heightmap {}: no such file", p.display()));
        }
    }
    if !(d.material_tile > 0.0 && d.material_tile.is_finite()) {
        return fail("[terrain] material_tile must be a finite length > 0 (metres)".into());
    }
    let rock_material = match &d.rock_material {
        Some(p) => {
            let path = dir.join(p.get_ref());
            if !path.is_file() {
                return Err(err(p.span(), format!("[terrain] rock_material {}: no such file (expected a glTF file)", path.display())));
            }
            // A broken file, or one without a material, is reported at the line that names it.
            if let Err(e) = crate::assets::check_gltf(&path) {
                return Err(err(p.span(), format!("[terrain] rock_material: {e}")));
            }
            Some(path)
        }
        None => None,
    };
    Ok(Terrain {
        seed: d.seed,
        size: d.size,
        height: d.height,
        base: d.base,
        octaves: d.octaves,
        frequency: d.frequency,
        ridged,
        samples: d.samples,
        chunk: d.chunk,
        lod_distance: d.lod_distance,
        background_distance: d.background_distance,
        snow_line: d.snow_line,
        snow_fade: d.snow_fade,
        slope_snow: d.slope_snow,
        slope_rock: d.slope_rock,
        valley: d.valley,
        heightmap,
        rock_material,
        material_tile: d.material_tile,
    })
}
