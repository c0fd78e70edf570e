//! Memory requirements: the one thing the compiler needs from a device.
//!
//! The executor implements [`MemoryRequirements`] with `vkGetDeviceImageMemoryRequirements`
//! (or a throwaway image); [`NullDevice`] is a deterministic model so that tests, benches and
//! `whiteout graph` compile plans without a GPU (AMD RPS's "null runtime device").
#![deny(unsafe_code)]

use crate::resource::{BufferDesc, ImageDesc};
use ash::vk;

/// Size, alignment and memory types of a resource created with `usage` (the full union).
pub trait MemoryRequirements {
    fn image(&self, desc: &ImageDesc, usage: vk::ImageUsageFlags) -> vk::MemoryRequirements;
    fn buffer(&self, desc: &BufferDesc, usage: vk::BufferUsageFlags) -> vk::MemoryRequirements;
}

/// Deterministic requirements without a device: tightly packed texels summed over mips,
/// 4096-byte image alignment, 256-byte buffer alignment, every memory type allowed.
#[derive(Clone, Copy, Debug, Default)]
pub struct NullDevice;

/// Alignment [`NullDevice`] reports for images.
pub const NULL_IMAGE_ALIGNMENT: u64 = 4096;
/// Alignment [`NullDevice`] reports for buffers.
pub const NULL_BUFFER_ALIGNMENT: u64 = 256;

/// Bytes per texel of the common formats. Unknown formats count as 16 bytes, the largest
/// common texel, so the null model over-estimates rather than hides memory.
pub fn bytes_per_pixel(format: vk::Format) -> u64 {
    use vk::Format as F;
    match format {
        F::R8_UNORM | F::R8_SNORM | F::R8_UINT | F::R8_SINT | F::R8_SRGB | F::S8_UINT => 1,
        F::R8G8_UNORM | F::R8G8_SNORM | F::R8G8_UINT | F::R8G8_SRGB => 2,
        F::R16_SFLOAT | F::R16_UNORM | F::R16_UINT | F::R16_SINT | F::D16_UNORM => 2,
        F::D16_UNORM_S8_UINT => 3,
        F::R8G8B8A8_UNORM
        | F::R8G8B8A8_SNORM
        | F::R8G8B8A8_UINT
        | F::R8G8B8A8_SINT
        | F::R8G8B8A8_SRGB
        | F::B8G8R8A8_UNORM
        | F::B8G8R8A8_SNORM
        | F::B8G8R8A8_UINT
        | F::B8G8R8A8_SINT
        | F::B8G8R8A8_SRGB
        | F::A2B10G10R10_UNORM_PACK32
        | F::A2R10G10B10_UNORM_PACK32
        | F::B10G11R11_UFLOAT_PACK32
        | F::E5B9G9R9_UFLOAT_PACK32
        | F::R16G16_SFLOAT
        | F::R16G16_UNORM
        | F::R16G16_UINT
        | F::R32_SFLOAT
        | F::R32_UINT
        | F::R32_SINT
        | F::D32_SFLOAT
        | F::D24_UNORM_S8_UINT
        | F::X8_D24_UNORM_PACK32 => 4,
        F::D32_SFLOAT_S8_UINT => 5,
        F::R16G16B16A16_SFLOAT
        | F::R16G16B16A16_UNORM
        | F::R16G16B16A16_UINT
        | F::R32G32_SFLOAT
        | F::R32G32_UINT
        | F::R32G32_SINT => 8,
        F::R32G32B32_SFLOAT => 12,
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT | F::R32G32B32A32_SINT => 16,
        _ => 16,
    }
}

/// Tightly packed size of an image: w·h·d·layers·bpp·samples summed over mips.
pub fn null_image_size(desc: &ImageDesc) -> u64 {
    let bpp = bytes_per_pixel(desc.format);
    let samples = u64::from(desc.sample_count());
    let layers = u64::from(desc.array_layers.max(1));
    (0..desc.mip_levels.max(1))
        .map(|mip| {
            let w = u64::from((desc.extent.width >> mip).max(1));
            let h = u64::from((desc.extent.height >> mip).max(1));
            let d = u64::from((desc.extent.depth >> mip).max(1));
            w * h * d
        })
        .sum::<u64>()
        * layers
        * bpp
        * samples
}

impl MemoryRequirements for NullDevice {
    fn image(&self, desc: &ImageDesc, _usage: vk::ImageUsageFlags) -> vk::MemoryRequirements {
        vk::MemoryRequirements {
            size: null_image_size(desc),
            alignment: NULL_IMAGE_ALIGNMENT,
            memory_type_bits: !0,
        }
    }

    fn buffer(&self, desc: &BufferDesc, _usage: vk::BufferUsageFlags) -> vk::MemoryRequirements {
        vk::MemoryRequirements {
            size: desc.size,
            alignment: NULL_BUFFER_ALIGNMENT,
            memory_type_bits: !0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_size_of_msaa_rgba16f_1080p_counts_samples() {
        let d = ImageDesc::new_2d(vk::Format::R16G16B16A16_SFLOAT, 1920, 1080)
            .samples(vk::SampleCountFlags::TYPE_4);
        assert_eq!(null_image_size(&d), 1920 * 1080 * 8 * 4);
    }

    #[test]
    fn null_size_sums_mips_down_to_one_texel() {
        let d = ImageDesc::new_2d(vk::Format::R32_SFLOAT, 4, 2).mips(3);
        // 4x2 + 2x1 + 1x1 texels
        assert_eq!(null_image_size(&d), (8 + 2 + 1) * 4);
    }
}
