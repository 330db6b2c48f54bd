//! Runs the report: every variant on a scene, timed with timestamps, its
//! frame compared with the float64 reference on the exact geometry, plus the
//! CPU peers on the same G-buffer.
use std::path::Path;

use super::cpu::{elapsed_ms, shade_f32, shade_f64};
use super::{error_metrics, Row, Timing};
use deferlight::error::{Error, Result};
use deferlight::renderer::features::{
    MaterialFormat, NormalFormat, PositionFormat, ShaderMath, Variant,
};
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{PipelineKind, RenderOptions, Renderer};
use deferlight::scene::Scene;
use deferlight::vk::Context;

/// The variants the report measures: the exact one, each axis alone, and two
/// combinations (compact, smallest).
pub fn default_variants() -> Vec<Variant> {
    let v = Variant::default();
    vec![
        v,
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
            material: MaterialFormat::F32,
            ..v
        },
        Variant {
            material: MaterialFormat::Unorm8,
            ..v
        },
        Variant {
            math: ShaderMath::Exp2,
            ..v
        },
        Variant {
            math: ShaderMath::Schlick,
            ..v
        },
        Variant {
            position: PositionFormat::Depth,
            normal: NormalFormat::Oct16,
            material: MaterialFormat::Unorm8,
            math: ShaderMath::Exp2,
        },
        Variant {
            position: PositionFormat::Depth,
            normal: NormalFormat::Oct8,
            material: MaterialFormat::Unorm8,
            math: ShaderMath::Schlick,
        },
    ]
}

/// Everything measured on one scene (`runs` timed rounds, at least one).
/// `progress` is called as each row is finished, after the scene's timed
/// rounds.
pub fn run_scene(
    ctx: &Context,
    name: &str,
    scene: &Scene,
    variants: &[Variant],
    runs: usize,
    warmup: usize,
    mut progress: impl FnMut(&str),
) -> Result<Vec<Row>> {
    if scene.many_lights.is_some() {
        // The CPU peers and the reference here have no cut-off; the many-light
        // path has its own benchmark (`deferlight bench` on the scene).
        return Err(Error::scene(
            &scene.source,
            "many_lights",
            "the error-against-run-time report covers GL mode; run `deferlight bench` on a many-light scene",
        ));
    }
    // The exact geometry: the float32 G-buffer of the exact variant.
    let mut exact = Renderer::with_config(
        ctx,
        scene,
        &RendererConfig {
            variant: Some(Variant::default()),
            ..RendererConfig::default()
        },
    )?;
    let frame = exact.render(RenderOptions { read_gbuffer: true })?;
    drop(exact);
    let g = frame
        .gbuffer
        .expect("a frame rendered with read_gbuffer has its G-buffer");
    let lit: Vec<bool> = (0..frame.pixels.len())
        .map(|i| g.point(i).is_some())
        .collect();
    let reference = shade_f64(&scene.lighting, &g);
    // Every variant the scene can use (a material table needs materials
    // uniform per mesh; the others are left out of its rows), each with its
    // renderer, then run round-robin with the two CPU peers: warm-up rounds,
    // then `runs` timed rounds of every GPU variant and the float32 peer (and
    // the slow float64 reference in the first few rounds), so that the
    // machine's drift hits all of them alike.
    let usable: Vec<Variant> = variants
        .iter()
        .copied()
        .filter(|v| {
            use deferlight::renderer::features::{GBufferLayout, GBufferRead, Permutation};
            let permutation = Permutation::of(scene);
            GBufferLayout::new(
                &permutation,
                *v,
                scene.materials.len(),
                GBufferRead::Sampled,
            )
            .is_ok()
        })
        .collect();
    let mut renderers = usable
        .iter()
        .map(|v| {
            Renderer::with_config(
                ctx,
                scene,
                &RendererConfig {
                    pipeline: PipelineKind::Specialized,
                    variant: Some(*v),
                    ..RendererConfig::default()
                },
            )
        })
        .collect::<Result<Vec<_>>>()?;
    for _ in 0..warmup {
        for r in &mut renderers {
            r.render_timed()?;
        }
    }
    let mut samples = vec![(Vec::new(), Vec::new(), Vec::new()); renderers.len()];
    let f32_pixels = shade_f32(&scene.lighting, &g);
    let runs = runs.max(1);
    let reference_runs = runs.min(5);
    let (mut f32_ms, mut f64_ms) = (Vec::new(), Vec::new());
    for round in 0..runs {
        for (r, (shade, gbuf, frame_ms)) in renderers.iter_mut().zip(&mut samples) {
            let t = r.render_timed()?;
            shade.extend(t.shade_ms);
            gbuf.extend(t.gbuffer_ms);
            frame_ms.push(t.frame_ms);
        }
        f32_ms.push(elapsed_ms(|| {
            std::hint::black_box(shade_f32(&scene.lighting, &g));
        }));
        if round < reference_runs {
            f64_ms.push(elapsed_ms(|| {
                std::hint::black_box(shade_f64(&scene.lighting, &g));
            }));
        }
    }
    let mut rows = Vec::new();
    for ((v, r), (mut shade, mut gbuf, mut frame_ms)) in
        usable.iter().zip(&mut renderers).zip(samples)
    {
        let checked = r.render(RenderOptions { read_gbuffer: true })?;
        let model = model_bound(ctx, (scene, *v), &checked, &reference)?;
        let pixels = checked.pixels;
        rows.push(Row {
            scene: name.into(),
            variant: v.name(),
            kind: "gpu",
            gbuffer_bytes_per_pixel: r.features().gbuffer_bytes_per_pixel(),
            shade_ms: Timing::of(&mut shade),
            gbuffer_ms: Some(Timing::of(&mut gbuf)),
            frame_ms: Timing::of(&mut frame_ms),
            error: error_metrics(&pixels, &reference, &lit),
            model: Some(model),
        });
        progress(&v.name());
    }
    drop(renderers);
    let f64_pixels: Vec<[f32; 4]> = reference.iter().map(|p| p.map(|c| c as f32)).collect();
    for (variant, mut ms, pixels) in [
        ("cpu-f32-simd", f32_ms, f32_pixels),
        ("cpu-f64-reference", f64_ms, f64_pixels),
    ] {
        let time = Timing::of(&mut ms);
        rows.push(Row {
            scene: name.into(),
            variant: variant.into(),
            kind: "cpu",
            gbuffer_bytes_per_pixel: 0,
            shade_ms: time,
            gbuffer_ms: None,
            frame_ms: time,
            error: error_metrics(&pixels, &reference, &lit),
            model: None,
        });
        progress(variant);
    }
    Ok(rows)
}

/// Pixels the model searches per variant at most (every k-th lit pixel),
/// besides the [`MODEL_WORST`] with the largest errors on the device.
const MODEL_SAMPLE: usize = 1024;
const MODEL_WORST: usize = 32;

/// A GPU variant's [`ModelBound`]: `frame` rendered with its G-buffer read
/// back as stored, `exact` the float64 reference on the exact geometry.
fn model_bound(
    ctx: &Context,
    (scene, variant): (&Scene, Variant),
    frame: &deferlight::renderer::Frame,
    exact: &[[f64; 4]],
) -> Result<super::ModelBound> {
    use deferlight_verify::bounds::sampled_bound;
    use deferlight_verify::compare;
    use deferlight_verify::precision::{FloatControls, Search};
    let g = frame.gbuffer.as_ref().expect("read back");
    let stored = compare::reference_for(scene, g);
    let quantization = (0..stored.len())
        .filter(|&i| g.point(i).is_some())
        .map(|i| {
            (0..4)
                .map(|c| (stored[i][c] - exact[i][c]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let search = Search {
        random: 4,
        guided: true,
        seed: 1,
        controls: FloatControls::of(ctx),
    };
    // The variant's own shader math (its approximation error is then in
    // the lighting part).
    let b = sampled_bound(
        (scene, variant.math),
        g,
        (&frame.pixels, &stored),
        (MODEL_SAMPLE, MODEL_WORST),
        &search,
    )?;
    Ok(super::ModelBound {
        quantization,
        portable: b.search,
        sampled: b.sampled,
    })
}

/// Writes `report.md`, `report.csv` and one `<scene>.png` plot per scene into `dir`.
/// Returns the files written, in order.
pub fn write(dir: &Path, rows: &[Row], device: &str) -> Result<Vec<std::path::PathBuf>> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let md = format!("Device: {device}.\n\n{}", super::table::markdown(rows));
    let p = dir.join("report.md");
    crate::files::write(&p, md).map_err(io(&p))?;
    let mut written = vec![p];
    let p = dir.join("report.csv");
    crate::files::write(&p, super::table::csv(rows)).map_err(io(&p))?;
    written.push(p);
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        let of: Vec<Row> = rows.iter().filter(|r| r.scene == scene).cloned().collect();
        let p = dir.join(format!("{scene}.png"));
        super::plot::plot_scene(&p, scene, &of)?;
        written.push(p);
    }
    Ok(written)
}

/// The documented bound on a variant's max abs error against the float64
/// reference on the exact geometry (per channel of the float output), on the
/// test scenes: the exact variant's 1e-5 plus what each non-exact axis may add.
/// Each axis's share comes from what its encoding loses (measured on the test
/// scenes, with margin):
///
/// | axis | adds | why |
/// |---|---|---|
/// | position f16 | 0.25 | 11-bit mantissas move points by ~1e-3 of their distance: spot cone edges and attenuation shift |
/// | position from depth | 1e-4 | the 32-bit float depth buffer's precision through the inverse projection |
/// | normal f16 | 2e-3 | 11-bit normal components, amplified by shininess |
/// | normal oct16 | 1/255 | 16-bit octahedral quantization (≈ 3e-5 rad) |
/// | normal oct8 | 0.05 | 8-bit octahedral quantization (≈ 1e-2 rad), amplified by shininess |
/// | material unorm8 | 1/128 | colors rounded to 8 bits (and clamped to [0, 1]), shininess to float16 |
/// | math exp2 | 1e-5 | `log2` of a dot product near 1 keeps its absolute rounding |
/// | math Schlick | 0.5 | a rational approximation that is far from `x^n` at large `n` |
pub fn documented_bound(v: &Variant) -> f64 {
    let mut b = 1e-5;
    b += match v.position {
        PositionFormat::F32 => 0.0,
        PositionFormat::F16 => 0.25,
        PositionFormat::Depth => 1e-4,
    };
    b += match v.normal {
        NormalFormat::F32 => 0.0,
        NormalFormat::F16 => 2e-3,
        NormalFormat::Oct16 => 1.0 / 255.0,
        NormalFormat::Oct8 => 0.05,
    };
    b += match v.material {
        MaterialFormat::Auto | MaterialFormat::F32 | MaterialFormat::Table => 0.0,
        MaterialFormat::Unorm8 => 1.0 / 128.0,
    };
    b += match v.math {
        ShaderMath::Exact => 0.0,
        ShaderMath::Exp2 => 1e-5,
        ShaderMath::Schlick => 0.5,
    };
    b
}
