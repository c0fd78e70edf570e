//! The `[hair]` block (registered with the `hair` technique): procedural hair cards on a
//! skinned character's scalp; it needs a `[shadow]` light, from which its self-shadowing is
//! seen.
use crate::scene::blocks::{BlockCx, BlockDecl, BlockValue, ErrAt, Need};
use crate::scene::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HairDef {
    /// The (skinned glTF) mesh the hair grows on; its first instance.
    pub character: Spanned<String>,
    #[serde(default)]
    pub seed: u64,
    pub cards: Spanned<u32>,
    /// Card length and width at the root, metres (before the instance's scale).
    pub length: f32,
    #[serde(default = "default_width")]
    pub width: f32,
    /// The scalp: vertices in this top fraction of the mesh's height, facing up.
    #[serde(default = "default_scalp")]
    pub scalp: f32,
    #[serde(default = "default_albedo")]
    pub albedo: [f32; 3],
    /// Extinction per metre of the hair volume, for the thickness term.
    #[serde(default = "default_density")]
    pub density: f32,
    /// Each card's own thickness in the min/max target, metres.
    #[serde(default = "default_card_thickness")]
    pub card_thickness: f32,
}

fn default_width() -> f32 {
    0.02
}
fn default_scalp() -> f32 {
    0.07
}
fn default_albedo() -> [f32; 3] {
    [0.28, 0.17, 0.09]
}
fn default_density() -> f32 {
    60.0
}
fn default_card_thickness() -> f32 {
    0.004
}

#[derive(Clone, Debug, PartialEq)]
pub struct Hair {
    pub mesh: usize,
    pub instance: usize,
    pub seed: u64,
    pub cards: u32,
    pub length: f32,
    pub width: f32,
    pub scalp: f32,
    pub albedo: [f32; 3],
    pub density: f32,
    pub card_thickness: f32,
}

/// Registered with the `hair` technique.
pub const SCENE_BLOCK: BlockDecl = BlockDecl { key: "hair", needs: &[Need { key: "shadow", why: "its self-shadowing is seen from the shadow light" }], resolve };

fn resolve(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(def) = cx.pick::<HairDef>("hair")? else { return Ok(None) };
    let mesh_names: Vec<String> = cx.scene.meshes.iter().map(|m| m.name.clone()).collect();
    let instance_meshes: Vec<usize> = cx.scene.instances.iter().map(|i| i.mesh).collect();
    Ok(Some(BlockValue::new(resolve_def(&def, &mesh_names, &instance_meshes, &cx.err_at())?)))
}

fn resolve_def(def: &HairDef, mesh_names: &[String], instance_meshes: &[usize], err: &ErrAt) -> Result<Hair, SceneError> {
    let mesh = mesh_names
        .iter()
        .position(|n| n == def.character.get_ref())
        .ok_or_else(|| err(def.character.span(), format!("unknown mesh {:?}; expected one of: {}", def.character.get_ref(), mesh_names.join(", "))))?;
    let instance = instance_meshes.iter().position(|&m| m == mesh).ok_or_else(|| err(def.character.span(), format!("hair character {:?} has no instance", def.character.get_ref())))?;
    let cards = *def.cards.get_ref();
    if !(1..=100_000).contains(&cards) {
        return Err(err(def.cards.span(), format!("hair cards {cards}: expected 1 to 100000")));
    }
    let ok = [def.length, def.width, def.scalp, def.density, def.card_thickness].iter().all(|v| v.is_finite() && *v > 0.0) && def.scalp <= 1.0;
    if !ok {
        return Err(err(def.cards.span(), "hair: length, width, density and card_thickness must be positive and scalp in (0, 1]".into()));
    }
    Ok(Hair { mesh, instance, seed: def.seed, cards, length: def.length, width: def.width, scalp: def.scalp, albedo: def.albedo, density: def.density, card_thickness: def.card_thickness })
}
