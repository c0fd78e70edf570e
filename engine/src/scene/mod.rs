//! Scenes from files: `demo/scenes/<name>.toml` (or any path). [`Scene::load`] parses with
//! serde, rejects unknown keys, checks every cross-reference and value range, and reports each
//! mistake as one `PATH:LINE:COL: message` line.
#![deny(unsafe_code)]
pub mod blocks;
pub mod check;
mod cloth;
pub mod defaults;
mod error;
mod file;
mod particles;
mod prt;
mod script;
mod shadow;
mod terrain;
mod snow;
mod morph;
mod materials;
mod sky;
pub mod tone;
mod validate;
mod watch;

pub use error::{line_col, SceneError};

/// The most `[[instance]]`s a scene may have: every frame's state holds each one's transform
/// (`frame_state::FrameState::instances`) in a fixed array, so frames allocate nothing.
pub const MAX_INSTANCES: usize = 256;
pub use file::{CeilingKind, WardLoopKind, Curve, Fog, SceneColour, LightKind, Plane, Post, Spin, Tone, ToneOperator, Torus};
pub use shadow::{Shadow, ShadowKey, ShadowKind};
pub use snow::Snow;
pub use cloth::{Cloth, WrinklePath};
pub use morph::{Face, MAX_FACE_RESOLUTION, MAX_FACE_TARGETS};
pub use materials::{TextureFiltering, MAX_LOD_BIAS};
pub use terrain::{valid_samples as terrain_samples_valid, Terrain};
pub use sky::Sky;
pub use particles::{Emitter, EmitterKind, Particles, ShadowLookup, MAX_PARTICLES};
pub use prt::{LightCard, Orbit, Prt, ShWeights};
pub use script::{ShotOverrides, ShotScript};
pub use watch::{Reload, SceneWatcher};

use glam::{Mat4, Vec3};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub enum MeshSource {
    Torus(Torus),
    Plane(Plane),
    /// The light-map test room (`size` on a side).
    Room(Plane),
    Gltf(PathBuf),
    /// The procedural face rig (morph targets).
    Face(Face),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub name: String,
    pub source: MeshSource,
    /// An EXR light map for the mesh's second UV set.
    pub lightmap: Option<PathBuf>,
    /// Diffuse albedo in [0, 1] and GGX roughness in (0, 1].
    pub albedo: [f32; 3],
    pub roughness: f32,
    /// Emitted radiance, linear scene units (a lamp, a glowing sign): 0 by default.
    pub emission: [f32; 3],
    /// A static glTF mesh drawn with the file's metallic-roughness materials and textures
    /// (the scene sets no `albedo` or `roughness` for it).
    pub gltf_materials: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Index into `Scene::meshes`.
    pub mesh: usize,
    pub translation: [f32; 3],
    pub rotation_deg: [f32; 3],
    pub scale: f32,
    pub spin: Spin,
}

impl Instance {
    /// Object → world at simulated time `t`: T · Rz · Ry · Rx · S, with spin added to X and Y.
    pub fn model(&self, t: f64) -> Mat4 {
        let t = t as f32;
        let [rx, ry, rz] = self.rotation_deg.map(f32::to_radians);
        Mat4::from_translation(Vec3::from(self.translation))
            * Mat4::from_rotation_z(rz)
            * Mat4::from_rotation_y(ry + self.spin.y * t)
            * Mat4::from_rotation_x(rx + self.spin.x * t)
            * Mat4::from_scale(Vec3::splat(self.scale))
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    pub position: [f32; 3],
    pub target: [f32; 3],
    pub fov_deg: f32,
    pub near: f32,
    pub far: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub color: [f32; 3],
    pub intensity: f32,
    /// Unit vector towards the light (directional, spot: the cone points the other way).
    pub direction: Option<[f32; 3]>,
    pub position: Option<[f32; 3]>,
    /// Spot cone half-angles: full intensity inside `inner`, none outside `outer`.
    pub spot_inner_deg: f32,
    pub spot_outer_deg: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Shot {
    pub name: String,
    /// Index into `Scene::cameras`.
    pub camera: usize,
    pub duration: f32,
    pub exposure: f32,
    pub luminance_scale: f32,
    pub fog: Option<Fog>,
    pub script: Option<PathBuf>,
    /// Tone mapping and post-processing (engine::techniques::tonemap).
    pub tone: Tone,
    pub post: Post,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file it came from, as given (for messages).
    pub path: String,
    pub name: String,
    pub description: String,
    pub background: [f32; 3],
    pub ambient: [f32; 3],
    pub meshes: Vec<Mesh>,
    pub instances: Vec<Instance>,
    pub cameras: Vec<Camera>,
    pub lights: Vec<Light>,
    pub shots: Vec<Shot>,
    pub sky: Option<Sky>,
    pub shadow: Option<Shadow>,
    /// The scene colour's format (`[scene] scene_colour`).
    pub scene_colour: SceneColour,
    /// PRT shading of a hero mesh, lit by a per-frame cube capture (`[prt]`).
    pub prt: Option<Prt>,
    /// Emissive cards drawn only into the cube capture (`[[light_card]]`).
    pub light_cards: Vec<LightCard>,
    /// GPU particles (`[particles]` and its `[[emitter]]`s).
    pub particles: Option<Particles>,
    /// Procedural mountains (`[terrain]`).
    pub terrain: Option<Terrain>,
    /// Snow that accumulates over time (`[snow]`).
    pub snow: Option<Snow>,
    /// A garment on a skinned character, wrinkled where it compresses (`[cloth]`).
    pub cloth: Option<Cloth>,
    /// How glTF material textures are filtered (`[materials]`; defaults when absent).
    pub texture_filtering: TextureFiltering,
    /// The blocks techniques own (`blocks::BlockDecl`), resolved, by key.
    pub blocks: blocks::Blocks,
}

impl Scene {
    /// The technique block of type `T`, when the scene has it (`blocks::Blocks::get`).
    pub fn block<T: std::any::Any>(&self) -> Option<&T> {
        self.blocks.get::<T>()
    }

    /// The top-level keys the core of a scene file takes (its schema's; every other key is a
    /// technique's block).
    pub fn core_keys() -> &'static [&'static str] {
        blocks::field_names::<file::SceneFile>()
    }

    /// The technique block of type `T`, to change (`blocks::Blocks::get_mut`).
    pub fn block_mut<T: std::any::Any>(&mut self) -> Option<&mut T> {
        self.blocks.get_mut::<T>()
    }

    /// Reads and validates a scene file whose technique blocks are `blocks` (the registered
    /// ones: `Scene::load` in `techniques`).
    pub fn load_with(path: &Path, blocks: &[&blocks::BlockDecl]) -> Result<Scene, SceneError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| SceneError::file(&shown, format!("cannot read scene file: {e}")))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Scene::parse_with(&shown, Scene::text_of(&shown, &bytes)?, dir, blocks)
    }

    /// A scene file's bytes as text, or an error at the first byte that is not UTF-8.
    pub fn text_of<'b>(path: &str, bytes: &'b [u8]) -> Result<&'b str, SceneError> {
        std::str::from_utf8(bytes).map_err(|e| {
            let good = &bytes[..e.valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let col = good.len() - good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1) + 1;
            let bad = bytes[e.valid_up_to()];
            SceneError { path: path.to_string(), line, col, message: format!("byte 0x{bad:02x} is not UTF-8 text (expected a UTF-8 TOML file)") }
        })
    }

    /// Parses scene text; `dir` resolves relative asset paths. The core is read and checked
    /// first, then the file's top-level keys against the core's and `blocks`', then each
    /// block in order (each sees the core and the blocks before it).
    pub fn parse_with(path: &str, text: &str, dir: &Path, blocks: &[&blocks::BlockDecl]) -> Result<Scene, SceneError> {
        let file: file::SceneFile = toml::from_str(text).map_err(|e| {
            // toml's messages may span lines ("invalid string\nexpected ..."); keep one line.
            let message = e.message().lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
            SceneError::at(path, text, e.span(), message)
        })?;
        blocks::check_keys(path, text, blocks, blocks::field_names::<file::SceneFile>())?;
        let mut scene = validate::resolve(file, path, text, dir)?;
        blocks::resolve_all(&mut scene, blocks, text, dir)?;
        Ok(scene)
    }

    /// The shot playing at simulated time `t` (shots play in order and loop) and the time
    /// into it.
    pub fn shot_at(&self, t: f64) -> (usize, f64) {
        let total: f64 = self.shots.iter().map(|s| s.duration as f64).sum();
        let mut local = if total > 0.0 { t.rem_euclid(total) } else { 0.0 };
        for (i, s) in self.shots.iter().enumerate() {
            if local < s.duration as f64 {
                return (i, local);
            }
            local -= s.duration as f64;
        }
        (self.shots.len().saturating_sub(1), local)
    }

    /// When shot `n` starts, in simulated seconds.
    pub fn shot_start(&self, n: usize) -> f64 {
        self.shots.iter().take(n).map(|s| s.duration as f64).sum()
    }
}
