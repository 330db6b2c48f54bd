//! Every G-buffer and shader-math variant of the report, on every test scene
//! (small), stays within its documented bound against the float64 reference on
//! the exact geometry (`report::run::documented_bound`); the CPU float32 peer
//! within 1e-5. And the report itself runs at a tiny resolution and writes a
//! CSV whose columns parse, a Markdown table and a plot per scene.
use deferlight_test_support as common;

use std::path::{Path, PathBuf};

use deferlight::renderer::RendererConfig;
use deferlight::scene::{self, LoadOverrides};
use deferlight_lab::report::run::{default_variants, documented_bound, run_scene, write};

fn test_scenes() -> Vec<PathBuf> {
    let dir = common::repo_root().join("assets/tests");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_variant_stays_within_its_documented_bound() {
    let variants = default_variants();
    let small = LoadOverrides {
        width: Some(64),
        height: Some(48),
        ..Default::default()
    };
    common::with_gpu("every_variant_stays_within_its_documented_bound", |ctx| {
        let mut failures = Vec::new();
        let mut rows = Vec::new();
        for path in test_scenes() {
            let scene = scene::load_with(&path, &small).unwrap();
            if scene.many_lights.is_some() {
                // The report covers GL mode (tests/gpu/many_lights.rs covers the rest).
                assert!(run_scene(ctx, "many", &scene, &variants, 1, 0, |_| {}).is_err());
                continue;
            }
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            rows.extend(
                run_scene(ctx, &name, &scene, &variants, 1, 0, |_| {}).expect("report rows"),
            );
        }
        for v in &variants {
            let worst = rows
                .iter()
                .filter(|r| r.variant == v.name())
                .max_by(|a, b| a.error.max_abs.total_cmp(&b.error.max_abs))
                .expect("rows for every variant");
            let bound = documented_bound(v);
            println!(
                "{:60} max abs {:.2e} ({}) bound {:.2e}",
                v.name(),
                worst.error.max_abs,
                worst.scene,
                bound
            );
            if worst.error.max_abs > bound || rows.iter().any(|r| r.error.non_finite > 0) {
                failures.push(format!(
                    "{}: {:.3e} > {bound:.3e} on {}",
                    v.name(),
                    worst.error.max_abs,
                    worst.scene
                ));
            }
        }
        // Against the exact geometry each GPU row is within the encoding's
        // quantization plus the model's portable bound of the lighting on
        // the stored values: the model searched the pixels with the largest
        // errors on this device, so this holds lavapipe's worst pixel to it.
        for r in &rows {
            if let Some(m) = r.model {
                if r.error.max_abs > m.total() {
                    failures.push(format!(
                        "{} on {}: {:.3e} above any device's {:.3e} (quantization {:.3e} + lighting {:.3e})",
                        r.variant, r.scene, r.error.max_abs, m.total(), m.quantization, m.portable
                    ));
                }
            }
        }
        for r in rows.iter().filter(|r| r.variant == "cpu-f32-simd") {
            if r.error.max_abs > 1e-5 {
                failures.push(format!(
                    "cpu-f32-simd: {:.3e} on {}",
                    r.error.max_abs, r.scene
                ));
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    });
}

#[test]
fn the_report_runs_at_a_tiny_resolution_and_its_csv_parses() {
    let root = common::repo_root();
    let tiny = LoadOverrides {
        width: Some(32),
        height: Some(24),
        ..Default::default()
    };
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report");
    common::with_gpu(
        "the_report_runs_at_a_tiny_resolution_and_its_csv_parses",
        |ctx| {
            let mut rows = Vec::new();
            for s in ["assets/default.json", "assets/bench/one_directional.json"] {
                let scene = scene::load_with(&root.join(s), &tiny).unwrap();
                let name = Path::new(s)
                    .file_stem()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                rows.extend(
                    run_scene(ctx, &name, &scene, &default_variants(), 2, 1, |_| {}).unwrap(),
                );
            }
            write(&out, &rows, &ctx.device_name()).expect("report written");
        },
    );
    let csv = std::fs::read_to_string(out.join("report.csv")).expect("report.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "scene",
        "variant",
        "gbuffer_bytes_per_pixel",
        "shade_ms_median",
        "max_abs_error",
        "rmse",
        "psnr_db",
        "pct_8bit_differ",
    ] {
        assert!(header.contains(&col), "report.csv lacks {col}: {header:?}");
    }
    let mut count = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        for (name, cell) in header.iter().zip(&cells) {
            if !["scene", "variant", "kind"].contains(name) {
                cell.parse::<f64>()
                    .unwrap_or_else(|_| panic!("{name} = {cell:?} is not a number"));
            }
        }
        count += 1;
    }
    assert!(count >= 2 * 12, "one row per scene × variant, {count} rows");
    assert!(std::fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("| default |"));
    for s in ["default.png", "one_directional.png"] {
        let img = image::open(out.join(s)).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert!(img.width() > 100 && img.height() > 100);
    }
}

#[test]
fn the_scene_file_selects_encodings_and_names_bad_ones() {
    use deferlight::variant::{MaterialFormat, NormalFormat, PositionFormat, ShaderMath};
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("variants");
    std::fs::create_dir_all(&dir).unwrap();
    let gltf = common::repo_root().join("assets/tests/plane_sphere.gltf");
    let write = |name: &str, extra: &str| {
        let p = dir.join(name);
        let text = format!(
            "{{\"gltf\": {}, {extra}}}",
            serde_json::to_string(&gltf).unwrap()
        );
        std::fs::write(&p, text).unwrap();
        p
    };
    let ok = write(
        "ok.json",
        r#""gbuffer": {"position": "depth", "normal": "oct16", "material": "unorm8"}, "shader_math": "exp2""#,
    );
    let v = scene::load(&ok).unwrap().variant;
    assert_eq!(
        (v.position, v.normal, v.material, v.math),
        (
            PositionFormat::Depth,
            NormalFormat::Oct16,
            MaterialFormat::Unorm8,
            ShaderMath::Exp2
        )
    );
    for (name, extra, field) in [
        (
            "bad_normal.json",
            r#""gbuffer": {"normal": "oct12"}"#,
            "gbuffer.normal",
        ),
        ("bad_key.json", r#""gbuffer": {"depth": "f32"}"#, "gbuffer"),
        ("bad_math.json", r#""shader_math": 3"#, "shader_math"),
    ] {
        let msg = scene::load(&write(name, extra))
            .expect_err("invalid")
            .to_string();
        println!("{msg}");
        assert!(msg.contains(name) && msg.contains(field), "{msg}");
    }
}

#[test]
fn a_material_table_is_refused_where_materials_vary_per_pixel() {
    let path = common::repo_root().join("assets/tests/color_material_diffuse.json");
    let mut scene = scene::load(&path).unwrap();
    scene.variant.material = deferlight::variant::MaterialFormat::Table;
    common::with_gpu(
        "a_material_table_is_refused_where_materials_vary_per_pixel",
        |ctx| {
            let kind = deferlight::renderer::PipelineKind::Specialized;
            let err = deferlight::renderer::Renderer::with_config(
                ctx,
                &scene,
                &RendererConfig {
                    pipeline: kind,
                    variant: Some(scene.variant),
                    ..RendererConfig::default()
                },
            )
            .err()
            .expect("vertex colors under color material need per-pixel materials")
            .to_string();
            println!("{err}");
            assert!(
                err.contains("color_material_diffuse.json") && err.contains("gbuffer"),
                "{err}"
            );
        },
    );
}
