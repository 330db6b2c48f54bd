#version 460
// Measurement floors of the lighting pass (benchmarks only: the `bench-floors`
// feature of the library, src/renderer/features.rs): the same workgroups over
// the same grid as glsl/shade.comp, with the same bindings, and the work taken
// out. SHADE_FLOOR is SHADE_FLOOR_EMPTY: an empty body; SHADE_FLOOR_STORE: the
// background stored at every pixel; SHADE_FLOOR_FETCH: each pixel's facing
// code, position and normal read and a color made from them stored (the codes
// come from renderer::features::Floor). The depth-only floor of the G-buffer
// pass has no dispatch.
#extension GL_EXT_control_flow_attributes : enable
#include "shared/types.glsl"

#if MANY_LIGHTS == MANY_LIGHTS_TILED
layout(local_size_x = TILE_SIZE, local_size_y = TILE_SIZE) in;
#else
layout(local_size_x = SHADE_GROUP_X, local_size_y = SHADE_GROUP_Y) in;
#endif

#include "include/gbuffer_read.glsl"
#if OUTPUT_UNORM8
layout(set = 0, binding = BINDING_SHADE_OUTPUT, rgba8) writeonly uniform image2D result;
#else
layout(set = 0, binding = BINDING_SHADE_OUTPUT, rgba32f) writeonly uniform image2D result;
#endif

// The lighting pass's pixels per invocation (glsl/shade.comp).
// The renderer defines SHADE_PIXELS_X per device class (2 on a CPU device,
// 1 on a GPU: renderer::features::DeviceClass); the build's compile check
// does not.
#ifndef SHADE_PIXELS_X
#define SHADE_PIXELS_X 1
#endif
#if MANY_LIGHTS == MANY_LIGHTS_GL
#define PIXELS_X SHADE_PIXELS_X
#else
#define PIXELS_X 1
#endif

void main() {
#if SHADE_FLOOR == SHADE_FLOOR_STORE || SHADE_FLOOR == SHADE_FLOOR_FETCH
    ivec2 size = ivec2(g.fog_mode.zw);
    ivec2 first = ivec2(gl_GlobalInvocationID.xy) * ivec2(PIXELS_X, 1);
    [[unroll]] for (int k = 0; k < PIXELS_X; ++k) {
        ivec2 px = first + ivec2(k, 0);
        vec4 color = g.background;
#if SHADE_FLOOR == SHADE_FLOOR_FETCH
        ivec2 at = min(px, size - 1);
        vec3 sum = surface_position(at) + fetch(GB_NORMAL, at).xyz;
        color = (pixel_code(at) & 3u) == FACING_BACKGROUND ? color : vec4(clamp(sum, 0.0, 1.0), 1.0);
#endif
        if (px.x < size.x && px.y < size.y) imageStore(result, px, color);
    }
#endif
}
