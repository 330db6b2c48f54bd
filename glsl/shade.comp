#version 460
// Lighting pass: one invocation per pixel (two side by side in GL mode:
// PIXELS_X below); reads the G-buffer, writes the lit color (RGBA32F, or
// RGBA8 where 8 bits per channel are all the output needs: OUTPUT_UNORM8).
// Background pixels get the background color. The G-buffer layout and, in
// specialized variants, the features are compile-time defines
// (src/renderer/features.rs). MANY_LIGHTS selects GL mode (MANY_LIGHTS_GL),
// many lights by brute force (MANY_LIGHTS_BRUTE) or tiled, after cull.comp
// (MANY_LIGHTS_TILED).
#extension GL_EXT_control_flow_attributes : enable
// The float controls the renderer declares where the device supports them
// (renderer::features::FloatControls): round to nearest, and infinities kept,
// which the precision model's tighter rules assume (docs/precision.md).
// SPIR-V capabilities 4467, 4466; execution modes RoundingModeRTE (4462) and
// SignedZeroInfNanPreserve (4461), for 32-bit floats.
#if (defined(FLOAT_CONTROLS_RTE) && FLOAT_CONTROLS_RTE) || (defined(FLOAT_CONTROLS_PRESERVE) && FLOAT_CONTROLS_PRESERVE)
#extension GL_EXT_spirv_intrinsics : require
#endif
#if defined(FLOAT_CONTROLS_RTE) && FLOAT_CONTROLS_RTE
spirv_execution_mode(capabilities = [4467], 4462, 32);
#endif
#if defined(FLOAT_CONTROLS_PRESERVE) && FLOAT_CONTROLS_PRESERVE
spirv_execution_mode(capabilities = [4466], 4461, 32);
#endif
#include "shared/types.glsl"

#if MANY_LIGHTS == MANY_LIGHTS_TILED
// One workgroup per tile: the culling pass's light mask of the tile is loaded
// into shared memory once, and every pixel loops over it.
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

#include "include/lighting.glsl"
#ifndef OUTPUT_SRGB
#define OUTPUT_SRGB 0
#endif
#if OUTPUT_SRGB
// The linear workflow's 8-bit output (renderer::features::OutputDesc::srgb):
// the sRGB transfer function of the clamped linear colour, as
// renderer::output::srgb_encode on the host; alpha stays linear.
vec4 srgb_encode(vec4 c) {
    vec3 l = clamp(c.rgb, 0.0, 1.0);
    vec3 e = mix(12.92 * l, 1.055 * pow(l, vec3(1.0 / 2.4)) - 0.055, greaterThan(l, vec3(0.0031308)));
    return vec4(e, c.a);
}
#endif
#if MATERIAL_TABLE
#include "include/material.glsl"
#endif

#if MANY_LIGHTS == MANY_LIGHTS_TILED
// Per tile, from cull.comp: TILE_HEADER_WORDS words (the depth range of the
// tile's pixels), then per depth slice g.many.y mask words (bit i: light i
// reaches the slice) and g.many.w summary words (bit w: mask word w is
// nonzero).
layout(set = 0, binding = BINDING_SHADE_TILES, std430) readonly buffer TileMasks {
    uint tile_words[];
};
#if !DEVICE_CLASS_GPU
// A CPU device copies the tile's nonzero mask words into shared memory; a GPU
// reads them from the tile buffer where the walk needs them, which keeps the
// largest array out of shared memory and leaves room for more workgroups
// (docs/gpu-compilers.md).
shared uint tile_mask[MANY_SLICES * MANY_MASK_WORDS];
#endif
shared uint tile_summary[MANY_SLICES * MANY_SUMMARY_WORDS];
// Per slice, its nonzero mask words' indices in ascending order, two 16-bit
// indices per word (MANY_MASK_WORDS <= 65536), and how many there are; per
// summary word, how many nonzero mask words come before it in its slice.
shared uint tile_word_list[MANY_SLICES * ((MANY_MASK_WORDS + 1u) / 2u)];
shared uint tile_word_count[MANY_SLICES];
shared uint tile_before[MANY_SLICES * MANY_SUMMARY_WORDS];
shared float tile_depth[2];

// Every invocation of the workgroup calls this (it has barriers).
//
// No loop or branch here depends on a uniform-buffer value: the loops run to
// the pipeline's compile-time MANY_SUMMARY_WORDS (this frame's g.many.w is at
// most that, and a word past it is taken as zero by a select). Lavapipe
// (Mesa 22.3) compiles a new copy of a compute shader at every dispatch, and
// never frees it, when inlining the uniforms of its loop conditions shrinks
// it enough: with `k < MANY_SLICES * g.many.w` here, every frame of tiled
// mode leaked about 390 KiB (docs/lavapipe.md). The extra iterations cost the
// summary words between the light count and the capacity, at most one per
// 1,024 lights.
void load_tile_lists() {
    uint per_slice = g.many.y + g.many.w;
    uint base = tile_lists_start();
    const uint n = TILE_SIZE * TILE_SIZE;
    const uint list_words = (MANY_MASK_WORDS + 1u) / 2u;
    uint lid = gl_LocalInvocationIndex;
    if (lid < 2u) tile_depth[lid] = uintBitsToFloat(tile_words[base + lid]);
    uint header = base;
    base += TILE_HEADER_WORDS;
    // The summary words first (past g.many.w: the tile's own header word is
    // read, always in bounds, and zero kept).
    for (uint k = lid; k < MANY_SLICES * MANY_SUMMARY_WORDS; k += n) {
        uint sl = k / MANY_SUMMARY_WORDS;
        uint w = k - sl * MANY_SUMMARY_WORDS;
        bool used = w < g.many.w;
        uint word = tile_words[used ? base + sl * per_slice + g.many.y + w : header];
        tile_summary[k] = used ? word : 0u;
    }
    for (uint k = lid; k < MANY_SLICES * list_words; k += n) tile_word_list[k] = 0u;
    memoryBarrierShared();
    barrier();
    // Per slice, the nonzero mask words before each summary word (a scan of
    // at most MAX_MANY_LIGHTS / 1024 words).
    if (lid < MANY_SLICES) {
        uint before = 0u;
        for (uint w = 0u; w < MANY_SUMMARY_WORDS; ++w) {
            tile_before[lid * MANY_SUMMARY_WORDS + w] = before;
            before += uint(bitCount(tile_summary[lid * MANY_SUMMARY_WORDS + w]));
        }
        tile_word_count[lid] = before;
    }
    memoryBarrierShared();
    barrier();
    // Only the mask words the summary marks nonzero (the walk reads no
    // others), each also listed at its rank: one invocation per summary
    // word, so an empty or sparse mask costs its summary words only.
    for (uint k = lid; k < MANY_SLICES * MANY_SUMMARY_WORDS; k += n) {
        uint sl = k / MANY_SUMMARY_WORDS;
        uint sw = k - sl * MANY_SUMMARY_WORDS;
        uint summary = tile_summary[k];
        uint rank = tile_before[k];
        while (summary != 0u) {
            uint w = sw * 32u + uint(findLSB(summary));
            summary &= summary - 1u;
#if !DEVICE_CLASS_GPU
            tile_mask[sl * MANY_MASK_WORDS + w] = tile_words[base + sl * per_slice + w];
#endif
            atomicOr(tile_word_list[sl * list_words + (rank >> 1u)], w << ((rank & 1u) * 16u));
            ++rank;
        }
    }
    memoryBarrierShared();
    barrier();
}

// The lights of depth slice `sl` in ascending order, one per loop iteration
// (SHADE_QUAD_PASS: four): a lane takes its next mask word from the slice's
// word list when its current one is used up, so the loop costs the lights
// only, not the mask's words.
void add_tile_lights(uint sl, Surface s, vec3 VE, inout vec3 primary, inout vec3 secondary) {
#if DEVICE_CLASS_GPU
    uint mask = tile_lists_start() + TILE_HEADER_WORDS + sl * (g.many.y + g.many.w);
#else
    uint mask = sl * MANY_MASK_WORDS;
#endif
    uint list = sl * ((MANY_MASK_WORDS + 1u) / 2u);
    uint count = tile_word_count[sl];
    uint next = 0u;
    uint w = 0u;
    uint bits = 0u;
#if SHADE_QUAD_PASS
    const uint per_iteration = 4u;
#else
    const uint per_iteration = 1u;
#endif
    while (bits != 0u || next < count) {
        [[unroll]] for (uint k = 0u; k < per_iteration; ++k) {
            if (bits == 0u && next < count) {
                w = (tile_word_list[list + (next >> 1u)] >> ((next & 1u) * 16u)) & 0xFFFFu;
#if DEVICE_CLASS_GPU
                bits = tile_words[mask + w];
#else
                bits = tile_mask[mask + w];
#endif
                ++next;
            }
            if (bits != 0u) {
                uint i = w * 32u + uint(findLSB(bits));
                bits &= bits - 1u;
                add_light(i, s, VE, primary, secondary);
            }
        }
    }
}

// light_surface over the lights of the pixel's depth slice, in ascending
// index order like the brute-force loop, so the two sum the same terms in
// the same order.
// llvmpipe ends a shader's loops after 65535 iterations in all (see
// light_surface): the loop costs the summary words, the nonzero mask words
// and the lights, so tiles with a slice of more than TILE_QUAD_THRESHOLD
// lights are lit by a second pipeline (SHADE_QUAD_PASS 1) that takes four
// lights per iteration. Compiled into this one, that loop would slow every
// tile down on lavapipe (2.4x measured, even unused); the two pipelines run
// over the same grid, and each returns at once for the other's tiles
// (main). Passes built for at most TILE_QUAD_THRESHOLD lights have only the
// first (MANY_QUAD 0).
vec4 light_surface_tiled(Surface s) {
    vec3 primary = unlit_primary(s);
    vec3 secondary = vec3(0.0);
    vec3 VE = to_viewer(s);
    uint sl = tile_depth_slice(tile_depth_t(s.P.z, tile_depth[0], tile_depth[1]));
    add_tile_lights(sl, s, VE, primary, secondary);
    return combine_color(s, primary, secondary);
}
#endif

// The lit color of pixel `at` (inside the image), or the background color.
vec4 shade_pixel(ivec2 at) {
    uint code = pixel_code(at);
    uint facing = code & 3u;
#if MANY_LIGHTS != MANY_LIGHTS_GL
    // The many-light passes read their lights lane by lane inside loops
    // anyway, and a loop ends when no lane is left: a row of background
    // pixels skips them all.
    if (facing == FACING_BACKGROUND) return g.background;
#endif
    vec4 nrm = fetch(GB_NORMAL, at);
    bool flip = facing == FACING_BACK && TWO_SIDE;
    Surface s;
    s.P = surface_position(at);
#if NRM_FMT == NRM_FMT_OCT16 || NRM_FMT == NRM_FMT_OCT8
    s.n = unit_or_zero(oct_decode(nrm.xy));
#else
    s.n = unit_or_zero(nrm.xyz);
#endif
    s.n = flip ? -s.n : s.n;
#if MATERIAL_TABLE
    // Background pixels read material 0 (an engine's G-buffer may hold any
    // code there; their color is the background anyway).
    table_material(facing == FACING_BACKGROUND ? 0u : code >> 2u, flip, s);
#else
#ifdef GB_SHININESS
    s.shininess = fetch(GB_SHININESS, at).x;
#else
    s.shininess = nrm.w;
#endif
#ifdef GB_AMBIENT
    s.ambient = fetch(GB_AMBIENT, at);
#else
    s.ambient = vec4(0.0);
#endif
    s.diffuse = fetch(GB_DIFFUSE, at);
#ifdef GB_SPECULAR
    s.specular = fetch(GB_SPECULAR, at);
#else
    s.specular = vec4(0.0);
#endif
#ifdef GB_EMISSION
    s.emission = fetch(GB_EMISSION, at);
#else
    s.emission = vec4(0.0);
#endif
#endif
#ifdef GB_TEXEL
    // Texels are colors in [0, 1] (GL_MODULATE); a host-supplied G-buffer may hold others.
    s.texel = clamp(fetch(GB_TEXEL, at), 0.0, 1.0);
#else
    s.texel = vec4(1.0);
#endif
#if MANY_LIGHTS == MANY_LIGHTS_TILED
    vec4 color = light_surface_tiled(s);
#else
    vec4 color = light_surface(s);
#endif
    return facing == FACING_BACKGROUND ? g.background : apply_fog(color, s.P);
}

// Pixels per invocation, side by side in x: two independent pixels give
// llvmpipe's in-order dependency chains (one SIMD row of 8 lanes at a time)
// work to overlap (docs/experiments/throughput.md). The tiled pass keeps one
// pixel per invocation, one workgroup per tile; the host sizes the dispatch
// to match (src/renderer/shade.rs).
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

// llvmpipe (lavapipe) loads a uniform once per SIMD row only outside control
// flow: inside any `if`, loop or after a divergent `return`, each lane fetches
// it separately with a bounds check (about 25 instructions per scalar,
// docs/experiments/throughput.md). So the pixels are shaded at the top level,
// for every lane, and what used to return early (lanes past the image's edge,
// background pixels) is selected or skipped only at the end.
void main() {
    ivec2 size = ivec2(g.fog_mode.zw);
    ivec2 first = ivec2(gl_GlobalInvocationID.xy) * ivec2(PIXELS_X, 1);
#if MANY_LIGHTS == MANY_LIGHTS_TILED
#if MANY_QUAD
    // Each tile is lit by one of the two pipelines (see light_surface_tiled);
    // the test is the same for the whole workgroup.
    uint most = tile_words[tile_lists_start() + 2u];
    if ((most > TILE_QUAD_THRESHOLD) != (SHADE_QUAD_PASS != 0)) return;
#endif
    load_tile_lists();
#endif
    vec4 color[PIXELS_X];
    // Lanes past the edge read the last row or column and store nothing.
    [[unroll]] for (int k = 0; k < PIXELS_X; ++k) color[k] = shade_pixel(min(first + ivec2(k, 0), size - 1));
    [[unroll]] for (int k = 0; k < PIXELS_X; ++k) {
        ivec2 px = first + ivec2(k, 0);
#if OUTPUT_SRGB
        color[k] = srgb_encode(color[k]);
#endif
        if (px.x < size.x && px.y < size.y) imageStore(result, px, color[k]);
    }
}
