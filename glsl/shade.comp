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
};
layout(set = 0, binding = BINDING_SHADE_GBUFFER0, rgba32f) readonly uniform image2D gbuffer[GBUFFER_CHANNELS];
layout(set = 0, binding = BINDING_SHADE_OUTPUT, rgba32f) writeonly uniform image2D result;

#include "include/lighting.glsl"
#if MATERIAL_TABLE
#include "include/material.glsl"
#endif

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(g.fog_mode.z) || px.y >= int(g.fog_mode.w)) return;
    vec4 p = imageLoad(gbuffer[GB_POSITION], px);
    uint code = uint(p.w);
    uint facing = code & 3u;
    if (facing == FACING_BACKGROUND) {
        imageStore(result, px, g.background);
        return;
    }
    vec4 nrm = imageLoad(gbuffer[GB_NORMAL], px);
    bool flip = facing == FACING_BACK && TWO_SIDE;
    Surface s;
    s.P = p.xyz;
    s.n = unit_or_zero(nrm.xyz);
    if (flip) s.n = -s.n;
#if MATERIAL_TABLE
    table_material(code >> 2u, flip, s);
#else
    s.shininess = nrm.w;
#ifdef GB_AMBIENT
    s.ambient = imageLoad(gbuffer[GB_AMBIENT], px);
#else
    s.ambient = vec4(0.0);
#endif
    s.diffuse = imageLoad(gbuffer[GB_DIFFUSE], px);
#ifdef GB_SPECULAR
    s.specular = imageLoad(gbuffer[GB_SPECULAR], px);
#else
    s.specular = vec4(0.0);
#endif
#ifdef GB_EMISSION
    s.emission = imageLoad(gbuffer[GB_EMISSION], px);
#else
    s.emission = vec4(0.0);
#endif
#endif
#ifdef GB_TEXEL
    // Texels are colors in [0, 1] (GL_MODULATE); a host-supplied G-buffer may hold others.
    s.texel = clamp(imageLoad(gbuffer[GB_TEXEL], px), 0.0, 1.0);
#else
    s.texel = vec4(1.0);
#endif
    vec4 color = light_surface(s);
    imageStore(result, px, apply_fog(color, s.P));
}
