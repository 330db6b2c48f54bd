#version 460
// G-buffer pass, vertex stage: object space -> eye space (modelview composed
// in float64 on the host) and clip space.
#include "shared/types.glsl"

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

void main() {
    vec4 eye = pc.model_view * vec4(in_position, 1.0);
    mat3 nm = mat3(pc.normal_matrix[0].xyz, pc.normal_matrix[1].xyz, pc.normal_matrix[2].xyz);
    v_position = eye.xyz;
    v_normal = nm * in_normal;
    v_color = in_color;
    v_uv = in_uv;
    gl_Position = g.projection * eye;
}
