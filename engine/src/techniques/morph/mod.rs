//! `morph`: morph targets blended in compute before skinning ("more than 128 simultaneous
//! facial-animation morph targets", against 4 in earlier demos). Each frame the host evaluates
//! the weights (a glTF weight channel, or the face rig's performance), lists per block of 64
//! vertices the chunks of the targets whose |weight| is above `[morph] skip_below`, and the
//! `morph` pass adds their position, normal and tangent deltas to the base vertices, writing
//! the forward vertex layout into a transient that the draws read (`Blackboard::deformed`) and
//! the tangents beside it. A target with weight 0 costs nothing: no chunk of it is visited
//! (`morph_visits`, read back, counts the chunks the pass visited).
//!
//! Storage, masks and the active list: [`sparse`]. The f64 twin: [`twin`]. The face rig:
//! [`face`].
#![deny(unsafe_code)]
/// The procedural face rig lives with the geometry that loads it.
pub use crate::geometry::face;
pub mod block;
pub mod sparse;
pub mod twin;

use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::{FrameGraph, FrameState};
use crate::geometry::morph::{MorphMesh, WeightSource};
use crate::memory::{Buffer, Ring};
use crate::scene::Scene;
pub use block::{MorphBlock, StorageKind};
use crate::seam::{self, Blackboard, Bound, Shared, Technique};
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, PassKind, Stage};
pub use sparse::{is_active, Packed, Storage, BLOCK};

/// Bytes of one output vertex (the forward pass's `Vertex`) and one tangent: an output buffer
/// holds n vertices, then n tangents (xyz, w the handedness).
pub const VERTEX_BYTES: u64 = crate::mesh::VERTEX_STRIDE as u64;
pub const TANGENT_BYTES: u64 = 16;

/// One mesh's GPU data and per-frame scratch.
struct MeshGpu {
    name: String,
    vertex_count: u32,
    target_count: usize,
    packed: Packed,
    weights: WeightSource,
    base: Buffer,
    base_tangents: Buffer,
    chunks: Buffer,
    deltas: Buffer,
    /// The per-frame active list (host written), one copy per frame in flight.
    active: Ring,
    /// Chunks visited (one u32), zeroed by `morph_clear`, counted by the pass, read back.
    visits: Ring,
    /// Reused every frame (no allocation once warm).
    scratch_weights: Vec<f32>,
    scratch_f64: Vec<f64>,
    scratch_active: Vec<u32>,
}

/// What the last prepared frame blends, per mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Targets whose |weight| is above the skip threshold (the targets blended).
    pub active_targets: u32,
    /// Chunks the active list holds (the work the pass does).
    pub active_chunks: u32,
}

pub struct Morph {
    pipeline: Pipeline,
    meshes: Vec<MeshGpu>,
    /// Per mesh, the skinned mesh whose bind pose it morphs (its output goes to skinning).
    skinned: Vec<Option<usize>>,
    skip: f32,
    counts: Vec<FrameCounts>,
}

impl Morph {
    /// Uploads every morph mesh's base vertices and packed targets.
    pub fn new(ctx: &Context, meshes: &[MorphMesh], skip: f32, storage: Storage) -> Result<Self> {
        let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
        let slots: Vec<SlotDesc> = (0..7).map(slot).collect();
        let pipeline = ctx.compute_pipeline("morph", whiteout_spirv::get("morph/blend.comp")?, &slots, 4)?;
        let mut m = Morph { pipeline, meshes: Vec::new(), skinned: meshes.iter().map(|m| m.skinned).collect(), skip, counts: vec![FrameCounts::default(); meshes.len()] };
        for mesh in meshes {
            match upload(ctx, mesh, storage) {
                Ok(g) => m.meshes.push(g),
                Err(e) => {
                    m.destroy(ctx);
                    return Err(e);
                }
            }
        }
        Ok(m)
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
        for g in self.meshes {
            for b in [g.base, g.base_tangents, g.chunks, g.deltas] {
                b.destroy(ctx);
            }
            g.active.destroy(ctx);
            g.visits.destroy(ctx);
        }
    }

    /// Evaluates every mesh's weights at time `t` and writes slot `slot`'s active lists. Call
    /// after that slot's previous frame finished.
    pub fn prepare(&mut self, t: f64, slot: usize) -> Result<()> {
        for k in 0..self.meshes.len() {
            let g = &mut self.meshes[k];
            g.weights.weights_into(t, &mut g.scratch_weights, &mut g.scratch_f64);
            self.write_frame(k, slot)?;
        }
        Ok(())
    }

    /// Sets mesh `k`'s weights for slot `slot` directly (tests and benches), in place of its
    /// animation; missing weights are 0.
    pub fn set_weights(&mut self, k: usize, weights: &[f32], slot: usize) -> Result<()> {
        let g = &mut self.meshes[k];
        g.scratch_weights.clear();
        g.scratch_weights.extend_from_slice(weights);
        self.write_frame(k, slot)
    }

    /// Writes mesh `k`'s active list for its current weights into slot `slot`.
    fn write_frame(&mut self, k: usize, slot: usize) -> Result<()> {
        let g = &mut self.meshes[k];
        g.scratch_weights.resize(g.target_count, 0.0);
        self.counts[k] = FrameCounts {
            active_targets: g.scratch_weights.iter().filter(|&&w| is_active(w, self.skip)).count() as u32,
            active_chunks: g.packed.active_into(&g.scratch_weights, self.skip, &mut g.scratch_active),
        };
        g.active.write(slot, &g.scratch_active)
    }

    /// Mesh `k`'s packed targets (what the pass reads).
    pub fn packed(&self, k: usize) -> &Packed {
        &self.meshes[k].packed
    }

    /// The weights the last [`Self::prepare`] evaluated for mesh `k`.
    pub fn weights(&self, k: usize) -> &[f32] {
        &self.meshes[k].scratch_weights
    }

    /// Per mesh, what the last prepared frame blends.
    pub fn counts(&self) -> &[FrameCounts] {
        &self.counts
    }

    /// Per mesh, the chunks the pass of slot `slot` visited (read back after its fence).
    pub fn visited(&self, slot: usize) -> Result<Vec<u32>> {
        self.meshes.iter().map(|g| g.visits.read_u32(slot).map(|v| v[0])).collect()
    }

    /// Adds the `morph` pass for slot `slot`: one output buffer per mesh, in order (its
    /// vertices, then its tangents); binds its imports through `binds`.
    pub fn add_pass(&self, g: &mut FrameGraph, binds: &mut Vec<(rendergraph::ResourceId, Bound)>, slot: usize) -> Vec<BufferHandle> {
        let mut outputs: Vec<BufferHandle> = self
            .meshes
            .iter()
            .map(|m| g.create_buffer(&format!("morphed_{}", m.name), BufferDesc { size: m.vertex_count as u64 * (VERTEX_BYTES + TANGENT_BYTES), usage: vk::BufferUsageFlags::empty() }))
            .collect();
        let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
        let mut visits: Vec<BufferHandle> = self
            .meshes
            .iter()
            .map(|m| {
                // Named as the ring's buffers are, so validation messages and the graph agree.
                let h = g.import_buffer(&format!("{}.morph_visits", m.name), BufferDesc::new(4), import);
                binds.push((h.id(), Bound::Buffer(m.visits.buffer(slot))));
                h
            })
            .collect();
        type Job = ([vk::Buffer; 5], [rendergraph::ResourceId; 2], u32, u32);
        let jobs: Vec<Job> = self
            .meshes
            .iter()
            .zip(&outputs)
            .zip(&visits)
            .map(|((m, v), c)| ([m.base.buffer, m.base_tangents.buffer, m.chunks.buffer, m.deltas.buffer, m.active.buffer(slot)], [v.id(), c.id()], m.vertex_count, m.packed.blocks() as u32))
            .collect();
        // The counters start at 0 on the GPU (the graph orders the fill before the atomics).
        let ids: Vec<rendergraph::ResourceId> = visits.iter().map(|c| c.id()).collect();
        let mut clear = g.add_pass("morph_clear", PassKind::Transfer);
        for c in &mut visits {
            clear.write_buffer(c, Access::ClearDst);
        }
        clear.record(move |ctx| ids.iter().for_each(|&c| ctx.fill_buffer(c, 0)));
        let pipeline = self.pipeline;
        let mut pass = g.add_pass("morph", PassKind::Compute);
        for v in &mut outputs {
            pass.write_buffer(v, Access::StorageWrite(Stage::Compute));
        }
        for c in &mut visits {
            pass.write_buffer(c, Access::StorageReadWrite(Stage::Compute));
        }
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            for (ext, [v, c], count, blocks) in &jobs {
                let e = |binding: u32| Binding::ExternalStorage { binding, buffer: ext[binding as usize] };
                let bindings = [e(0), e(1), e(2), e(3), e(4), Binding::StorageBuffer { binding: 5, buffer: *v }, Binding::StorageBuffer { binding: 6, buffer: *c }];
                ctx.push_bindings(&pipeline, &bindings);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, count);
                ctx.dispatch(*blocks, 1, 1);
            }
        });
        outputs
    }
}

fn upload(ctx: &Context, mesh: &MorphMesh, storage: Storage) -> Result<MeshGpu> {
    let storage_usage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let packed = Packed::new(&mesh.targets, mesh.base.len(), storage);
    let name = &mesh.name;
    let base = Buffer::with_data(ctx, &format!("{name}.morph_base"), storage_usage, &mesh.base)?;
    let base_tangents = Buffer::with_data(ctx, &format!("{name}.morph_base_tangents"), storage_usage, &mesh.tangents)?;
    // Empty arrays still get a minimum-size buffer (Buffer::new rounds up to 4 bytes).
    let chunks = Buffer::with_data(ctx, &format!("{name}.morph_chunks"), storage_usage, &packed.chunks)?;
    let deltas = Buffer::with_data(ctx, &format!("{name}.morph_deltas"), storage_usage, &packed.deltas)?;
    let active = Ring::with_data(ctx, &format!("{name}.morph_active"), storage_usage, &vec![0u32; packed.active_words()])?;
    let visits = Ring::with_data(ctx, &format!("{name}.morph_visits"), storage_usage | vk::BufferUsageFlags::TRANSFER_DST, &[0u32])?;
    Ok(MeshGpu {
        name: name.clone(),
        vertex_count: mesh.base.len() as u32,
        target_count: mesh.targets.len(),
        weights: mesh.weights.clone(),
        scratch_weights: Vec::with_capacity(mesh.targets.len()),
        scratch_f64: Vec::with_capacity(3 * mesh.targets.len()),
        scratch_active: Vec::with_capacity(packed.active_words()),
        packed,
        base,
        base_tangents,
        chunks,
        deltas,
        active,
        visits,
    })
}

/// Morph as a technique: at [`seam::Stage::Simulate`], before `skinning`, it blends every
/// morph mesh and leaves the vertices in `deformed` (skinning puts its own before them).
impl Technique for Morph {
    fn name(&self) -> &'static str {
        "morph"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::Simulate, seam::Slot::Morphed, seam::Use::Write)]
    }

    /// `morph_targets_active`: targets whose |weight| was above `[morph] skip_below` in the
    /// frame (the targets actually blended), over every morph mesh; `morph_chunks_visited`:
    /// chunks (one target's deltas in one 64-vertex block) the pass visited, counted on the
    /// GPU: the blend's work.
    fn stats(&self, slot: usize) -> Result<Vec<(&'static str, serde_json::Value)>> {
        let active = self.counts().iter().map(|c| c.active_targets).sum::<u32>();
        let visited = self.visited(slot)?.iter().sum::<u32>();
        Ok(vec![("morph_targets_active", active.into()), ("morph_chunks_visited", visited.into())])
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::Simulate {
            let outputs = self.add_pass(g, &mut bb.binds, bb.slot);
            let mut morphed = seam::Morphed::default();
            for (out, skinned) in outputs.into_iter().zip(&self.skinned) {
                match skinned {
                    Some(k) => morphed.skins.push((*k, out)),
                    None => morphed.unskinned.push(out),
                }
            }
            bb.morphed = Some(morphed);
        }
    }

    fn prepare_frame(&mut self, _scene: &Scene, state: &FrameState) -> Result<()> {
        self.prepare(state.params.time, state.slot)
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        Morph::destroy(*self, ctx)
    }
}

/// The scene's storage knob as the packing's.
pub fn storage(kind: StorageKind) -> Storage {
    match kind {
        StorageKind::Sparse => Storage::Sparse,
        StorageKind::Dense => Storage::Dense,
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has meshes with morph targets.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    Ok(build(ctx, s)?.map(|t| Box::new(t) as Box<dyn Technique>))
}

/// [`make`]'s technique as itself (tests and tools that drive its passes alone).
pub fn build(ctx: &Context, s: &Shared<'_>) -> Result<Option<Morph>> {
    if s.geometry.morphs.is_empty() {
        return Ok(None);
    }
    let block = s.scene.block::<MorphBlock>().copied().unwrap_or_default();
    Ok(Some(Morph::new(ctx, &s.geometry.morphs, block.skip_below, storage(block.storage))?))
}
