//! The compiled plan: everything the executor needs, as plain data.
#![deny(unsafe_code)]

use crate::graph::{LoadOp, PassKind};
use crate::resource::{PassId, ResourceId};
use ash::vk;

/// Result of [`crate::Graph::compile`].
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Live passes in execution order.
    pub passes: Vec<PlannedPass>,
    /// Culled passes, in declaration order.
    pub culled: Vec<PassId>,
    /// Names of `culled`, same order (so a summary needs no graph).
    pub culled_names: Vec<String>,
    /// Indexed by `ResourceId.0`, for every declared resource.
    pub resources: Vec<PlannedResource>,
    /// Executed after the last pass: imported resources to their `final_access`.
    pub final_barriers: BarrierBatch,
    pub memory: MemoryPlan,
    pub shape_hash: u64,
}

/// One live pass.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPass {
    pub id: PassId,
    pub name: String,
    pub kind: PassKind,
    /// Executed before this pass as one `vkCmdPipelineBarrier2`; empty means no call.
    pub barriers: BarrierBatch,
    /// `vkCmdBeginRendering` parameters for raster passes with attachments.
    pub rendering: Option<RenderingInfo>,
    /// Each resource this pass touches, once, with the merged stage/access/layout it is in
    /// during the pass (the layout is what descriptor writes must use).
    pub uses: Vec<ResourceUse>,
}

/// A resource as one pass sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ResourceUse {
    pub resource: ResourceId,
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    /// UNDEFINED for buffers.
    pub layout: vk::ImageLayout,
    /// Version read by the pass, if it reads.
    pub reads: Option<u32>,
    /// Version produced by the pass, if it writes.
    pub writes: Option<u32>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct RenderingInfo {
    pub extent: vk::Extent2D,
    /// In attachment-slot order (the order of `color_attachment` calls).
    pub color: Vec<ColorAttachment>,
    pub depth: Option<DepthAttachment>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ColorAttachment {
    pub image: ResourceId,
    pub load: LoadOp,
    /// DONT_CARE when the written version is never read afterwards and the image is not
    /// imported (an MSAA target whose in-pass resolve is its only consumer).
    pub store: vk::AttachmentStoreOp,
    /// Resolve target; resolve mode AVERAGE.
    pub resolve: Option<ResourceId>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct DepthAttachment {
    pub image: ResourceId,
    pub load: LoadOp,
    /// NONE for a read-only depth attachment (STORE would count as a depth write).
    pub store: vk::AttachmentStoreOp,
    pub read_only: bool,
}

/// Barriers executed together in one `vkCmdPipelineBarrier2`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BarrierBatch {
    pub images: Vec<ImageBarrier>,
    pub buffers: Vec<BufferBarrier>,
    pub memory: Vec<MemoryBarrier>,
}

impl BarrierBatch {
    pub fn is_empty(&self) -> bool {
        self.images.is_empty() && self.buffers.is_empty() && self.memory.is_empty()
    }

    pub fn len(&self) -> usize {
        self.images.len() + self.buffers.len() + self.memory.len()
    }

    /// The image barrier of `image`, if this batch has one.
    pub fn image(&self, image: ResourceId) -> Option<&ImageBarrier> {
        self.images.iter().find(|b| b.image == image)
    }

    /// The buffer barrier of `buffer`, if this batch has one.
    pub fn buffer(&self, buffer: ResourceId) -> Option<&BufferBarrier> {
        self.buffers.iter().find(|b| b.buffer == buffer)
    }
}

/// Whole-subresource image barrier (all mips and layers of `aspect`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageBarrier {
    pub image: ResourceId,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub aspect: vk::ImageAspectFlags,
}

/// Whole-buffer barrier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferBarrier {
    pub buffer: ResourceId,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
}

/// Global memory barrier. Used when a transient buffer takes over memory another resource
/// used earlier in the frame: the hazard is on the memory, not on either buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MemoryBarrier {
    /// The buffer whose first use in aliased memory this orders after the range's previous
    /// occupants (the barrier itself is global: aliased buffers share no buffer handle).
    pub resource: ResourceId,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannedResource {
    pub name: String,
    /// Index into `Plan::passes` of the first live use.
    pub first_use: Option<usize>,
    /// Index into `Plan::passes` of the last live use.
    pub last_use: Option<usize>,
    /// desc.usage ∪ the usage of every live access. Never TRANSIENT_ATTACHMENT: alias heaps
    /// are not lazily allocated, and capture tools add TRANSFER_SRC, which it forbids.
    /// Empty for buffers.
    pub image_usage: vk::ImageUsageFlags,
    /// desc.usage ∪ the usage of every live access. Empty for images.
    pub buffer_usage: vk::BufferUsageFlags,
    /// Some live pass uses it.
    pub live: bool,
    pub imported: bool,
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct MemoryPlan {
    pub heaps: Vec<HeapPlan>,
    /// Per `ResourceId`; None for imported, culled or unused resources.
    pub placements: Vec<Option<Placement>>,
    pub transient_bytes: TransientBytes,
}

/// Images and buffers never share a heap: keeping linear and optimal-tiling resources apart
/// makes `bufferImageGranularity` irrelevant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum HeapKind {
    Images,
    Buffers,
}

/// One allocation that transient resources are placed into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HeapPlan {
    pub size: u64,
    /// Largest alignment of anything placed in it.
    pub alignment: u64,
    /// Memory types every resource in the heap accepts.
    pub memory_type_bits: u32,
    pub kind: HeapKind,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Placement {
    pub heap: usize,
    pub offset: u64,
    /// Requirement size (not rounded up to the alignment).
    pub size: u64,
}

/// The three memory numbers of the design: bytes without aliasing, bytes with aliasing
/// (sum of heap sizes), and the lower bound (the most transient bytes alive at one pass).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct TransientBytes {
    pub unaliased: u64,
    pub aliased: u64,
    pub peak_live: u64,
}

impl Plan {
    /// Scene-independent summary for `whiteout graph --json` and stats.json.
    pub fn summary(&self) -> crate::summary::PlanSummary {
        let final_batch = usize::from(!self.final_barriers.is_empty());
        crate::summary::PlanSummary {
            passes: self.passes.iter().map(|p| p.name.clone()).collect(),
            culled_passes: self.culled_names.clone(),
            barriers: self.passes.iter().filter(|p| !p.barriers.is_empty()).count() + final_batch,
            transient_bytes: self.memory.transient_bytes,
        }
    }

    /// Index into `passes` of a live pass.
    pub fn position(&self, pass: PassId) -> Option<usize> {
        self.passes.iter().position(|p| p.id == pass)
    }

    /// The live pass with this id.
    pub fn pass(&self, pass: PassId) -> Option<&PlannedPass> {
        self.passes.iter().find(|p| p.id == pass)
    }

    /// Stage of the first barrier that touches `resource` (its first use), or NONE.
    ///
    /// An imported image with `initial: None` gets that same stage as the source stage of
    /// its UNDEFINED transition, so a semaphore wait at this stage (swapchain acquire)
    /// chains with the layout transition.
    pub fn wait_stage(&self, resource: ResourceId) -> vk::PipelineStageFlags2 {
        let first = self.resources.get(resource.0 as usize).and_then(|r| r.first_use);
        first
            .and_then(|i| self.passes[i].uses.iter().find(|u| u.resource == resource))
            .map(|u| u.stage)
            .unwrap_or(vk::PipelineStageFlags2::NONE)
    }
}
