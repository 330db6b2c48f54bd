//! CPU tests of the packing in `pack.rs`: flags, codes and float64 values as
//! the shaders expect them.
use super::*;
use crate::lighting::{Fog, Warn};

fn point(x: f32, y: f32, z: f32, w: f32) -> Light {
    Light {
        position: [x, y, z, w],
        ..Light::gl_default(0)
    }
}

fn params(lights: Vec<Light>) -> LightingParams {
    LightingParams {
        lights,
        ..Default::default()
    }
}

#[test]
fn a_directional_light_keeps_its_direction_and_has_no_flags() {
    let l = gpu_light(0, &Light::gl_default(0), f32::INFINITY).unwrap();
    assert_eq!(l.position, [0.0, 0.0, 1.0, 0.0]);
    assert_eq!(l.spot[0], 0.0, "not a spot");
    assert_eq!(l.spot[3], 0.0, "no cone, clamp or flaps");
    assert_eq!(l.spot[2], f32::INFINITY, "the radius is stored in spot.z");
}

#[test]
fn a_positional_light_is_divided_by_w_in_float64() {
    let l = gpu_light(0, &point(2.0, 4.0, 6.0, 2.0), 5.0).unwrap();
    assert_eq!(l.position, [1.0, 2.0, 3.0, 1.0]);
    assert_eq!(l.spot[2], 5.0);
}

#[test]
fn a_position_that_overflows_float32_is_an_invalid_argument() {
    let e = gpu_light(3, &point(1e38, 0.0, 0.0, 1e-30), 1.0).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidArgument { argument, .. } if argument == "lighting.lights[3].position"),
        "{e}"
    );
}

#[test]
fn a_spot_gets_the_cone_flag_and_its_cos_cutoff() {
    let l = Light {
        spot_cutoff: 60.0,
        spot_exponent: 3.0,
        spot_direction: [0.0, 0.0, -2.0],
        ..point(0.0, 0.0, 0.0, 1.0)
    };
    let g = gpu_light(0, &l, f32::INFINITY).unwrap();
    assert_eq!(g.spot[0], 1.0);
    assert_eq!(g.spot[3] as u32, defs::LIGHT_CONE);
    assert_eq!(
        g.spot_direction,
        [0.0, 0.0, -1.0, 60f64.to_radians().cos() as f32]
    );
    assert_eq!(g.spot[1], (60f64.to_radians().sin().powi(2)) as f32);
    assert_eq!(g.attenuation[3], 3.0, "the exponent");
}

#[test]
fn a_ninety_degree_cone_has_a_cosine_of_exactly_zero() {
    let l = Light {
        spot_cutoff: 90.0,
        ..point(0.0, 0.0, 0.0, 1.0)
    };
    assert_eq!(gpu_light(0, &l, 1.0).unwrap().spot_direction[3], 0.0);
}

#[test]
fn clamped_attenuation_and_warn_flaps_set_their_flags() {
    let l = Light {
        attenuation_clamp: true,
        warn: Some(Warn {
            exponent: 2.0,
            cone_deg: None,
            flaps: [Some([-1.0, 1.0]), None, None],
        }),
        ..point(0.0, 0.0, 0.0, 1.0)
    };
    let g = gpu_light(0, &l, 1.0).unwrap();
    assert_eq!(g.spot[3] as u32, defs::LIGHT_CLAMP | defs::LIGHT_FLAPS);
    assert_eq!(g.spot[0], 1.0, "a Warn light takes the spot path");
    assert_eq!(g.flap_min[..2], [-1.0, f32::NEG_INFINITY]);
    assert_eq!(g.flap_max[..2], [1.0, f32::INFINITY]);
}

#[test]
fn fog_modes_and_coordinates_get_the_shader_codes() {
    let mut p = params(vec![]);
    assert_eq!(globals(&p, [4, 2]).fog_mode, [defs::FOG_NONE, 0, 4, 2]);
    let cases = [
        (FogMode::Linear, defs::FOG_LINEAR),
        (FogMode::Exp, defs::FOG_EXP),
        (FogMode::Exp2, defs::FOG_EXP2),
        (FogMode::DepthCue, defs::FOG_DEPTH_CUE),
    ];
    for (mode, code) in cases {
        p.fog = Some(Fog {
            mode,
            coord: FogCoord::EyeDistance,
            ..Default::default()
        });
        let g = globals(&p, [4, 2]);
        assert_eq!(g.fog_mode[0], code, "{mode:?}");
        assert_eq!(g.fog_mode[1], defs::FOG_COORD_EYE_DISTANCE);
    }
    assert_eq!(fog_mode_code(None), defs::FOG_NONE);
}

#[test]
fn linear_fog_sends_one_over_the_range_in_float64() {
    let p = LightingParams {
        fog: Some(Fog {
            mode: FogMode::Linear,
            start: 1.0,
            end: 4.0,
            color: [2.0, -1.0, 0.5, 1.0],
            ..Default::default()
        }),
        ..Default::default()
    };
    let g = globals(&p, [1, 1]);
    assert_eq!(g.fog_params, [1.0, 4.0, 1.0, (1.0f64 / 3.0) as f32]);
    assert_eq!(g.fog_color, [1.0, 0.0, 0.5, 1.0], "clamped to [0, 1]");
}

#[test]
fn gl_mode_takes_eight_lights_and_refuses_a_ninth() {
    let eight = params(vec![Light::gl_default(0); 8]);
    assert_eq!(shade_uniforms(&eight, [1, 1]).unwrap().globals.model[0], 8);
    let nine = params(vec![Light::gl_default(0); 9]);
    let e = shade_uniforms(&nine, [1, 1]).unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
}

#[test]
fn a_light_over_the_pass_capacity_is_an_error() {
    let p = params(vec![point(0.0, 0.0, 0.0, 1.0); 5]);
    assert!(many_uniforms(&p, 0.0, [32, 16], 5).is_ok());
    let e = many_uniforms(&p, 0.0, [32, 16], 4).unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e}");
}

#[test]
fn many_light_uniforms_describe_the_tile_lists() {
    let p = params(vec![point(0.0, 0.0, 0.0, 1.0); 1025]);
    let m = many_uniforms(&p, 0.0, [33, 16], 2000).unwrap();
    let (u, lights) = (m.uniforms, m.lights);
    assert_eq!(lights.len(), 1025);
    // 1025 lights: 33 mask words, 2 summary words; 33 px = 3 tiles of 16.
    assert_eq!(u.globals.many, [1025, 33, 3, 2]);
    assert_eq!(tile_words(0), (0, 0));
}

#[test]
fn color_material_gets_the_shader_codes() {
    let cm = ColorMaterial {
        face: MaterialFace::Back,
        mode: ColorMaterialMode::Emission,
    };
    let g = gbuffer_globals([0.0; 16], true, Some(cm));
    assert_eq!(g.flags, [1, 1, defs::CM_FACE_BACK, defs::CM_EMISSION]);
    let off = gbuffer_globals([0.0; 16], false, None);
    assert_eq!(off.flags, [0, 0, 0, 0]);
    assert_eq!(cm_face_code(MaterialFace::FrontAndBack), defs::CM_FACE_BOTH);
    assert_eq!(
        cm_mode_code(ColorMaterialMode::AmbientAndDiffuse),
        defs::CM_AMBIENT_AND_DIFFUSE
    );
}

#[test]
fn the_material_table_has_front_then_back_and_never_is_empty() {
    let front = Material {
        shininess: 7.0,
        ..Default::default()
    };
    let back = Material::default();
    let t = material_table([(&front, &back)]);
    assert_eq!(t.len(), 1);
    assert_eq!(t[0].front.params[0], 7.0);
    assert_eq!(t[0].back, gpu_material(&back));
    assert_eq!(material_table([]).len(), 1);
}

#[test]
fn light_modes_get_the_shader_codes() {
    assert_eq!(light_mode_code(None), defs::MANY_LIGHTS_GL);
    assert_eq!(
        light_mode_code(Some(Culling::Brute)),
        defs::MANY_LIGHTS_BRUTE
    );
    assert_eq!(
        light_mode_code(Some(Culling::Tiled)),
        defs::MANY_LIGHTS_TILED
    );
}

#[test]
fn the_spatial_order_is_a_permutation_with_unplaced_lights_first() {
    let mut lights: Vec<GpuLight> = (0..40)
        .map(|i| {
            let f = i as f32;
            gpu_light(i, &point(f.sin() * 9.0, f.cos() * 5.0, f * 0.1, 1.0), 1.0).unwrap()
        })
        .collect();
    lights[7] = gpu_light(7, &Light::gl_default(0), f32::INFINITY).unwrap(); // directional
    lights[3] = gpu_light(3, &point(1.0, 2.0, 3.0, 1.0), f32::INFINITY).unwrap(); // no cut-off
    let order = spatial_order(&lights);
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..40).collect::<Vec<u32>>());
    assert_eq!(&order[..2], &[3, 7]);
    assert_eq!(spatial_order(&lights), order, "a pure function");
}

#[test]
fn the_spatial_order_puts_nearby_lights_together() {
    // Two clusters, far apart on every axis, given interleaved (and one far
    // outlier, which must not crowd the rest into one cell).
    let mut lights = Vec::new();
    for i in 0..64 {
        let f = i as f32 * 0.01;
        let c = if i % 2 == 0 { 0.0 } else { 100.0 };
        lights.push(point(c + f, c + f * 0.5, c - f, 1.0));
    }
    lights.push(point(1e30, 1e30, 1e30, 1.0));
    let packed: Vec<GpuLight> = lights
        .iter()
        .enumerate()
        .map(|(i, l)| gpu_light(i, l, 1.0).unwrap())
        .collect();
    let order = spatial_order(&packed);
    let near_origin: Vec<bool> = order.iter().map(|&i| i != 64 && i % 2 == 0).collect();
    assert!(near_origin[..32].iter().all(|&a| a), "{order:?}");
    assert!(!near_origin[32..].iter().any(|&a| a), "{order:?}");
    assert_eq!(order[64], 64, "the outlier is last");
}
