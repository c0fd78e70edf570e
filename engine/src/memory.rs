//! Buffers and images in gpu-allocator memory, with upload and readback helpers.
//!
//! Buffers and images free themselves on `Drop` (through the context's `Releaser`; after the
//! context is torn down they free nothing, and its final report has named them);
//! `destroy(ctx)` is the same, spelled out. On the null device (`context::null`) they are null
//! handles without memory: writes are checked for size and dropped, reads return zeros.
use crate::context::{Context, Releaser};
use crate::error::{vk_err, EngineError, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

/// A buffer and its memory.
/// The shader stages that sample an uploaded texture (the upload's last barrier makes it
/// visible to them; naming them is what the best-practices layer asks instead of ALL_COMMANDS).
const SAMPLING_STAGES: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::from_raw(
    vk::PipelineStageFlags2::VERTEX_SHADER.as_raw() | vk::PipelineStageFlags2::FRAGMENT_SHADER.as_raw() | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw(),
);

pub struct Buffer {
    pub buffer: vk::Buffer,
    pub size: u64,
    allocation: Option<Allocation>,
    releaser: Option<Releaser>,
}

impl Drop for Buffer {
    fn drop(&mut self) {
        let (Some(r), buffer, allocation) = (self.releaser.take(), self.buffer, self.allocation.take()) else { return };
        r.with(|device, allocator, _| {
            if let Some(a) = allocation {
                let _ = allocator.free(a);
            }
            // SAFETY: the owner guarantees the GPU no longer uses the buffer; it is forgotten here.
            unsafe { device.destroy_buffer(buffer, None) };
        });
    }
}

impl Buffer {
    /// Creates a named buffer in `location` (GpuOnly, CpuToGpu for uploads, GpuToCpu for readback).
    pub fn new(ctx: &Context, name: &str, size: u64, usage: vk::BufferUsageFlags, location: MemoryLocation) -> Result<Self> {
        if ctx.is_null() {
            return Ok(Buffer { buffer: vk::Buffer::null(), size, allocation: None, releaser: None });
        }
        let info = vk::BufferCreateInfo::default().size(size.max(4)).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is bound before use and destroyed in `destroy`;
        // on a failure part-way, what was made is freed.
        unsafe {
            let buffer = ctx.device.create_buffer(&info, None).map_err(vk_err("vkCreateBuffer"))?;
            let requirements = ctx.device.get_buffer_memory_requirements(buffer);
            let desc = AllocationCreateDesc { name, requirements, location, linear: true, allocation_scheme: AllocationScheme::GpuAllocatorManaged };
            let allocation = match ctx.allocator().allocate(&desc) {
                Ok(a) => a,
                Err(e) => {
                    ctx.device.destroy_buffer(buffer, None);
                    return Err(EngineError::Memory(format!("{name}: {e}")));
                }
            };
            if let Err(e) = ctx.device.bind_buffer_memory(buffer, allocation.memory(), allocation.offset()) {
                let _ = ctx.allocator().free(allocation);
                ctx.device.destroy_buffer(buffer, None);
                return Err(vk_err("vkBindBufferMemory")(e));
            }
            ctx.set_name(buffer, name);
            Ok(Buffer { buffer, size, allocation: Some(allocation), releaser: ctx.releaser() })
        }
    }

    /// A host-visible buffer filled with `data` (vertex data, uniforms).
    pub fn with_data<T: Copy>(ctx: &Context, name: &str, usage: vk::BufferUsageFlags, data: &[T]) -> Result<Self> {
        let bytes = std::mem::size_of_val(data) as u64;
        let mut b = Buffer::new(ctx, name, bytes, usage, MemoryLocation::CpuToGpu)?;
        b.write(data)?;
        Ok(b)
    }

    /// Copies `data` into a host-visible buffer.
    pub fn write<T: Copy>(&mut self, data: &[T]) -> Result<()> {
        let bytes = std::mem::size_of_val(data);
        let Some(a) = self.allocation.as_mut() else {
            // The null device: nothing to write into, but the size still has to fit.
            return match bytes as u64 > self.size {
                true => Err(EngineError::Memory(format!("write of {bytes} bytes into a {}-byte buffer", self.size))),
                false => Ok(()),
            };
        };
        let dst = a.mapped_slice_mut().ok_or_else(|| EngineError::Memory("buffer is not host visible".into()))?;
        if bytes > dst.len() {
            return Err(EngineError::Memory(format!("write of {bytes} bytes into a {}-byte buffer", dst.len())));
        }
        // SAFETY: `data` is plain `Copy` data of exactly `bytes` bytes; `dst` holds at least that.
        let src = unsafe { std::slice::from_raw_parts(data.as_ptr() as *const u8, bytes) };
        dst[..bytes].copy_from_slice(src);
        Ok(())
    }

    /// The first `size` bytes of a host-visible (readback) buffer, after the GPU finished.
    pub fn read_bytes(&self) -> Result<Vec<u8>> {
        let Some(a) = self.allocation.as_ref() else { return Ok(vec![0; self.size as usize]) };
        let mapped = a.mapped_slice().ok_or_else(|| EngineError::Memory(format!("{:?} is not host visible", self.buffer)))?;
        Ok(mapped[..self.size as usize].to_vec())
    }

    /// Frees the buffer now (what dropping it does). The GPU must be done with it.
    pub fn destroy(self, _ctx: &Context) {
        drop(self);
    }
}

/// An image outside the render graph (imported history, test targets), with a full view.
pub struct Image {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub desc: rendergraph::ImageDesc,
    allocation: Option<Allocation>,
    releaser: Option<Releaser>,
}

impl Drop for Image {
    fn drop(&mut self) {
        let (Some(r), image, view, allocation) = (self.releaser.take(), self.image, self.view, self.allocation.take()) else { return };
        r.with(|device, allocator, _| {
            // SAFETY: the owner guarantees the GPU no longer uses the image; it is forgotten here.
            unsafe {
                device.destroy_image_view(view, None);
                device.destroy_image(image, None);
            }
            if let Some(a) = allocation {
                let _ = allocator.free(a);
            }
        });
    }
}

impl Image {
    /// Creates a device-local image for `desc` with `usage` (the graph's imports declare the rest).
    pub fn new(ctx: &Context, name: &str, desc: &rendergraph::ImageDesc, usage: vk::ImageUsageFlags) -> Result<Self> {
        if ctx.is_null() {
            return Ok(Image { image: vk::Image::null(), view: vk::ImageView::null(), desc: desc.clone(), allocation: None, releaser: None });
        }
        let info = rendergraph::executor::image_info(desc, usage | desc.usage);
        // SAFETY: valid create info; bound once and destroyed in `destroy`; on a failure
        // part-way, what was made is freed.
        unsafe {
            let image = ctx.device.create_image(&info, None).map_err(vk_err("vkCreateImage"))?;
            let requirements = ctx.device.get_image_memory_requirements(image);
            let alloc_desc = AllocationCreateDesc { name, requirements, location: MemoryLocation::GpuOnly, linear: false, allocation_scheme: AllocationScheme::GpuAllocatorManaged };
            let allocation = match ctx.allocator().allocate(&alloc_desc) {
                Ok(a) => a,
                Err(e) => {
                    ctx.device.destroy_image(image, None);
                    return Err(EngineError::Memory(format!("{name}: {e}")));
                }
            };
            let bound = ctx.device.bind_image_memory(image, allocation.memory(), allocation.offset()).map_err(vk_err("vkBindImageMemory"));
            let view = bound.and_then(|_| rendergraph::executor::create_view(&ctx.device, image, desc).map_err(|e| EngineError::Memory(format!("{name}: {e}"))));
            let view = match view {
                Ok(v) => v,
                Err(e) => {
                    let _ = ctx.allocator().free(allocation);
                    ctx.device.destroy_image(image, None);
                    return Err(e);
                }
            };
            ctx.set_name(image, name);
            ctx.set_name(view, name);
            Ok(Image { image, view, desc: desc.clone(), allocation: Some(allocation), releaser: ctx.releaser() })
        }
    }

    /// Frees the image now (what dropping it does). The GPU must be done with it.
    pub fn destroy(self, _ctx: &Context) {
        drop(self);
    }
}

impl Image {
    /// A sampled RGBA8 texture (`format`: R8G8B8A8_SRGB or _UNORM) with its full mip chain,
    /// level 0 from `rgba8` (tightly packed rows) and every other level generated on the GPU
    /// by halving blits with linear filtering (an sRGB format filters in linear, as the spec
    /// requires), left in SHADER_READ_ONLY_OPTIMAL. Waits for the GPU: load time only.
    pub fn upload_mipmapped(ctx: &Context, name: &str, format: vk::Format, width: u32, height: u32, rgba8: &[u8]) -> Result<Self> {
        let levels = 32 - width.max(height).max(1).leading_zeros();
        let desc = rendergraph::ImageDesc::new_2d(format, width, height).mips(levels);
        if ctx.is_null() {
            return Image::new(ctx, name, &desc, vk::ImageUsageFlags::SAMPLED);
        }
        if !ctx.can_blit_linear(format) {
            return Err(EngineError::Memory(format!("{name}: {format:?} cannot be blitted with linear filtering on this device (mipmap generation)")));
        }
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        let image = Image::new(ctx, name, &desc, usage)?;
        let staging = Buffer::with_data(ctx, &format!("{name}.staging"), vk::BufferUsageFlags::TRANSFER_SRC, rgba8)?;
        let level = |l: u32| vk::ImageSubresourceRange::default().aspect_mask(vk::ImageAspectFlags::COLOR).base_mip_level(l).level_count(1).layer_count(1);
        let barrier = |l: u32, (src_stage, src_access, old): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout), (dst_stage, dst_access, new): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout)| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(src_stage)
                .src_access_mask(src_access)
                .dst_stage_mask(dst_stage)
                .dst_access_mask(dst_access)
                .old_layout(old)
                .new_layout(new)
                .image(image.image)
                .subresource_range(level(l))
        };
        let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED);
        let copied = (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
        let blitted = (vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
        let dst = (vk::PipelineStageFlags2::COPY | vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
        let src = (vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
        let read = (SAMPLING_STAGES, vk::AccessFlags2::SHADER_SAMPLED_READ, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1))
            .image_extent(desc.extent);
        let size = |l: u32| [(width >> l).max(1) as i32, (height >> l).max(1) as i32];
        let result = ctx.submit_and_wait(name, |cmd| {
            let at = |l: u32| vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).mip_level(l).layer_count(1);
            // SAFETY: `cmd` is recording; the image and staging buffer live until the wait
            // below completes; every level is transitioned before it is used.
            unsafe {
                let all: Vec<_> = (0..levels).map(|l| barrier(l, none, dst)).collect();
                ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&all));
                ctx.device.cmd_copy_buffer_to_image(cmd, staging.buffer, image.image, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region]);
                for l in 1..levels {
                    let written = if l == 1 { copied } else { blitted };
                    ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&[barrier(l - 1, written, src)]));
                    let ([sw, sh], [dw, dh]) = (size(l - 1), size(l));
                    let blit = vk::ImageBlit2::default()
                        .src_subresource(at(l - 1))
                        .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: sw, y: sh, z: 1 }])
                        .dst_subresource(at(l))
                        .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: dw, y: dh, z: 1 }]);
                    let info = vk::BlitImageInfo2::default()
                        .src_image(image.image)
                        .src_image_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                        .dst_image(image.image)
                        .dst_image_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                        .regions(std::slice::from_ref(&blit))
                        .filter(vk::Filter::LINEAR);
                    ctx.device.cmd_blit_image2(cmd, &info);
                    ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&[barrier(l - 1, src, read)]));
                }
                let last = if levels == 1 { copied } else { blitted };
                ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&[barrier(levels - 1, last, read)]));
            }
        });
        finish_upload(ctx, image, staging, result)
    }
}

impl Image {
    /// A sampled 2D texture filled from `texels` (tightly packed, in `desc.format`), left in
    /// SHADER_READ_ONLY_OPTIMAL. The upload waits for the GPU; it is for load time, not frames.
    pub fn upload<T: Copy>(ctx: &Context, name: &str, desc: &rendergraph::ImageDesc, texels: &[T]) -> Result<Self> {
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Image::new(ctx, name, desc, usage)?;
        let staging = Buffer::with_data(ctx, &format!("{name}.staging"), vk::BufferUsageFlags::TRANSFER_SRC, texels)?;
        let range = vk::ImageSubresourceRange::default().aspect_mask(desc.aspect()).level_count(1).layer_count(1);
        let to_dst = vk::ImageMemoryBarrier2::default()
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .image(image.image)
            .subresource_range(range);
        let to_read = vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(SAMPLING_STAGES)
            .dst_access_mask(vk::AccessFlags2::SHADER_SAMPLED_READ)
            .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
            .image(image.image)
            .subresource_range(range);
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(desc.aspect()).layer_count(1))
            .image_extent(desc.extent);
        let result = ctx.submit_and_wait(name, |cmd| {
            // SAFETY: `cmd` is recording; both objects live until the wait below completes.
            unsafe {
                ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&[to_dst]));
                ctx.device.cmd_copy_buffer_to_image(cmd, staging.buffer, image.image, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region]);
                ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&[to_read]));
            }
        });
        finish_upload(ctx, image, staging, result)
    }
}

/// An upload's end: the staging buffer freed, and the image kept, or freed when the upload
/// failed.
fn finish_upload(ctx: &Context, image: Image, staging: Buffer, result: Result<()>) -> Result<Image> {
    staging.destroy(ctx);
    match result {
        Ok(()) => Ok(image),
        Err(e) => {
            image.destroy(ctx);
            Err(e)
        }
    }
}

/// The most frames `run` keeps in flight (`--frames-in-flight`).
pub const MAX_FRAMES_IN_FLIGHT: usize = 2;

/// Host-written per-frame data (uniform blocks, joint matrices): one buffer per frame in
/// flight, so the host writes frame k+1's copy while the GPU may still read frame k's. The
/// frame graph of in-flight slot `s` binds copy `s`.
pub struct Ring {
    buffers: Vec<Buffer>,
}

impl Ring {
    /// [`MAX_FRAMES_IN_FLIGHT`] host-visible buffers, each filled with `data`.
    pub fn with_data<T: Copy>(ctx: &Context, name: &str, usage: vk::BufferUsageFlags, data: &[T]) -> Result<Self> {
        let mut buffers = Vec::with_capacity(MAX_FRAMES_IN_FLIGHT);
        // Every copy has the ring's name: it is what the graph imports it as.
        for _ in 0..MAX_FRAMES_IN_FLIGHT {
            match Buffer::with_data(ctx, name, usage, data) {
                Ok(b) => buffers.push(b),
                Err(e) => {
                    buffers.into_iter().for_each(|b: Buffer| b.destroy(ctx));
                    return Err(e);
                }
            }
        }
        Ok(Ring { buffers })
    }

    /// The copy in-flight slot `slot` reads.
    pub fn buffer(&self, slot: usize) -> vk::Buffer {
        self.buffers[slot % self.buffers.len()].buffer
    }

    /// Writes slot `slot`'s copy. Call after that slot's previous frame finished.
    pub fn write<T: Copy>(&mut self, slot: usize, data: &[T]) -> Result<()> {
        let n = self.buffers.len();
        self.buffers[slot % n].write(data)
    }

    /// Slot `slot`'s copy as u32 words (a counter the GPU wrote), after its frame finished.
    pub fn read_u32(&self, slot: usize) -> Result<Vec<u32>> {
        let bytes = self.buffers[slot % self.buffers.len()].read_bytes()?;
        Ok(bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
    }

    pub fn destroy(self, ctx: &Context) {
        self.buffers.into_iter().for_each(|b| b.destroy(ctx));
    }
}

/// glibc's `struct mallinfo2` (glibc 2.33 and later), field for field.
#[repr(C)]
struct MallInfo2 {
    arena: usize,
    ordblks: usize,
    smblks: usize,
    hblks: usize,
    hblkhd: usize,
    usmblks: usize,
    fsmblks: usize,
    uordblks: usize,
    fordblks: usize,
    keepcost: usize,
}

extern "C" {
    fn mallinfo2() -> MallInfo2;
}

/// Bytes the process's C heap has handed out and not taken back (`mallinfo2`: in-use heap
/// blocks of every arena plus mmapped blocks). The driver's allocations (lavapipe's device
/// memory among them), the layers' and Rust's all come from it; unlike the resident size it
/// does not move when the allocator trims or keeps freed memory. The soak bounds its slope.
pub fn host_heap_in_use_bytes() -> u64 {
    // SAFETY: mallinfo2 takes no arguments and only reads the allocator's counters (under its
    // own locks); the struct is returned by value in the layout declared above.
    let info = unsafe { mallinfo2() };
    (info.uordblks + info.hblkhd) as u64
}
