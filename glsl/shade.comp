#version 460
// Lighting pass: one invocation per pixel; reads the G-buffer, writes the lit
// color (RGBA32F). Background pixels get the background color. The G-buffer
// layout and, in specialized variants, the features are compile-time defines
// (src/renderer/features.rs).
#extension GL_EXT_control_flow_attributes : enable
#include "shared/types.glsl"

layout(local_size_x = SHADE_GROUP_X, local_size_y = SHADE_GROUP_Y) in;

layout(set = 0, binding = BINDING_SHADE_UNIFORMS, std140) uniform Uniforms {
    ShadeGlobals g;
    GpuLight lights[MAX_GL_LIGHTS];
    mat4 inv_projection;  // clip to eye space, for positions rebuilt from depth
};
// Sampled with texelFetch: exact for float formats, and it reads every format
// the encodings use (not all of them can be storage images).
layout(set = 0, binding = BINDING_SHADE_GBUFFER0) uniform sampler2D gbuffer[GBUFFER_CHANNELS];
#if POS_FMT == 2
layout(set = 0, binding = BINDING_SHADE_DEPTH) uniform sampler2D depth_buffer;
#endif
layout(set = 0, binding = BINDING_SHADE_OUTPUT, rgba32f) writeonly uniform image2D result;

#include "include/lighting.glsl"
#if MATERIAL_TABLE
#include "include/material.glsl"
#endif

vec4 fetch(int channel, ivec2 px) {
    return texelFetch(gbuffer[channel], px, 0);
}

// Eye-space position of pixel px in the variant's encoding.
vec3 surface_position(ivec2 px) {
#if POS_FMT == 2
    // Pixel center to NDC (row 0 is the top: y = +1), depth as stored.
    vec2 size = vec2(g.fog_mode.zw);
    vec2 ndc = vec2(2.0 * (float(px.x) + 0.5) / size.x - 1.0, 1.0 - 2.0 * (float(px.y) + 0.5) / size.y);
    vec4 eye = inv_projection * vec4(ndc, texelFetch(depth_buffer, px, 0).x, 1.0);
    return eye.xyz / eye.w;
#else
    return fetch(GB_POSITION, px).xyz;
#endif
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(g.fog_mode.z) || px.y >= int(g.fog_mode.w)) return;
#ifdef GB_CODE
    uint code = uint(fetch(GB_CODE, px).x);
#else
    uint code = uint(fetch(GB_POSITION, px).w);
#endif
    uint facing = code & 3u;
    if (facing == FACING_BACKGROUND) {
        imageStore(result, px, g.background);
        return;
    }
    vec4 nrm = fetch(GB_NORMAL, px);
    bool flip = facing == FACING_BACK && TWO_SIDE;
    Surface s;
    s.P = surface_position(px);
#if NRM_FMT >= 2
    s.n = unit_or_zero(oct_decode(nrm.xy));
#else
    s.n = unit_or_zero(nrm.xyz);
#endif
    if (flip) s.n = -s.n;
#if MATERIAL_TABLE
    table_material(code >> 2u, flip, s);
#else
#ifdef GB_SHININESS
    s.shininess = fetch(GB_SHININESS, px).x;
#else
    s.shininess = nrm.w;
#endif
#ifdef GB_AMBIENT
    s.ambient = fetch(GB_AMBIENT, px);
#else
    s.ambient = vec4(0.0);
#endif
    s.diffuse = fetch(GB_DIFFUSE, px);
#ifdef GB_SPECULAR
    s.specular = fetch(GB_SPECULAR, px);
#else
    s.specular = vec4(0.0);
#endif
#ifdef GB_EMISSION
    s.emission = fetch(GB_EMISSION, px);
#else
    s.emission = vec4(0.0);
#endif
#endif
#ifdef GB_TEXEL
    // Texels are colors in [0, 1] (GL_MODULATE); a host-supplied G-buffer may hold others.
    s.texel = clamp(fetch(GB_TEXEL, px), 0.0, 1.0);
#else
    s.texel = vec4(1.0);
#endif
    vec4 color = light_surface(s);
    imageStore(result, px, apply_fog(color, s.P));
}
