//! The scene file's `[particles]` block and `[[emitter]]`s: GPU particles (snow, smoke) shaded
//! with self-shadowing from the shadow light's min/max-depth pass.
use super::error::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum EmitterKind {
    /// Spawns over a box and falls to the ground, where it settles.
    Snow,
    /// Spawns at a nozzle, rises with buoyancy, bounces off the ground.
    Smoke,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShadowLookup {
    /// The shadow map sampled per vertex, at the quad corners (the seed).
    #[default]
    Vertex,
    /// Per pixel, for comparison.
    Pixel,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesDef {
    #[serde(default)]
    pub seed: u64,
    /// The wind's velocity (m/s) that drag pulls particles towards.
    #[serde(default)]
    pub wind: [f32; 3],
    /// Height of the ground plane particles collide with.
    #[serde(default)]
    pub ground: f32,
    /// The min/max-depth target's size (square).
    #[serde(default = "default_min_max_size")]
    pub min_max_size: Spanned<u32>,
    /// Radius in texels of the separable blur of the min/max target (0: none).
    #[serde(default = "default_blur")]
    pub blur_radius: Spanned<u32>,
    /// Soft particles: alpha × saturate(soft_scale · (scene depth − particle depth)), per metre;
    /// 0 turns the fade off.
    #[serde(default = "default_soft")]
    pub soft_scale: f32,
    #[serde(default)]
    pub shadow_lookup: ShadowLookup,
}

fn default_min_max_size() -> Spanned<u32> {
    Spanned::new(0..0, super::defaults::MIN_MAX_SIZE)
}
fn default_blur() -> Spanned<u32> {
    Spanned::new(0..0, super::defaults::MIN_MAX_BLUR_RADIUS)
}
fn default_soft() -> f32 {
    4.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmitterDef {
    pub name: String,
    pub kind: EmitterKind,
    pub count: Spanned<u32>,
    /// Snow: the spawn box's centre; smoke: the nozzle.
    pub position: [f32; 3],
    /// Half-size of the spawn box (smoke: of the nozzle).
    #[serde(default = "default_extent")]
    pub extent: [f32; 3],
    /// Snow: the fall (terminal) velocity; smoke: the velocity at the nozzle.
    pub velocity: [f32; 3],
    /// Random velocity added at spawn (m/s).
    #[serde(default)]
    pub spread: f32,
    pub lifetime: Spanned<f32>,
    /// Sprite radius, metres.
    pub size: f32,
    #[serde(default = "default_albedo")]
    pub albedo: [f32; 3],
    #[serde(default = "one")]
    pub opacity: f32,
    /// Extinction per metre inside a sprite (the thickness term).
    #[serde(default = "one")]
    pub density: f32,
    /// Henyey–Greenstein asymmetry: > 0 scatters forward (rim light when backlit).
    #[serde(default)]
    pub g: f32,
    /// Per second, towards the wind (snow: towards wind + fall velocity).
    #[serde(default = "one")]
    pub drag: f32,
    /// Smoke: upward acceleration, m/s².
    #[serde(default)]
    pub buoyancy: f32,
}

fn default_extent() -> [f32; 3] {
    [0.0; 3]
}
fn default_albedo() -> [f32; 3] {
    [0.9; 3]
}
fn one() -> f32 {
    1.0
}

/// The most particles one emitter may have (a typo guard; the bench goes to 100k).
pub const MAX_PARTICLES: u32 = 1 << 20;

#[derive(Clone, Debug, PartialEq)]
pub struct Emitter {
    pub name: String,
    pub kind: EmitterKind,
    pub count: u32,
    pub position: [f32; 3],
    pub extent: [f32; 3],
    pub velocity: [f32; 3],
    pub spread: f32,
    pub lifetime: f32,
    pub size: f32,
    pub albedo: [f32; 3],
    pub opacity: f32,
    pub density: f32,
    pub g: f32,
    pub drag: f32,
    pub buoyancy: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Particles {
    pub seed: u64,
    pub wind: [f32; 3],
    pub ground: f32,
    pub min_max_size: u32,
    pub blur_radius: u32,
    pub soft_scale: f32,
    pub shadow_lookup: ShadowLookup,
    pub emitters: Vec<Emitter>,
}

impl Particles {
    pub fn total(&self) -> u32 {
        self.emitters.iter().map(|e| e.count).sum()
    }
}

pub(super) fn resolve(def: &ParticlesDef, emitters: &[EmitterDef], err: &super::prt::Err) -> Result<Particles, SceneError> {
    let size = *def.min_max_size.get_ref();
    if !(16..=4096).contains(&size) {
        return Err(err(def.min_max_size.span(), format!("particles min_max_size {size}: expected 16 to 4096 texels")));
    }
    let blur = *def.blur_radius.get_ref();
    if blur > 16 {
        return Err(err(def.blur_radius.span(), format!("particles blur_radius {blur}: expected 0 to 16 texels")));
    }
    if emitters.is_empty() {
        return Err(err(def.min_max_size.span(), "[particles] needs at least one [[emitter]]".into()));
    }
    let out = emitters.iter().map(|e| emitter(e, err)).collect::<Result<Vec<_>, _>>()?;
    let total: u64 = out.iter().map(|e| e.count as u64).sum();
    if total > MAX_PARTICLES as u64 {
        return Err(err(emitters[0].count.span(), format!("{total} particles over all emitters; at most {MAX_PARTICLES}")));
    }
    Ok(Particles { seed: def.seed, wind: def.wind, ground: def.ground, min_max_size: size, blur_radius: blur, soft_scale: def.soft_scale, shadow_lookup: def.shadow_lookup, emitters: out })
}

fn emitter(e: &EmitterDef, err: &super::prt::Err) -> Result<Emitter, SceneError> {
    let count = *e.count.get_ref();
    if !(1..=MAX_PARTICLES).contains(&count) {
        return Err(err(e.count.span(), format!("emitter {:?}: count {count}: expected 1 to {MAX_PARTICLES}", e.name)));
    }
    let lifetime = *e.lifetime.get_ref();
    let finite = [lifetime, e.size, e.opacity, e.density, e.g, e.drag, e.buoyancy, e.spread].iter().all(|v| v.is_finite())
        && e.position.iter().chain(&e.extent).chain(&e.velocity).chain(&e.albedo).all(|v| v.is_finite());
    if !(finite && lifetime > 0.0 && e.size > 0.0 && (0.0..=1.0).contains(&e.opacity) && e.density >= 0.0 && e.drag >= 0.0) {
        return Err(err(e.lifetime.span(), format!("emitter {:?}: needs finite values, lifetime > 0, size > 0, opacity in [0, 1], density and drag ≥ 0", e.name)));
    }
    Ok(Emitter {
        name: e.name.clone(),
        kind: e.kind,
        count,
        position: e.position,
        extent: e.extent,
        velocity: e.velocity,
        spread: e.spread,
        lifetime,
        size: e.size,
        albedo: e.albedo,
        opacity: e.opacity,
        density: e.density,
        g: e.g,
        drag: e.drag,
        buoyancy: e.buoyancy,
    })
}
