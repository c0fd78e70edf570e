//! Resource identities, versioned handles and descriptions.
#![deny(unsafe_code)]

use crate::access::Access;
use ash::vk;

/// Index of a declared resource (image or buffer) in its graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ResourceId(pub u32);

/// Index of a declared pass in its graph (declaration order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PassId(pub u32);

/// A version of an image. Not `Clone`: a write takes `&mut` and bumps `version`, so the
/// borrow checker stops code from holding on to an overwritten version (kajiya-rg's scheme).
/// The fields are public so tests can forge stale handles; the compiler reports those as
/// [`crate::GraphError::StaleRead`] or [`crate::GraphError::DoubleWrite`].
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct ImageHandle {
    pub id: ResourceId,
    pub version: u32,
}

/// A version of a buffer. See [`ImageHandle`].
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct BufferHandle {
    pub id: ResourceId,
    pub version: u32,
}

impl ImageHandle {
    pub fn id(&self) -> ResourceId {
        self.id
    }
}

impl BufferHandle {
    pub fn id(&self) -> ResourceId {
        self.id
    }
}

/// Image description. `usage` holds usage beyond what the declared accesses imply; the
/// compiler adds the rest (see `PlannedResource::image_usage`).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub format: vk::Format,
    pub extent: vk::Extent3D,
    pub mip_levels: u32,
    pub array_layers: u32,
    pub samples: vk::SampleCountFlags,
    pub usage: vk::ImageUsageFlags,
    pub flags: vk::ImageCreateFlags,
}

impl ImageDesc {
    /// A single-mip, single-layer, single-sample 2D image.
    pub fn new_2d(format: vk::Format, width: u32, height: u32) -> Self {
        ImageDesc {
            format,
            extent: vk::Extent3D { width, height, depth: 1 },
            mip_levels: 1,
            array_layers: 1,
            samples: vk::SampleCountFlags::TYPE_1,
            usage: vk::ImageUsageFlags::empty(),
            flags: vk::ImageCreateFlags::empty(),
        }
    }

    pub fn samples(mut self, samples: vk::SampleCountFlags) -> Self {
        self.samples = samples;
        self
    }

    pub fn mips(mut self, mip_levels: u32) -> Self {
        self.mip_levels = mip_levels;
        self
    }

    pub fn layers(mut self, array_layers: u32) -> Self {
        self.array_layers = array_layers;
        self
    }

    /// Extra usage the accesses do not imply (e.g. TRANSFER_SRC for a debug capture).
    pub fn usage(mut self, usage: vk::ImageUsageFlags) -> Self {
        self.usage = usage;
        self
    }

    /// The aspect implied by the format.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        format_aspect(self.format)
    }

    /// Sample count as a number (1, 2, 4, ...).
    pub fn sample_count(&self) -> u32 {
        self.samples.as_raw().max(1)
    }

    /// Extent of mip 0 as a 2D extent (what a render area uses).
    pub fn extent_2d(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.extent.width, height: self.extent.height }
    }
}

/// Aspect mask of a format: depth, stencil, both, or color.
pub fn format_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    use vk::Format as F;
    match format {
        F::D16_UNORM | F::X8_D24_UNORM_PACK32 | F::D32_SFLOAT => vk::ImageAspectFlags::DEPTH,
        F::D16_UNORM_S8_UINT | F::D24_UNORM_S8_UINT | F::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        F::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Buffer description. `usage` holds usage beyond what the declared accesses imply.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
}

impl BufferDesc {
    pub fn new(size: u64) -> Self {
        BufferDesc { size, usage: vk::BufferUsageFlags::empty() }
    }
}

/// State of an imported resource at a frame boundary. `None` means UNDEFINED: the contents
/// are not needed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImportedState {
    pub access: Option<Access>,
}

/// How an image enters and leaves the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageImport {
    /// The access the image was last used with before this frame; `None` = UNDEFINED, contents
    /// not needed (a swapchain image after acquire).
    pub initial: Option<Access>,
    /// The state the image must be left in after the last pass (e.g. `Access::Present`).
    pub final_access: Access,
    /// Passes may only read it.
    pub read_only: bool,
}

/// How a buffer enters and leaves the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferImport {
    pub initial: Option<Access>,
    /// `Access::HostRead` for a readback buffer.
    pub final_access: Access,
    pub read_only: bool,
}

impl ImageImport {
    pub fn initial_state(&self) -> ImportedState {
        ImportedState { access: self.initial }
    }
}

impl BufferImport {
    pub fn initial_state(&self) -> ImportedState {
        ImportedState { access: self.initial }
    }
}
