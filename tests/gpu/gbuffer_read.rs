//! The two G-buffer read paths of the lighting pass (`GBufferRead`):
//! sampled images (`texelFetch`) and, where every channel is RGBA32F,
//! storage images (`imageLoad`, the default on a CPU device).
//!
//! - Both read the same bits: the frames are bit-identical on every scene of
//!   the equivalence set, both pipelines, and on the tiled and brute-force
//!   many-light scene (whose culling pass reads the same G-buffer binding),
//!   and the G-buffer read back after a storage-read frame matches.
//! - At sizes whose edges cut a workgroup and a pixel pair (1×1, 3×3, 17×9,
//!   33×5: GL mode shades two pixels per invocation), both reads match the
//!   float64 reference on every pixel, background included.
//! - The device's choice: storage on a CPU device for the exact layouts,
//!   sampled for the lossy encodings; an explicit storage read of a layout
//!   that cannot have it is an error, not a silent fallback.
use deferlight_test_support as common;

use deferlight::error::Error;
use deferlight::lighting::Culling;
use deferlight::renderer::features::{GBufferLayout, Permutation};
use deferlight::renderer::{GBufferRead, PipelineKind, RenderOptions, Renderer, RendererConfig};
use deferlight::scene::{self, LoadOverrides};
use deferlight::variant::{PositionFormat, Variant};
use deferlight_verify::compare;

fn config(pipeline: PipelineKind, read: GBufferRead) -> RendererConfig {
    RendererConfig {
        pipeline,
        gbuffer_read: Some(read),
        ..RendererConfig::default()
    }
}

use common::bits;

#[test]
fn storage_and_sampled_reads_give_the_same_bits() {
    let mut scenes = common::small_scene_set();
    let small = LoadOverrides {
        width: Some(160),
        height: Some(90),
        ..Default::default()
    };
    let many = scene::load_with(&common::repo_root().join("assets/many_lights.json"), &small)
        .expect("many-light scene");
    for culling in [Culling::Tiled, Culling::Brute] {
        let mut s = many.clone();
        if let Some(m) = s.many_lights.as_mut() {
            m.culling = culling;
        }
        scenes.push((format!("many_lights.json {culling:?}"), s));
    }
    common::with_gpu("storage_and_sampled_reads_give_the_same_bits", |ctx| {
        let mut compared = 0;
        for (name, scene) in &scenes {
            for pipeline in [PipelineKind::General, PipelineKind::Specialized] {
                let sampled =
                    Renderer::with_config(ctx, scene, &config(pipeline, GBufferRead::Sampled));
                let mut sampled = sampled.expect("sampled renderer");
                if !sampled.features().layout().storage_read_possible() {
                    continue;
                }
                let mut storage =
                    Renderer::with_config(ctx, scene, &config(pipeline, GBufferRead::Storage))
                        .expect("storage renderer");
                assert_eq!(storage.features().layout().read(), GBufferRead::Storage);
                let opts = RenderOptions { read_gbuffer: true };
                let a = sampled.render(opts).expect("sampled frame");
                let b = storage.render(opts).expect("storage frame");
                assert!(
                    bits(&a.pixels) == bits(&b.pixels),
                    "{name} {pipeline:?}: the frames differ"
                );
                let (ga, gb) = (a.gbuffer.expect("G-buffer"), b.gbuffer.expect("G-buffer"));
                assert_eq!(ga.attachments.len(), gb.attachments.len());
                for (x, y) in ga.attachments.iter().zip(&gb.attachments) {
                    assert!(
                        bits(x) == bits(y),
                        "{name} {pipeline:?}: the G-buffers differ"
                    );
                }
                compared += 1;
            }
        }
        // Every scene has an exact layout in the general pipeline at least.
        assert!(compared >= scenes.len(), "only {compared} comparisons");
    });
}

#[test]
fn a_cpu_device_reads_exact_layouts_as_storage_and_lossy_ones_sampled() {
    let scene =
        scene::load(&common::repo_root().join("assets/bench/one_directional.json")).expect("scene");
    common::with_gpu("a_cpu_device_reads_exact_layouts_as_storage", |ctx| {
        let cpu = ctx.properties.device_type == ash::vk::PhysicalDeviceType::CPU;
        let auto =
            Renderer::with_config(ctx, &scene, &RendererConfig::default()).expect("renderer");
        let want = if cpu {
            GBufferRead::Storage
        } else {
            GBufferRead::Sampled
        };
        assert_eq!(auto.features().layout().read(), want);
        let lossy = RendererConfig {
            variant: Some(Variant {
                position: PositionFormat::F16,
                ..Variant::default()
            }),
            ..RendererConfig::default()
        };
        let r = Renderer::with_config(ctx, &scene, &lossy).expect("lossy renderer");
        assert!(!r.features().layout().storage_read_possible());
        assert_eq!(r.features().layout().read(), GBufferRead::Sampled);
        let forced = RendererConfig {
            gbuffer_read: Some(GBufferRead::Storage),
            ..lossy
        };
        match Renderer::with_config(ctx, &scene, &forced) {
            Err(Error::Unsupported(msg)) => assert!(msg.contains("RGBA32F"), "{msg}"),
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("a storage read of a float16 position was accepted"),
        }
        // The same for an engine's own features: the layout refuses it.
        let f16 = Variant {
            position: PositionFormat::F16,
            ..Variant::default()
        };
        match GBufferLayout::new(&Permutation::general(), f16, 0, GBufferRead::Storage) {
            Err(Error::Unsupported(msg)) => assert!(msg.contains("RGBA32F"), "{msg}"),
            Err(e) => panic!("wrong error: {e}"),
            Ok(_) => panic!("a storage read of float16 positions was accepted"),
        }
    });
}

#[test]
fn odd_sizes_match_the_reference_at_every_pixel() {
    let scenes = common::small_scene_set();
    common::with_gpu("odd_sizes_match_the_reference_at_every_pixel", |ctx| {
        let mut worst = 0.0f64;
        for (name, scene) in scenes.iter().take(8) {
            for [w, h] in [[1, 1], [3, 3], [17, 9], [33, 5]] {
                let mut sized = scene.clone();
                sized.resolution = [w, h];
                for pipeline in [PipelineKind::General, PipelineKind::Specialized] {
                    for read in [GBufferRead::Sampled, GBufferRead::Storage] {
                        let r = Renderer::with_config(ctx, &sized, &config(pipeline, read));
                        let mut r = match r {
                            Ok(r) => r,
                            // A lossy specialized layout has no storage read.
                            Err(Error::Unsupported(_)) if read == GBufferRead::Storage => continue,
                            Err(e) => panic!("{name} {w}x{h}: {e}"),
                        };
                        let frame = r
                            .render(RenderOptions { read_gbuffer: true })
                            .expect("frame");
                        let g = frame.gbuffer.as_ref().expect("G-buffer");
                        let reference = compare::reference_for(&sized, g);
                        let s = compare::error_stats(&frame.pixels, &reference, g);
                        let at = format!("{name} {w}x{h} {pipeline:?} {read:?}");
                        assert_eq!(s.non_finite, 0, "{at}: non-finite pixels");
                        assert!(
                            s.max_abs <= 1e-5,
                            "{at}: {:.3e} at pixel {}",
                            s.max_abs,
                            s.at
                        );
                        worst = worst.max(s.max_abs);
                    }
                }
            }
        }
        println!("worst error at odd sizes: {worst:.3e}");
    });
}
