//! The safe recording API that pass closures see. Every handle it hands to Vulkan comes from the
//! executor's own tables, so technique modules never call `unsafe` Vulkan functions themselves.
use super::resources::Physical;
use crate::{ImageDesc, ResourceId, ResourceUse};
use ash::vk;

/// A pipeline and its layout, created by the engine (plain handles).
#[derive(Clone, Copy, Debug)]
pub struct Pipeline {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub bind_point: vk::PipelineBindPoint,
    /// What reaches its clipper (a geometry shader's output where it has one).
    pub clipped: Clipped,
}

/// The primitives a pipeline hands the clipper, so the passes' pipeline statistics can tell
/// triangles from points and lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Clipped {
    /// A compute pipeline.
    #[default]
    Nothing,
    Triangles,
    PointsOrLines,
}

/// One push-descriptor binding. Graph resources are named by id; the layout follows the access
/// the pass declared (sampled: `SHADER_READ_ONLY_OPTIMAL`, storage: `GENERAL`).
#[derive(Clone, Copy, Debug)]
pub enum Binding {
    Sampled { binding: u32, image: ResourceId, sampler: vk::Sampler },
    StorageImage { binding: u32, image: ResourceId },
    StorageBuffer { binding: u32, buffer: ResourceId },
    UniformBuffer { binding: u32, buffer: ResourceId },
    /// A buffer owned outside the graph (static meshes, per-frame uniforms).
    ExternalUniform { binding: u32, buffer: vk::Buffer },
    ExternalStorage { binding: u32, buffer: vk::Buffer },
}

/// The most bindings one push may carry.
pub const MAX_BINDINGS: usize = 16;

pub struct PassContext<'a, F = ()> {
    pub(crate) device: &'a ash::Device,
    pub(crate) push: &'a ash::khr::push_descriptor::Device,
    pub(crate) cmd: vk::CommandBuffer,
    pub(crate) phys: &'a Physical,
    pub(crate) descs: &'a [Option<ImageDesc>],
    pub(crate) buffer_sizes: &'a [u64],
    pub(crate) frame: &'a F,
    pub(crate) extent: Option<vk::Extent2D>,
    /// What the pass declared (one merged use per resource), for [`Self::check`].
    pub(crate) uses: &'a [ResourceUse],
    /// The first binding that does not match a declaration (debug builds).
    pub(crate) violation: Option<Violation>,
    /// What the graphics pipelines the pass bound hand the clipper.
    pub(crate) drew: super::statistics::Drew,
    /// The pipelines bound so far, each once ([`super::Executor::pass_pipelines`]): the
    /// executor's own list for the pass, cleared before it records (no allocation per frame).
    pub(crate) bound: &'a mut Vec<vk::Pipeline>,
}

/// A binding that its pass did not declare, or declared with another access.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Violation {
    pub resource: ResourceId,
    /// How it was bound ("a sampled image", …).
    pub bound_as: &'static str,
    /// Whether the pass declared the resource at all.
    pub declared: bool,
}

/// What a binding needs of the pass's declared use: access bits (any of them) and, for images,
/// the layout the descriptor or command names.
#[derive(Clone, Copy)]
struct Need {
    what: &'static str,
    access: vk::AccessFlags2,
    layout: Option<vk::ImageLayout>,
}

const SAMPLED: Need = Need { what: "a sampled image", access: vk::AccessFlags2::SHADER_SAMPLED_READ, layout: Some(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL) };
const STORAGE_IMAGE: Need = Need {
    what: "a storage image",
    access: vk::AccessFlags2::from_raw(vk::AccessFlags2::SHADER_STORAGE_READ.as_raw() | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()),
    layout: Some(vk::ImageLayout::GENERAL),
};
const STORAGE_BUFFER: Need = Need { what: "a storage buffer", layout: None, ..STORAGE_IMAGE };
const UNIFORM: Need = Need { what: "a uniform buffer", access: vk::AccessFlags2::UNIFORM_READ, layout: None };
const VERTEX: Need = Need { what: "a vertex buffer", access: vk::AccessFlags2::VERTEX_ATTRIBUTE_READ, layout: None };
const COPY_SRC_IMAGE: Need = Need { what: "a transfer source image", access: vk::AccessFlags2::TRANSFER_READ, layout: Some(vk::ImageLayout::TRANSFER_SRC_OPTIMAL) };
const COPY_DST_IMAGE: Need = Need { what: "a transfer destination image", access: vk::AccessFlags2::TRANSFER_WRITE, layout: Some(vk::ImageLayout::TRANSFER_DST_OPTIMAL) };
const COPY_SRC_BUFFER: Need = Need { what: "a transfer source buffer", access: vk::AccessFlags2::TRANSFER_READ, layout: None };
const COPY_DST_BUFFER: Need = Need { what: "a transfer destination buffer", access: vk::AccessFlags2::TRANSFER_WRITE, layout: None };

impl<'a, F> PassContext<'a, F> {
    /// The frame's state handed to `Executor::record` (time, camera, exposure parameters ...).
    pub fn frame(&self) -> &'a F {
        self.frame
    }

    /// In debug builds, notes the first graph resource bound without a matching declaration
    /// (the executor then fails the frame, naming the pass and the resource). Release builds
    /// trust the declarations.
    fn check(&mut self, id: ResourceId, need: Need) {
        if !cfg!(debug_assertions) || self.violation.is_some() {
            return;
        }
        let found = self.uses.iter().find(|u| u.resource == id);
        let ok = found.is_some_and(|u| u.access.intersects(need.access) && need.layout.is_none_or(|l| l == u.layout));
        if !ok {
            self.violation = Some(Violation { resource: id, bound_as: need.what, declared: found.is_some() });
        }
    }

    /// Whether the pass stopped recording at a binding it did not declare: what follows is not
    /// recorded, so the wrong access never reaches the device (the frame fails instead).
    fn stopped(&self) -> bool {
        self.violation.is_some()
    }

    /// The render area of a raster pass.
    pub fn extent(&self) -> Option<vk::Extent2D> {
        self.extent
    }

    pub fn image_desc(&self, id: ResourceId) -> Option<&ImageDesc> {
        self.descs.get(id.0 as usize).and_then(|d| d.as_ref())
    }

    /// The raw command buffer, for recording that the safe API does not cover yet.
    pub fn command_buffer(&self) -> vk::CommandBuffer {
        self.cmd
    }

    pub fn bind_pipeline(&mut self, p: &Pipeline) {
        if self.stopped() {
            return;
        }
        self.drew.add(p.clipped);
        if !self.bound.contains(&p.pipeline) {
            self.bound.push(p.pipeline);
        }
        // SAFETY: the engine created `p` on this device; `cmd` is recording.
        unsafe { self.device.cmd_bind_pipeline(self.cmd, p.bind_point, p.pipeline) };
    }

    pub fn push_constants<T: Copy>(&mut self, p: &Pipeline, stages: vk::ShaderStageFlags, data: &T) {
        if self.stopped() {
            return;
        }
        // SAFETY: `T` is plain Copy data; the layout declares a push range covering it.
        let bytes = unsafe { std::slice::from_raw_parts(data as *const T as *const u8, std::mem::size_of::<T>()) };
        unsafe { self.device.cmd_push_constants(self.cmd, p.layout, stages, 0, bytes) };
    }

    /// Pushes descriptors for set 0 of `p`'s layout (created with the push-descriptor flag).
    pub fn push_bindings(&mut self, p: &Pipeline, bindings: &[Binding]) {
        let n = bindings.len().min(MAX_BINDINGS);
        for b in &bindings[..n] {
            match *b {
                Binding::Sampled { image, .. } => self.check(image, SAMPLED),
                Binding::StorageImage { image, .. } => self.check(image, STORAGE_IMAGE),
                Binding::StorageBuffer { buffer, .. } => self.check(buffer, STORAGE_BUFFER),
                Binding::UniformBuffer { buffer, .. } => self.check(buffer, UNIFORM),
                Binding::ExternalUniform { .. } | Binding::ExternalStorage { .. } => {}
            }
        }
        if self.stopped() {
            return;
        }
        let mut images = [vk::DescriptorImageInfo::default(); MAX_BINDINGS];
        let mut buffers = [vk::DescriptorBufferInfo::default(); MAX_BINDINGS];
        for (i, b) in bindings[..n].iter().enumerate() {
            match *b {
                Binding::Sampled { image, sampler, .. } => {
                    images[i] = vk::DescriptorImageInfo { sampler, image_view: self.phys.views[image.0 as usize], image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL }
                }
                Binding::StorageImage { image, .. } => {
                    images[i] = vk::DescriptorImageInfo { sampler: vk::Sampler::null(), image_view: self.phys.views[image.0 as usize], image_layout: vk::ImageLayout::GENERAL }
                }
                Binding::StorageBuffer { buffer, .. } | Binding::UniformBuffer { buffer, .. } => {
                    buffers[i] = vk::DescriptorBufferInfo { buffer: self.phys.buffers[buffer.0 as usize], offset: 0, range: vk::WHOLE_SIZE }
                }
                Binding::ExternalUniform { buffer, .. } | Binding::ExternalStorage { buffer, .. } => {
                    buffers[i] = vk::DescriptorBufferInfo { buffer, offset: 0, range: vk::WHOLE_SIZE }
                }
            }
        }
        let mut writes = [vk::WriteDescriptorSet::default(); MAX_BINDINGS];
        for (i, b) in bindings[..n].iter().enumerate() {
            let (binding, ty) = match *b {
                Binding::Sampled { binding, .. } => (binding, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
                Binding::StorageImage { binding, .. } => (binding, vk::DescriptorType::STORAGE_IMAGE),
                Binding::StorageBuffer { binding, .. } | Binding::ExternalStorage { binding, .. } => (binding, vk::DescriptorType::STORAGE_BUFFER),
                Binding::UniformBuffer { binding, .. } | Binding::ExternalUniform { binding, .. } => (binding, vk::DescriptorType::UNIFORM_BUFFER),
            };
            let w = vk::WriteDescriptorSet::default().dst_binding(binding).descriptor_type(ty);
            writes[i] = match ty {
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER | vk::DescriptorType::STORAGE_IMAGE => w.image_info(std::slice::from_ref(&images[i])),
                _ => w.buffer_info(std::slice::from_ref(&buffers[i])),
            };
        }
        // SAFETY: the descriptor infos live on this stack frame for the duration of the call.
        unsafe { self.push.cmd_push_descriptor_set(self.cmd, p.bind_point, p.layout, 0, &writes[..n]) };
    }

    pub fn bind_vertex_buffer(&mut self, buffer: vk::Buffer) {
        if self.stopped() {
            return;
        }
        // SAFETY: a live buffer with vertex usage, owned by the engine.
        unsafe { self.device.cmd_bind_vertex_buffers(self.cmd, 0, &[buffer], &[0]) };
    }

    /// Binds a graph buffer (declared `VertexBuffer` by this pass) as vertex buffer 0.
    pub fn bind_graph_vertex_buffer(&mut self, buffer: ResourceId) {
        self.check(buffer, VERTEX);
        if self.stopped() {
            return;
        }
        self.bind_vertex_buffer(self.phys.buffers[buffer.0 as usize]);
    }

    pub fn bind_index_buffer(&mut self, buffer: vk::Buffer, index_type: vk::IndexType) {
        if self.stopped() {
            return;
        }
        // SAFETY: a live buffer with index usage, owned by the engine.
        unsafe { self.device.cmd_bind_index_buffer(self.cmd, buffer, 0, index_type) };
    }

    /// Restricts the following draws to the rectangle (x, y, width, height) of the render area:
    /// viewport and scissor both, depth range [0, 1]. A cube capture draws its six faces side
    /// by side this way.
    pub fn set_viewport(&mut self, x: u32, y: u32, width: u32, height: u32) {
        if self.stopped() {
            return;
        }
        let viewport = vk::Viewport { x: x as f32, y: y as f32, width: width as f32, height: height as f32, min_depth: 0.0, max_depth: 1.0 };
        let scissor = vk::Rect2D { offset: vk::Offset2D { x: x as i32, y: y as i32 }, extent: vk::Extent2D { width, height } };
        // SAFETY: viewport and scissor are dynamic state of every pipeline the engine makes.
        unsafe {
            self.device.cmd_set_viewport(self.cmd, 0, &[viewport]);
            self.device.cmd_set_scissor(self.cmd, 0, &[scissor]);
        }
    }

    pub fn draw(&mut self, vertices: u32, instances: u32) {
        if self.stopped() {
            return;
        }
        // SAFETY: inside the dynamic-rendering scope the executor opened.
        unsafe { self.device.cmd_draw(self.cmd, vertices, instances, 0, 0) };
    }

    /// `instances` instances from `first_instance` (gl_InstanceIndex counts from it).
    pub fn draw_instances(&mut self, vertices: u32, instances: u32, first_instance: u32) {
        if self.stopped() {
            return;
        }
        // SAFETY: as for `draw`.
        unsafe { self.device.cmd_draw(self.cmd, vertices, instances, 0, first_instance) };
    }

    pub fn draw_indexed(&mut self, indices: u32, instances: u32) {
        if self.stopped() {
            return;
        }
        // SAFETY: as for `draw`.
        unsafe { self.device.cmd_draw_indexed(self.cmd, indices, instances, 0, 0, 0) };
    }

    /// Orders the compute shader writes recorded so far in this pass before the compute shader
    /// reads and writes that follow: for passes that dispatch several times over their own
    /// storage (a bitonic sort's stages). Between passes the planner places barriers itself.
    pub fn compute_barrier(&mut self) {
        if self.stopped() {
            return;
        }
        let barrier = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
            .dst_access_mask(vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE);
        let dep = vk::DependencyInfo::default().memory_barriers(std::slice::from_ref(&barrier));
        // SAFETY: a plain global memory barrier outside any render pass instance.
        unsafe { self.device.cmd_pipeline_barrier2(self.cmd, &dep) };
    }

    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        if self.stopped() {
            return;
        }
        // SAFETY: a compute pipeline was bound by the caller.
        unsafe { self.device.cmd_dispatch(self.cmd, x, y, z) };
    }

    fn image_extent(&self, id: ResourceId) -> vk::Extent3D {
        self.image_desc(id).map(|d| d.extent).unwrap_or_default()
    }

    fn color_layers(&self, id: ResourceId) -> vk::ImageSubresourceLayers {
        let d = self.image_desc(id);
        vk::ImageSubresourceLayers::default()
            .aspect_mask(d.map(|d| d.aspect()).unwrap_or(vk::ImageAspectFlags::COLOR))
            .mip_level(0)
            .base_array_layer(0)
            .layer_count(d.map(|d| d.array_layers).unwrap_or(1))
    }

    /// Copies mip 0 of an image (declared `TransferSrc`) into a buffer (declared `TransferDst`),
    /// tightly packed.
    pub fn copy_image_to_buffer(&mut self, image: ResourceId, buffer: ResourceId) {
        self.check(image, COPY_SRC_IMAGE);
        self.check(buffer, COPY_DST_BUFFER);
        if self.stopped() {
            return;
        }
        let region = vk::BufferImageCopy::default().image_subresource(self.color_layers(image)).image_extent(self.image_extent(image));
        // SAFETY: both resources are bound and in the layouts the planner transitioned to.
        unsafe {
            self.device.cmd_copy_image_to_buffer(
                self.cmd,
                self.phys.images[image.0 as usize],
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.phys.buffers[buffer.0 as usize],
                &[region],
            )
        };
    }

    /// Copies mip 0 of an image (declared `TransferSrc`) into another of the same size and
    /// format (declared `TransferDst`): `vkCmdCopyImage`, the bench's yardstick.
    pub fn copy_image(&mut self, src: ResourceId, dst: ResourceId) {
        self.check(src, COPY_SRC_IMAGE);
        self.check(dst, COPY_DST_IMAGE);
        if self.stopped() {
            return;
        }
        let region = vk::ImageCopy::default()
            .src_subresource(self.color_layers(src))
            .dst_subresource(self.color_layers(dst))
            .extent(self.image_extent(src));
        // SAFETY: both images are bound and in the transfer layouts the planner transitioned to.
        unsafe {
            self.device.cmd_copy_image(
                self.cmd,
                self.phys.images[src.0 as usize],
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.phys.images[dst.0 as usize],
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Copies a whole buffer (declared `TransferSrc`) into another (declared `TransferDst`).
    pub fn copy_buffer(&mut self, src: ResourceId, dst: ResourceId) {
        self.check(src, COPY_SRC_BUFFER);
        self.check(dst, COPY_DST_BUFFER);
        if self.stopped() {
            return;
        }
        let size = self.buffer_sizes[src.0 as usize].min(self.buffer_sizes[dst.0 as usize]);
        let region = vk::BufferCopy::default().size(size);
        // SAFETY: both buffers are bound for this frame.
        unsafe { self.device.cmd_copy_buffer(self.cmd, self.phys.buffers[src.0 as usize], self.phys.buffers[dst.0 as usize], &[region]) };
    }

    /// Fills a buffer (declared `ClearDst`) with a repeated 32-bit word.
    pub fn fill_buffer(&mut self, buffer: ResourceId, word: u32) {
        self.check(buffer, COPY_DST_BUFFER);
        if self.stopped() {
            return;
        }
        // SAFETY: the buffer is bound for this frame.
        unsafe { self.device.cmd_fill_buffer(self.cmd, self.phys.buffers[buffer.0 as usize], 0, vk::WHOLE_SIZE, word) };
    }

    /// Blits mip 0 of `src` (declared `BlitSrc`) onto `dst` (declared `BlitDst`), scaling
    /// and converting formats (for example RGBA8 onto a BGRA8 swapchain image).
    pub fn blit(&mut self, src: ResourceId, dst: ResourceId) {
        self.check(src, COPY_SRC_IMAGE);
        self.check(dst, COPY_DST_IMAGE);
        if self.stopped() {
            return;
        }
        let corner = |e: vk::Extent3D| vk::Offset3D { x: e.width as i32, y: e.height as i32, z: 1 };
        let region = vk::ImageBlit::default()
            .src_subresource(self.color_layers(src))
            .src_offsets([vk::Offset3D::default(), corner(self.image_extent(src))])
            .dst_subresource(self.color_layers(dst))
            .dst_offsets([vk::Offset3D::default(), corner(self.image_extent(dst))]);
        // SAFETY: both images are bound and in transfer layouts as planned.
        unsafe {
            self.device.cmd_blit_image(
                self.cmd,
                self.phys.images[src.0 as usize],
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.phys.images[dst.0 as usize],
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
                vk::Filter::LINEAR,
            )
        };
    }
}
