//! Memory requirements from a real device, for the aliasing planner.
use crate::{BufferDesc, ImageDesc, MemoryRequirements};
use ash::vk;

/// Asks the device (Vulkan 1.3 `vkGetDevice*MemoryRequirements`) without creating objects.
pub struct DeviceRequirements<'a>(pub &'a ash::Device);

/// The create info for `desc` with `usage` (optimal tiling, exclusive, UNDEFINED): the one place
/// images are described, for the graph's transients and the engine's own images alike.
pub fn image_info(desc: &ImageDesc, usage: vk::ImageUsageFlags) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .flags(desc.flags)
        .image_type(if desc.extent.depth > 1 { vk::ImageType::TYPE_3D } else { vk::ImageType::TYPE_2D })
        .format(desc.format)
        .extent(desc.extent)
        .mip_levels(desc.mip_levels)
        .array_layers(desc.array_layers)
        .samples(desc.samples)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}

pub(crate) fn buffer_info(desc: &BufferDesc, usage: vk::BufferUsageFlags) -> vk::BufferCreateInfo<'static> {
    vk::BufferCreateInfo::default().size(desc.size.max(4)).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE)
}

impl MemoryRequirements for DeviceRequirements<'_> {
    fn image(&self, desc: &ImageDesc, usage: vk::ImageUsageFlags) -> vk::MemoryRequirements {
        let info = image_info(desc, usage);
        let query = vk::DeviceImageMemoryRequirements::default().create_info(&info);
        let mut out = vk::MemoryRequirements2::default();
        // SAFETY: a pure query on a live device with a valid create info.
        unsafe { self.0.get_device_image_memory_requirements(&query, &mut out) };
        out.memory_requirements
    }

    fn buffer(&self, desc: &BufferDesc, usage: vk::BufferUsageFlags) -> vk::MemoryRequirements {
        let info = buffer_info(desc, usage);
        let query = vk::DeviceBufferMemoryRequirements::default().create_info(&info);
        let mut out = vk::MemoryRequirements2::default();
        // SAFETY: a pure query on a live device with a valid create info.
        unsafe { self.0.get_device_buffer_memory_requirements(&query, &mut out) };
        out.memory_requirements
    }
}
