//! `min_max_depth`: the particles (and hair cards) seen from the shadow light in one raster
//! pass into one RGBA16F target — R = front depth with MIN, G = 1 − back depth with MIN,
//! A = optical depth with ADD (separate colour and alpha blend ops of one attachment) — then a
//! separable blur (`min_max_blur_x`, `min_max_blur_y`) of `blur_radius` texels.
//!
//! Twins: [`min_max_f64`] rasterizes the same sprites for an orthographic (directional) light,
//! where the sprite's screen footprint is affine; [`blur_f64`] is the blur.
use crate::frame_state::FrameGraph;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, LoadOp, PassKind, Stage};

pub const MIN_MAX_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// What an empty texel holds: nothing in front (R = 1), nothing behind (G = 1 − 0), no density.
pub const EMPTY: [f32; 4] = [1.0, 1.0, 1.0, 0.0];

#[repr(C)]
#[derive(Clone, Copy)]
struct BlurPush {
    direction: [i32; 2],
    radius: i32,
    size: i32,
}

/// The particles a `min_max_depth` pass draws.
pub struct SpriteSource<'a> {
    pub state: &'a BufferHandle,
    pub count: u32,
    pub frame: crate::draw::Uniforms<'a>,
    pub emitters: vk::Buffer,
}

pub struct MinMaxDepth {
    pub size: u32,
    pub blur_radius: u32,
    raster: Pipeline,
    blur: Pipeline,
    sampler: vk::Sampler,
}

/// The descriptors of `particles/min_max.vert`: the frame block, the particle state and the
/// emitter table, all read by the vertex shader.
fn sprite_slots() -> [SlotDesc; 3] {
    let v = vk::ShaderStageFlags::VERTEX;
    [
        SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: v },
        SlotDesc { binding: 1, ty: vk::DescriptorType::STORAGE_BUFFER, stages: v },
        SlotDesc { binding: 3, ty: vk::DescriptorType::STORAGE_BUFFER, stages: v },
    ]
}

/// MIN on colour (Vulkan's MIN ignores the factors), ADD of ONE·src + ONE·dst on alpha.
pub fn min_max_blend() -> vk::PipelineColorBlendAttachmentState {
    vk::PipelineColorBlendAttachmentState::default()
        .blend_enable(true)
        .src_color_blend_factor(vk::BlendFactor::ONE)
        .dst_color_blend_factor(vk::BlendFactor::ONE)
        .color_blend_op(vk::BlendOp::MIN)
        .src_alpha_blend_factor(vk::BlendFactor::ONE)
        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
        .alpha_blend_op(vk::BlendOp::ADD)
        .color_write_mask(vk::ColorComponentFlags::RGBA)
}

impl MinMaxDepth {
    pub fn new(ctx: &Context, size: u32, blur_radius: u32) -> Result<Self> {
        let slots = sprite_slots();
        let desc = GraphicsDesc {
            color_formats: &[MIN_MAX_FORMAT],
            slots: &slots,
            blend: Some(min_max_blend()),
            ..GraphicsDesc::new(whiteout_spirv::get("particles/min_max.vert")?, whiteout_spirv::get("particles/min_max.frag")?)
        };
        let raster = ctx.graphics_pipeline("particles.min_max_depth", &desc)?;
        let c = vk::ShaderStageFlags::COMPUTE;
        let blur_slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: c },
            SlotDesc { binding: 1, ty: vk::DescriptorType::STORAGE_IMAGE, stages: c },
        ];
        let blur = ctx.compute_pipeline("particles.min_max_blur", whiteout_spirv::get("particles/min_max_blur.comp")?, &blur_slots, std::mem::size_of::<BlurPush>() as u32)?;
        Ok(MinMaxDepth { size, blur_radius, raster, blur, sampler: ctx.sampler(false)? })
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.raster);
        ctx.release_pipeline(&self.blur);
        ctx.release_sampler(self.sampler);
    }

    /// Adds the raster pass (and the blur when its radius is > 0) over the particles and/or the
    /// hair cards; `frame` and `emitters` are the host buffers of `gpu::ParticleBuffers`.
    pub fn add_passes(&self, g: &mut FrameGraph, state: &BufferHandle, count: u32, frame: vk::Buffer, emitters: vk::Buffer) -> ImageHandle {
        self.add_passes_with(g, Some(SpriteSource { state, count, frame: crate::draw::Uniforms::Host(frame), emitters }), None)
    }

    /// As [`MinMaxDepth::add_passes`], with sprites, hair cards, or both in the one pass.
    pub fn add_passes_with(&self, g: &mut FrameGraph, sprites: Option<SpriteSource<'_>>, cards: Option<&crate::seam::Cards>) -> ImageHandle {
        let desc = ImageDesc::new_2d(MIN_MAX_FORMAT, self.size, self.size);
        let mut target = g.create_image("min_max", desc.clone());
        let mut pass = g.add_pass("min_max_depth", PassKind::Raster);
        pass.color_attachment(&mut target, LoadOp::Clear(EMPTY));
        let sprite_job = sprites.map(|s| {
            pass.read_buffer(s.state, Access::StorageRead(Stage::Vertex));
            s.frame.declare(&mut pass);
            (s.state.id(), s.count, s.frame.binding(0), s.emitters)
        });
        let card_job = cards.map(|c| {
            pass.read_buffer(&c.vertices, Access::StorageRead(Stage::Vertex));
            let frame = crate::draw::Uniforms::Graph(&c.frame);
            frame.declare(&mut pass);
            (c.vertices.id(), c.vertex_count, frame.binding(0), c.pipeline, c.optical_depth)
        });
        let pipeline = self.raster;
        pass.record(move |ctx| {
            if let Some((state_id, count, frame, emitters)) = sprite_job {
                ctx.bind_pipeline(&pipeline);
                let b = [frame, Binding::StorageBuffer { binding: 1, buffer: state_id }, Binding::ExternalStorage { binding: 3, buffer: emitters }];
                ctx.push_bindings(&pipeline, &b);
                ctx.draw_instances(6, count, 0);
            }
            if let Some((verts, n, frame, card_pipeline, optical)) = card_job {
                ctx.bind_pipeline(&card_pipeline);
                ctx.push_bindings(&card_pipeline, &[frame, Binding::StorageBuffer { binding: 1, buffer: verts }]);
                ctx.push_constants(&card_pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &optical);
                ctx.draw(n, 1);
            }
        });
        if self.blur_radius == 0 {
            return target;
        }
        let mut x = g.create_image("min_max_blur_x", desc.clone());
        self.blur_pass(g, "min_max_blur_x", &target, &mut x, [1, 0]);
        let mut y = g.create_image("min_max_blurred", desc);
        self.blur_pass(g, "min_max_blur_y", &x, &mut y, [0, 1]);
        y
    }

    fn blur_pass(&self, g: &mut FrameGraph, name: &str, src: &ImageHandle, dst: &mut ImageHandle, direction: [i32; 2]) {
        let (pipeline, sampler, s, d) = (self.blur, self.sampler, src.id(), dst.id());
        let push = BlurPush { direction, radius: self.blur_radius as i32, size: self.size as i32 };
        let groups = self.size.div_ceil(8);
        let mut pass = g.add_pass(name, PassKind::Compute);
        pass.read_image(src, Access::SampledRead(Stage::Compute));
        pass.write_image(dst, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::Sampled { binding: 0, image: s, sampler }, Binding::StorageImage { binding: 1, image: d }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(groups, groups, 1);
        });
    }
}

/// One sprite as the twin sees it from an orthographic light: its centre in target texels,
/// its radius in texels and in linear depth, its linear depth, and its density-opacity
/// (opacity × density × the light's range).
#[derive(Clone, Copy, Debug)]
pub struct Sprite {
    pub centre_px: [f64; 2],
    pub radius_px: f64,
    pub depth: f64,
    pub radius_depth: f64,
    pub density: f64,
}

/// The f64 twin of `min_max_depth` for an orthographic light: every texel centre inside a
/// sprite's disk takes min(front), min(1 − back) and the sum of optical depths, as the blend
/// state does (MIN, MIN, ADD), from the EMPTY clear.
pub fn min_max_f64(sprites: &[Sprite], size: usize) -> Vec<[f64; 4]> {
    let mut out = vec![EMPTY.map(|v| v as f64); size * size];
    for s in sprites {
        let (x0, x1) = ((s.centre_px[0] - s.radius_px).floor().max(0.0) as usize, ((s.centre_px[0] + s.radius_px).ceil() as usize).min(size));
        let (y0, y1) = ((s.centre_px[1] - s.radius_px).floor().max(0.0) as usize, ((s.centre_px[1] + s.radius_px).ceil() as usize).min(size));
        for y in y0..y1 {
            for x in x0..x1 {
                let u = (x as f64 + 0.5 - s.centre_px[0]) / s.radius_px;
                let v = (y as f64 + 0.5 - s.centre_px[1]) / s.radius_px;
                let r2 = u * u + v * v;
                if r2 > 1.0 {
                    continue;
                }
                let o = (1.0 - r2).sqrt() * s.radius_depth;
                let t = &mut out[y * size + x];
                t[0] = t[0].min(s.depth - o);
                t[1] = t[1].min(1.0 - (s.depth + o));
                t[3] += s.density * 2.0 * o;
            }
        }
    }
    out
}

/// The f64 twin of one `min_max_blur` direction.
pub fn blur_f64(src: &[[f64; 4]], size: usize, radius: usize, horizontal: bool) -> Vec<[f64; 4]> {
    let r = radius as i64;
    (0..size * size)
        .map(|k| {
            let (x, y) = ((k % size) as i64, (k / size) as i64);
            let (mut depths, mut covered, mut optical) = ([0.0; 2], 0.0, 0.0);
            for d in -r..=r {
                let (qx, qy) = if horizontal { ((x + d).clamp(0, size as i64 - 1), y) } else { (x, (y + d).clamp(0, size as i64 - 1)) };
                let t = src[qy as usize * size + qx as usize];
                if t[0] < 1.0 {
                    depths[0] += t[0];
                    depths[1] += t[1];
                    covered += 1.0;
                }
                optical += t[3];
            }
            let rg = if covered > 0.0 { [depths[0] / covered, depths[1] / covered] } else { [1.0, 1.0] };
            [rg[0], rg[1], 1.0, optical / (2 * radius + 1) as f64]
        })
        .collect()
}

/// The yardstick of `min_max_depth`'s cost: the same sprites, from the same light, into a
/// plain D32 depth target with depth test and write and no fragment shader.
pub struct DepthOnlyReference {
    pipeline: Pipeline,
}

impl DepthOnlyReference {
    pub fn new(ctx: &Context) -> Result<Self> {
        let slots = sprite_slots();
        let desc = GraphicsDesc {
            depth_format: Some(crate::draw::DEPTH_FORMAT),
            slots: &slots,
            depth_test: true,
            depth_write: true,
            ..GraphicsDesc::new(whiteout_spirv::get("particles/min_max.vert")?, &[])
        };
        Ok(DepthOnlyReference { pipeline: ctx.graphics_pipeline("particles.depth_only_reference", &desc)? })
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
    }

    /// Adds `depth_only_reference` over the particles into `target` (a D32 image of the
    /// min/max target's size).
    pub fn add_pass(&self, g: &mut FrameGraph, state: &BufferHandle, count: u32, frame: vk::Buffer, emitters: vk::Buffer, target: &mut ImageHandle) {
        let (pipeline, state_id) = (self.pipeline, state.id());
        let mut pass = g.add_pass("depth_only_reference", PassKind::Raster);
        pass.depth_attachment(target, LoadOp::ClearDepth(1.0));
        pass.read_buffer(state, Access::StorageRead(Stage::Vertex));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            let b = [Binding::ExternalUniform { binding: 0, buffer: frame }, Binding::StorageBuffer { binding: 1, buffer: state_id }, Binding::ExternalStorage { binding: 3, buffer: emitters }];
            ctx.push_bindings(&pipeline, &b);
            ctx.draw_instances(6, count, 0);
        });
    }
}
