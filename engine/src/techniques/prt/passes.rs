//! The PRT technique's objects in a frame: `cube_capture` → `sh_project` (with the sun added
//! as a cone) → `prt_transfer`, whose outputs the hero's forward draws read.
use crate::frame_state::FrameGraph;
use super::cube_capture::{CaptureInputs, CubeCapture};
use super::sh_project::{ShProject, SunCone};
use super::transfer::PrtHero;
use crate::context::Context;
use crate::error::Result;
use crate::frame_state::{FrameParams, FrameState};
use crate::seam::{self, Blackboard, ShCoefficients, Shared, Technique};
use crate::lighting::sun::SunExtraction;
use crate::scene::{Prt, Scene};
use crate::geometry::SceneGeometry;
use ash::vk;
use rendergraph::{BufferHandle, ImageHandle};

pub struct PrtPasses {
    pub capture: CubeCapture,
    pub project: ShProject,
    pub hero: PrtHero,
    pub sun: Option<SunCone>,
}

/// What the PRT passes leave for the forward pass.
pub struct PrtOutputs {
    pub atlas: ImageHandle,
    pub coeffs: BufferHandle,
    pub world: Vec<BufferHandle>,
}

/// The sky's extracted sun as the cone `sh_project` adds: its solid angle Ω gives the half-angle
/// (Ω = 2π(1 − cosα)), and its irradiance at normal incidence, scaled like the sky, the
/// radiance (E = π·L·sin²α), so the cone carries exactly the energy taken out of the texture.
pub fn sun_cone(sun: &SunExtraction, intensity: f32) -> SunCone {
    let cos_alpha = (1.0 - sun.solid_angle / (2.0 * std::f64::consts::PI)).clamp(-1.0, 1.0);
    let half_angle = cos_alpha.acos().max(1e-4);
    let e = sun.irradiance.map(|v| v * intensity as f64);
    SunCone { direction: sun.direction, half_angle, radiance: crate::sh::light::disk_radiance(e, half_angle) }
}

impl PrtPasses {
    /// `sun`: the sky's extracted sun and the sky's intensity; `sun_light`: its index among
    /// the forward pass's lights.
    pub fn new(ctx: &Context, scene: &Scene, prt: &Prt, geometry: &SceneGeometry, hdr_format: vk::Format, sun: Option<(&SunExtraction, f32)>, sun_light: Option<usize>) -> Result<Self> {
        let hero = PrtHero::new(ctx, scene, prt, geometry, hdr_format, sun_light)?;
        let capture = match CubeCapture::new(ctx, scene, prt) {
            Ok(c) => c,
            Err(e) => {
                hero.destroy(ctx);
                return Err(e);
            }
        };
        let project = match ShProject::with_weights(ctx, prt.order, prt.face_size, prt.sh_weights) {
            Ok(p) => p,
            Err(e) => {
                hero.destroy(ctx);
                capture.destroy(ctx);
                return Err(e);
            }
        };
        Ok(PrtPasses { capture, project, hero, sun: sun.map(|(s, i)| sun_cone(s, i)) })
    }

    pub fn prepare_frame(&mut self, scene: &Scene, params: &FrameParams) -> Result<()> {
        self.capture.prepare_frame(scene, params, 0)
    }

    pub fn add_passes(&self, g: &mut FrameGraph, geometry: &SceneGeometry, inputs: CaptureInputs<'_>) -> PrtOutputs {
        let slot = inputs.slot;
        let atlas = self.capture.add_pass(g, inputs);
        let coeffs = self.project.add_passes(g, &atlas, self.sun);
        let world = self.hero.add_transfer_pass(g, geometry, slot);
        PrtOutputs { atlas, coeffs, world }
    }

    pub fn destroy(self, ctx: &Context) {
        self.capture.destroy(ctx);
        self.project.destroy(ctx);
        self.hero.destroy(ctx);
    }
}

/// PRT as a technique: at [`seam::Stage::LightViews`] the cube capture, its SH projection and
/// the hero's transfer rotation; it leaves `sh` and the `hero` that `forward` draws.
impl Technique for PrtPasses {
    fn name(&self) -> &'static str {
        "prt"
    }

    /// The capture sees the sky when the scene has one.
    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        vec![SlotUse::new(Stage::LightViews, Slot::Sky, Use::ReadIfAny), SlotUse::new(Stage::LightViews, Slot::Sh, Use::Write), SlotUse::new(Stage::LightViews, Slot::Hero, Use::Write)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage != seam::Stage::LightViews {
            return;
        }
        bb.import_material_textures(g);
        let inputs = CaptureInputs {
            sky: bb.sky.as_ref().map(|s| (&s.image, s.intensity)),
            lightmaps: &bb.lightmaps,
            frame: &bb.frame_constants,
            binds: &mut bb.binds,
            draws: bb.geometry.draws(),
            deformed: &bb.deformed,
            textures: &bb.material_textures,
            slot: bb.slot,
        };
        let out = PrtPasses::add_passes(self, g, bb.geometry, inputs);
        bb.sh = Some(ShCoefficients { buffer: out.coeffs, count: self.project.coefficient_count() as u32 });
        // The hero's material is one of the scene's, imported with theirs above and declared
        // by `forward` with them.
        bb.hero = Some(self.hero.hero_draw(out.world, out.atlas));
    }

    /// Whether the hero's transfer came from its cache (and why it was baked when not), and the
    /// hero's own glTF material: `prt_bake` and `prt_hero_material` in `stats.json`.
    fn stats(&self, _slot: usize) -> Result<Vec<(&'static str, serde_json::Value)>> {
        let bake = serde_json::json!({ "cached": self.hero.baked_because.is_none(), "baked_because": self.hero.baked_because });
        let material = self.hero.material.map(|m| serde_json::json!({ "normal_map": m.normal_map, "file_material": m.file_material }));
        Ok(vec![("prt_bake", bake), ("prt_hero_material", material.into())])
    }

    fn prepare_frame(&mut self, scene: &Scene, state: &FrameState) -> Result<()> {
        self.capture.prepare_frame(scene, &state.params, state.slot)
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        PrtPasses::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a `[prt]` hero.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(p) = &s.scene.prt else { return Ok(None) };
    let sun = s.sky.and_then(|k| k.sun.as_ref().map(|x| (x, k.intensity)));
    Ok(Some(Box::new(PrtPasses::new(ctx, s.scene, p, s.geometry, s.hdr_format, sun, s.sun_light)?)))
}
