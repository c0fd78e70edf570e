//! The scene file's `[prt]` block and `[[light_card]]`s: which mesh is PRT-shaded (the hero,
//! whose position the cube capture is taken from), the SH knobs, the baker's settings, and the
//! emissive cards drawn only into the capture.
use super::error::SceneError;
use crate::sh::window::RingingWindow;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrtDef {
    /// The mesh whose first instance is PRT-shaded and captured from.
    pub hero: Spanned<String>,
    /// SH order (bands): 2, 3 or 4.
    #[serde(default = "default_order")]
    pub order: Spanned<usize>,
    /// Cube capture face size in texels (the seed: 64).
    #[serde(default = "default_face")]
    pub face_size: Spanned<u32>,
    /// Ringing window on the transfer vectors: "none", "hann" or "lanczos".
    #[serde(default)]
    pub window: RingingWindow,
    /// How `sh_project` weighs each capture texel: "table" (the seed's) or "analytic".
    #[serde(default)]
    pub sh_weights: ShWeights,
    /// Baker: ray directions per vertex and pass, interreflection bounces, seed.
    #[serde(default = "default_samples")]
    pub samples: u32,
    #[serde(default = "default_bounces")]
    pub bounces: u32,
    #[serde(default)]
    pub seed: u64,
    /// The capture point relative to the hero instance's origin (its chest, say).
    #[serde(default)]
    pub capture_offset: [f32; 3],
    /// Normal-mapped PRT: band l = 1 rotated per pixel to the bumped normal (true), or dotted
    /// per vertex with the rest (false).
    #[serde(default = "default_l1_per_pixel")]
    pub l1_per_pixel: bool,
    /// Slope of the procedural bump that stands in for the hero's normal map (0: none).
    #[serde(default)]
    pub bump: f32,
    /// The capture's near and far planes.
    #[serde(default = "default_near")]
    pub near: f32,
    #[serde(default = "default_far")]
    pub far: f32,
}

/// How `sh_project` weighs each cube texel by its solid angle × basis (the knob
/// `[prt] sh_weights`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShWeights {
    /// The seed's lookup table: order² f32 weights Ω·Y per atlas texel, built in f64.
    #[default]
    Table,
    /// A table of solid angles per face texel (the six faces share it), the basis evaluated in
    /// the shader in f32: 1/(6·order²) of the table's bytes, for a few more ulps of error.
    Analytic,
}

impl ShWeights {
    pub fn name(self) -> &'static str {
        match self {
            ShWeights::Table => "table",
            ShWeights::Analytic => "analytic",
        }
    }
}

fn default_order() -> Spanned<usize> {
    Spanned::new(0..0, super::defaults::PRT_ORDER)
}
fn default_face() -> Spanned<u32> {
    Spanned::new(0..0, super::defaults::PRT_FACE_SIZE)
}
fn default_l1_per_pixel() -> bool {
    super::defaults::PRT_L1_PER_PIXEL
}
fn default_samples() -> u32 {
    128
}
fn default_bounces() -> u32 {
    1
}
fn default_near() -> f32 {
    0.05
}
fn default_far() -> f32 {
    100.0
}

/// A light card: a square of `size` edge and `radiance`, facing the capture point, at
/// `position` or orbiting it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightCardDef {
    pub position: [f32; 3],
    pub size: Spanned<f32>,
    pub radiance: [f32; 3],
    #[serde(default)]
    pub orbit: Option<Orbit>,
}

/// A circle about `position` in the horizontal plane: radius and angular speed (rad/s).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    pub radius: f32,
    pub speed: f32,
}

/// The resolved `[prt]` block.
#[derive(Clone, Debug, PartialEq)]
pub struct Prt {
    /// Index into `Scene::meshes`, and its first instance.
    pub hero_mesh: usize,
    pub hero_instance: usize,
    pub order: usize,
    pub face_size: u32,
    pub window: RingingWindow,
    pub sh_weights: ShWeights,
    pub samples: u32,
    pub bounces: u32,
    pub seed: u64,
    pub capture_offset: [f32; 3],
    pub l1_per_pixel: bool,
    pub bump: f32,
    pub near: f32,
    pub far: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightCard {
    pub position: [f32; 3],
    pub size: f32,
    pub radiance: [f32; 3],
    pub orbit: Option<Orbit>,
}

impl LightCard {
    /// Its centre at simulated time `t`.
    pub fn centre(&self, t: f64) -> [f32; 3] {
        let [x, y, z] = self.position;
        match self.orbit {
            None => [x, y, z],
            Some(o) => {
                let a = o.speed * t as f32;
                [x + o.radius * a.cos(), y, z + o.radius * a.sin()]
            }
        }
    }
}

pub(super) type Err = Box<dyn Fn(std::ops::Range<usize>, String) -> SceneError>;

/// Resolves `[prt]` against the scene's meshes and instances (`instance_meshes[i]` is instance
/// i's mesh).
pub(super) fn resolve(def: &PrtDef, mesh_names: &[String], instance_meshes: &[usize], err: &Err) -> Result<Prt, SceneError> {
    let hero_mesh = mesh_names
        .iter()
        .position(|n| n == def.hero.get_ref())
        .ok_or_else(|| err(def.hero.span(), format!("unknown mesh {:?}; expected one of: {}", def.hero.get_ref(), mesh_names.join(", "))))?;
    let hero_instance = instance_meshes
        .iter()
        .position(|&m| m == hero_mesh)
        .ok_or_else(|| err(def.hero.span(), format!("prt hero {:?} has no instance to shade", def.hero.get_ref())))?;
    let order = *def.order.get_ref();
    if !(2..=4).contains(&order) {
        return Err(err(def.order.span(), format!("prt order {order}: expected 2, 3 or 4 bands")));
    }
    let face_size = *def.face_size.get_ref();
    if !(4..=1024).contains(&face_size) {
        return Err(err(def.face_size.span(), format!("prt face_size {face_size}: expected 4 to 1024 texels")));
    }
    if !(def.bump >= 0.0 && def.bump.is_finite()) {
        return Err(err(def.hero.span(), format!("prt bump {}: expected a finite slope ≥ 0", def.bump)));
    }
    if def.samples == 0 || !(def.near > 0.0 && def.far > def.near && def.far.is_finite()) {
        return Err(err(def.hero.span(), "prt: samples must be ≥ 1 and 0 < near < far (finite)".into()));
    }
    Ok(Prt {
        hero_mesh,
        hero_instance,
        order,
        face_size,
        window: def.window,
        sh_weights: def.sh_weights,
        samples: def.samples,
        bounces: def.bounces,
        seed: def.seed,
        capture_offset: def.capture_offset,
        l1_per_pixel: def.l1_per_pixel,
        bump: def.bump,
        near: def.near,
        far: def.far,
    })
}

pub(super) fn light_card(def: &LightCardDef, err: &Err) -> Result<LightCard, SceneError> {
    let size = *def.size.get_ref();
    let finite = def.position.iter().chain(&def.radiance).all(|v| v.is_finite());
    if !(size > 0.0 && size.is_finite() && finite && def.radiance.iter().all(|&r| r >= 0.0)) {
        return Err(err(def.size.span(), "light_card: size must be positive and position/radiance finite, radiance ≥ 0".into()));
    }
    if let Some(o) = def.orbit {
        if !(o.radius.is_finite() && o.speed.is_finite()) {
            return Err(err(def.size.span(), "light_card: orbit radius and speed must be finite".into()));
        }
    }
    Ok(LightCard { position: def.position, size, radiance: def.radiance, orbit: def.orbit })
}
