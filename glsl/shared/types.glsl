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
    vec4 spot;            // x: 1 for a spot or Warn light (a directional factor applies);
                          // y: sin^2(cutoff) (f64); z: cut-off radius in many-light mode
                          // (+inf: never culled); w: flags LIGHT_CONE | LIGHT_CLAMP | LIGHT_FLAPS
    vec4 flap_min;        // Warn flaps, world space (-inf: open side)
    vec4 flap_max;        // (+inf: open side)
};

// GpuLight.spot.w flags: LIGHT_CONE, LIGHT_CLAMP, LIGHT_FLAPS (src/shader_defs.rs).

struct ShadeGlobals {
    vec4 scene_ambient;
    vec4 background;
    vec4 fog_color;
    vec4 fog_params;      // start, end, density, 1 / (end - start) (computed in f64);
                          // depth cue: z_b, s_b, (s_f - s_b) / (z_f - z_b) (f64), s_f
    uvec4 model;          // light count, local viewer, two side, color control (0 single, 1 separate)
    uvec4 fog_mode;       // x: FOG_NONE .. FOG_DEPTH_CUE; y: FOG_COORD_*; z, w: width, height
    uvec4 many;           // many-light mode: x: light count, y: mask words per tile, z: tiles across, w: summary words per tile
    uvec4 ext;            // x: specular model (0 Blinn half vector, 1 Phong reflection vector)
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
    uvec4 flags;          // x: two side, y: color material on, z: face (CM_FACE_*), w: mode (CM_*)
};

// Color material modes and faces (CM_*) and fog codes (FOG_*) come from
// src/shader_defs.rs.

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
#define GBUFFER_CHANNELS GBUFFER_COLOR_ATTACHMENTS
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

// Encodings (src/renderer/features.rs, Variant): position 0 f32, 1 f16 (both
// with the code in w), 2 rebuilt from depth (+ a code channel); normal 0 f32, 1 f16,
// 2 octahedral 2 x 16-bit unorm, 3 octahedral 2 x 8-bit unorm; materials as
// 8-bit unorm colors when MAT_UNORM8 is 1; shininess in its own channel when
// SEPARATE_SHININESS is 1; powers 0 exact, 1 exp2/log2, 2 Schlick.
// Light mode: MANY_LIGHTS_GL (eight uniform slots), MANY_LIGHTS_BRUTE (many
// lights by brute force), MANY_LIGHTS_TILED (many lights with tiled culling).
#ifndef MANY_LIGHTS
#define MANY_LIGHTS MANY_LIGHTS_GL
#endif
// Tiled mode's shared-memory light masks: words per mask, summary words (one
// bit per mask word) and depth slices per tile (one mask each). The host
// sizes them for the scene's light count.
#ifndef MANY_MASK_WORDS
#define MANY_MASK_WORDS (MAX_MANY_LIGHTS / 32u)
#define MANY_SUMMARY_WORDS (MAX_MANY_LIGHTS / 1024u)
#define MANY_QUAD 1
#define MANY_SLICES 1u
#endif
#ifndef SHADE_QUAD_PASS
#define SHADE_QUAD_PASS 0
#endif

#ifndef POS_FMT
#define POS_FMT POS_FMT_F32
#define NRM_FMT NRM_FMT_F32
#define MAT_UNORM8 0
#define SEPARATE_SHININESS 0
#define MATH_MODE MATH_EXACT
#endif

// Octahedral normal encoding (Meyer et al. 2010) into [0, 1]^2.
vec2 oct_encode(vec3 n) {
    float s = abs(n.x) + abs(n.y) + abs(n.z);
    if (s == 0.0) return vec2(0.5);  // a zero normal has no direction: +Z
    n /= s;
    vec2 e = n.z >= 0.0 ? n.xy : (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    return e * 0.5 + 0.5;
}

vec3 oct_decode(vec2 e) {
    vec2 f = e * 2.0 - 1.0;
    vec3 n = vec3(f, 1.0 - abs(f.x) - abs(f.y));
    float t = max(-n.z, 0.0);
    n.x += n.x >= 0.0 ? -t : t;
    n.y += n.y >= 0.0 ? -t : t;
    return n;
}
