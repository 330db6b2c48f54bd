//! TEMPORARY: the scalar float32 loop `shade_f32` was before the rewrite, kept
//! only for the before/after measurement in docs/cpu-peer.md.

use deferlight::lighting::reference::MAX_ATTENUATION;
use deferlight::lighting::{
    ColorControl, Facing, Fog, FogCoord, FogMode, Light, LightingParams, SpecularModel,
    SurfacePoint,
};
use deferlight::renderer::GBufferData;

/// An independent float32 evaluation of the lighting equation at every pixel
/// (row-major), with the edge conventions of `docs/lighting.md`; the
/// background color where the G-buffer has no geometry.
///
/// Scene-wide constants (light positions divided by `w`, unit spot
/// directions, `cos(cutoff)`, `1 / (end − start)`) are prepared once in
/// float64 and rounded, as the GPU path's host code does; per pixel it
/// allocates nothing.
pub fn shade_f32_naive(params: &LightingParams, g: &GBufferData) -> Vec<[f32; 4]> {
    let prepared = Prepared::new(params);
    super::per_pixel(g, params.background, |p| prepared.shade(p))
}

type V3 = [f32; 3];

/// Colors are saturated at this magnitude before and after the light factor
/// (as the shader does), so products that overflow float32 stay finite and
/// `inf − inf = NaN` cannot happen; the output is clamped to [0, 1] anyway.
const SATURATE: f32 = 1e37;

/// One light's constants, computed once per frame.
struct PreparedLight {
    light: Light,
    /// xyz / w for a positional light, xyz for a directional one.
    position: V3,
    directional: bool,
    /// `unit(s_dl)`.
    spot_direction: V3,
    /// `None` for cutoff 180 (no cone).
    cos_cutoff: Option<f32>,
    /// The direction factor's exponent (GL spot or Warn); `None`: no factor.
    exponent: Option<f32>,
}

/// Scene-wide constants of the float32 path.
struct Prepared<'a> {
    params: &'a LightingParams,
    lights: Vec<PreparedLight>,
    /// Linear fog's `1 / (end − start)`, in float64 then rounded.
    fog_inv_range: f32,
    /// Eye to world (Warn flaps), rounded to float32 rows.
    eye_to_world: [[f32; 4]; 3],
}

impl<'a> Prepared<'a> {
    fn new(params: &'a LightingParams) -> Self {
        let lights = params.lights.iter().map(prepare_light).collect();
        let fog_inv_range = params.fog.map_or(0.0, |f| {
            (1.0 / (f64::from(f.end) - f64::from(f.start))) as f32
        });
        let m = params
            .eye_to_world
            .unwrap_or(glam::DMat4::IDENTITY)
            .as_mat4();
        let row = |k: usize| m.row(k).to_array();
        Prepared {
            params,
            lights,
            fog_inv_range,
            eye_to_world: [row(0), row(1), row(2)],
        }
    }

    fn shade(&self, p: &SurfacePoint) -> [f32; 4] {
        let model = &self.params.light_model;
        let m = &p.material;
        let mut n = unit(p.normal);
        if p.facing == Facing::Back && model.two_side {
            n = scale(n, -1.0);
        }
        let ve = if model.local_viewer {
            unit(scale(p.position, -1.0))
        } else {
            [0.0, 0.0, 1.0]
        };
        let (mut primary, mut secondary) = ([0.0f32; 3], [0.0f32; 3]);
        for l in &self.lights {
            let (a, s) = self.light_terms(l, p, n, ve);
            primary = saturate(add(primary, a));
            secondary = saturate(add(secondary, s));
        }
        let base = add(rgb(m.emission), mul(rgb(m.ambient), rgb(model.ambient)));
        let primary = saturate(add(base, primary));
        let t = p.texel.map(clamp01);
        let texel = [t[0], t[1], t[2]];
        let mut color = match model.color_control {
            ColorControl::Single => clamp3(mul(clamp3(add(primary, secondary)), texel)),
            ColorControl::SeparateSpecular => {
                clamp3(add(mul(clamp3(primary), texel), clamp3(secondary)))
            }
        };
        if let Some(fog) = &self.params.fog {
            let f = self.fog_factor(fog, p.position);
            let fog_color = clamp3(rgb(fog.color));
            color = add(scale(color, f), scale(fog_color, 1.0 - f));
        }
        let alpha = clamp01(m.diffuse[3]) * t[3];
        [color[0], color[1], color[2], alpha]
    }

    /// `att · spot · (ambient + diffuse)` and `att · spot · specular`.
    fn light_terms(&self, l: &PreparedLight, p: &SurfacePoint, n: V3, ve: V3) -> (V3, V3) {
        let (vp, att) = if l.directional {
            (unit(l.position), 1.0)
        } else {
            let to_light = sub(l.position, p.position);
            (unit(to_light), attenuation(&l.light, length(to_light)))
        };
        let factor = att * spot(l, vp) * self.flaps(l, p.position);
        if factor == 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let m = &p.material;
        let n_dot_vp = dot(n, vp);
        let ambient = mul(rgb(m.ambient), rgb(l.light.ambient));
        let diffuse = scale(mul(rgb(m.diffuse), rgb(l.light.diffuse)), n_dot_vp.max(0.0));
        let specular = if n_dot_vp > 0.0 {
            let cos = match self.params.light_model.specular_model {
                SpecularModel::Blinn => dot(n, unit(add(vp, ve))),
                SpecularModel::Phong => dot(sub(scale(n, 2.0 * n_dot_vp), vp), ve),
            };
            let power = pow_gl(cos.clamp(0.0, 1.0), m.shininess);
            scale(mul(rgb(m.specular), rgb(l.light.specular)), power)
        } else {
            [0.0; 3]
        };
        let primary = scale(saturate(add(ambient, diffuse)), factor);
        (
            saturate(primary),
            saturate(scale(saturate(specular), factor)),
        )
    }

    /// Warn flaps: 0 outside the light's world-space box, else 1.
    fn flaps(&self, l: &PreparedLight, p: V3) -> f32 {
        let Some(w) = l.light.warn.filter(|w| w.has_flaps()) else {
            return 1.0;
        };
        for (k, f) in w.flaps.iter().enumerate() {
            let r = self.eye_to_world[k];
            let x = r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + r[3];
            if f.is_some_and(|[lo, hi]| x < lo || x > hi) {
                return 0.0;
            }
        }
        1.0
    }

    fn fog_factor(&self, fog: &Fog, p: V3) -> f32 {
        let z = match fog.coord {
            FogCoord::EyeZ => p[2].abs(),
            FogCoord::EyeDistance => length(p),
        };
        let f = match fog.mode {
            FogMode::Linear if fog.start == fog.end => f32::from(u8::from(z <= fog.end)),
            FogMode::Linear => (fog.end - z) * self.fog_inv_range,
            FogMode::Exp => (-fog.density * z).exp(),
            FogMode::Exp2 => {
                let dz = fog.density * z;
                (-dz * dz).exp()
            }
            FogMode::DepthCue => {
                let (sf, sb) = (fog.front_scale, fog.back_scale);
                let s0 = sb + (z - fog.end) * (sf - sb) / (fog.start - fog.end);
                return s0.clamp(sf.min(sb), sf.max(sb));
            }
        };
        clamp01(f)
    }
}

fn prepare_light(light: &Light) -> PreparedLight {
    let pos = light.position.map(f64::from);
    let directional = light.is_directional();
    let position = if directional {
        [pos[0], pos[1], pos[2]].map(|c| c as f32)
    } else {
        [pos[0], pos[1], pos[2]].map(|c| (c / pos[3]) as f32)
    };
    let (cutoff, exponent) = match &light.warn {
        Some(w) => (w.cone_deg.map_or(180.0, f64::from), Some(w.exponent)),
        None if light.spot_cutoff != 180.0 => {
            (f64::from(light.spot_cutoff), Some(light.spot_exponent))
        }
        None => (180.0, None),
    };
    // cos(90°) is exactly 0 (cos(π/2) rounds to 6e-17, which would move the
    // boundary off the light's plane); computed in float64, then rounded.
    let cos_cutoff = (cutoff != 180.0).then(|| {
        if cutoff == 90.0 {
            0.0
        } else {
            cutoff.to_radians().cos() as f32
        }
    });
    PreparedLight {
        light: *light,
        position,
        directional,
        spot_direction: unit(light.spot_direction),
        cos_cutoff,
        exponent,
    }
}

/// 1 without a cone; 0 outside it (boundary inside); else `dot⁺ ^ s_rl`.
fn spot(l: &PreparedLight, vp: V3) -> f32 {
    let Some(exponent) = l.exponent else {
        return 1.0;
    };
    let cos_spot = dot(scale(vp, -1.0), l.spot_direction);
    if l.cos_cutoff.is_some_and(|c| cos_spot < c) {
        return 0.0;
    }
    pow_gl(cos_spot.clamp(0.0, 1.0), exponent)
}

/// `1 / (k0 + k1 d + k2 d²)`, capped at [`MAX_ATTENUATION`].
fn attenuation(light: &Light, d: f32) -> f32 {
    let [k0, k1, k2] = light.attenuation;
    let denominator = k0 + k1 * d + k2 * d * d;
    let cap = MAX_ATTENUATION as f32;
    let att = if denominator > 1.0 / cap {
        1.0 / denominator
    } else {
        cap
    };
    if light.attenuation_clamp {
        att.min(1.0)
    } else {
        att
    }
}

/// `x ^ e` with `x ^ 0 = 1` (and negative exponents as 0).
fn pow_gl(x: f32, e: f32) -> f32 {
    if e <= 0.0 {
        1.0
    } else {
        x.powf(e)
    }
}

/// `v / |v|` after scaling by the largest component; zero for a vector whose
/// components are all below the smallest normal float32 (`unit(0) = 0`).
fn unit(v: V3) -> V3 {
    let largest = v.iter().fold(0.0f32, |m, c| m.max(c.abs()));
    if largest >= f32::MIN_POSITIVE {
        let w = scale(v, 1.0 / largest);
        scale(w, 1.0 / dot(w, w).sqrt())
    } else {
        [0.0; 3]
    }
}

/// `|v|`, scaled by the largest component so it neither overflows nor underflows.
fn length(v: V3) -> f32 {
    let largest = v.iter().fold(0.0f32, |m, c| m.max(c.abs()));
    if largest >= f32::MIN_POSITIVE {
        let w = scale(v, 1.0 / largest);
        largest * dot(w, w).sqrt()
    } else {
        0.0
    }
}

fn rgb(c: [f32; 4]) -> V3 {
    [c[0], c[1], c[2]]
}

fn clamp01(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

fn clamp3(c: V3) -> V3 {
    c.map(clamp01)
}

fn saturate(c: V3) -> V3 {
    c.map(|x| x.clamp(-SATURATE, SATURATE))
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn mul(a: V3, b: V3) -> V3 {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

fn scale(v: V3, s: f32) -> V3 {
    [v[0] * s, v[1] * s, v[2] * s]
}
