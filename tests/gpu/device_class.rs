//! The device classes of the lighting pass (`DeviceClass`): a CPU device
//! gets two pixels per invocation, a GPU one, and the two shapes compute the
//! same bits. Both run here, on lavapipe, at sizes whose last column and row
//! leave lanes past the edge.
use deferlight_test_support as common;

use deferlight::renderer::features::DeviceClass;
use deferlight::renderer::{PipelineKind, RenderOptions, Renderer, RendererConfig};

#[test]
fn each_class_computes_the_same_bits_and_a_cpu_device_gets_its_own() {
    let scenes = common::small_scene_set();
    common::with_gpu("each_class_computes_the_same_bits", |ctx| {
        // The device's own class follows its type (lavapipe: a CPU device),
        // and a renderer takes it unless its configuration says.
        let own = DeviceClass::of(ctx);
        let cpu = ctx.properties.device_type == ash::vk::PhysicalDeviceType::CPU;
        assert_eq!(
            own,
            if cpu {
                DeviceClass::Cpu
            } else {
                DeviceClass::Gpu
            }
        );
        let (_, first) = &scenes[0];
        let r = Renderer::new(ctx, first).expect("renderer");
        assert_eq!(r.features().device_class(), own);
        drop(r);
        assert_eq!(DeviceClass::Cpu.pixels_per_invocation(), 2);
        assert_eq!(DeviceClass::Gpu.pixels_per_invocation(), 1);
        let mut compared = 0;
        for (name, scene) in &scenes {
            for [w, h] in [[17, 9], [33, 5], [64, 36]] {
                let mut sized = scene.clone();
                sized.resolution = [w, h];
                for pipeline in [PipelineKind::Specialized, PipelineKind::General] {
                    // Both renderers live at once: a renderer made after
                    // another was dropped may get its memory, and a pass
                    // that left pixels unwritten would show the other's.
                    let renderer = |class: DeviceClass| {
                        let config = RendererConfig {
                            pipeline,
                            device_class: Some(class),
                            ..RendererConfig::default()
                        };
                        let r = Renderer::with_config(ctx, &sized, &config).expect("renderer");
                        assert_eq!(r.features().device_class(), class);
                        r
                    };
                    let (mut a, mut b) = (renderer(DeviceClass::Cpu), renderer(DeviceClass::Gpu));
                    let cpu = a.render(RenderOptions::default()).expect("frame").pixels;
                    let gpu = b.render(RenderOptions::default()).expect("frame").pixels;
                    let same = cpu
                        .iter()
                        .zip(&gpu)
                        .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
                    assert!(same, "{name} {w}x{h} {pipeline:?}: the classes differ");
                    compared += 1;
                }
            }
        }
        assert!(compared >= 24, "{compared} comparisons");
    });
}

/// The tiled pass of a GPU reads its tile's mask words from the tile buffer
/// instead of shared memory: with 65,537 lights (and the long-list pipeline
/// where a tile needs it) it lights every pixel with the same bits as the CPU
/// device's shape.
#[test]
fn the_gpu_tiled_pass_reads_the_same_lights_as_the_cpu_one() {
    let path = common::repo_root().join("assets/bench/many_lights.json");
    let small = deferlight::scene::LoadOverrides {
        width: Some(48),
        height: Some(27),
        ..Default::default()
    };
    let scene = deferlight::scene::load_with(&path, &small).expect("scene");
    common::with_gpu("the_gpu_tiled_pass_reads_the_same_lights", |ctx| {
        let renderer = |class| {
            let config = RendererConfig {
                device_class: Some(class),
                ..RendererConfig::default()
            };
            Renderer::with_config(ctx, &scene, &config).expect("renderer")
        };
        let (mut cpu, mut gpu) = (renderer(DeviceClass::Cpu), renderer(DeviceClass::Gpu));
        let a = cpu.render(RenderOptions::default()).expect("frame").pixels;
        let b = gpu.render(RenderOptions::default()).expect("frame").pixels;
        let lit = a.iter().filter(|p| p[..3] != a[0][..3]).count();
        assert!(
            lit > a.len() / 4,
            "the frame is mostly background ({lit} lit)"
        );
        let differ = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.map(f32::to_bits) != y.map(f32::to_bits))
            .count();
        assert_eq!(differ, 0, "{differ} of {} pixels differ", a.len());
    });
}
