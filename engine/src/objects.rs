//! A scene's GPU objects: its geometry, frame constants and the technique objects it calls for.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::display::Display;
use crate::error::Result;
use crate::frame_state::{FrameConstants, FrameParams, FrameState};
use crate::geometry::SceneGeometry;
use crate::scene::Scene;
use crate::techniques::forward::Forward;
use crate::techniques::frustum_view::FrustumView;
use crate::techniques::shadow::ShadowPass;
use crate::techniques::skinning::Skinning;
use crate::techniques::sky::SkyPass;
use crate::techniques::tonemap::Tonemap;

/// A scene's GPU objects: meshes, pipelines and static uniforms.
pub struct SceneObjects {
    pub scene: Scene,
    /// The scene's meshes and light maps, shared by every technique that draws them.
    pub geometry: SceneGeometry,
    /// The lights, shot scripts and the `Frame` uniform block.
    pub constants: FrameConstants,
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

/// What `SceneObjects::new` has made so far: on a failure part-way, everything in it is freed.
#[derive(Default)]
struct Partial {
    geometry: Option<SceneGeometry>,
    constants: Option<FrameConstants>,
    sky: Option<SkyPass>,
    shadow: Option<ShadowPass>,
    skinning: Option<Skinning>,
    forward: Option<Forward>,
    display: Option<Display>,
    frustum_view: Option<FrustumView>,
    tonemap: Option<Tonemap>,
    prt: Option<crate::techniques::prt::PrtPasses>,
    particles: Option<crate::techniques::particles::ParticlePasses>,
}

impl Partial {
    fn free(self, ctx: &Context) {
        if let Some(mut g) = self.geometry {
            g.destroy(ctx);
        }
        if let Some(c) = self.constants {
            c.destroy(ctx);
        }
        if let Some(s) = self.sky {
            s.destroy(ctx);
        }
        if let Some(s) = self.shadow {
            s.destroy(ctx);
        }
        if let Some(s) = self.skinning {
            s.destroy(ctx);
        }
        if let Some(f) = self.forward {
            f.destroy(ctx);
        }
        if let Some(d) = self.display {
            d.destroy(ctx);
        }
        if let Some(v) = self.frustum_view {
            v.destroy(ctx);
        }
        if let Some(t) = self.tonemap {
            t.destroy(ctx);
        }
        if let Some(p) = self.prt {
            p.destroy(ctx);
        }
        if let Some(p) = self.particles {
            p.destroy(ctx);
        }
    }
}

impl SceneObjects {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let mut made = Partial::default();
        match Self::make(ctx, scene, &mut made) {
            Ok(hair) => Ok(Self::assemble(scene, made, hair)),
            Err(e) => {
                // A bad asset, a stale or unbakeable PRT hero or a pipeline that fails is
                // reported; what was made is freed.
                made.free(ctx);
                Err(e)
            }
        }
    }

    fn make(ctx: &Context, scene: &Scene, m: &mut Partial) -> Result<Option<crate::techniques::particles::hair::HairCards>> {
        m.sky = scene.sky.as_ref().map(|s| SkyPass::new(ctx, s, scene.scene_colour)).transpose()?;
        let sun: Vec<_> = m.sky.iter().filter_map(SkyPass::sun_light).collect();
        m.constants = Some(FrameConstants::new(ctx, scene, &sun)?);
        let geometry = m.geometry.insert(SceneGeometry::new(ctx, scene)?);
        let forward = m.forward.insert(Forward::new(ctx, scene)?);
        let hdr_format = forward.hdr_format;
        m.shadow = scene.shadow.as_ref().map(|s| ShadowPass::new(ctx, s)).transpose()?;
        m.skinning = if geometry.skinned.is_empty() { None } else { Some(Skinning::new(ctx)?) };
        m.frustum_view = scene.shadow.as_ref().map(|_| FrustumView::new(ctx, hdr_format)).transpose()?;
        m.tonemap = Some(Tonemap::new(ctx, scene)?);
        m.display = Some(Display::new(ctx)?);
        let sky = m.sky.as_ref();
        let sun_light = sky.and_then(|s| s.sun.as_ref()).map(|_| scene.lights.len());
        let sun = sky.and_then(|s| s.sun.as_ref().map(|x| (x, s.intensity())));
        let geometry = m.geometry.as_ref().expect("made above");
        m.prt = scene.prt.as_ref().map(|p| crate::techniques::prt::PrtPasses::new(ctx, scene, p, geometry, hdr_format, sun, sun_light)).transpose()?;
        m.particles = scene.particles.as_ref().map(|ps| crate::techniques::particles::ParticlePasses::new(ctx, scene, ps, hdr_format)).transpose()?;
        let own = scene.particles.is_none();
        scene.hair.as_ref().map(|h| crate::techniques::particles::hair::HairCards::new(ctx, scene, h, geometry, hdr_format, own)).transpose()
    }

    fn assemble(scene: &Scene, m: Partial, hair: Option<crate::techniques::particles::hair::HairCards>) -> Self {
        let missing = "made by SceneObjects::make";
        SceneObjects {
            scene: scene.clone(),
            geometry: m.geometry.expect(missing),
            constants: m.constants.expect(missing),
            sky: m.sky,
            shadow: m.shadow,
            skinning: m.skinning,
            forward: m.forward.expect(missing),
            display: m.display.expect(missing),
            frustum_view: m.frustum_view,
            tonemap: m.tonemap.expect(missing),
            prt: m.prt,
            particles: m.particles,
            hair,
        }
    }

    /// Computes this frame's state (script, camera, lights, uniforms) once, and writes every
    /// technique's per-frame data from it. Call after the previous frame's fence was waited on.
    pub fn prepare_frame(&mut self, params: &FrameParams) -> Result<FrameState> {
        let state = self.constants.state(&self.scene, params);
        self.constants.write(&state)?;
        self.geometry.write_joints(params.time)?;
        if let Some(p) = &mut self.prt {
            p.prepare_frame(&self.scene, params)?;
        }
        if let Some(p) = &mut self.particles {
            let sh = self.prt.as_ref().map_or(1, |p| p.project.coefficient_count() as u32);
            p.prepare_frame(&self.scene, &state.camera, sh, params.time)?;
        }
        if let Some(h) = &mut self.hair {
            h.prepare_frame(&self.scene, &state.camera, params.time)?;
        }
        Ok(state)
    }

    /// Frees everything, pipelines and samplers included, so that swapping scenes (hot reload)
    /// does not accumulate objects in the context. The GPU must be done with them.
    pub fn destroy(self, ctx: &Context) {
        let SceneObjects { scene: _, geometry, constants, sky, shadow, skinning, forward, display, frustum_view, tonemap, prt, particles, hair } = self;
        let made = Partial { geometry: Some(geometry), constants: Some(constants), sky, shadow, skinning, forward: Some(forward), display: Some(display), frustum_view, tonemap: Some(tonemap), prt, particles };
        made.free(ctx);
        if let Some(h) = hair {
            h.destroy(ctx);
        }
    }
}

