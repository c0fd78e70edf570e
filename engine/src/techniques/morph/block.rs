//! The `[morph]` block: how the `morph` technique blends (defaults when a scene has morph
//! targets and no block).
use crate::scene::blocks::{BlockCx, BlockDecl, BlockValue};
use crate::scene::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MorphDef {
    /// Targets with |weight| at or below this are skipped (never visited); default 1e-3.
    #[serde(default = "default_skip")]
    skip_below: f32,
    /// "sparse" (default: each target stores only the vertices it moves) or "dense".
    #[serde(default)]
    storage: StorageKind,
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

/// How meshes with morph targets are blended (see `MorphDef`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MorphBlock {
    pub skip_below: f32,
    pub storage: StorageKind,
}

impl Default for MorphBlock {
    fn default() -> Self {
        MorphBlock { skip_below: default_skip(), storage: StorageKind::Sparse }
    }
}

/// Registered with the `morph` technique.
pub const SCENE_BLOCK: BlockDecl = BlockDecl { key: "morph", needs: &[], resolve };

// Range checks are written `!(x >= lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn resolve(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(m) = cx.pick::<Spanned<MorphDef>>("morph")? else { return Ok(Some(BlockValue::new(MorphBlock::default()))) };
    let d = m.get_ref();
    if !(d.skip_below >= 0.0 && d.skip_below < 1.0) {
        return Err(cx.err(m.span(), format!("[morph] skip_below must be in [0, 1), got {}", d.skip_below)));
    }
    Ok(Some(BlockValue::new(MorphBlock { skip_below: d.skip_below, storage: d.storage })))
}
