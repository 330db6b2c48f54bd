#version 460
// Culling pass of tiled many-light mode (MANY_LIGHTS_TILED): one workgroup per
// TILE_SIZE x TILE_SIZE tile. It bounds the tile's covered pixels by an
// eye-space box, splits them by depth into MANY_SLICES slices (lighting.glsl's
// tile_depth_slice) and bounds each slice's pixels by its own box, tests
// every light against the tile's box and the lights that pass against each
// slice's box (the cut-off sphere, and the spot cone), and writes per tile:
// TILE_HEADER_WORDS words (the tile's depth range [lo, hi], float bits, and
// the most lights any of its slices holds), then
// for each slice its light mask for shade.comp: g.many.y words, bit i set
// when light i may reach a pixel of the slice, then g.many.w summary words
// (bit w set when mask word w is nonzero). Every test is conservative: a light
// it drops contributes exactly 0 to every pixel of the slice, so the tiled
// image equals the brute-force one.
//
// Two levels: compiled with CULL_SUPER 1, one workgroup per super-tile of
// SUPER_TILE x SUPER_TILE tiles bounds its covered pixels by one box and
// tests every light against it, writing the super-tile's mask (g.many.y
// words, after the tiles' lists); the tile pass (CULL_SUPER 0) then tests only
// the lights of its super-tile's mask. The tile tests cost the super-tile's
// lights instead of all of them.
#extension GL_EXT_control_flow_attributes : enable
#ifndef MANY_LIGHTS
#define MANY_LIGHTS MANY_LIGHTS_TILED
#endif
#include "shared/types.glsl"

#ifndef CULL_SUPER
#define CULL_SUPER 0
#endif

// The tile pass: each invocation bounds CULL_ROWS pixels of its column,
// TILE_SIZE / CULL_ROWS rows apart, in registers before it extends the
// shared boxes (llvmpipe runs shared-memory atomics lane by lane).
#define CULL_ROWS 4u
#if CULL_SUPER
layout(local_size_x = TILE_SIZE, local_size_y = TILE_SIZE) in;
#else
layout(local_size_x = TILE_SIZE, local_size_y = TILE_SIZE / CULL_ROWS) in;
#endif

#include "include/gbuffer_read.glsl"
#include "include/lighting.glsl"

layout(set = 0, binding = BINDING_SHADE_TILES, std430) buffer TileMasks {
    uint tile_words[];
};

// The boxes' corners: the tile's, then each slice's.
shared uint box_min[CULL_BOX_WORDS * (MANY_SLICES + 1u)];
shared uint box_max[CULL_BOX_WORDS * (MANY_SLICES + 1u)];
shared uint summary[MANY_SLICES * MANY_SUMMARY_WORDS];
shared uint slice_count[MANY_SLICES];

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
        if (safe_length(d) > sp.z * (1.0 + CULL_DISTANCE_MARGIN)) return false;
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

// Extends box `b` (0: the tile's, 1 + s: slice s's) by P where `on`.
void extend_box(uint b, vec3 P, bool on) {
    if (on) {
        [[unroll]] for (uint k = 0u; k < CULL_BOX_WORDS; ++k) {
            atomicMin(box_min[b * CULL_BOX_WORDS + k], order_key(P[k]));
            atomicMax(box_max[b * CULL_BOX_WORDS + k], order_key(P[k]));
        }
    }
}

vec3 box_corner_min(uint b) {
    uint o = b * CULL_BOX_WORDS;
    return vec3(from_order_key(box_min[o]), from_order_key(box_min[o + 1u]), from_order_key(box_min[o + 2u]));
}

vec3 box_corner_max(uint b) {
    uint o = b * CULL_BOX_WORDS;
    return vec3(from_order_key(box_max[o]), from_order_key(box_max[o + 1u]), from_order_key(box_max[o + 2u]));
}

// Where the super-tiles' masks start: after every tile's lists.
uint super_masks_base() {
    uint tiles = g.many.z * ((uint(g.fog_mode.w) + TILE_SIZE - 1u) / TILE_SIZE);
    return tiles * tile_lists_stride();
}

#if CULL_SUPER
void main() {
    // One invocation per tile-sized block's worth of pixels: each covers
    // SUPER_TILE x SUPER_TILE pixels of the super-tile, strided.
    const uint n = TILE_SIZE * TILE_SIZE;
    uint lid = gl_LocalInvocationIndex;
    if (lid < CULL_BOX_WORDS) {
        box_min[lid] = 0xFFFFFFFFu;
        box_max[lid] = 0u;
    }
    memoryBarrierShared();
    barrier();
    ivec2 size = ivec2(g.fog_mode.zw);
    ivec2 origin = ivec2(gl_WorkGroupID.xy) * int(TILE_SIZE * SUPER_TILE);
    vec3 lo = vec3(uintBitsToFloat(0x7F800000u));
    vec3 hi = -lo;
    bool any = false;
    for (uint k = 0u; k < SUPER_TILE * SUPER_TILE; ++k) {
        ivec2 px = origin + ivec2(gl_LocalInvocationID.xy) + ivec2(k % SUPER_TILE, k / SUPER_TILE) * int(TILE_SIZE);
        if (px.x < size.x && px.y < size.y && (pixel_code(px) & 3u) != FACING_BACKGROUND) {
            vec3 P = surface_position(px);
            lo = min(lo, P);
            hi = max(hi, P);
            any = true;
        }
    }
    // The box of this invocation's points, then of the workgroup's (lo and
    // hi are pixels' coordinates, so extending by both corners is exact).
    extend_box(0u, lo, any);
    extend_box(0u, hi, any);
    memoryBarrierShared();
    barrier();
    bool empty = box_min[0] > box_max[0];
    lo = box_corner_min(0u);
    hi = box_corner_max(0u);
    uint base = super_masks_base() + (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * g.many.y;
    uint count = g.many.x;
    for (uint w = lid; w < g.many.y && !empty; w += n) {
        uint bits = 0u;
        uint first = w * 32u;
        uint last = min(first + 32u, count);
        for (uint i = first; i < last; ++i) {
            if (light_reaches(i, lo, hi)) bits |= 1u << (i - first);
        }
        if (bits != 0u) tile_words[base + w] = bits;
    }
}
#else
void main() {
    const uint n = TILE_SIZE * TILE_SIZE / CULL_ROWS;
    const uint corners = CULL_BOX_WORDS * (MANY_SLICES + 1u);
    uint lid = gl_LocalInvocationIndex;
    for (uint w = lid; w < corners; w += n) {
        box_min[w] = 0xFFFFFFFFu;
        box_max[w] = 0u;
    }
    for (uint w = lid; w < MANY_SLICES * g.many.w; w += n) summary[w] = 0u;
    if (lid < MANY_SLICES) slice_count[lid] = 0u;
    memoryBarrierShared();
    barrier();
    ivec2 size = ivec2(g.fog_mode.zw);
    vec3 P[CULL_ROWS];
    bool covered[CULL_ROWS];
    // The tile's depth range first (box 0's z; its x and y stay unused).
    float zlo = uintBitsToFloat(0x7F800000u);
    float zhi = -zlo;
    [[unroll]] for (uint r = 0u; r < CULL_ROWS; ++r) {
        ivec2 px = ivec2(gl_WorkGroupID.xy * TILE_SIZE + gl_LocalInvocationID.xy + uvec2(0u, r * (TILE_SIZE / CULL_ROWS)));
        covered[r] = px.x < size.x && px.y < size.y && (pixel_code(px) & 3u) != FACING_BACKGROUND;
        // Lanes past the edge read the last row or column (and add nothing).
        P[r] = surface_position(min(px, size - 1));
        zlo = covered[r] ? min(zlo, P[r].z) : zlo;
        zhi = covered[r] ? max(zhi, P[r].z) : zhi;
    }
    if (zlo <= zhi) {
        atomicMin(box_min[2], order_key(zlo));
        atomicMax(box_max[2], order_key(zhi));
    }
    memoryBarrierShared();
    barrier();
    bool empty = box_min[2] > box_max[2];
    float lo_z = from_order_key(box_min[2]);
    float hi_z = from_order_key(box_max[2]);
    // Each slice's box of this invocation's pixels. A pixel within
    // TILE_SLICE_MARGIN of a slice boundary goes into both slices:
    // shade.comp, which computes its slice again, finds it in a box either
    // way, whatever the rounding of its position there.
    vec3 own_lo[MANY_SLICES];
    vec3 own_hi[MANY_SLICES];
    [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
        own_lo[sl] = vec3(uintBitsToFloat(0x7F800000u));
        own_hi[sl] = -own_lo[sl];
    }
    [[unroll]] for (uint r = 0u; r < CULL_ROWS; ++r) {
        float t = tile_depth_t(P[r].z, lo_z, hi_z);
        uint first = tile_depth_slice(max(t - TILE_SLICE_MARGIN, 0.0));
        uint last = tile_depth_slice(min(t + TILE_SLICE_MARGIN, 1.0));
        [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
            bool in_slice = covered[r] && sl >= first && sl <= last;
            own_lo[sl] = in_slice ? min(own_lo[sl], P[r]) : own_lo[sl];
            own_hi[sl] = in_slice ? max(own_hi[sl], P[r]) : own_hi[sl];
        }
    }
    // (own_lo and own_hi are pixels' coordinates, so extending by both
    // corners is exact.)
    [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
        bool any = own_lo[sl].x <= own_hi[sl].x;
        extend_box(1u + sl, own_lo[sl], any);
        extend_box(1u + sl, own_hi[sl], any);
    }
    memoryBarrierShared();
    barrier();
    // The slices' boxes, once (empty: lo > hi, which no light reaches), and
    // the tile's: their union, as every covered pixel is in a slice.
    // The union is taken on the order keys (an empty slice's are the
    // identities of min and max), so it is exactly the box of the tile's
    // pixels, signed zeros included.
    vec3 slo[MANY_SLICES];
    vec3 shi[MANY_SLICES];
    uvec3 lo_key = uvec3(0xFFFFFFFFu);
    uvec3 hi_key = uvec3(0u);
    [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
        slo[sl] = box_corner_min(1u + sl);
        shi[sl] = box_corner_max(1u + sl);
        uint o = (1u + sl) * CULL_BOX_WORDS;
        lo_key = min(lo_key, uvec3(box_min[o], box_min[o + 1u], box_min[o + 2u]));
        hi_key = max(hi_key, uvec3(box_max[o], box_max[o + 1u], box_max[o + 2u]));
    }
    vec3 lo = vec3(from_order_key(lo_key.x), from_order_key(lo_key.y), lo_z);
    vec3 hi = vec3(from_order_key(hi_key.x), from_order_key(hi_key.y), hi_z);
    uint per_slice = g.many.y + g.many.w;
    uint base = tile_lists_start();
    if (lid == 0u) {
        tile_words[base] = floatBitsToUint(lo.z);
        tile_words[base + 1u] = floatBitsToUint(hi.z);
    }
    base += TILE_HEADER_WORDS;
    // This tile's super-tile's mask: the candidates.
    uvec2 super_tile = gl_WorkGroupID.xy / SUPER_TILE;
    uint supers_x = (g.many.z + SUPER_TILE - 1u) / SUPER_TILE;
    uint super_base = super_masks_base() + (super_tile.y * supers_x + super_tile.x) * g.many.y;
    for (uint w = lid; w < g.many.y; w += n) {
        // The lights of this word that reach the tile's box, then of those,
        // the ones that reach each slice's box.
        uint in_tile = 0u;
        uint candidates = empty ? 0u : tile_words[super_base + w];
        while (candidates != 0u) {
            uint b = uint(findLSB(candidates));
            candidates &= candidates - 1u;
            if (light_reaches(w * 32u + b, lo, hi)) in_tile |= 1u << b;
        }
        uint bits[MANY_SLICES];
        [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) bits[sl] = 0u;
        uint left = in_tile;
        while (left != 0u) {
            uint b = uint(findLSB(left));
            left &= left - 1u;
            [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
                if (slo[sl].x <= shi[sl].x && light_reaches(w * 32u + b, slo[sl], shi[sl])) bits[sl] |= 1u << b;
            }
        }
        [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) {
            // The host cleared the buffer: only nonzero words are written.
            if (bits[sl] != 0u) {
                tile_words[base + sl * per_slice + w] = bits[sl];
                atomicOr(summary[sl * g.many.w + (w >> 5u)], 1u << (w & 31u));
                atomicAdd(slice_count[sl], uint(bitCount(bits[sl])));
            }
        }
    }
    memoryBarrierShared();
    barrier();
    if (lid == 0u) {
        uint most = 0u;
        [[unroll]] for (uint sl = 0u; sl < MANY_SLICES; ++sl) most = max(most, slice_count[sl]);
        tile_words[base - TILE_HEADER_WORDS + 2u] = most;
    }
    for (uint k = lid; k < MANY_SLICES * g.many.w; k += n) {
        uint sl = k / g.many.w;
        if (summary[k] != 0u) tile_words[base + sl * per_slice + g.many.y + (k - sl * g.many.w)] = summary[k];
    }
}
#endif
