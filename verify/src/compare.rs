//! The float64 reference on a rendered frame: evaluates
//! [`crate::reference`] on the G-buffer read back from the GPU (so the
//! comparison isolates the lighting pass), applies the background where there
//! is no geometry, and reports the error.
use crate::reference;
use deferlight::lighting::LightingParams;
use deferlight::renderer::GBufferData;

/// Per-pixel error of a frame against the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Largest absolute component difference (infinite for a non-finite pixel).
    pub max_abs: f64,
    /// Pixel index of the largest difference.
    pub at: usize,
    /// Pixels with geometry.
    pub covered: usize,
    /// Pixels with a NaN or infinite component.
    pub non_finite: usize,
}

/// The reference color of every pixel of `g`.
pub fn reference_image(params: &LightingParams, g: &GBufferData) -> Vec<[f64; 4]> {
    per_pixel(params, g, |p| reference::shade(p, params))
}

/// `shade` at every covered pixel of `g`, the background elsewhere.
fn per_pixel(
    params: &LightingParams,
    g: &GBufferData,
    shade: impl Fn(&deferlight::lighting::SurfacePoint) -> [f64; 4],
) -> Vec<[f64; 4]> {
    (0..g.width as usize * g.height as usize)
        .map(|i| match g.point(i) {
            Some(p) => shade(&p),
            None => params.background.map(f64::from),
        })
        .collect()
}

/// The reference color of every pixel of `g` in many-light mode: positional
/// light `i` left out beyond `radii[i]` ([`reference::shade_cut`]).
pub fn reference_image_cut(
    params: &LightingParams,
    radii: &[f64],
    g: &GBufferData,
) -> Vec<[f64; 4]> {
    per_pixel(params, g, |p| reference::shade_cut(p, params, radii))
}

/// The reference image of a scene's frame: with the cut-off of its
/// many-light mode, if any.
pub fn reference_for(scene: &deferlight::scene::Scene, g: &GBufferData) -> Vec<[f64; 4]> {
    match scene.many_lights {
        Some(m) => {
            let radii = deferlight::lighting::cutoff::radii(&scene.lighting.lights, m.epsilon);
            reference_image_cut(&scene.lighting, &radii, g)
        }
        None => reference_image(&scene.lighting, g),
    }
}

/// The largest channel error of one pixel against its reference value
/// (infinite for a non-finite pixel).
pub fn pixel_error(pixel: &[f32; 4], reference: &[f64; 4]) -> f64 {
    (0..4)
        .map(|c| {
            let d = (f64::from(pixel[c]) - reference[c]).abs();
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        })
        .fold(0.0, f64::max)
}

/// Compares GPU pixels with reference pixels.
pub fn error_stats(pixels: &[[f32; 4]], reference: &[[f64; 4]], g: &GBufferData) -> ErrorStats {
    let mut s = ErrorStats {
        covered: g.covered(),
        ..Default::default()
    };
    for (i, (p, r)) in pixels.iter().zip(reference).enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            s.non_finite += 1;
            s.max_abs = f64::INFINITY;
            s.at = i;
            continue;
        }
        for c in 0..4 {
            let d = (p[c] as f64 - r[c]).abs();
            if d > s.max_abs {
                s.max_abs = d;
                s.at = i;
            }
        }
    }
    s
}
