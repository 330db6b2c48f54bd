// The OpenGL fixed-function lighting equation, per pixel, as docs/lighting.md
// states it (which follows the project's LIGHTING.md). One function per term
// group; shade.comp is a thin loop around `light_surface`. The includer
// declares the uniforms `g` (ShadeGlobals) and `lights[MAX_GL_LIGHTS]` (GL
// mode) or the texel buffer `light_texels` (many-light mode)
// (aggregates from uniform blocks are not passed by value: SPIR-V copies of
// explicitly laid out structs trip the optimizer).
//
// Edge conventions (docs/lighting.md):
//  - unit(0) = 0: a zero vector normalizes to the zero vector (no NaN);
//  - x^0 = 1 for every x >= 0, including 0^0; bases are clamped to [0, 1]
//    before a power, so rounding above 1 cannot amplify;
//  - the spot cone includes its boundary (cos >= cos(cutoff)).

// Light fields. GL mode: the uniform array `lights`. Many-light mode: the
// uniform texel buffer `light_texels`, LIGHT_TEXELS RGBA32F texels per light
// holding GpuLight's members in order (one of lavapipe's fast paths).
#if MANY_LIGHTS
#define LIGHT_TEXEL(i, k) texelFetch(light_texels, int(i) * int(LIGHT_TEXELS) + (k))
#define L_AMBIENT(i) LIGHT_TEXEL(i, 0)
#define L_DIFFUSE(i) LIGHT_TEXEL(i, 1)
#define L_SPECULAR(i) LIGHT_TEXEL(i, 2)
#define L_POSITION(i) LIGHT_TEXEL(i, 3)
#define L_SPOT_DIRECTION(i) LIGHT_TEXEL(i, 4)
#define L_ATTENUATION(i) LIGHT_TEXEL(i, 5)
#define L_SPOT(i) LIGHT_TEXEL(i, 6)
#define L_FLAP_MIN(i) LIGHT_TEXEL(i, 7)
#define L_FLAP_MAX(i) LIGHT_TEXEL(i, 8)
#else
#define L_AMBIENT(i) lights[i].ambient
#define L_DIFFUSE(i) lights[i].diffuse
#define L_SPECULAR(i) lights[i].specular
#define L_POSITION(i) lights[i].position
#define L_SPOT_DIRECTION(i) lights[i].spot_direction
#define L_ATTENUATION(i) lights[i].attenuation
#define L_SPOT(i) lights[i].spot
#define L_FLAP_MIN(i) lights[i].flap_min
#define L_FLAP_MAX(i) lights[i].flap_max
#endif

// Features: compile-time constants in a specialized variant (the driver's
// compiler then drops what a scene does not use), uniforms in the general one.
#ifdef SPECIALIZED
#if !MANY_LIGHTS
#define LIGHT_COUNT SPEC_LIGHT_COUNT
#define IS_POSITIONAL(i) (((SPEC_POSITIONAL_MASK >> (i)) & 1u) != 0u)
#define IS_SPOT(i) (((SPEC_SPOT_MASK >> (i)) & 1u) != 0u)
#define IS_ATTENUATED(i) (((SPEC_ATTENUATED_MASK >> (i)) & 1u) != 0u)
#endif
#define LOCAL_VIEWER (SPEC_LOCAL_VIEWER != 0)
#define TWO_SIDE (SPEC_TWO_SIDE != 0)
#define SEPARATE_SPECULAR (SPEC_SEPARATE_SPECULAR != 0)
#define FOG_MODE SPEC_FOG_MODE
#define FOG_DISTANCE (SPEC_FOG_COORD != FOG_COORD_EYE_Z)
#define HAS_AMBIENT (SPEC_AMBIENT != 0)
#define HAS_SPECULAR (SPEC_SPECULAR != 0)
#define HAS_EMISSION (SPEC_EMISSION != 0)
#define HAS_ATT_CLAMP (SPEC_ATT_CLAMP != 0)
#define HAS_FLAPS (SPEC_FLAPS != 0)
#define HAS_CONELESS (SPEC_CONELESS != 0)
#define SPECULAR_PHONG (SPEC_PHONG != 0)
#else
// The general pipeline reads its feature words at a run-time index (0, but
// no compiler can know it: the dispatch's workgroup count in z is 1).
// Lavapipe (Mesa 22.3) otherwise inlines the uniforms that decide its
// branches and loops and, where that shrinks the shader enough (a scene that
// uses few features), compiles and keeps a new copy of the lighting shader
// at every dispatch: a leak of hundreds of KiB a frame (docs/lavapipe.md).
// Uniforms at run-time offsets are not inlined.
#define RUNTIME_ZERO (gl_NumWorkGroups.z - 1u)
#define GENERAL_WORD(v, c) ((v)[RUNTIME_ZERO + (c)])
#if !MANY_LIGHTS
#define LIGHT_COUNT GENERAL_WORD(g.model, 0u)
#define IS_POSITIONAL(i) (lights[i].position.w != 0.0)
#define IS_SPOT(i) (lights[i].spot.x != 0.0)
#define IS_ATTENUATED(i) true
#endif
#define LOCAL_VIEWER (GENERAL_WORD(g.model, 1u) != 0u)
#define TWO_SIDE (GENERAL_WORD(g.model, 2u) != 0u)
#define SEPARATE_SPECULAR (GENERAL_WORD(g.model, 3u) != 0u)
#define FOG_MODE GENERAL_WORD(g.fog_mode, 0u)
#define FOG_DISTANCE (GENERAL_WORD(g.fog_mode, 1u) != FOG_COORD_EYE_Z)
#define HAS_AMBIENT true
#define HAS_SPECULAR true
#define HAS_EMISSION true
#define HAS_ATT_CLAMP true
#define HAS_FLAPS true
#define HAS_CONELESS true
#define SPECULAR_PHONG (GENERAL_WORD(g.ext, 0u) != 0u)
#endif

// Many-light mode: the count comes from the uniforms; light kinds are read
// per light, except that a specialized variant compiles in the kinds every
// light has (SPEC_KINDS_ALL) or none has (bits missing from SPEC_KINDS_ANY).
// Kind bits: KIND_POSITIONAL, KIND_SPOT, KIND_ATTENUATED (src/shader_defs.rs).
#if MANY_LIGHTS
#ifdef SPECIALIZED
#define LIGHT_COUNT g.many.x
#else
#define LIGHT_COUNT GENERAL_WORD(g.many, 0u)
#endif
#ifdef SPECIALIZED
#define KIND_BIT(bit, test) (((SPEC_KINDS_ALL & (bit)) != 0u) || (((SPEC_KINDS_ANY & (bit)) != 0u) && (test)))
#else
#define KIND_BIT(bit, test) (test)
#endif
#define IS_POSITIONAL(i) KIND_BIT(KIND_POSITIONAL, L_POSITION(i).w != 0.0)
#define IS_SPOT(i) KIND_BIT(KIND_SPOT, L_SPOT(i).x != 0.0)
#define IS_ATTENUATED(i) KIND_BIT(KIND_ATTENUATED, true)
#endif

struct Surface {
    vec3 P;           // eye-space position
    vec3 n;           // unit normal, already flipped for two-sided back faces
    vec4 ambient;
    vec4 diffuse;
    vec4 specular;
    vec4 emission;
    float shininess;
    vec4 texel;
};

// From src/shader_defs.rs (macros, like every number shared with the host):
// MIN_ATTENUATION_DENOMINATOR, whose reciprocal is the largest attenuation;
// FLT_MAX, the largest finite float32; FLT_MIN_NORMAL, the smallest normal
// float32: vectors whose components are all below it count as zero (GPUs may
// flush subnormals to zero, so their direction is unknowable); COLOR_RANGE:
// products of colors are kept within +-COLOR_RANGE, so that colors whose
// products overflow float32 saturate instead of meeting as inf - inf = NaN.
// The output is clamped to [0, 1], so only the sign of such terms matters.

// Exact scaling by powers of two, built from the exponent bits: for a
// positive m >= FLT_MIN_NORMAL, m * pow2_scale(m) lies in [1, 2) (in [1, 4)
// for m >= 2^126, where the scale is held at the smallest normal 2^-126),
// and pow2_unscale(m) is 1 / pow2_scale(m). Multiplying by them is exact,
// unlike a division, whose error Vulkan bounds (2.5 ULP) only for divisors
// in [2^-126, 2^126], and which may turn an exact 0 or 1 into a neighbour
// (docs/precision.md).
uint pow2_exponent(float m) {
    return min(floatBitsToUint(m) >> 23u, 253u);
}

float pow2_scale(float m) {
    return uintBitsToFloat((254u - pow2_exponent(m)) << 23u);
}

float pow2_unscale(float m) {
    return uintBitsToFloat(pow2_exponent(m) << 23u);
}

// Normalizes v without overflow or underflow: scale by a power of two near
// the largest component first (exact, so a zero component stays exactly
// zero and n·l = 0 stays exactly 0 on any device). Returns 0 for the zero
// (or all-subnormal) vector. Branch-free (SIMD lanes run both sides of a
// branch): the zero case is selected at the end. (Returning axis-aligned
// vectors exactly, against inversesqrt(1)'s allowed 2 ULP, cost 16% of the
// lighting pass on lavapipe: docs/experiments/precision.md.)
vec3 unit_or_zero(vec3 v) {
    vec3 a = abs(v);
    float m = max(a.x, max(a.y, a.z));
    vec3 w = v * pow2_scale(max(m, FLT_MIN_NORMAL));
    vec3 u = w * inversesqrt(dot(w, w));
    return m < FLT_MIN_NORMAL ? vec3(0.0) : u;
}

// |v| without overflow or underflow (0 for an all-subnormal vector); scaled
// and branch-free as unit_or_zero.
float safe_length(vec3 v) {
    vec3 a = abs(v);
    float m = max(a.x, max(a.y, a.z));
    float m1 = max(m, FLT_MIN_NORMAL);
    vec3 w = v * pow2_scale(m1);
    float len = sqrt(dot(w, w)) * pow2_unscale(m1);
    return m < FLT_MIN_NORMAL ? 0.0 : len;
}

// 1 / x for x in [MIN_ATTENUATION_DENOMINATOR, +inf]: the division is by a
// number in [1, 4), so within Vulkan's 2.5 ULP bound for any x, and the
// powers of two are exact (unless 1 / x is below the smallest normal, where
// it may round or flush).
float reciprocal(float x) {
    float c = clamp(x, MIN_ATTENUATION_DENOMINATOR, FLT_MAX);
    float scale = pow2_scale(c);
    return (1.0 / (c * scale)) * scale;
}

// (a·b)^e for unit vectors a, b, with x^0 = 1 (also 0^0) and the base taken
// in [0, 1]. Near a·b = 1 a large exponent amplifies the rounding of the dot
// product (its absolute error is about 1e-7); instead 1 - a·b is computed as
// |a - b|^2 / 2, whose rounding is relative, and ln(1 - t) by the series of
// 2 atanh(-t / (2 - t)) for t < 0.1, ln(a·b) otherwise; then exp(e ln).
// Exponents below 0 are invalid input and count as 0. Branch-free: SIMD
// lanes run both sides of a branch, so one logarithm and one exponential
// serve both ranges, and the edge cases are selected at the end.
float cos_pow(vec3 a, vec3 b, float e) {
    float c = dot(a, b);
#if MATH_MODE == MATH_EXP2
    // The usual shader form, on the clamped dot product.
    float p = exp2(e * log2(clamp(c, 0.0, 1.0)));
#elif MATH_MODE == MATH_SCHLICK
    // Schlick's rational approximation of x^e (Graphics Gems IV, 1994).
    float x = clamp(c, 0.0, 1.0);
    float p = x / (e - e * x + x);
#else
    vec3 d = a - b;
    float t = 0.5 * dot(d, d);
    // The series' argument kept below 1 on the lanes that take the logarithm.
    float u = min(t, 0.1) / (2.0 - min(t, 0.1));
    float u2 = u * u;
    float series = -2.0 * u * (1.0 + u2 * (1.0 / 3.0 + u2 * (0.2 + u2 * (1.0 / 7.0))));
    float ln = t < 0.1 ? series : log(clamp(c, FLT_MIN_NORMAL, 1.0));
    float p = exp(e * ln);
#endif
    return e <= 0.0 ? 1.0 : (c <= 0.0 ? 0.0 : p);
}

// a * b, saturated to +-COLOR_RANGE (never inf, so never inf - inf later).
vec3 color_mul(vec3 a, vec3 b) {
    return clamp(a * b, -COLOR_RANGE, COLOR_RANGE);
}

// att_i * spot_i and the unit vector towards light i.
float light_factor(uint i, vec3 P, out vec3 VP) {
    float att = 1.0;
    if (!IS_POSITIONAL(i)) {
        VP = unit_or_zero(L_POSITION(i).xyz);
    } else {
        // The host divides by w in float64 and sends w = 1.
        vec3 to_light = L_POSITION(i).xyz - P;
        VP = unit_or_zero(to_light);
        if (IS_ATTENUATED(i)) {
            float d = safe_length(to_light);
            vec3 k = L_ATTENUATION(i).xyz;
            float denominator = k.x + k.y * d + k.z * d * d;
            // Capped where the denominator vanishes (k0 = 0 at d = 0), so that
            // att * 0 stays 0 instead of NaN; the clamped color is 1 there anyway.
            att = reciprocal(denominator);
            // The lecture notes' clamped attenuation.
            bool clamped = HAS_ATT_CLAMP && (uint(L_SPOT(i).w) & LIGHT_CLAMP) != 0u;
            att = clamped ? min(att, 1.0) : att;
        }
    }
    float spot = 1.0;
    if (IS_SPOT(i)) {
        // GL spot lights and Warn lights: dot+(-VP, L')^p inside the cone (a
        // Warn light may have none).
        vec3 to_point = -VP;
        vec3 axis = L_SPOT_DIRECTION(i).xyz;
        float cos_cutoff = L_SPOT_DIRECTION(i).w;
        float c = dot(to_point, axis);
        // Inside the cone: angle <= cutoff, boundary included. Below 45 degrees
        // the test uses sin^2 of the angle (|to_point x axis|^2), which float32
        // resolves to about 1e-7 rad; cos(angle) near 1 only to about 3e-4 rad.
        // cross(to_point, axis), written out: GLSL.std.450's Cross cannot
        // carry NoContraction, and drivers lower it with a fused multiply-add.
        bool has_cone = !HAS_CONELESS || (uint(L_SPOT(i).w) & LIGHT_CONE) != 0u;
#if DEVICE_CLASS_GPU
        // A GPU branches on the light's cutoff, which every lane that
        // evaluates this light shares (in tiled mode lanes of different
        // depth slices may walk different lights), and makes one test
        // (docs/gpu-compilers.md).
        bool in_cone;
        if (cos_cutoff > 0.70710678) {
            vec3 x = to_point.yzx * axis.zxy - to_point.zxy * axis.yzx;
            in_cone = c > 0.0 && dot(x, x) <= L_SPOT(i).y;
        } else {
            in_cone = c >= cos_cutoff;
        }
        bool inside = !has_cone || in_cone;
#else
        // Both tests are made and one is selected: llvmpipe would run both
        // sides of a branch anyway, and loads uniforms lane by lane inside one.
        vec3 x = to_point.yzx * axis.zxy - to_point.zxy * axis.yzx;
        bool narrow = c > 0.0 && dot(x, x) <= L_SPOT(i).y;
        bool wide = c >= cos_cutoff;
        bool inside = !has_cone || (cos_cutoff > 0.70710678 ? narrow : wide);
#endif
        spot = inside ? cos_pow(to_point, axis, L_ATTENUATION(i).w) : 0.0;
    }
    // Warn flaps: nothing outside the light's world-space box (boundary included).
    if (HAS_FLAPS) {
        vec3 W = (eye_to_world * vec4(P, 1.0)).xyz;
        bool outside = any(lessThan(W, L_FLAP_MIN(i).xyz)) || any(greaterThan(W, L_FLAP_MAX(i).xyz));
        spot = (uint(L_SPOT(i).w) & LIGHT_FLAPS) != 0u && outside ? 0.0 : spot;
    }
    return att * spot;
}

#if MANY_LIGHTS == MANY_LIGHTS_TILED
// Tiled mode splits each tile's covered pixels by eye-space depth into
// MANY_SLICES equal slices of [lo, hi], the depth range of the tile's box
// (lo <= z <= hi), each with its own light mask (cull.comp). `t` is z's place
// in [0, 1]; a tile whose depth range is below 1e-3 of its depth is one
// slice (so the rounding of z, at most a few units in the last place,
// moves t by at most 1e-3 of a slice; cull.comp adds a pixel within
// TILE_SLICE_MARGIN of a slice boundary to both slices).
const float TILE_SLICE_MARGIN = 1.0 / 64.0;

float tile_depth_t(float z, float lo, float hi) {
    precise float range = hi - lo;
    precise float t = (z - lo) / range;
    return range > 1e-3 * max(abs(lo), abs(hi)) ? clamp(t, 0.0, 1.0) : 0.0;
}

// Words per tile in the tile buffer: TILE_HEADER_WORDS, then per slice
// g.many.y mask and g.many.w summary words. cull.comp writes them,
// shade.comp reads them (renderer::pack::tile_stride on the host).
uint tile_lists_stride() {
    return TILE_HEADER_WORDS + MANY_SLICES * (g.many.y + g.many.w);
}

// Where this workgroup's tile's lists start (one workgroup per tile,
// row-major).
uint tile_lists_start() {
    return (gl_WorkGroupID.y * g.many.z + gl_WorkGroupID.x) * tile_lists_stride();
}

uint tile_depth_slice(float t) {
    // MANY_SLICES is a power of two: the product is exact.
    return min(uint(t * float(MANY_SLICES)), MANY_SLICES - 1u);
}
#endif

// Adds light i's terms at s to primary and secondary. VE: the direction to
// the viewer.
void add_light(uint i, Surface s, vec3 VE, inout vec3 primary, inout vec3 secondary) {
#if MANY_LIGHTS
    // The cut-off (docs/lighting.md, "Many-light mode"): a positional light is
    // left out beyond its cut-off radius (+inf: never). Tiled and brute force
    // make this same test per pixel, so they apply the same lights.
    if (IS_POSITIONAL(i) && safe_length(L_POSITION(i).xyz - s.P) > L_SPOT(i).z) return;
#endif
    vec3 VP;
    float k = light_factor(i, s.P, VP);
    float ndl = dot(s.n, VP);
    vec3 lit = max(ndl, 0.0) * color_mul(s.diffuse.rgb, L_DIFFUSE(i).rgb);
    if (HAS_AMBIENT) lit += color_mul(s.ambient.rgb, L_AMBIENT(i).rgb);
    // k is at most 1e30, the colors at most 2e37: the products may reach
    // inf, so saturate them before summing over lights.
    primary += clamp(k * lit, -COLOR_RANGE, COLOR_RANGE);
    if (HAS_SPECULAR) {
        float f = ndl > 0.0 ? 1.0 : 0.0;
        // GL's half vector, or the notes' reflection vector R = 2 (n.VP) n - VP.
        // A half-vector sum shorter than the unit vectors' rounding allows
        // (HALF_VECTOR_NOISE, from src/shader_defs.rs) is zero: at VP = -VE
        // its direction would be whatever the device's rounding made it.
        vec3 half_sum = VP + VE;
        float half_sq = dot(half_sum, half_sum);
        vec3 H = half_sq < HALF_VECTOR_NOISE ? vec3(0.0) : unit_or_zero(half_sum);
        float power = SPECULAR_PHONG ? cos_pow(2.0 * ndl * s.n - VP, VE, s.shininess)
                                     : cos_pow(s.n, H, s.shininess);
        vec3 specular = f * power * color_mul(s.specular.rgb, L_SPECULAR(i).rgb);
        secondary += clamp(k * specular, -COLOR_RANGE, COLOR_RANGE);
    }
}

// Emission plus the scene ambient term: where the primary color starts.
vec3 unlit_primary(Surface s) {
    vec3 primary = HAS_EMISSION ? s.emission.rgb : vec3(0.0);
    if (HAS_AMBIENT) primary += color_mul(s.ambient.rgb, g.scene_ambient.rgb);
    return primary;
}

vec3 to_viewer(Surface s) {
    return LOCAL_VIEWER ? unit_or_zero(-s.P) : vec3(0.0, 0.0, 1.0);
}

// Clamping, texturing and the color sum of the summed terms.
vec4 combine_color(Surface s, vec3 primary, vec3 secondary) {
    vec3 rgb;
    if (!SEPARATE_SPECULAR) {
        rgb = clamp(clamp(primary + secondary, 0.0, 1.0) * s.texel.rgb, 0.0, 1.0);
    } else {
        rgb = clamp(clamp(primary, 0.0, 1.0) * s.texel.rgb + clamp(secondary, 0.0, 1.0), 0.0, 1.0);
    }
    return vec4(rgb, clamp(s.diffuse.a, 0.0, 1.0) * s.texel.a);
}

// The lit color of one covered pixel (before fog), per LIGHTING.md, with
// every light (GL mode: the eight slots; many-light brute force: all of them).
vec4 light_surface(Surface s) {
    vec3 primary = unlit_primary(s);
    vec3 secondary = vec3(0.0);
    vec3 VE = to_viewer(s);
#if MANY_LIGHTS
    // Four lights per iteration: llvmpipe ends a shader's loops after 65535
    // iterations in all (its guard against endless loops), which would
    // silently drop the lights beyond; MAX_MANY_LIGHTS / 4 stays below it.
    for (uint block = 0u; block < LIGHT_COUNT; block += 4u) {
        [[unroll]] for (uint k = 0u; k < 4u; ++k) {
            if (block + k < LIGHT_COUNT) add_light(block + k, s, VE, primary, secondary);
        }
    }
#else
#ifdef SPECIALIZED
    // A constant count: unrolled, so every light's uniforms have constant
    // offsets.
    [[unroll]] for (uint i = 0u; i < LIGHT_COUNT; ++i) {
        add_light(i, s, VE, primary, secondary);
    }
#else
    // A count known only at run time. Unrolled, the compiler guards a copy
    // for each of the MAX_GL_LIGHTS slots, and llvmpipe runs every copy
    // whether its guard holds or not (all eight lights' cost for one).
    [[dont_unroll]] for (uint i = 0u; i < LIGHT_COUNT; ++i) {
        add_light(i, s, VE, primary, secondary);
    }
#endif
#endif
    return combine_color(s, primary, secondary);
}

// Fog (GL 2.1 section 3.10), applied to the clamped color; alpha is unchanged.
vec4 apply_fog(vec4 color, vec3 P) {
    if (FOG_MODE == FOG_NONE) return color;
    // FOG_COORD_EYE_DISTANCE or FOG_COORD_EYE_Z.
    float z = FOG_DISTANCE ? safe_length(P) : abs(P.z);
    float f;
    if (FOG_MODE == FOG_LINEAR) {
        f = (g.fog_params.y - z) * g.fog_params.w;
    } else if (FOG_MODE == FOG_DEPTH_CUE) {
        // Depth cueing (lecture notes): fog_params = (z_b, s_b,
        // (s_f - s_b) / (z_f - z_b) in float64, s_f).
        float s0 = g.fog_params.y + (z - g.fog_params.x) * g.fog_params.z;
        f = clamp(s0, min(g.fog_params.y, g.fog_params.w), max(g.fog_params.y, g.fog_params.w));
    } else if (FOG_MODE == FOG_EXP) {
        f = exp(-g.fog_params.z * z);
    } else {  // FOG_EXP2
        float t = g.fog_params.z * z;
        f = exp(-t * t);
    }
    f = clamp(f, 0.0, 1.0);
    return vec4(f * color.rgb + (1.0 - f) * g.fog_color.rgb, color.a);
}
