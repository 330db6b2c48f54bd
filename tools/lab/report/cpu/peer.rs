//! The float32 peer: `docs/lighting.md` in float32 with the GPU shader's
//! edge conventions and stable math (`glsl/include/lighting.glsl`), written
//! for a CPU's vector units.
//!
//! - **Per frame**, once: every light's constants in float64, rounded once
//!   (`xyz / w`, the unit spot axis, `cos` and `sin²` of the cutoff; for a
//!   directional light its direction and whole spot factor, which are the
//!   same at every pixel), fog's `1 / (end − start)` and depth-cue slope.
//! - **Per block** of [`BLOCK`] pixels of a row: the G-buffer planes are read
//!   (any layout: missing channels take the lighting pass's defaults, a
//!   material table is looked up per pixel) into structure-of-arrays lanes;
//!   then each light runs as a few loops over the block's lanes, with the
//!   light's kind chosen outside them (positional or directional, cone test,
//!   exponent, flaps, specular model), and the loops' bodies are
//!   straight-line float32 (selects, no calls: [`super::math`] supplies
//!   `exp`/`ln`), which LLVM vectorizes.
//! - **Per row**, in parallel (rayon); with AVX2 and FMA detected at run
//!   time, the row function is compiled for them (eight lanes, fused
//!   multiply-adds in the polynomials and dot products), else for the
//!   target's baseline (SSE2 on x86-64: four lanes, no FMA).

// The lane loops index several lanes with the same pixel index `j` (or
// component `c`): the form LLVM vectorizes, and clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use deferlight::lighting::{
    ColorControl, FogCoord, FogMode, Light, LightingParams, Material, SpecularModel,
};
use deferlight::renderer::features::Channel;
use deferlight::renderer::gbuffer::data::MaterialTable;
use deferlight::renderer::GBufferData;
use deferlight::shader_defs::{FACING_BACK, FACING_BACKGROUND};
use rayon::prelude::*;

use super::math::{exp, ln_atanh, madd, split, to_u32_saturating};

/// Pixels per block: the lanes of one block (about 9 KiB) stay in L1.
pub const BLOCK: usize = 64;

/// Colors are saturated at this magnitude before and after the light factor,
/// as the shader does.
const SATURATE: f32 = deferlight::shader_defs::COLOR_RANGE;
/// The attenuation denominator's floor.
const MIN_DENOMINATOR: f32 = deferlight::shader_defs::MIN_ATTENUATION_DENOMINATOR;
/// The attenuation's cap, `1 / MIN_DENOMINATOR`.
const MAX_ATTENUATION: f32 = 1e30;
/// Cutoffs with a cosine above this (below 45°) are tested by `sin²` (the
/// shader's 0.70710678, the same float32).
const NARROW_CONE: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// The instruction set the row function is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The compilation target's baseline (SSE2 on x86-64), no FMA.
    Baseline,
    /// AVX2 and FMA (x86-64 only; use where [`Isa::detect`] found them).
    Avx2Fma,
}

impl Isa {
    /// The best this CPU supports.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            return Isa::Avx2Fma;
        }
        Isa::Baseline
    }

    /// A name for reports: `avx2+fma` or `baseline`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2Fma => "avx2+fma",
        }
    }
}

/// The float32 peer at every pixel (row-major), the background where the
/// G-buffer has no geometry; `isa` must be supported by this CPU
/// ([`Isa::detect`]); [`Isa::Avx2Fma`] on a CPU without it panics.
pub fn shade(params: &LightingParams, g: &GBufferData, isa: Isa) -> Vec<[f32; 4]> {
    let width = g.width as usize;
    let n = width * g.height as usize;
    let mut out = vec![params.background; n];
    let Some(planes) = Planes::new(g).filter(|_| n > 0) else {
        return out;
    };
    assert!(
        isa == Isa::Baseline || isa == Isa::detect(),
        "{} is not available on this CPU",
        isa.name()
    );
    let frame = Frame::new(params);
    out.par_chunks_mut(width)
        .enumerate()
        .for_each(|(y, row)| shade_row(isa, &frame, &planes, y * width, row));
    out
}

fn shade_row(isa: Isa, frame: &Frame, planes: &Planes, start: usize, row: &mut [[f32; 4]]) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `shade` checked that this CPU has AVX2 and FMA.
        Isa::Avx2Fma => unsafe { shade_row_avx2_fma(frame, planes, start, row) },
        _ => shade_row_with::<false>(frame, planes, start, row),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn shade_row_avx2_fma(frame: &Frame, planes: &Planes, start: usize, row: &mut [[f32; 4]]) {
    shade_row_with::<true>(frame, planes, start, row)
}

/// One row (pixels `start..start + row.len()` of the G-buffer), block by block.
#[inline(always)]
fn shade_row_with<const FMA: bool>(
    frame: &Frame,
    planes: &Planes,
    start: usize,
    row: &mut [[f32; 4]],
) {
    let mut block = Block::new();
    let mut pad = Pad {
        position: [[0.0; 4]; BLOCK],
        rest: [[[0.0; 4]; BLOCK]; 6],
    };
    for (b, out) in row.chunks_mut(BLOCK).enumerate() {
        let src = planes.block(start + b * BLOCK, out.len(), &mut pad);
        if !block.load(&src, planes.table.as_ref(), frame.two_side) {
            continue; // all background: `out` already holds it
        }
        block.geometry::<FMA>(frame);
        for light in &frame.lights {
            block.light::<FMA>(frame, light);
        }
        block.finish::<FMA>(frame, out);
    }
}

// ---------------------------------------------------------------- per frame

/// Scene-wide constants.
struct Frame {
    lights: Vec<LightK>,
    scene_ambient: [f32; 3],
    local_viewer: bool,
    two_side: bool,
    separate_specular: bool,
    phong: bool,
    fog: Option<FogK>,
    background: [f32; 4],
    /// Eye to world, rows 0–2 (Warn flaps), rounded to float32.
    eye_to_world: [[f32; 4]; 3],
}

struct LightK {
    ambient: [f32; 3],
    diffuse: [f32; 3],
    specular: [f32; 3],
    /// Some specular channel is nonzero (else the specular term is exactly 0).
    has_specular: bool,
    kind: Kind,
    /// Warn flaps: the world-space box `[min, max]` (±inf where open).
    flaps: Option<([f32; 3], [f32; 3])>,
}

enum Kind {
    /// The same `VP` and spot factor at every pixel; attenuation 1.
    Directional { vp: [f32; 3], factor: f32 },
    Positional {
        /// `xyz / w`.
        position: [f32; 3],
        attenuation: [f32; 3],
        clamp: bool,
        spot: Option<SpotK>,
    },
}

struct SpotK {
    /// `unit(spot_direction)`.
    axis: [f32; 3],
    cone: Cone,
    /// The direction factor's exponent (GL spot or Warn).
    exponent: f32,
}

#[derive(Clone, Copy)]
enum Cone {
    /// A Warn light without a cone.
    None,
    /// Below 45°: inside where `dot > 0` and `|to_point × axis|² ≤ sin²(cutoff)`.
    Sin2(f32),
    /// Inside where `dot ≥ cos(cutoff)`.
    Cos(f32),
}

struct FogK {
    mode: FogModeK,
    distance: bool,
    color: [f32; 3],
}

enum FogModeK {
    /// Linear fog with `start == end` (invalid input; the reference's step).
    Step {
        end: f32,
    },
    Linear {
        end: f32,
        inv_range: f32,
    },
    Exp {
        density: f32,
    },
    Exp2 {
        density: f32,
    },
    DepthCue {
        back: f32,
        back_scale: f32,
        slope: f32,
        lo: f32,
        hi: f32,
    },
}

type D3 = [f64; 3];

/// `unit(v)` in float64 with the reference's rule (all components below the
/// smallest normal float32: zero).
fn unit64(v: D3) -> D3 {
    let largest = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if largest < f64::from(f32::MIN_POSITIVE) {
        return [0.0; 3];
    }
    let w = v.map(|c| c / largest);
    let len = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    w.map(|c| c / len)
}

fn to_f32(v: D3) -> [f32; 3] {
    v.map(|c| c as f32)
}

fn rgb(c: [f32; 4]) -> [f32; 3] {
    [c[0], c[1], c[2]]
}

/// `cos` of degrees, exactly 0 at 90.
fn cos_degrees(deg: f64) -> f64 {
    if deg == 90.0 {
        0.0
    } else {
        deg.to_radians().cos()
    }
}

impl Frame {
    fn new(params: &LightingParams) -> Self {
        let m = &params.light_model;
        let rows = params
            .eye_to_world
            .unwrap_or(glam::DMat4::IDENTITY)
            .as_mat4();
        Frame {
            lights: params.lights.iter().map(LightK::new).collect(),
            scene_ambient: rgb(m.ambient),
            local_viewer: m.local_viewer,
            two_side: m.two_side,
            separate_specular: m.color_control == ColorControl::SeparateSpecular,
            phong: m.specular_model == SpecularModel::Phong,
            fog: params.fog.map(|f| {
                let (start, end) = (f64::from(f.start), f64::from(f.end));
                let mode = match f.mode {
                    FogMode::Linear if start == end => FogModeK::Step { end: f.end },
                    FogMode::Linear => FogModeK::Linear {
                        end: f.end,
                        inv_range: (1.0 / (end - start)) as f32,
                    },
                    FogMode::Exp => FogModeK::Exp { density: f.density },
                    FogMode::Exp2 => FogModeK::Exp2 { density: f.density },
                    FogMode::DepthCue => {
                        let (sf, sb) = (f64::from(f.front_scale), f64::from(f.back_scale));
                        FogModeK::DepthCue {
                            back: f.end,
                            back_scale: f.back_scale,
                            slope: ((sf - sb) / (start - end)) as f32,
                            lo: f.front_scale.min(f.back_scale),
                            hi: f.front_scale.max(f.back_scale),
                        }
                    }
                };
                FogK {
                    mode,
                    distance: f.coord == FogCoord::EyeDistance,
                    color: rgb(f.color).map(|c| c.clamp(0.0, 1.0)),
                }
            }),
            background: params.background,
            eye_to_world: [0, 1, 2].map(|k| rows.row(k).to_array()),
        }
    }
}

impl LightK {
    fn new(l: &Light) -> Self {
        // GL spot: its cutoff and exponent (no spot at cutoff 180). Warn: its
        // exponent and optional cone.
        let (spot, cone_deg, exponent) = match &l.warn {
            Some(w) => (true, w.cone_deg.map_or(180.0, f64::from), w.exponent),
            None => (
                l.spot_cutoff != 180.0,
                f64::from(l.spot_cutoff),
                l.spot_exponent,
            ),
        };
        let axis = unit64(l.spot_direction.map(f64::from));
        let p = l.position.map(f64::from);
        let kind = if l.is_directional() {
            let vp = unit64([p[0], p[1], p[2]]);
            let factor = if !spot {
                1.0
            } else {
                let cos = -(vp[0] * axis[0] + vp[1] * axis[1] + vp[2] * axis[2]);
                if cone_deg != 180.0 && cos < cos_degrees(cone_deg) {
                    0.0
                } else if exponent <= 0.0 {
                    1.0
                } else {
                    cos.clamp(0.0, 1.0).powf(f64::from(exponent))
                }
            };
            Kind::Directional {
                vp: to_f32(vp),
                factor: factor as f32,
            }
        } else {
            let cone = if cone_deg == 180.0 {
                Cone::None
            } else {
                let cos = cos_degrees(cone_deg) as f32;
                if cos > NARROW_CONE {
                    let sin = cone_deg.to_radians().sin();
                    Cone::Sin2((sin * sin) as f32)
                } else {
                    Cone::Cos(cos)
                }
            };
            Kind::Positional {
                position: to_f32([p[0] / p[3], p[1] / p[3], p[2] / p[3]]),
                attenuation: l.attenuation,
                clamp: l.attenuation_clamp,
                spot: spot.then_some(SpotK {
                    axis: to_f32(axis),
                    cone,
                    exponent,
                }),
            }
        };
        let flaps = l.warn.filter(|w| w.has_flaps()).map(|w| {
            let side = |s: usize, open: f32| w.flaps.map(|f| f.map_or(open, |f| f[s]));
            (side(0, f32::NEG_INFINITY), side(1, f32::INFINITY))
        });
        LightK {
            ambient: rgb(l.ambient),
            diffuse: rgb(l.diffuse),
            specular: rgb(l.specular),
            has_specular: rgb(l.specular).iter().any(|c| *c != 0.0),
            kind,
            flaps,
        }
    }
}

// ------------------------------------------------------------ the G-buffer

type Pixels = [[f32; 4]; BLOCK];

/// The planes of a G-buffer, by channel (`None`: the layout leaves it out).
struct Planes<'a> {
    /// Pixels below this index exist in every plane (a malformed G-buffer
    /// with short planes reads as background beyond).
    valid: usize,
    position: &'a [[f32; 4]],
    /// Normal, ambient, diffuse, specular, emission, texel.
    rest: [Option<&'a [[f32; 4]]>; 6],
    table: Option<Table>,
}

/// Indices into [`Planes::rest`].
const NORMAL: usize = 0;
const AMBIENT: usize = 1;
const DIFFUSE: usize = 2;
const SPECULAR: usize = 3;
const EMISSION: usize = 4;
const TEXEL: usize = 5;

/// What a channel the layout leaves out reads as (`GBufferData::point`):
/// zero normal and shininess, zero ambient, diffuse, specular and emission
/// with alpha 1, a white texel.
const DEFAULTS: [[f32; 4]; 6] = [
    [0.0; 4],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0, 1.0],
    [1.0; 4],
];

/// A material table as flat entries: `2 i` front and `2 i + 1` back of
/// material `i`, then the default material twice (for indices past the end,
/// as `GBufferData::point` reads them). Each entry: ambient RGB, diffuse
/// RGBA, specular RGB, emission RGB, shininess.
struct Table {
    entries: Vec<[f32; 16]>,
    two_side: bool,
}

impl Table {
    fn new(t: &MaterialTable) -> Self {
        let entry = |m: &Material| {
            let mut e = [0.0f32; 16];
            e[0..3].copy_from_slice(&m.ambient[..3]);
            e[3..7].copy_from_slice(&m.diffuse);
            e[7..10].copy_from_slice(&m.specular[..3]);
            e[10..13].copy_from_slice(&m.emission[..3]);
            e[13] = m.shininess;
            e
        };
        let default = Material::default();
        let entries = t
            .faces
            .iter()
            .chain(std::iter::once(&(default, default)))
            .flat_map(|(front, back)| [entry(front), entry(back)])
            .collect();
        Table {
            entries,
            two_side: t.two_side,
        }
    }
}

/// One block's pixels of every plane, [`BLOCK`] each.
struct Src<'a> {
    position: &'a Pixels,
    rest: [Option<&'a Pixels>; 6],
}

/// Room for a block's planes where the G-buffer has fewer pixels than a
/// block (the end of a row, a malformed G-buffer).
struct Pad {
    position: Pixels,
    rest: [Pixels; 6],
}

impl<'a> Planes<'a> {
    /// `None` for a G-buffer without positions (all background).
    fn new(g: &'a GBufferData) -> Option<Self> {
        let plane = |c: Channel| {
            g.channels
                .iter()
                .position(|x| *x == c)
                .and_then(|a| g.attachments.get(a))
                .map(Vec::as_slice)
        };
        Some(Planes {
            valid: g.attachments.iter().map(Vec::len).min().unwrap_or(0),
            position: plane(Channel::Position)?,
            rest: [
                Channel::Normal,
                Channel::Ambient,
                Channel::Diffuse,
                Channel::Specular,
                Channel::Emission,
                Channel::Texel,
            ]
            .map(plane),
            table: g.table.as_ref().map(Table::new),
        })
    }

    /// Pixels `base..base + len` (`len ≤ BLOCK`): the planes themselves, or,
    /// for a short block, a copy in `pad` with background beyond.
    #[inline(always)]
    fn block<'b>(&'b self, base: usize, len: usize, pad: &'b mut Pad) -> Src<'b> {
        let end = base + BLOCK;
        if len == BLOCK && end <= self.valid {
            let whole = |p: &'b [[f32; 4]]| -> &'b Pixels {
                p[base..end].try_into().expect("a block of pixels")
            };
            return Src {
                position: whole(self.position),
                rest: self.rest.map(|p| p.map(whole)),
            };
        }
        let n = len.min(self.valid.saturating_sub(base));
        let copy = |dst: &mut Pixels, p: &[[f32; 4]]| {
            dst[..n].copy_from_slice(&p[base..base + n]);
            dst[n..].fill([0.0; 4]); // facing code 0: background
        };
        copy(&mut pad.position, self.position);
        for (dst, p) in pad.rest.iter_mut().zip(&self.rest) {
            if let Some(p) = p {
                copy(dst, p);
            }
        }
        let pad: &'b Pad = pad;
        let mut k = 0;
        Src {
            position: &pad.position,
            rest: self.rest.map(|p| {
                k += 1;
                p.map(|_| &pad.rest[k - 1])
            }),
        }
    }
}

// ------------------------------------------------------------- per block

type Lane = [f32; BLOCK];
type Lane3 = [Lane; 3];

/// One block's pixels as structure-of-arrays lanes. Lanes of background
/// pixels hold harmless values and are not written out.
struct Block {
    covered: [bool; BLOCK],
    p: Lane3,
    /// The stored normal on load; the unit (flipped) normal after `geometry`.
    n: Lane3,
    /// −1 where a back face is lit two-sided, else 1.
    flip: Lane,
    ve: Lane3,
    ambient: Lane3,
    diffuse: Lane3,
    specular: Lane3,
    emission: Lane3,
    shininess: Lane,
    /// `clamp(diffuse.a) · clamp(texel.a)`.
    alpha: Lane,
    /// The texel's RGB, clamped to [0, 1].
    texel: Lane3,
    primary: Lane3,
    secondary: Lane3,
    /// Per light: `VP` and the light factor `att · spot · flaps`.
    vp: Lane3,
    k: Lane,
}

#[inline(always)]
fn clamp01(x: f32) -> f32 {
    let x = if x > 0.0 { x } else { 0.0 };
    if x < 1.0 {
        x
    } else {
        1.0
    }
}

/// Saturates to ±[`SATURATE`].
#[inline(always)]
fn sat(x: f32) -> f32 {
    let x = if x > -SATURATE { x } else { -SATURATE };
    if x < SATURATE {
        x
    } else {
        SATURATE
    }
}

#[inline(always)]
fn dot<const FMA: bool>(a: [f32; 3], b: [f32; 3]) -> f32 {
    madd::<FMA>(a[2], b[2], madd::<FMA>(a[1], b[1], a[0] * b[0]))
}

/// `unit_or_zero(v)` and `safe_length(v)`: scaled by the binade of the
/// largest component first (a power of two, so exactly; its largest
/// component is then in [1, 2), and `|w|²` can neither overflow nor
/// underflow); zero for a vector whose components are all below the smallest
/// normal float32.
#[inline(always)]
fn unit_len<const FMA: bool>(v: [f32; 3]) -> ([f32; 3], f32) {
    let a = v.map(f32::abs);
    let m = if a[0] > a[1] { a[0] } else { a[1] };
    let m = if m > a[2] { m } else { a[2] };
    let ok = m >= f32::MIN_POSITIVE;
    // m = 2^(b − 127) · [1, 2) with biased exponent b; `down` = 2^(127 − b),
    // `up` = 2^(b − 127) (b kept in [1, 253] so both are normal).
    let b = (m.to_bits() >> 23) as i32;
    let b = if b < 1 { 1 } else { b };
    let b = if b > 253 { 253 } else { b };
    let down = f32::from_bits(((254 - b) as u32) << 23);
    let up = f32::from_bits((b as u32) << 23);
    let w = v.map(|c| c * down);
    let len_w = dot::<FMA>(w, w).sqrt();
    let inv_len = 1.0 / len_w;
    let u = w.map(|c| if ok { c * inv_len } else { 0.0 });
    (u, if ok { len_w * up } else { 0.0 })
}

/// `(a·b)^e` for unit vectors with the shader's `cos_pow`: 1 for `e ≤ 0`, 0
/// for `a·b ≤ 0`; near `a·b = 1` (`t = |a − b|²/2 < 0.1`) the logarithm is
/// `ln(1 − t) = 2 atanh(−t/(2 − t))` (`t` is exact where `1 − a·b` would
/// round), else `ln(min(a·b, 1))`; both through one division and one series
/// ([`ln_atanh`]). `c` is `a·b`.
#[inline(always)]
fn cos_pow<const FMA: bool>(a: [f32; 3], b: [f32; 3], c: f32, e: f32) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let t = 0.5 * dot::<FMA>(d, d);
    let (k, m) = split(if c < 1.0 { c } else { 1.0 });
    let near = t < 0.1;
    let (k, num, den) = if near {
        (0.0, -t, 2.0 - t)
    } else {
        (k, m - 1.0, m + 1.0)
    };
    let r = exp::<FMA>(e * ln_atanh::<FMA>(k, num / den));
    let r = if c > 0.0 { r } else { 0.0 };
    if e > 0.0 {
        r
    } else {
        1.0
    }
}

/// One plane's block into four lanes (its components), or `default` where
/// the layout leaves the plane out. A function, not a closure: a closure is
/// compiled on its own, without the caller's target features, when it is
/// not inlined.
#[inline(always)]
fn read_plane(px: Option<&Pixels>, default: [f32; 4], lanes: [&mut Lane; 4]) {
    let [l0, l1, l2, l3] = lanes;
    match px {
        Some(px) => {
            for j in 0..BLOCK {
                let [a, b, c, d] = px[j];
                l0[j] = a;
                l1[j] = b;
                l2[j] = c;
                l3[j] = d;
            }
        }
        None => {
            *l0 = [default[0]; BLOCK];
            *l1 = [default[1]; BLOCK];
            *l2 = [default[2]; BLOCK];
            *l3 = [default[3]; BLOCK];
        }
    }
}

impl Block {
    fn new() -> Self {
        let z = [[0.0; BLOCK]; 3];
        Block {
            covered: [false; BLOCK],
            p: z,
            n: z,
            flip: [1.0; BLOCK],
            ve: z,
            ambient: z,
            diffuse: z,
            specular: z,
            emission: z,
            shininess: [0.0; BLOCK],
            alpha: [0.0; BLOCK],
            texel: z,
            primary: z,
            secondary: z,
            vp: z,
            k: [0.0; BLOCK],
        }
    }

    /// Reads one block of the G-buffer into the lanes (the same surface
    /// points as `GBufferData::point`); false when no pixel is covered. The
    /// lanes of background pixels hold whatever the planes hold there: each
    /// lane is computed on its own and only covered ones are written out.
    #[inline(always)]
    fn load(&mut self, src: &Src, table: Option<&Table>, two_side: bool) -> bool {
        let mut code_f = [0.0; BLOCK];
        let [p0, p1, p2] = &mut self.p;
        read_plane(Some(src.position), [0.0; 4], [p0, p1, p2, &mut code_f]);
        let mut codes = [0u32; BLOCK];
        let mut covered = 0u32;
        for j in 0..BLOCK {
            codes[j] = to_u32_saturating(code_f[j]);
            let facing = codes[j] & 3;
            self.covered[j] = facing != FACING_BACKGROUND;
            covered += u32::from(self.covered[j]);
            self.flip[j] = if facing == FACING_BACK && two_side {
                -1.0
            } else {
                1.0
            };
        }
        if covered == 0 {
            return false;
        }
        let read = |k: usize, lanes: [&mut Lane; 4]| read_plane(src.rest[k], DEFAULTS[k], lanes);
        let mut texel_a = [0.0; BLOCK];
        let [n0, n1, n2] = &mut self.n;
        read(NORMAL, [n0, n1, n2, &mut self.shininess]);
        let [t0, t1, t2] = &mut self.texel;
        read(TEXEL, [t0, t1, t2, &mut texel_a]);
        let mut diffuse_a = [0.0; BLOCK];
        match table {
            None => {
                // The fourth component of ambient, specular and emission is
                // not used: `alpha` is scratch for it until the end.
                let [a0, a1, a2] = &mut self.ambient;
                read(AMBIENT, [a0, a1, a2, &mut self.alpha]);
                let [s0, s1, s2] = &mut self.specular;
                read(SPECULAR, [s0, s1, s2, &mut self.alpha]);
                let [e0, e1, e2] = &mut self.emission;
                read(EMISSION, [e0, e1, e2, &mut self.alpha]);
                let [d0, d1, d2] = &mut self.diffuse;
                read(DIFFUSE, [d0, d1, d2, &mut diffuse_a]);
            }
            Some(t) => {
                let last = t.entries.len() as u32 - 1;
                let mut index = [0u32; BLOCK];
                for j in 0..BLOCK {
                    let back = codes[j] & 3 == FACING_BACK && t.two_side;
                    index[j] = ((codes[j] >> 2) * 2 + u32::from(back)).min(last);
                }
                // Materials are uniform per mesh: most blocks have one entry.
                let first = (0..BLOCK)
                    .find(|&j| self.covered[j])
                    .map_or(0, |j| index[j]);
                let uniform = (0..BLOCK).all(|j| !self.covered[j] || index[j] == first);
                let mut set = |j: usize, e: &[f32; 16]| {
                    for c in 0..3 {
                        self.ambient[c][j] = e[c];
                        self.diffuse[c][j] = e[3 + c];
                        self.specular[c][j] = e[7 + c];
                        self.emission[c][j] = e[10 + c];
                    }
                    diffuse_a[j] = e[6];
                    self.shininess[j] = e[13];
                };
                if uniform {
                    let e = &t.entries[first as usize];
                    for j in 0..BLOCK {
                        set(j, e);
                    }
                } else {
                    for j in 0..BLOCK {
                        set(j, &t.entries[index[j] as usize]);
                    }
                }
            }
        }
        for j in 0..BLOCK {
            for c in 0..3 {
                self.texel[c][j] = clamp01(self.texel[c][j]);
            }
            self.alpha[j] = clamp01(diffuse_a[j]) * clamp01(texel_a[j]);
        }
        true
    }

    /// The unit normal (flipped for two-sided back faces), `VE`, and the
    /// unlit part of the primary color, emission plus the scene ambient term
    /// (kept in `emission`; the lights' terms are summed from 0 beside it).
    #[inline(always)]
    fn geometry<const FMA: bool>(&mut self, frame: &Frame) {
        for j in 0..BLOCK {
            let (n, _) = unit_len::<FMA>([self.n[0][j], self.n[1][j], self.n[2][j]]);
            for c in 0..3 {
                self.n[c][j] = n[c] * self.flip[j];
            }
        }
        if frame.local_viewer {
            for j in 0..BLOCK {
                let (ve, _) = unit_len::<FMA>([-self.p[0][j], -self.p[1][j], -self.p[2][j]]);
                for c in 0..3 {
                    self.ve[c][j] = ve[c];
                }
            }
        } else {
            self.ve = [[0.0; BLOCK], [0.0; BLOCK], [1.0; BLOCK]];
        }
        for c in 0..3 {
            let a = frame.scene_ambient[c];
            for j in 0..BLOCK {
                self.emission[c][j] = sat(self.emission[c][j] + sat(self.ambient[c][j] * a));
                self.primary[c][j] = 0.0;
                self.secondary[c][j] = 0.0;
            }
        }
    }

    /// Adds one light's terms.
    #[inline(always)]
    fn light<const FMA: bool>(&mut self, frame: &Frame, l: &LightK) {
        match &l.kind {
            Kind::Directional { vp, factor } => {
                for c in 0..3 {
                    self.vp[c] = [vp[c]; BLOCK];
                }
                self.k = [*factor; BLOCK];
            }
            Kind::Positional {
                position,
                attenuation,
                clamp,
                spot,
            } => {
                self.positional::<FMA>(*position, *attenuation, *clamp);
                if let Some(s) = spot {
                    let pow = s.exponent > 0.0;
                    match (s.cone, pow) {
                        (Cone::None, false) => {}
                        (Cone::None, true) => self.spot::<FMA, 0, true>(s, 0.0),
                        (Cone::Sin2(x), false) => self.spot::<FMA, 1, false>(s, x),
                        (Cone::Sin2(x), true) => self.spot::<FMA, 1, true>(s, x),
                        (Cone::Cos(x), false) => self.spot::<FMA, 2, false>(s, x),
                        (Cone::Cos(x), true) => self.spot::<FMA, 2, true>(s, x),
                    }
                }
            }
        }
        if let Some((lo, hi)) = &l.flaps {
            self.flaps::<FMA>(frame, *lo, *hi);
        }
        match (l.has_specular, frame.phong) {
            (false, _) => self.terms::<FMA, false, false>(l),
            (true, false) => self.terms::<FMA, true, false>(l),
            (true, true) => self.terms::<FMA, true, true>(l),
        }
    }

    /// `VP` and the attenuation of a positional light.
    #[inline(always)]
    fn positional<const FMA: bool>(&mut self, position: [f32; 3], k: [f32; 3], clamp: bool) {
        // The lecture notes' clamped attenuation caps it at 1.
        let cap = if clamp { 1.0 } else { f32::INFINITY };
        for j in 0..BLOCK {
            let to_light = [0, 1, 2].map(|c| position[c] - self.p[c][j]);
            let (vp, d) = unit_len::<FMA>(to_light);
            for c in 0..3 {
                self.vp[c][j] = vp[c];
            }
            let denominator = madd::<FMA>(k[2] * d, d, madd::<FMA>(k[1], d, k[0]));
            let att = if denominator > MIN_DENOMINATOR {
                1.0 / denominator
            } else {
                MAX_ATTENUATION
            };
            self.k[j] = if att > cap { cap } else { att };
        }
    }

    /// Multiplies the light factor by the spot (or Warn) factor. `CONE`: 0
    /// none, 1 the `sin²` test against `threshold`, 2 the `cos` test; `POW`:
    /// the exponent is above 0 (else the factor is 1 inside the cone).
    #[inline(always)]
    fn spot<const FMA: bool, const CONE: u8, const POW: bool>(
        &mut self,
        s: &SpotK,
        threshold: f32,
    ) {
        let axis = s.axis;
        for j in 0..BLOCK {
            let to_point = [-self.vp[0][j], -self.vp[1][j], -self.vp[2][j]];
            let c = dot::<FMA>(to_point, axis);
            let inside = match CONE {
                0 => true,
                1 => {
                    // Plain products: a point on the axis must give exactly 0.
                    let x = [
                        to_point[1] * axis[2] - to_point[2] * axis[1],
                        to_point[2] * axis[0] - to_point[0] * axis[2],
                        to_point[0] * axis[1] - to_point[1] * axis[0],
                    ];
                    c > 0.0 && dot::<FMA>(x, x) <= threshold
                }
                _ => c >= threshold,
            };
            let factor = if POW {
                cos_pow::<FMA>(to_point, axis, c, s.exponent)
            } else {
                1.0
            };
            self.k[j] *= if inside { factor } else { 0.0 };
        }
    }

    /// Zeroes the light factor outside the Warn flaps' world-space box.
    #[inline(always)]
    fn flaps<const FMA: bool>(&mut self, frame: &Frame, lo: [f32; 3], hi: [f32; 3]) {
        let m = &frame.eye_to_world;
        for j in 0..BLOCK {
            let p = [self.p[0][j], self.p[1][j], self.p[2][j]];
            let mut inside = true;
            for r in 0..3 {
                let w = madd::<FMA>(
                    m[r][2],
                    p[2],
                    madd::<FMA>(m[r][1], p[1], madd::<FMA>(m[r][0], p[0], m[r][3])),
                );
                inside &= w >= lo[r] && w <= hi[r];
            }
            self.k[j] = if inside { self.k[j] } else { 0.0 };
        }
    }

    /// `k · (ambient + diffuse)` into the primary color and `k · specular`
    /// into the secondary, with `VP` and `k` of the light.
    #[inline(always)]
    fn terms<const FMA: bool, const SPECULAR: bool, const PHONG: bool>(&mut self, l: &LightK) {
        for j in 0..BLOCK {
            let n = [self.n[0][j], self.n[1][j], self.n[2][j]];
            let vp = [self.vp[0][j], self.vp[1][j], self.vp[2][j]];
            let k = self.k[j];
            let ndl = dot::<FMA>(n, vp);
            let lambert = if ndl > 0.0 { ndl } else { 0.0 };
            for c in 0..3 {
                let diffuse = sat(self.diffuse[c][j] * l.diffuse[c]);
                let ambient = sat(self.ambient[c][j] * l.ambient[c]);
                let lit = madd::<FMA>(lambert, diffuse, ambient);
                self.primary[c][j] += sat(k * lit);
            }
            if SPECULAR {
                let ve = [self.ve[0][j], self.ve[1][j], self.ve[2][j]];
                let e = self.shininess[j];
                let power = if PHONG {
                    // The notes' reflection vector R = 2 (n·VP) n − VP.
                    let r = [0, 1, 2].map(|c| 2.0 * ndl * n[c] - vp[c]);
                    cos_pow::<FMA>(r, ve, dot::<FMA>(r, ve), e)
                } else {
                    let (h, _) = unit_len::<FMA>([vp[0] + ve[0], vp[1] + ve[1], vp[2] + ve[2]]);
                    cos_pow::<FMA>(n, h, dot::<FMA>(n, h), e)
                };
                let power = if ndl > 0.0 { power } else { 0.0 };
                for c in 0..3 {
                    let specular = power * sat(self.specular[c][j] * l.specular[c]);
                    self.secondary[c][j] += sat(k * specular);
                }
            }
        }
    }

    /// Color sum, clamping, texturing, fog; writes the covered pixels of `out`.
    #[inline(always)]
    fn finish<const FMA: bool>(&mut self, frame: &Frame, out: &mut [[f32; 4]]) {
        for c in 0..3 {
            let (p, s, t) = (&mut self.primary[c], &self.secondary[c], &self.texel[c]);
            // The unlit part joins the lights' sum last, in the reference's
            // order: lights whose huge terms cancel exactly (a bright and a
            // dark light) then leave it intact instead of rounding it away.
            for j in 0..BLOCK {
                p[j] += self.emission[c][j];
            }
            if frame.separate_specular {
                for j in 0..BLOCK {
                    p[j] = clamp01(madd::<FMA>(clamp01(p[j]), t[j], clamp01(s[j])));
                }
            } else {
                for j in 0..BLOCK {
                    p[j] = clamp01(clamp01(p[j] + s[j]) * t[j]);
                }
            }
        }
        if let Some(fog) = &frame.fog {
            self.fog::<FMA>(fog);
        }
        // Whole pixels (a select, not a branch, so the stores vectorize).
        let bg = frame.background;
        for (j, px) in out.iter_mut().enumerate() {
            let lit = [
                self.primary[0][j],
                self.primary[1][j],
                self.primary[2][j],
                self.alpha[j],
            ];
            *px = if self.covered[j] { lit } else { bg };
        }
    }

    /// Blends the (clamped) color in `primary` with the fog color.
    #[inline(always)]
    fn fog<const FMA: bool>(&mut self, fog: &FogK) {
        // The fog coordinate into `k` (free after the lights), then the factor.
        if fog.distance {
            for j in 0..BLOCK {
                self.k[j] = unit_len::<FMA>([self.p[0][j], self.p[1][j], self.p[2][j]]).1;
            }
        } else {
            for j in 0..BLOCK {
                self.k[j] = self.p[2][j].abs();
            }
        }
        match fog.mode {
            FogModeK::Step { end } => {
                for z in &mut self.k {
                    *z = if *z <= end { 1.0 } else { 0.0 };
                }
            }
            FogModeK::Linear { end, inv_range } => {
                for z in &mut self.k {
                    *z = clamp01((end - *z) * inv_range);
                }
            }
            FogModeK::Exp { density } => {
                for z in &mut self.k {
                    *z = clamp01(exp::<FMA>(-density * *z));
                }
            }
            FogModeK::Exp2 { density } => {
                for z in &mut self.k {
                    let t = density * *z;
                    *z = clamp01(exp::<FMA>(-t * t));
                }
            }
            FogModeK::DepthCue {
                back,
                back_scale,
                slope,
                lo,
                hi,
            } => {
                for z in &mut self.k {
                    let s = madd::<FMA>(*z - back, slope, back_scale);
                    let s = if s > lo { s } else { lo };
                    *z = if s < hi { s } else { hi };
                }
            }
        }
        for c in 0..3 {
            let fc = fog.color[c];
            for j in 0..BLOCK {
                let f = self.k[j];
                self.primary[c][j] = madd::<FMA>(f, self.primary[c][j], (1.0 - f) * fc);
            }
        }
    }
}
