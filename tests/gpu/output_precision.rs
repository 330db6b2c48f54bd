//! The 8-bit output.
//!
//! - An 8-bit output ([`OutputPrecision::Unorm8`], what a PNG render uses)
//!   holds the float output's colors rounded to 8 bits: on every scene of the
//!   equivalence set each byte is within 1 of `to_u8` of the float output
//!   (Vulkan lets the device round to either neighbour; lavapipe does so
//!   near ties, e.g. under a uniform fog color: the counts are printed).
//!
//! The measurement floors (feature `bench-floors`) are tested with the lab
//! that uses them (`tools/tests/floors.rs`).
use deferlight_test_support as common;

use deferlight::renderer::output::to_u8;
use deferlight::renderer::{
    OutputPrecision, PipelineKind, RenderOptions, Renderer, RendererConfig,
};

/// The tests of this file take turns on the device.
static DEVICE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn config(pipeline: PipelineKind, output: OutputPrecision) -> RendererConfig {
    RendererConfig {
        pipeline,
        output,
        ..RendererConfig::default()
    }
}

#[test]
fn the_8_bit_output_holds_the_float_output_rounded() {
    let scenes = common::small_scene_set();
    let _turn = DEVICE.lock().unwrap_or_else(|e| e.into_inner());
    common::with_gpu("the_8_bit_output_holds_the_float_output_rounded", |ctx| {
        let mut failures = Vec::new();
        for (name, scene) in &scenes {
            for pipeline in [PipelineKind::General, PipelineKind::Specialized] {
                let render = |output| {
                    let mut r = Renderer::with_config(ctx, scene, &config(pipeline, output))
                        .expect("renderer");
                    r.render(RenderOptions::default()).expect("frame")
                };
                let float = render(OutputPrecision::Float32);
                let bytes = render(OutputPrecision::Unorm8);
                assert!(float.rgba8.is_none());
                let rgba8 = bytes.rgba8.as_ref().expect("an 8-bit frame has its bytes");
                assert_eq!(rgba8.len(), float.pixels.len());
                let (mut worst, mut differ) = (0u8, 0usize);
                for (k, (f, b)) in float.pixels.iter().zip(rgba8).enumerate() {
                    for c in 0..4 {
                        let d = to_u8(f[c]).abs_diff(b[c]);
                        worst = worst.max(d);
                        differ += (d != 0) as usize;
                        // Frame::pixels of an 8-bit frame: the bytes over 255.
                        assert_eq!(bytes.pixels[k][c], f32::from(b[c]) / 255.0);
                    }
                }
                let total = 4 * rgba8.len();
                println!("{name:48} {pipeline:?}: max byte diff {worst}, {differ} of {total} bytes differ");
                if worst > 1 {
                    failures.push(format!("{name} {pipeline:?}: max {worst}, {differ} differ"));
                }
            }
        }
        assert!(failures.is_empty(), "8-bit output off: {failures:?}");
    });
}

/// The G-buffer planes follow the 8-bit output in the read-back buffer; at a
/// size whose pixel count is not a multiple of 4 they used to start
/// misaligned for their copy (a validation error). They read back the same
/// bits as after a float32 frame.
#[test]
fn the_gbuffer_reads_back_after_an_8_bit_output_at_any_size() {
    let scenes = common::small_scene_set();
    let _turn = DEVICE.lock().unwrap_or_else(|e| e.into_inner());
    common::with_gpu(
        "the_gbuffer_reads_back_after_an_8_bit_output_at_any_size",
        |ctx| {
            let (name, scene) = &scenes[0];
            for [w, h] in [[1, 1], [3, 3], [17, 9]] {
                let mut sized = scene.clone();
                sized.resolution = [w, h];
                let read = |output| {
                    let mut r = Renderer::with_config(
                        ctx,
                        &sized,
                        &config(PipelineKind::Specialized, output),
                    )
                    .expect("renderer");
                    let frame = r
                        .render(RenderOptions { read_gbuffer: true })
                        .expect("frame");
                    frame.gbuffer.expect("G-buffer").attachments
                };
                let (float, bytes) = (
                    read(OutputPrecision::Float32),
                    read(OutputPrecision::Unorm8),
                );
                let bits = |a: &[Vec<[f32; 4]>]| -> Vec<Vec<[u32; 4]>> {
                    a.iter().map(|p| common::bits(p)).collect()
                };
                assert!(
                    bits(&float) == bits(&bytes),
                    "{name} {w}x{h}: the G-buffers differ"
                );
            }
        },
    );
}

/// The linear workflow's 8-bit output is the sRGB encode of the lighting's
/// float value: on every pixel, each byte is one the precision model allows
/// a conformant device (`deferlight_verify::precision::srgb_encode` on the
/// float output's value, under its devices, then the conversion to 8 bits,
/// which may round to either neighbour); on lavapipe, which rounds to
/// nearest, the nearest of the model's range. This ties the model's mirror
/// of the encode to the shader's.
#[test]
fn the_srgb_output_is_the_models_encode_of_the_float_output() {
    use deferlight::scene::ColorSpace;
    use deferlight_verify::precision::{srgb_encode, Device};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests/spot.json");
    let mut scene = deferlight::scene::load(&path).expect("scene");
    scene.color_space = ColorSpace::Linear;
    let _turn = DEVICE.lock().unwrap_or_else(|e| e.into_inner());
    common::with_gpu("srgb_output", |ctx| {
        let render = |output| {
            let mut r =
                Renderer::with_config(ctx, &scene, &config(PipelineKind::Specialized, output))
                    .expect("renderer");
            r.render(RenderOptions::default()).expect("frame")
        };
        let float = render(OutputPrecision::Float32);
        let bytes = render(OutputPrecision::Unorm8);
        let bytes = bytes.rgba8.as_ref().expect("8-bit output");
        let lavapipe = common::is_lavapipe(ctx);
        let (mut checked, mut spread) = (0usize, 0u32);
        for (i, (p, b)) in float.pixels.iter().zip(bytes).enumerate() {
            for c in 0..3 {
                let mut nearest = Device::nearest();
                let e0 = srgb_encode(&mut nearest, p[c]);
                let n = nearest.choices;
                let mut devices: Vec<Device> =
                    (0..6).map(|k| Device::random(1 + k, k % 2 == 0)).collect();
                devices.push(Device::given(vec![-1.0; n]));
                devices.push(Device::given(vec![1.0; n]));
                let (mut lo, mut hi) = (e0, e0);
                for mut d in devices {
                    let e = srgb_encode(&mut d, p[c]);
                    lo = lo.min(e);
                    hi = hi.max(e);
                }
                let (lo, hi) = (f64::from(lo) * 255.0, f64::from(hi) * 255.0);
                let got = f64::from(b[c]);
                let allowed = if lavapipe {
                    got >= lo.round() && got <= hi.round()
                } else {
                    got >= lo.floor() && got <= hi.ceil()
                };
                assert!(
                    allowed,
                    "pixel {i}, channel {c}: byte {got} for linear {} (the model's encode: {lo:.4} to {hi:.4} codes)",
                    p[c]
                );
                spread = spread.max((hi.round() - lo.round()) as u32);
                checked += 1;
            }
        }
        eprintln!("{checked} channels of the sRGB output within the model's encode (its range spans {spread} code(s) at most)");
    });
}
