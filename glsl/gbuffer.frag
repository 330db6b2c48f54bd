#version 460
// G-buffer pass, fragment stage: writes the visible face's position, normal,
// material (after two-sided selection and color material) and texel.
#include "shared/types.glsl"

layout(set = 0, binding = BINDING_GBUF_GLOBALS, std140) uniform Globals { GbufGlobals g; };
layout(set = 1, binding = BINDING_GBUF_TEXTURE) uniform sampler2D base_color;

layout(push_constant) uniform Draw {
    mat4 model_view;
    vec4 normal_matrix[3];
    uvec4 draw;
} pc;

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_color;
layout(location = 3) in vec2 v_uv;
#if !MATERIAL_TABLE
// The draw's materials, from the vertex stage (see gbuffer.vert).
layout(location = 4) flat in vec4 v_front[4];   // ambient, diffuse, specular, emission
layout(location = 8) flat in vec4 v_back[4];
layout(location = 12) flat in vec2 v_shininess; // front, back
#endif

#ifdef GB_POSITION
layout(location = GB_POSITION) out vec4 o_position;
#endif
layout(location = GB_NORMAL) out vec4 o_normal;
#ifdef GB_AMBIENT
layout(location = GB_AMBIENT) out vec4 o_ambient;
#endif
#ifdef GB_DIFFUSE
layout(location = GB_DIFFUSE) out vec4 o_diffuse;
#endif
#ifdef GB_SPECULAR
layout(location = GB_SPECULAR) out vec4 o_specular;
#endif
#ifdef GB_EMISSION
layout(location = GB_EMISSION) out vec4 o_emission;
#endif
#ifdef GB_TEXEL
layout(location = GB_TEXEL) out vec4 o_texel;
#endif
#ifdef GB_CODE
layout(location = GB_CODE) out float o_code;
#endif
#ifdef GB_SHININESS
layout(location = GB_SHININESS) out float o_shininess;
#endif

// Writes position, facing/material code and normal in the variant's encoding.
void write_geometry(uint code, float shininess) {
#if POS_FMT != POS_FMT_DEPTH
    o_position = vec4(v_position, float(code));
#endif
#ifdef GB_CODE
    o_code = float(code);
#endif
#if NRM_FMT == NRM_FMT_OCT16 || NRM_FMT == NRM_FMT_OCT8
    o_normal = vec4(oct_encode(v_normal), 0.0, 0.0);
#elif NRM_FMT == NRM_FMT_F16
    // Normalized before storing: the interpolated normal grows with the
    // transform's scale squared and would overflow float16 (zero stays zero).
    vec3 a = abs(v_normal);
    float m = max(a.x, max(a.y, a.z));
    o_normal = vec4(m > 0.0 ? normalize(v_normal / m) : vec3(0.0), shininess);
#else
    o_normal = vec4(v_normal, shininess);
#endif
#ifdef GB_SHININESS
    o_shininess = shininess;
#endif
}

void main() {
    bool back = !gl_FrontFacing;
    uint facing = back ? FACING_BACK : FACING_FRONT;
#if MATERIAL_TABLE
    // Materials are uniform per mesh: store the index, the lighting pass looks
    // the coefficients up (and picks front or back itself).
    write_geometry(facing + 4u * pc.draw.x, 0.0);
#else
    // GL lights back faces with the front material unless two-sided lighting is on.
    bool use_back = back && g.flags.x != 0u;
    GpuMaterial m;
    m.ambient = use_back ? v_back[0] : v_front[0];
    m.diffuse = use_back ? v_back[1] : v_front[1];
    m.specular = use_back ? v_back[2] : v_front[2];
    m.emission = use_back ? v_back[3] : v_front[3];
    m.params = vec4(use_back ? v_shininess.y : v_shininess.x, 0.0, 0.0, 0.0);

    // glColorMaterial: the vertex color replaces one color of the faces it tracks.
    // CM_FACE_BOTH tracks both faces.
    bool tracks = use_back ? g.flags.z != CM_FACE_FRONT : g.flags.z != CM_FACE_BACK;
    if (g.flags.y != 0u && pc.draw.y != 0u && tracks) {
        uint mode = g.flags.w;
        if (mode == CM_AMBIENT || mode == CM_AMBIENT_AND_DIFFUSE) m.ambient = v_color;
        if (mode == CM_DIFFUSE || mode == CM_AMBIENT_AND_DIFFUSE) m.diffuse = v_color;
        if (mode == CM_SPECULAR) m.specular = v_color;
        if (mode == CM_EMISSION) m.emission = v_color;
    }

    write_geometry(facing, m.params.x);
#ifdef GB_AMBIENT
    o_ambient = m.ambient;
#endif
#ifdef GB_DIFFUSE
    o_diffuse = m.diffuse;
#endif
#ifdef GB_SPECULAR
    o_specular = m.specular;
#endif
#ifdef GB_EMISSION
    o_emission = m.emission;
#endif
#endif
#ifdef GB_TEXEL
    o_texel = pc.draw.z != 0u ? texture(base_color, v_uv) : vec4(1.0);
#endif
}
