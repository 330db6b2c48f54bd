//! # deferlight-verify
//!
//! What tells whether a frame of [`deferlight`] is right, kept out of the
//! library an engine links:
//!
//! - [`mod@reference`]: the float64 evaluation of the lighting model, written from
//!   `docs/lighting.md` term by term, not from the shader.
//! - [`precision`]: the lighting pass's arithmetic on the CPU, with every
//!   operation free to return any value the Vulkan specification allows it,
//!   and the search for the worst error a conformant device can produce
//!   there: the *portable bound* (`docs/precision.md`).
//! - [`compare`]: the reference on the G-buffer a frame read back, and the
//!   per-pixel error of the frame against it.
//! - [`mesa`]: the lighting cases computed by Mesa's fixed-function GL
//!   (`tests/data/external/mesa-vectors`), as lighting inputs.
//! - [`shade_gbuffer`]: the lighting pass alone, on a G-buffer the host gives.
//!
//! [`verify_frame`] puts them together for a headless GPU test: render with
//! the G-buffer read back, and hold the frame to the bound every conformant
//! device meets.
//!
//! ```
//! use deferlight::renderer::{RenderOptions, Renderer};
//! use deferlight::scene::LoadOverrides;
//! use deferlight::vk::{Context, ContextOptions, Validation};
//! use deferlight_verify::{verify_frame, Bound, Search};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A scene of this repository; a project's own tests load their own.
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tests/directional.json");
//! let small = LoadOverrides { width: Some(64), height: Some(36), ..Default::default() };
//! let scene = deferlight::scene::load_with(std::path::Path::new(path), &small)?;
//! let ctx = Context::new(&ContextOptions {
//!     validation: Validation::Required,
//!     device_name: None,
//! })?;
//! let log = ctx.validation_log();
//! let mut renderer = Renderer::new(&ctx, &scene)?;
//! let frame = renderer.render(RenderOptions { read_gbuffer: true })?;
//! let verdict = verify_frame(&scene, &frame, &Search::default())?;
//! match verdict.bound {
//!     Bound::Portable(bound) => assert!(verdict.error.max_abs <= bound, "{verdict:?}"),
//!     Bound::NotModelled(why) => panic!("not modelled: {why}"),
//! }
//! drop(renderer);
//! drop(ctx);
//! assert!(log.messages().is_empty(), "{:?}", log.messages());
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

pub mod bounds;
pub mod compare;
pub mod mesa;
pub mod precision;
pub mod reference;

pub use compare::ErrorStats;
pub use deferlight::renderer::host_gbuffer::{shade_gbuffer, shade_gbuffer_with};
pub use precision::Search;

use deferlight::renderer::Frame;
use deferlight::scene::Scene;

/// Why [`verify_frame`] could not judge a frame.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The frame was rendered without its G-buffer
    /// (`RenderOptions::read_gbuffer`), on which the reference is evaluated.
    #[error("the frame has no G-buffer: render it with RenderOptions {{ read_gbuffer: true }}")]
    NoGBuffer,
    /// The frame holds 8-bit colors: the comparison needs the lighting
    /// pass's float32 output.
    #[error("the frame has an 8-bit output: render it with a float32 output to compare it")]
    Unorm8Output,
    /// The scene's lighting cannot be packed as the lighting pass reads it.
    #[error("the scene's lighting: {0}")]
    Scene(#[from] deferlight::Error),
}

/// The error any conformant device may make on a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Bound {
    /// The precision model covers the scene: twice the worst error its
    /// search finds on the frame's pixels ([`bounds::Bounds::search`];
    /// infinite where some operation's result is not bounded by the
    /// specification). In many-light mode a pixel may also move by its
    /// cut-off allowance ([`Verdict::excess`] is its error beyond it).
    Portable(f64),
    /// The precision model does not cover the scene (positions rebuilt from
    /// depth, octahedral normals); why.
    NotModelled(String),
}

/// A frame against the float64 reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The frame's error against the reference on its own G-buffer.
    pub error: ErrorStats,
    /// What a conformant device may differ by.
    pub bound: Bound,
    /// The largest error of a pixel beyond its many-light cut-off allowance
    /// (`error.max_abs` in GL mode and where the model does not apply): what
    /// [`Verdict::passes`] compares with the bound.
    pub excess: f64,
}

impl Verdict {
    /// Whether the frame is within its portable bound, with no non-finite
    /// pixel; `unmodelled` is the bound of a scene the model does not cover.
    pub fn passes(&self, unmodelled: f64) -> bool {
        let bound = match self.bound {
            Bound::Portable(b) => b,
            Bound::NotModelled(_) => unmodelled,
        };
        self.error.non_finite == 0 && self.excess <= bound
    }
}

/// Compares `frame`, rendered from `scene` with its G-buffer read back, with
/// the float64 reference on that G-buffer (so the comparison isolates the
/// lighting pass), and computes the portable bound of its covered pixels
/// where the precision model covers the scene. The guided corners of
/// `search` run on the eight pixels with the largest errors.
/// `Search::default()` assumes no float controls, which bounds a frame
/// whatever its lighting pass declared; `Search::default().with_controls(
/// renderer.features().float_controls())` gives the tighter bound of what it
/// declared.
pub fn verify_frame(scene: &Scene, frame: &Frame, search: &Search) -> Result<Verdict, VerifyError> {
    let g = frame.gbuffer.as_ref().ok_or(VerifyError::NoGBuffer)?;
    if frame.rgba8.is_some() {
        return Err(VerifyError::Unorm8Output);
    }
    let reference = compare::reference_for(scene, g);
    let error = compare::error_stats(&frame.pixels, &reference, g);
    let (bound, excess) = match precision::covers(scene) {
        Ok(()) => {
            let covered: Vec<usize> = (0..reference.len())
                .filter(|&i| g.point(i).is_some())
                .collect();
            let wants: Vec<[f64; 4]> = covered.iter().map(|&i| reference[i]).collect();
            // Lossy encodings are read as the pass reads them, from what
            // was stored.
            let b = bounds::SceneModel::of(scene)?.bounds_stored(g, &covered, &wants, search, 8);
            let excess = covered
                .iter()
                .enumerate()
                .map(|(k, &i)| {
                    compare::pixel_error(&frame.pixels[i], &reference[i]) - b.allowance[k]
                })
                .fold(0.0, f64::max);
            (Bound::Portable(b.search), excess)
        }
        Err(why) => (Bound::NotModelled(why), error.max_abs),
    };
    Ok(Verdict {
        error,
        bound,
        excess,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use deferlight::renderer::gbuffer::GBufferData;

    /// A 2x1 frame of `scene` as the host sees one, without a device.
    fn frame(gbuffer: bool, rgba8: bool) -> Frame {
        Frame {
            width: 2,
            height: 1,
            pixels: vec![[0.0; 4]; 2],
            rgba8: rgba8.then(|| vec![[0; 4]; 2]),
            gbuffer: gbuffer.then(|| GBufferData::from_points(2, 1, &[None, None])),
            timings: Default::default(),
            color_space: Default::default(),
        }
    }

    #[test]
    fn a_frame_without_its_gbuffer_or_with_8_bit_colors_is_refused() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../assets/tests/directional.json");
        let scene = deferlight::scene::load(&path).expect("scene");
        let search = Search::default();
        let e = verify_frame(&scene, &frame(false, false), &search).unwrap_err();
        assert!(matches!(e, VerifyError::NoGBuffer), "{e}");
        assert!(e.to_string().contains("read_gbuffer: true"), "{e}");
        let e = verify_frame(&scene, &frame(true, true), &search).unwrap_err();
        assert!(matches!(e, VerifyError::Unorm8Output), "{e}");
        // The same shape with its G-buffer and the reference's colors (the
        // background everywhere) compares, with no error.
        let mut f = frame(true, false);
        f.pixels = compare::reference_for(&scene, f.gbuffer.as_ref().expect("G-buffer"))
            .iter()
            .map(|c| c.map(|x| x as f32))
            .collect();
        let v = verify_frame(&scene, &f, &search).expect("verdict");
        assert_eq!(v.error.max_abs, 0.0);
    }
}
