//! Exponential height fog with sun in-scattering (Henyey–Greenstein): a post pass on the
//! resolved scene colour at `Stage::AfterScene`, against the MSAA scene depth, with a closed
//! form of the exponential integral along each ray (`glsl/include/height_fog.glsl`) or, as the
//! accuracy knob, a midpoint march. Its f64 twin is [`twin`]; its scene block [`block`]. The
//! per-shot distance fog (`[[shot]] fog`, in the forward shader) is kept as it is: the two add.
//!
//! The sun is the scene's first directional light, else the sun extracted from its sky; the
//! ambient is the scene's. The pass blends dst·T + L_in, with T and L_in the means over the
//! depth's samples (see `height_fog.frag`); its uniform block is the technique's own.
#![deny(unsafe_code)]
pub mod bench;
pub mod block;
pub mod twin;

pub use block::{HeightFog, SCENE_BLOCK};

use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::{FrameGraph, FrameState};
use crate::memory::Ring;
use crate::scene::{LightKind, Scene};
use crate::seam::{self, Blackboard, Shared, Slot, SlotUse, Stage, Technique, Use};
use crate::view::CameraState;
use ash::vk;
use glam::{Mat4, Vec3, Vec4};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageHandle, LoadOp, PassKind};

/// The `HeightFog` uniform block of `height_fog/height_fog.frag` (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FogUniforms {
    pub inv_view_proj: Mat4,
    pub eye: Vec4,
    /// x: density, y: height falloff, z: base height, w: start distance.
    pub medium: Vec4,
    /// rgb: albedo, w: anisotropy g.
    pub albedo: Vec4,
    /// xyz: towards the sun, w: 1 with a sun.
    pub sun_dir: Vec4,
    /// rgb: the sun's irradiance, w: march steps (0: closed form).
    pub sun_irradiance: Vec4,
    pub ambient: Vec4,
}

/// The sun the fog scatters: a unit vector towards it and its irradiance at normal incidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogSun {
    pub towards: Vec3,
    pub irradiance: Vec3,
}

impl FogUniforms {
    /// The block for a frame seen through `camera`.
    pub fn new(fog: &HeightFog, sun: Option<FogSun>, ambient: [f32; 3], camera: &CameraState) -> Self {
        let (towards, irradiance, on) = sun.map_or((Vec3::Y, Vec3::ZERO, 0.0), |s| (s.towards, s.irradiance, 1.0));
        FogUniforms {
            inv_view_proj: camera.view_proj.inverse(),
            eye: camera.eye.extend(1.0),
            medium: Vec4::new(fog.density, fog.height_falloff, fog.base_height, fog.start),
            albedo: Vec3::from(fog.color).extend(fog.anisotropy),
            sun_dir: towards.extend(on),
            sun_irradiance: irradiance.extend(fog.steps as f32),
            ambient: Vec3::from(ambient).extend(0.0),
        }
    }
}

/// The scene's sun for the fog: its first directional light, else its sky's extracted sun.
pub fn scene_sun(s: &Shared<'_>) -> Option<FogSun> {
    let sky_sun = s.sky.and_then(|k| k.sun_light());
    let light = s.scene.lights.iter().copied().find(|l| l.kind == LightKind::Directional).or(sky_sun)?;
    let towards = Vec3::from(light.direction?).normalize_or_zero();
    (towards != Vec3::ZERO).then(|| FogSun { towards, irradiance: Vec3::from(light.color) * light.intensity })
}

pub struct HeightFogPass {
    pipeline: Pipeline,
    sampler: vk::Sampler,
    uniforms: Ring,
    pub fog: HeightFog,
    pub sun: Option<FogSun>,
    ambient: [f32; 3],
}

impl HeightFogPass {
    /// The fog of `fog` over a scene colour of `hdr_format`.
    pub fn new(ctx: &Context, hdr_format: vk::Format, fog: HeightFog, sun: Option<FogSun>, ambient: [f32; 3]) -> Result<Self> {
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 1, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
        ];
        // dst·T + L_in: the shader's colour is L_in and its alpha T; the target's alpha stays.
        let blend = crate::context::onto_blend(vk::BlendFactor::SRC_ALPHA);
        let desc = GraphicsDesc {
            color_formats: &[hdr_format],
            slots: &slots,
            blend: Some(blend),
            ..GraphicsDesc::new(whiteout_spirv::get("height_fog/height_fog.vert")?, whiteout_spirv::get("height_fog/height_fog.frag")?)
        };
        let pipeline = ctx.graphics_pipeline("height_fog", &desc)?;
        let made = ctx.sampler(false).and_then(|sampler| {
            Ring::with_data(ctx, "height_fog_block", vk::BufferUsageFlags::UNIFORM_BUFFER, &[FogUniforms::default()]).map(|u| (sampler, u)).inspect_err(|_| ctx.release_sampler(sampler))
        });
        match made {
            Ok((sampler, uniforms)) => Ok(HeightFogPass { pipeline, sampler, uniforms, fog, sun, ambient }),
            Err(e) => {
                ctx.release_pipeline(&pipeline);
                Err(e)
            }
        }
    }

    /// Adds the `height_fog` pass onto `hdr`, reading the MSAA `depth` and the fog's block.
    pub fn add_pass(&self, g: &mut FrameGraph, block: &BufferHandle, depth: &ImageHandle, hdr: &mut ImageHandle) {
        let (pipeline, sampler, block_id, depth_id) = (self.pipeline, self.sampler, block.id(), depth.id());
        let mut pass = g.add_pass("height_fog", PassKind::Raster);
        pass.color_attachment(hdr, LoadOp::Load);
        pass.read_image(depth, Access::SampledRead(rendergraph::Stage::Fragment));
        pass.read_buffer(block, Access::UniformRead(rendergraph::Stage::Fragment));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::UniformBuffer { binding: 0, buffer: block_id }, Binding::Sampled { binding: 1, image: depth_id, sampler }]);
            ctx.draw(3, 1);
        });
    }

    /// The block this frame's pass reads, for `camera`.
    pub fn uniforms(&self, camera: &CameraState) -> FogUniforms {
        FogUniforms::new(&self.fog, self.sun, self.ambient, camera)
    }
}

impl Technique for HeightFogPass {
    fn name(&self) -> &'static str {
        "height_fog"
    }

    /// It fogs what the scene drew, before hair and particles blend on (registration order).
    fn slots(&self) -> Vec<SlotUse> {
        vec![SlotUse::new(Stage::AfterScene, Slot::Hdr, Use::Modify)]
    }

    fn add_passes(&self, stage: Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage != Stage::AfterScene {
            return;
        }
        let size = std::mem::size_of::<FogUniforms>() as u64;
        let block = seam::import_uniforms(g, &mut bb.binds, "height_fog_block", self.uniforms.buffer(bb.slot), size);
        let depth = bb.scene_depth.as_ref().expect("forward draws the scene depth");
        let hdr = bb.hdr.as_mut().expect("declared: Modify(Hdr)");
        self.add_pass(g, &block, depth, hdr);
    }

    fn prepare_frame(&mut self, _scene: &Scene, state: &FrameState) -> Result<()> {
        let u = self.uniforms(&state.camera);
        self.uniforms.write(state.slot, &[u])
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        let t = *self;
        ctx.release_pipeline(&t.pipeline);
        ctx.release_sampler(t.sampler);
        t.uniforms.destroy(ctx);
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a `[height_fog]` block.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(fog) = s.scene.block::<HeightFog>() else { return Ok(None) };
    Ok(Some(Box::new(HeightFogPass::new(ctx, s.hdr_format, *fog, scene_sun(s), s.scene.ambient)?)))
}
