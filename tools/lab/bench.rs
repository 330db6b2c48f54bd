//! The specialization benchmark: GPU time of the lighting pass (timestamp
//! queries) of the all-features pipeline against the specialized one, each
//! beside its floors measured in the same run: the same dispatch grid with an
//! empty body and storing only the background, and a depth-only raster pass
//! over the same geometry. Medians of many runs after warm-up, every variant
//! interleaved run by run so that machine noise hits all alike.
use deferlight::error::{Error, Result};
use deferlight::renderer::{
    Floor, GBufferRead, OutputPrecision, PassTimings, PipelineKind, Renderer, RendererConfig,
};
use deferlight::scene::Scene;
use deferlight::vk::Context;

/// Median and spread of one series of timings (the report's type).
pub use crate::report::Timing as Stats;

/// One scene's result.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchRow {
    /// Scene name.
    pub scene: String,
    /// Resolution.
    pub resolution: [u32; 2],
    /// Lights in the scene.
    pub lights: usize,
    /// What the lighting pass wrote (both pipelines and the floors).
    pub output: OutputPrecision,
    /// G-buffer bytes per pixel: general, specialized.
    pub bytes_per_pixel: (u32, u32),
    /// Lighting pass: general, specialized.
    pub shade: (Stats, Stats),
    /// G-buffer pass: general, specialized.
    pub gbuffer: (Stats, Stats),
    /// Lighting dispatch with an empty body (same grid).
    pub floor_empty: Stats,
    /// Lighting dispatch storing only the background color.
    pub floor_store: Stats,
    /// Lighting dispatch reading each pixel's code, position and normal and
    /// storing a color made from them.
    pub floor_fetch: Stats,
    /// Depth-only raster pass over the same geometry.
    pub floor_depth: Stats,
    /// Scenes with more than one light: the specialized lighting pass with
    /// only the first light.
    pub first_light: Option<Stats>,
    /// How the specialized pass read the G-buffer (the device's choice).
    pub gbuffer_read: GBufferRead,
    /// Where that choice was storage images: the specialized lighting pass
    /// reading it sampled instead (`texelFetch`), for comparison.
    pub shade_sampled: Option<Stats>,
    /// Timed runs per pipeline.
    pub runs: usize,
}

impl BenchRow {
    /// General time over specialized time of the lighting pass (medians).
    pub fn shade_speedup(&self) -> f64 {
        self.shade.0.median / self.shade.1.median
    }

    /// Specialized lighting pass over the empty dispatch (medians).
    pub fn shade_over_floor_empty(&self) -> f64 {
        self.shade.1.median / self.floor_empty.median
    }

    /// Specialized lighting pass over the fetch floor (medians).
    pub fn shade_over_floor_fetch(&self) -> f64 {
        self.shade.1.median / self.floor_fetch.median
    }

    /// Specialized G-buffer pass over the depth-only pass (medians).
    pub fn gbuffer_over_floor_depth(&self) -> f64 {
        self.gbuffer.1.median / self.floor_depth.median
    }

    /// Nanoseconds per pixel of the frame and light beyond the first light
    /// (specialized, medians): (all lights − first light) ÷ (pixels × (lights − 1)).
    pub fn ns_per_pixel_light(&self) -> Option<f64> {
        let first = self.first_light.as_ref()?;
        let pixels = self.resolution[0] as f64 * self.resolution[1] as f64;
        let extra = (self.lights - 1) as f64;
        Some((self.shade.1.median - first.median) * 1e6 / (pixels * extra))
    }
}

/// Benchmarks one scene: `warmup` untimed frames per renderer (lavapipe
/// compiles shaders at the first dispatch), then `runs` timed frames each,
/// round-robin over the general and specialized pipelines, the floors and
/// (with more than one GL light) the first light alone.
pub fn run_scene(
    ctx: &Context,
    name: &str,
    scene: &Scene,
    output: OutputPrecision,
    warmup: usize,
    runs: usize,
) -> Result<BenchRow> {
    let config = |pipeline, floor| RendererConfig {
        pipeline,
        output,
        floor,
        ..RendererConfig::default()
    };
    let special = config(PipelineKind::Specialized, None);
    // In this order: GENERAL, SPECIAL, EMPTY, STORE, DEPTH, FETCH, then
    // FIRST and SAMPLED where they apply.
    let mut renderers = vec![
        Renderer::with_config(ctx, scene, &config(PipelineKind::General, None))?,
        Renderer::with_config(ctx, scene, &special)?,
        Renderer::with_config(
            ctx,
            scene,
            &config(PipelineKind::Specialized, Some(Floor::Empty)),
        )?,
        Renderer::with_config(
            ctx,
            scene,
            &config(PipelineKind::Specialized, Some(Floor::Store)),
        )?,
        Renderer::with_config(
            ctx,
            scene,
            &config(PipelineKind::Specialized, Some(Floor::Depth)),
        )?,
        Renderer::with_config(
            ctx,
            scene,
            &config(PipelineKind::Specialized, Some(Floor::Fetch)),
        )?,
    ];
    let lights = scene.lighting.lights.len();
    let first = if lights > 1 && scene.many_lights.is_none() {
        let mut first = scene.clone();
        first.lighting.lights.truncate(1);
        renderers.push(Renderer::with_config(ctx, &first, &special)?);
        Some(renderers.len() - 1)
    } else {
        None
    };
    let gbuffer_read = renderers[SPECIAL].features().layout().read();
    let sampled = if gbuffer_read == GBufferRead::Storage {
        let c = RendererConfig {
            gbuffer_read: Some(GBufferRead::Sampled),
            ..special
        };
        renderers.push(Renderer::with_config(ctx, scene, &c)?);
        Some(renderers.len() - 1)
    } else {
        None
    };
    for _ in 0..warmup {
        for r in &mut renderers {
            r.render_timed()?;
        }
    }
    let mut samples: Vec<Vec<PassTimings>> = vec![Vec::with_capacity(runs); renderers.len()];
    for _ in 0..runs {
        for (r, s) in renderers.iter_mut().zip(&mut samples) {
            s.push(r.render_timed()?);
        }
    }
    let missing = || Error::MissingFeature("timestamp queries on the queue".into());
    let stats = |k: usize, pass: fn(&PassTimings) -> Option<f64>| -> Result<Stats> {
        let mut v = samples[k]
            .iter()
            .map(|t| pass(t).ok_or_else(missing))
            .collect::<Result<Vec<f64>>>()?;
        Ok(Stats::of(&mut v))
    };
    let shade = |t: &PassTimings| t.shade_ms;
    let gbuffer = |t: &PassTimings| t.gbuffer_ms;
    Ok(BenchRow {
        scene: name.into(),
        resolution: scene.resolution,
        lights,
        output,
        bytes_per_pixel: (
            renderers[GENERAL].features().gbuffer_bytes_per_pixel(),
            renderers[SPECIAL].features().gbuffer_bytes_per_pixel(),
        ),
        shade: (stats(GENERAL, shade)?, stats(SPECIAL, shade)?),
        gbuffer: (stats(GENERAL, gbuffer)?, stats(SPECIAL, gbuffer)?),
        floor_empty: stats(EMPTY, shade)?,
        floor_store: stats(STORE, shade)?,
        floor_depth: stats(DEPTH, gbuffer)?,
        floor_fetch: stats(FETCH, shade)?,
        first_light: first.map(|k| stats(k, shade)).transpose()?,
        gbuffer_read,
        shade_sampled: sampled.map(|k| stats(k, shade)).transpose()?,
        runs,
    })
}

/// Indices of the renderers of [`run_scene`].
const GENERAL: usize = 0;
const SPECIAL: usize = 1;
const EMPTY: usize = 2;
const STORE: usize = 3;
const DEPTH: usize = 4;
const FETCH: usize = 5;

/// The name of a G-buffer read path in tables.
pub fn read_name(r: GBufferRead) -> &'static str {
    match r {
        GBufferRead::Sampled => "sampled",
        GBufferRead::Storage => "storage",
    }
}

/// The name of an output precision in tables.
pub fn output_name(o: OutputPrecision) -> &'static str {
    match o {
        OutputPrecision::Float32 => "rgba32f",
        OutputPrecision::Unorm8 => "rgba8",
    }
}

/// The results as Markdown tables: the lighting pass beside its floors, and
/// the G-buffer pass beside its depth-only floor.
pub fn markdown(rows: &[BenchRow], device: &str) -> String {
    let mut s = format!(
        "Device: {device}. GPU time of each pass (timestamps), median of the runs after warm-up \
         [10th–90th percentile], every variant interleaved run by run. Floors, in the same run: \
         the lighting dispatch with an empty body (`floor_empty`) and storing only the background \
         (`floor_store`) into the same output, and reading each pixel's facing code, position and \
         normal and storing a color made from them (`floor_fetch`: what every lit pixel needs \
         before any material or light); a depth-only raster pass over the same geometry \
         (`floor_depth`).\n\n\
         | scene | resolution | lights | output | lighting pass general (ms) | lighting pass specialized (ms) | speed-up | floor_empty (ms) | floor_store (ms) | floor_fetch (ms) | specialized ÷ floor_empty | specialized ÷ floor_fetch | first light only (ms) | ns per pixel-light beyond the first | runs |\n\
         |---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    let st = |x: &Stats| format!("{:.1} [{:.1}–{:.1}]", x.median, x.p10, x.p90);
    for r in rows {
        s.push_str(&format!(
            "| {} | {}×{} | {} | {} | {} | {} | **{:.2}×** | {:.1} | {:.1} | {:.1} | **{:.1}×** | **{:.2}×** | {} | {} | {} |\n",
            r.scene,
            r.resolution[0],
            r.resolution[1],
            r.lights,
            output_name(r.output),
            st(&r.shade.0),
            st(&r.shade.1),
            r.shade_speedup(),
            r.floor_empty.median,
            r.floor_store.median,
            r.floor_fetch.median,
            r.shade_over_floor_empty(),
            r.shade_over_floor_fetch(),
            r.first_light.as_ref().map_or("–".into(), |f| format!("{:.1}", f.median)),
            r.ns_per_pixel_light().map_or("–".into(), |n| format!("{n:.2}")),
            r.runs
        ));
    }
    s.push_str(
        "\n| scene | G-buffer B/px general → specialized | G-buffer pass general (ms) | G-buffer pass specialized (ms) | floor_depth (ms) | specialized ÷ floor_depth |\n\
         |---|---|---:|---:|---:|---:|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} → {} ({:.1}× fewer) | {} | {} | {} | **{:.2}×** |\n",
            r.scene,
            r.bytes_per_pixel.0,
            r.bytes_per_pixel.1,
            r.bytes_per_pixel.0 as f64 / r.bytes_per_pixel.1 as f64,
            st(&r.gbuffer.0),
            st(&r.gbuffer.1),
            st(&r.floor_depth),
            r.gbuffer_over_floor_depth(),
        ));
    }
    if rows.iter().any(|r| r.shade_sampled.is_some()) {
        s.push_str(
            "\nThe G-buffer read path this device gets (`storage`: `imageLoad` from storage \
             images), against the specialized pass reading it sampled (`texelFetch`), \
             interleaved in the same run:\n\n\
             | scene | read path | lighting pass specialized (ms) | reading it sampled (ms) | sampled ÷ chosen |\n\
             |---|---|---:|---:|---:|\n",
        );
        for r in rows {
            if let Some(sampled) = &r.shade_sampled {
                s.push_str(&format!(
                    "| {} | {} | {} | {} | **{:.2}×** |\n",
                    r.scene,
                    read_name(r.gbuffer_read),
                    st(&r.shade.1),
                    st(sampled),
                    sampled.median / r.shade.1.median,
                ));
            }
        }
    }
    s
}

/// The results as CSV.
pub fn csv(rows: &[BenchRow]) -> String {
    let header = [
        "scene",
        "width",
        "height",
        "lights",
        "gbuffer_bytes_general",
        "gbuffer_bytes_specialized",
        "shade_ms_general_median",
        "shade_ms_specialized_median",
        "shade_speedup",
        "gbuffer_ms_general_median",
        "gbuffer_ms_specialized_median",
        "runs",
        "output",
        "floor_empty_ms_median",
        "floor_store_ms_median",
        "floor_depth_ms_median",
        "shade_specialized_over_floor_empty",
        "gbuffer_specialized_over_floor_depth",
        "shade_ms_first_light_median",
        "ns_per_pixel_light",
        "floor_fetch_ms_median",
        "shade_specialized_over_floor_fetch",
        "gbuffer_read",
        "shade_ms_specialized_sampled_median",
    ];
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.3}"));
    let records = rows.iter().map(|r| {
        vec![
            r.scene.clone(),
            r.resolution[0].to_string(),
            r.resolution[1].to_string(),
            r.lights.to_string(),
            r.bytes_per_pixel.0.to_string(),
            r.bytes_per_pixel.1.to_string(),
            format!("{:.3}", r.shade.0.median),
            format!("{:.3}", r.shade.1.median),
            format!("{:.3}", r.shade_speedup()),
            format!("{:.3}", r.gbuffer.0.median),
            format!("{:.3}", r.gbuffer.1.median),
            r.runs.to_string(),
            output_name(r.output).to_string(),
            format!("{:.3}", r.floor_empty.median),
            format!("{:.3}", r.floor_store.median),
            format!("{:.3}", r.floor_depth.median),
            format!("{:.3}", r.shade_over_floor_empty()),
            format!("{:.3}", r.gbuffer_over_floor_depth()),
            opt(r.first_light.as_ref().map(|f| f.median)),
            opt(r.ns_per_pixel_light()),
            format!("{:.3}", r.floor_fetch.median),
            format!("{:.3}", r.shade_over_floor_fetch()),
            read_name(r.gbuffer_read).to_string(),
            opt(r.shade_sampled.as_ref().map(|s| s.median)),
        ]
    });
    crate::csv_out::to_csv(&header, records)
}
