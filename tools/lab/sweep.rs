//! The light-count benchmark of many-light mode: GPU time of the culling and
//! lighting passes for a sweep of light counts × {brute force, tiled} ×
//! resolutions, median of many runs after warm-up, with each tiled frame's
//! largest difference from the brute-force frame and the mean tile list
//! length. The lights are the scene's first N (its generator's stream), so
//! the light density grows with N and the tile lists with it.
//!
//! Brute force stops at the first light count whose frame exceeds
//! [`SweepOptions::brute_limit_ms`]: that count is measured by that one frame
//! ([`SweepRow::over_limit`]) and larger counts are not run.
use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::light_stats::{light_stats, LightStats};
use crate::report::plot::DrawResult;
use crate::report::Timing;
use deferlight::error::{Error, Result};
use deferlight::lighting::Culling;
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{PassTimings, PipelineKind, RenderOptions, Renderer};
use deferlight::scene::Scene;
use deferlight::vk::Context;

/// What to sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Light counts (each at most the scene's number of lights).
    pub counts: Vec<usize>,
    /// Modes, in the order they run per count (brute force first gives the
    /// tiled frame something to compare with).
    pub modes: Vec<Culling>,
    /// Resolutions, [width, height].
    pub resolutions: Vec<[u32; 2]>,
    /// Timed runs per point.
    pub runs: usize,
    /// Untimed frames first (lavapipe compiles at the first dispatch).
    pub warmup: usize,
    /// Brute force stops after the first count whose frame takes longer.
    pub brute_limit_ms: f64,
    /// Keep the lights per tile about constant: at N lights every cut-off
    /// radius is scaled by `sqrt(counts[0] / N)` (k1 and k2 rescaled so the
    /// radius scales exactly), so that N × radius², and with the thin light
    /// box the lights per tile, stay about the same while N grows.
    pub constant_tile_load: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            counts: vec![8, 64, 256, 1024, 4096, 16384, 65536],
            modes: vec![Culling::Brute, Culling::Tiled],
            resolutions: vec![[640, 360], [1280, 720]],
            runs: 10,
            warmup: 1,
            brute_limit_ms: 20_000.0,
            constant_tile_load: false,
        }
    }
}

/// One measured point.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// Lights in the scene.
    pub lights: usize,
    /// Culling mode.
    pub mode: Culling,
    /// Resolution.
    pub width: u32,
    /// Resolution.
    pub height: u32,
    /// Timed runs (1 for a brute-force point over the limit).
    pub runs: usize,
    /// Culling pass (tiled only).
    pub cull_ms: Option<Timing>,
    /// Lighting pass.
    pub shade_ms: Timing,
    /// G-buffer pass.
    pub gbuffer_ms: Timing,
    /// Culling + lighting (the many-light cost; the G-buffer pass does not
    /// depend on the lights).
    pub total_ms: Timing,
    /// Tiled only: largest component difference from the brute-force frame
    /// (None when brute force did not run at this count).
    pub max_abs_error_vs_brute: Option<f64>,
    /// Tiled only: mean lights per tile (every depth slice's lists, without
    /// repeats; tiles with geometry and without).
    pub tile_lights_mean: Option<f64>,
    /// Brute force: this frame exceeded the limit, so larger counts were not run.
    pub over_limit: bool,
    /// The efficiency counters of the first frame (per-pixel means over the
    /// covered pixels: [`crate::light_stats`]).
    pub stats: LightStats,
}

/// A culling mode as the scene file, the CLI and the CSV spell it.
pub fn culling_name(c: Culling) -> &'static str {
    match c {
        Culling::Tiled => "tiled",
        Culling::Brute => "brute",
    }
}

/// The first of `counts` that `scene` cannot sweep: 0, or more lights than
/// it has.
pub fn bad_count(scene: &Scene, counts: &[usize]) -> Option<usize> {
    let available = scene.lighting.lights.len();
    counts.iter().copied().find(|n| *n > available || *n == 0)
}

/// Runs the sweep on `scene` (a many-light scene). `step` is called before
/// each point with its description (for a progress bar).
pub fn run(
    ctx: &Context,
    scene: &Scene,
    options: &SweepOptions,
    mut step: impl FnMut(&str),
) -> Result<Vec<SweepRow>> {
    let Some(many) = scene.many_lights else {
        return Err(Error::scene(
            &scene.source,
            "many_lights",
            "missing: the light-count benchmark needs a many-light scene",
        ));
    };
    if let Some(n) = bad_count(scene, &options.counts) {
        let available = scene.lighting.lights.len();
        return Err(Error::invalid(
            "options.counts",
            format!(
                "{n} lights: the scene {} has {available} (counts are 1 to {available})",
                scene.source.display()
            ),
        ));
    }
    if options.runs == 0 {
        return Err(Error::invalid("options.runs", "at least 1 run is needed"));
    }
    let mut rows = Vec::new();
    for &[width, height] in &options.resolutions {
        let mut brute_stopped = false;
        for &n in &options.counts {
            let mut brute_pixels: Option<Vec<[f32; 4]>> = None;
            for &mode in &options.modes {
                step(&format!(
                    "{width}x{height}, {n} lights, {}",
                    culling_name(mode)
                ));
                if mode == Culling::Brute && brute_stopped {
                    continue;
                }
                let mut s = scene.clone();
                s.resolution = [width, height];
                s.lighting.lights.truncate(n);
                if options.constant_tile_load {
                    let scale = (options.counts[0] as f64 / n as f64).sqrt();
                    for l in &mut s.lighting.lights {
                        scale_radius(l, scale);
                    }
                }
                s.many_lights = Some(deferlight::lighting::ManyLights {
                    culling: mode,
                    ..many
                });
                let mut r = Renderer::with_config(
                    ctx,
                    &s,
                    &RendererConfig {
                        pipeline: PipelineKind::Specialized,
                        ..RendererConfig::default()
                    },
                )?;
                // The first frame: read back (for the comparison) and untimed,
                // unless it is over the limit, which ends brute force here.
                let first = r.render(RenderOptions { read_gbuffer: true })?;
                // Tiled: the tile lists, read back once for the counters and
                // the mean list length.
                let tiles = r.tile_light_lists()?;
                let stats = {
                    let g = first.gbuffer.as_ref().ok_or_else(|| {
                        unreachable!("the sweep's frame was rendered with read_gbuffer")
                    })?;
                    let lights = &s.lighting.lights;
                    let radii = deferlight::lighting::cutoff::radii(lights, many.epsilon);
                    light_stats(g, lights, &radii, tiles.as_deref(), ctx.subgroup_size())
                };
                let first_total = passes_ms(&first.timings)?;
                let mut samples: Vec<PassTimings> = Vec::new();
                let over = mode == Culling::Brute && first_total > options.brute_limit_ms;
                if over {
                    samples.push(first.timings);
                    brute_stopped = true;
                } else {
                    for _ in 1..options.warmup {
                        r.render_timed()?;
                    }
                    for _ in 0..options.runs {
                        samples.push(r.render_timed()?);
                    }
                }
                let (error, tile_mean) = match mode {
                    Culling::Brute => {
                        brute_pixels = Some(first.pixels);
                        (None, None)
                    }
                    Culling::Tiled => {
                        let e = brute_pixels.as_ref().map(|b| max_abs(b, &first.pixels));
                        let counts = tiles.as_deref().unwrap_or_default();
                        let mean = (!counts.is_empty()).then(|| {
                            counts.iter().map(|t| t.union().len() as f64).sum::<f64>()
                                / counts.len() as f64
                        });
                        (e, mean)
                    }
                };
                rows.push(SweepRow {
                    stats,
                    ..row(n, mode, [width, height], &samples, error, tile_mean, over)?
                });
            }
        }
    }
    Ok(rows)
}

/// Scales the cut-off radius of `l` by `s` at every ε: `k2 r² + k1 r + k0 =
/// c/ε` still holds at `s r` with `k1 / s` and `k2 / s²`.
fn scale_radius(l: &mut deferlight::lighting::Light, s: f64) {
    if l.is_directional() {
        return;
    }
    l.attenuation[1] = (f64::from(l.attenuation[1]) / s) as f32;
    l.attenuation[2] = (f64::from(l.attenuation[2]) / (s * s)) as f32;
}

fn passes_ms(t: &PassTimings) -> Result<f64> {
    let shade = t
        .shade_ms
        .ok_or_else(|| Error::MissingFeature("timestamp queries on the queue".into()))?;
    Ok(shade + t.cull_ms.unwrap_or(0.0))
}

fn max_abs(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..4).map(move |c| (x[c] - y[c]).abs() as f64))
        .fold(0.0, f64::max)
}

fn row(
    lights: usize,
    mode: Culling,
    [width, height]: [u32; 2],
    samples: &[PassTimings],
    max_abs_error_vs_brute: Option<f64>,
    tile_lights_mean: Option<f64>,
    over_limit: bool,
) -> Result<SweepRow> {
    let series = |f: &dyn Fn(&PassTimings) -> Option<f64>| -> Vec<f64> {
        samples.iter().filter_map(f).collect()
    };
    let mut total = samples.iter().map(passes_ms).collect::<Result<Vec<_>>>()?;
    let mut cull = series(&|t| t.cull_ms);
    Ok(SweepRow {
        lights,
        mode,
        width,
        height,
        runs: samples.len(),
        cull_ms: (!cull.is_empty()).then(|| Timing::of(&mut cull)),
        shade_ms: Timing::of(&mut series(&|t| t.shade_ms)),
        gbuffer_ms: Timing::of(&mut series(&|t| t.gbuffer_ms)),
        total_ms: Timing::of(&mut total),
        max_abs_error_vs_brute,
        tile_lights_mean,
        over_limit,
        // Set by the caller.
        stats: LightStats::default(),
    })
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.digits$}"))
}

/// The rows as CSV.
pub fn csv(rows: &[SweepRow]) -> String {
    let header = [
        "lights",
        "mode",
        "width",
        "height",
        "runs",
        "cull_ms_median",
        "shade_ms_median",
        "gbuffer_ms_median",
        "total_ms_median",
        "total_ms_p10",
        "total_ms_p90",
        "max_abs_error_vs_brute",
        "tile_lights_mean",
        "over_limit",
        "light_tests_per_pixel_mean",
        "lights_in_range_per_pixel_mean",
        "lane_evaluations_per_pixel_mean",
        "lanes",
        "efficiency_r",
    ];
    let records = rows.iter().map(|r| {
        vec![
            r.lights.to_string(),
            culling_name(r.mode).to_string(),
            r.width.to_string(),
            r.height.to_string(),
            r.runs.to_string(),
            // Times in full precision: a replot from the CSV draws the same
            // points as the sweep did.
            r.cull_ms.map_or(String::new(), |t| t.median.to_string()),
            r.shade_ms.median.to_string(),
            r.gbuffer_ms.median.to_string(),
            r.total_ms.median.to_string(),
            r.total_ms.p10.to_string(),
            r.total_ms.p90.to_string(),
            r.max_abs_error_vs_brute
                .map_or(String::new(), |e| format!("{e:.3e}")),
            opt(r.tile_lights_mean, 1),
            r.over_limit.to_string(),
            format!("{:.3}", r.stats.tests),
            format!("{:.3}", r.stats.in_range),
            format!("{:.3}", r.stats.lane_evaluations),
            r.stats.lanes.to_string(),
            format!("{:.3}", r.stats.efficiency()),
        ]
    });
    crate::csv_out::to_csv(&header, records)
}

/// A Markdown table: per resolution and light count, brute force against
/// tiled (culling + lighting pass medians), the speed-up and the difference.
pub fn markdown(rows: &[SweepRow], device: &str, limit_ms: f64) -> String {
    let mut s = format!(
        "Culling + lighting pass, GPU time (timestamps), median of the runs shown, on {device}.\n\n\
         | Resolution | Lights | Brute force ms | Tiled ms (cull + shade) | Speed-up | Lights per tile (mean) | Tiled vs brute, max abs |\n\
         |---|---:|---:|---:|---:|---:|---:|\n"
    );
    let mut stopped_note = Vec::new();
    for t in rows.iter().filter(|r| r.mode == Culling::Tiled) {
        let brute = rows.iter().find(|b| {
            b.mode == Culling::Brute
                && b.lights == t.lights
                && b.width == t.width
                && b.height == t.height
        });
        let (bt, speed) = match brute {
            Some(b) => (
                format!(
                    "{:.1}{}",
                    b.total_ms.median,
                    if b.over_limit {
                        " (1 frame, over the limit)"
                    } else {
                        ""
                    }
                ),
                format!("{:.1}×", b.total_ms.median / t.total_ms.median),
            ),
            None => ("not run".into(), "–".into()),
        };
        if let Some(b) = brute.filter(|b| b.over_limit) {
            stopped_note.push(format!(
                "at {}×{} brute force stopped after {} lights (a frame over {:.0} s)",
                b.width,
                b.height,
                b.lights,
                limit_ms / 1e3
            ));
        }
        let _ = writeln!(
            s,
            "| {}×{} | {} | {} | {:.1} ({} + {:.1}) | {} | {} | {} |",
            t.width,
            t.height,
            t.lights,
            bt,
            t.total_ms.median,
            opt(t.cull_ms.map(|c| c.median), 1),
            t.shade_ms.median,
            speed,
            opt(t.tile_lights_mean, 1),
            t.max_abs_error_vs_brute
                .map_or("–".into(), |e| format!("{e:.1e}")),
        );
    }
    if !stopped_note.is_empty() {
        let _ = writeln!(s, "\nBrute force: {}.", stopped_note.join("; "));
    }
    s
}

/// The rows of a sweep's CSV ([`csv`](fn@csv)) with what [`plot`] draws: light
/// count, mode, resolution, runs, the total time's median and spread, and
/// whether a point is over the limit; the other fields read as zero or none.
/// What `deferlight bench SCENE --replot CSV --plot PNG` redraws from.
/// Errors name the line and column.
pub fn read_plot_rows(text: &str) -> std::result::Result<Vec<SweepRow>, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no {name} column: not a light-count sweep's CSV"))
    };
    let at = [
        "lights",
        "mode",
        "width",
        "height",
        "runs",
        "total_ms_median",
        "total_ms_p10",
        "total_ms_p90",
        "over_limit",
    ]
    .into_iter()
    .map(col)
    .collect::<std::result::Result<Vec<usize>, String>>()?;
    let mut rows = Vec::new();
    for (n, record) in reader.records().enumerate() {
        let line = n + 2;
        let r = record.map_err(|e| format!("line {line}: {e}"))?;
        let bad = |i: usize| format!("line {line}, {}: {:?}", &header[at[i]], &r[at[i]]);
        let int = |i: usize| r[at[i]].parse::<usize>().map_err(|_| bad(i));
        let ms = |i: usize| r[at[i]].parse::<f64>().map_err(|_| bad(i));
        let mode = [Culling::Tiled, Culling::Brute]
            .into_iter()
            .find(|c| culling_name(*c) == &r[at[1]])
            .ok_or_else(|| bad(1))?;
        let total = Timing {
            median: ms(5)?,
            p10: ms(6)?,
            p90: ms(7)?,
        };
        let zero = Timing {
            median: 0.0,
            p10: 0.0,
            p90: 0.0,
        };
        rows.push(SweepRow {
            lights: int(0)?,
            mode,
            width: int(2)? as u32,
            height: int(3)? as u32,
            runs: int(4)?,
            cull_ms: None,
            shade_ms: zero,
            gbuffer_ms: zero,
            total_ms: total,
            max_abs_error_vs_brute: None,
            tile_lights_mean: None,
            over_limit: match &r[at[8]] {
                "true" => true,
                "false" => false,
                _ => return Err(bad(8)),
            },
            stats: LightStats::default(),
        });
    }
    Ok(rows)
}

/// Plots total time against light count, log–log, one line per mode and
/// resolution, to a PNG. A brute-force point over the limit (one frame,
/// after which brute force stops) is drawn hollow, joined by a dashed line.
pub fn plot(path: &Path, rows: &[SweepRow], title: &str) -> Result<()> {
    let size = (900u32, 600u32);
    crate::report::plot::write_png(path, size, |buf| {
        draw(buf, size, rows, title, crate::report::plot::font_loaded())
    })
}

/// The legend entry of the hollow points.
const OVER_LIMIT_LEGEND: &str = "hollow, dashed: over the limit (one frame; brute force stops)";

fn draw(
    buf: &mut [u8],
    size: (u32, u32),
    rows: &[SweepRow],
    title: &str,
    text: bool,
) -> DrawResult {
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE)?;
    let xs = rows.iter().map(|r| r.lights as f64);
    let ys = rows.iter().map(|r| r.total_ms.median.max(1e-3));
    let (x0, x1) = xs.fold((f64::MAX, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    let (y0, y1) = ys.fold((f64::MAX, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    if rows.is_empty() {
        root.present()?;
        return Ok(());
    }
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder
            .caption(title, ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    let mut chart = builder.build_cartesian_2d(
        (x0 * 0.8..x1 * 1.25).log_scale(),
        // Headroom above the slowest point for the legend (upper left).
        (y0 * 0.7..y1 * 8.0).log_scale(),
    )?;
    if text {
        chart
            .configure_mesh()
            .x_desc("lights (log scale)")
            .y_desc("culling + lighting pass, ms (median; log scale)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v}"))
            .label_style(("sans-serif", 14))
            .draw()?;
    }
    let mut series: Vec<(Culling, [u32; 2])> = Vec::new();
    for r in rows {
        let k = (r.mode, [r.width, r.height]);
        if !series.contains(&k) {
            series.push(k);
        }
    }
    let mut any_over = false;
    let colors = [
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
    ];
    for (k, (mode, res)) in series.iter().enumerate() {
        let color = colors[k % colors.len()];
        let of: Vec<&SweepRow> = rows
            .iter()
            .filter(|r| r.mode == *mode && [r.width, r.height] == *res)
            .collect();
        let point = |r: &SweepRow| (r.lights as f64, r.total_ms.median.max(1e-3));
        let pts: Vec<(f64, f64)> = of
            .iter()
            .filter(|r| !r.over_limit)
            .map(|r| point(r))
            .collect();
        let over: Vec<(f64, f64)> = of
            .iter()
            .filter(|r| r.over_limit)
            .map(|r| point(r))
            .collect();
        let style = if *mode == Culling::Brute {
            color.stroke_width(2)
        } else {
            color.stroke_width(3)
        };
        let line = chart.draw_series(LineSeries::new(pts.clone(), style))?;
        if text {
            line.label(format!("{} {}x{}", culling_name(*mode), res[0], res[1]))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        if let (Some(&last), false) = (pts.last(), over.is_empty()) {
            let dashed: Vec<(f64, f64)> =
                std::iter::once(last).chain(over.iter().copied()).collect();
            chart.draw_series(DashedLineSeries::new(dashed, 6, 5, color.stroke_width(2)))?;
        }
        chart.draw_series(
            over.iter()
                .map(|&p| Circle::new(p, 6, WHITE.filled()))
                .chain(
                    over.iter()
                        .map(|&p| Circle::new(p, 6, color.stroke_width(2))),
                ),
        )?;
        any_over |= !over.is_empty();
    }
    if text && any_over {
        // A legend entry for the hollow points (an empty series).
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(OVER_LIMIT_LEGEND)
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
    }
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}
