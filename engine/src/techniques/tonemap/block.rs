//! The `[histogram]` block (registered with the `tonemap` technique): the scene's histogram,
//! shared by its shots — bins, the log2-luminance range they span, and the path that counts
//! them ("scatter", the seed's point scatter, or "compute", atomics). Defaults when absent.
use crate::scene::blocks::{BlockCx, BlockDecl, BlockValue};
use crate::scene::tone::{BinLayout, HistogramPath};
use crate::scene::SceneError;
use serde::Deserialize;
use toml::Spanned;

/// The scene's histogram (see the module).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HistogramDef {
    #[serde(default = "default_bins")]
    pub bins: u32,
    #[serde(default = "default_log2_min")]
    pub log2_min: f32,
    #[serde(default = "default_log2_max")]
    pub log2_max: f32,
    /// "scatter" (the seed's point scatter) or "compute" (atomics).
    #[serde(default = "default_path")]
    pub path: String,
}

impl Default for HistogramDef {
    fn default() -> Self {
        HistogramDef { bins: default_bins(), log2_min: default_log2_min(), log2_max: default_log2_max(), path: default_path() }
    }
}

fn default_bins() -> u32 {
    128
}
fn default_log2_min() -> f32 {
    -12.0
}
fn default_log2_max() -> f32 {
    20.0
}
fn default_path() -> String {
    "scatter".into()
}

/// Registered with the `tonemap` technique.
pub const SCENE_BLOCK: BlockDecl = BlockDecl { key: "histogram", needs: &[], resolve };

fn resolve(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(h) = cx.pick::<Spanned<HistogramDef>>("histogram")? else { return Ok(Some(BlockValue::new(HistogramDef::default()))) };
    let def = h.get_ref().clone();
    let layout = BinLayout { bins: def.bins, log2_min: def.log2_min, log2_max: def.log2_max };
    if let Err(e) = layout.validate().and_then(|_| HistogramPath::parse(&def.path).map(|_| ())) {
        return Err(cx.err(h.span(), format!("histogram: {e}")));
    }
    Ok(Some(BlockValue::new(def)))
}
