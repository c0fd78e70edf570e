//! The scene file's schema (TOML, serde). Every table denies unknown keys, so a misspelt key is
//! an error with its position rather than a silently ignored setting. Names that other entries
//! refer to are `Spanned`, so a dangling reference is reported where it was written.
use serde::Deserialize;
use toml::Spanned;

/// The core of a scene file. Its top level accepts other keys: those are the techniques'
/// blocks (`blocks::BlockDecl`), and `blocks::check_keys` rejects the rest.
#[derive(Debug, Deserialize)]
pub struct SceneFile {
    pub scene: Header,
    #[serde(default)]
    pub mesh: Vec<MeshDef>,
    #[serde(default)]
    pub instance: Vec<InstanceDef>,
    #[serde(default)]
    pub camera: Vec<CameraDef>,
    #[serde(default)]
    pub light: Vec<Spanned<LightDef>>,
    #[serde(default)]
    pub shot: Vec<ShotDef>,
    pub sky: Option<super::sky::SkyDef>,
    pub shadow: Option<Spanned<super::shadow::ShadowDef>>,
    pub prt: Option<super::prt::PrtDef>,
    #[serde(default)]
    pub light_card: Vec<super::prt::LightCardDef>,
    pub particles: Option<super::particles::ParticlesDef>,
    #[serde(default)]
    pub emitter: Vec<super::particles::EmitterDef>,
    pub terrain: Option<Spanned<super::terrain::TerrainDef>>,
    pub snow: Option<Spanned<super::snow::SnowDef>>,
    pub cloth: Option<super::cloth::ClothDef>,
    pub materials: Option<Spanned<super::materials::MaterialsDef>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Linear radiance the frame is cleared to where nothing is drawn.
    #[serde(default = "default_background")]
    pub background: [f32; 3],
    /// Sky radiance for the hemisphere ambient term, until skies light the scene.
    #[serde(default = "default_ambient")]
    pub ambient: [f32; 3],
    /// The scene colour's format: "fp16" (the seed's float16, default) or "fp32".
    #[serde(default)]
    pub scene_colour: SceneColour,
}

/// The format the scene renders into (engine::techniques::hdr).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SceneColour {
    /// R16G16B16A16_SFLOAT.
    #[default]
    Fp16,
    /// R32G32B32A32_SFLOAT: twice the bandwidth, for measuring what float16 costs.
    Fp32,
}

fn default_ambient() -> [f32; 3] {
    [0.10, 0.12, 0.16]
}

fn default_background() -> [f32; 3] {
    [0.02, 0.025, 0.035]
}

/// Where a mesh comes from: exactly one of the sources.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDef {
    pub name: Spanned<String>,
    /// A glTF 2.0 file (path relative to the scene file, or absolute).
    pub gltf: Option<Spanned<String>>,
    /// A procedural torus around z: ring radius and tube radius.
    pub torus: Option<Spanned<Torus>>,
    /// A procedural ground quad in the y = 0 plane, facing +y, `size` on a side.
    pub plane: Option<Spanned<Plane>>,
    /// The procedural light-map test room: a box open towards +z, `size` on a side, with a
    /// light-map UV set (`lighting::lightmap`).
    pub room: Option<Spanned<Plane>>,
    /// The procedural face rig with many morph targets (`geometry::face`).
    pub face: Option<Spanned<super::morph::Face>>,
    /// An EXR light map (irradiance) sampled with the mesh's second UV set.
    pub lightmap: Option<Spanned<String>>,
    /// Diffuse albedo (linear) and GGX roughness of the mesh's one material. A glTF mesh
    /// that sets neither is drawn with the file's own materials instead.
    pub albedo: Option<[f32; 3]>,
    pub roughness: Option<f32>,
    /// Emitted radiance in linear scene units (added to the shaded colour).
    #[serde(default)]
    pub emission: [f32; 3],
}

pub(super) const DEFAULT_ALBEDO: [f32; 3] = [0.72, 0.18, 0.16];
pub(super) const DEFAULT_ROUGHNESS: f32 = 0.45;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Plane {
    pub size: f32,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Torus {
    pub major: f32,
    pub minor: f32,
    #[serde(default = "default_rings")]
    pub rings: u32,
    #[serde(default = "default_sides")]
    pub sides: u32,
}

fn default_rings() -> u32 {
    96
}
fn default_sides() -> u32 {
    48
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceDef {
    pub mesh: Spanned<String>,
    #[serde(default)]
    pub translation: [f32; 3],
    /// Euler angles in degrees, applied X, then Y, then Z.
    #[serde(default)]
    pub rotation_deg: [f32; 3],
    #[serde(default = "super::check::one")]
    pub scale: f32,
    /// Rotation over simulated time: radians per second about X and Y, added to rotation_deg.
    #[serde(default)]
    pub spin: Option<Spin>,
}


#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Spin {
    #[serde(default)]
    pub x: f32,
    #[serde(default)]
    pub y: f32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDef {
    pub name: Spanned<String>,
    pub position: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_fov")]
    pub fov_deg: Spanned<f32>,
    #[serde(default = "default_near")]
    pub near: f32,
    #[serde(default = "default_far")]
    pub far: f32,
}

fn default_fov() -> Spanned<f32> {
    Spanned::new(0..0, 45.0)
}
fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    50.0
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Directional,
    Point,
    Spot,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDef {
    pub kind: LightKind,
    /// Linear radiance (directional: irradiance at normal incidence) per channel.
    pub color: [f32; 3],
    #[serde(default = "super::check::one")]
    pub intensity: f32,
    /// Directional and spot: the direction the light travels *from* (towards the light).
    pub direction: Option<[f32; 3]>,
    /// Point and spot.
    pub position: Option<[f32; 3]>,
    /// Spot: full intensity inside this half-angle, none outside `outer_deg`.
    #[serde(default = "default_inner")]
    pub inner_deg: f32,
    #[serde(default = "default_outer")]
    pub outer_deg: f32,
}

fn default_inner() -> f32 {
    20.0
}
fn default_outer() -> f32 {
    30.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShotDef {
    pub name: String,
    pub camera: Spanned<String>,
    pub duration: Spanned<f32>,
    /// Exposure bias in stops.
    #[serde(default)]
    pub exposure: f32,
    /// cd/m² per unit of scene radiance (conventions.md); 100 by default.
    #[serde(default = "default_luminance_scale")]
    pub luminance_scale: Spanned<f32>,
    #[serde(default)]
    pub fog: Option<Fog>,
    /// A Lua script whose `update(t)` sets shot parameters (`scene::script`).
    pub script: Option<Spanned<String>>,
    /// The shot's tone mapping.
    #[serde(default)]
    pub tone: Tone,
    /// The shot's post-processing.
    #[serde(default)]
    pub post: Post,
}

/// Which tone-mapping operator a shot uses (the seed: Ward's histogram adjustment for exposure,
/// then the artist's S-curve).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum ToneOperator {
    #[serde(rename = "curve")]
    Curve,
    #[serde(rename = "ward")]
    Ward,
    #[default]
    #[serde(rename = "ward+curve")]
    WardCurve,
}

/// A shot's tone mapping (`[shot.tone]`; engine::techniques::tonemap).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tone {
    #[serde(default)]
    pub operator: ToneOperator,
    /// The artist's S-curve (`curve` and `ward+curve`).
    #[serde(default)]
    pub curve: Curve,
    /// 0: evaluate the curve per pixel; N ≥ 2: bake it into an N-entry LUT each frame.
    #[serde(default)]
    pub lut_size: u32,
    /// Adaptation speed towards a brighter map, and towards a darker one, per second (the
    /// fraction 1 − e^(−speed·dt) of the log-distance is covered per frame).
    #[serde(default = "default_adapt_up")]
    pub adapt_up: f32,
    #[serde(default = "default_adapt_down")]
    pub adapt_down: f32,
    /// Ward's histogram ceiling: "human" (Ferwerda's visibility thresholds) or "linear".
    #[serde(default)]
    pub ceiling: CeilingKind,
    /// Ward's trimming loop: "strict" (the map keeps its ceiling) or "radiance" (pcond3.c's).
    #[serde(default)]
    pub ward_loop: WardLoopKind,
}

impl Default for Tone {
    fn default() -> Self {
        Tone {
            operator: ToneOperator::default(),
            curve: Curve::default(),
            lut_size: 0,
            adapt_up: default_adapt_up(),
            adapt_down: default_adapt_down(),
            ceiling: CeilingKind::default(),
            ward_loop: WardLoopKind::default(),
        }
    }
}

fn default_adapt_up() -> f32 {
    3.0
}
fn default_adapt_down() -> f32 {
    1.0
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CeilingKind {
    #[default]
    Human,
    Linear,
}

/// Which trimming loop Ward's histogram adjustment runs (`tonemap::ward::WardLoop`).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum WardLoopKind {
    #[default]
    Strict,
    Radiance,
}

/// The S-curve's artist controls: P0, P1, P4, P5, and where P2 and P3 sit on P1P4.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    pub p0: [f32; 2],
    pub p1: [f32; 2],
    pub p4: [f32; 2],
    pub p5: [f32; 2],
    pub s2: f32,
    pub s3: f32,
}

impl Default for Curve {
    /// A gentle film-like S (toe and shoulder slope 0.5, mid-tones 4/3).
    fn default() -> Self {
        Curve { p0: [0.0, 0.0], p1: [0.2, 0.1], p4: [0.8, 0.9], p5: [1.0, 1.0], s2: 0.25, s3: 0.75 }
    }
}

/// Per-shot post-processing settings.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Post {
    /// 1 keeps the colours; 0 is grey.
    #[serde(default = "super::check::one")]
    pub saturation: f32,
    /// Darkening towards the corners, 0 (none) to 1.
    #[serde(default)]
    pub vignette: f32,
}

impl Default for Post {
    fn default() -> Self {
        Post { saturation: 1.0, vignette: 0.0 }
    }
}

fn default_luminance_scale() -> Spanned<f32> {
    Spanned::new(0..0, 100.0)
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fog {
    pub color: [f32; 3],
    pub density: f32,
    #[serde(default)]
    pub start: f32,
}
