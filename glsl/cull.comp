#version 460
// Culling pass of tiled many-light mode (MANY_LIGHTS_TILED): one workgroup per
// TILE_SIZE x TILE_SIZE tile. It bounds the tile's covered pixels by an
// eye-space box, tests every light against it (its cut-off sphere, and its
// spot cone) and writes the tile's light mask for shade.comp: g.many.y words,
// bit i set when light i may reach the tile, then g.many.w summary words (bit
// w set when mask word w is nonzero). Every test is conservative: a light it
// drops contributes exactly 0 to every pixel of the tile, so the tiled image
// equals the brute-force one.
#extension GL_EXT_control_flow_attributes : enable
#ifndef MANY_LIGHTS
#define MANY_LIGHTS MANY_LIGHTS_TILED
#endif
#include "shared/types.glsl"

layout(local_size_x = TILE_SIZE, local_size_y = TILE_SIZE) in;

#include "include/gbuffer_read.glsl"
#include "include/lighting.glsl"

layout(set = 0, binding = BINDING_SHADE_TILES, std430) writeonly buffer TileMasks {
    uint tile_words[];
};

shared uint box_min[CULL_BOX_WORDS];
shared uint box_max[CULL_BOX_WORDS];
shared uint summary[MANY_SUMMARY_WORDS];

// A uint whose unsigned order is the float order (for atomicMin/atomicMax).
uint order_key(float f) {
    uint u = floatBitsToUint(f);
    return (u & 0x80000000u) != 0u ? ~u : (u | 0x80000000u);
}

float from_order_key(uint k) {
    return uintBitsToFloat((k & 0x80000000u) != 0u ? (k & 0x7FFFFFFFu) : ~k);
}

// Whether light i can reach a point of the box [lo, hi]. The margins cover
// the rounding of these tests against the per-pixel ones (about 1e-7 relative).
bool light_reaches(uint i, vec3 lo, vec3 hi) {
    if (!IS_POSITIONAL(i)) return true;
    vec3 pos = L_POSITION(i).xyz;
    vec4 sp = L_SPOT(i);
    if (!isinf(sp.z)) {
        // Distance from the light to the nearest point of the box.
        vec3 d = max(max(lo - pos, pos - hi), vec3(0.0));
        if (safe_length(d) > sp.z * (1.0 + 1e-5)) return false;
    }
    if (IS_SPOT(i) && (uint(sp.w) & LIGHT_CONE) != 0u) {
        // Cone against the box's bounding sphere (a cone narrower than 89
        // degrees; wider ones are only tested by the sphere): the sphere is
        // outside the cone when its center is farther than its radius from
        // the cone's surface, or wholly behind the light.
        vec4 sd = L_SPOT_DIRECTION(i);
        float cos_cutoff = sd.w;
        if (cos_cutoff > 0.0175) {
            // The radius is measured from the rounded centre, so that it
            // covers the box whatever the rounding of the centre.
            vec3 c = 0.5 * (lo + hi);
            vec3 V = c - pos;
            float len = safe_length(V);
            float rho = safe_length(max(hi - c, c - lo)) * 1.001 + 1e-5 * len;
            float along = dot(V, sd.xyz);
            float across = safe_length(cross(V, sd.xyz));
            float sin_cutoff = sqrt(sp.y);
            if (along < -rho) return false;
            if (cos_cutoff * across - along * sin_cutoff > rho) return false;
        }
    }
    return true;
}

void main() {
    const uint n = TILE_SIZE * TILE_SIZE;
    uint lid = gl_LocalInvocationIndex;
    if (lid < CULL_BOX_WORDS) {
        box_min[lid] = 0xFFFFFFFFu;
        box_max[lid] = 0u;
    }
    for (uint w = lid; w < g.many.w; w += n) summary[w] = 0u;
    memoryBarrierShared();
    barrier();
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x < int(g.fog_mode.z) && px.y < int(g.fog_mode.w) && (pixel_code(px) & 3u) != FACING_BACKGROUND) {
        vec3 P = surface_position(px);
        [[unroll]] for (int k = 0; k < 3; ++k) {
            atomicMin(box_min[k], order_key(P[k]));
            atomicMax(box_max[k], order_key(P[k]));
        }
    }
    memoryBarrierShared();
    barrier();
    bool empty = box_min[0] > box_max[0];
    vec3 lo = vec3(from_order_key(box_min[0]), from_order_key(box_min[1]), from_order_key(box_min[2]));
    vec3 hi = vec3(from_order_key(box_max[0]), from_order_key(box_max[1]), from_order_key(box_max[2]));
    uint tile = gl_WorkGroupID.y * g.many.z + gl_WorkGroupID.x;
    uint base = tile * (g.many.y + g.many.w);
    uint count = g.many.x;
    for (uint w = lid; w < g.many.y; w += n) {
        uint bits = 0u;
        if (!empty) {
            uint first = w * 32u;
            uint last = min(first + 32u, count);
            for (uint i = first; i < last; ++i) {
                if (light_reaches(i, lo, hi)) bits |= 1u << (i - first);
            }
        }
        tile_words[base + w] = bits;
        if (bits != 0u) atomicOr(summary[w >> 5u], 1u << (w & 31u));
    }
    memoryBarrierShared();
    barrier();
    for (uint w = lid; w < g.many.w; w += n) tile_words[base + g.many.y + w] = summary[w];
}
