//! Creates the graph's transient images and buffers and binds them at their alias offsets.
use super::requirements::{buffer_info, image_info};
use super::ExecError;
use crate::{Declarations, HeapKind, ImageDesc, Plan, ResourceId};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator};
use gpu_allocator::MemoryLocation;

/// The Vulkan objects behind every resource id. Imported entries are bound per frame.
#[derive(Default)]
pub(crate) struct Physical {
    pub images: Vec<vk::Image>,
    pub views: Vec<vk::ImageView>,
    pub buffers: Vec<vk::Buffer>,
    owned: Vec<bool>,
    heaps: Vec<Allocation>,
}

pub(crate) fn view_type(desc: &ImageDesc) -> vk::ImageViewType {
    let cube = desc.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE) && desc.array_layers.is_multiple_of(6);
    match (desc.extent.depth > 1, cube, desc.array_layers) {
        (true, _, _) => vk::ImageViewType::TYPE_3D,
        (false, true, 6) => vk::ImageViewType::CUBE,
        (false, true, _) => vk::ImageViewType::CUBE_ARRAY,
        (false, false, 1) => vk::ImageViewType::TYPE_2D,
        _ => vk::ImageViewType::TYPE_2D_ARRAY,
    }
}

/// A view over every mip and layer of `image` (2D, array, cube or 3D, from `desc`).
pub fn create_view(device: &ash::Device, image: vk::Image, desc: &ImageDesc) -> Result<vk::ImageView, ExecError> {
    let info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(view_type(desc))
        .format(desc.format)
        .subresource_range(full_range(desc.aspect()));
    // SAFETY: `image` is a live image of `device` created from `desc`.
    unsafe { device.create_image_view(&info, None) }.map_err(ExecError::vk("vkCreateImageView"))
}

pub(crate) fn full_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .base_mip_level(0)
        .level_count(vk::REMAINING_MIP_LEVELS)
        .base_array_layer(0)
        .layer_count(vk::REMAINING_ARRAY_LAYERS)
}

impl Physical {
    /// Allocates the plan's heaps (at most `budget` bytes of them, when given) and creates its
    /// transients in them. On a failure part-way, everything made so far is freed.
    pub fn new(device: &ash::Device, allocator: &mut Allocator, graph: &Declarations, plan: &Plan, budget: Option<u64>, names: &dyn Fn(u64, vk::ObjectType, &str)) -> Result<Self, ExecError> {
        let n = plan.resources.len();
        let mut p = Physical {
            images: vec![vk::Image::null(); n],
            views: vec![vk::ImageView::null(); n],
            buffers: vec![vk::Buffer::null(); n],
            owned: vec![false; n],
            heaps: Vec::new(),
        };
        match p.make(device, allocator, graph, plan, budget, names) {
            Ok(()) => Ok(p),
            Err(e) => {
                p.destroy(device, allocator);
                Err(e)
            }
        }
    }

    fn make(&mut self, device: &ash::Device, allocator: &mut Allocator, graph: &Declarations, plan: &Plan, budget: Option<u64>, names: &dyn Fn(u64, vk::ObjectType, &str)) -> Result<(), ExecError> {
        let p = self;
        let mut total = 0u64;
        for (i, heap) in plan.memory.heaps.iter().enumerate() {
            total += heap.size;
            if let Some(b) = budget.filter(|b| total > *b) {
                return Err(ExecError::Memory(format!("heap {i} ({} bytes) exceeds the transient budget of {b} bytes", heap.size)));
            }
            let requirements = vk::MemoryRequirements { size: heap.size.max(1), alignment: heap.alignment.max(1), memory_type_bits: heap.memory_type_bits };
            let desc = AllocationCreateDesc {
                name: &format!("rendergraph heap {i}"),
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: heap.kind == HeapKind::Buffers,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            };
            let a = allocator.allocate(&desc).map_err(|e| ExecError::Memory(format!("heap {i} ({} bytes): {e}", heap.size)))?;
            p.heaps.push(a);
        }
        for (i, placement) in plan.memory.placements.iter().enumerate() {
            let Some(placement) = placement else { continue };
            let id = ResourceId(i as u32);
            let heap = &p.heaps[placement.heap];
            // SAFETY: the heap allocation is live and the planner placed the resource inside it at
            // an offset aligned to the resource's own requirements.
            let (memory, offset) = unsafe { (heap.memory(), heap.offset() + placement.offset) };
            p.owned[i] = true;
            if let Some(desc) = graph.image_desc(id) {
                let info = image_info(desc, plan.resources[i].image_usage);
                // SAFETY: valid create info; bound once, destroyed in `destroy`.
                let image = unsafe { device.create_image(&info, None) }.map_err(ExecError::vk("vkCreateImage"))?;
                p.images[i] = image;
                // SAFETY: a live image. The plan's requirements came from the device without an
                // object; the object's own must agree before its memory is bound.
                let own = unsafe { device.get_image_memory_requirements(image) };
                fits(graph.resource_name(id), &own, placement, offset)?;
                // SAFETY: memory and offset come from the plan as described above.
                unsafe { device.bind_image_memory(image, memory, offset) }.map_err(ExecError::vk("vkBindImageMemory"))?;
                p.views[i] = create_view(device, image, desc)?;
                names(vk::Handle::as_raw(image), vk::ObjectType::IMAGE, graph.resource_name(id));
                names(vk::Handle::as_raw(p.views[i]), vk::ObjectType::IMAGE_VIEW, graph.resource_name(id));
            } else if let Some(desc) = graph.buffer_desc(id) {
                let info = buffer_info(desc, plan.resources[i].buffer_usage);
                // SAFETY: valid create info; bound once, destroyed in `destroy`.
                let buffer = unsafe { device.create_buffer(&info, None) }.map_err(ExecError::vk("vkCreateBuffer"))?;
                p.buffers[i] = buffer;
                // SAFETY: a live buffer; checked as images are.
                let own = unsafe { device.get_buffer_memory_requirements(buffer) };
                fits(graph.resource_name(id), &own, placement, offset)?;
                // SAFETY: as for images.
                unsafe { device.bind_buffer_memory(buffer, memory, offset) }.map_err(ExecError::vk("vkBindBufferMemory"))?;
                names(vk::Handle::as_raw(buffer), vk::ObjectType::BUFFER, graph.resource_name(id));
            }
        }
        Ok(())
    }

    /// Every transient image and its byte range in one heap: for tests that poke aliased memory.
    pub fn heap(&self, index: usize) -> Option<&Allocation> {
        self.heaps.get(index)
    }

    pub fn destroy(&mut self, device: &ash::Device, allocator: &mut Allocator) {
        for i in 0..self.owned.len() {
            if !self.owned[i] {
                continue;
            }
            // SAFETY: the executor's owner waited for the GPU; these objects are ours.
            unsafe {
                if self.views[i] != vk::ImageView::null() {
                    device.destroy_image_view(self.views[i], None);
                }
                if self.images[i] != vk::Image::null() {
                    device.destroy_image(self.images[i], None);
                }
                if self.buffers[i] != vk::Buffer::null() {
                    device.destroy_buffer(self.buffers[i], None);
                }
            }
        }
        self.owned.iter_mut().for_each(|o| *o = false);
        for a in self.heaps.drain(..) {
            let _ = allocator.free(a);
        }
    }
}

/// A created resource's own memory requirements against where the plan placed it: the size the
/// plan reserved and an offset aligned as the object needs. A mismatch is an error, not a bind.
fn fits(name: &str, own: &vk::MemoryRequirements, placement: &crate::plan::Placement, offset: u64) -> Result<(), ExecError> {
    if own.size > placement.size || offset % own.alignment.max(1) != 0 {
        return Err(ExecError::Memory(format!(
            "{name}: the plan reserved {} bytes at offset {offset}, the object needs {} bytes aligned to {}",
            placement.size, own.size, own.alignment
        )));
    }
    Ok(())
}
