//! The specialization benchmark: GPU time of the lighting pass (timestamp
//! queries) of the all-features pipeline against the specialized one, median
//! of many runs after warm-up, the two interleaved run by run so that machine
//! noise hits both alike.
use deferlight::error::{Error, Result};
use deferlight::renderer::{PipelineKind, Renderer};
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
    /// G-buffer bytes per pixel: general, specialized.
    pub bytes_per_pixel: (u32, u32),
    /// Lighting pass: general, specialized.
    pub shade: (Stats, Stats),
    /// G-buffer pass: general, specialized.
    pub gbuffer: (Stats, Stats),
    /// Timed runs per pipeline.
    pub runs: usize,
}

impl BenchRow {
    /// General time over specialized time of the lighting pass (medians).
    pub fn shade_speedup(&self) -> f64 {
        self.shade.0.median / self.shade.1.median
    }
}

/// Benchmarks one scene: `warmup` untimed frames per pipeline (lavapipe
/// compiles shaders at the first dispatch), then `runs` timed frames each.
pub fn run_scene(
    ctx: &Context,
    name: &str,
    scene: &Scene,
    warmup: usize,
    runs: usize,
) -> Result<BenchRow> {
    let mut general = Renderer::with_pipeline(ctx, scene, PipelineKind::General)?;
    let mut special = Renderer::with_pipeline(ctx, scene, PipelineKind::Specialized)?;
    for _ in 0..warmup {
        general.render_timed()?;
        special.render_timed()?;
    }
    let missing = || Error::MissingFeature("timestamp queries on the queue".into());
    let (mut gs, mut ss, mut gg, mut sg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        let g = general.render_timed()?;
        let s = special.render_timed()?;
        gs.push(g.shade_ms.ok_or_else(missing)?);
        ss.push(s.shade_ms.ok_or_else(missing)?);
        gg.push(g.gbuffer_ms.ok_or_else(missing)?);
        sg.push(s.gbuffer_ms.ok_or_else(missing)?);
    }
    Ok(BenchRow {
        scene: name.into(),
        resolution: scene.resolution,
        lights: scene.lighting.lights.len(),
        bytes_per_pixel: (
            general.features().gbuffer_bytes_per_pixel(),
            special.features().gbuffer_bytes_per_pixel(),
        ),
        shade: (Stats::of(&mut gs), Stats::of(&mut ss)),
        gbuffer: (Stats::of(&mut gg), Stats::of(&mut sg)),
        runs,
    })
}

/// The results as a Markdown table.
pub fn markdown(rows: &[BenchRow], device: &str) -> String {
    let mut s = format!(
        "Device: {device}. Lighting-pass GPU time (timestamps), median of the runs after warm-up \
         [10th–90th percentile]; G-buffer bytes per pixel of the color attachments.\n\n\
         | scene | resolution | lights | G-buffer B/px general → specialized | lighting pass general (ms) | lighting pass specialized (ms) | speed-up | G-buffer pass general → specialized (ms) | runs |\n\
         |---|---|---:|---|---:|---:|---:|---|---:|\n"
    );
    for r in rows {
        let st = |x: &Stats| format!("{:.1} [{:.1}–{:.1}]", x.median, x.p10, x.p90);
        s.push_str(&format!(
            "| {} | {}×{} | {} | {} → {} ({:.1}× fewer) | {} | {} | **{:.2}×** | {:.1} → {:.1} | {} |\n",
            r.scene,
            r.resolution[0],
            r.resolution[1],
            r.lights,
            r.bytes_per_pixel.0,
            r.bytes_per_pixel.1,
            r.bytes_per_pixel.0 as f64 / r.bytes_per_pixel.1 as f64,
            st(&r.shade.0),
            st(&r.shade.1),
            r.shade_speedup(),
            r.gbuffer.0.median,
            r.gbuffer.1.median,
            r.runs
        ));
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
    ];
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
        ]
    });
    crate::csv_out::to_csv(&header, records)
}
