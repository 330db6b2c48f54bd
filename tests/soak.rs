//! A short soak of the engine path (`examples/soak.rs`): 120 frames with two
//! in flight, a light edit every 3 frames and a resize every 5, on the tiled
//! many-light scene at 64×48 / 80×56. Between the first sample after warm-up
//! and the last (frames with the same history), live Vulkan objects, live
//! allocations, allocated device memory and live Rust heap bytes do not grow
//! at all, resident memory stays within its tolerance, and the validation
//! layer stays silent.
mod common;
#[path = "../examples/soak.rs"]
mod soak;

use std::path::Path;

/// Resident memory may move by a few pages between samples for reasons
/// outside the crate (the heap's free lists, the validation layer's
/// bookkeeping, lazily touched pages), so it gets a small tolerance; objects,
/// device memory and the Rust heap get none.
const RSS_TOLERANCE: u64 = 4 << 20;

/// A known defect, not a property of lavapipe: in tiled many-light mode each
/// dispatch of the lighting pipeline makes llvmpipe (Mesa 22.3) build and
/// keep new shader code, about 390 KiB a frame, while GL mode and brute
/// force grow 0 (docs/experiments/llvmpipe-128.md, issue 25, open). This
/// allowance lets that leak pass and goes when it is fixed; the heap count
/// above still holds the crate's side at zero.
const LAVAPIPE_RSS_PER_FRAME: u64 = 640 << 10;

#[test]
fn the_engine_path_grows_nothing_over_many_frames() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = soak::default_scene(root);
    let run = common::with_gpu("soak", |ctx| {
        let lavapipe = ctx.device_name().starts_with("llvmpipe");
        (soak::soak(ctx, &scene, 120), lavapipe)
    });
    let Some((report, lavapipe)) = run else {
        return;
    };
    let (a, b) = (report.first, report.last);
    eprintln!(
        "soak: {} frames\n  first {a:?}\n  last  {b:?}",
        report.frames
    );
    assert!(b.frame > a.frame, "two samples");
    assert_eq!(b.live_objects, a.live_objects, "live Vulkan objects grew");
    assert_eq!(b.allocations, a.allocations, "live allocations grew");
    assert_eq!(b.allocated_bytes, a.allocated_bytes, "device memory grew");
    assert_eq!(b.blocks, a.blocks, "the allocator's memory blocks grew");
    assert_eq!(b.heap_bytes, a.heap_bytes, "the Rust heap grew");
    let driver = if lavapipe {
        LAVAPIPE_RSS_PER_FRAME * (b.frame - a.frame) as u64
    } else {
        0
    };
    assert!(
        b.rss_bytes <= a.rss_bytes + RSS_TOLERANCE + driver,
        "resident memory grew by {} KiB (allowed {} KiB)",
        (b.rss_bytes - a.rss_bytes) / 1024,
        (RSS_TOLERANCE + driver) / 1024
    );
}
