//! Whiteout's render graph compiler: declare → validate → cull → order → lifetimes → alias →
//! barriers, plus DOT (a pass graph and a resource-version view), an SVG timeline of memory
//! and a JSON summary.
//!
//! Everything up to and including barriers is pure Rust over `ash::vk` plain data: no device
//! is needed (use [`NullDevice`] for memory requirements). The Vulkan executor lives in
//! `executor`.

pub use ash::vk;

pub mod access;
pub mod cache;
pub mod dot;
pub mod error;
pub mod graph;
mod hash;
mod phases;
pub mod plan;
pub mod requirements;
pub mod resource;
pub mod summary;
pub mod synthetic;
pub mod timeline;

pub mod executor;

pub use access::{Access, AccessInfo, Stage};
pub use cache::PlanCache;
pub use dot::DotView;
pub use error::GraphError;
pub use graph::{Declarations, Graph, LoadOp, PassBuilder, PassKind, RecordFn};
pub use plan::{
    BarrierBatch, BufferBarrier, ColorAttachment, DepthAttachment, HeapKind, HeapPlan, ImageBarrier,
    MemoryBarrier, MemoryPlan, Placement, Plan, PlannedPass, PlannedResource, RenderingInfo,
    ResourceUse, TransientBytes,
};
pub use requirements::{MemoryRequirements, NullDevice};
pub use resource::{
    BufferDesc, BufferHandle, BufferImport, ImageDesc, ImageHandle, ImageImport, ImportedState, PassId,
    ResourceId,
};
pub use summary::PlanSummary;

/// One compiler phase at a time, for `benches/compile.rs`.
#[doc(hidden)]
pub use phases::stages;
