//! The catalogue. Synthetic cases put exactly the inputs under test into a
//! G-buffer (eye space, float32 values chosen so the interesting quantity is
//! exact where it must be: `n·h = 1`, a point on the cone's axis or plane,
//! `n·l = 0`); scene cases render real geometry.
use glam::DVec3;

use super::geometry::plane_and_sphere;
use super::{Case, Group, Input};
use deferlight::lighting::{
    ColorControl, Facing, Fog, FogCoord, FogMode, Light, LightModel, LightingParams, Material,
    SurfacePoint,
};

const BOUND: f64 = 1e-5;
/// Any value in [0, 1]: the case checks only that no pixel is NaN or infinite.
pub const FINITE_ONLY: f64 = 1.0;

fn material(shininess: f32) -> Material {
    Material {
        ambient: [0.1, 0.1, 0.1, 1.0],
        diffuse: [0.2, 0.25, 0.3, 1.0],
        specular: [0.6, 0.55, 0.5, 1.0],
        emission: [0.0, 0.0, 0.0, 1.0],
        shininess,
    }
}

fn point(position: [f32; 3], normal: [f32; 3], m: Material) -> SurfacePoint {
    SurfacePoint {
        position,
        normal,
        facing: Facing::Front,
        material: m,
        texel: [1.0; 4],
    }
}

fn white(position: [f32; 4]) -> Light {
    Light {
        position,
        ..Light::gl_default(0)
    }
}

fn params(lights: Vec<Light>) -> LightingParams {
    LightingParams {
        lights,
        ..Default::default()
    }
}

fn unit(v: [f64; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| (c / l) as f32)
}

fn group(lights: Vec<Light>, points: Vec<SurfacePoint>) -> Group {
    Group {
        params: params(lights),
        points,
    }
}

/// Angles (radians) of the normal from the half vector: exactly 0 (`n·h = 1`
/// exactly), tiny offsets (`n·h` just below 1), up to grazing.
const ANGLES: [f64; 15] = [
    0.0,
    1e-7,
    1e-6,
    1e-5,
    1e-4,
    1e-3,
    1e-2,
    0.1,
    0.5,
    1.0,
    1.5,
    1.56,
    // Grazing: 1e-4, 1e-6 and 1e-7 rad short of 90 degrees.
    std::f64::consts::FRAC_PI_2 - 1e-4,
    std::f64::consts::FRAC_PI_2 - 1e-6,
    std::f64::consts::FRAC_PI_2 - 1e-7,
];

/// `n·h` from exactly 1 down to grazing. Group 1: light and viewer along +Z,
/// so `h = (0,0,1)` exactly and the normal turns away. Group 2: a tilted light,
/// where `h` is not axis-aligned and float32 rounding puts `n·h` just below 1.
fn shininess(s: f32) -> Input {
    let around = |h: [f64; 3], axis: [f64; 3]| -> Vec<SurfacePoint> {
        ANGLES
            .iter()
            .map(|a| {
                let n = [0, 1, 2].map(|k| h[k] * a.cos() + axis[k] * a.sin());
                point([0.25, -0.5, -3.0], unit(n), material(s))
            })
            .collect()
    };
    let tilted = unit([0.6, 0.3, 0.8]).map(f64::from);
    let h = {
        let sum = [tilted[0], tilted[1], tilted[2] + 1.0];
        unit(sum).map(f64::from)
    };
    let axis = unit([h[2], 0.0, -h[0]]).map(f64::from);
    Input::Points(vec![
        group(
            vec![white([0.0, 0.0, 1.0, 0.0])],
            around([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ),
        group(
            vec![white([
                tilted[0] as f32,
                tilted[1] as f32,
                tilted[2] as f32,
                0.0,
            ])],
            around(h, axis),
        ),
    ])
}

/// A spot light at the origin pointing down -Z; points on the plane z = -2 at
/// given angles from the axis (computed in f64, rounded once).
fn spot_points(angles: &[f64], m: Material) -> Vec<SurfacePoint> {
    angles
        .iter()
        .map(|a| point([(2.0 * a.tan()) as f32, 0.0, -2.0], [0.0, 0.0, 1.0], m))
        .collect()
}

/// Spot exponent `e` with cutoffs 0, 30, 90 and 180: points exactly on the
/// axis (cutoff 0: exactly at the cutoff), exactly on the light's plane
/// (cutoff 90: at the cutoff), and 1e-5 and 1e-3 rad inside and outside the
/// cone (beyond float32 rounding of the cone test, about 1e-7 rad).
fn spot(e: f32) -> Input {
    let m = material(10.0);
    let spot = |cutoff: f32| Light {
        position: [0.0, 0.0, 0.0, 1.0],
        spot_direction: [0.0, 0.0, -1.0],
        spot_exponent: e,
        spot_cutoff: cutoff,
        ..Light::gl_default(0)
    };
    let near = |c: f64| vec![c - 1e-3, c - 1e-5, c + 1e-5, c + 1e-3];
    let c30 = 30f64.to_radians();
    let mut at_0 = spot_points(&[0.0, 1e-5, 1e-3, 0.1], m);
    // Cutoff 90: points on the light's plane z = 0 (dot exactly 0) and just in front / behind.
    let on_plane: Vec<SurfacePoint> = [0.0f32, 1e-4, -1e-4, 0.5, -0.5]
        .iter()
        .map(|z| point([2.0, 0.0, *z], [-1.0, 0.0, 0.0], m))
        .collect();
    at_0.extend(spot_points(&[0.2, 0.4], m));
    Input::Points(vec![
        group(vec![spot(0.0)], at_0),
        group(
            vec![spot(30.0)],
            spot_points(&[&[0.0, 0.2][..], &near(c30)].concat(), m),
        ),
        group(vec![spot(90.0)], on_plane),
        group(vec![spot(180.0)], spot_points(&[0.0, 0.5, 1.0, 1.5], m)),
    ])
}

/// `n·l` exactly 0 and a hair either side; shininess 0, so the specular term
/// is exactly the switch `f` (1 when `n·l > 0`, else 0).
fn horizon() -> Input {
    let m = material(0.0);
    let p = point([0.0, 0.0, -2.0], [0.0, 0.0, 1.0], m);
    let light = |z: f32| white([1.0, 0.0, z, 0.0]);
    let zs = [0.0f32, 1e-7, -1e-7, 1e-6, -1e-6, 1e-3, -1e-3, -0.0];
    Input::Points(zs.iter().map(|&z| group(vec![light(z)], vec![p])).collect())
}

/// A positional light exactly at the surface point (`d = 0`: `VP = 0`) and
/// 1e-6 from it, along and across the normal, with `k0` 1 and 0 (capped).
fn light_at_point() -> Input {
    let m = material(20.0);
    let p = [0.375f32, -0.25, -2.0];
    let mut groups = Vec::new();
    for k in [
        [1.0f32, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.5, 0.5, 0.5],
    ] {
        for off in [
            [0.0f32, 0.0, 0.0],
            [0.0, 0.0, 1e-6],
            [1e-6, 0.0, 0.0],
            [0.0, 1e-6, 1e-6],
        ] {
            let light = Light {
                position: [p[0] + off[0], p[1] + off[1], p[2] + off[2], 1.0],
                attenuation: k,
                ambient: [0.2, 0.2, 0.2, 1.0],
                ..Light::gl_default(0)
            };
            groups.push(group(vec![light], vec![point(p, [0.0, 0.0, 1.0], m)]));
        }
    }
    Input::Points(groups)
}

/// A local viewer exactly at the surface point (`P = 0`, so `VE = 0`).
fn viewer_at_point() -> Input {
    let lights = vec![
        white([0.3, 0.4, 0.87, 0.0]),
        Light {
            position: [1.0, 1.0, 1.0, 1.0],
            ..Light::gl_default(0)
        },
    ];
    let normals = [[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, -0.6, 0.8]];
    let points = normals
        .iter()
        .map(|n| point([0.0, 0.0, 0.0], *n, material(30.0)))
        .collect();
    let mut params = params(lights);
    params.light_model.local_viewer = true;
    Input::Points(vec![Group { params, points }])
}

/// `VP + VE = 0`: the light exactly opposite the viewer direction (infinite
/// viewer with a light along -Z; local viewer with a light straight behind
/// the point), on surfaces facing the light, shininess 0 and 10.
fn half_vector_zero() -> Input {
    let mut groups = Vec::new();
    for s in [0.0f32, 10.0] {
        let p = point([0.0, 0.0, -2.0], [0.0, 0.0, -1.0], material(s));
        groups.push(group(vec![white([0.0, 0.0, -1.0, 0.0])], vec![p]));
        let mut local = params(vec![Light {
            position: [0.0, 0.0, -5.0, 1.0],
            ..Light::gl_default(0)
        }]);
        local.light_model.local_viewer = true;
        groups.push(Group {
            params: local,
            points: vec![p],
        });
    }
    Input::Points(groups)
}

/// Attenuation coefficients from 1e-8 to 1e8 (each of k0, k1, k2 in
/// {0, 1e-8, 1, 1e8}, not all 0) at distances 1e-6 … 1e6 along the normal.
fn attenuation() -> Input {
    let p = [0.25f32, -0.125, -3.0];
    let values = [0.0f32, 1e-8, 1.0, 1e8];
    let mut groups = Vec::new();
    for d in [1e-6f32, 1e-3, 1.0, 1e3, 1e6] {
        for k in (1..64).map(|i| [values[i / 16], values[(i / 4) % 4], values[i % 4]]) {
            let light = Light {
                position: [p[0], p[1], p[2] + d, 1.0],
                attenuation: k,
                ambient: [0.1, 0.1, 0.1, 1.0],
                diffuse: [0.5, 0.5, 0.5, 1.0],
                ..Light::gl_default(0)
            };
            groups.push(group(
                vec![light],
                vec![point(p, [0.0, 0.0, 1.0], material(5.0))],
            ));
        }
    }
    Input::Points(groups)
}

/// Fog density 0 and 1e4, and linear fog whose end is just above its start.
fn fog() -> Input {
    let points: Vec<SurfacePoint> = [
        0.5f32,
        0.999_999,
        1.0,
        1.000_000_5,
        1.000_001,
        1.5,
        2.0,
        10.0,
        1e4,
    ]
    .iter()
    .map(|z| point([0.1, 0.2, -z], [0.0, 0.0, 1.0], material(10.0)))
    .collect();
    let with = |fog: Fog| Group {
        params: LightingParams {
            fog: Some(fog),
            ..params(vec![white([0.0, 0.0, 1.0, 0.0])])
        },
        points: points.clone(),
    };
    let color = [0.5, 0.6, 0.7, 1.0];
    Input::Points(vec![
        with(Fog {
            mode: FogMode::Exp,
            density: 0.0,
            color,
            ..Fog::default()
        }),
        with(Fog {
            mode: FogMode::Exp2,
            density: 0.0,
            color,
            ..Fog::default()
        }),
        with(Fog {
            mode: FogMode::Exp,
            density: 1e4,
            color,
            ..Fog::default()
        }),
        with(Fog {
            mode: FogMode::Exp2,
            density: 1e4,
            color,
            coord: FogCoord::EyeDistance,
            ..Fog::default()
        }),
        with(Fog {
            mode: FogMode::Linear,
            start: 1.0,
            end: 1.000_001,
            color,
            ..Fog::default()
        }),
    ])
}

/// Subnormal float32 inputs: colors, positions, normal components, light
/// colors and a normal made only of subnormals (which counts as zero).
fn subnormal() -> Input {
    let tiny = 1e-40f32;
    let m = Material {
        ambient: [tiny, 0.2, tiny, 1.0],
        specular: [tiny, tiny, 0.5, 1.0],
        ..material(16.0)
    };
    let points = vec![
        point([tiny, -tiny, -2.0], [0.0, 0.0, 1.0], m),
        point([0.1, 0.2, -2.0], [tiny, 0.0, 1.0], m),
        point([0.1, 0.2, -2.0], [tiny, tiny, tiny], m),
        point([0.1, 0.2, -2.0], [tiny, 0.0, 0.0], material(16.0)),
    ];
    let light = Light {
        diffuse: [tiny, 0.7, 0.7, 1.0],
        position: [tiny, 0.0, 1.0, 0.0],
        ..Light::gl_default(0)
    };
    let positional = Light {
        position: [0.1, 0.2, -2.0 + tiny, 1.0],
        ..Light::gl_default(1)
    };
    Input::Points(vec![group(vec![light, positional], points)])
}

fn bright(c: f32) -> Light {
    Light {
        diffuse: [c; 4],
        specular: [c; 4],
        ambient: [c; 4],
        position: [0.2, 0.3, 0.9, 0.0],
        ..Light::gl_default(0)
    }
}

fn colored(c: f32) -> SurfacePoint {
    let m = Material {
        ambient: [c, 0.1, 0.0, 1.0],
        diffuse: [c, 0.2, 0.0, 1.0],
        specular: [c, c, 0.0, 1.0],
        emission: [0.0; 4],
        shininess: 8.0,
    };
    point([0.0, 0.0, -2.0], [0.0, 0.0, 1.0], m)
}

/// Colors far above 1 (2 to 1e30, products up to float32 overflow) that must
/// saturate to exactly 1, and moderate dark lights (-2, -10) beside bright ones.
fn saturation() -> Input {
    let mut groups = Vec::new();
    for c in [2.0f32, 10.0, 1e3, 1e20, 1e30] {
        groups.push(group(vec![bright(c)], vec![colored(1.0), colored(c)]));
    }
    for c in [2.0f32, 10.0] {
        groups.push(group(
            vec![bright(c), bright(-c)],
            vec![colored(1.0), colored(c)],
        ));
    }
    Input::Points(groups)
}

/// A bright and a dark light of magnitude 1e3 to 1e30 on the same pixel, with
/// separate specular too. Their float32 products (up to 1e60, saturated at
/// 1e37) cancel, and the small terms beside them are lost to rounding: float32
/// cannot resolve a sum whose terms exceed 2^24 times the result (float64
/// accumulation would). What the case checks is that every pixel stays finite:
/// no inf - inf = NaN.
fn overflow() -> Input {
    let mut groups = Vec::new();
    for c in [1e3f32, 1e20, 1e30] {
        groups.push(group(
            vec![bright(c), bright(-c)],
            vec![colored(1.0), colored(c), colored(-c)],
        ));
        let mut sep = params(vec![bright(c), bright(-c)]);
        sep.light_model.color_control = ColorControl::SeparateSpecular;
        groups.push(Group {
            params: sep,
            points: vec![colored(c), colored(-c)],
        });
    }
    Input::Points(groups)
}

/// All eight lights on one pixel at full intensity (white, unattenuated).
fn eight_lights() -> Input {
    let lights = (0..8)
        .map(|i| {
            let a = i as f64 * 0.7;
            Light {
                ambient: [1.0; 4],
                position: [
                    (0.3 * a.cos()) as f32,
                    (0.3 * a.sin()) as f32,
                    1.0,
                    if i % 2 == 0 { 0.0 } else { 1.0 },
                ],
                spot_cutoff: if i == 7 { 60.0 } else { 180.0 },
                spot_direction: [0.0, 0.0, -1.0],
                ..Light::gl_default(0)
            }
        })
        .collect();
    let points = vec![
        point(
            [0.0, 0.0, -2.0],
            [0.0, 0.0, 1.0],
            Material {
                diffuse: [1.0; 4],
                specular: [1.0; 4],
                ambient: [1.0; 4],
                ..material(1.0)
            },
        ),
        point([0.1, 0.0, -2.0], [0.0, 0.0, 1.0], material(50.0)),
    ];
    let mut p = params(lights);
    p.light_model = LightModel {
        ambient: [1.0; 4],
        ..Default::default()
    };
    Input::Points(vec![Group { params: p, points }])
}

fn translated(offset: f64) -> Input {
    let scene = plane_and_sphere(
        DVec3::new(offset, 0.5 * offset, -0.25 * offset),
        1.0,
        |_, n| n,
    );
    let twin = plane_and_sphere(DVec3::ZERO, 1.0, |_, n| n);
    Input::Scene {
        scene: Box::new(scene),
        twin: Some(Box::new(twin)),
    }
}

fn scaled(scale: f64) -> Input {
    let scene = plane_and_sphere(DVec3::ZERO, scale, |_, n| n);
    let twin = plane_and_sphere(DVec3::ZERO, 1.0, |_, n| n);
    Input::Scene {
        scene: Box::new(scene),
        twin: Some(Box::new(twin)),
    }
}

/// Sphere normals that are zero at some vertices, scaled by 1e3 at some and
/// by 1e-3 at others (the lighting pass renormalizes; zero gives no diffuse
/// and no specular).
fn degenerate_normals() -> Input {
    let scene = plane_and_sphere(DVec3::ZERO, 1.0, |i, n| match i % 5 {
        0 => [0.0; 3],
        1 => n.map(|c| c * 1e3),
        2 => n.map(|c| c * 1e-3),
        _ => n,
    });
    Input::Scene {
        scene: Box::new(scene),
        twin: None,
    }
}

/// The whole catalogue, in report order.
pub fn catalogue() -> Vec<Case> {
    macro_rules! case {
        ($name:literal, $bound:expr, $input:expr, $what:literal) => {
            Case {
                name: $name,
                description: $what,
                bound: $bound,
                input: $input,
            }
        };
    }
    vec![
        case!("shininess_0", BOUND, || shininess(0.0), "shininess 0: n·h from exactly 1 to grazing (0^0 = 1)"),
        case!("shininess_1", BOUND, || shininess(1.0), "shininess 1: n·h from exactly 1 to grazing"),
        case!("shininess_128", BOUND, || shininess(128.0), "shininess 128: n·h exactly 1, just below 1, grazing"),
        case!("shininess_200", BOUND, || shininess(200.0), "shininess 200 (the notes' value, above GL's 128)"),
        case!("spot_exponent_0", BOUND, || spot(0.0), "spot exponent 0, cutoffs 0/30/90/180: at, 1e-5 and 1e-3 rad inside and outside"),
        case!("spot_exponent_128", BOUND, || spot(128.0), "spot exponent 128, cutoffs 0/30/90/180: at, inside, outside"),
        case!("n_dot_l_switch", BOUND, horizon, "n·l exactly 0, ±1e-7, ±1e-6, ±1e-3, -0: specular switches off exactly"),
        case!("light_at_point", BOUND, light_at_point, "light exactly at the surface point and 1e-6 from it, k0 = 1 and 0"),
        case!("viewer_at_point", BOUND, viewer_at_point, "local viewer exactly at the surface point (VE = 0)"),
        case!("half_vector_zero", BOUND, half_vector_zero, "VP + VE = 0: light exactly opposite the viewer direction"),
        case!("attenuation_extremes", BOUND, attenuation, "k0, k1, k2 in {0, 1e-8, 1, 1e8}, distances 1e-6 to 1e6"),
        case!("fog_extremes", BOUND, fog, "fog density 0 and 1e4, linear fog with end 1e-6 above start"),
        case!("subnormal_inputs", BOUND, subnormal, "subnormal colors, positions, normals and light colors"),
        case!("saturating_colors", BOUND, saturation, "colors 2 to 1e30 that saturate; dark lights -2 and -10"),
        case!(
            "opposing_huge_colors",
            FINITE_ONLY,
            overflow,
            "bright and dark lights of 1e3 to 1e30 cancelling: must stay finite (float32 cannot resolve the sum)"
        ),
        case!("eight_lights", BOUND, eight_lights, "all eight lights on one pixel at full intensity"),
        case!("translated_1e3", BOUND, || translated(1e3), "scene and camera 1e3 from the origin vs the same at the origin"),
        case!("translated_1e5", BOUND, || translated(1e5), "scene and camera 1e5 from the origin"),
        case!("translated_1e7", BOUND, || translated(1e7), "scene and camera 1e7 from the origin"),
        case!("scale_1e-4", BOUND, || scaled(1e-4), "scene scaled by 1e-4 (attenuation rescaled) vs scale 1"),
        case!("scale_1e4", BOUND, || scaled(1e4), "scene scaled by 1e4 (attenuation rescaled) vs scale 1"),
        case!("degenerate_normals", BOUND, degenerate_normals, "mesh normals of length 0, 1e3 and 1e-3"),
    ]
}
