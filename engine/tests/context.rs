//! The Vulkan context on lavapipe (or whatever device CI has), always under validation.
mod support;
use ash::vk;
use whiteout_engine::context::{Context, ContextDesc};

fn validated() -> Context {
    Context::new(&ContextDesc { validation: true, device: None }).expect("a Vulkan 1.3 device with validation layers")
}

#[test]
fn context_comes_up_with_validation_and_no_messages() {
    let ctx = validated();
    assert!(ctx.validation);
    assert!(!ctx.device_name.is_empty());
    assert!(ctx.timestamp_period_ns() > 0.0);
    let counts = ctx.validation_counts();
    assert_eq!((counts.errors, counts.warnings), (0, 0), "{:?}", ctx.validation_messages());
    support::finish_clean(ctx);
}

#[test]
fn provoked_validation_error_is_counted_once() {
    let ctx = validated();
    // A zero-sized buffer violates VUID-VkBufferCreateInfo-size-00912.
    let info = vk::BufferCreateInfo::default().size(0).usage(vk::BufferUsageFlags::TRANSFER_DST);
    // SAFETY: deliberately invalid create info; the validation layer reports it before the driver.
    let buffer = unsafe { ctx.device.create_buffer(&info, None) };
    if let Ok(b) = buffer {
        // SAFETY: destroying what was (possibly) created.
        unsafe { ctx.device.destroy_buffer(b, None) };
    }
    let counts = ctx.validation_counts();
    assert_eq!(counts.errors, 1, "{:?}", ctx.validation_messages());
    assert!(ctx.validation_messages()[0].contains("VUID-VkBufferCreateInfo-size-00912"), "{:?}", ctx.validation_messages());
    // Teardown adds nothing: the final report holds that one error and no other message.
    let report = ctx.finish();
    assert_eq!((report.counts.errors, report.counts.warnings, report.messages.len()), (1, 0, 1), "{:?}", report.messages);
}

#[test]
fn unknown_device_name_lists_the_available_ones() {
    let err = Context::new(&ContextDesc { validation: false, device: Some("no-such-gpu-xyz".into()) }).err().expect("must fail");
    let text = err.to_string();
    assert!(text.contains("no-such-gpu-xyz") && text.contains("available: ["), "{text}");
}

/// Synchronization validation is on: a transfer write followed by a transfer read of the same
/// buffer with no barrier between them is reported as a read-after-write hazard (a
/// SYNC-HAZARD message, not merely any message); the same two commands with the barrier are
/// clean.
#[test]
fn synchronization_validation_reports_a_missing_barrier() {
    use gpu_allocator::MemoryLocation;
    use whiteout_engine::memory::Buffer;
    let ctx = validated();
    let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
    let (a, b) = (Buffer::new(&ctx, "hazard_src", 256, usage, MemoryLocation::GpuOnly).unwrap(), Buffer::new(&ctx, "hazard_dst", 256, usage, MemoryLocation::GpuOnly).unwrap());
    let record = |with_barrier: bool| {
        ctx.submit_and_wait("hazard", |cmd| {
            // SAFETY: both buffers are live transfer buffers of this device; `cmd` is recording.
            unsafe {
                ctx.device.cmd_fill_buffer(cmd, a.buffer, 0, vk::WHOLE_SIZE, 7);
                if with_barrier {
                    let m = vk::MemoryBarrier2::default()
                        .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
                        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                        .dst_stage_mask(vk::PipelineStageFlags2::COPY)
                        .dst_access_mask(vk::AccessFlags2::TRANSFER_READ);
                    ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(std::slice::from_ref(&m)));
                }
                ctx.device.cmd_copy_buffer(cmd, a.buffer, b.buffer, &[vk::BufferCopy::default().size(256)]);
            }
        })
        .unwrap();
    };
    record(true);
    let c = ctx.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "with the barrier: {:?}", ctx.validation_messages());
    record(false);
    let messages = ctx.validation_messages();
    assert!(messages.iter().any(|m| m.contains("SYNC-HAZARD-READ-AFTER-WRITE") && m.contains("hazard_src")), "no hazard reported without the barrier: {messages:?}");
}
