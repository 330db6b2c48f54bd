//! Every lossy G-buffer encoding in the precision model, from its stored
//! values: positions in float16 or rebuilt from depth, normals in float16 or
//! octahedral (16 and 8 bits), 8-bit materials. Each is rendered on test
//! scenes with its G-buffer read back as stored; every pixel must lie within
//! the model's portable bound of the float64 reference on those stored
//! values (`deferlight_verify::bounds::SceneModel::bounds_stored`), and on
//! lavapipe within the model's envelope around its nearest evaluation, which
//! ties the model's decoding (`precision::oct_decode`,
//! `precision::position_from_depth`, `precision::unorm_fetch`) to the
//! shader's. What an encoding loses against the exact geometry (its
//! quantization) is measured by `deferlight report`, not here.
use deferlight_test_support as common;

use std::path::Path;

use deferlight::renderer::{RenderOptions, Renderer, RendererConfig};
use deferlight::variant::{MaterialFormat, NormalFormat, PositionFormat, Variant};
use deferlight_verify::bounds::SceneModel;
use deferlight_verify::compare;
use deferlight_verify::precision::{FloatControls, Search};

fn variants() -> Vec<Variant> {
    let v = Variant::default();
    vec![
        Variant {
            position: PositionFormat::F16,
            ..v
        },
        Variant {
            position: PositionFormat::Depth,
            ..v
        },
        Variant {
            normal: NormalFormat::F16,
            ..v
        },
        Variant {
            normal: NormalFormat::Oct16,
            ..v
        },
        Variant {
            normal: NormalFormat::Oct8,
            ..v
        },
        Variant {
            material: MaterialFormat::Unorm8,
            ..v
        },
    ]
}

#[test]
fn every_lossy_encoding_is_within_the_model_from_its_stored_values() {
    let scenes = [
        "spot.json",
        "point_attenuation.json",
        "two_side_on.json",
        "warn_cone_flaps.json",
        "many_lights.json",
    ];
    common::with_gpu("encodings_model", |ctx| {
        let controls = FloatControls::of(ctx);
        let search = Search {
            random: 4,
            guided: true,
            seed: 1,
            controls,
        };
        let mut failures = Vec::new();
        for name in scenes {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/tests")
                .join(name);
            // A quarter of the test resolution: the model evaluates every pixel.
            let o = deferlight::scene::LoadOverrides {
                width: Some(48),
                height: Some(36),
                ..Default::default()
            };
            let scene = deferlight::scene::load_with(&path, &o).expect("scene");
            let model = SceneModel::of(&scene).expect("model");
            for variant in variants() {
                let config = RendererConfig {
                    variant: Some(variant),
                    ..Default::default()
                };
                let mut r = Renderer::with_config(ctx, &scene, &config).expect("renderer");
                let frame = r
                    .render(RenderOptions { read_gbuffer: true })
                    .expect("frame");
                let g = frame.gbuffer.as_ref().expect("G-buffer");
                assert!(
                    g.stored.is_some(),
                    "{name} {}: stored as exact",
                    variant.name()
                );
                let reference = compare::reference_for(&scene, g);
                let covered: Vec<usize> = (0..reference.len())
                    .filter(|&i| g.point(i).is_some())
                    .collect();
                let wants: Vec<[f64; 4]> = covered.iter().map(|&i| reference[i]).collect();
                let bounds = model.bounds_stored(g, &covered, &wants, &search, 4);
                let (mut worst, mut envelope, mut skipped) = (0f64, 0f64, 0usize);
                let mut bad = None;
                for (k, &i) in covered.iter().enumerate() {
                    let e = compare::pixel_error(&frame.pixels[i], &reference[i]);
                    worst = worst.max(e);
                    if e > bounds.of(k) && bad.is_none() {
                        bad = Some(format!(
                            "pixel {i}: error {e:.3e} above its bound {:.3e}",
                            bounds.of(k)
                        ));
                    }
                    if common::is_lavapipe(ctx) {
                        match model.envelope_stored(g, i) {
                            Some(env) => envelope = envelope.max(env.ratio(&frame.pixels[i])),
                            None => skipped += 1,
                        }
                    }
                }
                let line = format!(
                    "{name:24} {:16} max abs {worst:.2e}, any device within {:.2e}, envelope {envelope:.2} ({skipped} pixels at a cut-off radius left to the allowance), {} lit pixels",
                    variant.name(),
                    bounds.search,
                    covered.len()
                );
                println!("{line}");
                if let Some(b) = bad {
                    failures.push(format!("{line}: {b}"));
                }
                if envelope > 1.0 {
                    failures.push(format!("{line}: outside the model's envelope: its decoding no longer computes what the shader does"));
                }
                if covered.len() * 4 < frame.pixels.len() {
                    failures.push(format!("{line}: too few lit pixels"));
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    });
}
