//! The Vulkan context: instance, device, queue, allocator, validation counters and debug names.
//!
//! This module and [`crate::memory`] hold the engine's `unsafe` Vulkan calls; technique modules
//! record through the render graph's pass context instead.
pub mod compile_only;
mod debug;
mod device;
mod executables;
mod instance;
pub mod null;
mod frames;
mod owned;
mod pipeline;
mod select;
mod shader_reload;
mod swapchain;

pub use debug::{ValidationCounters, ValidationCounts};
pub use executables::{spirv_source_file, Executable, PipelineReport, ShaderSource};
pub use frames::FrameSlot;
pub use swapchain::{Acquired, Surface, Swapchain};
pub use pipeline::{additive_blend, onto_blend, Attribute, GraphicsDesc, Pipeline, SlotDesc};
pub use device::{AllocatorGuard, Context, ContextDesc, Releaser, ValidationReport};
