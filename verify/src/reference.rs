//! The float64 reference evaluation of the lighting model: `LIGHTING.md`
//! (normative) with the project's edge conventions from `docs/lighting.md`.
//!
//! This is the oracle every test compares against. It is written from the
//! page, term by term, not from the shader: every `f32` input is converted to
//! `f64` first and all arithmetic happens in `f64`. It reads a
//! [`SurfacePoint`] (one G-buffer sample) and the scene-wide
//! [`LightingParams`]; it touches nothing else.
//!
//! Edge conventions (see `docs/lighting.md` for the reasons):
//! - `x ^ 0 = 1` for every `x ≥ 0`, `0 ^ 0` included ([`pow_gl`]).
//! - `dot⁺` is clamped to `[0, 1]` before any power.
//! - `unit(0) = 0`: a zero vector normalizes to the zero vector ([`unit()`]).
//! - Spot cone boundary included; cutoff 180 means no cone at all.
//! - Attenuation is 1 for directional lights; it is capped at
//!   [`MAX_ATTENUATION`] so a zero denominator cannot make `inf · 0`.

use deferlight::lighting::{
    ColorControl, Facing, Fog, FogCoord, FogMode, Light, LightingParams, SpecularModel,
    SurfacePoint,
};

/// A 3-vector in float64.
pub type Vec3 = [f64; 3];
/// An RGB color in float64 (unclamped while lighting).
pub type Rgb = [f64; 3];

/// Upper bound on a light's attenuation factor.
///
/// `1 / (k0 + k1 d + k2 d²)` is infinite only when the denominator is exactly
/// zero: `k0 = 0` with the light exactly at the surface point, or the invalid
/// `k0 = k1 = k2 = 0` (rejected at load time). Capping keeps every product
/// finite (no `inf · 0 = NaN`) while still saturating the light's nonzero
/// channels, which is the limit as `d → 0`. No valid, non-degenerate input
/// from `f32` data comes near this bound.
pub const MAX_ATTENUATION: f64 = 1e30;

/// The sum of the lights' terms at one point, before clamping.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LightTerms {
    /// `att · spot · (ambient + diffuse)`.
    pub primary: Rgb,
    /// `att · spot · specular`.
    pub secondary: Rgb,
}

/// The per-point geometry shared by all lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Eye-space position `P`.
    pub position: Vec3,
    /// Unit normal after the two-sided flip; zero for a zero-length normal
    /// (as stored with [`Normals::AsGiven`]).
    pub normal: Vec3,
    /// Direction to the viewer `VE`: `(0, 0, 1)`, or `unit(-P)` for a local viewer.
    pub to_viewer: Vec3,
    /// `P` in world coordinates (for Warn flaps).
    pub world: Vec3,
    /// The specular model.
    pub specular_model: SpecularModel,
}

/// How [`shade`] treats the stored normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Normals {
    /// Renormalize per pixel (`n := unit(n)`): the project's model.
    #[default]
    Renormalize,
    /// Use the normal exactly as stored, like GL without GL_NORMALIZE. Only
    /// for comparing with data produced that way (the Mesa vectors' float64
    /// evaluation): a float32 "unit" normal is 1 ± 1e-7 long, which moves the
    /// color by a few 1e-7.
    AsGiven,
}

/// The color of one covered pixel, RGBA in `[0, 1]` (RGB clamped, then
/// fogged; alpha is `clamp(d_cm.a, 0, 1) · t.a` and not fogged).
///
/// `point.material` is the visible face's material; for a back face with
/// two-sided lighting the normal is negated here. The normal is always
/// renormalized. Finite for every finite input.
pub fn shade(point: &SurfacePoint, params: &LightingParams) -> [f64; 4] {
    shade_with(point, params, Normals::Renormalize)
}

/// [`shade`] with a choice of normal treatment.
pub fn shade_with(point: &SurfacePoint, params: &LightingParams, normals: Normals) -> [f64; 4] {
    shade_lights(point, params, normals, |_, _| true)
}

/// [`shade`] in many-light mode: positional light `i` is left out where the
/// point is farther than `radii[i]` from it (its cut-off radius,
/// [`deferlight::lighting::cutoff::reach`]; infinite for lights that are never culled).
/// Directional lights always apply.
pub fn shade_cut(point: &SurfacePoint, params: &LightingParams, radii: &[f64]) -> [f64; 4] {
    shade_lights(point, params, Normals::Renormalize, |i, d| {
        d.is_none_or(|d| d <= radii.get(i).copied().unwrap_or(f64::INFINITY))
    })
}

/// The lit color with the lights `keep(index, distance)` accepts (distance
/// `None` for a directional light).
fn shade_lights(
    point: &SurfacePoint,
    params: &LightingParams,
    normals: Normals,
    keep: impl Fn(usize, Option<f64>) -> bool,
) -> [f64; 4] {
    let geometry = geometry(point, params, normals);
    let m = &point.material;
    let mut terms = LightTerms::default();
    for (i, light) in params.lights.iter().enumerate() {
        if !keep(i, direction_to_light(light, geometry.position).1) {
            continue;
        }
        let t = light_contribution(light, &geometry, point);
        terms.primary = add(terms.primary, t.primary);
        terms.secondary = add(terms.secondary, t.secondary);
    }
    let (e_cm, a_cm, a_cs) = (
        rgb(m.emission),
        rgb(m.ambient),
        rgb(params.light_model.ambient),
    );
    let primary = add(add(e_cm, mul(a_cm, a_cs)), terms.primary);
    // Texels are in [0, 1] (GL's texture range); clamp so that out-of-range
    // input cannot leave the output range.
    let texel = point.texel.map(|t| clamp01(f64::from(t)));
    let mut color = combine(
        primary,
        terms.secondary,
        [texel[0], texel[1], texel[2]],
        params.light_model.color_control,
    );
    if let Some(fog) = &params.fog {
        color = apply_fog(color, fog_factor(fog, geometry.position), fog);
    }
    let alpha = clamp01(f64::from(m.diffuse[3])) * texel[3];
    [color[0], color[1], color[2], alpha]
}

/// The color of a pixel with no geometry: the background, unlit and unfogged.
pub fn background(params: &LightingParams) -> [f64; 4] {
    params.background.map(f64::from)
}

/// `P`, the flipped (and normally renormalized) `n`, and `VE` for one point.
pub fn geometry(point: &SurfacePoint, params: &LightingParams, normals: Normals) -> Geometry {
    let position = point.position.map(f64::from);
    let stored = point.normal.map(f64::from);
    let mut normal = match normals {
        Normals::Renormalize => unit(stored),
        Normals::AsGiven => stored,
    };
    if point.facing == Facing::Back && params.light_model.two_side {
        normal = scale(normal, -1.0);
    }
    let to_viewer = if params.light_model.local_viewer {
        unit(scale(position, -1.0))
    } else {
        [0.0, 0.0, 1.0]
    };
    let world = match params.eye_to_world {
        Some(m) => m.transform_point3(glam::DVec3::from(position)).to_array(),
        None => position,
    };
    Geometry {
        position,
        normal,
        to_viewer,
        world,
        specular_model: params.light_model.specular_model,
    }
}

/// One light's `att · spot · (ambient + diffuse)` and `att · spot · specular`
/// at a point, with the point's material.
pub fn light_contribution(light: &Light, g: &Geometry, point: &SurfacePoint) -> LightTerms {
    let m = &point.material;
    let (vp, distance) = direction_to_light(light, g.position);
    let factor = attenuation(light, distance) * spot(light, vp) * flaps(light, g.world);
    let n_dot_vp = dot(g.normal, vp);
    let ambient = mul(rgb(m.ambient), rgb(light.ambient));
    let diffuse = scale(mul(rgb(m.diffuse), rgb(light.diffuse)), n_dot_vp.max(0.0));
    let specular = if n_dot_vp > 0.0 {
        // GL's half vector, or the notes' reflection vector R = 2 (n·VP) n − VP.
        let cos = match g.specular_model {
            SpecularModel::Blinn => dot_plus(g.normal, unit(add(vp, g.to_viewer))),
            SpecularModel::Phong => {
                let r = sub(scale(g.normal, 2.0 * n_dot_vp), vp);
                dot_plus(r, g.to_viewer)
            }
        };
        let power = pow_gl(cos, f64::from(m.shininess));
        scale(mul(rgb(m.specular), rgb(light.specular)), power)
    } else {
        [0.0; 3]
    };
    LightTerms {
        primary: scale(add(ambient, diffuse), factor),
        secondary: scale(specular, factor),
    }
}

/// `(VP, d)`: the unit direction from `p` towards the light, and the distance
/// (`None` for a directional light). A light exactly at `p` gives `VP = 0`.
pub fn direction_to_light(light: &Light, p: Vec3) -> (Vec3, Option<f64>) {
    let pos = light.position.map(f64::from);
    let xyz = [pos[0], pos[1], pos[2]];
    if light.is_directional() {
        return (unit(xyz), None);
    }
    let to_light = sub(scale(xyz, 1.0 / pos[3]), p);
    (unit(to_light), Some(length(to_light)))
}

/// `att = 1 / (k0 + k1 d + k2 d²)` for a positional light (capped at
/// [`MAX_ATTENUATION`]), 1 for a directional light whatever its `k`s.
pub fn attenuation(light: &Light, distance: Option<f64>) -> f64 {
    let Some(d) = distance else { return 1.0 };
    let [k0, k1, k2] = light.attenuation.map(f64::from);
    let denominator = k0 + k1 * d + k2 * d * d;
    let att = if denominator > 1.0 / MAX_ATTENUATION {
        1.0 / denominator
    } else {
        MAX_ATTENUATION
    };
    if light.attenuation_clamp {
        att.min(1.0)
    } else {
        att
    }
}

/// Warn flaps: 0 when the world-space point lies outside the light's flap
/// box (its boundary included), else 1 (also for lights without flaps).
pub fn flaps(light: &Light, world: Vec3) -> f64 {
    let Some(w) = &light.warn else { return 1.0 };
    for (k, f) in w.flaps.iter().enumerate() {
        if let Some([lo, hi]) = f {
            if world[k] < f64::from(*lo) || world[k] > f64::from(*hi) {
                return 0.0;
            }
        }
    }
    1.0
}

/// The spot factor for a light whose direction from the point is `vp`:
/// 1 for cutoff 180; 0 when `dot(-VP, unit(s_dl)) < cos(cutoff)`;
/// otherwise `dot⁺(-VP, unit(s_dl)) ^ s_rl`. Applies to directional lights too.
pub fn spot(light: &Light, vp: Vec3) -> f64 {
    // GL spot: its cutoff and exponent. Warn: its exponent and optional cone.
    let (cone_deg, exponent) = match &light.warn {
        Some(w) => (w.cone_deg, w.exponent),
        None if light.spot_cutoff == 180.0 => return 1.0,
        None => (Some(light.spot_cutoff), light.spot_exponent),
    };
    let cos_spot = dot(scale(vp, -1.0), unit(light.spot_direction.map(f64::from)));
    if cone_deg.is_some_and(|d| cos_spot < cos_degrees(f64::from(d))) {
        return 0.0;
    }
    pow_gl(cos_spot.clamp(0.0, 1.0), f64::from(exponent))
}

/// `cos` of an angle in degrees, exact at 90 (where `cos(π/2)` in floating
/// point is 6e-17, which would move the cone boundary off the plane).
pub fn cos_degrees(degrees: f64) -> f64 {
    if degrees == 90.0 {
        0.0
    } else {
        degrees.to_radians().cos()
    }
}

/// Combines primary and secondary with the texel (GL_MODULATE) per the color
/// control mode, and clamps: `single` clamps the sum before modulating;
/// `separate_specular` clamps each, modulates the primary, then adds.
pub fn combine(primary: Rgb, secondary: Rgb, texel: Rgb, mode: ColorControl) -> Rgb {
    match mode {
        ColorControl::Single => clamp_rgb(mul(clamp_rgb(add(primary, secondary)), texel)),
        ColorControl::SeparateSpecular => {
            clamp_rgb(add(mul(clamp_rgb(primary), texel), clamp_rgb(secondary)))
        }
    }
}

/// The fog factor `f` in `[0, 1]` at eye-space position `p`.
///
/// Linear fog with `start == end` (invalid, rejected at load time) is a step:
/// `f = 1` up to `end`, 0 beyond.
pub fn fog_factor(fog: &Fog, p: Vec3) -> f64 {
    let z = match fog.coord {
        FogCoord::EyeZ => p[2].abs(),
        FogCoord::EyeDistance => length(p),
    };
    let (start, end, density) = (
        f64::from(fog.start),
        f64::from(fog.end),
        f64::from(fog.density),
    );
    let f = match fog.mode {
        FogMode::Linear if start == end => f64::from(u8::from(z <= end)),
        FogMode::Linear => (end - z) / (end - start),
        FogMode::Exp => (-density * z).exp(),
        FogMode::Exp2 => (-(density * z) * (density * z)).exp(),
        FogMode::DepthCue => {
            let (sf, sb) = (f64::from(fog.front_scale), f64::from(fog.back_scale));
            let s0 = sb + (z - end) * (sf - sb) / (start - end);
            return s0.clamp(sf.min(sb), sf.max(sb));
        }
    };
    clamp01(f)
}

/// `f · color + (1 - f) · fog_color`, on RGB only (GL leaves alpha unfogged).
/// The fog color is clamped to `[0, 1]`, as GL does when it is specified.
pub fn apply_fog(color: Rgb, f: f64, fog: &Fog) -> Rgb {
    let fog_color = clamp_rgb(rgb(fog.color));
    add(scale(color, f), scale(fog_color, 1.0 - f))
}

/// `x ^ e` with `x ^ 0 = 1` for every `x` (so `0 ^ 0 = 1`). Exponents below
/// 0 (invalid, rejected at load time) count as 0 so the result stays finite.
pub fn pow_gl(x: f64, e: f64) -> f64 {
    if e <= 0.0 {
        1.0
    } else {
        x.powf(e)
    }
}

/// `v / |v|`, and the zero vector for a zero-length `v` (`unit(0) = 0`).
///
/// Scales by the largest component first so that tiny (but nonzero) vectors
/// do not underflow to length 0 and huge ones do not overflow. A vector whose
/// components are all below the smallest normal float32 (`f32::MIN_POSITIVE`,
/// 1.2e-38) counts as zero: GPUs may flush such subnormal values to zero, so
/// their direction is not something a float32 renderer can know.
pub fn unit(v: Vec3) -> Vec3 {
    let largest = v.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if largest >= f64::from(f32::MIN_POSITIVE) {
        let w = v.map(|c| c / largest);
        let len = length(w);
        w.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

/// `dot⁺(a, b) = max(dot(a, b), 0)`, clamped to at most 1 so rounding of unit
/// vectors cannot lift a power above 1.
pub fn dot_plus(a: Vec3, b: Vec3) -> f64 {
    dot(a, b).clamp(0.0, 1.0)
}

fn rgb(c: [f32; 4]) -> Rgb {
    [c[0], c[1], c[2]].map(f64::from)
}

fn clamp01(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

fn clamp_rgb(c: Rgb) -> Rgb {
    c.map(clamp01)
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn length(v: Vec3) -> f64 {
    dot(v, v).sqrt()
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn mul(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

fn scale(v: Vec3, s: f64) -> Vec3 {
    [v[0] * s, v[1] * s, v[2] * s]
}

#[cfg(test)]
#[path = "reference_tests.rs"]
mod tests;
