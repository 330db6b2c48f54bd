//! The specialized pipeline (only what a scene uses, compiled in, with its own
//! G-buffer layout) renders exactly what the all-features pipeline renders:
//! for every test scene, the default scene and every glTF sample, the max abs
//! difference is at most 1e-6 (the share of bit-identical pixels is printed).
//! Plus what the scene analysis must find on known scenes.
mod common;

use std::path::{Path, PathBuf};

use deferlight::renderer::features::{Channel, Features};
use deferlight::renderer::{PipelineKind, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides, Scene};

const TOLERANCE: f64 = 1e-6;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenes() -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    let dir = root().join("assets/tests");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    for f in files {
        out.push((
            f.file_name().unwrap().to_string_lossy().into_owned(),
            scene::load(&f).expect("test scene"),
        ));
    }
    let small = LoadOverrides {
        width: Some(192),
        height: Some(108),
    };
    out.push((
        "default.json".into(),
        scene::load_with(&root().join("assets/default.json"), &small).unwrap(),
    ));
    let shared = common::shared_dir().join("gltf-samples");
    for sample in [
        "Box/Box.gltf",
        "BoxVertexColors/BoxVertexColors.gltf",
        "TextureCoordinateTest/TextureCoordinateTest.gltf",
        "LightsSpot/LightsSpot.gltf",
        "OrientationTest/OrientationTest.gltf",
    ] {
        let s = scene::from_gltf(&shared.join(sample), [96, 72]).unwrap_or_else(|e| panic!("{e}"));
        out.push((sample.into(), s));
    }
    out
}

fn render(ctx: &deferlight::vk::Context, scene: &Scene, kind: PipelineKind) -> Vec<[f32; 4]> {
    let mut r = Renderer::with_pipeline(ctx, scene, kind).expect("renderer");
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
    assert_eq!(
        f.light_kinds,
        vec![0],
        "one directional light, no spot, no attenuation"
    );
    assert!(f.material_table && !f.texture && !f.emission && f.fog.is_none() && !f.two_side);
    assert_eq!(f.channels(), vec![Channel::Position, Channel::Normal]);
    assert!(Features::general().gbuffer_bytes_per_pixel() >= 3 * f.gbuffer_bytes_per_pixel());
}

#[test]
fn the_default_scene_needs_every_feature() {
    let s = scene::load(&root().join("assets/default.json")).unwrap();
    let f = Features::of(&s);
    assert!(f.local_viewer && f.two_side && f.separate_specular && f.fog.is_some());
    assert!(f.ambient && f.specular && f.emission && f.texture);
    assert!(
        !f.material_table,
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
            let mut g = Renderer::with_pipeline(ctx, &s, PipelineKind::General).unwrap();
            g.set_lighting(lighting)
                .expect("the general pipeline takes any lighting");
        },
    );
}
