//! CPU peers of the lighting pass on a host G-buffer, for the report's "what
//! would the CPU do" rows: the float64 reference per pixel, and an
//! independent float32 implementation of `docs/lighting.md` with the GPU
//! shader's stable math (the fast CPU path a user could run instead of the
//! GPU; [`peer`], measured in `docs/cpu-peer.md`). Both run in parallel over
//! rows with rayon. Also a wall-clock timing helper.
//!
//! Reads a [`GBufferData`] and [`LightingParams`]; touches no GPU state.

pub mod math;
pub mod peer;

use std::time::Instant;

use rayon::prelude::*;

pub use peer::Isa;

use crate::report::Timing;
use deferlight::lighting::{LightingParams, SurfacePoint};
use deferlight::renderer::GBufferData;
use deferlight_verify::reference;

/// The float64 reference at every pixel (row-major, row 0 at the top); the
/// background color where the G-buffer has no geometry.
pub fn shade_f64(params: &LightingParams, g: &GBufferData) -> Vec<[f64; 4]> {
    let background = reference::background(params);
    per_pixel(g, background, |p| reference::shade(p, params))
}

/// The float32 peer at every pixel (row-major): the lighting equation with
/// the GPU shader's edge conventions and stable math, vectorized over pixels
/// and parallel over rows (see [`peer`]), with the best instruction set this
/// CPU has ([`Isa::detect`]); the background color where the G-buffer has no
/// geometry.
pub fn shade_f32(params: &LightingParams, g: &GBufferData) -> Vec<[f32; 4]> {
    peer::shade(params, g, Isa::detect())
}

/// Runs `shade` on every covered pixel of `g` in parallel over rows.
fn per_pixel<T, F>(g: &GBufferData, background: [T; 4], shade: F) -> Vec<[T; 4]>
where
    T: Copy + Send + Sync,
    F: Fn(&SurfacePoint) -> [T; 4] + Sync,
{
    let width = g.width as usize;
    let n = width * g.height as usize;
    let mut out = vec![background; n];
    if n == 0 {
        return out;
    }
    // A G-buffer whose planes are shorter than width × height (malformed)
    // reads as background past their end instead of panicking.
    let valid = g.attachments.iter().map(Vec::len).min().unwrap_or(0);
    out.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let i = y * width + x;
            if let Some(p) = (i < valid).then(|| g.point(i)).flatten() {
                *px = shade(&p);
            }
        }
    });
    out
}

/// Median, 10th and 90th percentile of `runs` wall-clock timings of `f` in
/// milliseconds, after `warmup` untimed calls. All zero when `runs == 0`.
pub fn time_ms(runs: usize, warmup: usize, mut f: impl FnMut()) -> Timing {
    for _ in 0..warmup {
        f();
    }
    let mut samples: Vec<f64> = (0..runs).map(|_| elapsed_ms(&mut f)).collect();
    Timing::of(&mut samples)
}

/// Wall-clock time of one call of `f`, in milliseconds.
pub fn elapsed_ms(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;
    use deferlight::lighting::{
        ColorControl, Facing, Fog, FogCoord, FogMode, Light, LightModel, Material, SpecularModel,
        Warn,
    };

    /// A 64-bit LCG (Knuth's MMIX constants); the top 24 bits as a float.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }
        fn color(&mut self, lo: f32, hi: f32) -> [f32; 4] {
            [(); 4].map(|_| self.range(lo, hi))
        }
        fn vec3(&mut self, r: f32) -> [f32; 3] {
            [(); 3].map(|_| self.range(-r, r))
        }
        fn pick(&mut self, n: usize) -> usize {
            ((self.next() * n as f32) as usize).min(n - 1)
        }
    }

    fn random_light(r: &mut Lcg) -> Light {
        let kind = r.pick(3);
        let w = if kind == 0 { 0.0 } else { r.range(0.5, 2.0) };
        let p = r.vec3(10.0);
        Light {
            ambient: r.color(-0.2, 0.5),
            diffuse: r.color(-0.2, 1.2),
            specular: r.color(0.0, 1.0),
            position: [p[0], p[1], p[2], w],
            spot_direction: r.vec3(1.0),
            spot_exponent: if r.pick(2) == 0 {
                0.0
            } else {
                r.range(0.0, 128.0)
            },
            spot_cutoff: match r.pick(4) {
                0 => 90.0,
                1 => r.range(5.0, 89.0),
                _ => 180.0,
            },
            attenuation: [r.range(0.2, 1.0), r.range(0.0, 0.2), r.range(0.0, 0.05)],
            attenuation_clamp: false,
            warn: None,
        }
    }

    fn random_params(r: &mut Lcg) -> LightingParams {
        let fog = match r.pick(4) {
            0 => None,
            m => Some(Fog {
                mode: [FogMode::Linear, FogMode::Exp, FogMode::Exp2][m - 1],
                start: r.range(0.0, 5.0),
                end: r.range(6.0, 30.0),
                density: r.range(0.0, 0.2),
                color: r.color(-0.5, 1.5),
                coord: [FogCoord::EyeZ, FogCoord::EyeDistance][r.pick(2)],
                ..Fog::default()
            }),
        };
        LightingParams {
            eye_to_world: None,
            lights: (0..1 + r.pick(8)).map(|_| random_light(r)).collect(),
            light_model: LightModel {
                ambient: r.color(0.0, 0.5),
                local_viewer: r.pick(2) == 0,
                two_side: r.pick(2) == 0,
                color_control: [ColorControl::Single, ColorControl::SeparateSpecular][r.pick(2)],
                ..Default::default()
            },
            fog,
            background: r.color(0.0, 1.0),
        }
    }

    fn random_point(r: &mut Lcg) -> Option<SurfacePoint> {
        if r.pick(8) == 0 {
            return None;
        }
        let p = r.vec3(10.0);
        Some(SurfacePoint {
            position: [p[0], p[1], r.range(-25.0, -0.5)],
            normal: if r.pick(50) == 0 {
                [0.0; 3]
            } else {
                r.vec3(1.0)
            },
            facing: [Facing::Front, Facing::Back][r.pick(2)],
            material: Material {
                ambient: r.color(0.0, 1.0),
                diffuse: r.color(0.0, 1.0),
                specular: r.color(0.0, 1.0),
                emission: r.color(0.0, 0.3),
                shininess: if r.pick(4) == 0 {
                    0.0
                } else {
                    r.range(0.0, 128.0)
                },
            },
            texel: r.color(0.0, 1.0),
        })
    }

    /// Every instruction set this CPU can run the peer with.
    fn isas() -> Vec<Isa> {
        let mut v = vec![Isa::Baseline];
        if Isa::detect() != Isa::Baseline {
            v.push(Isa::detect());
        }
        v
    }

    /// The largest absolute error of the peer (with `isa`) against the
    /// reference on `g`; panics on a non-finite pixel.
    fn peer_error(params: &LightingParams, g: &GBufferData, isa: Isa) -> f64 {
        let fast = peer::shade(params, g, isa);
        let exact = shade_f64(params, g);
        let mut worst = 0.0f64;
        for (i, (f, e)) in fast.iter().zip(&exact).enumerate() {
            assert!(f.iter().all(|c| c.is_finite()), "pixel {i}: {f:?}");
            for c in 0..4 {
                worst = worst.max((f64::from(f[c]) - e[c]).abs());
            }
        }
        worst
    }

    /// The documented domain of the random cases (`random_params`,
    /// `random_point`): every one is within 1e-5.
    const BOUND: f64 = 1e-5;

    #[test]
    fn f32_peer_matches_the_reference_on_random_points() {
        for isa in isas() {
            let mut r = Lcg(0x5eed);
            let (w, h) = (32u32, 32u32);
            let mut worst = 0.0f64;
            for _ in 0..40 {
                let params = random_params(&mut r);
                let points: Vec<_> = (0..w * h).map(|_| random_point(&mut r)).collect();
                let g = GBufferData::from_points(w, h, &points);
                let exact = shade_f64(&params, &g);
                for (i, p) in points.iter().enumerate() {
                    let want = match p {
                        Some(p) => reference::shade(p, &params),
                        None => reference::background(&params),
                    };
                    assert_eq!(exact[i], want, "shade_f64 is the reference, pixel {i}");
                }
                worst = worst.max(peer_error(&params, &g, isa));
            }
            println!(
                "peer ({}) max abs error against the reference: {worst:e}",
                isa.name()
            );
            assert!(worst < BOUND, "{}: max error {worst:e}", isa.name());
        }
    }

    /// The lecture notes' models on top of the random cases: Warn lights
    /// (cones, exponents up to 1000, flaps in a rotated and translated world),
    /// clamped attenuation, reflection-vector Phong, depth cueing.
    fn random_extended(r: &mut Lcg) -> LightingParams {
        let mut params = random_params(r);
        if r.pick(2) == 0 {
            params.light_model.specular_model = SpecularModel::Phong;
        }
        for l in &mut params.lights {
            l.attenuation_clamp = r.pick(3) == 0;
            if r.pick(3) == 0 {
                let flap = |r: &mut Lcg| {
                    (r.pick(2) == 0).then(|| {
                        let lo = r.range(-15.0, 5.0);
                        [lo, lo + r.range(0.0, 20.0)]
                    })
                };
                l.spot_cutoff = 180.0;
                l.spot_exponent = 0.0;
                l.warn = Some(Warn {
                    exponent: [0.0, r.range(0.0, 10.0), r.range(0.0, 1000.0)][r.pick(3)],
                    cone_deg: [None, Some(r.range(1.0, 90.0)), Some(90.0)][r.pick(3)],
                    flaps: [flap(r), flap(r), flap(r)],
                });
            }
        }
        if r.pick(4) == 0 {
            params.fog = Some(Fog {
                mode: FogMode::DepthCue,
                start: r.range(0.0, 5.0),
                end: r.range(6.0, 30.0),
                front_scale: r.next(),
                back_scale: r.next(),
                color: r.color(0.0, 1.0),
                coord: [FogCoord::EyeZ, FogCoord::EyeDistance][r.pick(2)],
                ..Fog::default()
            });
        }
        let axis = glam::DVec3::from(r.vec3(1.0).map(f64::from)).normalize_or(glam::DVec3::Z);
        let rotation = glam::DQuat::from_axis_angle(axis, f64::from(r.range(0.0, 6.0)));
        let shift = glam::DVec3::from(r.vec3(5.0).map(f64::from));
        params.eye_to_world = Some(glam::DMat4::from_rotation_translation(rotation, shift));
        params
    }

    #[test]
    fn f32_peer_matches_the_reference_with_the_lecture_models() {
        for isa in isas() {
            let mut r = Lcg(0xface);
            let (w, h) = (32u32, 32u32);
            let mut worst = 0.0f64;
            for _ in 0..40 {
                let params = random_extended(&mut r);
                let points: Vec<_> = (0..w * h).map(|_| random_point(&mut r)).collect();
                let g = GBufferData::from_points(w, h, &points);
                worst = worst.max(peer_error(&params, &g, isa));
            }
            println!(
                "peer ({}) with the lecture models: max abs error {worst:e}",
                isa.name()
            );
            assert!(worst < BOUND, "{}: max error {worst:e}", isa.name());
        }
    }

    /// Every layout the lighting pass reads: channels left out (they read as
    /// the pass's defaults), in another order, and materials from a table
    /// (with two-sided back materials); the peer reads the same surface
    /// points as `GBufferData::point`.
    #[test]
    fn f32_peer_reads_every_gbuffer_layout_like_point() {
        use deferlight::renderer::features::Channel;
        use deferlight::renderer::gbuffer::data::MaterialTable;
        let mut r = Lcg(0x1a9e);
        let (w, h) = (24u32, 8u32);
        for round in 0..24 {
            let mut params = random_params(&mut r);
            params.light_model.two_side = round % 2 == 0;
            let points: Vec<_> = (0..w * h).map(|_| random_point(&mut r)).collect();
            let mut g = GBufferData::from_points(w, h, &points);
            if round % 3 == 0 {
                // A material table: the index in the code's upper bits
                // (one past the end reads the default material).
                let faces: Vec<(Material, Material)> = (0..5)
                    .map(|_| {
                        let p = random_point(&mut r).or_else(|| random_point(&mut r));
                        let q = random_point(&mut r).or_else(|| random_point(&mut r));
                        let m = |p: Option<SurfacePoint>| p.map(|p| p.material).unwrap_or_default();
                        (m(p), m(q))
                    })
                    .collect();
                // Every 6th round one material everywhere (the peer's
                // one-entry shortcut for a block), else any per pixel.
                let uniform = round % 6 == 0;
                for px in &mut g.attachments[0] {
                    let code = px[3] as u32;
                    let index = if uniform { 2 } else { r.pick(6) as u32 };
                    if code & 3 != 0 {
                        px[3] = (code | index << 2) as f32;
                    }
                }
                g.table = Some(MaterialTable {
                    faces,
                    two_side: r.pick(2) == 0,
                });
                // The table layout keeps position, normal and (maybe) texel.
                let keep = [Channel::Position, Channel::Normal, Channel::Texel];
                retain_channels(
                    &mut g,
                    |c, r| keep.contains(&c) && (c != Channel::Texel || r.pick(2) == 0),
                    &mut r,
                );
            } else {
                retain_channels(
                    &mut g,
                    |c, r| {
                        matches!(c, Channel::Position | Channel::Normal | Channel::Diffuse)
                            || r.pick(2) == 0
                    },
                    &mut r,
                );
                if round % 3 == 1 {
                    g.channels.reverse();
                    g.attachments.reverse();
                }
            }
            for isa in isas() {
                let e = peer_error(&params, &g, isa);
                assert!(
                    e < BOUND,
                    "round {round} ({:?}), {}: {e:e}",
                    g.channels,
                    isa.name()
                );
            }
        }
    }

    fn retain_channels(
        g: &mut GBufferData,
        mut keep: impl FnMut(deferlight::renderer::features::Channel, &mut Lcg) -> bool,
        r: &mut Lcg,
    ) {
        let kept: Vec<bool> = g.channels.iter().map(|c| keep(*c, r)).collect();
        let mut k = kept.iter();
        g.channels.retain(|_| *k.next().unwrap());
        let mut k = kept.iter();
        g.attachments.retain(|_| *k.next().unwrap());
    }

    /// The stability catalogue's synthetic cases (the scene cases need a GPU
    /// to render their G-buffer: `tools/tests/lab/cpu_peer.rs`), each group a
    /// G-buffer as `stability::run_case` builds it, all within 1e-5 —
    /// `opposing_huge_colors` too, whose bound for the GPU path is only
    /// "finite": the peer sums the lights' terms from 0 and adds the unlit
    /// part last (the reference's order), so that case's exactly opposite
    /// lights cancel exactly (see docs/cpu-peer.md; float32 still cannot
    /// resolve huge terms that do not cancel exactly).
    #[test]
    fn f32_peer_matches_the_reference_on_the_stability_catalogue() {
        use crate::stability::{catalogue, Group, Input};
        for isa in isas() {
            for case in catalogue() {
                let Input::Points(groups) = (case.input)() else {
                    continue;
                };
                let mut worst = 0.0f64;
                for Group { params, points } in groups {
                    let some: Vec<_> = points.iter().copied().map(Some).collect();
                    let g = GBufferData::from_points(points.len() as u32, 1, &some);
                    worst = worst.max(peer_error(&params, &g, isa));
                }
                println!(
                    "{} {}: max abs {worst:.2e} (GPU bound {:e})",
                    isa.name(),
                    case.name,
                    case.bound
                );
                assert!(worst < BOUND, "{} {}: {worst:e}", isa.name(), case.name);
            }
        }
    }

    #[test]
    fn edge_conventions_match_the_reference() {
        let mut light = Light::gl_default(0);
        light.position = [0.0, 0.0, -2.0, 1.0]; // exactly at the point
        light.attenuation = [0.0, 1.0, 0.0]; // d = 0: att capped at 1e30
        light.ambient = [0.5, 0.0, -0.5, 1.0];
        let mut spot = Light::gl_default(0);
        spot.position = [0.0, 0.0, 0.0, 1.0];
        spot.spot_direction = [1.0, 0.0, 0.0]; // point on the cone's 90° plane
        spot.spot_cutoff = 90.0;
        let params = LightingParams {
            lights: vec![light, spot],
            fog: Some(Fog {
                mode: FogMode::Linear,
                start: 3.0,
                end: 3.0, // step fog
                ..Fog::default()
            }),
            ..LightingParams::default()
        };
        let mut p = SurfacePoint {
            position: [0.0, 0.0, -2.0],
            normal: [1e-39, 0.0, 0.0], // subnormal: unit(n) = 0
            facing: Facing::Front,
            material: Material::default(),
            texel: [2.0, 0.5, -1.0, 0.5],
        };
        let g = GBufferData::from_points(1, 1, &[Some(p)]);
        let (fast, want) = (shade_f32(&params, &g)[0], reference::shade(&p, &params));
        assert!(fast.iter().all(|c| c.is_finite()));
        for c in 0..4 {
            assert!(
                (f64::from(fast[c]) - want[c]).abs() < 1e-6,
                "{fast:?} {want:?}"
            );
        }
        p.normal = [0.0, 0.0, 1.0];
        let g = GBufferData::from_points(1, 1, &[Some(p)]);
        let (fast, want) = (shade_f32(&params, &g)[0], reference::shade(&p, &params));
        for c in 0..4 {
            assert!(
                (f64::from(fast[c]) - want[c]).abs() < 1e-6,
                "{fast:?} {want:?}"
            );
        }
    }

    #[test]
    fn empty_and_malformed_gbuffers_do_not_panic() {
        let params = LightingParams::default();
        let empty = GBufferData::from_points(0, 0, &[]);
        assert!(shade_f32(&params, &empty).is_empty());
        let mut short = GBufferData::from_points(2, 2, &[None; 4]);
        short.attachments[0].truncate(1);
        assert_eq!(shade_f64(&params, &short).len(), 4);
        short.channels.clear();
        short.attachments.clear();
        assert_eq!(shade_f32(&params, &short), vec![params.background; 4]);
    }

    #[test]
    fn time_ms_reports_ordered_percentiles() {
        let mut calls = 0;
        let t = time_ms(5, 2, || calls += 1);
        assert_eq!(calls, 7);
        assert!(t.p10 <= t.median && t.median <= t.p90);
        assert_eq!(time_ms(0, 0, || {}), Timing::default());
    }
}
