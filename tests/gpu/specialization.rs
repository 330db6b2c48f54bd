//! The specialized pipeline (only what a scene uses, compiled in, with its own
//! G-buffer layout) renders exactly what the all-features pipeline renders:
//! for every test scene, the default scene and every glTF sample, the max abs
//! difference is at most 1e-6 (the share of bit-identical pixels is printed).
//! Plus what the scene analysis must find on known scenes.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::renderer::features::{Channel, Features};
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{PipelineKind, RenderOptions, Renderer};
use deferlight::scene::{self, Scene};

const TOLERANCE: f64 = 1e-6;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenes() -> Vec<(String, Scene)> {
    common::small_scene_set()
}

fn render(ctx: &deferlight::vk::Context, scene: &Scene, kind: PipelineKind) -> Vec<[f32; 4]> {
    let mut r = Renderer::with_config(
        ctx,
        scene,
        &RendererConfig {
            pipeline: kind,
            ..RendererConfig::default()
        },
    )
    .expect("renderer");
    r.render(RenderOptions::default()).expect("frame").pixels
}

#[test]
fn specialized_output_equals_the_general_output_on_every_scene() {
    let scenes = scenes();
    common::with_gpu(
        "specialized_output_equals_the_general_output_on_every_scene",
        |ctx| {
            let mut failures = Vec::new();
            for (name, scene) in &scenes {
                let general = render(ctx, scene, PipelineKind::General);
                let special = render(ctx, scene, PipelineKind::Specialized);
                let mut worst = 0.0f64;
                let mut identical = 0;
                for (a, b) in general.iter().zip(&special) {
                    identical += (a.map(f32::to_bits) == b.map(f32::to_bits)) as usize;
                    for c in 0..4 {
                        let d = (a[c] as f64 - b[c] as f64).abs();
                        worst = if d.is_nan() {
                            f64::INFINITY
                        } else {
                            worst.max(d)
                        };
                    }
                }
                let f = Features::of(scene);
                println!(
                "{name:48} max diff {worst:.2e}, bit-identical {:5.1}%, G-buffer {} -> {} bytes/pixel",
                100.0 * identical as f64 / general.len() as f64,
                Features::general().gbuffer_bytes_per_pixel(),
                f.gbuffer_bytes_per_pixel()
            );
                if worst > TOLERANCE {
                    failures.push(format!("{name}: {worst:.3e}"));
                }
            }
            assert!(
                failures.is_empty(),
                "specialized differs from general: {failures:?}"
            );
        },
    );
}

#[test]
fn one_directional_light_scene_leaves_out_what_it_does_not_use() {
    let s = scene::load(&root().join("assets/tests/directional.json")).unwrap();
    let f = Features::of(&s);
    println!("{}", f.explain());
    let p = f.permutation();
    assert_eq!(
        p.light_kinds(),
        [0],
        "one directional light, no spot, no attenuation"
    );
    assert!(f.layout().material_table());
    assert!(!p.texture() && !p.emission() && p.fog().is_none() && !p.two_side());
    assert_eq!(f.channels(), vec![Channel::Position, Channel::Normal]);
    assert!(Features::general().gbuffer_bytes_per_pixel() >= 3 * f.gbuffer_bytes_per_pixel());
}

#[test]
fn the_default_scene_needs_every_feature() {
    let s = scene::load(&root().join("assets/default.json")).unwrap();
    let f = Features::of(&s);
    let p = f.permutation();
    assert!(p.local_viewer() && p.two_side() && p.separate_specular() && p.fog().is_some());
    assert!(p.ambient() && p.specular() && p.emission() && p.texture());
    assert!(
        !f.layout().material_table(),
        "vertex colors under color material are per-pixel"
    );
    assert_eq!(f.channels().len(), 7);
}

#[test]
fn a_specialized_renderer_refuses_lighting_it_was_not_built_for() {
    let s =
        scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests/directional.json"))
            .unwrap();
    common::with_gpu(
        "a_specialized_renderer_refuses_lighting_it_was_not_built_for",
        |ctx| {
            let mut r = Renderer::new(ctx, &s).unwrap();
            let mut lighting = s.lighting.clone();
            lighting.lights[0].diffuse = [0.5, 0.5, 0.5, 1.0];
            r.set_lighting(lighting.clone())
                .expect("same features, new colors");
            lighting.lights[0].position = [1.0, 2.0, 3.0, 1.0];
            assert!(
                r.set_lighting(lighting.clone()).is_err(),
                "a positional light was not compiled in"
            );
            let mut g = Renderer::with_config(
                ctx,
                &s,
                &RendererConfig {
                    pipeline: PipelineKind::General,
                    ..RendererConfig::default()
                },
            )
            .unwrap();
            g.set_lighting(lighting)
                .expect("the general pipeline takes any lighting");
        },
    );
}

#[test]
fn a_specialized_renderer_refuses_terms_it_compiled_out() {
    // directional.json's materials have ambient and specular colors; take its
    // lights' ambient and specular away, then try to add them back, and flip two_side.
    let mut s = scene::load(&root().join("assets/tests/directional.json")).unwrap();
    s.lighting.light_model.ambient = [0.0, 0.0, 0.0, 1.0];
    for l in &mut s.lighting.lights {
        l.ambient = [0.0, 0.0, 0.0, 1.0];
        l.specular = [0.0, 0.0, 0.0, 1.0];
    }
    let p = Features::of(&s).permutation().clone();
    assert!(!p.ambient() && !p.specular(), "both terms are left out");
    common::with_gpu(
        "a_specialized_renderer_refuses_terms_it_compiled_out",
        |ctx| {
            let mut r = Renderer::new(ctx, &s).unwrap();
            let base = s.lighting.clone();
            let mut ambient = base.clone();
            ambient.light_model.ambient = [0.2, 0.2, 0.2, 1.0];
            assert!(
                r.set_lighting(ambient).is_err(),
                "scene ambient was compiled out"
            );
            let mut specular = base.clone();
            specular.lights[0].specular = [1.0; 4];
            assert!(
                r.set_lighting(specular).is_err(),
                "specular was compiled out"
            );
            let mut two_side = base.clone();
            two_side.light_model.two_side = !two_side.light_model.two_side;
            assert!(
                r.set_lighting(two_side).is_err(),
                "the raster pass picks materials by two_side"
            );
            r.set_lighting(base).expect("the same features");
        },
    );
}

#[test]
fn specialized_equals_general_for_every_encoding() {
    use deferlight::variant::{MaterialFormat, NormalFormat, PositionFormat, ShaderMath, Variant};
    let compact = Variant {
        position: PositionFormat::Depth,
        normal: NormalFormat::Oct16,
        material: MaterialFormat::Unorm8,
        math: ShaderMath::Exp2,
    };
    let half = Variant {
        position: PositionFormat::F16,
        normal: NormalFormat::F16,
        material: MaterialFormat::F32,
        math: ShaderMath::Schlick,
    };
    let oct8 = Variant {
        normal: NormalFormat::Oct8,
        ..Variant::default()
    };
    let wanted = [
        "spot.json",
        "eight_lights.json",
        "textured.json",
        "two_side_on.json",
        "default.json",
    ];
    let scenes: Vec<(String, Scene)> = scenes()
        .into_iter()
        .filter(|(n, _)| wanted.contains(&n.as_str()))
        .collect();
    assert_eq!(scenes.len(), wanted.len());
    common::with_gpu("specialized_equals_general_for_every_encoding", |ctx| {
        for (name, scene) in &scenes {
            for v in [compact, half, oct8] {
                let mut g = Renderer::with_config(
                    ctx,
                    scene,
                    &RendererConfig {
                        pipeline: PipelineKind::General,
                        variant: Some(v),
                        ..RendererConfig::default()
                    },
                )
                .unwrap();
                let mut s = Renderer::with_config(
                    ctx,
                    scene,
                    &RendererConfig {
                        pipeline: PipelineKind::Specialized,
                        variant: Some(v),
                        ..RendererConfig::default()
                    },
                )
                .unwrap();
                let a = g.render(RenderOptions::default()).unwrap().pixels;
                let b = s.render(RenderOptions::default()).unwrap().pixels;
                let worst = a
                    .iter()
                    .zip(&b)
                    .flat_map(|(x, y)| (0..4).map(move |c| (x[c] as f64 - y[c] as f64).abs()))
                    .fold(0.0, f64::max);
                println!("{name:24} {:60} max diff {worst:.2e}", v.name());
                assert!(worst <= TOLERANCE, "{name} {}: {worst:.3e}", v.name());
            }
        }
    });
}
