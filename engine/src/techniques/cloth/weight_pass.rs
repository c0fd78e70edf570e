//! `wrinkle_weight` on its own: the bind pose's 1 / A_bind, triangles and adjacency (built
//! once, on the CPU, by [`super::wrinkle`]), and the pipeline of its path.
#![deny(unsafe_code)]
use super::wrinkle;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::FrameGraph;
use crate::memory::Buffer;
use crate::scene::WrinklePath;
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, LoadOp, PassKind, Stage};

/// The accumulation image's format: (Σ r, count) in x, y. Float32 so that a vertex's sum of a
/// few dozen ratios carries only f32 rounding; it must blend for the geometry-shader path.
pub const ACCUM_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

pub struct WrinklePass {
    path: WrinklePath,
    pipeline: Pipeline,
    vertex_count: u32,
    index_count: u32,
    inv_area: Buffer,
    /// The triangles, as an index buffer (the geometry-shader path's draw, the garment's) and
    /// a storage buffer (the compute path's reads).
    indices: Buffer,
    offsets: Buffer,
    triangles: Buffer,
}

impl WrinklePass {
    /// `path` must be resolved (`gs` or `compute`; see [`super::resolve_path`]).
    pub fn new(ctx: &Context, path: WrinklePath, bind: &[[f32; 3]], indices: &[u32]) -> Result<Self> {
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let (offsets, triangles) = wrinkle::adjacency(bind.len(), indices);
        let inv_area = Buffer::with_data(ctx, "garment.inv_bind_area", storage, &wrinkle::inverse_bind_areas(bind, indices))?;
        let index_buffer = Buffer::with_data(ctx, "garment.triangles", storage | vk::BufferUsageFlags::INDEX_BUFFER, indices)?;
        let offsets = Buffer::with_data(ctx, "garment.adjacency_offsets", storage, &offsets)?;
        let triangles = Buffer::with_data(ctx, "garment.adjacency", storage, &triangles)?;
        let pipeline = pipeline(ctx, path)?;
        Ok(WrinklePass { path, pipeline, vertex_count: bind.len() as u32, index_count: indices.len() as u32, inv_area, indices: index_buffer, offsets, triangles })
    }

    pub fn path(&self) -> WrinklePath {
        self.path
    }

    /// The triangles as an index buffer, and how many indices.
    pub fn index_buffer(&self) -> (vk::Buffer, u32) {
        (self.indices.buffer, self.index_count)
    }

    /// Adds `wrinkle_weight` reading the deformed vertices `garment` (forward layout); returns
    /// the accumulation image: (Σ r, count) at texel (v mod WIDTH, v / WIDTH).
    pub fn add_pass(&self, g: &mut FrameGraph, garment: &BufferHandle) -> ImageHandle {
        let (w, h) = wrinkle::extent(self.vertex_count as usize);
        let mut accum = g.create_image("wrinkle_accum", ImageDesc::new_2d(ACCUM_FORMAT, w, h));
        let (pipeline, vertices, inv) = (self.pipeline, garment.id(), self.inv_area.buffer);
        let gs = self.path == WrinklePath::Gs;
        let mut pass = g.add_pass("wrinkle_weight", if gs { PassKind::Raster } else { PassKind::Compute });
        if gs {
            pass.color_attachment(&mut accum, LoadOp::Clear([0.0; 4]));
            pass.read_buffer(garment, Access::VertexBuffer);
            let (index_buffer, count) = (self.indices.buffer, self.index_count);
            pass.record(move |ctx| {
                ctx.bind_pipeline(&pipeline);
                ctx.push_bindings(&pipeline, &[Binding::ExternalStorage { binding: 0, buffer: inv }]);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::GEOMETRY | vk::ShaderStageFlags::FRAGMENT, &[w, h]);
                ctx.bind_graph_vertex_buffer(vertices);
                ctx.bind_index_buffer(index_buffer, vk::IndexType::UINT32);
                ctx.draw_indexed(count, 1);
            });
        } else {
            pass.write_image(&mut accum, Access::StorageWrite(Stage::Compute));
            pass.read_buffer(garment, Access::StorageRead(Stage::Compute));
            let (indices, offsets, triangles, count, image) = (self.indices.buffer, self.offsets.buffer, self.triangles.buffer, self.vertex_count, accum.id());
            pass.record(move |ctx| {
                ctx.bind_pipeline(&pipeline);
                let e = |binding, buffer| Binding::ExternalStorage { binding, buffer };
                ctx.push_bindings(&pipeline, &[e(0, inv), Binding::StorageBuffer { binding: 1, buffer: vertices }, e(2, indices), e(3, offsets), e(4, triangles), Binding::StorageImage { binding: 5, image }]);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &count);
                ctx.dispatch(count.div_ceil(64), 1, 1);
            });
        }
        accum
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
        for b in [self.inv_area, self.indices, self.offsets, self.triangles] {
            b.destroy(ctx);
        }
    }
}

pub(super) fn storage_slot(binding: u32, stages: vk::ShaderStageFlags) -> SlotDesc {
    SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages }
}

/// The pipeline of `path`: vertex, geometry and fragment shaders blending additively into the
/// accumulation, or the compute shader.
fn pipeline(ctx: &Context, path: WrinklePath) -> Result<Pipeline> {
    if path != WrinklePath::Gs {
        let c = vk::ShaderStageFlags::COMPUTE;
        let mut slots: Vec<SlotDesc> = (0..5).map(|b| storage_slot(b, c)).collect();
        slots.push(SlotDesc { binding: 5, ty: vk::DescriptorType::STORAGE_IMAGE, stages: c });
        return ctx.compute_pipeline("wrinkle_weight.compute", whiteout_spirv::get("cloth/wrinkle.comp")?, &slots, 4);
    }
    let formats = [ACCUM_FORMAT];
    let add = crate::context::additive_blend(vk::ColorComponentFlags::RGBA);
    let attributes = [(0, vk::Format::R32G32B32_SFLOAT, 0)];
    let slots = [storage_slot(0, vk::ShaderStageFlags::GEOMETRY)];
    let desc = GraphicsDesc {
        geom: whiteout_spirv::get("cloth/wrinkle.geom")?,
        color_formats: &formats,
        vertex_stride: crate::mesh::VERTEX_STRIDE,
        attributes: &attributes,
        slots: &slots,
        push_constant_bytes: 8,
        blend: Some(add),
        ..GraphicsDesc::new(whiteout_spirv::get("cloth/wrinkle.vert")?, whiteout_spirv::get("cloth/wrinkle.frag")?)
    };
    ctx.graphics_pipeline("wrinkle_weight.gs", &desc)
}
