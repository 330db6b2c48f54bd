//! Bring your own device: an "engine" (`examples/engine/main.rs`) creates its own
//! instance (validation layer, synchronization validation, its own
//! messenger) and device with `required_vulkan13_features`, hands them to
//! `Context::from_external`, and gets pixel-identical frames to the crate's
//! own headless context, with no validation message; the crate destroys
//! neither the device nor the instance. The example program itself runs as a
//! test: deferlight's frames recorded into the engine's command buffers, a
//! light edit and a resize, the engine's read-back the same bits as a
//! blocking frame and within the portable bound of the float64 reference.
use deferlight_test_support as common;

use std::path::Path;
use std::sync::Mutex;

use crate::engine::{self, Engine};
use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides};
use deferlight::vk::Context;

#[test]
fn the_engine_example_records_edits_resizes_and_reads_back_validation_clean() {
    common::lavapipe_cache_for_width();
    match engine::run(160, 120) {
        Ok((report, messages)) => {
            eprintln!(
                "engine example: {} lit pixels, max abs {:.2e} vs float64 (portable bound {:.2e}), same bits as a blocking frame: {}, {} validation messages",
                report.covered,
                report.max_abs_error,
                report.portable_bound,
                report.identical,
                messages.len()
            );
            assert!(messages.is_empty(), "validation:\n{}", messages.join("\n"));
            assert!(report.covered > 2000, "the scene must cover the image");
            assert!(
                report.identical,
                "the engine's read-back differs from the blocking frame"
            );
            assert!(report.portable_bound <= 1e-5, "{}", report.portable_bound);
            assert!(
                report.max_abs_error <= report.portable_bound,
                "{}",
                report.max_abs_error
            );
        }
        Err(e) if common::gpu_required() => panic!("the engine example: {e}"),
        Err(e) => eprintln!("SKIPPED: {e}"),
    }
}

/// The example's engine, its validation messages going to `messages`;
/// `None` (the test skips) without a device, a failure when one is required.
pub(crate) fn engine_or_skip(messages: &Mutex<Vec<String>>) -> Option<Engine> {
    common::lavapipe_cache_for_width();
    match Engine::new(messages) {
        Ok(e) => Some(e),
        Err(e) if common::gpu_required() => panic!("the engine's device: {e}"),
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            None
        }
    }
}

#[test]
fn an_engines_own_device_renders_the_same_pixels() {
    let messages = Mutex::new(Vec::new());
    let Some(engine) = engine_or_skip(&messages) else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let small = LoadOverrides {
        width: Some(160),
        height: Some(90),
        ..Default::default()
    };
    let mut scenes = Vec::new();
    for f in [
        "assets/default.json",
        "assets/tests/many_lights.json",
        "assets/figures/warn.json",
    ] {
        scenes.push(scene::load_with(&root.join(f), &small).expect("scene"));
    }
    let external: Vec<Vec<[f32; 4]>> = {
        // SAFETY: the engine's handles belong together (its instance,
        // physical device, a device with the 1.3 features and a queue of its
        // graphics + compute family); the engine outlives the context, which
        // is dropped below; one thread submits.
        let ctx = unsafe { Context::from_external(engine.external()) }
            .expect("context on the engine's device");
        let out = scenes
            .iter()
            .map(|s| {
                let mut r = Renderer::new(&ctx, s).expect("renderer");
                r.render(RenderOptions::default()).expect("frame").pixels
            })
            .collect();
        drop(ctx);
        out
    };
    // The crate destroyed neither: the engine's device still works.
    // SAFETY: the device is valid and idle.
    unsafe { engine.device.device_wait_idle() }.expect("the engine's device survives");
    let owned: Vec<Vec<[f32; 4]>> = common::with_gpu("owned context", |ctx| {
        scenes
            .iter()
            .map(|s| {
                let mut r = Renderer::new(ctx, s).expect("renderer");
                r.render(RenderOptions::default()).expect("frame").pixels
            })
            .collect()
    })
    .expect("owned context");
    for (k, (a, b)) in external.iter().zip(&owned).enumerate() {
        assert!(
            a == b,
            "scene {k}: the external-device frame differs from the owned one"
        );
    }
    engine.destroy();
    let m = messages.lock().expect("log");
    assert!(
        m.is_empty(),
        "{} validation message(s):\n{}",
        m.len(),
        m.join("\n")
    );
}
