//! The lighting pass declares the float controls its device supports
//! (`RoundingModeRTE`, `SignedZeroInfNanPreserve` for float32), which the
//! precision model's tighter rules assume: a renderer on the test device
//! declares what the device reports, the compiled SPIR-V carries exactly
//! those execution modes, and a renderer asked for none has none.
use deferlight_test_support as common;

use std::path::Path;

use deferlight::renderer::features::FloatControls;
use deferlight::renderer::shaders::{contraction, ShaderCache};
use deferlight::renderer::{RenderOptions, Renderer, RendererConfig};
use deferlight::scene;

const OP_EXECUTION_MODE: u32 = 16;
const OP_CAPABILITY: u32 = 17;
const ROUNDING_MODE_RTE: u32 = 4462;
const SIGNED_ZERO_INF_NAN_PRESERVE: u32 = 4461;
const CAP_ROUNDING_MODE_RTE: u32 = 4467;
const CAP_SIGNED_ZERO_INF_NAN_PRESERVE: u32 = 4466;

/// Which of the two modes (for 32-bit floats) `words` declares, each with
/// its capability.
fn declared(words: &[u32]) -> FloatControls {
    let mut modes = Vec::new();
    let mut caps = Vec::new();
    for (_, op, inst) in contraction::instructions(words) {
        if op == OP_EXECUTION_MODE && inst.len() >= 4 && inst[3] == 32 {
            modes.push(inst[2]);
        } else if op == OP_CAPABILITY && inst.len() >= 2 {
            caps.push(inst[1]);
        }
    }
    let rte = modes.contains(&ROUNDING_MODE_RTE);
    let preserve = modes.contains(&SIGNED_ZERO_INF_NAN_PRESERVE);
    assert_eq!(
        rte,
        caps.contains(&CAP_ROUNDING_MODE_RTE),
        "RTE mode without its capability"
    );
    assert_eq!(
        preserve,
        caps.contains(&CAP_SIGNED_ZERO_INF_NAN_PRESERVE),
        "preserve mode without its capability"
    );
    FloatControls {
        rounding_rte: rte,
        inf_nan_preserve: preserve,
    }
}

#[test]
fn the_lighting_pass_declares_what_the_device_supports() {
    common::with_gpu("float_controls_declared", |ctx| {
        let device = FloatControls::of(ctx);
        if common::is_lavapipe(ctx) {
            // lavapipe reports both for float32 (so the rest of this test
            // sees them declared, not only absent).
            assert_eq!(device, FloatControls::ALL, "lavapipe's float controls");
        }
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests/fog_linear.json");
        let scene = scene::load(&path).expect("scene");
        let cache = ShaderCache::new();
        let mut frames = Vec::new();
        for asked in [None, Some(FloatControls::NONE)] {
            let config = RendererConfig {
                float_controls: asked,
                ..Default::default()
            };
            let mut r = Renderer::with_config(ctx, &scene, &config).expect("renderer");
            let f = r.features().clone();
            let want = asked.unwrap_or(device);
            assert_eq!(f.float_controls(), want);
            let words = cache.compile("shade.comp", &f.defines()).expect("compiles");
            assert_eq!(declared(&words), want, "the SPIR-V's execution modes");
            frames.push(r.render(RenderOptions::default()).expect("frame").pixels);
        }
        if common::is_lavapipe(ctx) {
            // Measured on every shipped and test scene in four modes
            // (tools/render-all.sh): lavapipe already rounds to nearest and
            // keeps infinities, so the declarations change no bit.
            assert!(
                frames[0] == frames[1],
                "declaring the float controls changed lavapipe's pixels"
            );
        }
    });
}
