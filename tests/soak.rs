//! A soak of the engine path (`examples/soak.rs`) in every light mode: GL
//! mode (`assets/tests/spot.json`), and many-light mode by brute force and
//! tiled (`assets/tests/many_lights.json`), each with the specialized and
//! the general pipeline, one after the other in this one test (resident
//! memory is the process's). Each runs 300 frames with two in
//! flight, a light edit every 3 frames and a resize every 5, at 64×48 /
//! 80×56. Between the first sample after warm-up and the last (frames with
//! the same history), the live Vulkan objects of each kind (buffers and
//! images, pipelines, descriptor pools and sets, samplers, buffer views),
//! live allocations, device memory and the driver's executable mappings do
//! not grow at all; the Rust heap and resident memory stay within
//! allowances measured on correct runs; the validation layer stays silent.
use deferlight_test_support as common;
#[path = "../examples/soak.rs"]
mod soak;

use std::path::Path;

/// Frames per mode.
const FRAMES: usize = 300;

/// The Rust heap may grow by a table's doubling: gpu-allocator's chunk map
/// (a hash map of 88-byte entries) goes from 32 to 64 buckets, 2,848
/// bytes, in some runs, as resizes churn its chunk ids. Measured
/// (`cargo run --release --example soak -- 400`, five runs, and `-- 1000`):
/// 2,848 or 5,696 bytes in one mode of a run, none more
/// (docs/lavapipe.md). 16 KiB leaves room for five doublings; a leak of one
/// 64-byte allocation a frame still exceeds it over the 270 sampled frames.
const HEAP_TOLERANCE: usize = 16 << 10;

/// Resident memory moves by a few pages between samples for reasons outside
/// the crate (the heap's free lists, lazily touched pages): at most 104 KiB
/// measured over 360 to 1,950 frames in every mode after the tiled-mode fix
/// (docs/lavapipe.md). One page a frame, or the 395 KiB a frame tiled mode
/// leaked before, exceeds it.
const RSS_TOLERANCE: u64 = 1 << 20;

#[test]
fn every_light_mode_grows_nothing_over_many_frames() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reports = common::with_gpu("soak", |ctx| {
        soak::MODES
            .iter()
            .map(|mode| {
                let scene = soak::mode_scene(root, mode);
                (
                    *mode,
                    soak::soak(ctx, &scene, soak::mode_kind(mode), FRAMES),
                )
            })
            .collect::<Vec<_>>()
    });
    let Some(reports) = reports else {
        return;
    };
    let mut failures = Vec::new();
    for (mode, report) in &reports {
        let (a, b) = (report.first, report.last);
        eprintln!(
            "soak {mode}: {} frames\n  first {a:?}\n  last  {b:?}",
            report.frames
        );
        assert!(b.frame > a.frame, "two samples");
        let mut growth = a.growth(&b);
        growth.retain(|g| !g.starts_with("heap bytes"));
        if b.heap_bytes > a.heap_bytes + HEAP_TOLERANCE {
            growth.push(format!(
                "heap bytes: {} -> {} (allowed {HEAP_TOLERANCE} more)",
                a.heap_bytes, b.heap_bytes
            ));
        }
        if b.rss_bytes > a.rss_bytes + RSS_TOLERANCE {
            growth.push(format!(
                "resident memory grew {} KiB (allowed {} KiB)",
                (b.rss_bytes - a.rss_bytes) / 1024,
                RSS_TOLERANCE / 1024
            ));
        }
        failures.extend(growth.into_iter().map(|g| format!("{mode}: {g}")));
    }
    assert!(failures.is_empty(), "grew:\n{}", failures.join("\n"));
}
