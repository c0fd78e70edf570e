//! The scene file's `[morph]` block and the procedural face rig's mesh source
//! (`face = { targets, resolution }`): how the `morph` technique blends (engine::techniques::morph).
use super::error::SceneError;
use super::prt::Err;
use serde::Deserialize;
use toml::Spanned;

/// The largest face rig (targets, vertices per side) a scene may ask for.
pub const MAX_FACE_TARGETS: u32 = 1024;
pub const MAX_FACE_RESOLUTION: u32 = 512;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MorphDef {
    /// Targets with |weight| at or below this are skipped (never visited); default 1e-3.
    #[serde(default = "default_skip")]
    pub skip_below: f32,
    /// "sparse" (default: each target stores only the vertices it moves) or "dense".
    #[serde(default)]
    pub storage: StorageKind,
}

fn default_skip() -> f32 {
    1e-3
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum StorageKind {
    #[default]
    Sparse,
    Dense,
}

/// How meshes with morph targets are blended (see [`MorphDef`]); the defaults when a scene
/// has morph targets and no block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Morph {
    pub skip_below: f32,
    pub storage: StorageKind,
}

impl Default for Morph {
    fn default() -> Self {
        Morph { skip_below: default_skip(), storage: StorageKind::Sparse }
    }
}

/// A procedural face with `targets` localised morph targets on a `resolution`² grid.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Face {
    pub targets: u32,
    #[serde(default = "default_resolution")]
    pub resolution: u32,
}

fn default_resolution() -> u32 {
    96
}

// Range checks are written `!(x >= lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(m: &Spanned<MorphDef>, err: &Err) -> Result<Morph, SceneError> {
    let d = m.get_ref();
    if !(d.skip_below >= 0.0 && d.skip_below < 1.0) {
        return Err(err(m.span(), format!("[morph] skip_below must be in [0, 1), got {}", d.skip_below)));
    }
    Ok(Morph { skip_below: d.skip_below, storage: d.storage })
}

/// Checks a face rig's size.
pub(super) fn face(f: &Spanned<Face>, err: &Err) -> Result<Face, SceneError> {
    let v = *f.get_ref();
    if !((1..=MAX_FACE_TARGETS).contains(&v.targets) && (8..=MAX_FACE_RESOLUTION).contains(&v.resolution)) {
        return Err(err(f.span(), format!("face needs 1 to {MAX_FACE_TARGETS} targets and a resolution of 8 to {MAX_FACE_RESOLUTION}")));
    }
    Ok(v)
}
