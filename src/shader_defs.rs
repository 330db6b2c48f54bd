// Constants that both Rust and GLSL need, defined once here. `build.rs`
// `include!`s this file and passes every entry of `shader_macros()` to
// shaderc as a macro (so does the run-time compiler, `renderer::shaders`), so
// the shaders never restate a number; `tests` below checks that no shader
// defines one of these names itself and that every one is used.

/// Compute workgroup width of the lighting pass.
pub const SHADE_GROUP_X: u32 = 8;
/// Compute workgroup height of the lighting pass.
pub const SHADE_GROUP_Y: u32 = 8;
/// Number of lights in GL mode (GL_LIGHT0..7).
pub const MAX_GL_LIGHTS: u32 = 8;
/// Most lights in many-light mode.
pub const MAX_MANY_LIGHTS: u32 = 1 << 17;
/// Tile side of the tiled many-light pass, in pixels (one workgroup per tile).
pub const TILE_SIZE: u32 = 16;
/// Tiled lighting pass: a tile with a slice of more lights than this is lit
/// by a second pipeline that walks its lists four lights per loop iteration
/// (llvmpipe ends a shader's loops after 65535 iterations in all); built only
/// for passes built for more lights.
pub const TILE_QUAD_THRESHOLD: u32 = 1 << 15;
/// Tiled many-light mode: super-tile side, in tiles (the culling pass's
/// first level tests every light against each super-tile's box, the tiles
/// only the lights of their super-tile).
pub const SUPER_TILE: u32 = 4;
/// Tiled many-light mode: the most depth slices per tile (each with its own
/// light mask); a power of two.
pub const MAX_TILE_SLICES: u32 = 4;
/// Tiled many-light mode: the shared-memory words the lighting pass may give
/// the slices' masks and summary words (14 KiB: with the rest, inside the
/// 16 KiB every Vulkan device has); passes built for more lights get fewer
/// slices (`renderer::pack::tile_slices`).
pub const TILE_SLICE_SHARED_WORDS: u32 = 3584;
/// Tiled many-light mode: words at the start of each tile's lists (the depth
/// range of its pixels, float bits; the most lights any of its slices holds).
pub const TILE_HEADER_WORDS: u32 = 3;
/// Number of color attachments of the exact (32-bit float) G-buffer.
pub const GBUFFER_COLOR_ATTACHMENTS: u32 = 7;

/// Lighting pass: descriptor binding of the uniform block (globals + lights).
pub const BINDING_SHADE_UNIFORMS: u32 = 0;
/// Lighting pass: the G-buffer, sampled (an array of combined image samplers,
/// `GBUFFER_COLOR_ATTACHMENTS` at one binding).
pub const BINDING_SHADE_GBUFFER0: u32 = 1;
/// Lighting pass: output storage image binding.
pub const BINDING_SHADE_OUTPUT: u32 = BINDING_SHADE_GBUFFER0 + 1;

/// Lighting pass: the material table (a uniform texel buffer, RGBA32F) of
/// pipelines that store a material index per pixel.
pub const BINDING_SHADE_MATERIALS: u32 = BINDING_SHADE_OUTPUT + 1;
/// Lighting pass: the depth buffer (sampled) of pipelines that rebuild
/// positions from depth.
pub const BINDING_SHADE_DEPTH: u32 = BINDING_SHADE_MATERIALS + 1;
/// Lighting pass, many-light mode: the lights (a uniform texel buffer,
/// RGBA32F, `LIGHT_TEXELS` texels per light).
pub const BINDING_SHADE_LIGHTS: u32 = BINDING_SHADE_DEPTH + 1;
/// Lighting and culling passes, tiled mode: the per-tile light masks (a
/// storage buffer).
pub const BINDING_SHADE_TILES: u32 = BINDING_SHADE_LIGHTS + 1;
/// Texels per light in many-light mode (the nine vec4 of `GpuLight`).
pub const LIGHT_TEXELS: u32 = 9;
/// Texels per material pair in the table: front then back, five each
/// (ambient, diffuse, specular, emission, (shininess, 0, 0, 0)).
pub const MATERIAL_TABLE_TEXELS: u32 = 10;

/// G-buffer pass: descriptor binding of the uniform block (set 0).
pub const BINDING_GBUF_GLOBALS: u32 = 0;
/// G-buffer pass: descriptor binding of the material storage buffer (set 0).
pub const BINDING_GBUF_MATERIALS: u32 = 1;
/// G-buffer pass: descriptor binding of the base color texture (set 1).
pub const BINDING_GBUF_TEXTURE: u32 = 0;

/// Facing code stored in the G-buffer: no geometry at this pixel.
pub const FACING_BACKGROUND: u32 = 0;
/// Facing code stored in the G-buffer: front face.
pub const FACING_FRONT: u32 = 1;
/// Facing code stored in the G-buffer: back face.
pub const FACING_BACK: u32 = 2;

/// Tiled culling pass: shared words per corner of a tile's eye-space box
/// (one per axis; `cull.comp` keeps a min and a max corner).
pub const CULL_BOX_WORDS: u32 = 3;

/// `MANY_LIGHTS` (light mode of a pipeline variant): GL mode, eight uniform slots.
pub const MANY_LIGHTS_GL: u32 = 0;
/// `MANY_LIGHTS`: many lights, every light at every pixel.
pub const MANY_LIGHTS_BRUTE: u32 = 1;
/// `MANY_LIGHTS`: many lights with the tiled culling pass.
pub const MANY_LIGHTS_TILED: u32 = 2;

/// `GpuLight.spot.w` flag: the light has a cone.
pub const LIGHT_CONE: u32 = 1;
/// `GpuLight.spot.w` flag: the lecture notes' clamped attenuation.
pub const LIGHT_CLAMP: u32 = 2;
/// `GpuLight.spot.w` flag: Warn flaps bound the light.
pub const LIGHT_FLAPS: u32 = 4;

/// Light kind bit (specialization masks): positional (w != 0).
pub const KIND_POSITIONAL: u32 = 1;
/// Light kind bit: a spot or Warn light (a directional factor applies).
pub const KIND_SPOT: u32 = 2;
/// Light kind bit: positional with an attenuation other than (1, 0, 0).
pub const KIND_ATTENUATED: u32 = 4;

/// Fog mode code (`ShadeGlobals.fog_mode.x`, `SPEC_FOG_MODE`): no fog.
pub const FOG_NONE: u32 = 0;
/// Fog mode code: GL_LINEAR.
pub const FOG_LINEAR: u32 = 1;
/// Fog mode code: GL_EXP.
pub const FOG_EXP: u32 = 2;
/// Fog mode code: GL_EXP2.
pub const FOG_EXP2: u32 = 3;
/// Fog mode code: the lecture notes' depth cueing.
pub const FOG_DEPTH_CUE: u32 = 4;
/// Fog coordinate code (`ShadeGlobals.fog_mode.y`, `SPEC_FOG_COORD`): |z_eye|.
pub const FOG_COORD_EYE_Z: u32 = 0;
/// Fog coordinate code: the eye distance.
pub const FOG_COORD_EYE_DISTANCE: u32 = 1;

/// Color material mode (`GbufGlobals.flags.w`): GL_AMBIENT.
pub const CM_AMBIENT: u32 = 0;
/// Color material mode: GL_DIFFUSE.
pub const CM_DIFFUSE: u32 = 1;
/// Color material mode: GL_SPECULAR.
pub const CM_SPECULAR: u32 = 2;
/// Color material mode: GL_EMISSION.
pub const CM_EMISSION: u32 = 3;
/// Color material mode: GL_AMBIENT_AND_DIFFUSE.
pub const CM_AMBIENT_AND_DIFFUSE: u32 = 4;
/// Color material face (`GbufGlobals.flags.z`): GL_FRONT.
pub const CM_FACE_FRONT: u32 = 0;
/// Color material face: GL_BACK.
pub const CM_FACE_BACK: u32 = 1;
/// Color material face: GL_FRONT_AND_BACK.
pub const CM_FACE_BOTH: u32 = 2;

/// G-buffer position encodings (`POS_FMT`; `variant::PositionFormat`):
/// float32, float16, rebuilt from the depth buffer.
pub const POS_FMT_F32: u32 = 0;
/// See [`POS_FMT_F32`].
pub const POS_FMT_F16: u32 = 1;
/// See [`POS_FMT_F32`].
pub const POS_FMT_DEPTH: u32 = 2;
/// G-buffer normal encodings (`NRM_FMT`; `variant::NormalFormat`): float32,
/// float16, octahedral in 16 or 8 bits per component.
pub const NRM_FMT_F32: u32 = 0;
/// See [`NRM_FMT_F32`].
pub const NRM_FMT_F16: u32 = 1;
/// See [`NRM_FMT_F32`].
pub const NRM_FMT_OCT16: u32 = 2;
/// See [`NRM_FMT_F32`].
pub const NRM_FMT_OCT8: u32 = 3;
/// How powers are evaluated (`MATH_MODE`; `variant::ShaderMath`): exactly,
/// as `exp2(e · log2 x)`, or by Schlick's approximation.
pub const MATH_EXACT: u32 = 0;
/// See [`MATH_EXACT`].
pub const MATH_EXP2: u32 = 1;
/// See [`MATH_EXACT`].
pub const MATH_SCHLICK: u32 = 2;

/// The lighting pass keeps products of colors within `±COLOR_RANGE`, so
/// that colors whose products overflow saturate instead of becoming
/// infinite (and `inf - inf` never happens).
pub const COLOR_RANGE: f32 = 1e37;
/// The floor of the attenuation denominator the lighting pass divides by.
pub const MIN_ATTENUATION_DENOMINATOR: f32 = 1e-30;
/// The smallest normal float32 (`f32::MIN_POSITIVE`): below it the lighting
/// pass treats a vector's largest magnitude as zero.
pub const FLT_MIN_NORMAL: f32 = f32::MIN_POSITIVE;
/// The largest finite float32 (`f32::MAX`).
pub const FLT_MAX: f32 = f32::MAX;
/// The culling pass's relative margin on a light's cut-off radius: it drops
/// a light from a box only where the light's distance to the box exceeds
/// `radius * (1 + CULL_DISTANCE_MARGIN)`, so that no light the lighting
/// pass's own distance test may keep on a conformant device is dropped
/// (docs/many-lights.md; `deferlight_verify` tests it under the precision
/// table).
pub const CULL_DISTANCE_MARGIN: f32 = 1e-5;
/// Below this squared length (2^-36: a length of 2^-18, about 3.8e-6) the
/// lighting pass takes the half vector's sum `VP + VE` of two unit vectors
/// as zero: at `VP = -VE` each carries a few ULP of rounding that the
/// specification allows any device (its inverse square root alone 2 ULP),
/// so a sum that short has no direction a device could know, and the
/// reference's convention `unit(0) = 0` applies (docs/precision.md).
pub const HALF_VECTOR_NOISE: f32 = 1.0 / 68_719_476_736.0;

/// Every (name, value) pair handed to shaderc as `#define NAME value` (an
/// int literal: sizes, binding numbers, and values `#if` tests).
pub const SHADER_DEFINES: &[(&str, u32)] = &[
    ("SHADE_GROUP_X", SHADE_GROUP_X),
    ("SHADE_GROUP_Y", SHADE_GROUP_Y),
    ("MAX_GL_LIGHTS", MAX_GL_LIGHTS),
    ("MAX_MANY_LIGHTS", MAX_MANY_LIGHTS),
    ("TILE_SIZE", TILE_SIZE),
    ("SUPER_TILE", SUPER_TILE),
    ("TILE_QUAD_THRESHOLD", TILE_QUAD_THRESHOLD),
    ("BINDING_SHADE_LIGHTS", BINDING_SHADE_LIGHTS),
    ("BINDING_SHADE_TILES", BINDING_SHADE_TILES),
    ("LIGHT_TEXELS", LIGHT_TEXELS),
    ("GBUFFER_COLOR_ATTACHMENTS", GBUFFER_COLOR_ATTACHMENTS),
    ("BINDING_SHADE_UNIFORMS", BINDING_SHADE_UNIFORMS),
    ("BINDING_SHADE_GBUFFER0", BINDING_SHADE_GBUFFER0),
    ("BINDING_SHADE_OUTPUT", BINDING_SHADE_OUTPUT),
    ("BINDING_SHADE_MATERIALS", BINDING_SHADE_MATERIALS),
    ("BINDING_SHADE_DEPTH", BINDING_SHADE_DEPTH),
    ("MATERIAL_TABLE_TEXELS", MATERIAL_TABLE_TEXELS),
    ("BINDING_GBUF_GLOBALS", BINDING_GBUF_GLOBALS),
    ("BINDING_GBUF_MATERIALS", BINDING_GBUF_MATERIALS),
    ("BINDING_GBUF_TEXTURE", BINDING_GBUF_TEXTURE),
    ("FACING_BACKGROUND", FACING_BACKGROUND),
    ("FACING_FRONT", FACING_FRONT),
    ("FACING_BACK", FACING_BACK),
    ("MANY_LIGHTS_GL", MANY_LIGHTS_GL),
    ("MANY_LIGHTS_BRUTE", MANY_LIGHTS_BRUTE),
    ("MANY_LIGHTS_TILED", MANY_LIGHTS_TILED),
    ("POS_FMT_F32", POS_FMT_F32),
    ("POS_FMT_DEPTH", POS_FMT_DEPTH),
    ("NRM_FMT_F32", NRM_FMT_F32),
    ("NRM_FMT_F16", NRM_FMT_F16),
    ("NRM_FMT_OCT16", NRM_FMT_OCT16),
    ("NRM_FMT_OCT8", NRM_FMT_OCT8),
    ("MATH_EXACT", MATH_EXACT),
    ("MATH_EXP2", MATH_EXP2),
    ("MATH_SCHLICK", MATH_SCHLICK),
];

/// Every (name, value) pair handed to shaderc as `#define NAME value` with
/// a float literal that reads back as exactly `value`.
pub const SHADER_FLOAT_DEFINES: &[(&str, f32)] = &[
    ("COLOR_RANGE", COLOR_RANGE),
    ("MIN_ATTENUATION_DENOMINATOR", MIN_ATTENUATION_DENOMINATOR),
    ("FLT_MIN_NORMAL", FLT_MIN_NORMAL),
    ("FLT_MAX", FLT_MAX),
    ("HALF_VECTOR_NOISE", HALF_VECTOR_NOISE),
    ("CULL_DISTANCE_MARGIN", CULL_DISTANCE_MARGIN),
];

/// Every (name, value) pair handed to shaderc as `#define NAME valueu` (a
/// uint literal): codes and flags the shaders compare with uint fields.
pub const SHADER_UINT_DEFINES: &[(&str, u32)] = &[
    ("CULL_BOX_WORDS", CULL_BOX_WORDS),
    ("TILE_HEADER_WORDS", TILE_HEADER_WORDS),
    ("LIGHT_CONE", LIGHT_CONE),
    ("LIGHT_CLAMP", LIGHT_CLAMP),
    ("LIGHT_FLAPS", LIGHT_FLAPS),
    ("KIND_POSITIONAL", KIND_POSITIONAL),
    ("KIND_SPOT", KIND_SPOT),
    ("KIND_ATTENUATED", KIND_ATTENUATED),
    ("FOG_NONE", FOG_NONE),
    ("FOG_LINEAR", FOG_LINEAR),
    ("FOG_EXP", FOG_EXP),
    ("FOG_EXP2", FOG_EXP2),
    ("FOG_DEPTH_CUE", FOG_DEPTH_CUE),
    ("FOG_COORD_EYE_Z", FOG_COORD_EYE_Z),
    ("FOG_COORD_EYE_DISTANCE", FOG_COORD_EYE_DISTANCE),
    ("CM_AMBIENT", CM_AMBIENT),
    ("CM_DIFFUSE", CM_DIFFUSE),
    ("CM_SPECULAR", CM_SPECULAR),
    ("CM_EMISSION", CM_EMISSION),
    ("CM_AMBIENT_AND_DIFFUSE", CM_AMBIENT_AND_DIFFUSE),
    ("CM_FACE_FRONT", CM_FACE_FRONT),
    ("CM_FACE_BACK", CM_FACE_BACK),
    ("CM_FACE_BOTH", CM_FACE_BOTH),
];

/// Every macro of [`SHADER_DEFINES`], [`SHADER_UINT_DEFINES`] and
/// [`SHADER_FLOAT_DEFINES`] as (name, value text), in the form shaderc
/// receives it. A float's text is the shortest that reads back as the same
/// float32 (`{:e}`).
pub fn shader_macros() -> Vec<(&'static str, String)> {
    let ints = SHADER_DEFINES.iter().map(|(n, v)| (*n, v.to_string()));
    let uints = SHADER_UINT_DEFINES
        .iter()
        .map(|(n, v)| (*n, format!("{v}u")));
    let floats = SHADER_FLOAT_DEFINES
        .iter()
        .map(|(n, v)| (*n, format!("{v:e}")));
    ints.chain(uints).chain(floats).collect()
}

#[cfg(test)]
#[path = "shader_defs_tests.rs"]
mod tests;
