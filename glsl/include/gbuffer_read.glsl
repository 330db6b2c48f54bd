// Reading the G-buffer in the lighting and culling passes: the bindings of the
// shared descriptor set (set 0), the pixel's facing code and its eye-space
// position in the variant's encoding.

layout(set = 0, binding = BINDING_SHADE_UNIFORMS, std140) uniform Uniforms {
    ShadeGlobals g;
    GpuLight lights[MAX_GL_LIGHTS];
    mat4 inv_projection;  // clip to eye space, for positions rebuilt from depth
    mat4 eye_to_world;    // for Warn flaps (world coordinates)
};
// Sampled with texelFetch: exact for float formats, and it reads every format
// the encodings use (not all of them can be storage images). GBUFFER_STORAGE:
// read with imageLoad from storage images instead, where every channel is
// RGBA32F (GBufferRead::Storage in src/renderer/features.rs: on lavapipe a
// texelFetch fetches its level's strides lane by lane, an imageLoad does not).
#if GBUFFER_STORAGE
layout(set = 0, binding = BINDING_SHADE_GBUFFER0, rgba32f) readonly uniform image2D gbuffer[GBUFFER_CHANNELS];
#else
layout(set = 0, binding = BINDING_SHADE_GBUFFER0) uniform sampler2D gbuffer[GBUFFER_CHANNELS];
#endif
#if POS_FMT == POS_FMT_DEPTH
layout(set = 0, binding = BINDING_SHADE_DEPTH) uniform sampler2D depth_buffer;
#endif
#if MANY_LIGHTS
layout(set = 0, binding = BINDING_SHADE_LIGHTS) uniform samplerBuffer light_texels;
#endif

vec4 fetch(int channel, ivec2 px) {
#if GBUFFER_STORAGE
    return imageLoad(gbuffer[channel], px);
#else
    return texelFetch(gbuffer[channel], px, 0);
#endif
}

// Facing code (FACING_*) plus 4 x material index.
uint pixel_code(ivec2 px) {
#ifdef GB_CODE
    return uint(fetch(GB_CODE, px).x);
#else
    return uint(fetch(GB_POSITION, px).w);
#endif
}

// Eye-space position of pixel px in the variant's encoding.
vec3 surface_position(ivec2 px) {
#if POS_FMT == POS_FMT_DEPTH
    // Pixel center to NDC (row 0 is the top: y = +1), depth as stored.
    vec2 size = vec2(g.fog_mode.zw);
    vec2 ndc = vec2(2.0 * (float(px.x) + 0.5) / size.x - 1.0, 1.0 - 2.0 * (float(px.y) + 0.5) / size.y);
    vec4 eye = inv_projection * vec4(ndc, texelFetch(depth_buffer, px, 0).x, 1.0);
    return eye.xyz / eye.w;
#else
    return fetch(GB_POSITION, px).xyz;
#endif
}
