//! The measurement floors of the benchmarks (the library's `bench-floors`
//! feature, which the lab turns on) render without a validation message: the
//! store floor writes the background color at every pixel; the fetch floor
//! the color made from each pixel's position and normal; the depth floor
//! draws depth only and dispatches nothing.
use deferlight_test_support as common;

use deferlight::renderer::features::Channel;
use deferlight::renderer::output::to_u8;
use deferlight::renderer::{Floor, OutputPrecision, RenderOptions, Renderer, RendererConfig};

#[test]
fn the_floors_render_without_validation_messages() {
    // The depth floor's check reads the span of two back-to-back
    // timestamps, which a busy 2-core CPU device can stretch when another
    // test's frames run beside it: this test is alone in its program.
    let scenes = common::small_scene_set();
    common::with_gpu("the_floors_render_without_validation_messages", |ctx| {
        for (name, scene) in scenes.iter().take(6) {
            for output in [OutputPrecision::Float32, OutputPrecision::Unorm8] {
                for floor in [Floor::Empty, Floor::Store, Floor::Fetch, Floor::Depth] {
                    let c = RendererConfig {
                        floor: Some(floor),
                        output,
                        ..RendererConfig::default()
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
