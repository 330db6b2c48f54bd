// Structs and bindings shared by the host and the shaders. Mirrored in
// src/gpu_types.rs (#[repr(C)] twins with size asserts); binding numbers and
// limits come from src/shader_defs.rs as macros. Only vec4/uvec4/mat4 members,
// so std140 and std430 give the same layout.

// One GL light, prepared on the host (eye space; unit spot direction).
struct GpuLight {
    vec4 ambient;
    vec4 diffuse;
    vec4 specular;
    vec4 position;        // eye space; w == 0: directional, xyz towards the light
    vec4 spot_direction;  // xyz: unit spot direction; w: cos(cutoff) (computed in f64)
    vec4 attenuation;     // x, y, z: k0, k1, k2; w: spot exponent
    vec4 spot;            // x: 1 for a spot light (cutoff != 180); y: sin^2(cutoff) (f64)
};

struct ShadeGlobals {
    vec4 scene_ambient;
    vec4 background;
    vec4 fog_color;
    vec4 fog_params;      // start, end, density, 1 / (end - start) (computed in f64)
    uvec4 model;          // light count, local viewer, two side, color control (0 single, 1 separate)
    uvec4 fog_mode;       // x: 0 none, 1 linear, 2 exp, 3 exp2; y: 0 eye_z, 1 eye distance; z, w: width, height
};

// One GL material face.
struct GpuMaterial {
    vec4 ambient;
    vec4 diffuse;
    vec4 specular;
    vec4 emission;
    vec4 params;          // x: shininess
};

struct GpuMaterialPair {
    GpuMaterial front;
    GpuMaterial back;
};

struct GbufGlobals {
    mat4 projection;
    uvec4 flags;          // x: two side, y: color material on, z: face (0 front, 1 back, 2 both), w: mode
};

// Color material modes (GbufGlobals.flags.w).
#define CM_AMBIENT 0u
#define CM_DIFFUSE 1u
#define CM_SPECULAR 2u
#define CM_EMISSION 3u
#define CM_AMBIENT_AND_DIFFUSE 4u
#define CM_FACE_FRONT 0u
#define CM_FACE_BACK 1u
#define CM_FACE_BOTH 2u

#define FOG_NONE 0u
#define FOG_LINEAR 1u
#define FOG_EXP 2u
#define FOG_EXP2 3u

// G-buffer attachments. The host passes the layout of a pipeline variant as
// GBUFFER_CHANNELS and one GB_<CHANNEL> index per channel it has (see
// src/renderer/features.rs); without them (the build-time check compile) the
// exact, general layout applies:
//   0: eye-space position xyz, facing code (FACING_*), plus 4 x material index
//      when MATERIAL_TABLE is 1
//   1: eye-space normal xyz (interpolated, not normalized), shininess
//   2: ambient   3: diffuse (alpha = output alpha)   4: specular   5: emission
//   6: base color texel (1,1,1,1 when untextured)
#ifndef GBUFFER_CHANNELS
#define GBUFFER_CHANNELS 7
#define GB_POSITION 0
#define GB_NORMAL 1
#define GB_AMBIENT 2
#define GB_DIFFUSE 3
#define GB_SPECULAR 4
#define GB_EMISSION 5
#define GB_TEXEL 6
#define MATERIAL_TABLE 0
#define F_TEXTURE 1
#endif
