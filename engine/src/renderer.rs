//! Owns a compiled frame graph and its executor, and runs frames through it.
use crate::context::{Context, FrameSlot};
use crate::display::Display;
use crate::error::{EngineError, Result};
use crate::frame::{build, FrameParams, Outputs, Target, Views};
use crate::scene::Scene;
use crate::scenes::forward::Forward;
use crate::scenes::frustum_view::FrustumView;
use crate::scenes::shadow::ShadowPass;
use crate::scenes::skinning::Skinning;
use crate::scenes::sky::SkyPass;
use crate::techniques::tonemap::Tonemap;
use rendergraph::executor::{DeviceRequirements, Executor};
use rendergraph::{Graph, Plan, PlanCache, PlanSummary};

/// A scene's GPU objects: meshes, pipelines and static uniforms.
pub struct SceneObjects {
    pub scene: Scene,
    pub sky: Option<SkyPass>,
    pub shadow: Option<ShadowPass>,
    pub skinning: Option<Skinning>,
    pub forward: Forward,
    pub display: Display,
    /// The shadow-frustum debug view's pipeline, when the scene has a shadow light.
    pub frustum_view: Option<FrustumView>,
    pub tonemap: Tonemap,
    /// The PRT passes, when the scene has a `[prt]` hero.
    pub prt: Option<crate::techniques::prt::PrtPasses>,
    /// The particle passes, when the scene has `[particles]`.
    pub particles: Option<crate::techniques::particles::ParticlePasses>,
    /// Hair cards, when the scene has `[hair]`.
    pub hair: Option<crate::techniques::particles::hair::HairCards>,
}

impl SceneObjects {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let sky = scene.sky.as_ref().map(|s| SkyPass::new(ctx, s, scene.scene_colour)).transpose()?;
        let sun: Vec<_> = sky.iter().filter_map(SkyPass::sun_light).collect();
        let forward = match Forward::new(ctx, scene, &sun) {
            Ok(f) => f,
            Err(e) => {
                // A bad asset is the common failure here: free the sky already made.
                if let Some(s) = sky {
                    s.destroy(ctx);
                }
                return Err(e);
            }
        };
        let shadow = scene.shadow.as_ref().map(|s| ShadowPass::new(ctx, s)).transpose()?;
        let skinning = if forward.skinned.is_empty() { None } else { Some(Skinning::new(ctx)?) };
        let frustum_view = scene.shadow.as_ref().map(|_| FrustumView::new(ctx, forward.hdr_format)).transpose()?;
        let tonemap = Tonemap::new(ctx, scene)?;
        let sun_light = sky.as_ref().and_then(|s| s.sun.as_ref()).map(|_| scene.lights.len());
        let sun = sky.as_ref().and_then(|s| s.sun.as_ref().map(|x| (x, s.intensity())));
        let prt = scene.prt.as_ref().map(|p| crate::techniques::prt::PrtPasses::new(ctx, scene, p, &forward, sun, sun_light)).transpose();
        let mut objects = SceneObjects { scene: scene.clone(), sky, shadow, skinning, forward, display: Display::new(ctx)?, frustum_view, tonemap, prt: None, particles: None, hair: None };
        let particles = prt.and_then(|p| {
            objects.prt = p;
            let hdr = objects.forward.hdr_format;
            scene.particles.as_ref().map(|ps| crate::techniques::particles::ParticlePasses::new(ctx, scene, ps, hdr)).transpose()
        });
        let hair = particles.and_then(|p| {
            objects.particles = p;
            let own = scene.particles.is_none();
            scene.hair.as_ref().map(|h| crate::techniques::particles::hair::HairCards::new(ctx, scene, h, &objects.forward, own)).transpose()
        });
        match hair {
            Ok(h) => objects.hair = h,
            // A stale or unbakeable PRT hero (or a particle pipeline) is reported; what was made
            // is freed.
            Err(e) => {
                objects.destroy(ctx);
                return Err(e);
            }
        }
        Ok(objects)
    }

    pub fn build(&self, target: Target, views: Views, width: u32, height: u32) -> (Graph, Outputs) {
        build(self, target, views, width, height)
    }

    /// Writes the per-frame uniforms. Call after the previous frame's fence was waited on.
    pub fn prepare_frame(&mut self, params: &FrameParams) -> Result<()> {
        if let Some(p) = &mut self.prt {
            p.prepare_frame(&self.scene, params)?;
        }
        self.forward.prepare_frame(params)?;
        if let Some(p) = &mut self.particles {
            let sh = self.prt.as_ref().map_or(1, |p| p.project.coefficient_count() as u32);
            p.prepare_frame(&self.scene, &self.forward.camera, sh, params.time)?;
        }
        if let Some(h) = &mut self.hair {
            h.prepare_frame(&self.scene, &self.forward.camera, params.time)?;
        }
        Ok(())
    }

    /// Binds the imported resources that do not change per frame (the sky texture).
    pub fn bind_static(&self, executor: &mut Executor, outputs: &Outputs) {
        if let (Some(id), Some(sky)) = (outputs.sky_texture, self.sky.as_ref()) {
            executor.bind_image(id, sky.texture.image, sky.texture.view);
        }
        for (&id, img) in outputs.lightmaps.iter().zip(self.forward.lightmaps()) {
            executor.bind_image(id, img.image, img.view);
        }
        if let Some(id) = outputs.tone_state {
            executor.bind_buffer(id, self.tonemap.state_buffer());
        }
        if let (Some(id), Some(p)) = (outputs.particle_state, &self.particles) {
            executor.bind_buffer(id, p.sim.state.buffer);
        }
    }

    /// Frees everything, pipelines and samplers included, so that swapping scenes (hot reload)
    /// does not accumulate objects in the context. The GPU must be done with them.
    pub fn destroy(self, ctx: &Context) {
        self.forward.destroy(ctx);
        self.display.destroy(ctx);
        if let Some(s) = self.sky {
            s.destroy(ctx);
        }
        if let Some(s) = self.shadow {
            s.destroy(ctx);
        }
        if let Some(s) = self.skinning {
            s.destroy(ctx);
        }
        if let Some(v) = self.frustum_view {
            v.destroy(ctx);
        }
        self.tonemap.destroy(ctx);
        if let Some(p) = self.prt {
            p.destroy(ctx);
        }
        if let Some(p) = self.particles {
            p.destroy(ctx);
        }
        if let Some(h) = self.hair {
            h.destroy(ctx);
        }
    }
}

/// A frame graph made ready to execute.
pub struct Renderer {
    pub executor: Executor,
    pub outputs: Outputs,
    pub summary: PlanSummary,
    pub dot: String,
    pub slot: FrameSlot,
}

/// Compiles a graph against the real device's memory requirements.
pub fn compile(ctx: &Context, graph: &Graph) -> Result<Plan> {
    Ok(graph.compile(&DeviceRequirements(&ctx.device))?)
}

impl Renderer {
    /// Builds the scene's graph for `target` and makes it executable. `cache` skips compiling
    /// when a graph of the same shape was compiled before (a window resized back, say).
    pub fn new(ctx: &Context, objects: &SceneObjects, target: Target, views: Views, size: (u32, u32), cache: &mut PlanCache) -> Result<Self> {
        let (mut graph, outputs) = objects.build(target, views, size.0, size.1);
        let plan = cache.get_or_compile(&graph, &DeviceRequirements(&ctx.device))?.clone();
        let summary = plan.summary();
        let dot = graph.to_dot(&plan);
        let mut executor = Executor::new(&ctx.gpu(), &mut ctx.allocator(), &mut graph, plan).map_err(exec_err)?;
        objects.bind_static(&mut executor, &outputs);
        let slot = ctx.frame_slot("frame")?;
        Ok(Renderer { executor, outputs, summary, dot, slot })
    }

    /// Records the frame into the slot's command buffer (already begun).
    pub fn record(&mut self, ctx: &Context, params: &FrameParams) -> Result<()> {
        self.executor.record(&ctx.gpu(), self.slot.cmd, params).map_err(exec_err)
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.destroy_frame_slot(self.slot);
        let _ = ctx.wait_idle();
        self.executor.destroy(&ctx.gpu(), &mut ctx.allocator());
    }
}

pub(crate) fn exec_err(e: rendergraph::executor::ExecError) -> EngineError {
    match e {
        rendergraph::executor::ExecError::Vk { call, result } => crate::error::vk_err(call)(result),
        other => EngineError::Memory(other.to_string()),
    }
}
