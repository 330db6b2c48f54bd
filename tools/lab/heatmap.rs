//! The light-complexity heatmap of a many-light frame (`deferlight render
//! --heatmap`): two panels of the frame's size, the lights each pixel tests
//! and the lights within their cut-off radius of it (the physical floor), on
//! one logarithmic colour scale fitted to the frame's counts (from the
//! smallest to the largest over both panels, so that the panels compare
//! with each other and the tiles' differences show), with a legend that
//! says so. Background pixels are dark grey. Every text is sized to fit
//! its panel or the image, from 160x90 frames up.
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::light_stats::PixelCounts;
use crate::report::plot::DrawResult;
use deferlight::error::Result;

/// Stops of the colour scale (from its low end to its high end): dark blue
/// through cyan, green and yellow to red, monotone in lightness up to the
/// yellow so that more lights read as brighter.
const STOPS: [[f64; 3]; 6] = [
    [0.05, 0.03, 0.25],
    [0.10, 0.30, 0.80],
    [0.10, 0.70, 0.85],
    [0.35, 0.85, 0.30],
    [0.98, 0.88, 0.15],
    [0.85, 0.15, 0.10],
];

const BACKGROUND: RGBColor = RGBColor(40, 40, 40);

/// The colour scale: `low` lights at its first stop, `high` at its last,
/// logarithmic in 1 + lights between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scale {
    /// The count at the first stop.
    pub low: u32,
    /// The count at the last stop (above `low`).
    pub high: u32,
}

impl Scale {
    /// The range of the covered pixels' counts over both panels (0 to 1
    /// without a covered pixel; one count wide at least).
    pub fn of(counts: &PixelCounts) -> Scale {
        let mut it = counts.counts.iter().flatten().flatten().copied();
        let first = it.next().unwrap_or(0);
        let (low, high) = it.fold((first, first), |(l, h), v| (l.min(v), h.max(v)));
        Scale {
            low,
            high: high.max(low + 1),
        }
    }

    /// Where `v` lies along the scale, 0 to 1 (clamped).
    fn position(&self, v: u32) -> f64 {
        let (l, h) = (log_count(self.low), log_count(self.high));
        ((log_count(v) - l) / (h - l)).clamp(0.0, 1.0)
    }

    /// The count at position `t` of the scale.
    fn at(&self, t: f64) -> f64 {
        let (l, h) = (log_count(self.low), log_count(self.high));
        (l + t * (h - l)).exp2() - 1.0
    }

    /// Tick values: round numbers (1, 2 or 5 times a power of ten apart)
    /// within the scale, about `max` of them at most, with both ends.
    fn ticks(&self, max: usize) -> Vec<u32> {
        let span = f64::from(self.high - self.low);
        let raw = span / max.max(1) as f64;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * mag)
            .max(1.0) as u32;
        let mut ticks = vec![self.low];
        let mut v = (self.low / step + 1) * step;
        while v < self.high {
            ticks.push(v);
            v += step;
        }
        ticks.push(self.high);
        ticks
    }
}

/// The scale's coordinate of `v` lights: log2(1 + v).
fn log_count(v: u32) -> f64 {
    (1.0 + f64::from(v)).log2()
}

/// The colour of `v` lights on `scale`.
pub fn color(v: u32, scale: Scale) -> RGBColor {
    let x = scale.position(v) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| ((STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f) * 255.0).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// The largest font size (at most `largest`, at least 7) at which `text`'s
/// estimated width fits in `width` pixels (DejaVu Sans: about 0.6 em a
/// character on average; checked again when drawn).
fn font_for(text: &str, width: u32, largest: u32) -> u32 {
    let chars = text.chars().count().max(1) as f64;
    ((f64::from(width) / (0.6 * chars)).floor() as u32).clamp(7, largest)
}

/// Draws `text` at `at` in the largest size up to `size` whose measured
/// width fits `width`.
fn fitted_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    (size, width): (u32, u32),
    at: (i32, i32),
    pos: Pos,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut size = size;
    while size > 7 {
        let font = ("sans-serif", size).into_font().color(&BLACK);
        match root.estimate_text_size(text, &font) {
            Ok((w, _)) if w > width => size -= 1,
            _ => break,
        }
    }
    let style = ("sans-serif", size).into_font().color(&BLACK).pos(pos);
    root.draw_text(text, &style, at)?;
    Ok(())
}

/// The colour bar's height in pixels.
const BAR: i32 = 14;

/// The two panels' names.
const NAMES: [&str; 2] = ["light tests per pixel", "lights in range per pixel"];

/// Writes the heatmap of `counts` (of a scene with `lights` lights) to
/// `path` (PNG) under the caption `title`. `text`: whether the legend and
/// panel titles have text (false when the font is missing; the colour bar
/// and its ticks are drawn either way).
pub fn write(path: &Path, counts: &PixelCounts, lights: usize, title: &str) -> Result<bool> {
    let text = crate::report::plot::font_loaded();
    let l = layout(counts.width, counts.height);
    crate::report::plot::write_png(path, l.size, |buf| {
        draw(buf, counts, (lights, title, text), &l)
    })?;
    Ok(text)
}

/// Where a heatmap of a `w`×`h` frame puts things (it depends on the
/// frame's size only; texts too long for their place are shrunk when drawn).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The image's size.
    pub size: (u32, u32),
    /// The gap left of, between and right of the panels.
    pub gap: u32,
    /// The rows above the panels (their titles).
    pub header: u32,
    /// The panel titles' font size.
    title_px: u32,
    /// The legend's font size.
    legend_px: u32,
}

/// The [`Layout`] of a heatmap of a `w`×`h` frame.
pub fn layout(w: u32, h: u32) -> Layout {
    let gap = 12u32;
    let width = 2 * w + 3 * gap;
    // Panel titles: the name, and the mean under it, each fitted to the
    // panel; larger text on larger images (a page shows them scaled down).
    let (title_max, legend_max) = ((w / 45).clamp(16, 28), (width / 90).clamp(14, 24));
    let title_px = NAMES
        .iter()
        .map(|n| font_for(n, w, title_max))
        .min()
        .unwrap_or(16);
    let header = 2 * (title_px + 4) + 8;
    // Sized for a legend line of about 90 characters.
    let legend_px = font_for(&"x".repeat(90), width - 2 * gap, legend_max);
    let legend = 8 + BAR as u32 + 8 + (legend_px + 6) + 2 * (legend_px + 5) + 6;
    Layout {
        size: (width, header + h + legend),
        gap,
        header,
        title_px,
        legend_px,
    }
}

/// The legend's first line.
fn legend_line(scale: Scale, lights: usize) -> String {
    format!(
        "lights per pixel, log scale fitted to this frame ({} to {} of {lights}); grey: no geometry",
        scale.low, scale.high
    )
}

fn draw(
    buf: &mut [u8],
    counts: &PixelCounts,
    (lights, title, text): (usize, &str, bool),
    l: &Layout,
) -> DrawResult {
    let (size, gap, header, title_px, legend_px) =
        (l.size, l.gap, l.header, l.title_px, l.legend_px);
    let (w, h) = (counts.width, counts.height);
    let scale = Scale::of(counts);
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE)?;
    let left = Pos::new(HPos::Left, VPos::Top);
    for (panel, name) in NAMES.iter().enumerate() {
        let ox = gap + panel as u32 * (w + gap);
        for y in 0..h {
            for x in 0..w {
                let c = match counts.counts[(y * w + x) as usize] {
                    Some(c) => color(c[panel], scale),
                    None => BACKGROUND,
                };
                root.draw_pixel(((ox + x) as i32, (header + y) as i32), &c)?;
            }
        }
        if text {
            let mean = format!("mean {:.1} (covered pixels)", mean(counts, panel));
            fitted_text(&root, name, (title_px, w), (ox as i32, 4), left)?;
            let y2 = 4 + title_px as i32 + 4;
            fitted_text(&root, &mean, (title_px, w), (ox as i32, y2), left)?;
        }
    }
    // The colour bar, with round-number ticks that leave room for their labels.
    let bar_y = (header + h + 8) as i32;
    let (bar_x0, bar_x1) = (gap as i32, (size.0 - gap) as i32);
    let span = (bar_x1 - bar_x0).max(1);
    for x in bar_x0..=bar_x1 {
        let t = f64::from(x - bar_x0) / f64::from(span);
        let v = scale.at(t).round() as u32;
        root.draw(&PathElement::new(
            [(x, bar_y), (x, bar_y + BAR)],
            color(v, scale),
        ))?;
    }
    let label_px = legend_px;
    let digits = scale.high.to_string().len() as u32;
    let room = (digits * label_px * 6 / 10 + 12).max(1);
    let ticks = scale.ticks((span as u32 / room).clamp(1, 10) as usize);
    let tick_x = |v: u32| bar_x0 + (scale.position(v) * f64::from(span)).round() as i32;
    let next_end = ticks.len() - 1;
    let end_x = tick_x(ticks[next_end]);
    let mut last_right = i32::MIN;
    for (i, &v) in ticks.iter().enumerate() {
        let x = tick_x(v);
        let label_w = (v.to_string().len() as u32 * label_px * 6 / 10) as i32;
        // An end tick pushes out an inner one too close to it.
        let end = i == 0 || i == next_end;
        if !end && (x - label_w / 2 < last_right + 6 || x + label_w / 2 > end_x - label_w - 6) {
            continue;
        }
        root.draw(&PathElement::new(
            [(x, bar_y + BAR), (x, bar_y + BAR + 5)],
            BLACK,
        ))?;
        if text {
            let hpos = match i {
                0 => HPos::Left,
                _ if i == next_end => HPos::Right,
                _ => HPos::Center,
            };
            let style = ("sans-serif", label_px)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(hpos, VPos::Top));
            root.draw_text(&v.to_string(), &style, (x, bar_y + BAR + 7))?;
        }
        last_right = x + label_w / 2;
    }
    if text {
        let y = bar_y + BAR + 8 + label_px as i32 + 6;
        let width = (bar_x1 - bar_x0) as u32;
        let line = legend_line(scale, lights);
        fitted_text(&root, &line, (legend_px, width), (bar_x0, y), left)?;
        let y = y + legend_px as i32 + 5;
        fitted_text(&root, title, (legend_px, width), (bar_x0, y), left)?;
    }
    root.present()?;
    Ok(())
}

/// Mean of panel `panel`'s counts over the covered pixels.
fn mean(counts: &PixelCounts, panel: usize) -> f64 {
    let (n, sum) = counts
        .counts
        .iter()
        .flatten()
        .fold((0u64, 0u64), |(n, s), c| (n + 1, s + c[panel] as u64));
    if n == 0 {
        0.0
    } else {
        sum as f64 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(values: &[Option<[u32; 2]>], width: u32) -> PixelCounts {
        PixelCounts {
            width,
            height: values.len() as u32 / width,
            counts: values.to_vec(),
        }
    }

    #[test]
    fn the_scale_fits_the_counts_and_runs_from_its_first_stop_to_its_last() {
        let c = counts(
            &[Some([150, 133]), None, Some([250, 140]), Some([180, 131])],
            2,
        );
        let scale = Scale::of(&c);
        assert_eq!(
            scale,
            Scale {
                low: 131,
                high: 250
            }
        );
        let rgb = |s: [f64; 3]| s.map(|v| (v * 255.0).round() as u8);
        let RGBColor(r, g, b) = color(131, scale);
        assert_eq!([r, g, b], rgb(STOPS[0]));
        let RGBColor(r, g, b) = color(250, scale);
        assert_eq!([r, g, b], rgb(STOPS[5]));
        // Outside the range it saturates.
        assert_eq!(color(1000, scale), color(250, scale));
        assert_eq!(color(0, scale), color(131, scale));
        // One count: a scale one wide.
        assert_eq!(
            Scale::of(&counts(&[Some([7, 7])], 1)),
            Scale { low: 7, high: 8 }
        );
    }

    #[test]
    fn ticks_are_round_numbers_within_the_scale_with_both_ends() {
        let t = Scale {
            low: 131,
            high: 250,
        }
        .ticks(6);
        assert_eq!(t, [131, 140, 160, 180, 200, 220, 240, 250]);
        let t = Scale { low: 0, high: 1 }.ticks(6);
        assert_eq!(t, [0, 1]);
    }

    #[test]
    fn the_panels_are_drawn_with_the_fitted_scale() {
        let c = counts(&[Some([5, 3]), None], 2);
        let path = std::env::temp_dir().join("deferlight-heatmap-test.png");
        write(&path, &c, 5, "test").expect("written");
        let img = image::open(&path).expect("a PNG").to_rgb8();
        assert_eq!(img.width(), 2 * 2 + 3 * 12);
        let header = layout(2, 1).header;
        assert_eq!(header, 2 * (7 + 4) + 8);
        // The background pixel of the first panel is dark grey.
        assert_eq!(img.get_pixel(12 + 1, header).0, [40, 40, 40]);
        let RGBColor(r, g, b) = color(5, Scale { low: 3, high: 5 });
        assert_eq!(img.get_pixel(12, header).0, [r, g, b]);
        let _ = std::fs::remove_file(path);
    }
}
