//! The seam every technique plugs into: one trait with named stages, and a typed blackboard of
//! the graph resources techniques hand each other.
//!
//! A frame is built in [`STAGES`] order. At each stage `frame::build` asks every technique of
//! the scene, in registration order (`techniques::REGISTRY`), to add its passes for that stage;
//! a technique reads what earlier ones left on the [`Blackboard`] and leaves its own results
//! there. No technique names another's fields, and `frame::build` names none of theirs.
#![deny(unsafe_code)]
use crate::context::{Context, Pipeline};
use crate::draw::HeroDraw;
use crate::frame_state::{FrameGraph, FrameState};
use crate::geometry::SceneGeometry;
use crate::sky_light::SkyLight;
use crate::scene::Scene;
use ash::vk;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, ImageHandle, ResourceId};

pub mod bench;
pub mod flow;
pub mod material_textures;
pub mod targets;
pub use flow::{Slot, SlotUse, Use};
pub use targets::SceneTargets;
pub use material_textures::MaterialTextures;

/// The named stages of a frame, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    /// Geometry that moves before anything is seen: skinning.
    Simulate,
    /// What the lights see, before the scene colour: the shadow map, the cube capture and its
    /// SH lighting, hair cards, particle simulation and min/max self-shadowing depth.
    LightViews,
    /// Into the MSAA scene colour (`scene_colour_msaa`), which `forward` resolves into `hdr`.
    SceneColour,
    /// Onto the resolved HDR colour: hair, particles, debug views.
    AfterScene,
    /// HDR to display: the tone map (`display`).
    Post,
}

/// Every stage, in order.
pub const STAGES: [Stage; 5] = [Stage::Simulate, Stage::LightViews, Stage::SceneColour, Stage::AfterScene, Stage::Post];

/// A debug view a technique offers (registered with it in `techniques::REGISTRY`): its name
/// (`--view NAME`), its key in `run`, what it shows, and what a scene needs for it (the error
/// when it has not).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewDecl {
    pub name: &'static str,
    pub key: char,
    pub shows: &'static str,
    pub needs: &'static str,
}

/// The most debug views on at once.
pub const MAX_VIEWS: usize = 8;

/// The debug views that are on, by name; each is a pass (or a pass's setting) that exists only
/// while it is on. A technique asks [`Views::on`] for its own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Views([Option<&'static str>; MAX_VIEWS]);

impl Views {
    pub fn on(&self, name: &str) -> bool {
        self.0.iter().flatten().any(|n| *n == name)
    }

    /// Turns `name` on or off.
    pub fn set(&mut self, name: &'static str, on: bool) {
        self.0.iter_mut().filter(|n| **n == Some(name)).for_each(|n| *n = None);
        if on {
            if let Some(free) = self.0.iter_mut().find(|n| n.is_none()) {
                *free = Some(name);
            }
        }
    }

    pub fn toggle(&mut self, name: &'static str) {
        self.set(name, !self.on(name));
    }

    /// The views that are on.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.0.iter().flatten().copied()
    }

    /// Parses `--view NAME…` against the views `known` (the registered ones).
    pub fn parse(names: &[String], known: &[&ViewDecl]) -> Result<Views, String> {
        let mut v = Views::default();
        for n in names {
            let Some(d) = known.iter().find(|d| d.name == n) else {
                let all: Vec<&str> = known.iter().map(|d| d.name).collect();
                return Err(format!("unknown view {n:?}; expected one of: {}", all.join(", ")));
            };
            v.set(d.name, true);
        }
        Ok(v)
    }
}

/// The frame's SH lighting (`sh_project`): order² RGB coefficients in a graph buffer.
pub struct ShCoefficients {
    pub buffer: BufferHandle,
    pub count: u32,
}

/// The sky as the passes after it sample it: the imported texture and its intensity.
pub struct SkyTexture {
    pub image: ImageHandle,
    pub intensity: f32,
}

/// Cards drawn into the min/max self-shadowing target besides the particles (hair): their
/// vertices, the frame block they are seen through, and their pipeline.
pub struct Cards {
    pub vertices: BufferHandle,
    pub vertex_count: u32,
    /// The hair's frame block, imported.
    pub frame: BufferHandle,
    pub pipeline: Pipeline,
    /// Each card's optical depth: density × card thickness.
    pub optical_depth: f32,
}

/// An imported resource and the object it is bound to once the executor exists.
#[derive(Clone, Copy, Debug)]
pub enum Bound {
    Image { image: vk::Image, view: vk::ImageView },
    Buffer(vk::Buffer),
}

/// Morph outputs (`morph`): the blended vertices of meshes that are not skinned (one per
/// `SceneGeometry::morphs` mesh without a skin, in order), and of skinned ones with the
/// `SceneGeometry::skinned` mesh each belongs to (the skinning pass reads those instead of the
/// bind pose).
#[derive(Debug, Default)]
pub struct Morphed {
    pub unskinned: Vec<BufferHandle>,
    pub skins: Vec<(usize, BufferHandle)>,
}

/// The frame's shared graph resources. The `Option` slots are [`flow::Slot`]s: each technique
/// declares which it writes, modifies and reads ([`Technique::slots`]), and `frame::build`
/// holds it to that. The rest is the frame's: the scene, its imports, the scene targets and
/// the deformed vertices it assembles after [`Stage::Simulate`].
pub struct Blackboard<'a> {
    pub scene: &'a Scene,
    pub geometry: &'a SceneGeometry,
    pub width: u32,
    pub height: u32,
    pub views: Views,
    /// The in-flight slot this graph records: per-frame buffers (`memory::Ring`) are read at
    /// this index.
    pub slot: usize,
    /// Frame constants: the `Frame` uniform block (camera, lights, fog, shadow transform), this
    /// slot's copy of its ring imported read-only (passes declare `UniformRead` and bind it as
    /// a graph uniform buffer).
    pub frame_constants: BufferHandle,
    /// Deformed vertices, indexed by `draw::VertexSource::Deformed`, assembled by the frame
    /// after [`Stage::Simulate`]: [`Slot::Skinned`]'s (one per `SceneGeometry::skinned` mesh)
    /// then [`Morphed::unskinned`]. Empty before.
    pub deformed: Vec<BufferHandle>,
    /// The scene's light maps (index 0 is black), imported by the frame.
    pub lightmaps: Vec<ImageHandle>,
    /// The MSAA scene colour and depth at [`Stage::SceneColour`] (the frame's).
    pub targets: SceneTargets,
    /// The MSAA scene depth as the stages after [`Stage::SceneColour`] read it (the frame's).
    pub scene_depth: Option<ImageHandle>,
    /// [`Slot::Morphed`].
    pub morphed: Option<Morphed>,
    /// [`Slot::Skinned`]: one output per `SceneGeometry::skinned` mesh.
    pub skinned: Option<Vec<BufferHandle>>,
    /// [`Slot::ShadowMap`]: the shadow light's depth map.
    pub shadow_map: Option<ImageHandle>,
    /// [`Slot::Sky`]: the sky texture, for passes that see the sky (the cube capture).
    pub sky: Option<SkyTexture>,
    /// [`Slot::Sh`]: SH coefficients of the frame's lighting.
    pub sh: Option<ShCoefficients>,
    /// [`Slot::Hero`]: a hero `forward` draws through its own pipeline (the PRT hero).
    pub hero: Option<HeroDraw>,
    /// [`Slot::Cards`]: cards for the min/max target.
    pub cards: Option<Cards>,
    /// [`Slot::MinMax`]: the min/max self-shadowing target.
    pub min_max: Option<ImageHandle>,
    /// [`Slot::Hdr`]: the resolved HDR scene colour, which later passes blend onto.
    pub hdr: Option<ImageHandle>,
    /// [`Slot::Display`]: display-linear colour in [0, 1].
    pub display: Option<ImageHandle>,
    /// Imported resources to bind once the executor exists.
    pub binds: Vec<(ResourceId, Bound)>,
    /// The glTF materials' textures, once a pass has asked for them
    /// ([`Blackboard::import_material_textures`]); empty before.
    pub material_textures: MaterialTextures,
    material_textures_imported: bool,
}

/// What a slot holds, as far as `frame::build` compares it before and after a technique's
/// passes: absent, or the resources (and versions) it names.
pub type Fingerprint = Option<Vec<(u32, u32)>>;

impl<'a> Blackboard<'a> {
    pub fn new(scene: &'a Scene, geometry: &'a SceneGeometry, frame_constants: BufferHandle, width: u32, height: u32, views: Views, slot: usize) -> Self {
        Blackboard {
            scene,
            geometry,
            width,
            height,
            views,
            slot,
            frame_constants,
            deformed: Vec::new(),
            lightmaps: Vec::new(),
            targets: SceneTargets::new(scene.background, width, height),
            scene_depth: None,
            morphed: None,
            skinned: None,
            shadow_map: None,
            sky: None,
            sh: None,
            hero: None,
            cards: None,
            min_max: None,
            hdr: None,
            display: None,
            binds: Vec::new(),
            material_textures: MaterialTextures::default(),
            material_textures_imported: false,
        }
    }

    /// Each slot's fingerprint, in [`Slot`] order.
    pub fn fingerprints(&self) -> Vec<(Slot, Fingerprint)> {
        let img = |h: &ImageHandle| (h.id.0, h.version);
        let buf = |h: &BufferHandle| (h.id.0, h.version);
        vec![
            (Slot::Morphed, self.morphed.as_ref().map(|m| m.unskinned.iter().map(buf).chain(m.skins.iter().map(|(_, b)| buf(b))).collect())),
            (Slot::Skinned, self.skinned.as_ref().map(|s| s.iter().map(buf).collect())),
            (Slot::ShadowMap, self.shadow_map.as_ref().map(|h| vec![img(h)])),
            (Slot::Sky, self.sky.as_ref().map(|s| vec![img(&s.image)])),
            (Slot::Sh, self.sh.as_ref().map(|s| vec![buf(&s.buffer)])),
            (Slot::Hero, self.hero.as_ref().map(|_| Vec::new())),
            (Slot::Cards, self.cards.as_ref().map(|c| vec![buf(&c.vertices), buf(&c.frame)])),
            (Slot::MinMax, self.min_max.as_ref().map(|h| vec![img(h)])),
            (Slot::Hdr, self.hdr.as_ref().map(|h| vec![img(h)])),
            (Slot::Display, self.display.as_ref().map(|h| vec![img(h)])),
        ]
    }

    /// Imports the scene's material textures into `g` into `material_textures`, the first time
    /// a pass asks (once per frame, whichever of `cube_capture` and `forward` comes first).
    pub fn import_material_textures(&mut self, g: &mut FrameGraph) {
        if !self.material_textures_imported {
            self.material_textures = MaterialTextures::import(g, &mut self.binds, self.geometry);
            self.material_textures_imported = true;
        }
    }
}

/// Imports `buffer` (this slot's copy of a per-frame uniform ring, written by the host before
/// the frame is submitted) read-only into the graph as `name`, to be bound to `buffer`.
pub fn import_uniforms(g: &mut FrameGraph, binds: &mut Vec<(ResourceId, Bound)>, name: &str, buffer: vk::Buffer, size: u64) -> BufferHandle {
    let read = Access::UniformRead(rendergraph::Stage::Vertex);
    let import = BufferImport { initial: Some(read), final_access: read, read_only: true };
    let h = g.import_buffer(name, BufferDesc { size, usage: vk::BufferUsageFlags::UNIFORM_BUFFER }, import);
    binds.push((h.id(), Bound::Buffer(buffer)));
    h
}

/// What technique constructors share: the scene, its geometry and its sky's light.
pub struct Shared<'a> {
    pub scene: &'a Scene,
    pub geometry: &'a SceneGeometry,
    /// The sky's texture and extracted sun, when the scene has a sky.
    pub sky: Option<&'a SkyLight>,
    /// The scene colour's format.
    pub hdr_format: vk::Format,
    /// The index of the sky's sun among the `Frame` block's lights.
    pub sun_light: Option<usize>,
}

/// One technique of the frame: its passes per stage, its per-frame data, its GPU objects.
pub trait Technique {
    /// The seed's name for it.
    fn name(&self) -> &'static str;

    /// The blackboard slots it writes, modifies and reads, per stage ([`flow`]): `frame::build`
    /// orders the techniques by these and holds each to them.
    fn slots(&self) -> Vec<SlotUse>;

    /// Adds this technique's passes of `stage`, reading and filling the blackboard.
    fn add_passes(&self, stage: Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>);

    /// Writes per-frame data (uniform blocks) from the frame's state. Called after the previous
    /// frame's fence was waited on.
    fn prepare_frame(&mut self, _scene: &Scene, _state: &FrameState) -> crate::error::Result<()> {
        Ok(())
    }

    /// What it measured, for `stats.json` (`capture`) and `run --stats`: keys and values,
    /// read once the frames recorded in slot `slot` are done. None by default.
    fn stats(&self, _slot: usize) -> crate::error::Result<Vec<(&'static str, serde_json::Value)>> {
        Ok(Vec::new())
    }

    /// Frees its GPU objects. The GPU must be done with them.
    fn destroy(self: Box<Self>, ctx: &Context);
}

/// Makes a technique for a scene: `Ok(None)` when the scene does not call for it.
pub type Make = fn(&Context, &Shared<'_>) -> crate::error::Result<Option<Box<dyn Technique>>>;

/// One registered technique (`techniques::REGISTRY`): its name, how it is made for a scene,
/// and the scene blocks it owns.
pub struct Registration {
    pub name: &'static str,
    pub make: Make,
    pub blocks: &'static [crate::scene::blocks::BlockDecl],
    /// The debug views it offers.
    pub views: &'static [ViewDecl],
    /// Its bench groups (`whiteout bench`).
    pub bench: &'static [bench::BenchGroup],
}
