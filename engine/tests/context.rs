//! The Vulkan context on lavapipe (or whatever device CI has), always under validation.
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
}

#[test]
fn unknown_device_name_lists_the_available_ones() {
    let err = Context::new(&ContextDesc { validation: false, device: Some("no-such-gpu-xyz".into()) }).err().expect("must fail");
    let text = err.to_string();
    assert!(text.contains("no-such-gpu-xyz") && text.contains("available: ["), "{text}");
}
