//! The report's per-scene plot: error against shading time, both on log
//! scales, one labelled point per variant, GPU and CPU rows told apart, the
//! Pareto front marked, and the 8-bit visibility threshold drawn. Also the
//! Pareto front itself, which the table marks too.
//!
//! Text is drawn with DejaVu Sans loaded at run time from the system's
//! `fonts-dejavu-core` files; without it the plot is still written, with
//! points and lines but no text.

use std::error::Error as StdError;
use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Row;
use deferlight::error::{Error, Result};

/// Plot size in pixels.
pub const PLOT_SIZE: (u32, u32) = (900, 600);

/// Zero errors are drawn at this value on the log axis (the axis says so).
pub const ERROR_FLOOR: f64 = 1e-9;

/// Times below this (ms) are drawn at it on the log axis.
const TIME_FLOOR: f64 = 1e-6;

/// The 8-bit visibility threshold: one step of an 8-bit channel.
pub const EIGHT_BIT_STEP: f64 = 1.0 / 255.0;

/// Where the font is read from (Debian's `fonts-dejavu-core`).
pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The error a row is ranked and plotted by: its largest absolute error;
/// infinite when that is NaN or the frame had non-finite pixels (their error
/// is unknown, so it counts as the worst).
pub fn ranked_error(row: &Row) -> f64 {
    let e = row.error.max_abs;
    if e.is_nan() || row.error.non_finite > 0 {
        f64::INFINITY
    } else {
        e
    }
}

/// Indices of the rows on the Pareto front of (median shading time, ranked
/// error), lower being better in both, sorted by time (then error): the rows
/// no other row beats in one without losing in the other. Rows with a
/// non-finite time or error are never on it. Call it with one scene's rows.
pub fn pareto_front(rows: &[Row]) -> Vec<usize> {
    let keys: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.shade_ms.median, ranked_error(r)))
        .collect();
    front_of(&keys)
}

/// [`pareto_front`] of (time, error) pairs.
pub(crate) fn front_of(keys: &[(f64, f64)]) -> Vec<usize> {
    let eligible: Vec<usize> = (0..keys.len())
        .filter(|&i| keys[i].0.is_finite() && keys[i].1.is_finite())
        .collect();
    let dominated = |i: usize| {
        let (ti, ei) = keys[i];
        eligible.iter().any(|&j| {
            let (tj, ej) = keys[j];
            tj <= ti && ej <= ei && (tj < ti || ej < ei)
        })
    };
    let mut front: Vec<usize> = eligible
        .iter()
        .copied()
        .filter(|&i| !dominated(i))
        .collect();
    front.sort_by(|&a, &b| {
        let (ka, kb) = (keys[a], keys[b]);
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    front
}

/// Writes the plot of one scene's rows to `path` as a PNG of [`PLOT_SIZE`].
/// Rows with a non-finite time are left out; rows with non-finite error are
/// drawn on the top edge, labelled so. Works for no rows at all (empty axes).
pub fn plot_scene(path: &Path, scene: &str, rows: &[Row]) -> Result<()> {
    write_png(path, PLOT_SIZE, |buf| draw(buf, scene, rows, font_loaded()))
}

/// Draws into a white RGB buffer of `size` with `draw` and writes it as a PNG
/// (errors name `path`).
pub(crate) fn write_png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&mut [u8]) -> DrawResult,
) -> Result<()> {
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    let fail = |reason: String| Error::Image {
        path: path.to_path_buf(),
        reason,
    };
    draw(&mut buf).map_err(|e| fail(e.to_string()))?;
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| fail("plot buffer has the wrong size".into()))?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| fail(e.to_string()))
}

/// Registers DejaVu Sans as plotters' `sans-serif` once per process; false
/// when the file is missing or not a font.
pub(crate) fn font_loaded() -> bool {
    static LOADED: OnceLock<bool> = OnceLock::new();
    *LOADED.get_or_init(|| {
        let Ok(bytes) = std::fs::read(FONT_PATH) else {
            return false;
        };
        // plotters keeps registered fonts for the life of the process and
        // wants `'static` bytes; this runs once, so the leak is bounded.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
    })
}

/// One point to draw.
struct Point {
    time: f64,
    error: f64,
    label: String,
    gpu: bool,
    /// The row's own (time, ranked error), for the front.
    key: (f64, f64),
}

pub(crate) type DrawResult = std::result::Result<(), Box<dyn StdError>>;

/// The points (floors applied, non-finite errors at `top`) and axis ranges.
fn layout(rows: &[Row]) -> (Vec<Point>, (f64, f64), (f64, f64)) {
    let finite: Vec<&Row> = rows
        .iter()
        .filter(|r| r.shade_ms.median.is_finite())
        .collect();
    let times = finite.iter().map(|r| r.shade_ms.median.max(TIME_FLOOR));
    let (t0, t1) = times.fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
    let (t0, t1) = if t1 > 0.0 {
        (t0 / 2.0, t1 * 2.0)
    } else {
        (0.1, 10.0)
    };
    let errors = finite
        .iter()
        .map(|r| ranked_error(r))
        .filter(|e| e.is_finite());
    let (e0, e1) = errors.fold((EIGHT_BIT_STEP, EIGHT_BIT_STEP), |(a, b), e| {
        (a.min(e.max(ERROR_FLOOR)), b.max(e))
    });
    let (e0, top) = (e0 / 5.0, e1 * 5.0);
    let points = finite
        .into_iter()
        .map(|r| {
            let e = ranked_error(r);
            let suffix = if !e.is_finite() {
                " (non-finite)"
            } else if e < ERROR_FLOOR {
                " (error 0)"
            } else {
                ""
            };
            Point {
                time: r.shade_ms.median.max(TIME_FLOOR),
                error: if e.is_finite() {
                    e.max(ERROR_FLOOR)
                } else {
                    top
                },
                label: format!("{}{suffix}", r.variant),
                gpu: r.kind == "gpu",
                key: (r.shade_ms.median, e),
            }
        })
        .collect();
    (points, (t0, t1), (e0, top))
}

fn draw(buf: &mut [u8], scene: &str, rows: &[Row], text: bool) -> DrawResult {
    let root = BitMapBackend::with_buffer(buf, PLOT_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let (points, (t0, t1), (e0, e1)) = layout(rows);
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder
            .caption(
                format!("{scene}: error against shading time"),
                ("sans-serif", 22),
            )
            .x_label_area_size(45)
            .y_label_area_size(75);
    }
    let mut chart = builder.build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())?;
    if text {
        chart
            .configure_mesh()
            .x_desc("shading time, ms (median; log scale)")
            .y_desc(format!(
                "max abs error vs float64 (log; 0 drawn at {ERROR_FLOOR:e})"
            ))
            .x_label_formatter(&|v| format!("{v}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 14))
            .draw()?;
    } else {
        chart
            .plotting_area()
            .draw(&Rectangle::new([(t0, e0), (t1, e1)], BLACK.stroke_width(1)))?;
    }
    draw_series(&mut chart, &points, (t0, t1), text)?;
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<
        plotters::coord::combinators::LogCoord<f64>,
        plotters::coord::combinators::LogCoord<f64>,
    >,
>;

const GPU_COLOR: RGBColor = RGBColor(31, 119, 180);
const CPU_COLOR: RGBColor = RGBColor(214, 39, 40);
const FRONT_COLOR: RGBColor = RGBColor(44, 160, 44);

fn draw_series(
    chart: &mut Chart<'_, '_>,
    points: &[Point],
    x: (f64, f64),
    text: bool,
) -> DrawResult {
    let threshold = chart.draw_series(DashedLineSeries::new(
        [(x.0, EIGHT_BIT_STEP), (x.1, EIGHT_BIT_STEP)],
        8,
        6,
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    if text {
        threshold
            .label("1/255: 8-bit visible")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    let keys: Vec<(f64, f64)> = points.iter().map(|p| p.key).collect();
    let front: Vec<(f64, f64)> = front_of(&keys)
        .into_iter()
        .map(|i| (points[i].time, points[i].error))
        .collect();
    let line = chart.draw_series(LineSeries::new(front.clone(), FRONT_COLOR.stroke_width(2)))?;
    if text {
        line.label("Pareto front (ringed)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], FRONT_COLOR.stroke_width(2)));
    }
    chart.draw_series(
        front
            .iter()
            .map(|&c| Circle::new(c, 9, FRONT_COLOR.stroke_width(2))),
    )?;
    let gpu = chart.draw_series(
        points
            .iter()
            .filter(|p| p.gpu)
            .map(|p| Circle::new((p.time, p.error), 5, GPU_COLOR.filled())),
    )?;
    if text {
        gpu.label("GPU variant")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, GPU_COLOR.filled()));
    }
    let cpu = chart.draw_series(
        points
            .iter()
            .filter(|p| !p.gpu)
            .map(|p| TriangleMarker::new((p.time, p.error), 7, CPU_COLOR.filled())),
    )?;
    if text {
        cpu.label("CPU peer")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, CPU_COLOR.filled()));
        draw_labels(chart, points, x)?;
    }
    Ok(())
}

/// Each point's variant name, and the threshold's name at its left end.
fn draw_labels(chart: &mut Chart<'_, '_>, points: &[Point], x: (f64, f64)) -> DrawResult {
    chart.draw_series(std::iter::once(
        EmptyElement::at((x.0, EIGHT_BIT_STEP))
            + Text::new("8-bit visible", (6, -16), ("sans-serif", 13)),
    ))?;
    // Labels of points in the right quarter extend to the left, so they
    // stay inside the plot.
    let right_quarter = x.0 * (x.1 / x.0).powf(0.75);
    chart.draw_series(points.iter().map(|p| {
        let (h, dx) = if p.time > right_quarter {
            (HPos::Right, -8)
        } else {
            (HPos::Left, 8)
        };
        let font = ("sans-serif", 13).into_font();
        let style = TextStyle::from(font).pos(Pos::new(h, VPos::Top));
        EmptyElement::at((p.time, p.error)) + Text::new(p.label.clone(), (dx, -16), style)
    }))?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{ErrorMetrics, Timing};

    pub(crate) fn row(variant: &str, kind: &'static str, ms: f64, max_abs: f64) -> Row {
        Row {
            scene: "s".into(),
            variant: variant.into(),
            kind,
            gbuffer_bytes_per_pixel: if kind == "gpu" { 112 } else { 0 },
            shade_ms: Timing {
                median: ms,
                p10: ms * 0.9,
                p90: ms * 1.2,
            },
            gbuffer_ms: (kind == "gpu").then_some(Timing {
                median: 0.3,
                p10: 0.25,
                p90: 0.4,
            }),
            frame_ms: Timing {
                median: ms + 1.0,
                p10: ms + 0.9,
                p90: ms + 1.3,
            },
            error: ErrorMetrics {
                lit_pixels: 1000,
                max_abs,
                rmse: max_abs / 3.0,
                psnr_db: if max_abs > 0.0 {
                    -20.0 * (max_abs / 3.0).log10()
                } else {
                    f64::INFINITY
                },
                p999_abs: max_abs * 0.8,
                pct_8bit_differ: if max_abs > EIGHT_BIT_STEP / 2.0 {
                    3.0
                } else {
                    0.0
                },
                non_finite: 0,
            },
        }
    }

    #[test]
    fn pareto_front_keeps_only_undominated_rows_sorted_by_time() {
        let rows = [
            row("exact", "gpu", 1.0, 1e-7),     // 0: front
            row("half", "gpu", 0.5, 1e-3),      // 1: front
            row("slow-bad", "gpu", 2.0, 1e-3),  // 2: dominated by 0
            row("cpu-f64", "cpu", 40.0, 0.0),   // 3: front (zero error)
            row("cpu-f32", "cpu", 10.0, 1e-7),  // 4: dominated by 0 (tie in error)
            row("tiny", "gpu", 0.2, 0.1),       // 5: front
            row("nan", "gpu", 0.1, f64::NAN),   // 6: never
            row("inf-t", "gpu", f64::NAN, 0.0), // 7: never
        ];
        assert_eq!(pareto_front(&rows), vec![5, 1, 0, 3]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn equal_rows_are_both_on_the_front_and_non_finite_pixels_rank_worst() {
        let mut rows = vec![row("a", "gpu", 1.0, 1e-3), row("b", "gpu", 1.0, 1e-3)];
        assert_eq!(pareto_front(&rows), vec![0, 1]);
        rows[0].error.non_finite = 1;
        assert_eq!(ranked_error(&rows[0]), f64::INFINITY);
        assert_eq!(pareto_front(&rows), vec![1]);
    }

    fn sample_rows() -> Vec<Row> {
        vec![
            row("exact", "gpu", 0.9, 1.2e-7),
            row("normal=oct16", "gpu", 0.7, 2e-4),
            row("position=f16", "gpu", 0.6, 8e-3),
            row("all-f16", "gpu", 0.45, 3e-2),
            row("fast-math", "gpu", 0.8, 3e-6),
            row("cpu-f32-rayon", "cpu", 35.0, 9e-8),
            row("cpu-f64-rayon", "cpu", 80.0, 0.0),
        ]
    }

    #[test]
    fn plot_is_written_as_a_png_of_the_plot_size() {
        let dir = std::env::temp_dir().join(format!("deferlight-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.png");
        let mut rows = sample_rows();
        rows[3].error.non_finite = 2;
        plot_scene(&path, "sample", &rows).unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!((img.width(), img.height()), PLOT_SIZE);
        plot_scene(&dir.join("empty.png"), "empty", &[]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn plot_without_a_font_draws_without_text() {
        let (w, h) = PLOT_SIZE;
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        draw(&mut buf, "s", &sample_rows(), false).unwrap();
        assert!(buf.iter().any(|&b| b != 255), "something was drawn");
    }

    #[test]
    fn unwritable_path_is_an_image_error() {
        let bad = Path::new("/nonexistent-dir/for/sure/plot.png");
        match plot_scene(bad, "s", &sample_rows()) {
            Err(Error::Image { path, .. }) => assert_eq!(path, bad),
            other => panic!("expected Error::Image, got {other:?}"),
        }
    }

    /// The sample plot carries its text (title, axes, point labels): drawn
    /// with the font it differs from the same plot drawn without. Also
    /// written to `$DEFERLIGHT_PLOT_SAMPLE`, when set, for a look.
    #[test]
    fn sample_plot_draws_its_labels() {
        assert!(
            font_loaded(),
            "the plot font {FONT_PATH} is missing (Debian package fonts-dejavu-core)"
        );
        let (w, h) = PLOT_SIZE;
        let mut with_text = vec![0u8; w as usize * h as usize * 3];
        let mut without = with_text.clone();
        draw(&mut with_text, "sample scene", &sample_rows(), true).unwrap();
        draw(&mut without, "sample scene", &sample_rows(), false).unwrap();
        let differ = with_text
            .iter()
            .zip(&without)
            .filter(|(a, b)| a != b)
            .count();
        assert!(differ > 1000, "only {differ} bytes of text were drawn");
        if let Some(path) = std::env::var_os("DEFERLIGHT_PLOT_SAMPLE") {
            plot_scene(Path::new(&path), "sample scene", &sample_rows()).unwrap();
        }
    }
}
