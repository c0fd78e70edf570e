//! The scene file's `[cloth]` block: a garment on a skinned character whose wrinkles come from
//! the `wrinkle_weight` pass (engine::techniques::cloth).
use super::error::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClothDef {
    /// The (skinned glTF) mesh the garment is made from and worn on; its instances wear it.
    pub character: Spanned<String>,
    /// How far the garment stands off the body, along the bind-pose normals (mesh units).
    #[serde(default = "default_thickness")]
    pub thickness: f32,
    /// Wrinkle weight = clamp(gain · (1 − A / A_bind), 0, 1), averaged per vertex.
    #[serde(default = "default_gain")]
    pub gain: f32,
    /// How many times the wrinkle normal map repeats over the garment's UV square.
    #[serde(default = "default_repeat")]
    pub wrinkle_repeat: f32,
    /// How deep the wrinkle map's folds are (its normals' tilt scale).
    #[serde(default = "default_depth")]
    pub wrinkle_depth: f32,
    #[serde(default = "default_albedo")]
    pub albedo: [f32; 3],
    #[serde(default = "default_roughness")]
    pub roughness: f32,
    /// "auto" (default: the geometry shader where the device has one), "gs" or "compute".
    #[serde(default)]
    pub path: WrinklePath,
}

fn default_thickness() -> f32 {
    0.012
}
fn default_gain() -> f32 {
    3.0
}
fn default_repeat() -> f32 {
    6.0
}
fn default_depth() -> f32 {
    1.0
}
fn default_albedo() -> [f32; 3] {
    [0.18, 0.28, 0.55]
}
fn default_roughness() -> f32 {
    0.7
}

/// Which path computes the wrinkle weights.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum WrinklePath {
    /// The geometry shader where the device has one, else compute.
    #[default]
    Auto,
    /// The DX10-style geometry shader: per triangle, emits per-vertex contributions.
    Gs,
    /// The compute fallback: per vertex, over its bind-pose adjacency.
    Compute,
}

impl WrinklePath {
    /// `--wrinkle-path gs|compute`.
    pub fn parse(s: &str) -> Result<WrinklePath, String> {
        match s {
            "gs" => Ok(WrinklePath::Gs),
            "compute" => Ok(WrinklePath::Compute),
            "auto" => Ok(WrinklePath::Auto),
            other => Err(format!("unknown wrinkle path {other:?}; expected gs, compute or auto")),
        }
    }

    /// The name stats.json reports.
    pub fn name(self) -> &'static str {
        match self {
            WrinklePath::Auto => "auto",
            WrinklePath::Gs => "gs",
            WrinklePath::Compute => "compute",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Cloth {
    pub mesh: usize,
    pub thickness: f32,
    pub gain: f32,
    pub wrinkle_repeat: f32,
    pub wrinkle_depth: f32,
    pub albedo: [f32; 3],
    pub roughness: f32,
    pub path: WrinklePath,
}

// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(def: &ClothDef, mesh_names: &[String], instance_meshes: &[usize], err: &super::prt::Err) -> Result<Cloth, SceneError> {
    let name = def.character.get_ref();
    let mesh = mesh_names.iter().position(|n| n == name).ok_or_else(|| err(def.character.span(), format!("unknown mesh {name:?}; expected one of: {}", mesh_names.join(", "))))?;
    if !instance_meshes.contains(&mesh) {
        return Err(err(def.character.span(), format!("cloth character {name:?} has no instance")));
    }
    let positive = [def.gain, def.wrinkle_repeat].iter().all(|v| v.is_finite() && *v > 0.0);
    if !(positive && def.thickness >= 0.0 && def.thickness.is_finite() && def.wrinkle_depth >= 0.0 && def.wrinkle_depth.is_finite()) {
        return Err(err(def.character.span(), "cloth: gain and wrinkle_repeat must be positive, thickness and wrinkle_depth finite and >= 0".into()));
    }
    if !(def.albedo.iter().all(|a| (0.0..=1.0).contains(a)) && def.roughness > 0.0 && def.roughness <= 1.0) {
        return Err(err(def.character.span(), "cloth: albedo must be in [0, 1] and roughness in (0, 1]".into()));
    }
    Ok(Cloth { mesh, thickness: def.thickness, gain: def.gain, wrinkle_repeat: def.wrinkle_repeat, wrinkle_depth: def.wrinkle_depth, albedo: def.albedo, roughness: def.roughness, path: def.path })
}
