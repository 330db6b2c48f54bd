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

/// One step of an 8-bit channel.
pub const EIGHT_BIT_STEP: f64 = 1.0 / 255.0;

/// The one threshold of the report, in its rule, its plot and its text: an
/// error of at most half an 8-bit step (0.5/255) is invisible in 8 bits (a
/// pixel's 8-bit value moves by at most one level, and only where it sits
/// on a rounding boundary).
pub const INVISIBLE_8BIT: f64 = 0.5 * EIGHT_BIT_STEP;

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
    write_png(path, PLOT_SIZE, |buf| {
        draw(buf, scene, rows, font_loaded()).map(|_| ())
    })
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
    crate::files::save_image(path, |w| img.write_to(w, image::ImageFormat::Png))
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
    /// The scene's recommended variant ([`super::table::recommended`]).
    recommended: bool,
    /// The row's own (time, ranked error), for the front.
    key: (f64, f64),
}

pub(crate) type DrawResult = std::result::Result<(), Box<dyn StdError>>;

/// The boxes (pixels) of the text a plot drew: the threshold's name, the
/// legend, then one label per point; none without a font.
type TextBoxes = std::result::Result<Vec<Bbox>, Box<dyn StdError>>;

/// The points (floors applied, non-finite errors at `top`) and axis ranges.
fn layout(rows: &[Row]) -> (Vec<Point>, (f64, f64), (f64, f64)) {
    let finite: Vec<&Row> = rows
        .iter()
        .filter(|r| r.shade_ms.median.is_finite())
        .collect();
    let times = finite.iter().map(|r| r.shade_ms.median.max(TIME_FLOOR));
    let (t0, t1) = times.fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
    // Round ends (1, 2 or 5 times a power of ten): plotters' log axis
    // places its ticks from the start of the range, and names none in a
    // decade it starts inside.
    let (t0, t1) = if t1 > 0.0 {
        (round_down(t0 / 1.5), round_up(t1 * 1.5))
    } else {
        (0.1, 10.0)
    };
    let errors = finite
        .iter()
        .map(|r| ranked_error(r))
        .filter(|e| e.is_finite());
    let (e0, e1) = errors.fold((INVISIBLE_8BIT, INVISIBLE_8BIT), |(a, b), e| {
        (a.min(e.max(ERROR_FLOOR)), b.max(e))
    });
    let (e0, top) = (e0 / 5.0, e1 * 5.0);
    let pick = super::table::recommended(rows).map(|i| &rows[i]);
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
                recommended: pick.is_some_and(|p| std::ptr::eq(p, r)),
                key: (r.shade_ms.median, e),
            }
        })
        .collect();
    (points, (t0, t1), (e0, top))
}

fn draw(buf: &mut [u8], scene: &str, rows: &[Row], text: bool) -> TextBoxes {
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
        let last_tick = std::cell::Cell::new(f64::NAN);
        chart
            .configure_mesh()
            .x_desc("shading time, ms (median; log scale)")
            .y_desc(format!(
                "max abs error vs float64 (log; 0 drawn at {ERROR_FLOOR:e})"
            ))
            // Ask for a tick at every integer multiple; time_tick names few.
            .x_labels(60)
            .x_label_formatter(&|v| {
                // plotters repeats a decade's end as the next one's start:
                // name it once (drawn twice, it looks bold).
                if last_tick.replace(*v) == *v {
                    return String::new();
                }
                time_tick(*v, (t1 / t0).log10())
            })
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 14))
            .draw()?;
    } else {
        chart
            .plotting_area()
            .draw(&Rectangle::new([(t0, e0), (t1, e1)], BLACK.stroke_width(1)))?;
    }
    // The legend goes to the corner where it hides the fewest points.
    let legend = if text {
        let anchors: Vec<(i32, i32)> = points
            .iter()
            .map(|p| chart.backend_coord(&(p.time, p.error)))
            .collect();
        Some(legend_corner(chart.plotting_area(), &anchors)?)
    } else {
        None
    };
    let boxes = draw_series(&mut chart, &points, (t0, t1), legend.as_ref().map(|l| l.1))?;
    if let Some((corner, _)) = legend {
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", LEGEND_FONT))
            .draw()?;
    }
    root.present()?;
    Ok(boxes)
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
const REC_COLOR: RGBColor = RGBColor(255, 127, 14);

/// The series, and with `legend` (the legend's box: text is drawn) their
/// labels and legend entries.
fn draw_series(
    chart: &mut Chart<'_, '_>,
    points: &[Point],
    x: (f64, f64),
    legend: Option<Bbox>,
) -> TextBoxes {
    let text = legend.is_some();
    let threshold = chart.draw_series(DashedLineSeries::new(
        [(x.0, INVISIBLE_8BIT), (x.1, INVISIBLE_8BIT)],
        8,
        6,
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    if text {
        threshold
            .label(LEGEND[0])
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    let keys: Vec<(f64, f64)> = points.iter().map(|p| p.key).collect();
    let front: Vec<(f64, f64)> = front_of(&keys)
        .into_iter()
        .map(|i| (points[i].time, points[i].error))
        .collect();
    let line = chart.draw_series(LineSeries::new(front.clone(), FRONT_COLOR.stroke_width(2)))?;
    if text {
        line.label(LEGEND[1])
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
        gpu.label(LEGEND[2])
            .legend(|(x, y)| Circle::new((x + 10, y), 5, GPU_COLOR.filled()));
    }
    let cpu = chart.draw_series(
        points
            .iter()
            .filter(|p| !p.gpu)
            .map(|p| TriangleMarker::new((p.time, p.error), 7, CPU_COLOR.filled())),
    )?;
    if text {
        cpu.label(LEGEND[3])
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, CPU_COLOR.filled()));
    }
    // The recommended variant: a square around its point.
    let rec = chart.draw_series(points.iter().filter(|p| p.recommended).map(|p| {
        EmptyElement::at((p.time, p.error))
            + Rectangle::new([(-12, -12), (12, 12)], REC_COLOR.stroke_width(3))
    }))?;
    if text {
        rec.label(LEGEND[4]).legend(|(x, y)| {
            Rectangle::new([(x + 3, y - 7), (x + 17, y + 7)], REC_COLOR.stroke_width(3))
        });
        if let Some(legend) = legend {
            return draw_labels(chart, points, x, legend);
        }
    }
    Ok(Vec::new())
}

/// The largest 1, 2 or 5 times a power of ten at most `v`.
fn round_down(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * p)
        .find(|r| *r <= v * (1.0 + 1e-9))
        .unwrap_or(p)
}

/// The smallest 1, 2 or 5 times a power of ten at least `v`.
fn round_up(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|r| *r >= v * (1.0 - 1e-9))
        .unwrap_or(10.0 * p)
}

/// A time axis tick's label on an axis `decades` wide: 1, 2, 3, 5 and 7
/// times a power of ten (1, 2 and 5 beyond three decades, where the others
/// would run together); the log axis puts a tick at every integer multiple,
/// and the unnamed ones keep their grid line.
fn time_tick(v: f64, decades: f64) -> String {
    if v.is_nan() || v <= 0.0 {
        return String::new();
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    let named: &[f64] = if decades <= 3.0 {
        &[1.0, 2.0, 3.0, 5.0, 7.0, 10.0]
    } else {
        &[1.0, 2.0, 5.0, 10.0]
    };
    if named.iter().any(|m| (mantissa - m).abs() < 1e-6) {
        format!("{v}")
    } else {
        String::new()
    }
}

/// A box in pixels: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Bbox {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl Bbox {
    /// The box of `half` pixels around `(x, y)`.
    fn around((x, y): (i32, i32), half: i32) -> Bbox {
        Bbox {
            x: x - half,
            y: y - half,
            w: 2 * half,
            h: 2 * half,
        }
    }

    /// Area shared with `o`, the boxes first grown by `pad` on every side.
    fn overlap(&self, o: &Bbox, pad: i32) -> i64 {
        let w = (self.x + self.w + pad).min(o.x + o.w + pad) - (self.x - pad).max(o.x - pad);
        let h = (self.y + self.h + pad).min(o.y + o.h + pad) - (self.y - pad).max(o.y - pad);
        if w > 0 && h > 0 {
            i64::from(w) * i64::from(h)
        } else {
            0
        }
    }

    fn inside(&self, area: &Bbox) -> bool {
        self.x >= area.x
            && self.y >= area.y
            && self.x + self.w <= area.x + area.w
            && self.y + self.h <= area.y + area.h
    }

    /// The point of the box nearest to `(x, y)`.
    fn nearest(&self, (x, y): (i32, i32)) -> (i32, i32) {
        (
            x.clamp(self.x, self.x + self.w),
            y.clamp(self.y, self.y + self.h),
        )
    }
}

/// Half the size of the box a point's marker (and its front ring) takes.
const MARKER_HALF: i32 = 9;

/// Distances (pixels) from a point at which its label may sit, nearest
/// first; beyond the first, a leader line joins label and point.
const LABEL_RADII: [i32; 7] = [6, 18, 32, 50, 75, 105, 140];

/// Places one label of size `sizes[i]` near each anchor `anchors[i]`, all in
/// pixels: greedily, in the order given (the caller puts the important
/// labels first), each at the candidate spot (16 directions at each of
/// [`LABEL_RADII`]) of least cost. A spot that leaves `area` is never taken;
/// overlapping an earlier label or an obstacle (the legend, other text) costs
/// most, covering a marker next, and distance least. Returns each label's
/// box; labels overlap only where no spot in reach was free.
pub(crate) fn place_labels(
    anchors: &[(i32, i32)],
    sizes: &[(i32, i32)],
    area: Bbox,
    obstacles: &[Bbox],
) -> Vec<Bbox> {
    let markers: Vec<Bbox> = anchors
        .iter()
        .map(|&a| Bbox::around(a, MARKER_HALF))
        .collect();
    let mut placed: Vec<Bbox> = Vec::with_capacity(anchors.len());
    for (&(px, py), &(w, h)) in anchors.iter().zip(sizes) {
        let mut best: Option<(i64, Bbox)> = None;
        for (ri, &r) in LABEL_RADII.iter().enumerate() {
            for k in 0..16 {
                // East first, then alternating above and below, so that
                // among equal costs a label prefers the right and level.
                let order = [0, 1, 15, 2, 14, 8, 7, 9, 6, 10, 3, 13, 5, 11, 4, 12][k];
                let angle = f64::from(order) * std::f64::consts::TAU / 16.0;
                let (c, s) = (angle.cos(), -angle.sin());
                let (ax, ay) = (
                    px + (f64::from(r + MARKER_HALF) * c).round() as i32,
                    py + (f64::from(r + MARKER_HALF) * s).round() as i32,
                );
                // The box's edge facing the point sits at the candidate spot.
                let side = |v: f64| -> f64 {
                    if v > 0.3 {
                        0.0
                    } else if v < -0.3 {
                        1.0
                    } else {
                        0.5
                    }
                };
                let b = Bbox {
                    x: ax - (f64::from(w) * side(c)).round() as i32,
                    y: ay - (f64::from(h) * side(s)).round() as i32,
                    w,
                    h,
                };
                if !b.inside(&area) {
                    continue;
                }
                let hard: i64 = placed
                    .iter()
                    .chain(obstacles)
                    .map(|o| b.overlap(o, 2))
                    .sum();
                let covers: i64 = markers.iter().map(|m| b.overlap(m, 1)).sum();
                let cost = hard * 1_000_000 + covers * 1_000 + (ri as i64) * 100 + k as i64;
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, b));
                }
            }
        }
        // Nothing fits inside the area (a label wider than the plot): at the
        // point, clipped by the drawing.
        placed.push(best.map_or(
            Bbox {
                x: px + MARKER_HALF,
                y: py - h / 2,
                w,
                h,
            },
            |(_, b)| b,
        ));
    }
    placed
}

/// Each point's variant name, placed by [`place_labels`] clear of the other
/// labels, the markers, the legend and the threshold's name (which sits at
/// the threshold's left end), with a leader line where it had to move away.
fn draw_labels(
    chart: &mut Chart<'_, '_>,
    points: &[Point],
    x: (f64, f64),
    legend: Bbox,
) -> TextBoxes {
    let area = chart.plotting_area();
    let (xr, yr) = area.get_pixel_range();
    let bounds = Bbox {
        x: xr.start + 2,
        y: yr.start + 2,
        w: xr.end - xr.start - 4,
        h: yr.end - yr.start - 4,
    };
    let style = |size: u32| TextStyle::from(("sans-serif", size).into_font());
    let label_style = style(13).pos(Pos::new(HPos::Left, VPos::Top));
    let size_of =
        |text: &str, s: &TextStyle| -> std::result::Result<(i32, i32), Box<dyn StdError>> {
            let (w, h) = area
                .estimate_text_size(text, s)
                .map_err(|e| e.to_string())?;
            Ok((w as i32, h as i32))
        };
    // The threshold's name, above its left end.
    let threshold = "invisible in 8 bits below";
    let (tx, ty) = chart.backend_coord(&(x.0, INVISIBLE_8BIT));
    let (tw, th) = size_of(threshold, &label_style)?;
    let threshold_box = Bbox {
        x: tx + 6,
        y: ty - 4 - th,
        w: tw,
        h: th,
    };
    let mut obstacles = vec![threshold_box, legend];
    // The dashed threshold line itself: labels may cross it only if nothing
    // else is free (it stays readable under them).
    obstacles.push(Bbox {
        x: bounds.x,
        y: ty - 1,
        w: bounds.w,
        h: 2,
    });
    // The front's labels first (the plot is about them), then left to right.
    let keys: Vec<(f64, f64)> = points.iter().map(|p| p.key).collect();
    let front = front_of(&keys);
    let rec = |i: &usize| points[*i].recommended;
    let mut order: Vec<usize> = (0..points.len()).filter(rec).collect();
    order.extend(front.iter().copied().filter(|i| !rec(i)));
    order.extend((0..points.len()).filter(|i| !rec(i) && !front.contains(i)));
    let anchors: Vec<(i32, i32)> = order
        .iter()
        .map(|&i| chart.backend_coord(&(points[i].time, points[i].error)))
        .collect();
    let sizes = order
        .iter()
        .map(|&i| size_of(&points[i].label, &label_style))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let boxes = place_labels(&anchors, &sizes, bounds, &obstacles);
    let root = area.strip_coord_spec();
    let base = root.get_base_pixel();
    let local = |(x, y): (i32, i32)| (x - base.0, y - base.1);
    root.draw(&Text::new(
        threshold,
        local((threshold_box.x, threshold_box.y)),
        label_style.clone(),
    ))?;
    for ((&i, &anchor), b) in order.iter().zip(&anchors).zip(&boxes) {
        let near = b.nearest(anchor);
        if needs_leader(b, anchor, &anchors) {
            root.draw(&PathElement::new(
                [local(anchor), local(near)],
                BLACK.mix(0.45).stroke_width(1),
            ))?;
        }
        root.draw(&Text::new(
            points[i].label.clone(),
            local((b.x, b.y)),
            label_style.clone(),
        ))?;
    }
    Ok([threshold_box, legend].into_iter().chain(boxes).collect())
}

/// Whether the label in `b` of the point at `own` needs a leader line: it
/// had to move away from the point, or another point (not at the same
/// pixel) is about as near to it, so that nearness alone would not say
/// whose label it is.
fn needs_leader(b: &Bbox, own: (i32, i32), anchors: &[(i32, i32)]) -> bool {
    let dist = |a: (i32, i32)| {
        let n = b.nearest(a);
        f64::from(n.0 - a.0).hypot(f64::from(n.1 - a.1))
    };
    let d = dist(own);
    d > f64::from(MARKER_HALF + LABEL_RADII[0] + 4)
        || anchors.iter().any(|&a| a != own && dist(a) <= d + 4.0)
}

/// Entries of the legend, in drawing order (see [`draw_series`]).
const LEGEND: [&str; 5] = [
    "0.5/255: invisible in 8 bits below",
    "Pareto front (ringed)",
    "GPU variant",
    "CPU peer",
    "recommended (table: rec.)",
];

/// Font size of the legend.
const LEGEND_FONT: u32 = 14;

/// The corner of the plotting area for the legend, and its box there: the
/// first of upper right, upper left, lower right and lower left where it
/// covers the fewest of the points at `anchors` (pixels). The box is where
/// plotters draws a legend in that corner with its default margin (10) and
/// legend area (30): the lines' size plus those, 5 pixels from the corner.
fn legend_corner<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    anchors: &[(i32, i32)],
) -> std::result::Result<(SeriesLabelPosition, Bbox), Box<dyn StdError>> {
    let font = ("sans-serif", LEGEND_FONT).into_font();
    let mut text = MultiLineText::<_, &str>::new((0, 0), font);
    for line in LEGEND {
        text.push_line(line);
    }
    let (w, h) = text.estimate_dimension().map_err(|e| e.to_string())?;
    let (w, h) = (w + 30 + 20, h + 20);
    let (xr, yr) = area.get_pixel_range();
    let (left, right) = (xr.start + 5, xr.end - w - 5);
    let (top, bottom) = (yr.start + 5, yr.end - h - 5);
    let corners = [
        (SeriesLabelPosition::UpperRight, right, top),
        (SeriesLabelPosition::UpperLeft, left, top),
        (SeriesLabelPosition::LowerRight, right, bottom),
        (SeriesLabelPosition::LowerLeft, left, bottom),
    ];
    let mut best: Option<(usize, SeriesLabelPosition, Bbox)> = None;
    for (corner, x, y) in corners {
        let b = Bbox { x, y, w, h };
        let hidden = anchors
            .iter()
            .filter(|&&a| b.overlap(&Bbox::around(a, MARKER_HALF), 0) > 0)
            .count();
        if best.as_ref().is_none_or(|(n, _, _)| hidden < *n) {
            best = Some((hidden, corner, b));
        }
    }
    let (_, corner, b) = best.expect("four corners");
    Ok((corner, b))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{ErrorMetrics, Timing};

    pub(crate) fn row(variant: &str, kind: &'static str, ms: f64, max_abs: f64) -> Row {
        Row {
            model: None,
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
            row("cpu-f32-simd", "cpu", 35.0, 9e-8),
            row("cpu-f64-rayon", "cpu", 80.0, 0.0),
        ]
    }

    /// No two boxes share a pixel.
    fn assert_disjoint(boxes: &[Bbox]) {
        for (i, a) in boxes.iter().enumerate() {
            for (j, b) in boxes.iter().enumerate().skip(i + 1) {
                assert_eq!(a.overlap(b, 0), 0, "boxes {i} {a:?} and {j} {b:?} overlap");
            }
        }
    }

    #[test]
    fn a_label_between_two_points_gets_a_leader_line() {
        let b = Bbox {
            x: 120,
            y: 95,
            w: 60,
            h: 10,
        };
        // Beside its point and nothing else near: no line.
        assert!(!needs_leader(&b, (105, 100), &[(105, 100), (400, 400)]));
        // Beside its point, but another point is as near: a line.
        assert!(needs_leader(&b, (105, 100), &[(105, 100), (195, 100)]));
        // Far from its point: a line.
        assert!(needs_leader(&b, (40, 100), &[(40, 100)]));
    }

    #[test]
    fn time_ticks_name_more_per_decade_on_a_narrow_axis() {
        let values = [
            0.1, 0.2, 0.3, 1.0, 2.0, 5.0, 7.0, 100.0, 300.0, 500.0, 900.0, 1000.0,
        ];
        let named = |decades: f64| -> Vec<String> {
            values.iter().map(|v| time_tick(*v, decades)).collect()
        };
        assert_eq!(
            named(5.0),
            ["0.1", "0.2", "", "1", "2", "5", "", "100", "", "500", "", "1000"]
        );
        assert_eq!(
            named(2.0),
            ["0.1", "0.2", "0.3", "1", "2", "5", "7", "100", "300", "500", "", "1000"]
        );
        assert_eq!(time_tick(0.0, 2.0), "");
    }

    #[test]
    fn labels_of_clustered_points_do_not_overlap() {
        let area = Bbox {
            x: 0,
            y: 0,
            w: 800,
            h: 500,
        };
        let legend = Bbox {
            x: 600,
            y: 5,
            w: 195,
            h: 90,
        };
        // Coincident points, a tight cluster, points under the legend and
        // in a corner.
        let anchors = [
            (400, 250),
            (400, 250),
            (402, 251),
            (410, 245),
            (395, 260),
            (420, 250),
            (400, 240),
            (400, 250),
            (780, 20),
            (785, 15),
            (10, 490),
            (12, 488),
        ];
        let sizes = vec![(150, 14); anchors.len()];
        let boxes = place_labels(&anchors, &sizes, area, &[legend]);
        assert_eq!(boxes.len(), anchors.len());
        for b in &boxes {
            assert!(b.inside(&area), "{b:?}");
        }
        let mut all = boxes.clone();
        all.push(legend);
        assert_disjoint(&all);
        // A lone point keeps its label beside it.
        let lone = place_labels(&[(100, 100)], &[(60, 14)], area, &[]);
        assert_eq!(lone[0].x, 100 + MARKER_HALF + LABEL_RADII[0]);
    }

    /// The default scene's rows as the published report measured them
    /// (docs/results/report/report.csv before the CPU peer's rewrite): the labels,
    /// the threshold's name and the legend are drawn without overlapping.
    /// Also written, with the sample plot, into the folder
    /// `$DEFERLIGHT_PLOT_SAMPLE` when it is set, for a look.
    #[test]
    fn the_published_default_plot_has_no_overlapping_text() {
        assert!(font_loaded(), "the plot font {FONT_PATH} is missing");
        let rows: Vec<Row> = [
            ("exact", "gpu", 234.728, 3.758e-07),
            ("position=f16", "gpu", 224.739, 1.770e-01),
            ("position=depth", "gpu", 236.634, 9.594e-02),
            ("normal=f16", "gpu", 222.777, 1.062e-02),
            ("normal=oct16", "gpu", 218.670, 1.062e-02),
            ("normal=oct8", "gpu", 219.559, 5.343e-02),
            ("material=f32", "gpu", 230.711, 3.758e-07),
            ("material=unorm8", "gpu", 188.053, 5.578e-03),
            ("math=exp2", "gpu", 221.355, 1.314e-05),
            ("math=schlick", "gpu", 212.108, 1.653e-01),
            (
                "position=depth normal=oct16 material=unorm8 math=exp2",
                "gpu",
                161.819,
                9.452e-02,
            ),
            (
                "position=depth normal=oct8 material=unorm8 math=schlick",
                "gpu",
                148.177,
                1.790e-01,
            ),
            ("cpu-f32-simd", "cpu", 99.553, 1.157e-01),
            ("cpu-f64-reference", "cpu", 271.446, 2.980e-08),
        ]
        .iter()
        .map(|&(v, k, ms, e)| row(v, k, ms, e))
        .collect();
        let (w, h) = PLOT_SIZE;
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        let boxes = draw(&mut buf, "default", &rows, true).unwrap();
        assert_eq!(boxes.len(), 2 + rows.len());
        assert_disjoint(&boxes);
        if let Some(dir) = std::env::var_os("DEFERLIGHT_PLOT_SAMPLE") {
            let dir = Path::new(&dir);
            std::fs::create_dir_all(dir).unwrap();
            plot_scene(&dir.join("default.png"), "default", &rows).unwrap();
            plot_scene(&dir.join("sample.png"), "sample scene", &sample_rows()).unwrap();
        }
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
    /// with the font it differs from the same plot drawn without.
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
    }
}
