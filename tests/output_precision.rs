//! The 8-bit output and the measurement floors.
//!
//! - An 8-bit output ([`OutputPrecision::Unorm8`], what a PNG render uses)
//!   holds the float output's colors rounded to 8 bits: on every scene of the
//!   equivalence set each byte is within 1 of `to_u8` of the float output
//!   (Vulkan lets the device round to either neighbour; lavapipe does so
//!   near ties, e.g. under a uniform fog color: the counts are printed).
//! - The floors render without a validation message: the store floor writes
//!   the background color at every pixel; the depth floor draws depth only
//!   and dispatches nothing.
mod common;

use deferlight::renderer::features::Channel;
use deferlight::renderer::output::to_u8;
use deferlight::renderer::{
    Floor, OutputPrecision, PipelineKind, RenderOptions, Renderer, RendererConfig,
};

/// The tests of this file take turns on the device: the depth floor's check
/// reads the span of two back-to-back timestamps, which a busy 2-core CPU
/// device can stretch when another test's frames run beside it.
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

#[test]
fn the_floors_render_without_validation_messages() {
    let scenes = common::small_scene_set();
    let _turn = DEVICE.lock().unwrap_or_else(|e| e.into_inner());
    common::with_gpu("the_floors_render_without_validation_messages", |ctx| {
        for (name, scene) in scenes.iter().take(6) {
            for output in [OutputPrecision::Float32, OutputPrecision::Unorm8] {
                for floor in [Floor::Empty, Floor::Store, Floor::Fetch, Floor::Depth] {
                    let c = RendererConfig {
                        floor: Some(floor),
                        ..config(PipelineKind::Specialized, output)
                    };
                    let mut r = Renderer::with_config(ctx, scene, &c).expect("floor renderer");
                    let t = r.render_timed().expect("floor frame");
                    assert!(t.gbuffer_ms.is_some() && t.shade_ms.is_some());
                    if floor == Floor::Depth {
                        // No dispatch: its span is the two timestamps back to back.
                        assert!(t.shade_ms.unwrap() < 1.0, "{name}: {t:?}");
                    }
                    if floor == Floor::Fetch && output == OutputPrecision::Float32 {
                        // Background where the G-buffer says so, else
                        // clamp(P + the stored normal's xyz, 0, 1), alpha 1.
                        let opts = RenderOptions { read_gbuffer: true };
                        let frame = r.render(opts).expect("frame");
                        let gb = frame.gbuffer.as_ref().expect("G-buffer read back");
                        let normals = gb
                            .channels
                            .iter()
                            .position(|c| *c == Channel::Normal)
                            .map(|k| &gb.attachments[k])
                            .expect("a normal attachment");
                        let bg = scene.lighting.background;
                        for (i, got) in frame.pixels.iter().enumerate() {
                            let want = match gb.point(i) {
                                None => bg,
                                Some(p) => {
                                    let c =
                                        |k: usize| (p.position[k] + normals[i][k]).clamp(0.0, 1.0);
                                    [c(0), c(1), c(2), 1.0]
                                }
                            };
                            assert_eq!(*got, want, "{name}: pixel {i} of the fetch floor");
                        }
                    }
                    if floor == Floor::Store {
                        let frame = r.render(RenderOptions::default()).expect("frame");
                        let bg = scene.lighting.background;
                        let want = match output {
                            OutputPrecision::Float32 => bg,
                            OutputPrecision::Unorm8 => bg.map(|c| f32::from(to_u8(c)) / 255.0),
                        };
                        assert!(
                            frame.pixels.iter().all(|p| *p == want),
                            "{name} {output:?}: the store floor writes the background {want:?}"
                        );
                    }
                }
            }
        }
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
