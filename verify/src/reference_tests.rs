//! Hand-computed checks of the reference, one behaviour each, plus a sweep
//! of random finite inputs that must never give a non-finite color.
use super::*;
use deferlight::lighting::{LightModel, Material};

const EPS: f64 = 1e-12;

/// A material that reflects only diffuse light (color `d`, alpha 1).
fn diffuse_only(d: [f32; 3]) -> Material {
    Material {
        ambient: [0.0, 0.0, 0.0, 1.0],
        diffuse: [d[0], d[1], d[2], 1.0],
        specular: [0.0, 0.0, 0.0, 1.0],
        emission: [0.0, 0.0, 0.0, 1.0],
        shininess: 0.0,
    }
}

/// A material that reflects only specular light (white, shininess `s`).
fn specular_only(s: f32) -> Material {
    Material {
        diffuse: [0.0, 0.0, 0.0, 1.0],
        specular: [1.0; 4],
        shininess: s,
        ..diffuse_only([0.0; 3])
    }
}

/// No scene ambient, no fog, the given lights.
fn scene(lights: Vec<Light>) -> LightingParams {
    LightingParams {
        eye_to_world: None,
        lights,
        light_model: LightModel {
            ambient: [0.0, 0.0, 0.0, 1.0],
            ..LightModel::default()
        },
        fog: None,
        background: [0.0; 4],
    }
}

fn point(position: [f32; 3], normal: [f32; 3], material: Material) -> SurfacePoint {
    SurfacePoint {
        position,
        normal,
        facing: Facing::Front,
        material,
        texel: [1.0; 4],
    }
}

/// A white light (diffuse and specular 1, ambient `ambient`) at `position`.
fn white_light(position: [f32; 4], ambient: f32) -> Light {
    Light {
        ambient: [ambient, ambient, ambient, 1.0],
        position,
        ..Light::gl_default(0)
    }
}

fn assert_rgb(actual: [f64; 4], expected: [f64; 3]) {
    for c in 0..3 {
        assert!(
            (actual[c] - expected[c]).abs() <= EPS,
            "channel {c}: got {actual:?}, expected {expected:?}"
        );
    }
}

#[test]
fn directional_light_on_a_flat_surface_gives_n_dot_l_diffuse() {
    // Light towards (0, 3, 4): n·l = 0.8 on a surface facing +z.
    let params = scene(vec![white_light([0.0, 3.0, 4.0, 0.0], 0.0)]);
    let p = point(
        [5.0, -2.0, -7.0],
        [0.0, 0.0, 1.0],
        diffuse_only([0.5, 0.25, 1.0]),
    );
    assert_rgb(shade(&p, &params), [0.4, 0.2, 0.8]);
}

#[test]
fn positional_light_attenuates_with_constant_linear_and_quadratic_terms() {
    // Light at (0, 0, 2), point at (0, 0, -1): d = 3, att = 1 / (1 + 1.5 + 2.25).
    let mut light = white_light([0.0, 0.0, 2.0, 1.0], 0.0);
    light.attenuation = [1.0, 0.5, 0.25];
    let p = point([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], diffuse_only([1.0; 3]));
    let expected = 1.0 / 4.75;
    assert_rgb(shade(&p, &scene(vec![light])), [expected; 3]);
    // The same light written with w = 2: xyz / w is the position.
    light.position = [0.0, 0.0, 4.0, 2.0];
    assert_rgb(shade(&p, &scene(vec![light])), [expected; 3]);
}

#[test]
fn directional_light_is_not_attenuated_whatever_its_coefficients() {
    let mut light = white_light([0.0, 0.0, 1.0, 0.0], 0.0);
    light.attenuation = [0.0, 0.0, 0.0];
    let p = point([0.0, 0.0, -100.0], [0.0, 0.0, 1.0], diffuse_only([0.5; 3]));
    assert_rgb(shade(&p, &scene(vec![light])), [0.5; 3]);
    light.attenuation = [4.0, 3.0, 2.0];
    assert_rgb(shade(&p, &scene(vec![light])), [0.5; 3]);
}

/// A spot light at the origin pointing down -z.
fn spot_light(cutoff: f32, exponent: f32) -> Light {
    Light {
        spot_cutoff: cutoff,
        spot_exponent: exponent,
        spot_direction: [0.0, 0.0, -2.0],
        ..white_light([0.0, 0.0, 0.0, 1.0], 0.0)
    }
}

#[test]
fn spot_light_is_dark_outside_cutoff_and_falls_off_inside() {
    let light = spot_light(30.0, 3.0);
    // 45° off the axis: outside a 30° cone.
    assert_eq!(spot(&light, unit([-1.0, 0.0, 1.0])), 0.0);
    // 20° off the axis: cos(20°)^3.
    let a = 20f64.to_radians();
    let vp = [-a.sin(), 0.0, a.cos()];
    assert!((spot(&light, vp) - a.cos().powi(3)).abs() <= EPS);
    // On the axis: 1.
    assert_eq!(spot(&light, [0.0, 0.0, 1.0]), 1.0);
}

#[test]
fn spot_cone_boundary_is_inside() {
    // Cutoff 0: a point exactly on the axis is lit (Mesa's strict test is not).
    assert_eq!(spot(&spot_light(0.0, 7.0), [0.0, 0.0, 1.0]), 1.0);
    // Cutoff 90: a point in the light's plane is on the boundary, dot = 0,
    // so the spot factor is 0 ^ exponent.
    assert_eq!(spot(&spot_light(90.0, 0.0), [-1.0, 0.0, 0.0]), 1.0);
    assert_eq!(spot(&spot_light(90.0, 3.0), [-1.0, 0.0, 0.0]), 0.0);
    // Just behind the plane: outside.
    assert_eq!(spot(&spot_light(90.0, 0.0), unit([-1.0, 0.0, -1e-9])), 0.0);
}

#[test]
fn spot_cutoff_180_ignores_direction_and_exponent() {
    assert_eq!(spot(&spot_light(180.0, 128.0), [0.0, 0.0, -1.0]), 1.0);
}

#[test]
fn spot_applies_to_directional_lights_too() {
    // Directional light towards +x, spot pointing -x (so -VP is on its axis)
    // with a 10° cone: lit. Turn the spot away: dark.
    let mut light = white_light([1.0, 0.0, 0.0, 0.0], 0.0);
    light.spot_cutoff = 10.0;
    light.spot_direction = [-1.0, 0.0, 0.0];
    let p = point([0.0, 0.0, -1.0], [1.0, 0.0, 0.0], diffuse_only([1.0; 3]));
    assert_rgb(shade(&p, &scene(vec![light])), [1.0; 3]);
    light.spot_direction = [0.0, 0.0, -1.0];
    assert_rgb(shade(&p, &scene(vec![light])), [0.0; 3]);
}

#[test]
fn zero_to_the_zero_is_one() {
    assert_eq!(pow_gl(0.0, 0.0), 1.0);
    assert_eq!(pow_gl(0.3, 0.0), 1.0);
    assert_eq!(pow_gl(0.0, 2.0), 0.0);
    // A lit point (n·VP > 0) whose half vector is perpendicular to n:
    // n·h = 0, so the specular term is 0^shininess.
    let params = scene(vec![white_light([1.0, 0.0, 0.0, 0.0], 0.0)]);
    let n = [1.0, 0.0, -1.0];
    let p = point([0.0, 0.0, -1.0], n, specular_only(0.0));
    assert_rgb(shade(&p, &params), [1.0; 3]);
    let p = point([0.0, 0.0, -1.0], n, specular_only(5.0));
    assert_rgb(shade(&p, &params), [0.0; 3]);
}

#[test]
fn dot_products_are_clamped_to_one_before_a_power() {
    assert_eq!(dot_plus([1.0, 0.0, 0.0], [1.0 + 1e-15, 0.0, 0.0]), 1.0);
    assert_eq!(dot_plus([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), 0.0);
}

#[test]
fn zero_vectors_normalize_to_zero() {
    assert_eq!(unit([0.0; 3]), [0.0; 3]);
    // Tiny (down to the smallest normal float32) and huge vectors still normalize.
    assert_eq!(unit([1e-30, 0.0, 0.0]), [1.0, 0.0, 0.0]);
    assert_eq!(unit([f32::MIN_POSITIVE as f64, 0.0, 0.0]), [1.0, 0.0, 0.0]);
    assert_eq!(unit([0.0, -1e300, 0.0]), [0.0, -1.0, 0.0]);
    // Below it (float32 subnormals, which a GPU may flush to zero) they count as zero.
    assert_eq!(unit([1e-40, 0.0, 0.0]), [0.0; 3]);
    assert_eq!(unit([1e-300, -1e-39, 0.0]), [0.0; 3]);
}

#[test]
fn light_at_the_surface_point_gives_only_its_ambient_term() {
    // VP = 0: no diffuse, no specular; ambient with att = 1/k0 (d = 0).
    let mut light = white_light([1.0, 2.0, -3.0, 1.0], 0.5);
    light.attenuation = [2.0, 7.0, 9.0];
    let m = Material {
        ambient: [1.0; 4],
        diffuse: [1.0; 4],
        specular: [1.0; 4],
        ..specular_only(0.0)
    };
    let p = point([1.0, 2.0, -3.0], [0.0, 0.0, 1.0], m);
    assert_rgb(shade(&p, &scene(vec![light])), [0.25; 3]);
    // A spot light there: dot = 0, outside any cone narrower than 90°.
    light.spot_cutoff = 45.0;
    assert_rgb(shade(&p, &scene(vec![light])), [0.0; 3]);
    // At cutoff 90 the boundary is inside: 0^0 = 1, 0^2 = 0.
    light.spot_cutoff = 90.0;
    assert_rgb(shade(&p, &scene(vec![light])), [0.25; 3]);
    light.spot_exponent = 2.0;
    assert_rgb(shade(&p, &scene(vec![light])), [0.0; 3]);
}

#[test]
fn light_at_the_point_with_no_constant_attenuation_stays_finite() {
    // att = 1/0 is capped: the light's nonzero channels saturate.
    let mut light = white_light([0.0, 0.0, -1.0, 1.0], 0.5);
    light.ambient = [0.5, 0.0, -0.5, 1.0];
    light.attenuation = [0.0, 1.0, 0.0];
    let m = Material {
        ambient: [1.0; 4],
        ..specular_only(3.0)
    };
    let p = point([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], m);
    assert_rgb(shade(&p, &scene(vec![light])), [1.0, 0.0, 0.0]);
}

#[test]
fn half_vector_of_opposite_light_and_viewer_is_zero() {
    // VP = (0,0,-1) and VE = (0,0,1): h = 0, n·h = 0, specular 0^shininess
    // (the point is lit: n = (0,0,-1) faces the light).
    let params = scene(vec![white_light([0.0, 0.0, -1.0, 0.0], 0.0)]);
    let p = point([0.0, 0.0, -5.0], [0.0, 0.0, -1.0], specular_only(0.0));
    assert_rgb(shade(&p, &params), [1.0; 3]);
    let p = point([0.0, 0.0, -5.0], [0.0, 0.0, -1.0], specular_only(10.0));
    assert_rgb(shade(&p, &params), [0.0; 3]);
}

#[test]
fn local_viewer_at_the_point_uses_the_light_direction_as_half_vector() {
    // P = 0, so VE = 0 and h = unit(VP): n·h = n·VP = 0.8, specular 0.8^2.
    let mut params = scene(vec![white_light([0.0, 3.0, 4.0, 0.0], 0.0)]);
    params.light_model.local_viewer = true;
    let p = point([0.0; 3], [0.0, 0.0, 1.0], specular_only(2.0));
    assert_rgb(shade(&p, &params), [0.64; 3]);
}

#[test]
fn zero_normal_gives_emission_and_ambient_only() {
    let mut params = scene(vec![white_light([0.0, 0.0, 1.0, 0.0], 0.25)]);
    params.light_model.ambient = [0.5, 0.5, 0.5, 1.0];
    let m = Material {
        ambient: [0.5; 4],
        diffuse: [1.0; 4],
        specular: [1.0; 4],
        emission: [0.125, 0.0, 0.0, 1.0],
        shininess: 0.0,
    };
    let p = point([0.0, 0.0, -1.0], [0.0; 3], m);
    // e + a_cm a_cs + a_cm a_cl = 0.125 + 0.25 + 0.125 (red), 0.375 otherwise.
    assert_rgb(shade(&p, &params), [0.5, 0.375, 0.375]);
}

#[test]
fn separate_specular_differs_from_single_with_a_dark_light() {
    // A dark light: diffuse -0.5, specular +0.75, head-on (n·h = 1).
    let mut light = white_light([0.0, 0.0, 1.0, 0.0], 0.0);
    light.diffuse = [-0.5, -0.5, -0.5, 1.0];
    light.specular = [0.75, 0.75, 0.75, 1.0];
    let m = Material {
        diffuse: [1.0; 4],
        ..specular_only(10.0)
    };
    let p = point([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], m);
    let mut params = scene(vec![light]);
    // single: clamp(-0.5 + 0.75) = 0.25; separate: clamp(-0.5) + 0.75 = 0.75.
    assert_rgb(shade(&p, &params), [0.25; 3]);
    params.light_model.color_control = ColorControl::SeparateSpecular;
    assert_rgb(shade(&p, &params), [0.75; 3]);
}

#[test]
fn texture_modulates_the_clamped_primary_and_not_the_separate_specular() {
    let (t, mode) = ([0.5; 3], ColorControl::Single);
    // single: clamp(clamp(0.7 + 0.6) * 0.5) = 0.5.
    assert_eq!(combine([0.7; 3], [0.6; 3], t, mode), [0.5; 3]);
    // separate: clamp(0.7 * 0.5 + 0.6) = 0.95.
    let separate = combine([0.7; 3], [0.6; 3], t, ColorControl::SeparateSpecular);
    assert!(separate.iter().all(|c| (c - 0.95).abs() <= EPS));
    // Primary above 1 is clamped before modulating: clamp(3) * 0.5 = 0.5.
    assert_eq!(
        combine([3.0; 3], [0.0; 3], t, ColorControl::SeparateSpecular),
        [0.5; 3]
    );
}

#[test]
fn texel_alpha_multiplies_the_clamped_diffuse_alpha() {
    let mut m = diffuse_only([1.0; 3]);
    m.diffuse[3] = 1.5;
    let mut p = point([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], m);
    p.texel = [0.5, 0.25, 1.0, 0.5];
    let c = shade(&p, &scene(vec![white_light([0.0, 0.0, 1.0, 0.0], 0.0)]));
    assert_rgb(c, [0.5, 0.25, 1.0]);
    assert_eq!(c[3], 0.5);
}

fn fog(mode: FogMode, coord: FogCoord) -> Fog {
    Fog {
        back_scale: 0.0,
        front_scale: 1.0,
        mode,
        start: 2.0,
        end: 12.0,
        density: 0.25,
        color: [0.0, 0.5, 1.0, 0.0],
        coord,
    }
}

#[test]
fn fog_factors_follow_linear_exp_and_exp2() {
    let p = [0.0, 3.0, -4.0]; // |z| = 4, |P| = 5
    let lin = fog(FogMode::Linear, FogCoord::EyeZ);
    assert!((fog_factor(&lin, p) - 0.8).abs() <= EPS);
    let lin_d = fog(FogMode::Linear, FogCoord::EyeDistance);
    assert!((fog_factor(&lin_d, p) - 0.7).abs() <= EPS);
    let exp = fog(FogMode::Exp, FogCoord::EyeZ);
    assert!((fog_factor(&exp, p) - (-1.0f64).exp()).abs() <= EPS);
    let exp2 = fog(FogMode::Exp2, FogCoord::EyeDistance);
    assert!((fog_factor(&exp2, p) - (-1.5625f64).exp()).abs() <= EPS);
    // Clamped to [0, 1] outside [start, end].
    assert_eq!(fog_factor(&lin, [0.0, 0.0, -1.0]), 1.0);
    assert_eq!(fog_factor(&lin, [0.0, 0.0, -20.0]), 0.0);
}

#[test]
fn fog_blends_the_clamped_rgb_and_leaves_alpha() {
    // Unclamped color 2.0 clamps to 1, then fog 0.8: 0.8 + 0.2 * fog color.
    let mut params = scene(vec![white_light([0.0, 0.0, 1.0, 0.0], 0.0)]);
    params.fog = Some(fog(FogMode::Linear, FogCoord::EyeZ));
    let mut m = diffuse_only([2.0; 3]);
    m.diffuse[3] = 0.75;
    let c = shade(&point([0.0, 3.0, -4.0], [0.0, 0.0, 1.0], m), &params);
    assert_rgb(c, [0.8, 0.9, 1.0]);
    assert_eq!(c[3], 0.75);
}

#[test]
fn back_face_with_two_side_flips_the_normal() {
    // The light is behind the surface's stored normal.
    let mut params = scene(vec![white_light([0.0, 0.0, 1.0, 0.0], 0.0)]);
    let mut p = point([0.0, 0.0, -1.0], [0.0, 0.0, -1.0], diffuse_only([1.0; 3]));
    p.facing = Facing::Back;
    assert_rgb(shade(&p, &params), [0.0; 3]);
    params.light_model.two_side = true;
    assert_rgb(shade(&p, &params), [1.0; 3]);
    // A front face is never flipped.
    p.facing = Facing::Front;
    assert_rgb(shade(&p, &params), [0.0; 3]);
}

#[test]
fn normals_are_renormalized_unless_asked_not_to() {
    let params = scene(vec![white_light([0.0, 0.0, 1.0, 0.0], 0.0)]);
    let p = point([0.0, 0.0, -1.0], [0.0, 0.0, 0.5], diffuse_only([1.0; 3]));
    assert_rgb(shade(&p, &params), [1.0; 3]);
    assert_rgb(shade_with(&p, &params, Normals::AsGiven), [0.5; 3]);
}

#[test]
fn background_is_the_background_color() {
    let mut params = scene(vec![]);
    params.background = [0.25, 0.5, 0.75, 1.0];
    assert_eq!(background(&params), [0.25, 0.5, 0.75, 1.0]);
}

/// A 64-bit linear congruential generator (Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    /// A finite f32: often 0 or ±1, sometimes extreme, usually moderate.
    fn finite(&mut self) -> f32 {
        const SPECIAL: [f32; 8] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::MAX,
            -f32::MAX,
            1e-45,
            f32::MIN_POSITIVE,
        ];
        match self.below(10) {
            0..=2 => SPECIAL[self.below(8) as usize],
            3 => self.wide(),
            _ => (self.below(2001) as f32 - 1000.0) / 100.0,
        }
    }
    /// A value spread over many magnitudes.
    fn wide(&mut self) -> f32 {
        let x = f32::from_bits(self.next() as u32);
        if x.is_finite() {
            x
        } else {
            0.0
        }
    }
    fn nonneg(&mut self) -> f32 {
        self.finite().abs()
    }
    fn vec<const N: usize>(&mut self) -> [f32; N] {
        std::array::from_fn(|_| self.finite())
    }
}

fn random_light(r: &mut Lcg) -> Light {
    let cutoffs = [0.0, 90.0, 180.0, 45.0];
    let mut position: [f32; 4] = r.vec();
    if r.below(3) == 0 {
        position[3] = 0.0;
    }
    Light {
        attenuation_clamp: false,
        warn: None,
        ambient: r.vec(),
        diffuse: r.vec(),
        specular: r.vec(),
        position,
        spot_direction: r.vec(),
        spot_exponent: r.nonneg(),
        spot_cutoff: cutoffs[r.below(4) as usize],
        attenuation: [r.nonneg(), r.nonneg(), r.nonneg()],
    }
}

fn random_params(r: &mut Lcg) -> LightingParams {
    let modes = [FogMode::Linear, FogMode::Exp, FogMode::Exp2];
    let fog = (r.below(2) == 0).then(|| Fog {
        back_scale: 0.0,
        front_scale: 1.0,
        mode: modes[r.below(3) as usize],
        start: r.finite(),
        end: r.finite(),
        density: r.finite(),
        color: r.vec(),
        coord: if r.below(2) == 0 {
            FogCoord::EyeZ
        } else {
            FogCoord::EyeDistance
        },
    });
    LightingParams {
        eye_to_world: None,
        lights: (0..r.below(10)).map(|_| random_light(r)).collect(),
        light_model: LightModel {
            specular_model: Default::default(),
            ambient: r.vec(),
            local_viewer: r.below(2) == 0,
            two_side: r.below(2) == 0,
            color_control: if r.below(2) == 0 {
                ColorControl::Single
            } else {
                ColorControl::SeparateSpecular
            },
        },
        fog,
        background: r.vec(),
    }
}

fn random_point(r: &mut Lcg) -> SurfacePoint {
    SurfacePoint {
        position: r.vec(),
        normal: r.vec(),
        facing: if r.below(2) == 0 {
            Facing::Front
        } else {
            Facing::Back
        },
        material: Material {
            ambient: r.vec(),
            diffuse: r.vec(),
            specular: r.vec(),
            emission: r.vec(),
            shininess: r.nonneg(),
        },
        texel: r.vec(),
    }
}

#[test]
fn random_finite_inputs_give_finite_colors() {
    let mut r = Lcg(0x5eed_1234_abcd_0001);
    for i in 0..20_000 {
        let params = random_params(&mut r);
        let p = random_point(&mut r);
        let c = shade(&p, &params);
        assert!(
            c.iter().all(|x| x.is_finite()),
            "case {i}: {c:?} from {p:?} {params:?}"
        );
        assert!(c.iter().all(|x| (0.0..=1.0).contains(x)), "case {i}: {c:?}");
    }
}
