//! The lecture notes' models (`LIGHTING.md`, "Extensions"): Warn lights with
//! cones and flaps, clamped attenuation, reflection-vector Phong and depth
//! cueing — in the float64 reference, on the GPU against it (boundaries
//! included), a Warn light with a cone and no flaps against the GL spot light
//! it equals, and the scene-file errors.
use deferlight_test_support as common;

use std::path::Path;

use common::with_gpu;
use deferlight::lighting::{
    Facing, Fog, FogCoord, FogMode, Light, LightModel, LightingParams, Material, SpecularModel,
    SurfacePoint, Warn,
};
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{GBufferData, PipelineKind, RenderOptions, Renderer};
use deferlight::scene;
use deferlight_verify::reference::{self, shade};
use deferlight_verify::shade_gbuffer;

fn point(position: [f32; 3], normal: [f32; 3]) -> SurfacePoint {
    SurfacePoint {
        position,
        normal,
        facing: Facing::Front,
        material: Material {
            ambient: [0.1, 0.1, 0.1, 1.0],
            diffuse: [0.8, 0.6, 0.4, 1.0],
            specular: [0.5, 0.5, 0.5, 1.0],
            emission: [0.0; 4],
            shininess: 20.0,
        },
        texel: [1.0; 4],
    }
}

/// A Warn light at (0, 2, -3) pointing down, with the given cone, exponent and flaps.
fn warn_light(cone_deg: Option<f32>, exponent: f32, flaps: [Option<[f32; 2]>; 3]) -> Light {
    Light {
        position: [0.0, 2.0, -3.0, 1.0],
        spot_direction: [0.0, -1.0, 0.0],
        diffuse: [1.0, 1.0, 1.0, 1.0],
        specular: [1.0, 1.0, 1.0, 1.0],
        warn: Some(Warn {
            exponent,
            cone_deg,
            flaps,
        }),
        ..Light::gl_default(0)
    }
}

fn params(lights: Vec<Light>) -> LightingParams {
    LightingParams {
        lights,
        light_model: LightModel {
            ambient: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        },
        ..Default::default()
    }
}

/// A point on the floor y = 0 at angle `deg` from the Warn light's axis.
fn floor_at_angle(deg: f64) -> SurfacePoint {
    let x = 2.0 * deg.to_radians().tan();
    point([x as f32, 0.0, -3.0], [0.0, 1.0, 0.0])
}

#[test]
fn reference_warn_cone_flaps_and_exponent() {
    let l = warn_light(Some(30.0), 0.0, [None; 3]);
    let p = params(vec![l]);
    // p = 0: inside the cone the factor is 1, as with no direction at all.
    let inside = shade(&floor_at_angle(29.9), &p);
    let outside = shade(&floor_at_angle(30.1), &p);
    assert!(inside[0] > 0.05, "{inside:?}");
    assert_eq!(outside[..3], [0.0, 0.0, 0.0]);
    // Exponent: the factor is cos^p of the angle.
    let lp = warn_light(None, 3.0, [None; 3]);
    let a = 40f64.to_radians();
    let vp = [-(a.sin()), a.cos(), 0.0];
    assert!((reference::spot(&lp, vp) - a.cos().powi(3)).abs() < 1e-12);
    // Flaps: boundary included, outside dark.
    let lf = warn_light(None, 0.0, [Some([-1.0, 0.5]), None, None]);
    let pf = params(vec![lf]);
    assert!(shade(&point([0.5, 0.0, -3.0], [0.0, 1.0, 0.0]), &pf)[0] > 0.0);
    assert_eq!(
        shade(&point([0.5000001, 0.0, -3.0], [0.0, 1.0, 0.0]), &pf)[..3],
        [0.0; 3]
    );
    assert!(shade(&point([-1.0, 0.0, -3.0], [0.0, 1.0, 0.0]), &pf)[0] > 0.0);
}

#[test]
fn reference_clamped_attenuation_phong_and_depth_cue() {
    let near = point([0.0, 0.0, -3.0], [0.0, 1.0, 0.0]);
    let mut l = Light {
        position: [0.0, 0.5, -3.0, 1.0],
        attenuation: [0.0, 0.0, 1.0],
        diffuse: [0.2, 0.2, 0.2, 1.0],
        specular: [0.0; 4],
        ..Light::gl_default(0)
    };
    // 1/d² = 4 at d = 0.5; clamped: 1.
    assert_eq!(reference::attenuation(&l, Some(0.5)), 4.0);
    l.attenuation_clamp = true;
    assert_eq!(reference::attenuation(&l, Some(0.5)), 1.0);
    assert_eq!(reference::attenuation(&l, Some(2.0)), 0.25);
    let c = shade(&near, &params(vec![l]));
    assert!((c[0] - 0.8 * 0.2).abs() < 1e-7, "{c:?}");
    // Phong: (R·VE)^n with R the mirrored light direction.
    let light = Light {
        position: [0.0, 1.0, 1.0, 0.0],
        ambient: [0.0; 4],
        diffuse: [0.0; 4],
        ..Light::gl_default(0)
    };
    let mut p = params(vec![light]);
    p.light_model.specular_model = SpecularModel::Phong;
    let n = [0.0f32, 0.6, 0.8];
    let s = shade(&point([0.0, 0.0, -3.0], n), &p);
    let vp = [0.0, 1.0 / 2f64.sqrt(), 1.0 / 2f64.sqrt()];
    let ndl = 0.6 * vp[1] + 0.8 * vp[2];
    let r = [0.0, 2.0 * ndl * 0.6 - vp[1], 2.0 * ndl * 0.8 - vp[2]];
    let want = 0.5 * r[2].powf(20.0);
    // The float32 normal (0.6, 0.8) is not exact: a relative 1e-6.
    assert!((s[0] - want).abs() < 1e-6 * want, "{} vs {want}", s[0]);
    p.light_model.specular_model = SpecularModel::Blinn;
    assert!((shade(&point([0.0, 0.0, -3.0], n), &p)[0] - want).abs() > 1e-3);
    // Depth cue with s_f = 1, s_b = 0 is linear fog from z_f to z_b.
    let lit = params(vec![Light::gl_default(0)]);
    for z in [1.0f32, 2.5, 4.0, 7.0, 12.0] {
        let q = point([0.0, 0.0, -z], [0.0, 0.0, 1.0]);
        let mut cue = lit.clone();
        cue.fog = Some(Fog {
            mode: FogMode::DepthCue,
            start: 2.0,
            end: 8.0,
            front_scale: 1.0,
            back_scale: 0.0,
            color: [0.2, 0.3, 0.4, 1.0],
            ..Fog::default()
        });
        let mut linear = cue.clone();
        linear.fog.as_mut().unwrap().mode = FogMode::Linear;
        let (a, b) = (shade(&q, &cue), shade(&q, &linear));
        assert!(
            (0..4).all(|c| (a[c] - b[c]).abs() < 1e-12),
            "z {z}: {a:?} vs {b:?}"
        );
    }
    // Scales in between: s0 runs from s_f at z_f to s_b at z_b, clamped outside.
    let f = Fog {
        mode: FogMode::DepthCue,
        start: 2.0,
        end: 8.0,
        front_scale: 0.9,
        back_scale: 0.3,
        coord: FogCoord::EyeZ,
        ..Fog::default()
    };
    let (sf, sb) = (f64::from(0.9f32), f64::from(0.3f32));
    assert!((reference::fog_factor(&f, [0.0, 0.0, -5.0]) - (sf + sb) / 2.0).abs() < 1e-12);
    assert_eq!(reference::fog_factor(&f, [0.0, 0.0, -1.0]), sf);
    assert_eq!(reference::fog_factor(&f, [0.0, 0.0, -20.0]), sb);
}

/// GPU (host G-buffer, every feature decided at run time) against the
/// reference on points at the models' boundaries.
#[test]
fn gpu_matches_the_reference_at_the_boundaries() {
    with_gpu("lecture_models_boundaries", |ctx| {
        let mut points = Vec::new();
        for deg in [0.0, 10.0, 24.999, 25.001, 29.0, 40.0] {
            points.push(Some(floor_at_angle(deg)));
        }
        // Exactly on the flap planes x = -0.75 and x = 0.5, and just past them.
        for x in [-0.75f32, -0.7500001, 0.5, 0.50000006, 0.2] {
            points.push(Some(point([x, 0.0, -3.0], [0.0, 1.0, 0.0])));
        }
        let cases: Vec<(&str, LightingParams)> = vec![
            (
                "cone 25, p = 0",
                params(vec![warn_light(Some(25.0), 0.0, [None; 3])]),
            ),
            (
                "cone 25, p = 5",
                params(vec![warn_light(Some(25.0), 5.0, [None; 3])]),
            ),
            (
                "no cone, p = 2",
                params(vec![warn_light(None, 2.0, [None; 3])]),
            ),
            (
                "flaps x [-0.75, 0.5]",
                params(vec![warn_light(
                    None,
                    0.0,
                    [Some([-0.75, 0.5]), None, None],
                )]),
            ),
            ("clamped attenuation", {
                let mut l = warn_light(None, 0.0, [None; 3]);
                l.warn = None;
                l.position = [0.0, 0.3, -3.0, 1.0];
                l.attenuation = [0.0, 0.5, 2.0];
                l.attenuation_clamp = true;
                params(vec![l])
            }),
            ("phong", {
                let mut p = params(vec![Light::gl_default(0)]);
                p.light_model.specular_model = SpecularModel::Phong;
                p.light_model.local_viewer = true;
                p
            }),
            ("depth cue", {
                let mut p = params(vec![Light::gl_default(0)]);
                p.fog = Some(Fog {
                    mode: FogMode::DepthCue,
                    start: 2.0,
                    end: 6.0,
                    front_scale: 0.8,
                    back_scale: 0.1,
                    color: [0.5, 0.2, 0.1, 1.0],
                    coord: FogCoord::EyeDistance,
                    ..Fog::default()
                });
                p
            }),
        ];
        let width = points.len() as u32;
        let g = GBufferData::from_points(width, 1, &points);
        for (name, p) in &cases {
            let gpu = shade_gbuffer(ctx, p, &g).expect("lighting pass");
            let mut worst = 0.0f64;
            for (i, q) in points.iter().enumerate() {
                let r = shade(q.as_ref().unwrap(), p);
                for c in 0..4 {
                    worst = worst.max((gpu[i][c] as f64 - r[c]).abs());
                }
            }
            eprintln!("{name}: max abs {worst:.2e} over {width} boundary points");
            assert!(worst <= 1e-5, "{name}: {worst}");
        }
        // The boundary decisions themselves: 0.001° inside the cone lit, 0.001°
        // outside dark; on a flap plane lit, one float past it dark.
        let cone = shade_gbuffer(ctx, &cases[0].1, &g).expect("pass");
        assert!(
            cone[2][0] > 0.0 && cone[3][0] == 0.0,
            "{:?} {:?}",
            cone[2],
            cone[3]
        );
        let flaps = shade_gbuffer(ctx, &cases[3].1, &g).expect("pass");
        assert!(flaps[6][0] > 0.0 && flaps[7][0] == 0.0 && flaps[8][0] > 0.0 && flaps[9][0] == 0.0);
    });
}

#[test]
fn warn_with_a_cone_and_no_flaps_equals_the_gl_spot_light() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let spot = scene::load(&root.join("assets/tests/spot.json")).expect("scene");
    let mut warn = spot.clone();
    let mut converted = 0;
    for l in &mut warn.lighting.lights {
        if l.spot_cutoff != 180.0 {
            l.warn = Some(Warn {
                exponent: l.spot_exponent,
                cone_deg: Some(l.spot_cutoff),
                flaps: [None; 3],
            });
            l.spot_cutoff = 180.0;
            l.spot_exponent = 0.0;
            converted += 1;
        }
    }
    assert!(converted > 0);
    with_gpu("warn_equals_spot", |ctx| {
        for kind in [PipelineKind::Specialized, PipelineKind::General] {
            let render = |s: &scene::Scene| {
                let mut r = Renderer::with_config(
                    ctx,
                    s,
                    &RendererConfig {
                        pipeline: kind,
                        ..RendererConfig::default()
                    },
                )
                .expect("renderer");
                r.render(RenderOptions::default()).expect("frame").pixels
            };
            let (a, b) = (render(&spot), render(&warn));
            assert!(
                a == b,
                "{kind:?}: the Warn light differs from the GL spot light"
            );
        }
    });
}

#[test]
fn scene_file_errors_name_the_field() {
    let dir = std::env::temp_dir().join(format!("deferlight-lecture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let gltf = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tests/plane_sphere.gltf");
    let light = |body: &str| format!(r#""lights": [{{"position": [0, 2, 0, 1], {body}}}]"#);
    let cases = [
        (light(r#""spot_cutoff": 30, "warn": {"exponent": 2}"#), "lights[0].warn", "spot_cutoff"),
        (light(r#""warn": {"cone_deg": 95}"#), "lights[0].warn.cone_deg", "outside [0, 90]"),
        (light(r#""warn": {"flaps": {"x": [2, 1]}}"#), "lights[0].warn.flaps.x[0]", "above"),
        (light(r#""warn": {"flaps": {"w": [0, 1]}}"#), "lights[0].warn.flaps.w", "unknown field"),
        (light(r#""warn": {"exponent": -1}"#), "lights[0].warn.exponent", "outside"),
        (light(r#""attenuation_clamp": 1"#), "lights[0].attenuation_clamp", "true or false"),
        (r#""specular_model": "cook""#.to_string(), "specular_model", "\"phong\""),
        (
            r#""fog": {"mode": "linear", "start": 1, "end": 2}, "depth_cue": {"front": 1, "back": 5}"#.to_string(),
            "depth_cue",
            "not together with fog",
        ),
        (r#""depth_cue": {"front": 3, "back": 3}"#.to_string(), "depth_cue.back", "division by zero"),
        (r#""depth_cue": {"front": 1, "back": 3, "front_scale": 1.5}"#.to_string(), "depth_cue.front_scale", "outside [0, 1]"),
        (r#""depth_cue": {"back": 3}"#.to_string(), "depth_cue.front", "missing"),
    ];
    for (i, (body, field, words)) in cases.iter().enumerate() {
        let path = dir.join(format!("case{i}.json"));
        let text = format!("{{\"gltf\": {:?}, {body}}}", gltf.display().to_string());
        std::fs::write(&path, text).expect("write");
        let e = scene::load(&path).expect_err("must fail").to_string();
        assert!(e.contains(field) && e.contains(words), "case {i}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_figures_match_the_reference_and_the_general_pipeline() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let small = scene::LoadOverrides {
        width: Some(200),
        height: Some(100),
        ..Default::default()
    };
    with_gpu("lecture_figures", |ctx| {
        for name in ["attenuation_grid", "phong_grid", "warn"] {
            let path = root.join(format!("assets/figures/{name}.json"));
            let s = scene::load_with(&path, &small).expect("figure scene");
            let mut r = Renderer::new(ctx, &s).expect("renderer");
            let f = r
                .render(RenderOptions { read_gbuffer: true })
                .expect("frame");
            let g = f.gbuffer.as_ref().expect("G-buffer");
            let stats = deferlight_verify::compare::error_stats(
                &f.pixels,
                &deferlight_verify::compare::reference_for(&s, g),
                g,
            );
            let mut general = Renderer::with_config(
                ctx,
                &s,
                &RendererConfig {
                    pipeline: PipelineKind::General,
                    ..RendererConfig::default()
                },
            )
            .expect("renderer");
            let gp = general
                .render(RenderOptions::default())
                .expect("frame")
                .pixels;
            eprintln!(
                "{name}: max abs {:.2e} vs float64 over {} lit pixels; specialized == general: {}",
                stats.max_abs,
                stats.covered,
                gp == f.pixels
            );
            assert!(
                stats.max_abs <= 1e-4 && stats.non_finite == 0,
                "{name}: {stats:?}"
            );
            assert!(stats.covered > 1000, "{name}: too few lit pixels");
            assert!(gp == f.pixels, "{name}: specialized differs from general");
        }
    });
}
