//! The `particles_keys` and `particles` passes: sort entries by camera distance, and the
//! particles drawn back to front onto the scene colour (after `forward`), self-shadowed, lit
//! by HG scattering of the shadow light and the frame's SH, soft where they meet the scene.
use crate::frame_state::FrameGraph;
use super::gpu::ParticleBuffers;
use super::sort::{capacity_for, BitonicSort};
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::scene::{Particles, ShadowLookup};
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, ImageHandle, LoadOp, PassKind, Stage};

/// Where the particles' SH ambient comes from.
#[derive(Clone, Copy)]
pub enum ShSource<'a> {
    /// The frame's `sh_project` output (a PRT scene), and its coefficient count.
    Graph(&'a BufferHandle, u32),
    /// A host buffer (the scene's constant ambient as c0).
    External(vk::Buffer, u32),
}

/// What the `particles` pass reads besides its own buffers.
pub struct DrawInputs<'a> {
    pub state: &'a BufferHandle,
    pub min_max: &'a ImageHandle,
    pub shadow_map: &'a ImageHandle,
    /// The forward pass's MSAA depth (soft particles read sample 0).
    pub scene_depth: &'a ImageHandle,
    pub sh: ShSource<'a>,
    /// Draw the shadow term alone (the hair-shadow debug view).
    pub shadow_view: bool,
    /// The frame block.
    pub frame: crate::draw::Uniforms<'a>,
}

pub struct ParticleDraw {
    keys: Pipeline,
    draw: Pipeline,
    sort: BitonicSort,
    lookup: ShadowLookup,
    shadow_sampler: vk::Sampler,
    sampler: vk::Sampler,
    /// Nearest: the scene depth (D32 has no linear filtering everywhere).
    nearest: vk::Sampler,
    pub count: u32,
    pub capacity: u32,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct DrawPush {
    view: [f32; 4],
}

/// Premultiplied "over", for back-to-front order.
fn over() -> vk::PipelineColorBlendAttachmentState {
    crate::context::onto_blend(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
}

impl ParticleDraw {
    pub fn new(ctx: &Context, p: &Particles, hdr_format: vk::Format) -> Result<Self> {
        let (v, f, c) = (vk::ShaderStageFlags::VERTEX, vk::ShaderStageFlags::FRAGMENT, vk::ShaderStageFlags::COMPUTE);
        let (uniform, storage, sampled) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::STORAGE_BUFFER, vk::DescriptorType::COMBINED_IMAGE_SAMPLER);
        let s = |binding, ty, stages| SlotDesc { binding, ty, stages };
        let key_slots = [s(0, uniform, c), s(1, storage, c), s(2, storage, c)];
        let keys = ctx.compute_pipeline("particles.keys", whiteout_spirv::get("particles/keys.comp")?, &key_slots, 4)?;
        let per_pixel = p.shadow_lookup == ShadowLookup::Pixel;
        let shadow_stage = if per_pixel { f } else { v };
        let slots = [
            s(0, uniform, v | f),
            s(1, storage, v),
            s(2, storage, v),
            s(3, storage, v),
            s(4, storage, v),
            s(5, sampled, shadow_stage),
            s(6, sampled, f),
            s(7, sampled, f),
        ];
        let defines: &[(&str, &str)] = if per_pixel { &[("SHADOW_PER_PIXEL", "1")] } else { &[] };
        let vert = ctx.compile_shader("particles/draw.vert", defines)?;
        let frag = ctx.compile_shader("particles/draw.frag", defines)?;
        let desc = GraphicsDesc {
            color_formats: &[hdr_format],
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<DrawPush>() as u32,
            blend: Some(over()),
            ..GraphicsDesc::new(&vert, &frag)
        };
        let draw = ctx.graphics_pipeline("particles.draw", &desc)?;
        let count = p.total();
        Ok(ParticleDraw {
            keys,
            draw,
            sort: BitonicSort::new(ctx)?,
            lookup: p.shadow_lookup,
            shadow_sampler: ctx.shadow_sampler()?,
            sampler: ctx.sampler(true)?,
            nearest: ctx.sampler(false)?,
            count,
            capacity: capacity_for(count),
        })
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.keys);
        ctx.release_pipeline(&self.draw);
        self.sort.destroy(ctx);
        ctx.release_sampler(self.shadow_sampler);
        ctx.release_sampler(self.sampler);
        ctx.release_sampler(self.nearest);
    }

    /// Adds `particles_keys`, `particles_sort` and `particles` (onto `hdr`, loaded).
    pub fn add_passes(&self, g: &mut FrameGraph, buffers: &ParticleBuffers, inputs: DrawInputs<'_>, hdr: &mut ImageHandle) {
        let mut entries = g.create_buffer("particle_order", BufferDesc { size: self.capacity as u64 * 8, usage: vk::BufferUsageFlags::empty() });
        let (keys, frame, state, ent, capacity) = (self.keys, inputs.frame.binding(0), inputs.state.id(), entries.id(), self.capacity);
        let mut pass = g.add_pass("particles_keys", PassKind::Compute);
        pass.read_buffer(inputs.state, Access::StorageRead(Stage::Compute));
        if let crate::draw::Uniforms::Graph(h) = inputs.frame {
            pass.read_buffer(h, Access::UniformRead(Stage::Compute));
        }
        pass.write_buffer(&mut entries, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&keys);
            ctx.push_bindings(&keys, &[frame, Binding::StorageBuffer { binding: 1, buffer: state }, Binding::StorageBuffer { binding: 2, buffer: ent }]);
            ctx.push_constants(&keys, vk::ShaderStageFlags::COMPUTE, &capacity);
            ctx.dispatch(capacity.div_ceil(64), 1, 1);
        });
        self.sort.add_pass(g, "particles_sort", &mut entries, self.capacity);
        self.add_draw(g, buffers, &inputs, &entries, hdr);
    }

    fn add_draw(&self, g: &mut FrameGraph, buffers: &ParticleBuffers, inputs: &DrawInputs<'_>, entries: &BufferHandle, hdr: &mut ImageHandle) {
        let shadow_stage = if self.lookup == ShadowLookup::Pixel { Stage::Fragment } else { Stage::Vertex };
        let mut pass = g.add_pass("particles", PassKind::Raster);
        pass.color_attachment(hdr, LoadOp::Load);
        pass.read_buffer(inputs.state, Access::StorageRead(Stage::Vertex));
        pass.read_buffer(entries, Access::StorageRead(Stage::Vertex));
        pass.read_image(inputs.shadow_map, Access::SampledRead(shadow_stage));
        pass.read_image(inputs.min_max, Access::SampledRead(Stage::Fragment));
        pass.read_image(inputs.scene_depth, Access::SampledRead(Stage::Fragment));
        inputs.frame.declare(&mut pass);
        let sh = match inputs.sh {
            ShSource::Graph(b, _) => {
                pass.read_buffer(b, Access::StorageRead(Stage::Vertex));
                Binding::StorageBuffer { binding: 4, buffer: b.id() }
            }
            ShSource::External(b, _) => Binding::ExternalStorage { binding: 4, buffer: b },
        };
        let bindings = [
            inputs.frame.binding(0),
            Binding::StorageBuffer { binding: 1, buffer: inputs.state.id() },
            Binding::StorageBuffer { binding: 2, buffer: entries.id() },
            Binding::ExternalStorage { binding: 3, buffer: buffers.emitters.buffer },
            sh,
            Binding::Sampled { binding: 5, image: inputs.shadow_map.id(), sampler: self.shadow_sampler },
            Binding::Sampled { binding: 6, image: inputs.min_max.id(), sampler: self.sampler },
            Binding::Sampled { binding: 7, image: inputs.scene_depth.id(), sampler: self.nearest },
        ];
        let (pipeline, count) = (self.draw, self.count);
        let push = DrawPush { view: [inputs.shadow_view as u32 as f32, 0.0, 0.0, 0.0] };
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &bindings);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.draw_instances(6, count, 0);
        });
    }
}
