//! The `sky` pass: the scene's HDR sky behind everything, drawn into the MSAA colour target
//! before `forward`. As in the seed, the sun is found in the sky, painted down to the
//! surrounding level in the texture that is drawn, and added back as a directional light
//! (`crate::lighting::extract_sun`). A scene without a sky has no sky pass.
use crate::assets::load_exr_rgb;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::lighting::{extract_sun, EquirectImage, SunExtraction, SunSettings};
use crate::memory::Image;
use crate::scene::{Light, LightKind, Sky};
use crate::scenes::forward::{HDR_FORMAT, SAMPLES};
use ash::vk;
use glam::Vec4;
use rendergraph::executor::Binding;
use rendergraph::{Access, Graph, ImageDesc, ImageHandle, ImageImport, LoadOp, PassKind, ResourceId, Stage};

/// Float16: linear filtering of it is required of every device (R32G32B32A32 filtering is
/// optional), and the sky fits once its sun is painted out; larger values are clamped.
pub const SKY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Push constants of `sky/sky.frag` (the camera comes from the Frame block).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
struct SkyPush {
    scale: Vec4,
}

pub struct SkyPass {
    pipeline: Pipeline,
    sampler: vk::Sampler,
    pub texture: Image,
    pub sun: Option<SunExtraction>,
    intensity: f32,
}

impl SkyPass {
    pub fn new(ctx: &Context, sky: &Sky) -> Result<Self> {
        let rgb = load_exr_rgb(&sky.exr).map_err(|e| EngineError::Io { path: sky.exr.display().to_string(), reason: e.to_string() })?;
        let mut img = EquirectImage { width: rgb.width, height: rgb.height, data: rgb.data };
        let mut sun = None;
        if sky.extract_sun {
            let settings = SunSettings { threshold_k: sky.sun_threshold, ..SunSettings::default() };
            if let Some((painted, s)) = extract_sun(&img, &settings) {
                img = painted;
                sun = Some(s);
            }
        }
        // NaN never reaches the screen: the texture holds only finite float16 values.
        let clean = |x: f32| half::f16::from_f32(if x.is_finite() { x.clamp(0.0, 65504.0) } else { 0.0 });
        let texels: Vec<[half::f16; 4]> = img.data.iter().map(|p| [clean(p[0]), clean(p[1]), clean(p[2]), half::f16::ONE]).collect();
        let desc = ImageDesc::new_2d(SKY_FORMAT, img.width as u32, img.height as u32);
        // Named as the graph imports it, so captures show one name.
        let texture = Image::upload(ctx, "sky_texture", &desc, &texels)?;
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX },
            SlotDesc { binding: 1, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
        ];
        let gd = GraphicsDesc {
            color_formats: &[HDR_FORMAT],
            samples: SAMPLES,
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<SkyPush>() as u32,
            ..GraphicsDesc::new(whiteout_spirv::get("sky/sky.vert")?, whiteout_spirv::get("sky/sky.frag")?)
        };
        let pipeline = ctx.graphics_pipeline("sky", &gd)?;
        Ok(SkyPass { pipeline, sampler: ctx.equirect_sampler()?, texture, sun, intensity: sky.intensity })
    }

    /// The extracted sun as a directional light: its irradiance at normal incidence, towards
    /// the sun, scaled like the sky.
    pub fn sun_light(&self) -> Option<Light> {
        self.sun.as_ref().map(|s| Light {
            kind: LightKind::Directional,
            color: s.irradiance.map(|e| e as f32 * self.intensity),
            intensity: 1.0,
            direction: Some(s.direction.map(|d| d as f32)),
            position: None,
            spot_inner_deg: 0.0,
            spot_outer_deg: 0.0,
        })
    }

    /// Adds the sky texture (imported, read-only) and the `sky` pass clearing and filling
    /// `msaa`. Returns the texture's id, which the renderer binds once.
    pub fn add_pass(&self, g: &mut Graph, msaa: &mut ImageHandle, frame: vk::Buffer) -> ResourceId {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        let texture = g.import_image("sky_texture", self.texture.desc.clone(), import);
        let (pipeline, sampler, tex, scale) = (self.pipeline, self.sampler, texture.id(), Vec4::splat(self.intensity));
        let mut pass = g.add_pass("sky", PassKind::Raster);
        pass.read_image(&texture, Access::SampledRead(Stage::Fragment));
        pass.color_attachment(msaa, LoadOp::Clear([0.0, 0.0, 0.0, 1.0]));
        pass.record(move |ctx| {
            let push = SkyPush { scale };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::ExternalUniform { binding: 0, buffer: frame }, Binding::Sampled { binding: 1, image: tex, sampler }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.draw(3, 1);
        });
        tex
    }

    pub fn destroy(self, ctx: &Context) {
        self.texture.destroy(ctx);
        ctx.release_pipeline(&self.pipeline);
        ctx.release_sampler(self.sampler);
    }
}
