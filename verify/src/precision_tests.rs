//! The model's devices return only what Vulkan's table allows, the nearest
//! device is float32 arithmetic, the mirror of the shader computes the
//! lighting equation, and the search finds the errors the issue predicts
//! (the usual `exp2(e · log2 x)` at a high exponent) where they exist.
use super::*;
use crate::reference;
use deferlight::lighting::{
    ColorControl, Fog, FogCoord, FogMode, Light, LightModel, LightingParams, Material,
    SpecularModel, Warn,
};

/// Spacing of float32 values at `x` (the next float up from |x| minus |x|).
fn spacing(x: f32) -> f64 {
    f64::from(x.abs().next_up()) - f64::from(x.abs())
}

#[test]
fn ulp_is_the_specifications() {
    // At a power of two, the spacing below it.
    assert_eq!(ulp(1.0), 2f64.powi(-24));
    assert_eq!(ulp(1.5), 2f64.powi(-23));
    assert_eq!(ulp(-3.0), 2f64.powi(-22));
    assert_eq!(ulp(0.0), 2f64.powi(-149));
    assert_eq!(ulp(1e-40), 2f64.powi(-149));
    // Just below a power of two: that binade's spacing.
    assert_eq!(ulp(f64::from(2.0f32.next_down())), 2f64.powi(-23));
}

#[test]
fn nearest_is_float32_arithmetic() {
    let mut d = Device::nearest();
    let xs = [0.1f32, 0.2, 3.0, -7.5, 1e-3, 123456.7, 1.0 / 3.0];
    for &a in &xs {
        for &b in &xs {
            assert_eq!(d.add(a, b), a + b);
            assert_eq!(d.sub(a, b), a - b);
            assert_eq!(d.mul(a, b), a * b);
            assert_eq!(d.div(a, b), a / b);
        }
        if a > 0.0 {
            assert_eq!(d.sqrt(a), a.sqrt());
            assert_eq!(d.exp(a.min(80.0)), (f64::from(a.min(80.0)).exp()) as f32);
            assert_eq!(d.log(a), (f64::from(a).ln()) as f32);
        }
    }
    assert!(!d.undefined);
}

#[test]
fn random_devices_stay_within_the_table() {
    let xs = [0.1f32, 0.75, 1.0, 1.0 + 2e-7, 1.9, 3.0, 17.0, 1e-30, 6e7];
    for seed in 0..200 {
        let mut d = Device::random(seed, seed % 2 == 0);
        for &a in &xs {
            for &b in &xs {
                // Faithful rounding: one of the two floats around the exact result.
                let exact = f64::from(a) + f64::from(b);
                let r = f64::from(d.add(a, b));
                assert!((r - exact).abs() <= spacing(r as f32).max(spacing(exact as f32)));
                let exact = f64::from(a) * f64::from(b);
                let r = f64::from(d.mul(a, b));
                assert!((r - exact).abs() <= spacing(r as f32).max(spacing(exact as f32)));
                let exact = f64::from(a) / f64::from(b);
                let r = f64::from(d.div(a, b));
                assert!(
                    (r - exact).abs() <= 2.5 * ulp(exact),
                    "{a} / {b}: {r} vs {exact}"
                );
            }
            let exact = 1.0 / f64::from(a).sqrt();
            assert!((f64::from(d.inversesqrt(a)) - exact).abs() <= 2.0 * ulp(exact));
            let x = a.min(60.0);
            let exact = f64::from(x).exp();
            let allowed = (3.0 + 2.0 * f64::from(x)) * ulp(exact);
            assert!((f64::from(d.exp(x)) - exact).abs() <= allowed);
            let exact = f64::from(a).ln();
            let allowed = if (0.5..=2.0).contains(&a) {
                2f64.powi(-21)
            } else {
                3.0 * ulp(exact)
            };
            assert!((f64::from(d.log(a)) - exact).abs() < allowed);
            let exact = f64::from(a).log2();
            let allowed = if (0.5..=2.0).contains(&a) {
                2f64.powi(-21)
            } else {
                3.0 * ulp(exact)
            };
            assert!((f64::from(d.log2(a)) - exact).abs() < allowed);
            let x = -a.min(60.0);
            let exact = f64::from(x).exp2();
            let allowed = (3.0 + 2.0 * f64::from(x).abs()) * ulp(exact);
            assert!((f64::from(d.exp2(x)) - exact).abs() <= allowed);
            // sqrt: 1 / inversesqrt, each end of both ranges: under 7 ULP.
            let exact = f64::from(a).sqrt();
            assert!(
                (f64::from(d.sqrt(a)) - exact).abs() <= 7.0 * ulp(exact),
                "sqrt({a})"
            );
            // dot: any order, each product and sum faithfully rounded (or
            // fused): within a few ULP of the largest term.
            let (u, v) = ([a, 0.5, -0.25], [1.5, a, 3.0]);
            let exact: f64 = (0..3).map(|k| f64::from(u[k]) * f64::from(v[k])).sum();
            let terms = (0..3)
                .map(|k| (f64::from(u[k]) * f64::from(v[k])).abs())
                .fold(0.0, f64::max);
            assert!(
                (f64::from(d.dot(u, v)) - exact).abs() <= 3.0 * 2.0 * ulp(terms.max(exact.abs()))
            );
        }
        assert!(!d.undefined);
    }
}

#[test]
fn devices_use_their_freedom() {
    // 1/3 is inexact: the ends of the division's range differ by 5 ULP.
    let lo = Device::given(vec![-1.0]).div(1.0, 3.0);
    let hi = Device::given(vec![1.0]).div(1.0, 3.0);
    let u = ulp(1.0 / 3.0);
    assert!(
        ((f64::from(hi) - f64::from(lo)) / u - 5.0).abs() <= 1.0,
        "{lo} {hi}"
    );
    // A log near 1 may be off by 2^-21 absolute, far more than its ULP.
    let l = Device::given(vec![1.0]).log(1.0);
    assert!(f64::from(l) > 4e-7, "{l}");
    // A division outside [2^-126, 2^126] is unbounded.
    let mut d = Device::nearest();
    d.div(1.0, 0.0);
    assert!(d.undefined);
    // A subnormal operand, or an exact subnormal result, may be flushed.
    assert_eq!(Device::given(vec![1.0; 4]).mul(1e-40, 1.0), 0.0);
    assert_eq!(Device::nearest().mul(1e-40, 1.0), 1e-40);
    let tiny = 2f32.powi(-70);
    assert_eq!(Device::given(vec![1.0; 4]).mul(tiny, tiny), 0.0);
    assert_eq!(Device::nearest().mul(tiny, tiny), tiny * tiny);
    // A result beyond float32's range is undefined (a device may assume no
    // infinity arises), and no choice loops forever there.
    let mut d = Device::given(vec![1.0; 4]);
    d.exp(128.0);
    d.mul(1e30, 1e30);
    assert!(d.undefined);
}

#[test]
fn glsl_cone_literal_is_frac_1_sqrt_2() {
    // lighting.glsl compares cos(cutoff) with the literal 0.70710678.
    assert_eq!(
        "0.70710678".parse::<f32>(),
        Ok(std::f32::consts::FRAC_1_SQRT_2)
    );
}

fn surface(position: [f32; 3], normal: [f32; 3], shininess: f32) -> SurfacePoint {
    SurfacePoint {
        position,
        normal,
        facing: Facing::Front,
        material: Material {
            ambient: [0.2, 0.1, 0.3, 1.0],
            diffuse: [0.6, 0.5, 0.4, 0.8],
            specular: [0.7, 0.6, 0.9, 1.0],
            emission: [0.05, 0.0, 0.02, 1.0],
            shininess,
        },
        texel: [0.9, 1.0, 0.8, 1.0],
    }
}

/// Scenes that use every feature the model mirrors.
fn scenes() -> Vec<LightingParams> {
    let point = Light {
        position: [1.0, 2.0, 1.0, 1.0],
        attenuation: [1.0, 0.1, 0.05],
        ambient: [0.1, 0.1, 0.1, 1.0],
        ..Light::gl_default(0)
    };
    let spot = Light {
        position: [0.0, 0.5, 0.0, 1.0],
        spot_direction: [0.0, -0.3, -1.0],
        spot_cutoff: 40.0,
        spot_exponent: 12.0,
        diffuse: [0.8, 0.7, 0.6, 1.0],
        specular: [0.5, 0.5, 0.5, 1.0],
        ..Light::gl_default(1)
    };
    let warn = Light {
        position: [-1.0, 1.0, 0.5, 1.0],
        spot_direction: [0.5, -0.5, -1.0],
        attenuation_clamp: true,
        attenuation: [0.2, 0.3, 0.0],
        warn: Some(Warn {
            exponent: 4.0,
            cone_deg: Some(60.0),
            flaps: [Some([-2.0, 0.3]), None, None],
        }),
        diffuse: [0.4, 0.9, 0.3, 1.0],
        specular: [1.0; 4],
        ..Light::gl_default(1)
    };
    let directional = Light {
        position: [0.3, 0.4, 0.8, 0.0],
        ..Light::gl_default(0)
    };
    let model = |local_viewer, two_side, separate, phong| LightModel {
        local_viewer,
        two_side,
        color_control: if separate {
            ColorControl::SeparateSpecular
        } else {
            ColorControl::Single
        },
        specular_model: if phong {
            SpecularModel::Phong
        } else {
            SpecularModel::Blinn
        },
        ..LightModel::default()
    };
    let fog = |mode, coord| Fog {
        mode,
        coord,
        start: 1.0,
        end: 6.0,
        density: 0.3,
        color: [0.5, 0.6, 0.7, 1.0],
        ..Fog::default()
    };
    vec![
        LightingParams {
            lights: vec![directional],
            ..Default::default()
        },
        LightingParams {
            lights: vec![point, spot],
            light_model: model(true, false, false, false),
            fog: Some(fog(FogMode::Linear, FogCoord::EyeDistance)),
            ..Default::default()
        },
        LightingParams {
            lights: vec![warn, directional],
            light_model: model(false, true, true, true),
            fog: Some(fog(FogMode::Exp2, FogCoord::EyeZ)),
            ..Default::default()
        },
        LightingParams {
            lights: vec![point, spot, warn, directional],
            light_model: model(true, true, false, false),
            fog: Some(fog(FogMode::DepthCue, FogCoord::EyeZ)),
            ..Default::default()
        },
    ]
}

fn points() -> Vec<SurfacePoint> {
    let mut v = Vec::new();
    for i in 0..40 {
        let t = i as f32 * 0.37;
        let p = [t.sin() * 1.5, (t * 0.7).cos() - 0.2, -2.0 - (t * 1.3).sin()];
        let n = [(t * 2.1).cos(), (t * 1.7).sin(), 0.8 + 0.2 * t.cos()];
        let mut s = surface(p, n, [0.0, 1.0, 10.0, 128.0][i % 4]);
        if i % 5 == 0 {
            s.facing = Facing::Back;
        }
        v.push(s);
    }
    v
}

#[test]
fn the_mirror_computes_the_lighting_equation() {
    // The nearest device is float32 arithmetic: within float32 rounding of
    // the float64 reference on every feature the model mirrors.
    for (k, params) in scenes().iter().enumerate() {
        let u = uniforms(params).unwrap();
        for (i, p) in points().iter().enumerate() {
            let got = shade(&mut Device::nearest(), p, &u, ShaderMath::Exact);
            let want = reference::shade(p, params);
            for c in 0..4 {
                let e = (f64::from(got[c]) - want[c]).abs();
                assert!(
                    e < 2e-6,
                    "scene {k}, point {i}, channel {c}: {} vs {}",
                    got[c],
                    want[c]
                );
            }
        }
    }
}

#[test]
fn the_envelope_holds_the_model_and_nothing_far_from_it() {
    let mut lit = 0;
    for params in &scenes() {
        let u = uniforms(params).unwrap();
        for p in &points() {
            let nearest = shade(&mut Device::nearest(), p, &u, ShaderMath::Exact);
            let e = Envelope::around(p, &u, ShaderMath::Exact);
            assert_eq!(e.ratio(&nearest), 0.0);
            // Other devices of the model (seeds the envelope does not use)
            // lie within it.
            for k in 0..8 {
                let v = shade(
                    &mut Device::random(100 + k, k % 2 == 0),
                    p,
                    &u,
                    ShaderMath::Exact,
                );
                let r = e.ratio(&v);
                assert!(r <= 1.0, "device {k}: {r}");
            }
            let mut nan = nearest;
            nan[1] = f32::NAN;
            assert_eq!(e.ratio(&nan), f64::INFINITY);
            // A color 1e-5 off (a different formula) is far outside.
            if nearest[0] > 0.1 && nearest[0] < 0.9 {
                let mut off = nearest;
                off[0] += 1e-5;
                assert!(e.ratio(&off) > 1.0);
                lit += 1;
            }
        }
    }
    assert!(lit > 10, "only {lit} points tried off the model");
}

#[test]
fn the_search_finds_what_the_usual_pow_loses_near_1() {
    // n·h just below 1 at shininess 128: exp2(e log2 x) takes log2 of a
    // number near 1, which Vulkan allows an absolute 2^-21, so 128 2^-21 ln 2
    // (4e-5) of relative error in the power. The exact path's series keeps
    // the same pixels within 1e-5 on any device.
    let light = Light {
        position: [0.0, 0.0, 1.0, 0.0],
        ..Light::gl_default(0)
    };
    let params = LightingParams {
        lights: vec![light],
        ..Default::default()
    };
    let u = uniforms(&params).unwrap();
    let mut pixels = Vec::new();
    for a in [1e-3f64, 3e-3, 1e-2, 3e-2] {
        let mut p = surface(
            [0.0, 0.0, -2.0],
            [a.sin() as f32, 0.0, a.cos() as f32],
            128.0,
        );
        p.material.specular = [1.0; 4];
        p.material.diffuse = [0.0, 0.0, 0.0, 1.0];
        p.material.ambient = [0.0, 0.0, 0.0, 1.0];
        p.material.emission = [0.0, 0.0, 0.0, 1.0];
        p.texel = [1.0; 4];
        pixels.push((p, reference::shade(&p, &params)));
    }
    let worst = |math| worst_over(&pixels, &u, math, &Search::default(), 4).max_abs;
    let (exact, exp2) = (worst(ShaderMath::Exact), worst(ShaderMath::Exp2));
    println!("shininess 128 near n.h = 1: worst {exact:.3e} (exact path), {exp2:.3e} (exp2 path)");
    assert!(exp2 > 1e-5, "exp2 path: worst {exp2:.3e}");
    assert!(MARGIN * exact < 1e-5, "exact path: worst {exact:.3e}");
}

#[test]
fn the_search_finds_more_than_rounding_to_nearest() {
    // On ordinary lit pixels some conformant device is worse than float32
    // rounding to nearest: the search must find it.
    let params = &scenes()[1];
    let u = uniforms(params).unwrap();
    for p in points().iter().take(6) {
        let want = reference::shade(p, params);
        let w = worst_case(
            &|d| shade(d, p, &u, ShaderMath::Exact),
            &want,
            &Search::default(),
        );
        assert!(
            w.max_abs > 1.5 * w.nearest_abs,
            "found {:.3e}, nearest {:.3e}",
            w.max_abs,
            w.nearest_abs
        );
        assert!(w.choices > 100, "{} choices", w.choices);
        assert!(w.evaluations > 2 * w.choices);
        assert!(!w.undefined);
    }
}

/// The default search's worst case at `p` lit by `light` alone (exact
/// math), against the float64 reference.
fn worst_under(p: &SurfacePoint, light: Light) -> Worst {
    let params = LightingParams {
        lights: vec![light],
        ..Default::default()
    };
    let u = uniforms(&params).unwrap();
    let want = reference::shade(p, &params);
    worst_case(
        &|d| shade(d, p, &u, ShaderMath::Exact),
        &want,
        &Search::default(),
    )
}

#[test]
fn undefined_results_count_only_where_they_reach_the_output() {
    // A light exactly at the point with k0 = 0: the attenuation's
    // denominator is 0, clamped before its reciprocal, and the normalization
    // of the zero vector computes inversesqrt(0), whose result the select
    // discards: bounded.
    let p = surface([0.5, 0.25, -2.0], [0.0, 0.0, 1.0], 10.0);
    let light = Light {
        position: [0.5, 0.25, -2.0, 1.0],
        attenuation: [0.0, 1.0, 0.0],
        ..Light::gl_default(0)
    };
    let w = worst_under(&p, light);
    assert!(!w.undefined && w.max_abs < 1e-5, "{w:?}");
    // Colors whose product leaves float32's range: the saturated output
    // rests on an infinity a device may assume away.
    let mut hot = p;
    hot.material.diffuse = [1e30, 0.5, 0.5, 1.0];
    let light = Light {
        diffuse: [1e30, 1.0, 1.0, 1.0],
        ..Light::gl_default(0)
    };
    let w = worst_under(&hot, light);
    assert!(w.undefined && w.max_abs.is_infinite(), "{w:?}");
}

/// The float64 sRGB transfer function of a clamped channel.
fn srgb64(c: f32) -> f64 {
    let c = f64::from(c.clamp(0.0, 1.0));
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[test]
fn the_srgb_encode_stays_within_a_fraction_of_a_code() {
    // Every 2^-16 of [0, 1], and the floats around the branch threshold.
    let mut values: Vec<f32> = (0..=65536).map(|k| k as f32 / 65536.0).collect();
    let mut t = 0.0031308f32;
    for _ in 0..64 {
        values.push(t);
        t = t.next_down();
    }
    let mut worst = [0f64; 2];
    for (w, controls) in worst
        .iter_mut()
        .zip([FloatControls::NONE, FloatControls::ALL])
    {
        let search = Search::default().with_controls(controls);
        for &l in &values {
            let want = srgb64(l);
            let found = worst_case(
                &|d| [srgb_encode(d, l), 0.0, 0.0, 0.0],
                &[want, 0.0, 0.0, 0.0],
                &search,
            );
            assert!(
                !found.undefined,
                "{l}: an undefined result reaches the encode"
            );
            *w = w.max(found.max_abs * 255.0);
        }
    }
    eprintln!(
        "sRGB encode: at most {:.4} (without float controls) and {:.4} (with) of an 8-bit code before the conversion",
        worst[0], worst[1]
    );
    // Within half a code, the conversion to 8 bits (which may round to
    // either neighbour) lands within one code of the float64 value's
    // nearest.
    assert!(worst[0].max(worst[1]) < 0.5, "{worst:?}");
}
