// Constants that both Rust and GLSL need, defined once here. `build.rs`
// `include!`s this file and passes every entry of `SHADER_DEFINES` to shaderc
// as a macro, so the shaders never restate a number.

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
/// Tiled lighting pass: a tile with more lights than this walks its list
/// four lights per loop iteration (llvmpipe ends a shader's loops after 65535
/// iterations in all); compiled in only for passes built for more lights.
pub const TILE_QUAD_THRESHOLD: u32 = 1 << 15;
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

/// Every (name, value) pair handed to shaderc as `#define NAME value`.
pub const SHADER_DEFINES: &[(&str, u32)] = &[
    ("SHADE_GROUP_X", SHADE_GROUP_X),
    ("SHADE_GROUP_Y", SHADE_GROUP_Y),
    ("MAX_GL_LIGHTS", MAX_GL_LIGHTS),
    ("MAX_MANY_LIGHTS", MAX_MANY_LIGHTS),
    ("TILE_SIZE", TILE_SIZE),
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
];
