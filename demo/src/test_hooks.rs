//! Test-only hooks, read from the environment; never set them outside the tests.
//!
//! `WHITEOUT_TEST_LEAK_BUFFER=1` leaks one GPU buffer right after the context is made, so the
//! context's final report (taken after `vkDestroyDevice`) holds a validation error: the
//! undestroyed buffer and gpu-allocator's live allocation. `demo/tests/cli.rs` uses it to check
//! that `capture` and `tonemap` write nothing when validation fails at the very end.
use anyhow::Result;
use whiteout_engine::context::Context;

pub fn leak_a_buffer_if_asked(ctx: &Context) -> Result<()> {
    if std::env::var("WHITEOUT_TEST_LEAK_BUFFER").as_deref() != Ok("1") {
        return Ok(());
    }
    let usage = ash::vk::BufferUsageFlags::STORAGE_BUFFER;
    let buffer = whiteout_engine::memory::Buffer::new(ctx, "leaked_by_WHITEOUT_TEST_LEAK_BUFFER", 256, usage, gpu_allocator::MemoryLocation::GpuOnly)?;
    std::mem::forget(buffer);
    Ok(())
}
