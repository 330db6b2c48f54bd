#version 460
// Lighting pass: one invocation per pixel; reads the G-buffer, writes the lit
// color (RGBA32F). Background pixels get the background color.
#include "shared/types.glsl"

layout(local_size_x = SHADE_GROUP_X, local_size_y = SHADE_GROUP_Y) in;

layout(set = 0, binding = BINDING_SHADE_UNIFORMS, std140) uniform Uniforms {
    ShadeGlobals g;
    GpuLight lights[MAX_GL_LIGHTS];
};
layout(set = 0, binding = BINDING_SHADE_GBUFFER0, rgba32f) readonly uniform image2D gbuffer[GBUFFER_COLOR_ATTACHMENTS];
layout(set = 0, binding = BINDING_SHADE_OUTPUT, rgba32f) writeonly uniform image2D result;

#include "include/lighting.glsl"

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(g.fog_mode.z) || px.y >= int(g.fog_mode.w)) return;
    vec4 p = imageLoad(gbuffer[GB_POSITION], px);
    uint facing = uint(p.w);
    if (facing == FACING_BACKGROUND) {
        imageStore(result, px, g.background);
        return;
    }
    vec4 nrm = imageLoad(gbuffer[GB_NORMAL], px);
    Surface s;
    s.P = p.xyz;
    s.n = unit_or_zero(nrm.xyz);
    if (facing == FACING_BACK && g.model.z != 0u) s.n = -s.n;
    s.shininess = nrm.w;
    s.ambient = imageLoad(gbuffer[GB_AMBIENT], px);
    s.diffuse = imageLoad(gbuffer[GB_DIFFUSE], px);
    s.specular = imageLoad(gbuffer[GB_SPECULAR], px);
    s.emission = imageLoad(gbuffer[GB_EMISSION], px);
    // Texels are colors in [0, 1] (GL_MODULATE); a host-supplied G-buffer may hold others.
    s.texel = clamp(imageLoad(gbuffer[GB_TEXEL], px), 0.0, 1.0);
    vec4 color = light_surface(s);
    imageStore(result, px, apply_fog(color, s.P));
}
