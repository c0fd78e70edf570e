//! The `sky` pass: the scene's HDR sky behind everything, drawn into the MSAA colour target
//! before `forward`. As in the seed, the sun is found in the sky, painted down to the
//! surrounding level in the texture that is drawn, and added back as a directional light
//! (`crate::lighting::extract_sun`). A scene without a sky has no sky pass.
use crate::frame_state::FrameGraph;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::lighting::SunExtraction;
use crate::sky_light::SkyLight;
use crate::memory::Image;
use crate::draw::SAMPLES;
use crate::seam::{self, Blackboard, Bound, Shared, SkyTexture, Technique};
use ash::vk;
use glam::Vec4;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, ImageImport, LoadOp, PassKind, ResourceId, Stage};

pub mod twin;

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
    /// The sky for a scene whose colour target has the format of `scene_colour`.
    pub fn new(ctx: &Context, light: &SkyLight, scene_colour: crate::scene::SceneColour) -> Result<Self> {
        let (img, sun) = (&light.image, light.sun.clone());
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
            color_formats: &[crate::color::format(scene_colour)],
            samples: SAMPLES,
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<SkyPush>() as u32,
            ..GraphicsDesc::new(whiteout_spirv::get("sky/sky.vert")?, whiteout_spirv::get("sky/sky.frag")?)
        };
        let pipeline = ctx.graphics_pipeline("sky", &gd)?;
        Ok(SkyPass { pipeline, sampler: ctx.equirect_sampler()?, texture, sun, intensity: light.intensity })
    }

    /// Imports the sky texture and adds the `sky` pass over it into `msaa`, cleared first (the
    /// sky drawn alone, for its tests); returns the texture's id.
    pub fn add_pass(&self, g: &mut FrameGraph, msaa: &mut ImageHandle, frame: &BufferHandle) -> ResourceId {
        let texture = self.import(g);
        self.add_pass_with(g, &texture, (msaa, LoadOp::Clear([0.0, 0.0, 0.0, 1.0])), frame);
        texture.id()
    }

    /// Imports the sky texture (read-only), for passes that read it besides `sky` (the cube
    /// capture). The renderer binds it once.
    pub fn import(&self, g: &mut FrameGraph) -> ImageHandle {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        g.import_image("sky_texture", self.texture.desc.clone(), import)
    }

    /// The sky's radiance scale.
    pub fn intensity(&self) -> f32 {
        self.intensity
    }

    /// Adds the `sky` pass over an imported texture (see [`SkyPass::import`]).
    pub fn add_pass_with(&self, g: &mut FrameGraph, texture: &ImageHandle, (msaa, load): (&mut ImageHandle, LoadOp), frame: &BufferHandle) {
        let (pipeline, sampler, tex, scale) = (self.pipeline, self.sampler, texture.id(), Vec4::splat(self.intensity));
        let mut pass = g.add_pass("sky", PassKind::Raster);
        pass.read_image(texture, Access::SampledRead(Stage::Fragment));
        pass.read_buffer(frame, Access::UniformRead(Stage::Vertex));
        let frame = frame.id();
        pass.color_attachment(msaa, load);
        pass.record(move |ctx| {
            let push = SkyPush { scale };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::UniformBuffer { binding: 0, buffer: frame }, Binding::Sampled { binding: 1, image: tex, sampler }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.draw(3, 1);
        });
    }

    pub fn destroy(self, ctx: &Context) {
        self.texture.destroy(ctx);
        ctx.release_pipeline(&self.pipeline);
        ctx.release_sampler(self.sampler);
    }
}

/// The sky as a technique: its texture is imported for the passes that see the sky
/// ([`seam::Stage::LightViews`]), and drawn first into the scene colour ([`seam::Stage::SceneColour`]).
impl Technique for SkyPass {
    fn name(&self) -> &'static str {
        "sky"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        vec![SlotUse::new(Stage::LightViews, Slot::Sky, Use::Write), SlotUse::new(Stage::SceneColour, Slot::Sky, Use::Read)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        match stage {
            seam::Stage::LightViews => {
                let image = self.import(g);
                bb.binds.push((image.id(), Bound::Image { image: self.texture.image, view: self.texture.view }));
                bb.sky = Some(SkyTexture { image, intensity: self.intensity });
            }
            seam::Stage::SceneColour => {
                let sky = bb.sky.as_ref().expect("declared: Read(Sky)");
                self.add_pass_with(g, &sky.image, bb.targets.colour("sky"), &bb.frame_constants);
            }
            _ => {}
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        SkyPass::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: a sky exactly when the scene has one.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(light) = s.sky else { return Ok(None) };
    Ok(Some(Box::new(SkyPass::new(ctx, light, s.scene.scene_colour)?)))
}
