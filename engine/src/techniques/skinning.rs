//! `skinning`: glTF skinned meshes moved by their animation in a compute pass whose output
//! buffer the raster passes read as vertices (the graph plans the storage-write →
//! vertex-input barrier). The joint matrices are sampled on the host each frame.
use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::Result;
pub use crate::geometry::{SkinVertex, SkinnedMesh};
use ash::vk;
use crate::seam::{self, Blackboard, Shared, Technique};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, PassKind, Stage};

/// The f64 CPU twin of this pass (linear-blend skinning of one primitive), which the tests
/// compare it with. It lives with the glTF loader, which also uses it.
pub use crate::assets::skin_positions_f64;

/// Bytes of one skinned output vertex: the forward pass's `Vertex` (light-map UVs zero).
pub const SKINNED_STRIDE: u64 = crate::mesh::VERTEX_STRIDE as u64;

pub struct Skinning {
    pipeline: Pipeline,
}

impl Skinning {
    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
    }

    pub fn new(ctx: &Context) -> Result<Self> {
        let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
        let pipeline = ctx.compute_pipeline("skinning", whiteout_spirv::get("skinning/skin.comp")?, &[slot(0), slot(1), slot(2)], 4)?;
        Ok(Skinning { pipeline })
    }

    /// Adds the `skinning` pass for in-flight slot `slot` (the joint matrices it reads);
    /// returns one vertex buffer per mesh, in order.
    pub fn add_pass(&self, g: &mut FrameGraph, meshes: &[SkinnedMesh], slot: usize) -> Vec<BufferHandle> {
        let mut outputs: Vec<BufferHandle> = meshes
            .iter()
            .map(|m| g.create_buffer(&format!("skinned_{}", m.name), BufferDesc { size: m.vertices.len() as u64 * SKINNED_STRIDE, usage: vk::BufferUsageFlags::empty() }))
            .collect();
        let jobs: Vec<(vk::Buffer, vk::Buffer, rendergraph::ResourceId, u32)> = meshes
            .iter()
            .zip(&outputs)
            .map(|(m, o)| (m.source_buffer(), m.joints_buffer(slot), o.id(), m.vertices.len() as u32))
            .collect();
        let pipeline = self.pipeline;
        let mut pass = g.add_pass("skinning", PassKind::Compute);
        for o in &mut outputs {
            pass.write_buffer(o, Access::StorageWrite(Stage::Compute));
        }
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            for &(source, joints, out, count) in &jobs {
                ctx.push_bindings(
                    &pipeline,
                    &[
                        Binding::ExternalStorage { binding: 0, buffer: source },
                        Binding::ExternalStorage { binding: 1, buffer: joints },
                        Binding::StorageBuffer { binding: 2, buffer: out },
                    ],
                );
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &count);
                ctx.dispatch(count.div_ceil(64), 1, 1);
            }
        });
        outputs
    }
}

/// Skinning as a technique: at [`seam::Stage::Simulate`] it moves every skinned mesh and leaves the
/// vertices in `skinned`.
impl Technique for Skinning {
    fn name(&self) -> &'static str {
        "skinning"
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::Simulate {
            // Before any morph outputs `morph` left (it runs first): skinned meshes come first.
            let outputs = self.add_pass(g, &bb.geometry.skinned, bb.slot);
            bb.deformed.splice(0..0, outputs);
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        Skinning::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has skinned meshes.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    if s.geometry.skinned.is_empty() {
        return Ok(None);
    }
    Ok(Some(Box::new(Skinning::new(ctx)?)))
}
