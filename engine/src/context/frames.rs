//! Command buffers for frames: record, submit (optionally waiting on / signalling swapchain
//! semaphores), wait.
use super::device::Context;
use crate::error::{vk_err, Result};
use ash::vk;

/// A command buffer and the fence that tells when its last submission finished.
pub struct FrameSlot {
    pub cmd: vk::CommandBuffer,
    pub fence: vk::Fence,
}

impl Context {
    /// The render graph executor's view of this device.
    pub fn gpu(&self) -> rendergraph::executor::Gpu<'_> {
        rendergraph::executor::Gpu {
            device: &self.device,
            push_descriptor: &self.push_descriptor,
            debug_utils: self.debug_utils(),
            timestamp_period_ns: self.timestamp_period_ns(),
            pipeline_statistics: self.has_pipeline_statistics(),
        }
    }

    pub fn frame_slot(&self, name: &str) -> Result<FrameSlot> {
        if self.is_null() {
            return Err(crate::error::EngineError::NoDevice(" (the null device plans frames but records none; drop --null or name a real --device)".into()));
        }
        let alloc = vk::CommandBufferAllocateInfo::default().command_pool(self.pool).command_buffer_count(1);
        // SAFETY: the pool belongs to this device; the slot is destroyed with `destroy_frame_slot`.
        unsafe {
            let cmd = self.device.allocate_command_buffers(&alloc).map_err(vk_err("vkAllocateCommandBuffers"))?[0];
            let fence = self
                .device
                .create_fence(&vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED), None)
                .map_err(vk_err("vkCreateFence"))?;
            self.set_name(cmd, name);
            Ok(FrameSlot { cmd, fence })
        }
    }

    /// Waits for the slot's last submission, then begins recording into it. The fence stays
    /// signalled until `submit_frame`, so a frame abandoned on an error never leaves a wait
    /// that cannot end.
    pub fn begin_frame(&self, slot: &FrameSlot) -> Result<()> {
        self.wait_frame(slot)?;
        // SAFETY: the fence wait above guarantees the command buffer is no longer in use.
        unsafe {
            self.device.reset_command_buffer(slot.cmd, vk::CommandBufferResetFlags::empty()).map_err(vk_err("vkResetCommandBuffer"))?;
            let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            self.device.begin_command_buffer(slot.cmd, &begin).map_err(vk_err("vkBeginCommandBuffer"))
        }
    }

    /// Ends recording and submits. `wait` is a semaphore with the stages that wait on it.
    pub fn submit_frame(&self, slot: &FrameSlot, wait: Option<(vk::Semaphore, vk::PipelineStageFlags2)>, signal: Option<vk::Semaphore>) -> Result<()> {
        // Options as slices rather than Vecs: submitting a frame must not allocate.
        let waits = wait.map(|(s, stage)| vk::SemaphoreSubmitInfo::default().semaphore(s).stage_mask(stage));
        let signals = signal.map(|s| vk::SemaphoreSubmitInfo::default().semaphore(s).stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS));
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(slot.cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(waits.as_slice())
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(signals.as_slice())];
        // SAFETY: the command buffer was recorded by `begin_frame` + the executor.
        unsafe {
            self.device.end_command_buffer(slot.cmd).map_err(vk_err("vkEndCommandBuffer"))?;
            self.device.reset_fences(&[slot.fence]).map_err(vk_err("vkResetFences"))?;
            self.device.queue_submit2(self.queue, &submit, slot.fence).map_err(vk_err("vkQueueSubmit2"))
        }
    }

    pub fn wait_frame(&self, slot: &FrameSlot) -> Result<()> {
        // SAFETY: a live fence of this device.
        unsafe { self.device.wait_for_fences(&[slot.fence], true, u64::MAX) }.map_err(vk_err("vkWaitForFences"))
    }

    pub fn destroy_frame_slot(&self, slot: FrameSlot) {
        // SAFETY: waits before freeing.
        unsafe {
            let _ = self.device.wait_for_fences(&[slot.fence], true, u64::MAX);
            self.device.destroy_fence(slot.fence, None);
            self.device.free_command_buffers(self.pool, &[slot.cmd]);
        }
    }

    pub fn semaphore(&self) -> Result<vk::Semaphore> {
        // SAFETY: valid create info; the caller destroys it with `destroy_semaphore`.
        unsafe { self.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }.map_err(vk_err("vkCreateSemaphore"))
    }

    pub fn destroy_semaphore(&self, s: vk::Semaphore) {
        // SAFETY: the caller guarantees the semaphore is idle.
        unsafe { self.device.destroy_semaphore(s, None) };
    }
}
