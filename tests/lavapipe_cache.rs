//! Lavapipe at a non-default `LP_NATIVE_VECTOR_WIDTH` with Mesa's default
//! shader cache, which Mesa 22.3 shares between widths (the heap corruption
//! of docs/lavapipe.md): `Context::new` refuses it with an error that names
//! the variables, and accepts it once `use_cache_for_width` has given the
//! width a cache folder of its own.
//!
//! One test in its own binary, so that it can set the environment before
//! the process loads Vulkan (no other thread reads it then).
use deferlight_test_support as common;

use deferlight::vk::lavapipe::{self, ENV_CACHE_DIR, ENV_CACHE_DISABLE, ENV_VECTOR_WIDTH};
use deferlight::vk::{Context, ContextOptions, Validation};

#[test]
fn a_width_sharing_the_default_cache_is_refused_then_given_its_own() {
    let cache = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("lavapipe-cache-test");
    // SAFETY: the only test of this binary, before its first Vulkan call.
    unsafe {
        std::env::remove_var(ENV_CACHE_DIR);
        std::env::remove_var("MESA_GLSL_CACHE_DIR");
        std::env::remove_var(ENV_CACHE_DISABLE);
        std::env::remove_var("MESA_GLSL_CACHE_DISABLE");
        std::env::set_var("XDG_CACHE_HOME", &cache);
        std::env::set_var(ENV_VECTOR_WIDTH, "128");
    }
    let options = ContextOptions {
        validation: Validation::Required,
        device_name: Some("llvmpipe".into()),
    };
    match Context::new(&options) {
        Ok(ctx) => panic!(
            "{} at 128 bits with the default shader cache was accepted",
            ctx.device_name()
        ),
        Err(e) => {
            let text = e.to_string();
            if !text.contains(ENV_VECTOR_WIDTH) {
                // No lavapipe here: nothing this test can check.
                assert!(!common::gpu_required(), "no lavapipe device: {text}");
                eprintln!("SKIPPED: no lavapipe: {text}");
                return;
            }
            assert!(
                text.contains("LP_NATIVE_VECTOR_WIDTH=128") && text.contains(ENV_CACHE_DIR),
                "{text}"
            );
        }
    }
    // SAFETY: as above; the refused context is gone and started no thread
    // that outlives it.
    let change = unsafe { lavapipe::use_cache_for_width() }.expect("a change");
    assert_eq!(change.0, ENV_CACHE_DIR);
    assert_eq!(
        std::path::PathBuf::from(&change.1),
        cache.join("deferlight").join("lavapipe-128-bits")
    );
    assert!(lavapipe::shared_cache_width().is_none());
    let ctx = Context::new(&options).expect("lavapipe with its own cache folder");
    assert!(
        ctx.device_name().contains("128 bits"),
        "{}",
        ctx.device_name()
    );
}
