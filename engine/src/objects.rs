//! A scene's GPU objects: its geometry, frame constants, and the techniques it calls for, made
//! in `techniques::REGISTRY` order.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::display::Display;
use crate::error::Result;
use crate::frame_state::{FrameConstants, FrameParams, FrameState};
use crate::geometry::SceneGeometry;
use crate::sky_light::SkyLight;
use crate::scene::Scene;
use crate::seam::{self, Shared, Technique};

pub struct SceneObjects {
    pub scene: Scene,
    /// The scene's meshes and light maps, shared by every technique that draws them.
    pub geometry: SceneGeometry,
    /// The lights, shot scripts and the `Frame` uniform block.
    pub constants: FrameConstants,
    /// The sRGB encode and the target's output passes.
    pub display: Display,
    /// The scene's techniques, in registration order.
    techniques: Vec<Box<dyn Technique>>,
    /// Per stage (`seam::STAGES`), the order their passes are added in (`seam::flow::order`).
    order: seam::flow::Order,
    /// The debug views its techniques offer (their registrations').
    views: Vec<&'static seam::ViewDecl>,
}

impl SceneObjects {
    /// Makes the scene's geometry, constants and techniques. On a failure part-way, everything
    /// made so far is freed before the error is returned.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        // The sky is read (and its sun extracted) first: the Frame block and PRT need the sun.
        let sky = scene.sky.as_ref().map(SkyLight::load).transpose()?;
        let sun: Vec<_> = sky.iter().filter_map(SkyLight::sun_light).collect();
        let constants = FrameConstants::new(ctx, scene, &sun)?;
        let geometry = match SceneGeometry::new(ctx, scene) {
            Ok(g) => g,
            Err(e) => {
                constants.destroy(ctx);
                return Err(e);
            }
        };
        let mut objects = match Display::new(ctx) {
            Ok(display) => SceneObjects { scene: scene.clone(), geometry, constants, display, techniques: Vec::new(), order: Vec::new(), views: Vec::new() },
            Err(e) => {
                let mut geometry = geometry;
                geometry.destroy(ctx);
                constants.destroy(ctx);
                return Err(e);
            }
        };
        let shared = Shared {
            scene,
            geometry: &objects.geometry,
            sky: sky.as_ref(),
            hdr_format: crate::color::format(scene.scene_colour),
            sun_light: sky.as_ref().and_then(|s| s.sun.as_ref()).map(|_| scene.lights.len()),
        };
        let mut made = Vec::new();
        for r in crate::techniques::REGISTRY {
            match (r.make)(ctx, &shared) {
                Ok(Some(t)) => {
                    made.push(t);
                    for v in r.views {
                        if !objects.views.iter().any(|o| o.name == v.name) {
                            objects.views.push(v);
                        }
                    }
                }
                Ok(None) => {}
                Err(e) => {
                    for t in made.into_iter().rev() {
                        t.destroy(ctx);
                    }
                    objects.destroy(ctx);
                    return Err(e);
                }
            }
        }
        let declared: Vec<_> = made.iter().map(|t| (t.name(), t.slots())).collect();
        objects.techniques = made;
        match seam::flow::order(&declared) {
            Ok(order) => objects.order = order,
            Err(e) => {
                let path = objects.scene.path.clone();
                objects.destroy(ctx);
                return Err(crate::error::EngineError::Io { path, reason: format!("the frame cannot be built: {e}") });
            }
        }
        Ok(objects)
    }

    /// The scene's techniques, in registration order.
    pub fn techniques(&self) -> impl Iterator<Item = &dyn Technique> {
        self.techniques.iter().map(|t| t.as_ref())
    }

    /// The debug views this scene's techniques offer.
    pub fn views(&self) -> &[&'static seam::ViewDecl] {
        &self.views
    }

    /// An error naming the first view of `views` no technique of this scene offers, and what a
    /// scene needs for it.
    pub fn check_views(&self, views: &seam::Views) -> Result<()> {
        match views.names().find(|n| !self.views.iter().any(|v| v.name == *n)) {
            None => Ok(()),
            Some(n) => {
                let needs = crate::techniques::views().into_iter().find(|v| v.name == n).map_or("a technique that offers it", |v| v.needs);
                Err(crate::error::EngineError::Io { path: self.scene.path.clone(), reason: format!("--view {n} needs {needs}") })
            }
        }
    }

    /// Every technique's [`Technique::stats`] for in-flight slot `slot`, by key; two techniques
    /// reporting one key is a bug (an error naming both).
    pub fn technique_stats(&self, slot: usize) -> Result<std::collections::BTreeMap<String, serde_json::Value>> {
        let mut out = std::collections::BTreeMap::new();
        for t in &self.techniques {
            for (k, v) in t.stats(slot)? {
                if out.insert(k.to_string(), v).is_some() {
                    return Err(crate::error::EngineError::Io { path: self.scene.path.clone(), reason: format!("stats key {k:?} is reported twice (the second by {})", t.name()) });
                }
            }
        }
        Ok(out)
    }

    /// The techniques in the order they add their passes at `stage` (`seam::flow::order`).
    pub fn techniques_at(&self, stage: seam::Stage) -> impl Iterator<Item = &dyn Technique> {
        let k = seam::STAGES.iter().position(|s| *s == stage).expect("a stage of seam::STAGES");
        self.order[k].iter().map(|&i| self.techniques[i].as_ref())
    }

    /// What techniques are made from, without the sky (for tests and tools that make one
    /// technique by its `build` and drive its passes alone; the sky's light is read only while
    /// the scene's own techniques are made).
    pub fn shared_without_sky(&self) -> Shared<'_> {
        Shared { scene: &self.scene, geometry: &self.geometry, sky: None, hdr_format: crate::color::format(self.scene.scene_colour), sun_light: None }
    }

    /// Computes this frame's state (script, camera, lights, uniforms) once, and has every
    /// technique write its per-frame data from it. Call after the previous frame's fence was
    /// waited on.
    pub fn prepare_frame(&mut self, params: &FrameParams) -> Result<FrameState> {
        self.prepare_frame_in(params, 0)
    }

    /// As [`Self::prepare_frame`], for in-flight slot `slot` (`memory::Ring` copy `slot`).
    pub fn prepare_frame_in(&mut self, params: &FrameParams, slot: usize) -> Result<FrameState> {
        let state = self.constants.state(&self.scene, params, slot);
        self.constants.write(&state)?;
        self.geometry.write_joints(slot, params.time)?;
        for t in &mut self.techniques {
            t.prepare_frame(&self.scene, &state)?;
        }
        Ok(state)
    }

    /// Frees everything, pipelines and samplers included, so that swapping scenes (hot reload)
    /// does not accumulate objects in the context. The GPU must be done with them.
    pub fn destroy(self, ctx: &Context) {
        let SceneObjects { scene: _, mut geometry, constants, display, techniques, order: _, views: _ } = self;
        for t in techniques.into_iter().rev() {
            t.destroy(ctx);
        }
        display.destroy(ctx);
        geometry.destroy(ctx);
        constants.destroy(ctx);
    }
}
