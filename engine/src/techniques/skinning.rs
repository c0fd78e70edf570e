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

// The pass's f64 twin is the tests' own node-tree evaluation (`engine/tests/support/gltf_tree.rs`:
// the raw accessors, its own keyframe sampler and joint matrices), not the loader's
// `assets::skin_positions_f64`, which builds on the same joint matrices this pass uploads.

/// Bytes of one skinned output vertex: the forward pass's `Vertex` (light-map UVs zero).
pub const SKINNED_STRIDE: u64 = crate::mesh::VERTEX_STRIDE as u64;

pub struct Skinning {
    pipeline: Pipeline,
    /// The variant that reads a morph pass's output for position and normal (`MORPHED`),
    /// when the scene has skinned meshes with morph targets.
    morphed: Option<Pipeline>,
}

impl Skinning {
    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
        if let Some(m) = &self.morphed {
            ctx.release_pipeline(m);
        }
    }

    pub fn new(ctx: &Context, morphed: bool) -> Result<Self> {
        let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
        let pipeline = ctx.compute_pipeline("skinning", whiteout_spirv::get("skinning/skin.comp")?, &[slot(0), slot(1), slot(2)], 4)?;
        let morphed = if morphed {
            let words = ctx.compile_shader("skinning/skin.comp", &[("MORPHED", "1")]);
            match words.and_then(|w| ctx.compute_pipeline("skinning.morphed", &w, &[slot(0), slot(1), slot(2), slot(3)], 4)) {
                Ok(p) => Some(p),
                Err(e) => {
                    ctx.release_pipeline(&pipeline);
                    return Err(e);
                }
            }
        } else {
            None
        };
        Ok(Skinning { pipeline, morphed })
    }

    /// Adds the `skinning` pass for in-flight slot `slot` (the joint matrices it reads);
    /// returns one vertex buffer per mesh, in order.
    pub fn add_pass(&self, g: &mut FrameGraph, meshes: &[SkinnedMesh], slot: usize) -> Vec<BufferHandle> {
        self.add_pass_morphed(g, meshes, slot, &[])
    }

    /// As [`Self::add_pass`], the meshes listed in `morphed` (mesh index, the morph pass's
    /// output for it) skinned from their morphed bind pose.
    pub fn add_pass_morphed(&self, g: &mut FrameGraph, meshes: &[SkinnedMesh], slot: usize, morphed: &[(usize, BufferHandle)]) -> Vec<BufferHandle> {
        let mut outputs: Vec<BufferHandle> = meshes
            .iter()
            .map(|m| g.create_buffer(&format!("skinned_{}", m.name), BufferDesc { size: m.vertices.len() as u64 * SKINNED_STRIDE, usage: vk::BufferUsageFlags::empty() }))
            .collect();
        type Job = (vk::Buffer, vk::Buffer, rendergraph::ResourceId, u32, Option<rendergraph::ResourceId>);
        let jobs: Vec<Job> = meshes
            .iter()
            .zip(&outputs)
            .enumerate()
            .map(|(k, (m, o))| (m.source_buffer(), m.joints_buffer(slot), o.id(), m.vertices.len() as u32, morphed.iter().find(|(j, _)| *j == k).map(|(_, b)| b.id())))
            .collect();
        let (pipeline, morphed_pipeline) = (self.pipeline, self.morphed);
        let mut pass = g.add_pass("skinning", PassKind::Compute);
        for o in &mut outputs {
            pass.write_buffer(o, Access::StorageWrite(Stage::Compute));
        }
        for (_, b) in morphed {
            pass.read_buffer(b, Access::StorageRead(Stage::Compute));
        }
        pass.record(move |ctx| {
            for &(source, joints, out, count, morph) in &jobs {
                let b = [
                    Binding::ExternalStorage { binding: 0, buffer: source },
                    Binding::ExternalStorage { binding: 1, buffer: joints },
                    Binding::StorageBuffer { binding: 2, buffer: out },
                    Binding::StorageBuffer { binding: 3, buffer: morph.unwrap_or(out) },
                ];
                let (p, n) = match (morph, &morphed_pipeline) {
                    (Some(_), Some(mp)) => (mp, 4),
                    _ => (&pipeline, 3),
                };
                ctx.bind_pipeline(p);
                ctx.push_bindings(p, &b[..n]);
                ctx.push_constants(p, vk::ShaderStageFlags::COMPUTE, &count);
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

    /// It reads the morphed skins `morph` blends (when the scene has any) instead of the bind
    /// pose.
    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        vec![SlotUse::new(Stage::Simulate, Slot::Morphed, Use::ReadIfAny), SlotUse::new(Stage::Simulate, Slot::Skinned, Use::Write)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::Simulate {
            let skins = bb.morphed.as_ref().map_or(&[][..], |m| &m.skins[..]);
            let outputs = self.add_pass_morphed(g, &bb.geometry.skinned, bb.slot, skins);
            bb.skinned = Some(outputs);
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        Skinning::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has skinned meshes.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    Ok(build(ctx, s)?.map(|t| Box::new(t) as Box<dyn Technique>))
}

/// [`make`]'s technique as itself (tests and tools that drive its passes alone).
pub fn build(ctx: &Context, s: &Shared<'_>) -> Result<Option<Skinning>> {
    if s.geometry.skinned.is_empty() {
        return Ok(None);
    }
    let morphed = s.geometry.morphs.iter().any(|m| m.skinned.is_some());
    Ok(Some(Skinning::new(ctx, morphed)?))
}
