//! The particle technique's objects in a frame: `particles_sim` → `min_max_depth` (+ blur) →
//! `particles_keys` → `particles_sort` → `particles` (after `forward`).
use crate::frame_state::FrameGraph;
use super::draw::{DrawInputs, ParticleDraw, ShSource};
use super::gpu::{particle_frame, ParticleBuffers};
use super::min_max::MinMaxDepth;
use super::sim::ParticleSim;
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::memory::Buffer;
use crate::scene::{Particles, Scene};
use crate::frame_state::FrameState;
use crate::seam::{self, Blackboard, Bound, Cards, Shared, Technique};
use crate::view::CameraState;
use ash::vk;
use rendergraph::{BufferHandle, ImageHandle};

pub struct ParticlePasses {
    pub particles: Particles,
    pub sim: ParticleSim,
    pub buffers: ParticleBuffers,
    pub min_max: MinMaxDepth,
    pub draw: ParticleDraw,
    /// The scene's ambient as one SH coefficient (c0 = √(4π)·L), for scenes without PRT.
    ambient: Buffer,
    /// This frame's particle frame block and state, imported at `Stage::LightViews` and drawn
    /// from at `Stage::AfterScene`: the technique's own, not blackboard slots.
    between: std::cell::Cell<Option<(BufferHandle, BufferHandle)>>,
}

/// What the frame builder hands the particle passes.
pub struct FrameInputs<'a> {
    pub shadow_map: &'a ImageHandle,
    pub scene_depth: &'a ImageHandle,
    /// The frame's SH coefficients and their count, in a PRT scene.
    pub sh: Option<(&'a BufferHandle, u32)>,
    pub shadow_view: bool,
    /// The particles' frame block.
    pub frame: crate::draw::Uniforms<'a>,
}

impl ParticlePasses {
    pub fn new(ctx: &Context, scene: &Scene, p: &Particles, hdr_format: vk::Format) -> Result<Self> {
        let ambient = super::gpu::ambient_sh(ctx, scene, "particles.ambient_sh")?;
        let sim = ParticleSim::new(ctx, p);
        let buffers = ParticleBuffers::new(ctx, p);
        let min_max = MinMaxDepth::new(ctx, p.min_max_size, p.blur_radius);
        let draw = ParticleDraw::new(ctx, p, hdr_format);
        match (sim, buffers, min_max, draw) {
            (Ok(sim), Ok(buffers), Ok(min_max), Ok(draw)) => Ok(ParticlePasses { particles: p.clone(), sim, buffers, min_max, draw, ambient, between: Default::default() }),
            (sim, buffers, min_max, draw) => {
                let mut first = None;
                let mut note = |e: EngineError| {
                    first.get_or_insert(e);
                };
                match sim {
                    Ok(s) => s.destroy(ctx),
                    Err(e) => note(e),
                }
                match buffers {
                    Ok(b) => b.destroy(ctx),
                    Err(e) => note(e),
                }
                match min_max {
                    Ok(m) => m.destroy(ctx),
                    Err(e) => note(e),
                }
                match draw {
                    Ok(d) => d.destroy(ctx),
                    Err(e) => note(e),
                }
                ambient.destroy(ctx);
                Err(first.expect("one part failed"))
            }
        }
    }

    pub fn destroy(self, ctx: &Context) {
        self.sim.destroy(ctx);
        self.buffers.destroy(ctx);
        self.min_max.destroy(ctx);
        self.draw.destroy(ctx);
        self.ambient.destroy(ctx);
    }

    /// Writes this frame's block (the shadow light's and the camera's view).
    pub fn prepare_frame(&mut self, scene: &Scene, camera: &CameraState, t: f64, slot: usize) -> Result<()> {
        let Some(shadow) = &scene.shadow else { return Ok(()) };
        self.buffers.frame.write(slot, &[particle_frame(shadow, camera, &self.particles, sh_count(scene), t)])
    }

    /// Adds the simulation and the min/max-depth passes (hair cards, when given, go through
    /// the same pass); returns the state and the target.
    pub fn add_shadow_passes(&self, g: &mut FrameGraph, cards: Option<&Cards>, frame: crate::draw::Uniforms<'_>) -> (BufferHandle, ImageHandle) {
        let state = self.sim.add_pass(g);
        let sprites = super::min_max::SpriteSource { state: &state, count: self.sim.count, frame, emitters: self.buffers.emitters.buffer };
        let min_max = self.min_max.add_passes_with(g, Some(sprites), cards);
        (state, min_max)
    }

    /// Adds the sort and the draw onto `hdr`.
    pub fn add_draw_passes(&self, g: &mut FrameGraph, state: &BufferHandle, min_max: &ImageHandle, inputs: FrameInputs<'_>, hdr: &mut ImageHandle) {
        let sh = match inputs.sh {
            Some((b, n)) => ShSource::Graph(b, n),
            None => ShSource::External(self.ambient.buffer, 1),
        };
        let d = DrawInputs { state, min_max, shadow_map: inputs.shadow_map, scene_depth: inputs.scene_depth, sh, shadow_view: inputs.shadow_view, frame: inputs.frame };
        self.draw.add_passes(g, &self.buffers, d, hdr);
    }
}

/// How many SH coefficients the frame's lighting has: the PRT hero's order², else the scene's
/// constant ambient as c0 alone.
pub fn sh_count(scene: &Scene) -> u32 {
    scene.prt.as_ref().map_or(1, |p| (p.order * p.order) as u32)
}

/// Particles as a technique: at [`seam::Stage::LightViews`] the simulation and the min/max
/// target (with the `cards`, when a technique left some); at [`seam::Stage::AfterScene`] the
/// sort and the draw onto `hdr`.
impl Technique for ParticlePasses {
    fn name(&self) -> &'static str {
        "particles"
    }

    /// Hair cards (when the scene has hair) are drawn into the particles' min/max target.
    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        vec![
            SlotUse::new(Stage::LightViews, Slot::Cards, Use::ReadIfAny),
            SlotUse::new(Stage::LightViews, Slot::MinMax, Use::Write),
            SlotUse::new(Stage::AfterScene, Slot::MinMax, Use::Read),
            SlotUse::new(Stage::AfterScene, Slot::ShadowMap, Use::Read),
            SlotUse::new(Stage::AfterScene, Slot::Sh, Use::ReadIfAny),
            SlotUse::new(Stage::AfterScene, Slot::Hdr, Use::Modify),
        ]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        match stage {
            seam::Stage::LightViews => {
                let size = std::mem::size_of::<super::gpu::ParticleFrame>() as u64;
                let frame = seam::import_uniforms(g, &mut bb.binds, "particle_frame", self.buffers.frame.buffer(bb.slot), size);
                let (state, min_max) = self.add_shadow_passes(g, bb.cards.as_ref(), crate::draw::Uniforms::Graph(&frame));
                bb.binds.push((state.id(), Bound::Buffer(self.sim.state.buffer)));
                self.between.set(Some((frame, state)));
                bb.min_max = Some(min_max);
            }
            seam::Stage::AfterScene => {
                let (frame, state) = self.between.take().expect("the particles' LightViews passes ran");
                let (Some(min_max), Some(shadow_map), Some(depth), Some(hdr)) = (&bb.min_max, &bb.shadow_map, &bb.scene_depth, bb.hdr.as_mut()) else {
                    unreachable!("declared: Read(MinMax, ShadowMap), Modify(Hdr); forward draws the depth")
                };
                let (frame, state) = (&frame, &state);
                let sh = bb.sh.as_ref().map(|s| (&s.buffer, s.count));
                let inputs = FrameInputs { shadow_map, scene_depth: depth, sh, shadow_view: bb.views.on(super::SHADOW_TERM_VIEW.name), frame: crate::draw::Uniforms::Graph(frame) };
                self.add_draw_passes(g, state, min_max, inputs, hdr);
            }
            _ => {}
        }
    }

    fn prepare_frame(&mut self, scene: &Scene, state: &FrameState) -> Result<()> {
        ParticlePasses::prepare_frame(self, scene, &state.camera, state.params.time, state.slot)
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        ParticlePasses::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has `[particles]`.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(p) = &s.scene.particles else { return Ok(None) };
    Ok(Some(Box::new(ParticlePasses::new(ctx, s.scene, p, s.hdr_format)?)))
}
