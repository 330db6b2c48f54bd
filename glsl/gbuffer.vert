#version 460
// G-buffer pass, vertex stage: object space -> eye space (modelview composed
// in float64 on the host) and clip space.
#include "shared/types.glsl"
#ifndef GB_POINTS
#define GB_POINTS 0
#endif

layout(set = 0, binding = BINDING_GBUF_GLOBALS, std140) uniform Globals { GbufGlobals g; };

layout(push_constant) uniform Draw {
    mat4 model_view;
    vec4 normal_matrix[3];  // columns of the (sign-corrected) cofactor matrix of model_view's 3x3
    uvec4 draw;             // x: material index, y: has vertex colors, z: has texture
} pc;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_color;
layout(location = 3) in vec2 in_uv;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_color;
layout(location = 3) out vec2 v_uv;

#if !MATERIAL_TABLE
// The draw's two faces' materials, read here once per vertex and passed flat:
// llvmpipe's fragment shaders fetch buffer data lane by lane, about 25
// instructions per scalar (docs/experiments/throughput.md), while a flat input
// is one load. The fragment stage picks the face per pixel.
layout(set = 0, binding = BINDING_GBUF_MATERIALS, std430) readonly buffer Materials { GpuMaterialPair materials[]; };
layout(location = 4) flat out vec4 v_front[4];   // ambient, diffuse, specular, emission
layout(location = 8) flat out vec4 v_back[4];
layout(location = 12) flat out vec2 v_shininess; // front, back
#endif

void main() {
    vec4 eye = pc.model_view * vec4(in_position, 1.0);
    mat3 nm = mat3(pc.normal_matrix[0].xyz, pc.normal_matrix[1].xyz, pc.normal_matrix[2].xyz);
    v_position = eye.xyz;
    v_normal = nm * in_normal;
    v_color = in_color;
    v_uv = in_uv;
#if !MATERIAL_TABLE
    uint k = pc.draw.x;
    v_front[0] = materials[k].front.ambient;
    v_front[1] = materials[k].front.diffuse;
    v_front[2] = materials[k].front.specular;
    v_front[3] = materials[k].front.emission;
    v_back[0] = materials[k].back.ambient;
    v_back[1] = materials[k].back.diffuse;
    v_back[2] = materials[k].back.specular;
    v_back[3] = materials[k].back.emission;
    v_shininess = vec2(materials[k].front.params.x, materials[k].back.params.x);
#endif
    gl_Position = g.projection * eye;
#if GB_POINTS
    // The point pipeline (glTF POINTS): one-pixel points, as GL's default
    // point size.
    gl_PointSize = 1.0;
#endif
}
