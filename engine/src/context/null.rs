//! The null device: a [`Context`](super::Context) with no Vulkan driver behind it, so that a
//! frame's graph can be built and planned on any machine (`whiteout graph`, the pass-list and
//! DOT tests). It is AMD RPS's "null runtime device" taken one step up: the engine's own
//! set-up code runs unchanged, and every object it asks for (pipelines, samplers, buffers,
//! images) comes back as a null handle with nothing allocated. Nothing can be recorded or
//! submitted on it.
//!
//! What the plan depends on comes from a documented model ([`DeviceModel`]):
//! - **features** the engine chooses by (today: whether R32_SFLOAT attachments blend, which
//!   picks the histogram's scatter or compute path);
//! - **memory requirements** of transient images and buffers (the aliasing planner's input).
//!
//! The default model is lavapipe's (Mesa 22.3, llvmpipe), measured on this project's machines;
//! `engine/tests/null_device.rs` checks it against the real lavapipe for every resource of every
//! built-in scene's graph. A real device is used instead with `--device NAME`.
use ash::vk;
use rendergraph::{BufferDesc, ImageDesc, MemoryRequirements};
use std::ffi::c_char;

/// What a device reports that the frame's plan depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceModel {
    /// The name `stats.json`, DOT headers and logs show.
    pub name: &'static str,
    /// Formats whose colour attachments blend (`COLOR_ATTACHMENT_BLEND`, optimal tiling).
    pub blend_formats: &'static [vk::Format],
    /// Image memory: rows are padded to this many bytes …
    pub row_alignment: u64,
    /// … and each mip level's height to a multiple of this many rows.
    pub row_multiple: u32,
    pub image_alignment: u64,
    pub buffer_alignment: u64,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    /// Whether the device has geometry shaders (the `wrinkle_weight` pass's path).
    pub geometry_shader: bool,
}

/// lavapipe (Mesa 22.3.6, llvmpipe): every format the engine renders into blends; an image's
/// rows are padded to 64 bytes and its height to 4 rows per level and sample, aligned to 16
/// bytes; buffers are their size (at least 4 bytes) aligned to 64.
pub const LAVAPIPE: DeviceModel = DeviceModel {
    name: "null device (lavapipe model: llvmpipe, Mesa 22.3)",
    blend_formats: &[
        vk::Format::R32_SFLOAT,
        vk::Format::R16G16B16A16_SFLOAT,
        vk::Format::R32G32B32A32_SFLOAT,
        vk::Format::R8G8B8A8_UNORM,
        vk::Format::B8G8R8A8_UNORM,
    ],
    row_alignment: 64,
    row_multiple: 4,
    image_alignment: 16,
    buffer_alignment: 64,
    timestamp_period_ns: 1.0,
    geometry_shader: true,
};

impl DeviceModel {
    pub fn can_blend(&self, format: vk::Format) -> bool {
        self.blend_formats.contains(&format)
    }
}

impl MemoryRequirements for DeviceModel {
    fn image(&self, desc: &ImageDesc, _usage: vk::ImageUsageFlags) -> vk::MemoryRequirements {
        let bpp = rendergraph::requirements::bytes_per_pixel(desc.format);
        let level = |mip: u32| {
            let w = u64::from((desc.extent.width >> mip).max(1));
            let h = u64::from((desc.extent.height >> mip).max(1));
            let d = u64::from((desc.extent.depth >> mip).max(1));
            (w * bpp).next_multiple_of(self.row_alignment) * h.next_multiple_of(u64::from(self.row_multiple)) * d
        };
        let levels: u64 = (0..desc.mip_levels.max(1)).map(level).sum();
        let size = levels * u64::from(desc.array_layers.max(1)) * u64::from(desc.sample_count());
        vk::MemoryRequirements { size, alignment: self.image_alignment, memory_type_bits: 1 }
    }

    fn buffer(&self, desc: &BufferDesc, _usage: vk::BufferUsageFlags) -> vk::MemoryRequirements {
        vk::MemoryRequirements { size: desc.size.max(4), alignment: self.buffer_alignment, memory_type_bits: 1 }
    }
}

unsafe extern "system" fn no_instance_proc(_: vk::Instance, _: *const c_char) -> vk::PFN_vkVoidFunction {
    None
}

unsafe extern "system" fn no_device_proc(_: vk::Device, _: *const c_char) -> vk::PFN_vkVoidFunction {
    None
}

/// Function tables that load nothing: every Vulkan call through them panics with ash's
/// "unable to load" message, so a null context that reached one would say so at once.
pub(super) struct NullTables {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub device: ash::Device,
    pub push_descriptor: ash::khr::push_descriptor::Device,
}

pub(super) fn tables() -> NullTables {
    let get_device_proc = no_device_proc as *const std::ffi::c_void;
    // SAFETY: the loaders return only null pointers, or for vkGetDeviceProcAddr a function
    // that returns null; ash fills every other slot with a stub that panics when called.
    unsafe {
        let entry = ash::Entry::from_static_fn(ash::StaticFn { get_instance_proc_addr: no_instance_proc });
        let instance = ash::Instance::load_with(
            |name| if name.to_bytes() == b"vkGetDeviceProcAddr" { get_device_proc } else { std::ptr::null() },
            vk::Instance::null(),
        );
        let device = ash::Device::load_with(|_| std::ptr::null(), vk::Device::null());
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance, &device);
        NullTables { entry, instance, device, push_descriptor }
    }
}
