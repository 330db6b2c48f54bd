//! CPU packing of what the shaders read: lights, the lighting pass's
//! uniforms, the G-buffer pass's globals and the material table. Pure
//! functions of the lighting model's types (no Vulkan), so they are tested on
//! the CPU. Every code the shaders compare against comes from
//! [`crate::shader_defs`].
use crate::error::{Error, Result};
use crate::gpu_types::{GbufGlobals, GpuLight, GpuMaterial, GpuMaterialPair};
use crate::gpu_types::{ShadeGlobals, ShadeUniforms};
use crate::lighting::{cutoff, ColorControl, Culling, FogCoord, FogMode, Light, LightingParams};
use crate::lighting::{Material, SpecularModel};
use crate::scene::{ColorMaterial, ColorMaterialMode, MaterialFace};
use crate::shader_defs as defs;

/// The shaders' code of a fog mode (`FOG_*`).
pub fn fog_mode_code(mode: Option<FogMode>) -> u32 {
    match mode {
        None => defs::FOG_NONE,
        Some(FogMode::Linear) => defs::FOG_LINEAR,
        Some(FogMode::Exp) => defs::FOG_EXP,
        Some(FogMode::Exp2) => defs::FOG_EXP2,
        Some(FogMode::DepthCue) => defs::FOG_DEPTH_CUE,
    }
}

/// The shaders' code of a fog coordinate (`FOG_COORD_*`; no fog: eye z).
pub fn fog_coord_code(coord: Option<FogCoord>) -> u32 {
    match coord {
        None | Some(FogCoord::EyeZ) => defs::FOG_COORD_EYE_Z,
        Some(FogCoord::EyeDistance) => defs::FOG_COORD_EYE_DISTANCE,
    }
}

/// The shaders' light mode (`MANY_LIGHTS_*`).
pub fn light_mode_code(many: Option<Culling>) -> u32 {
    match many {
        None => defs::MANY_LIGHTS_GL,
        Some(Culling::Brute) => defs::MANY_LIGHTS_BRUTE,
        Some(Culling::Tiled) => defs::MANY_LIGHTS_TILED,
    }
}

/// Light `i` as the shaders read it: values that need more than float32 (the
/// cosine of the cutoff, the unit spot direction, xyz / w) computed in float64.
/// `radius` is the many-light cut-off radius (stored in `spot.z`).
pub fn gpu_light(i: usize, l: &Light, radius: f32) -> Result<GpuLight> {
    // Positional lights: xyz / w in float64, so a tiny or huge w cannot
    // overflow in the shader; the shader then sees w = 1.
    let position = if l.is_directional() {
        l.position
    } else {
        let w = l.position[3] as f64;
        let p = [0, 1, 2].map(|k| (l.position[k] as f64 / w) as f32);
        if p.iter().any(|c| !c.is_finite()) {
            return Err(Error::invalid(
                format!("lighting.lights[{i}].position"),
                format!(
                    "xyz / w = ({}, {}, {}) / {w} does not fit float32",
                    l.position[0], l.position[1], l.position[2]
                ),
            ));
        }
        [p[0], p[1], p[2], 1.0]
    };
    // GL spot: its cone and exponent. Warn: its exponent, optional cone and flaps.
    let (is_spot, cone_deg, exponent) = match &l.warn {
        Some(w) => (true, w.cone_deg.unwrap_or(180.0), w.exponent),
        None => (l.spot_cutoff != 180.0, l.spot_cutoff, l.spot_exponent),
    };
    let has_cone = is_spot && cone_deg != 180.0;
    let has_flaps = l.warn.is_some_and(|w| w.has_flaps());
    let flags = flag(has_cone, defs::LIGHT_CONE)
        | flag(l.attenuation_clamp, defs::LIGHT_CLAMP)
        | flag(has_flaps, defs::LIGHT_FLAPS);
    let flap = |k: usize, side: usize| match l.warn.and_then(|w| w.flaps[k]) {
        Some(f) => f[side],
        None if side == 0 => f32::NEG_INFINITY,
        None => f32::INFINITY,
    };
    let (dir, cos_cutoff, sin2_cutoff) = spot_cone(l.spot_direction, cone_deg);
    Ok(GpuLight {
        ambient: l.ambient,
        diffuse: l.diffuse,
        specular: l.specular,
        position,
        spot_direction: [dir[0], dir[1], dir[2], cos_cutoff],
        attenuation: [
            l.attenuation[0],
            l.attenuation[1],
            l.attenuation[2],
            exponent,
        ],
        spot: [is_spot as u32 as f32, sin2_cutoff, radius, flags as f32],
        flap_min: [flap(0, 0), flap(1, 0), flap(2, 0), 0.0],
        flap_max: [flap(0, 1), flap(1, 1), flap(2, 1), 0.0],
    })
}

fn flag(on: bool, bit: u32) -> u32 {
    if on {
        bit
    } else {
        0
    }
}

/// The unit spot direction, cos(cutoff) and sin²(cutoff), in float64.
fn spot_cone(direction: [f32; 3], cone_deg: f32) -> ([f32; 3], f32, f32) {
    let d = direction.map(f64::from);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let dir = if len > 0.0 {
        d.map(|c| (c / len) as f32)
    } else {
        [0.0; 3]
    };
    // cos(90°) is exactly 0 (float64 cos(π/2) is 6e-17, which would move
    // the cone's boundary off the light's plane).
    let cutoff = (cone_deg as f64).to_radians();
    let cos_cutoff = if cone_deg == 90.0 {
        0.0
    } else {
        cutoff.cos() as f32
    };
    let sin2_cutoff = (cutoff.sin() * cutoff.sin()) as f32;
    (dir, cos_cutoff, sin2_cutoff)
}

/// The many-light mode's light buffer contents: every light with its cut-off
/// radius at `epsilon` (float64, rounded up to float32; +inf where the light
/// is never culled).
pub fn many_lights(lights: &[Light], epsilon: f64) -> Result<Vec<GpuLight>> {
    let radii = cutoff::radii(lights, epsilon);
    lights
        .iter()
        .zip(radii)
        .enumerate()
        .map(|(i, (l, r))| gpu_light(i, l, cutoff::radius_f32(r)))
        .collect()
}

/// Prepares the uniform block of GL mode (at most
/// [`defs::MAX_GL_LIGHTS`] lights) for an `extent` pixels output.
pub fn shade_uniforms(params: &LightingParams, extent: [u32; 2]) -> Result<ShadeUniforms> {
    if params.lights.len() > defs::MAX_GL_LIGHTS as usize {
        return Err(Error::Unsupported(format!(
            "{} lights given; GL mode has at most {}",
            params.lights.len(),
            defs::MAX_GL_LIGHTS
        )));
    }
    let mut u = ShadeUniforms::default();
    for (i, (slot, l)) in u.lights.iter_mut().zip(&params.lights).enumerate() {
        *slot = gpu_light(i, l, f32::INFINITY)?;
    }
    u.globals = globals(params, extent);
    Ok(u)
}

/// Tiled mode's tile lists for `lights` lights: mask words per tile (one bit
/// per light) and summary words (one bit per mask word).
pub fn tile_words(lights: u32) -> (u32, u32) {
    let words = lights.div_ceil(32);
    (words, words.div_ceil(32))
}

/// Tiled mode: the depth slices per tile of a pass built for `capacity`
/// lights: the largest power of two up to `MAX_TILE_SLICES` whose masks and
/// summary words fit in `TILE_SLICE_SHARED_WORDS` (at least 1).
pub fn tile_slices(capacity: u32) -> u32 {
    let (words, summary) = tile_words(capacity);
    let mut slices = defs::MAX_TILE_SLICES;
    while slices > 1 && slices * (words + summary) > defs::TILE_SLICE_SHARED_WORDS {
        slices /= 2;
    }
    slices
}

/// Tiled mode: the words of one tile's lists in the tile buffer (the header,
/// then each slice's mask and summary words).
pub fn tile_stride(lights: u32, slices: u32) -> u32 {
    let (words, summary) = tile_words(lights);
    defs::TILE_HEADER_WORDS + slices * (words + summary)
}

/// Many-light mode: what [`many_uniforms`] prepares for one frame.
#[derive(Debug)]
pub struct ManyUniforms {
    /// The uniform block.
    pub uniforms: ShadeUniforms,
    /// The light buffer's contents, in [`spatial_order`].
    pub lights: Vec<GpuLight>,
    /// Which light of the scene each slot of `lights` holds.
    pub order: Vec<u32>,
}

/// Many-light mode: the uniform block and the light buffer contents for a
/// pass built for at most `capacity` lights. The buffer holds the lights in
/// [`spatial_order`]: brute force and tiled both sum them in that order, so
/// they stay bit-identical to each other.
pub fn many_uniforms(
    params: &LightingParams,
    epsilon: f64,
    extent: [u32; 2],
    capacity: u32,
) -> Result<ManyUniforms> {
    let n = params.lights.len();
    if n > capacity as usize {
        return Err(Error::Unsupported(format!(
            "{n} lights given; this lighting pass was built for at most {capacity}"
        )));
    }
    let packed = many_lights(&params.lights, epsilon)?;
    let order = spatial_order(&packed);
    let lights = order.iter().map(|&i| packed[i as usize]).collect();
    let mut u = ShadeUniforms {
        globals: globals(params, extent),
        ..Default::default()
    };
    let (words, summary) = tile_words(n as u32);
    let across = extent[0].div_ceil(defs::TILE_SIZE);
    u.globals.many = [n as u32, words, across, summary];
    Ok(ManyUniforms {
        uniforms: u,
        lights,
        order,
    })
}

/// The order in which the many-light passes hold `lights`: along a Morton
/// (Z-order) curve through their positions, so that lights near each other
/// get nearby indices. A tile's lights then share few mask words, and the
/// lighting pass's walk over them costs its lights rather than its words
/// (docs/experiments/many-lights.md §8). Directional lights and lights with
/// no cut-off come first, in their given order. Each axis is quantized by
/// rank (1024 steps), not by coordinate, so that a far outlier does not
/// crowd the others into one cell. Ties keep the given order, so the order
/// is a pure function of the lights.
pub fn spatial_order(lights: &[GpuLight]) -> Vec<u32> {
    let placed: Vec<usize> = (0..lights.len())
        .filter(|&i| lights[i].position[3] != 0.0 && lights[i].spot[2].is_finite())
        .collect();
    let mut cell = vec![[0u64; 3]; lights.len()];
    let m = placed.len().max(1) as u64;
    for (axis, _) in [0, 1, 2].iter().enumerate() {
        let mut by_axis = placed.clone();
        by_axis.sort_by(|&a, &b| lights[a].position[axis].total_cmp(&lights[b].position[axis]));
        for (rank, &i) in by_axis.iter().enumerate() {
            cell[i][axis] = rank as u64 * 1024 / m;
        }
    }
    // Bits 0..10 of x spread to every third bit.
    let spread = |mut x: u64| {
        x &= 0x3ff;
        x = (x | (x << 16)) & 0x0300_00ff;
        x = (x | (x << 8)) & 0x0300_f00f;
        x = (x | (x << 4)) & 0x030c_30c3;
        (x | (x << 2)) & 0x0924_9249
    };
    let mut key = vec![0u64; lights.len()];
    for &i in &placed {
        let [x, y, z] = cell[i];
        key[i] = 1 + (spread(x) | spread(y) << 1 | spread(z) << 2);
    }
    let mut order: Vec<u32> = (0..lights.len() as u32).collect();
    order.sort_by_key(|&i| key[i as usize]);
    order
}

/// The scene-wide uniforms (1/(end − start) of fog in float64).
pub fn globals(params: &LightingParams, extent: [u32; 2]) -> ShadeGlobals {
    let m = &params.light_model;
    let (fog_color, fog_params, fog_mode) = match &params.fog {
        None => ([0.0; 4], [0.0; 4], [defs::FOG_NONE, defs::FOG_COORD_EYE_Z]),
        Some(f) => {
            let inv_range = 1.0 / (f.end as f64 - f.start as f64);
            let mode = fog_mode_code(Some(f.mode));
            let coord = fog_coord_code(Some(f.coord));
            // GL clamps the fog color to [0, 1] when it is specified.
            let color = f.color.map(|c| c.clamp(0.0, 1.0));
            let params = if f.mode == FogMode::DepthCue {
                // z_b, s_b, (s_f − s_b) / (z_f − z_b), s_f.
                let (sf, sb) = (f.front_scale as f64, f.back_scale as f64);
                let slope = (sf - sb) / (f.start as f64 - f.end as f64);
                [f.end, f.back_scale, slope as f32, f.front_scale]
            } else {
                [f.start, f.end, f.density, inv_range as f32]
            };
            (color, params, [mode, coord])
        }
    };
    ShadeGlobals {
        scene_ambient: m.ambient,
        background: params.background,
        fog_color,
        fog_params,
        model: [
            params.lights.len() as u32,
            m.local_viewer as u32,
            m.two_side as u32,
            (m.color_control == ColorControl::SeparateSpecular) as u32,
        ],
        fog_mode: [fog_mode[0], fog_mode[1], extent[0], extent[1]],
        many: [0; 4],
        ext: [(m.specular_model == SpecularModel::Phong) as u32, 0, 0, 0],
    }
}

/// The shaders' code of a color material face (`CM_FACE_*`).
pub fn cm_face_code(face: MaterialFace) -> u32 {
    match face {
        MaterialFace::Front => defs::CM_FACE_FRONT,
        MaterialFace::Back => defs::CM_FACE_BACK,
        MaterialFace::FrontAndBack => defs::CM_FACE_BOTH,
    }
}

/// The shaders' code of a color material mode (`CM_*`).
pub fn cm_mode_code(mode: ColorMaterialMode) -> u32 {
    match mode {
        ColorMaterialMode::Ambient => defs::CM_AMBIENT,
        ColorMaterialMode::Diffuse => defs::CM_DIFFUSE,
        ColorMaterialMode::Specular => defs::CM_SPECULAR,
        ColorMaterialMode::Emission => defs::CM_EMISSION,
        ColorMaterialMode::AmbientAndDiffuse => defs::CM_AMBIENT_AND_DIFFUSE,
    }
}

/// The G-buffer pass's uniforms: the projection (column-major), two-sided
/// lighting and color material.
pub fn gbuffer_globals(
    projection: [f32; 16],
    two_side: bool,
    cm: Option<ColorMaterial>,
) -> GbufGlobals {
    GbufGlobals {
        projection,
        flags: [
            two_side as u32,
            cm.is_some() as u32,
            cm.map(|c| cm_face_code(c.face))
                .unwrap_or(defs::CM_FACE_FRONT),
            cm.map(|c| cm_mode_code(c.mode)).unwrap_or(defs::CM_AMBIENT),
        ],
    }
}

/// One material face as the GPU reads it.
pub fn gpu_material(m: &Material) -> GpuMaterial {
    GpuMaterial {
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        emission: m.emission,
        params: [m.shininess, 0.0, 0.0, 0.0],
    }
}

/// The material table: front and back of each (front, back) material, in
/// order; at least one entry (a default pair for a scene without materials).
pub fn material_table<'a>(
    materials: impl IntoIterator<Item = (&'a Material, &'a Material)>,
) -> Vec<GpuMaterialPair> {
    let mut pairs: Vec<GpuMaterialPair> = materials
        .into_iter()
        .map(|(front, back)| GpuMaterialPair {
            front: gpu_material(front),
            back: gpu_material(back),
        })
        .collect();
    if pairs.is_empty() {
        pairs.push(GpuMaterialPair::default());
    }
    pairs
}

#[cfg(test)]
#[path = "pack_tests.rs"]
mod tests;
