//! The light-complexity heatmap of a many-light frame (`deferlight render
//! --heatmap`): two panels of the frame's size, the lights each pixel tests
//! and the lights within their cut-off radius of it (the physical floor), on
//! one logarithmic colour scale (0 to the scene's light count) with a
//! legend. Background pixels are dark
//! grey.
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::light_stats::PixelCounts;
use crate::report::plot::DrawResult;
use deferlight::error::Result;

/// Stops of the colour scale (from 0 lights to the scale's top): dark blue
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

/// The colour of `v` lights on a scale whose top is `top` lights: position
/// log2(1 + v) / log2(1 + top) along the stops.
pub fn color(v: u32, top: u32) -> RGBColor {
    let t = ((1.0 + v as f64).log2() / (1.0 + top.max(1) as f64).log2()).clamp(0.0, 1.0);
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| ((STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f) * 255.0).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// The top of the scale: the scene's light count rounded up to a power of
/// two, so that heatmaps of one scene compare across culling modes (brute
/// force sits at the top).
pub fn scale_top(lights: usize) -> u32 {
    (lights.max(1) as u32).next_power_of_two()
}

/// Writes the heatmap of `counts` (of a scene with `lights` lights) to
/// `path` (PNG) under the caption `title`. `text`: whether the legend and panel titles have text (false
/// when the font is missing; the colour bar and its ticks are drawn either
/// way).
pub fn write(path: &Path, counts: &PixelCounts, lights: usize, title: &str) -> Result<bool> {
    let text = crate::report::plot::font_loaded();
    let (w, h) = (counts.width, counts.height);
    let gap = 12u32;
    let header = 34u32;
    let legend = 96u32;
    let size = (2 * w + 3 * gap, header + h + legend);
    crate::report::plot::write_png(path, size, |buf| {
        draw(
            buf,
            size,
            counts,
            scale_top(lights),
            title,
            text,
            (gap, header),
        )
    })?;
    Ok(text)
}

fn draw(
    buf: &mut [u8],
    size: (u32, u32),
    counts: &PixelCounts,
    top: u32,
    title: &str,
    text: bool,
    (gap, header): (u32, u32),
) -> DrawResult {
    let (w, h) = (counts.width, counts.height);
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE)?;
    let names = ["light tests per pixel", "lights in range per pixel"];
    for (panel, name) in names.iter().enumerate() {
        let ox = gap + panel as u32 * (w + gap);
        for y in 0..h {
            for x in 0..w {
                let c = match counts.counts[(y * w + x) as usize] {
                    Some(c) => color(c[panel], top),
                    None => BACKGROUND,
                };
                root.draw_pixel(((ox + x) as i32, (header + y) as i32), &c)?;
            }
        }
        if text {
            let mean = mean(counts, panel);
            let style = ("sans-serif", 18).into_font().color(&BLACK);
            let label = format!("{name} (mean {mean:.1} over covered pixels)");
            root.draw_text(&label, &style, (ox as i32, 8))?;
        }
    }
    // The colour bar: ticks at 0 and the powers of two up to the top.
    let bar_y = (header + h + 14) as i32;
    let (bar_x0, bar_x1) = (gap as i32, (size.0 - gap) as i32);
    let span = (bar_x1 - bar_x0).max(1);
    let at = |v: u32| {
        let t = (1.0 + v as f64).log2() / (1.0 + top as f64).log2();
        bar_x0 + (t * span as f64).round() as i32
    };
    for x in bar_x0..=bar_x1 {
        let t = (x - bar_x0) as f64 / span as f64;
        let v = (2f64.powf(t * (1.0 + top as f64).log2()) - 1.0).round() as u32;
        root.draw(&PathElement::new(
            [(x, bar_y), (x, bar_y + 16)],
            color(v, top),
        ))?;
    }
    let mut ticks = vec![0u32];
    let mut v = 1u32;
    while v <= top {
        ticks.push(v);
        v *= 2;
    }
    for &v in &ticks {
        let x = at(v);
        root.draw(&PathElement::new([(x, bar_y + 16), (x, bar_y + 22)], BLACK))?;
        if text {
            let style = ("sans-serif", 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            root.draw_text(&v.to_string(), &style, (x, bar_y + 24))?;
        }
    }
    if text {
        let style = ("sans-serif", 14).into_font().color(&BLACK);
        let line = format!("lights (log scale); dark grey: no geometry. {title}");
        root.draw_text(&line, &style, (bar_x0, bar_y + 46))?;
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

    #[test]
    fn the_scale_runs_from_its_first_stop_to_its_last() {
        let c = |s: [f64; 3]| s.map(|v| (v * 255.0).round() as u8);
        let RGBColor(r, g, b) = color(0, 64);
        assert_eq!([r, g, b], c(STOPS[0]));
        let RGBColor(r, g, b) = color(64, 64);
        assert_eq!([r, g, b], c(STOPS[5]));
        // Past the top it saturates.
        assert_eq!(color(1000, 64), color(64, 64));
    }

    #[test]
    fn the_top_is_the_light_count_rounded_up_to_a_power_of_two() {
        let counts = PixelCounts {
            width: 2,
            height: 1,
            counts: vec![Some([5, 3]), None],
        };
        assert_eq!(scale_top(5), 8);
        assert_eq!(scale_top(4097), 8192);
        let path = std::env::temp_dir().join("deferlight-heatmap-test.png");
        write(&path, &counts, 5, "test").expect("written");
        let img = image::open(&path).expect("a PNG").to_rgb8();
        assert_eq!(img.width(), 2 * 2 + 3 * 12);
        // The background pixel of the first panel is dark grey.
        assert_eq!(img.get_pixel(12 + 1, 34).0, [40, 40, 40]);
        let RGBColor(r, g, b) = color(5, 8);
        assert_eq!(img.get_pixel(12, 34).0, [r, g, b]);
        let _ = std::fs::remove_file(path);
    }
}
