//! The test harness itself: the validation log really catches what the GPU
//! tests rely on it to catch. A leaked buffer must show up as a message at
//! device destruction, so "zero messages" in the other tests means something.
use deferlight_test_support as common;

use ash::vk;
use deferlight::vk::{Buffer, Context, ContextOptions, Validation};
use gpu_allocator::MemoryLocation;

#[test]
fn a_leaked_buffer_is_reported_at_device_destruction() {
    let options = ContextOptions {
        validation: Validation::Required,
        device_name: None,
    };
    common::lavapipe_cache_for_width();
    let ctx = match Context::new(&options) {
        Ok(c) => c,
        Err(e) if !common::gpu_required() => {
            eprintln!("SKIPPED: a_leaked_buffer_is_reported_at_device_destruction: {e}");
            return;
        }
        Err(e) => panic!("no Vulkan device with validation, and CI/REQUIRE_GPU is set: {e}"),
    };
    let log = ctx.validation_log();
    let buffer = Buffer::new(
        &ctx,
        "deliberately.leaked",
        256,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
        MemoryLocation::CpuToGpu,
    )
    .expect("buffer");
    assert!(
        log.is_empty(),
        "no message before the leak: {:?}",
        log.messages()
    );
    std::mem::forget(buffer);
    drop(ctx);
    let messages = log.messages();
    println!("{}", messages.join("\n"));
    assert!(
        messages
            .iter()
            .any(|m| m.contains("VkBuffer") && m.contains("deliberately.leaked")),
        "the leaked buffer was not reported: {messages:?}"
    );
}
