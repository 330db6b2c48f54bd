//! The report's float32 CPU peer (`report::cpu::shade_f32`) on G-buffers the
//! GPU rendered: within 1e-5 of the float64 reference on the report's scenes
//! (the G-buffer the report feeds it: the exact variant's, read back) and on
//! the stability catalogue's scene cases. The catalogue's synthetic cases are
//! unit tests (`report::cpu`), as they need no GPU.
use deferlight_test_support as common;

use deferlight::renderer::features::Variant;
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{GBufferData, PipelineKind, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::vk::Context;
use deferlight_lab::report::cpu::{peer, shade_f64, Isa};
use deferlight_lab::stability::{catalogue, Input};

const BOUND: f64 = 1e-5;

/// The peer's largest error against the reference on `g`, with `isa`.
fn peer_error(scene: &Scene, g: &GBufferData, isa: Isa) -> f64 {
    let fast = peer::shade(&scene.lighting, g, isa);
    let exact = shade_f64(&scene.lighting, g);
    let mut worst = 0.0f64;
    for (i, (f, e)) in fast.iter().zip(&exact).enumerate() {
        assert!(f.iter().all(|c| c.is_finite()), "pixel {i}: {f:?}");
        for c in 0..4 {
            worst = worst.max((f64::from(f[c]) - e[c]).abs());
        }
    }
    worst
}

fn isas() -> Vec<Isa> {
    let mut v = vec![Isa::Baseline];
    if Isa::detect() != Isa::Baseline {
        v.push(Isa::detect());
    }
    v
}

fn gbuffer(ctx: &Context, scene: &Scene, variant: Option<Variant>) -> GBufferData {
    let mut r = match variant {
        Some(v) => Renderer::with_config(
            ctx,
            scene,
            &RendererConfig {
                pipeline: PipelineKind::Specialized,
                variant: Some(v),
                ..RendererConfig::default()
            },
        ),
        None => Renderer::new(ctx, scene),
    }
    .expect("renderer");
    let frame = r
        .render(RenderOptions { read_gbuffer: true })
        .expect("frame");
    frame.gbuffer.expect("read back")
}

/// The report's scenes (`deferlight report` without arguments: the default
/// scene and the GL-mode benchmark scenes), at 480×270, on the G-buffer the
/// report gives the peer: the exact variant's.
#[test]
fn cpu_peer_matches_the_reference_on_the_report_scenes() {
    let root = common::repo_root();
    let mut paths = vec![root.join("assets/default.json")];
    let mut bench: Vec<_> = std::fs::read_dir(root.join("assets/bench"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    bench.sort();
    paths.extend(bench);
    let size = LoadOverrides {
        width: Some(480),
        height: Some(270),
        ..Default::default()
    };
    common::with_gpu(
        "cpu_peer_matches_the_reference_on_the_report_scenes",
        |ctx| {
            let mut failures = Vec::new();
            for path in paths {
                let scene = scene::load_with(&path, &size).unwrap();
                if scene.many_lights.is_some() {
                    continue; // the report covers GL mode only
                }
                let g = gbuffer(ctx, &scene, Some(Variant::default()));
                for isa in isas() {
                    let e = peer_error(&scene, &g, isa);
                    println!(
                        "{} ({}; channels {:?}, material table {}): max abs {e:.2e}",
                        path.file_name().unwrap().to_string_lossy(),
                        isa.name(),
                        g.channels,
                        g.table.is_some()
                    );
                    if e > BOUND {
                        failures.push(format!("{}: {} {e:e}", path.display(), isa.name()));
                    }
                }
            }
            assert!(failures.is_empty(), "{failures:#?}");
        },
    );
}

/// The catalogue's scene cases (translated, scaled, degenerate normals) on
/// the G-buffer the stability run reads back.
#[test]
fn cpu_peer_matches_the_reference_on_the_catalogue_scene_cases() {
    common::with_gpu(
        "cpu_peer_matches_the_reference_on_the_catalogue_scene_cases",
        |ctx| {
            let mut cases = 0;
            for case in catalogue() {
                let Input::Scene { scene, .. } = (case.input)() else {
                    continue;
                };
                let g = gbuffer(ctx, &scene, None);
                for isa in isas() {
                    let e = peer_error(&scene, &g, isa);
                    println!("{} ({}): max abs {e:.2e}", case.name, isa.name());
                    assert!(e <= BOUND.min(case.bound), "{}: {e:e}", case.name);
                }
                cases += 1;
            }
            assert!(cases >= 6, "only {cases} scene cases");
        },
    );
}
