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
pub use deferlight_verify::precision::floats_between as ulps;
pub use report::{csv, markdown, portable_markdown};

use deferlight::error::Result;
use deferlight::lighting::{LightingParams, SurfacePoint};
use deferlight::renderer::output::to_u8;
use deferlight::renderer::{GBufferData, RenderOptions, Renderer};
use deferlight::scene::Scene;
use deferlight::variant::ShaderMath;
use deferlight::vk::Context;
use deferlight_verify::compare;
use deferlight_verify::precision::{self, Search};
use deferlight_verify::reference;
use deferlight_verify::shade_gbuffer_with;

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
    /// The largest error against the float64 reference alone (`max_abs`
    /// without the twin comparison): what the precision model bounds.
    pub lighting_max_abs: f64,
    /// Where the largest error is: pixel index over all groups, GPU value and
    /// reference value.
    pub worst: Option<(usize, [f32; 4], [f64; 4])>,
    /// The precision model's worst case against the same reference (with
    /// `portable`), or why the model does not apply.
    pub model: Option<Result<ModelResult, String>>,
    /// With the model: the float controls the lighting pass declared and
    /// the model assumed.
    pub controls: Option<precision::FloatControls>,
}

/// The precision model's worst case over a case's pixels
/// ([`deferlight_verify::precision`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelResult {
    /// The largest error against the float64 reference that the search found
    /// a conformant device may produce (infinite where some operation is not
    /// bounded by the specification).
    pub max_abs: f64,
    /// The error of the nearest evaluation (float32 rounding only).
    pub nearest_abs: f64,
    /// Model evaluations made.
    pub evaluations: usize,
    /// The pixel with the largest error and the device value found there.
    pub worst: Option<(usize, [f32; 4])>,
    /// The largest distance, in float32 ULPs, between the device's output
    /// and the model's nearest evaluation (a device as exact as float32
    /// allows). Printed only: [`ModelResult::envelope`] is what the tests
    /// check.
    pub mirror_ulps: u64,
    /// The largest [`precision::Envelope::ratio`] of the device's output: its
    /// distance from the model's nearest evaluation as a fraction of how far
    /// the model lets a device move it. On lavapipe, above 1 means the
    /// mirror no longer computes what the shader does.
    pub envelope: f64,
}

impl CaseResult {
    /// Within its bound and with no non-finite pixel (a non-finite pixel is
    /// excluded from `max_abs` and fails the case on its own).
    pub fn passed(&self) -> bool {
        self.non_finite == 0 && self.max_abs <= self.bound
    }

    /// The bound the precision model gives this case on any conformant
    /// device: [`precision::MARGIN`] times the worst error its search found
    /// (`None` without a model result).
    pub fn portable_bound(&self) -> Option<f64> {
        match &self.model {
            Some(Ok(m)) => Some(precision::MARGIN * m.max_abs),
            _ => None,
        }
    }

    /// With the model: the device's error against the reference within the
    /// portable bound (the model covers this device too), and the portable
    /// bound within the case's bound, except for the cases of
    /// [`NOT_PORTABLE`], whose portable bound is only reported.
    pub fn portable_passed(&self) -> Option<bool> {
        let bound = self.portable_bound()?;
        let within_model = self.non_finite == 0 && self.lighting_max_abs <= bound;
        let named = self.named().is_some();
        Some(within_model && (self.portable_within_bound() == Some(true) || named))
    }

    /// With the model: why the case is named in [`NOT_PORTABLE`] for the
    /// float controls it ran with, if it is.
    pub fn named(&self) -> Option<&'static str> {
        not_portable(&self.name, self.controls?)
    }

    /// With the model: whether the portable bound meets the case's bound.
    /// For a case that checks finiteness only (a bound of 1, `FINITE_ONLY` in the catalogue): a
    /// finite bound, which says that no result the specification leaves
    /// undefined reaches the output.
    pub fn portable_within_bound(&self) -> Option<bool> {
        let bound = self.portable_bound()?;
        Some(if self.bound >= cases::FINITE_ONLY {
            bound.is_finite()
        } else {
            bound <= self.bound
        })
    }
}

/// When a [`NOT_PORTABLE`] entry applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unless {
    /// Whatever the shader declares.
    Never,
    /// Unless the shader declares `SignedZeroInfNanPreserve`.
    InfNanPreserve,
}

/// Catalogue cases whose portable bound exceeds their bound, when, and why:
/// the bound holds on lavapipe, not on every conformant device.
/// docs/precision.md proves for each that no float32 evaluation under the
/// same rules can meet the bound.
pub const NOT_PORTABLE: &[(&str, Unless, &str)] = &[
    (
        "saturating_colors",
        Unless::InfNanPreserve,
        "colors of 1e20 and 1e30 saturate through products beyond float32's range, and without SignedZeroInfNanPreserve Vulkan lets a device assume no infinity arises",
    ),
    (
        "saturating_colors",
        Unless::Never,
        "lights of +10 and -10 on a material of 10: each light's specular power goes through exp, which Vulkan allows 3 + 2|x| ULP for each light on its own, and of specular terms of 86 that cancel that much survives (up to 4.5e-5)",
    ),
    (
        "opposing_huge_colors",
        Unless::InfNanPreserve,
        "products beyond float32's range, which a device may assume never arise without SignedZeroInfNanPreserve",
    ),
];

/// Why `case` is in [`NOT_PORTABLE`] for a shader that declares `controls`,
/// if it is.
pub fn not_portable(case: &str, controls: precision::FloatControls) -> Option<&'static str> {
    NOT_PORTABLE
        .iter()
        .find(|(c, unless, _)| {
            *c == case
                && match unless {
                    Unless::Never => true,
                    Unless::InfNanPreserve => !controls.inf_nan_preserve,
                }
        })
        .map(|(_, _, why)| *why)
}

/// Runs one case on `ctx`.
pub fn run_case(ctx: &Context, case: &Case) -> Result<CaseResult> {
    run_case_with(ctx, case, None)
}

/// Runs one case on `ctx`, and with `portable` also the precision model's
/// search over its pixels.
pub fn run_case_with(ctx: &Context, case: &Case, portable: Option<&Search>) -> Result<CaseResult> {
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
        lighting_max_abs: 0.0,
        worst: None,
        model: None,
        controls: None,
    };
    let mut model = ModelResult {
        max_abs: 0.0,
        nearest_abs: 0.0,
        evaluations: 0,
        worst: None,
        mirror_ulps: 0,
        envelope: 0.0,
    };
    let mut model_pixels = 0;
    let controls = controls_of(ctx, portable);
    r.controls = portable.map(|s| s.controls);
    match (case.input)() {
        Input::Points(groups) => {
            for Group { params, points } in groups {
                let some: Vec<_> = points.iter().copied().map(Some).collect();
                let g = GBufferData::from_points(points.len() as u32, 1, &some);
                let gpu = shade_gbuffer_with(ctx, &params, &g, controls)?;
                let want: Vec<[f64; 4]> = points
                    .iter()
                    .map(|p| reference::shade(p, &params))
                    .collect();
                accumulate(&mut r, &gpu, &want);
                if let Some(search) = portable {
                    let pixels: Vec<_> = points.iter().copied().zip(want).collect();
                    model_pixels = add_model(
                        &mut model,
                        model_pixels,
                        &pixels,
                        &gpu,
                        &params,
                        ShaderMath::Exact,
                        search,
                    )?;
                }
            }
            r.lighting_max_abs = r.max_abs;
            if portable.is_some() {
                r.model = Some(Ok(model));
            }
        }
        Input::Scene { scene, twin } => {
            let (gpu, g) = render(ctx, &scene, controls)?;
            let want = compare::reference_image(&scene.lighting, &g);
            accumulate(&mut r, &gpu, &want);
            if let Some(search) = portable {
                r.model = Some(match precision::covers(&scene) {
                    Err(why) => Err(why),
                    Ok(()) => {
                        let covered: Vec<usize> =
                            (0..want.len()).filter(|&i| g.point(i).is_some()).collect();
                        let pixels: Vec<_> = covered
                            .iter()
                            .filter_map(|&i| g.point(i).map(|p| (p, want[i])))
                            .collect();
                        let device: Vec<[f32; 4]> = covered.iter().map(|&i| gpu[i]).collect();
                        add_model(
                            &mut model,
                            0,
                            &pixels,
                            &device,
                            &scene.lighting,
                            scene.variant.math,
                            search,
                        )?;
                        Ok(model.clone())
                    }
                });
            }
            r.lighting_max_abs = r.max_abs;
            if let Some(twin) = twin {
                let (twin_gpu, _) = render(ctx, &twin, controls)?;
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

/// Pixels the guided search visits per group of points or scene (the ones
/// with the largest random-search errors).
const GUIDED_PIXELS: usize = 24;

/// Adds the model's worst case over `pixels` to `m`; `base` is the index of
/// the first pixel over the case. Returns the next base.
fn add_model(
    m: &mut ModelResult,
    base: usize,
    pixels: &[(deferlight::lighting::SurfacePoint, [f64; 4])],
    device: &[[f32; 4]],
    params: &deferlight::lighting::LightingParams,
    math: ShaderMath,
    search: &Search,
) -> Result<usize> {
    let u = precision::uniforms(params)?;
    for ((p, _), d) in pixels.iter().zip(device) {
        let envelope = precision::Envelope::around(p, &u, math);
        for (a, b) in d.iter().zip(&envelope.nearest) {
            m.mirror_ulps = m.mirror_ulps.max(ulps(*a, *b));
        }
        m.envelope = m.envelope.max(envelope.ratio(d));
    }
    let s = precision::worst_over(pixels, &u, math, search, GUIDED_PIXELS);
    m.evaluations += s.evaluations;
    m.nearest_abs = m.nearest_abs.max(s.nearest_abs);
    if let Some((i, w)) = s.worst {
        if m.worst.is_none() || w.max_abs > m.max_abs {
            m.max_abs = w.max_abs;
            m.worst = Some((base + i, w.value));
        }
    }
    Ok(base + pixels.len())
}

/// The float controls the lighting pass declares: the search's (its model
/// assumes them), else every one the device supports.
fn controls_of(ctx: &Context, portable: Option<&Search>) -> precision::FloatControls {
    portable.map_or_else(|| precision::FloatControls::of(ctx), |s| s.controls)
}

fn render(
    ctx: &Context,
    scene: &Scene,
    controls: precision::FloatControls,
) -> Result<(Vec<[f32; 4]>, GBufferData)> {
    let config = deferlight::renderer::RendererConfig {
        float_controls: Some(controls),
        ..Default::default()
    };
    let mut renderer = Renderer::with_config(ctx, scene, &config)?;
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

/// One row of the portable report beyond the catalogue: a Mesa vector case
/// or a test scene, its device's error and the precision model's bound.
#[derive(Clone, Debug, PartialEq)]
pub struct PortableRow {
    /// The case's file name.
    pub name: String,
    /// Points or covered pixels compared.
    pub pixels: usize,
    /// The device's largest error against the wanted values (the
    /// specification's for a Mesa case, the float64 reference for a scene).
    pub device_max_abs: f64,
    /// The portable bound ([`precision::MARGIN`] times the model's worst
    /// case), or why the model does not cover the scene.
    pub portable: std::result::Result<f64, String>,
}

/// What every portable bound of [`mesa_rows`] and [`scene_rows`] must be within.
pub const PORTABLE_BOUND: f64 = 1e-5;

impl PortableRow {
    /// The device within the portable bound, and the bound within
    /// [`PORTABLE_BOUND`] (`None` where the model does not apply).
    pub fn passed(&self) -> Option<bool> {
        let b = *self.portable.as_ref().ok()?;
        Some(self.device_max_abs <= b && b <= PORTABLE_BOUND)
    }
}

/// Guided pixels per Mesa case or scene (as the tests search).
const GUIDED_ROW_PIXELS: usize = 8;

/// Every Mesa vector case through the lighting pass on `ctx`, against the
/// specification's float64 values, with its portable bound.
pub fn mesa_rows(ctx: &Context, search: &Search) -> Result<Vec<PortableRow>> {
    let cases = crate::mesa_vectors::try_load_all(&crate::mesa_vectors::vectors_dir()).map_err(
        |reason| deferlight::Error::scene(crate::mesa_vectors::vectors_dir(), "*.json", reason),
    )?;
    let mut rows = Vec::new();
    for case in cases {
        let gpu = case.shade_on_with(ctx, search.controls)?;
        let mut r = CaseResult {
            name: case.file.clone(),
            description: String::new(),
            pixels: 0,
            max_abs: 0.0,
            max_float_ulps: 0,
            max_u8_diff: 0,
            non_finite: 0,
            bound: PORTABLE_BOUND,
            twin_max_abs: None,
            lighting_max_abs: 0.0,
            worst: None,
            model: None,
            controls: None,
        };
        accumulate(&mut r, &gpu, &case.expected_spec);
        let bound = case.portable_bound(search, GUIDED_ROW_PIXELS)?;
        rows.push(PortableRow {
            name: case.file,
            pixels: r.pixels,
            device_max_abs: if r.non_finite > 0 {
                f64::INFINITY
            } else {
                r.max_abs
            },
            portable: Ok(bound),
        });
    }
    Ok(rows)
}

/// Every scene file in `dir` rendered on `ctx`, against the float64
/// reference on its read-back G-buffer, with its portable bound where the
/// model covers it.
pub fn scene_rows(
    ctx: &Context,
    dir: &std::path::Path,
    search: &Search,
) -> Result<Vec<PortableRow>> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|source| deferlight::Error::Io {
            path: dir.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    let mut rows = Vec::new();
    for path in files {
        let scene = deferlight::scene::load(&path)?;
        let (gpu, g) = render(ctx, &scene, search.controls)?;
        let want = compare::reference_for(&scene, &g);
        let s = compare::error_stats(&gpu, &want, &g);
        // The device's error; in many-light mode beyond each pixel's cut-off
        // allowance (deferlight_verify::bounds), which the bound leaves out.
        let mut device_max_abs = s.max_abs;
        let portable = match precision::covers(&scene) {
            Err(why) => Err(why),
            Ok(()) => {
                let covered: Vec<usize> =
                    (0..want.len()).filter(|&i| g.point(i).is_some()).collect();
                let pixels: Vec<_> = covered
                    .iter()
                    .filter_map(|&i| g.point(i).map(|p| (p, want[i])))
                    .collect();
                let b = deferlight_verify::bounds::scene_bounds(
                    &scene,
                    &pixels,
                    search,
                    GUIDED_ROW_PIXELS,
                )?;
                if s.non_finite == 0 {
                    device_max_abs = covered
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| compare::pixel_error(&gpu[i], &want[i]) - b.allowance[k])
                        .fold(0.0, f64::max);
                }
                Ok(b.search)
            }
        };
        rows.push(PortableRow {
            name: path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default(),
            pixels: s.covered,
            device_max_abs,
            portable,
        });
    }
    Ok(rows)
}
