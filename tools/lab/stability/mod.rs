//! The numerical-stability catalogue: named extreme cases (stiff powers, cone
//! and horizon boundaries, zero-length vectors, attenuation over 16 orders of
//! magnitude, scenes far from the origin or at extreme scales, degenerate
//! normals, fog extremes, subnormal inputs, saturating colors), each run on
//! the GPU and compared per pixel with the float64 reference.
//!
//! A case is either a synthetic G-buffer fed straight to the lighting pass, or
//! a scene built in code and rendered through both passes (then the reference
//! is evaluated on the G-buffer read back, and scene cases that must not
//! change with a transform are also compared with their untransformed twin).

mod cases;
mod geometry;
mod report;

pub use cases::catalogue;
pub use report::{csv, markdown};

use deferlight::error::Result;
use deferlight::lighting::{reference, LightingParams, SurfacePoint};
use deferlight::renderer::output::to_u8;
use deferlight::renderer::{check, shade_gbuffer, GBufferData, RenderOptions, Renderer};
use deferlight::scene::Scene;
use deferlight::vk::Context;

/// What a case feeds the GPU.
pub enum Input {
    /// Groups of points, each uploaded as a G-buffer (one point per pixel) and
    /// lit by the lighting pass with its group's lights.
    Points(Vec<Group>),
    /// A scene rendered through both passes; with `twin`, the frame must also
    /// match the twin's frame (the same scene before a transform that must not
    /// change the image) within the bound.
    Scene {
        /// The scene.
        scene: Box<Scene>,
        /// The untransformed twin, if the case checks invariance.
        twin: Option<Box<Scene>>,
    },
}

/// Surface points lit with the same lights, light model and fog.
pub struct Group {
    /// Lights, light model, fog.
    pub params: LightingParams,
    /// The surface points.
    pub points: Vec<SurfacePoint>,
}

/// One named case of the catalogue.
pub struct Case {
    /// Short unique name (also the test name).
    pub name: &'static str,
    /// What it exercises.
    pub description: &'static str,
    /// Largest allowed absolute error per channel of the float output.
    pub bound: f64,
    /// Builds the input.
    pub input: fn() -> Input,
}

/// The measured outcome of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    /// The case's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Pixels compared.
    pub pixels: usize,
    /// Largest absolute error per channel against the float64 reference (and,
    /// for invariance cases, against the twin's frame).
    pub max_abs: f64,
    /// Largest difference in float32 ULPs between the GPU value and the
    /// reference rounded to float32.
    pub max_float_ulps: u64,
    /// Largest difference of the 8-bit outputs (`round(255 clamp(x))`).
    pub max_u8_diff: u32,
    /// Pixels with a NaN or infinite component.
    pub non_finite: usize,
    /// The bound on `max_abs`.
    pub bound: f64,
    /// For invariance cases: the largest difference from the twin's frame.
    pub twin_max_abs: Option<f64>,
    /// Where the largest error is: pixel index over all groups, GPU value and
    /// reference value.
    pub worst: Option<(usize, [f32; 4], [f64; 4])>,
}

impl CaseResult {
    /// Within its bound and with no non-finite pixel (a non-finite pixel is
    /// excluded from `max_abs` and fails the case on its own).
    pub fn passed(&self) -> bool {
        self.non_finite == 0 && self.max_abs <= self.bound
    }
}

/// Runs one case on `ctx`.
pub fn run_case(ctx: &Context, case: &Case) -> Result<CaseResult> {
    let mut r = CaseResult {
        name: case.name.into(),
        description: case.description.into(),
        pixels: 0,
        max_abs: 0.0,
        max_float_ulps: 0,
        max_u8_diff: 0,
        non_finite: 0,
        bound: case.bound,
        twin_max_abs: None,
        worst: None,
    };
    match (case.input)() {
        Input::Points(groups) => {
            for Group { params, points } in groups {
                let some: Vec<_> = points.iter().copied().map(Some).collect();
                let g = GBufferData::from_points(points.len() as u32, 1, &some);
                let gpu = shade_gbuffer(ctx, &params, &g)?;
                let want: Vec<[f64; 4]> = points
                    .iter()
                    .map(|p| reference::shade(p, &params))
                    .collect();
                accumulate(&mut r, &gpu, &want);
            }
        }
        Input::Scene { scene, twin } => {
            let (gpu, g) = render(ctx, &scene)?;
            let want = check::reference_image(&scene.lighting, &g);
            accumulate(&mut r, &gpu, &want);
            if let Some(twin) = twin {
                let (twin_gpu, _) = render(ctx, &twin)?;
                let as_f64: Vec<[f64; 4]> = twin_gpu.iter().map(|p| p.map(f64::from)).collect();
                r.non_finite += twin_gpu
                    .iter()
                    .filter(|p| p.iter().any(|c| !c.is_finite()))
                    .count();
                let mut t = r.clone();
                t.max_abs = 0.0;
                accumulate(&mut t, &gpu, &as_f64);
                r.twin_max_abs = Some(t.max_abs);
                r.max_abs = r.max_abs.max(t.max_abs);
                r.max_u8_diff = r.max_u8_diff.max(t.max_u8_diff);
                r.max_float_ulps = r.max_float_ulps.max(t.max_float_ulps);
            }
        }
    }
    Ok(r)
}

/// Runs every case of the catalogue.
pub fn run_all(ctx: &Context) -> Result<Vec<CaseResult>> {
    catalogue().iter().map(|c| run_case(ctx, c)).collect()
}

fn render(ctx: &Context, scene: &Scene) -> Result<(Vec<[f32; 4]>, GBufferData)> {
    let mut renderer = Renderer::new(ctx, scene)?;
    let frame = renderer.render(RenderOptions { read_gbuffer: true })?;
    let g = frame.gbuffer.expect("asked for the G-buffer");
    Ok((frame.pixels, g))
}

fn accumulate(r: &mut CaseResult, gpu: &[[f32; 4]], want: &[[f64; 4]]) {
    let base = r.pixels;
    r.pixels += gpu.len();
    for (i, (p, w)) in gpu.iter().zip(want).enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            r.non_finite += 1;
            continue;
        }
        for c in 0..4 {
            let d = (p[c] as f64 - w[c]).abs();
            if d > r.max_abs {
                r.max_abs = d;
                r.worst = Some((base + i, *p, *w));
            }
            r.max_float_ulps = r.max_float_ulps.max(ulps(p[c], w[c] as f32));
            r.max_u8_diff = r
                .max_u8_diff
                .max((to_u8(p[c]) as i32 - to_u8(w[c] as f32) as i32).unsigned_abs());
        }
    }
}

/// Distance in float32 ULPs (0 for equal values, including +0 and -0).
pub fn ulps(a: f32, b: f32) -> u64 {
    let key = |x: f32| {
        let bits = x.to_bits() as i32;
        (if bits < 0 { i32::MIN - bits } else { bits }) as i64
    };
    (key(a) - key(b)).unsigned_abs()
}
