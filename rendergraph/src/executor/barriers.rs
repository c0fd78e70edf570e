//! Turns a planned [`BarrierBatch`] into one `vkCmdPipelineBarrier2`, reusing scratch vectors so
//! that recording a frame allocates nothing after warm-up.
use super::resources::{full_range, Physical};
use crate::BarrierBatch;
use ash::vk;

#[derive(Default)]
pub(crate) struct BarrierScratch {
    images: Vec<vk::ImageMemoryBarrier2<'static>>,
    buffers: Vec<vk::BufferMemoryBarrier2<'static>>,
    memory: Vec<vk::MemoryBarrier2<'static>>,
}

impl BarrierScratch {
    /// Records `batch` as a single barrier command; records nothing for an empty batch.
    pub fn record(&mut self, device: &ash::Device, cmd: vk::CommandBuffer, batch: &BarrierBatch, phys: &Physical) {
        if batch.is_empty() {
            return;
        }
        self.images.clear();
        self.buffers.clear();
        self.memory.clear();
        for b in &batch.images {
            self.images.push(
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .old_layout(b.old_layout)
                    .new_layout(b.new_layout)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .image(phys.images[b.image.0 as usize])
                    .subresource_range(full_range(b.aspect)),
            );
        }
        for b in &batch.buffers {
            self.buffers.push(
                vk::BufferMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .buffer(phys.buffers[b.buffer.0 as usize])
                    .offset(0)
                    .size(vk::WHOLE_SIZE),
            );
        }
        for b in &batch.memory {
            self.memory.push(
                vk::MemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access),
            );
        }
        let dep = vk::DependencyInfo::default()
            .image_memory_barriers(&self.images)
            .buffer_memory_barriers(&self.buffers)
            .memory_barriers(&self.memory);
        // SAFETY: every handle in the batch is a live object bound for this frame.
        unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
    }
}
