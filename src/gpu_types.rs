//! `#[repr(C)]` twins of the structs in `glsl/shared/types.glsl`, with size
//! assertions. Only 4-byte scalars in 16-byte groups, so std140 and std430
//! agree and there is no implicit padding.
use bytemuck::{Pod, Zeroable};

/// One GL light prepared for the lighting pass (eye space).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    /// GL_AMBIENT.
    pub ambient: [f32; 4],
    /// GL_DIFFUSE.
    pub diffuse: [f32; 4],
    /// GL_SPECULAR.
    pub specular: [f32; 4],
    /// Eye-space position (w = 0: directional).
    pub position: [f32; 4],
    /// xyz: unit spot direction; w: cos(cutoff).
    pub spot_direction: [f32; 4],
    /// k0, k1, k2, spot exponent.
    pub attenuation: [f32; 4],
    /// x: 1 for a spot or Warn light (a directional factor applies);
    /// y: sin²(cutoff); z: many-light cut-off radius; w: flags (1 cone,
    /// 2 clamped attenuation, 4 flaps).
    pub spot: [f32; 4],
    /// Warn flaps: world-space lower corner (−inf: open side).
    pub flap_min: [f32; 4],
    /// Warn flaps: world-space upper corner (+inf: open side).
    pub flap_max: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuLight>() == 144);

/// Scene-wide inputs of the lighting pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct ShadeGlobals {
    /// GL_LIGHT_MODEL_AMBIENT.
    pub scene_ambient: [f32; 4],
    /// Background color.
    pub background: [f32; 4],
    /// GL_FOG_COLOR.
    pub fog_color: [f32; 4],
    /// start, end, density, 1 / (end - start).
    pub fog_params: [f32; 4],
    /// light count, local viewer, two side, color control.
    pub model: [u32; 4],
    /// fog mode, fog coordinate, width, height.
    pub fog_mode: [u32; 4],
    /// Many-light mode: light count, mask words per tile, tiles across,
    /// summary words per tile.
    pub many: [u32; 4],
    /// x: specular model (0 Blinn, 1 Phong).
    pub ext: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<ShadeGlobals>() == 128);

/// The lighting pass's uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct ShadeUniforms {
    /// Scene-wide inputs.
    pub globals: ShadeGlobals,
    /// The lights; `globals.model[0]` of them are used.
    pub lights: [GpuLight; crate::shader_defs::MAX_GL_LIGHTS as usize],
    /// Clip to eye space (column-major), for positions rebuilt from depth.
    pub inv_projection: [f32; 16],
    /// Eye to world space (column-major), for Warn flaps.
    pub eye_to_world: [f32; 16],
}
const _: () = assert!(std::mem::size_of::<ShadeUniforms>() == 128 + 8 * 144 + 2 * 64);

/// One GL material face.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuMaterial {
    /// GL_AMBIENT.
    pub ambient: [f32; 4],
    /// GL_DIFFUSE.
    pub diffuse: [f32; 4],
    /// GL_SPECULAR.
    pub specular: [f32; 4],
    /// GL_EMISSION.
    pub emission: [f32; 4],
    /// x: GL_SHININESS.
    pub params: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 80);

/// Front and back material of one glTF material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuMaterialPair {
    /// Front face.
    pub front: GpuMaterial,
    /// Back face.
    pub back: GpuMaterial,
}
const _: () = assert!(std::mem::size_of::<GpuMaterialPair>() == 160);

/// The G-buffer pass's uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GbufGlobals {
    /// Eye to clip space (column-major).
    pub projection: [f32; 16],
    /// two side, color material on, color material face, color material mode.
    pub flags: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GbufGlobals>() == 80);

/// Push constants of one G-buffer draw.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct DrawConstants {
    /// Object to eye space (column-major), composed in float64.
    pub model_view: [f32; 16],
    /// Columns of the normal matrix (xyz used).
    pub normal_matrix: [[f32; 4]; 3],
    /// material index, has vertex colors, has texture, unused.
    pub draw: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<DrawConstants>() == 128);

/// One vertex as the G-buffer pass reads it (a single interleaved stream).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal.
    pub normal: [f32; 3],
    /// Vertex color (COLOR_0), or (1,1,1,1).
    pub color: [f32; 4],
    /// Texture coordinate, or (0,0).
    pub uv: [f32; 2],
}
const _: () = assert!(std::mem::size_of::<Vertex>() == 48);
