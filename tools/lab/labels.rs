//! Text labels at world positions, drawn onto an 8-bit render: the
//! parameters printed under the spheres of the lecture notes' figures
//! (`deferlight render --labels FILE`). A labels file is JSON:
//! `{"labels": [{"at": [x, y, z], "text": "d = 1.375"}, ...]}`; each text is
//! centred on the projection of its world point.
//!
//! Text uses DejaVu Sans from the system's `fonts-dejavu-core` (as the
//! report's plots do); without it the labels are an error, not silently
//! left out.
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use deferlight::error::{Error, Result};
use deferlight::scene::Scene;

/// One label.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// World-space point the text is centred on.
    pub at: [f64; 3],
    /// The text.
    pub text: String,
}

/// Reads a labels file; errors name the file and the field.
pub fn load(path: &Path) -> Result<Vec<Label>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |field: String, reason: &str| Error::scene(path, field, reason.to_string());
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad("(file)".into(), &format!("not JSON: {e}")))?;
    let list = v.get("labels").and_then(|l| l.as_array()).ok_or_else(|| {
        bad(
            "labels".into(),
            "expected an array of {\"at\", \"text\"} objects",
        )
    })?;
    list.iter()
        .enumerate()
        .map(|(i, l)| {
            let at = l
                .get("at")
                .and_then(|a| a.as_array())
                .filter(|a| a.len() == 3)
                .and_then(|a| a.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>())
                .filter(|a| a.iter().all(|x| x.is_finite()))
                .ok_or_else(|| {
                    bad(
                        format!("labels[{i}].at"),
                        "expected [x, y, z], 3 finite numbers",
                    )
                })?;
            let text = l
                .get("text")
                .and_then(|t| t.as_str())
                .ok_or_else(|| bad(format!("labels[{i}].text"), "expected a string"))?;
            Ok(Label {
                at: [at[0], at[1], at[2]],
                text: text.to_string(),
            })
        })
        .collect()
}

/// The pixel (x right, y down, row 0 at the top) a world point projects to
/// in `scene`'s camera, or `None` behind the camera.
pub fn project(scene: &Scene, at: [f64; 3]) -> Option<(f64, f64)> {
    let [w, h] = scene.resolution.map(f64::from);
    let p = deferlight::renderer::gbuffer::projection_matrix(&scene.camera.projection, w / h);
    let clip = p * scene.camera.view * glam::DVec4::new(at[0], at[1], at[2], 1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let (x, y) = (clip.x / clip.w, clip.y / clip.w);
    Some(((x + 1.0) * 0.5 * w, (1.0 - y) * 0.5 * h))
}

/// A failure to draw text, which comes from the font.
fn label_error(e: impl std::fmt::Display) -> Error {
    Error::Image {
        path: crate::report::plot::FONT_PATH.into(),
        reason: format!("drawing a label: {e}"),
    }
}

/// Draws `labels` (white text on a dark outline) onto RGBA8 pixels of
/// `scene`'s resolution.
pub fn draw(rgba: &mut [u8], scene: &Scene, labels: &[Label]) -> Result<()> {
    if !crate::report::plot::font_loaded() {
        return Err(Error::MissingFeature(format!(
            "the label font {} (Debian: fonts-dejavu-core)",
            crate::report::plot::FONT_PATH
        )));
    }
    let [w, h] = scene.resolution;
    let mut rgb: Vec<u8> = rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let size = (h as f64 / 28.0).clamp(10.0, 40.0);
        for l in labels {
            let Some((x, y)) = project(scene, l.at) else {
                continue;
            };
            let (x, y) = (x.round() as i32, y.round() as i32);
            let pos = Pos::new(HPos::Center, VPos::Center);
            let shadow = ("sans-serif", size).into_font().color(&BLACK).pos(pos);
            let front = ("sans-serif", size).into_font().color(&WHITE).pos(pos);
            for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                root.draw_text(&l.text, &shadow, (x + dx, y + dy))
                    .map_err(label_error)?;
            }
            root.draw_text(&l.text, &front, (x, y))
                .map_err(label_error)?;
        }
        root.present().map_err(label_error)?;
    }
    for (p, c) in rgba.chunks_mut(4).zip(rgb.chunks(3)) {
        p[..3].copy_from_slice(c);
    }
    Ok(())
}
