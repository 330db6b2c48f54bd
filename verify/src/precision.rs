//! The precision model of the lighting pass: what any conformant Vulkan
//! device may return for a pixel, not only lavapipe.
//!
//! [`shade`] evaluates exactly the arithmetic of `glsl/include/lighting.glsl`
//! and `shade_pixel` in `glsl/shade.comp` (GL mode, the exact G-buffer
//! encodings: float32 or float16 positions and normals, per-pixel or table
//! materials) on the CPU, in float32 and in the shader's order of
//! operations, reading the same [`ShadeUniforms`] the pass uploads. Every
//! operation goes through a [`Device`], which may return any value the
//! Vulkan specification allows that operation (appendix "Vulkan Environment
//! for SPIR-V", "Precision of Individual Operations"); which one is chosen by
//! an adversary. `docs/precision.md` gives the table and the reasoning.
//!
//! - `+`, `-`, `*` and conversions are "correctly rounded", which without
//!   the `RoundingModeRTE` execution mode means either float neighbour of the
//!   exact result (faithful rounding), not necessarily the nearest.
//! - Division: 2.5 ULP for divisors of magnitude in `[2^-126, 2^126]`, and
//!   nothing is required outside that range (the evaluation is marked
//!   [`Device::undefined`]).
//! - `inversesqrt`: 2 ULP. `sqrt`: inherited from `1 / inversesqrt`.
//! - `exp`, `exp2`: `3 + 2|x|` ULP. `log`, `log2`: 3 ULP outside
//!   `[0.5, 2]`, an absolute `2^-21` inside it.
//! - `dot` and matrix products: inherited from `Σ x_i y_i`, so the sum may be
//!   taken in another order and a product may be fused into its sum.
//! - Any subnormal operand or result may be flushed to zero.
//! - Everything else in the shader (`min`, `max`, `clamp`, `abs`, negation,
//!   comparisons, selections, `frexp`, `ldexp`, loads) is exact.
//!
//! Implementations may also reassociate and fuse arithmetic that is not
//! decorated `NoContraction`; the lighting pass decorates every
//! floating-point instruction so ([`deferlight::renderer::shaders`]), which is what lets
//! this model evaluate the shader as written.
//!
//! [`worst_case`] searches for the largest error against a wanted value: the
//! nearest evaluation (a device as exact as float32 allows), random choices
//! (every choice at a random end of its range, or anywhere in it), and a
//! guided corner per channel and direction (each choice set to the end that
//! moves that channel further from the wanted value, found one choice at a
//! time). Every evaluation is a result a conformant device may return, so the
//! search's maximum is an error such a device can produce: a lower bound of
//! the worst case, which the guided corners make close to it where the
//! output depends smoothly on the choices (first-order error terms add up
//! with their signs aligned).
use deferlight::gpu_types::{GpuLight, ShadeUniforms};
use deferlight::lighting::{Facing, SurfacePoint};
pub use deferlight::renderer::features::FloatControls;
use deferlight::shader_defs as defs;
use deferlight::variant::ShaderMath;

type V3 = [f32; 3];

// The lighting pass's own constants (macros of its GLSL).
use deferlight::shader_defs::{
    COLOR_RANGE, FLT_MAX, FLT_MIN_NORMAL, HALF_VECTOR_NOISE, MIN_ATTENUATION_DENOMINATOR,
};

/// How a [`Device`] decides the choices the specification leaves open.
#[derive(Clone, Debug)]
enum Picks {
    /// Every operation as close to exact as float32 allows.
    Nearest,
    /// Choice `k` is `given[k]` in `[-1, 1]` (0 past the end: nearest).
    Given(Vec<f32>),
    /// Random choices from a seed: at a random end of each range
    /// (`corners`), or anywhere in it.
    Random { state: u64, corners: bool },
}

/// A conformant device as an adversary sees it: each operation returns a
/// value the specification allows, picked by a choice in `[-1, 1]` (-1 and 1:
/// the two ends of the allowed range, 0: the value nearest the exact result).
#[derive(Clone, Debug)]
pub struct Device {
    picks: Picks,
    /// Choices made so far in this evaluation (operations whose allowed
    /// range has more than one value).
    pub choices: usize,
    /// Set when an operation's result is not bounded by the specification
    /// (a divisor outside `[2^-126, 2^126]`, the logarithm or inverse square
    /// root of a number <= 0, a result beyond float32's range, which a device
    /// may assume never happens without `SignedZeroInfNanPreserve`).
    /// Whether such a value reaches the output is for [`worst_case`] to find
    /// out, by replaying the evaluation with the undefined results replaced
    /// by 0, 1 and ±1e30.
    pub undefined: bool,
    /// What operations whose result is undefined return (`None`: the IEEE
    /// value).
    poison: Option<f32>,
    /// The picks this device started with (to replay it with a poison).
    initial: Picks,
    /// The float controls the shader declares: with `RoundingModeRTE`, `+`,
    /// `-`, `*` and conversions round to nearest (a choice is still taken,
    /// so that the choices of two evaluations line up); with
    /// `SignedZeroInfNanPreserve`, a result beyond float32's range is an
    /// infinity (or, without `RoundingModeRTE`, the largest float), not an
    /// undefined value.
    controls: FloatControls,
}

impl Device {
    /// The device that rounds every operation to nearest and evaluates the
    /// transcendental functions correctly rounded.
    pub fn nearest() -> Self {
        Self::with(Picks::Nearest)
    }

    /// Choice `k` of an evaluation is `choices[k]` (clamped to `[-1, 1]`;
    /// 0 past the end).
    pub fn given(choices: Vec<f32>) -> Self {
        Self::with(Picks::Given(choices))
    }

    /// Random choices from `seed`: each at a random end of its range
    /// (`corners`), or uniform in it.
    pub fn random(seed: u64, corners: bool) -> Self {
        Self::with(Picks::Random {
            state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            corners,
        })
    }

    fn with(picks: Picks) -> Self {
        Device {
            initial: picks.clone(),
            picks,
            choices: 0,
            undefined: false,
            poison: None,
            controls: FloatControls::NONE,
        }
    }

    /// This device running a shader that declares `controls`.
    pub fn with_controls(mut self, controls: FloatControls) -> Self {
        self.controls = controls;
        self
    }

    /// The same device from the start, with undefined results replaced by
    /// `value`.
    fn replay_with_poison(&self, value: f32) -> Self {
        let mut d = Self::with(self.initial.clone()).with_controls(self.controls);
        d.poison = Some(value);
        d
    }

    /// A result beyond float32's range (`hi`, exact): undefined without
    /// `SignedZeroInfNanPreserve`; with it, the infinity of its sign, or
    /// without `RoundingModeRTE` also the largest float of its sign (a
    /// faithful rounding of a value past it), chosen by `s`.
    fn beyond_range(&mut self, hi: f64, s: f64) -> f32 {
        let near = hi as f32;
        if !self.controls.inf_nan_preserve {
            return self.undefined_result(near);
        }
        if self.controls.rounding_rte || s >= 0.0 {
            near
        } else {
            f32::MAX.copysign(near)
        }
    }

    /// An operation whose result the specification leaves undefined.
    fn undefined_result(&mut self, ieee: f32) -> f32 {
        self.undefined = true;
        self.poison.unwrap_or(ieee)
    }

    /// The next choice, in `[-1, 1]`.
    fn choose(&mut self) -> f64 {
        let k = self.choices;
        self.choices += 1;
        match &mut self.picks {
            Picks::Nearest => 0.0,
            Picks::Given(v) => v.get(k).map_or(0.0, |c| f64::from(c.clamp(-1.0, 1.0))),
            Picks::Random { state, corners } => {
                // xorshift64*
                *state ^= *state >> 12;
                *state ^= *state << 25;
                *state ^= *state >> 27;
                let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
                let u = r as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                if *corners {
                    if u < 0.0 {
                        -1.0
                    } else {
                        1.0
                    }
                } else {
                    u
                }
            }
        }
    }

    /// A binary choice: true for the alternative (never for [`Device::nearest`]).
    fn alternative(&mut self) -> bool {
        self.choose() > 0.0
    }

    /// A subnormal value may be flushed to zero (sign kept).
    fn flush(&mut self, x: f32) -> f32 {
        if x != 0.0 && x.is_subnormal() && self.choose() > 0.0 {
            0.0f32.copysign(x)
        } else {
            x
        }
    }

    /// The exact value `hi + lo` rounded to a float neighbour: down for a
    /// negative choice, up for a positive one, nearest (ties to even) for 0.
    fn round(&mut self, hi: f64, lo: f64) -> f32 {
        // One choice per rounding, exact or not, so that the choices of two
        // evaluations line up operation by operation.
        let s = self.choose();
        let s = if self.controls.rounding_rte { 0.0 } else { s };
        if !hi.is_finite() {
            // An operand was already infinite or NaN.
            return hi as f32;
        }
        let near = hi as f32;
        if hi.abs() > f64::from(f32::MAX) {
            return self.beyond_range(hi, s);
        }
        let d = (hi - f64::from(near)) + lo;
        if d == 0.0 || d.is_nan() {
            return self.flush(near);
        }
        let (down, up) = if d > 0.0 {
            (near, near.next_up())
        } else {
            (near.next_down(), near)
        };
        let r = if s > 0.0 {
            up
        } else if s < 0.0 {
            down
        } else {
            let below = (hi - f64::from(down)) + lo;
            let above = (f64::from(up) - hi) - lo;
            if below < above || (below == above && down.to_bits() & 1 == 0) {
                down
            } else {
                up
            }
        };
        self.flush(r)
    }

    /// A value within `n` ULP of the exact `x`.
    fn within_ulps(&mut self, x: f64, n: f64) -> f32 {
        self.within(x, n * ulp(x))
    }

    /// A value within `e` of the exact `x`.
    fn within(&mut self, x: f64, e: f64) -> f32 {
        let s = self.choose();
        if !x.is_finite() {
            return x as f32;
        }
        if x.abs() > f64::from(f32::MAX) {
            // The range of an exp beyond float32's: with infinities kept,
            // the device returns an infinity (or the largest float).
            return self.beyond_range(x, s);
        }
        let max = f64::from(f32::MAX);
        let mut r = (x + s * e).clamp(-max, max) as f32;
        // Step back inside the range where rounding the target left it
        // (a few steps at most: the target is within e of x).
        for _ in 0..64 {
            if (f64::from(r) - x).abs() <= e {
                break;
            }
            r = if f64::from(r) > x {
                r.next_down()
            } else {
                r.next_up()
            };
        }
        self.flush(r)
    }

    /// `a + b`.
    pub fn add(&mut self, a: f32, b: f32) -> f32 {
        let (a, b) = (self.flush(a), self.flush(b));
        let (hi, lo) = two_sum(f64::from(a), f64::from(b));
        self.round(hi, lo)
    }

    /// `a - b`.
    pub fn sub(&mut self, a: f32, b: f32) -> f32 {
        self.add(a, -b)
    }

    /// `a * b` (exact in float64).
    pub fn mul(&mut self, a: f32, b: f32) -> f32 {
        let (a, b) = (self.flush(a), self.flush(b));
        self.round(f64::from(a) * f64::from(b), 0.0)
    }

    /// `a / b`: 2.5 ULP for `|b|` in `[2^-126, 2^126]`, undefined outside.
    pub fn div(&mut self, a: f32, b: f32) -> f32 {
        let (a, b) = (self.flush(a), self.flush(b));
        let m = f64::from(b).abs();
        let q = self.within_ulps(f64::from(a) / f64::from(b), 2.5);
        if !(m >= f64::from(f32::MIN_POSITIVE) && m <= 2f64.powi(126)) && a.is_finite() {
            return self.undefined_result(q);
        }
        q
    }

    /// `inversesqrt(x)`: 2 ULP.
    pub fn inversesqrt(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        let r = self.within_ulps(1.0 / f64::from(x).sqrt(), 2.0);
        if x <= 0.0 {
            return self.undefined_result(r);
        }
        r
    }

    /// `sqrt(x)`: inherited from `1.0 / inversesqrt(x)`: within the largest
    /// distance from the exact root of what that formula may return.
    pub fn sqrt(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        if x < 0.0 {
            self.choose();
            return self.undefined_result(f32::NAN);
        }
        let exact = f64::from(x).sqrt();
        if exact == 0.0 || !exact.is_finite() {
            self.choose();
            return exact as f32;
        }
        // The floats inversesqrt may return, then the quotients 1 / y
        // within 2.5 ULP: the range is symmetric about the exact root.
        let y = 1.0 / exact;
        let float_in = |t: f64, up: bool| {
            let f = t as f32;
            match (up, f64::from(f) < t) {
                (true, true) => f.next_up(),
                (false, false) if f64::from(f) > t => f.next_down(),
                _ => f,
            }
        };
        let y_lo = f64::from(float_in(y - 2.0 * ulp(y), true));
        let y_hi = f64::from(float_in(y + 2.0 * ulp(y), false));
        let q_max = 1.0 / y_lo + 2.5 * ulp(1.0 / y_lo);
        let q_min = 1.0 / y_hi - 2.5 * ulp(1.0 / y_hi);
        let e = (exact - q_min).abs().max((q_max - exact).abs());
        self.within(exact, e)
    }

    /// `exp(x)`: `3 + 2|x|` ULP.
    pub fn exp(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        let v = f64::from(x).exp();
        self.within_ulps(v, 3.0 + 2.0 * f64::from(x).abs())
    }

    /// `exp2(x)`: `3 + 2|x|` ULP.
    pub fn exp2(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        let v = f64::from(x).exp2();
        self.within_ulps(v, 3.0 + 2.0 * f64::from(x).abs())
    }

    /// `log(x)`: 3 ULP outside `[0.5, 2]`, absolute `2^-21` inside.
    pub fn log(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        self.logarithm(x, f64::from(x).ln())
    }

    /// `log2(x)`: as [`Device::log`].
    pub fn log2(&mut self, x: f32) -> f32 {
        let x = self.flush(x);
        self.logarithm(x, f64::from(x).log2())
    }

    fn logarithm(&mut self, x: f32, v: f64) -> f32 {
        let r = if (0.5..=2.0).contains(&x) {
            // "Absolute error < 2^-21": strictly inside.
            self.within(v, 2f64.powi(-21) * (1.0 - 2f64.powi(-20)))
        } else {
            self.within_ulps(v, 3.0)
        };
        if x <= 0.0 {
            return self.undefined_result(r);
        }
        r
    }

    /// `min(a, b)` (exact; subnormal operands may be flushed).
    fn min(&mut self, a: f32, b: f32) -> f32 {
        let (a, b) = (self.flush(a), self.flush(b));
        a.min(b)
    }

    /// `max(a, b)`.
    fn max(&mut self, a: f32, b: f32) -> f32 {
        let (a, b) = (self.flush(a), self.flush(b));
        a.max(b)
    }

    /// `clamp(x, lo, hi)` as GLSL's `min(max(x, lo), hi)`.
    fn clamp(&mut self, x: f32, lo: f32, hi: f32) -> f32 {
        let x = self.flush(x);
        x.max(lo).min(hi)
    }

    /// `dot(a, b)`: inherited from the sum of the products, so in one of
    /// several orders (left to right for 0, right to left, the outer terms
    /// first, or for four terms pairwise), each product rounded or fused
    /// into its addition.
    pub fn dot<const N: usize>(&mut self, a: [f32; N], b: [f32; N]) -> f32 {
        let s = self.choose();
        let mut order = [0; N];
        for (k, slot) in order.iter_mut().enumerate() {
            *slot = k;
        }
        if N == 4 && s > 0.75 {
            // (a0 b0 + a1 b1) + (a2 b2 + a3 b3).
            let left = self.sum_of_products(&a[..2], &b[..2], &[0, 1]);
            let right = self.sum_of_products(&a[2..], &b[2..], &[0, 1]);
            return self.add(left, right);
        }
        if s < -0.5 {
            order.reverse();
        } else if s > 0.5 && N > 2 {
            // First and last, then the middle ones.
            order.swap(1, N - 1);
        }
        self.sum_of_products(&a, &b, &order)
    }

    /// `Σ a[k] b[k]` over `order`, left to right, each product rounded or
    /// fused into its addition.
    fn sum_of_products(&mut self, a: &[f32], b: &[f32], order: &[usize]) -> f32 {
        let mut acc = 0.0f32;
        for (step, &k) in order.iter().enumerate() {
            let (x, y) = (self.flush(a[k]), self.flush(b[k]));
            let exact = f64::from(x) * f64::from(y);
            let rounded = self.round(exact, 0.0);
            let fused = self.alternative();
            if step == 0 {
                acc = rounded;
            } else if fused {
                // Fused multiply-add: one rounding of acc + x y.
                let (hi, lo) = two_sum(f64::from(acc), exact);
                acc = self.round(hi, lo);
            } else {
                acc = self.add(acc, rounded);
            }
        }
        acc
    }

    fn v_add(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|k| self.add(a[k], b[k]))
    }

    fn v_sub(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|k| self.sub(a[k], b[k]))
    }

    fn v_mul(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|k| self.mul(a[k], b[k]))
    }

    /// `s * v` (OpVectorTimesScalar: correctly rounded per component).
    fn v_scale(&mut self, s: f32, v: V3) -> V3 {
        [0, 1, 2].map(|k| self.mul(s, v[k]))
    }

    fn v_clamp(&mut self, v: V3, lo: f32, hi: f32) -> V3 {
        [0, 1, 2].map(|k| self.clamp(v[k], lo, hi))
    }

    /// `cross(a, b)`: inherited from `OpFSub(OpFMul, OpFMul)` per component.
    fn cross(&mut self, a: V3, b: V3) -> V3 {
        [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
            let p = self.mul(a[i], b[j]);
            let q = self.mul(a[j], b[i]);
            self.sub(p, q)
        })
    }
}

/// `a + b` as float64 `hi` plus the exact remainder `lo` (Knuth's two-sum).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let hi = a + b;
    if !hi.is_finite() {
        return (hi, 0.0);
    }
    let bb = hi - a;
    (hi, (a - (hi - bb)) + (b - bb))
}

/// The Vulkan specification's `ulp(x)` for float32: the smallest distance
/// between two finite floats `a <= x <= b` (at a power of two, the spacing
/// below it).
pub fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if !a.is_finite() {
        return f64::from(f32::MAX) - f64::from(f32::MAX.next_down());
    }
    if a < f64::from(f32::MIN_POSITIVE) {
        return 2f64.powi(-149);
    }
    let e = a.log2().floor() as i32;
    // log2 may round across a power of two: fix the binade.
    let e = if 2f64.powi(e) > a {
        e - 1
    } else if 2f64.powi(e + 1) <= a {
        e + 1
    } else {
        e
    };
    let spacing = 2f64.powi(e - 23);
    if a == 2f64.powi(e) && e > -126 {
        spacing / 2.0
    } else {
        spacing.min(f64::from(f32::MAX) - f64::from(f32::MAX.next_down()))
    }
}

/// How many float32 steps apart `a` and `b` are (0 for equal values,
/// including +0 and -0): the distance in ULPs that the tests hold a device
/// to against the model's nearest evaluation.
pub fn floats_between(a: f32, b: f32) -> u64 {
    let key = |x: f32| {
        let bits = x.to_bits() as i32;
        (if bits < 0 { i32::MIN - bits } else { bits }) as i64
    };
    (key(a) - key(b)).unsigned_abs()
}

/// The eye-space surface the lighting functions read (`Surface` in
/// lighting.glsl).
struct Surface {
    p: V3,
    n: V3,
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    emission: [f32; 4],
    shininess: f32,
    texel: [f32; 4],
}

fn rgb(c: [f32; 4]) -> V3 {
    [c[0], c[1], c[2]]
}

fn xyz(c: [f32; 4]) -> V3 {
    [c[0], c[1], c[2]]
}

/// The lighting pass's color of one covered pixel (before the store) on
/// `dev`, with the uniforms `u` the pass reads (as [`uniforms`] builds them)
/// and the `(a·b)^e` evaluation of `math`.
pub fn shade(
    dev: &mut Device,
    point: &SurfacePoint,
    u: &ShadeUniforms,
    math: ShaderMath,
) -> [f32; 4] {
    let count = (u.globals.model[0] as usize).min(u.lights.len());
    shade_lights(dev, point, (u, &u.lights[..count]), math, &Cut::None)
}

/// Which lights of the many-light passes' loop a pixel applies (`add_light`
/// of lighting.glsl, many-light mode: a positional light is left out where
/// its distance exceeds its cut-off radius).
pub enum Cut<'a> {
    /// GL mode: every light.
    None,
    /// The shader's own test, `safe_length(position - P) > radius`, on the
    /// device.
    Device,
    /// The decisions given, per light of the list (the float64
    /// reference's), with no arithmetic for them: the rest of the lighting
    /// with the cut-off decided as the reference decides it.
    Given(&'a [bool]),
}

/// The lighting pass's color of one covered pixel with `lights` (GL mode:
/// the uniform slots in use; many-light mode: the light buffer, in its
/// order) and the many-light cut-off `cut`.
pub fn shade_lights(
    dev: &mut Device,
    point: &SurfacePoint,
    (u, lights): (&ShadeUniforms, &[GpuLight]),
    math: ShaderMath,
    cut: &Cut,
) -> [f32; 4] {
    let g = &u.globals;
    let two_side = g.model[2] != 0;
    let flip = point.facing == Facing::Back && two_side;
    let n = unit_or_zero(dev, point.normal);
    let m = &point.material;
    let s = Surface {
        p: point.position,
        n: if flip { n.map(|c| -c) } else { n },
        ambient: m.ambient,
        diffuse: m.diffuse,
        specular: m.specular,
        emission: m.emission,
        shininess: m.shininess,
        texel: point.texel.map(|t| dev.clamp(t, 0.0, 1.0)),
    };
    let color = light_surface(dev, &s, (u, lights), math, cut);
    apply_fog(dev, color, s.p, u)
}

/// The uniforms the lighting pass uploads for `params` in GL mode (as
/// `renderer::shade` writes them; the extent does not enter the lighting).
pub fn uniforms(
    params: &deferlight::lighting::LightingParams,
) -> deferlight::error::Result<ShadeUniforms> {
    let mut u = deferlight::renderer::pack::shade_uniforms(params, [1, 1])?;
    u.eye_to_world = uniforms_eye_to_world(params);
    Ok(u)
}

/// The inverse view the pass uploads for Warn flaps (identity without one).
pub fn uniforms_eye_to_world(params: &deferlight::lighting::LightingParams) -> [f32; 16] {
    params
        .eye_to_world
        .unwrap_or(glam::DMat4::IDENTITY)
        .as_mat4()
        .to_cols_array()
}

/// `pow2_exponent` of lighting.glsl: the biased exponent of `m`, at most 253.
fn pow2_exponent(m: f32) -> u32 {
    (m.to_bits() >> 23).min(253)
}

/// `pow2_scale`: `m * pow2_scale(m)` in `[1, 2)` (`[1, 4)` from `2^126`).
fn pow2_scale(m: f32) -> f32 {
    f32::from_bits((254 - pow2_exponent(m)) << 23)
}

/// `pow2_unscale`: `1 / pow2_scale(m)`.
fn pow2_unscale(m: f32) -> f32 {
    f32::from_bits(pow2_exponent(m) << 23)
}

/// The largest magnitude `m` of `v`'s components, and `max(m, FLT_MIN_NORMAL)`.
fn largest(dev: &mut Device, v: V3) -> (f32, f32) {
    let a = v.map(f32::abs);
    let yz = dev.max(a[1], a[2]);
    let m = dev.max(a[0], yz);
    (m, dev.max(m, FLT_MIN_NORMAL))
}

fn unit_or_zero(dev: &mut Device, v: V3) -> V3 {
    let (m, m1) = largest(dev, v);
    let w = dev.v_scale(pow2_scale(m1), v);
    let q = dev.dot(w, w);
    let r = dev.inversesqrt(q);
    let unit = dev.v_scale(r, w);
    if m < FLT_MIN_NORMAL {
        [0.0; 3]
    } else {
        unit
    }
}

/// The many-light cut-off distance of lighting.glsl's `add_light`:
/// `safe_length(position - p)`.
pub fn cut_distance(dev: &mut Device, position: V3, p: V3) -> f32 {
    let v = dev.v_sub(position, p);
    safe_length(dev, v)
}

/// The culling pass's sphere test (`light_reaches` in glsl/cull.comp, a
/// light with a finite radius): whether a light at `position` with cut-off
/// radius `radius` may reach the box `[lo, hi]`, that is, whether the
/// distance from the light to the box is within `radius * (1 +
/// CULL_DISTANCE_MARGIN)`.
pub fn cull_sphere_keeps(dev: &mut Device, position: V3, radius: f32, (lo, hi): (V3, V3)) -> bool {
    let below = dev.v_sub(lo, position);
    let above = dev.v_sub(position, hi);
    let d = [0, 1, 2].map(|k| {
        let m = dev.max(below[k], above[k]);
        dev.max(m, 0.0)
    });
    let length = safe_length(dev, d);
    // One float32 constant, folded by the compiler (rounded either way,
    // it moves the margin by 6e-8).
    let limit = dev.mul(radius, 1.0 + deferlight::shader_defs::CULL_DISTANCE_MARGIN);
    let out = dev.flush(length) > limit;
    !out
}

fn safe_length(dev: &mut Device, v: V3) -> f32 {
    let (m, m1) = largest(dev, v);
    let w = dev.v_scale(pow2_scale(m1), v);
    let q = dev.dot(w, w);
    let root = dev.sqrt(q);
    let len = dev.mul(root, pow2_unscale(m1));
    if m < FLT_MIN_NORMAL {
        0.0
    } else {
        len
    }
}

/// `reciprocal` of lighting.glsl: `1 / x` for x clamped to
/// `[MIN_ATTENUATION_DENOMINATOR, FLT_MAX]`.
fn reciprocal(dev: &mut Device, x: f32) -> f32 {
    let c = dev.clamp(x, MIN_ATTENUATION_DENOMINATOR, FLT_MAX);
    let scale = pow2_scale(c);
    let cs = dev.mul(c, scale);
    let r = dev.div(1.0, cs);
    dev.mul(r, scale)
}

fn cos_pow(dev: &mut Device, a: V3, b: V3, e: f32, math: ShaderMath) -> f32 {
    let c = dev.dot(a, b);
    let p = match math {
        ShaderMath::Exp2 => {
            let x = dev.clamp(c, 0.0, 1.0);
            let l = dev.log2(x);
            let y = dev.mul(e, l);
            dev.exp2(y)
        }
        ShaderMath::Schlick => {
            let x = dev.clamp(c, 0.0, 1.0);
            let ex = dev.mul(e, x);
            let den = dev.sub(e, ex);
            let den = dev.add(den, x);
            dev.div(x, den)
        }
        ShaderMath::Exact => {
            let d = dev.v_sub(a, b);
            let dd = dev.dot(d, d);
            let t = dev.mul(0.5, dd);
            let tm = dev.min(t, 0.1);
            let den = dev.sub(2.0, tm);
            let uu = dev.div(tm, den);
            let u2 = dev.mul(uu, uu);
            // -2 u (1 + u2 (1/3 + u2 (0.2 + u2 / 7))), constants folded.
            let inner = dev.mul(u2, (1.0f64 / 7.0) as f32);
            let inner = dev.add(0.2, inner);
            let inner = dev.mul(u2, inner);
            let inner = dev.add((1.0f64 / 3.0) as f32, inner);
            let inner = dev.mul(u2, inner);
            let inner = dev.add(1.0, inner);
            let m2u = dev.mul(-2.0, uu);
            let series = dev.mul(m2u, inner);
            let cl = dev.clamp(c, FLT_MIN_NORMAL, 1.0);
            let log = dev.log(cl);
            let ln = if dev.flush(t) < 0.1 { series } else { log };
            let y = dev.mul(e, ln);
            dev.exp(y)
        }
    };
    let e0 = dev.flush(e);
    let c0 = dev.flush(c);
    if e0 <= 0.0 {
        1.0
    } else if c0 <= 0.0 {
        0.0
    } else {
        p
    }
}

fn color_mul(dev: &mut Device, a: V3, b: V3) -> V3 {
    let p = dev.v_mul(a, b);
    dev.v_clamp(p, -COLOR_RANGE, COLOR_RANGE)
}

fn flags(l: &GpuLight) -> u32 {
    l.spot[3] as u32
}

/// `att * spot` and the unit vector towards light `l` (general variant: the
/// kinds read from the light).
fn light_factor(
    dev: &mut Device,
    l: &GpuLight,
    p: V3,
    u: &ShadeUniforms,
    math: ShaderMath,
) -> (f32, V3) {
    let mut att = 1.0f32;
    let vp;
    if l.position[3] == 0.0 {
        vp = unit_or_zero(dev, xyz(l.position));
    } else {
        let to_light = dev.v_sub(xyz(l.position), p);
        vp = unit_or_zero(dev, to_light);
        let d = safe_length(dev, to_light);
        let k = xyz(l.attenuation);
        let kd = dev.mul(k[1], d);
        let sum = dev.add(k[0], kd);
        let kd2 = dev.mul(k[2], d);
        let kd2 = dev.mul(kd2, d);
        let denominator = dev.add(sum, kd2);
        att = reciprocal(dev, denominator);
        if flags(l) & defs::LIGHT_CLAMP != 0 {
            att = dev.min(att, 1.0);
        }
    }
    let mut spot = 1.0f32;
    if l.spot[0] != 0.0 {
        let to_point = vp.map(|c| -c);
        let axis = xyz(l.spot_direction);
        let cos_cutoff = l.spot_direction[3];
        let c = dev.dot(to_point, axis);
        let x = dev.cross(to_point, axis);
        let xx = dev.dot(x, x);
        let c0 = dev.flush(c);
        let narrow = c0 > 0.0 && dev.flush(xx) <= l.spot[1];
        let wide = c0 >= cos_cutoff;
        let has_cone = flags(l) & defs::LIGHT_CONE != 0;
        let inside = !has_cone
            || if cos_cutoff > std::f32::consts::FRAC_1_SQRT_2 {
                narrow
            } else {
                wide
            };
        let power = cos_pow(dev, to_point, axis, l.attenuation[3], math);
        spot = if inside { power } else { 0.0 };
    }
    // Warn flaps (HAS_FLAPS is on in the general variant): W = eye_to_world * (P, 1).
    let e = &u.eye_to_world;
    let p4 = [p[0], p[1], p[2], 1.0];
    let w: [f32; 3] = [0, 1, 2].map(|row| {
        let r = [e[row], e[4 + row], e[8 + row], e[12 + row]];
        dev.dot(r, p4)
    });
    let outside = (0..3).any(|k| w[k] < l.flap_min[k]) || (0..3).any(|k| w[k] > l.flap_max[k]);
    if flags(l) & defs::LIGHT_FLAPS != 0 && outside {
        spot = 0.0;
    }
    (dev.mul(att, spot), vp)
}

/// Adds light `l`'s terms at `s` to `sums` (primary, secondary).
fn add_light(
    dev: &mut Device,
    l: &GpuLight,
    s: &Surface,
    ve: V3,
    (u, math): (&ShadeUniforms, ShaderMath),
    sums: &mut (V3, V3),
) {
    let (k, vp) = light_factor(dev, l, s.p, u, math);
    let ndl = dev.dot(s.n, vp);
    let diffuse = color_mul(dev, rgb(s.diffuse), rgb(l.diffuse));
    let lambert = dev.max(ndl, 0.0);
    let mut lit = dev.v_scale(lambert, diffuse);
    let ambient = color_mul(dev, rgb(s.ambient), rgb(l.ambient));
    lit = dev.v_add(lit, ambient);
    let term = dev.v_scale(k, lit);
    let term = dev.v_clamp(term, -COLOR_RANGE, COLOR_RANGE);
    sums.0 = dev.v_add(sums.0, term);
    let f = if dev.flush(ndl) > 0.0 { 1.0 } else { 0.0 };
    // The half vector's sum and its squared length, computed in both
    // specular models (the shader selects after).
    let half_sum = dev.v_add(vp, ve);
    let half_sq = dev.dot(half_sum, half_sum);
    let power = if u.globals.ext[0] != 0 {
        let twice = dev.mul(2.0, ndl);
        let r = dev.v_scale(twice, s.n);
        let r = dev.v_sub(r, vp);
        cos_pow(dev, r, ve, s.shininess, math)
    } else {
        let h = unit_or_zero(dev, half_sum);
        let h = if dev.flush(half_sq) < HALF_VECTOR_NOISE {
            [0.0; 3]
        } else {
            h
        };
        cos_pow(dev, s.n, h, s.shininess, math)
    };
    let sc = color_mul(dev, rgb(s.specular), rgb(l.specular));
    let fp = dev.mul(f, power);
    let specular = dev.v_scale(fp, sc);
    let term = dev.v_scale(k, specular);
    let term = dev.v_clamp(term, -COLOR_RANGE, COLOR_RANGE);
    sums.1 = dev.v_add(sums.1, term);
}

fn light_surface(
    dev: &mut Device,
    s: &Surface,
    (u, lights): (&ShadeUniforms, &[GpuLight]),
    math: ShaderMath,
    cut: &Cut,
) -> [f32; 4] {
    let g = &u.globals;
    let ambient = color_mul(dev, rgb(s.ambient), rgb(g.scene_ambient));
    let primary = dev.v_add(rgb(s.emission), ambient);
    let mut sums = (primary, [0.0f32; 3]);
    let ve = if g.model[1] != 0 {
        unit_or_zero(dev, s.p.map(|c| -c))
    } else {
        [0.0, 0.0, 1.0]
    };
    for (i, l) in lights.iter().enumerate() {
        let positional = l.position[3] != 0.0;
        let applies = match cut {
            Cut::None => true,
            Cut::Given(keep) => !positional || keep[i],
            Cut::Device => {
                !positional || {
                    let d = cut_distance(dev, xyz(l.position), s.p);
                    // `> radius` leaves the light out (a NaN keeps it).
                    let out = dev.flush(d) > l.spot[2];
                    !out
                }
            }
        };
        if applies {
            add_light(dev, l, s, ve, (u, math), &mut sums);
        }
    }
    let (primary, secondary) = sums;
    let rgb = if g.model[3] == 0 {
        let sum = dev.v_add(primary, secondary);
        let sum = dev.v_clamp(sum, 0.0, 1.0);
        let t = dev.v_mul(sum, rgb(s.texel));
        dev.v_clamp(t, 0.0, 1.0)
    } else {
        let p = dev.v_clamp(primary, 0.0, 1.0);
        let p = dev.v_mul(p, rgb(s.texel));
        let q = dev.v_clamp(secondary, 0.0, 1.0);
        let sum = dev.v_add(p, q);
        dev.v_clamp(sum, 0.0, 1.0)
    };
    let alpha = dev.clamp(s.diffuse[3], 0.0, 1.0);
    let alpha = dev.mul(alpha, s.texel[3]);
    [rgb[0], rgb[1], rgb[2], alpha]
}

fn apply_fog(dev: &mut Device, color: [f32; 4], p: V3, u: &ShadeUniforms) -> [f32; 4] {
    let g = &u.globals;
    let mode = g.fog_mode[0];
    if mode == defs::FOG_NONE {
        return color;
    }
    let fp = g.fog_params;
    let z = if g.fog_mode[1] != defs::FOG_COORD_EYE_Z {
        safe_length(dev, p)
    } else {
        p[2].abs()
    };
    let f = match mode {
        defs::FOG_LINEAR => {
            let d = dev.sub(fp[1], z);
            dev.mul(d, fp[3])
        }
        defs::FOG_DEPTH_CUE => {
            let d = dev.sub(z, fp[0]);
            let d = dev.mul(d, fp[2]);
            let s0 = dev.add(fp[1], d);
            let lo = dev.min(fp[1], fp[3]);
            let hi = dev.max(fp[1], fp[3]);
            dev.clamp(s0, lo, hi)
        }
        defs::FOG_EXP => {
            let x = dev.mul(-fp[2], z);
            dev.exp(x)
        }
        _ => {
            let t = dev.mul(fp[2], z);
            let x = dev.mul(-t, t);
            dev.exp(x)
        }
    };
    let f = dev.clamp(f, 0.0, 1.0);
    let a = dev.v_scale(f, rgb(color));
    let one_minus = dev.sub(1.0, f);
    let b = dev.v_scale(one_minus, rgb(g.fog_color));
    let c = dev.v_add(a, b);
    [c[0], c[1], c[2], color[3]]
}

/// A UNORM texel's value as the lighting pass's fetch returns it: the
/// stored integer `value * max` (`max` = 2^b - 1) divided by `max`, within
/// one ULP (either float32 neighbour of the exact quotient: the model's
/// reading of Vulkan's fixed-point conversion, whose rounding it leaves to
/// the implementation).
pub fn unorm_fetch(dev: &mut Device, value: f32, max: f64) -> f32 {
    let exact = (f64::from(value) * max).round() / max;
    dev.within_ulps(exact, 1.0)
}

/// `oct_decode` of glsl/shared/types.glsl on `dev`: the octahedral encoding
/// `e` (in [0, 1]^2) to an unnormalized direction.
pub fn oct_decode(dev: &mut Device, e: [f32; 2]) -> V3 {
    let f = e.map(|v| {
        let twice = dev.mul(v, 2.0);
        dev.sub(twice, 1.0)
    });
    let z = dev.sub(1.0, f[0].abs());
    let z = dev.sub(z, f[1].abs());
    let t = dev.max(-z, 0.0);
    let x = dev.flush(f[0]);
    let x = dev.add(x, if x >= 0.0 { -t } else { t });
    let y = dev.flush(f[1]);
    let y = dev.add(y, if y >= 0.0 { -t } else { t });
    [x, y, z]
}

/// `surface_position` of glsl/include/gbuffer_read.glsl for positions
/// rebuilt from depth, on `dev`: pixel `(x, y)` of a `size` image, its
/// stored `depth`, through the float32 inverse projection `inv`
/// (column-major, as uploaded).
pub fn position_from_depth(
    dev: &mut Device,
    (x, y): (u32, u32),
    size: [u32; 2],
    depth: f32,
    inv: &[f32; 16],
) -> V3 {
    let (w, h) = (size[0] as f32, size[1] as f32);
    let ax = 2.0 * (x as f32 + 0.5);
    let nx = dev.div(ax, w);
    let nx = dev.sub(nx, 1.0);
    let ay = 2.0 * (y as f32 + 0.5);
    let ny = dev.div(ay, h);
    let ny = dev.sub(1.0, ny);
    let v = [nx, ny, depth, 1.0];
    let eye: [f32; 4] =
        [0, 1, 2, 3].map(|r| dev.dot([inv[r], inv[4 + r], inv[8 + r], inv[12 + r]], v));
    [0, 1, 2].map(|k| dev.div(eye[k], eye[3]))
}

/// The linear workflow's sRGB encode of one clamped channel (`srgb_encode`
/// in glsl/shade.comp) on `dev`: `12.92 l` up to 0.0031308, else `1.055
/// pow(l, 1/2.4) - 0.055`, where `pow` is inherited from `exp2(y log2 x)`
/// (undefined at 0, where the selection takes the linear branch).
pub fn srgb_encode(dev: &mut Device, c: f32) -> f32 {
    let l = dev.clamp(c, 0.0, 1.0);
    let linear = dev.mul(12.92, l);
    let lg = dev.log2(l);
    let y = dev.mul((1.0f64 / 2.4) as f32, lg);
    let p = dev.exp2(y);
    let a = dev.mul(1.055, p);
    let curve = dev.sub(a, 0.055);
    if l > 0.0031308 {
        curve
    } else {
        linear
    }
}

/// Random devices of an [`Envelope`] (besides every choice at −1 and
/// every choice at 1).
const ENVELOPE_RANDOM: u64 = 6;

/// The model's envelope of one pixel: its nearest evaluation, and how far
/// eight of the model's devices (six random, all choices at −1, all at 1)
/// move each channel from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// The nearest evaluation (float32 rounding to nearest only).
    pub nearest: [f32; 4],
    /// Per channel, the largest move of the envelope's devices.
    spread: [f64; 4],
}

impl Envelope {
    /// The envelope of `point` lit with `u` and `math`.
    ///
    /// Its devices follow the rules without float controls, whatever the
    /// shader declares: under `RoundingModeRTE` the envelope of a channel
    /// computed by `+`, `-` and `*` alone shrinks to its nearest
    /// evaluation, and then it would ask the driver to evaluate every
    /// statement exactly as the mirror orders it. lavapipe does not: with
    /// both modes declared, one pixel of `fog_linear` is 2 ULP from that
    /// point, and a device that rounds the products `w * inversesqrt(q)` of
    /// two normalizations up reproduces it exactly (docs/precision.md).
    pub fn around(point: &SurfacePoint, u: &ShadeUniforms, math: ShaderMath) -> Self {
        Self::around_with(&|d| shade(d, point, u, math))
    }

    /// The envelope of any evaluation of one pixel (such as a closure
    /// around [`shade_lights`]).
    pub fn around_with(eval: &dyn Fn(&mut Device) -> [f32; 4]) -> Self {
        let mut nearest_device = Device::nearest();
        let nearest = eval(&mut nearest_device);
        let n = nearest_device.choices;
        let devices = (0..ENVELOPE_RANDOM)
            .map(|k| Device::random(1 + k, k % 2 == 0))
            .chain([Device::given(vec![-1.0; n]), Device::given(vec![1.0; n])]);
        let mut spread = [0f64; 4];
        for mut d in devices {
            let v = eval(&mut d);
            for c in 0..4 {
                // A device whose channel is not finite (undefined results
                // reaching it) would make the envelope infinite: left out.
                if v[c].is_finite() {
                    spread[c] = spread[c].max((f64::from(v[c]) - f64::from(nearest[c])).abs());
                }
            }
        }
        Envelope { nearest, spread }
    }

    /// How far `got` (a device's color of the pixel) is from the nearest
    /// evaluation, as a fraction of how far the model lets a device move
    /// it: per channel, |got − nearest| over `MARGIN` × the spread plus one
    /// ULP of the nearest value; the largest channel's. On a device closer
    /// to correctly rounded than the specification requires (lavapipe), a
    /// ratio above 1 means the mirror no longer computes what the shader
    /// does.
    pub fn ratio(&self, got: &[f32; 4]) -> f64 {
        (0..4)
            .map(|c| {
                let nearest = self.nearest[c];
                if got[c].to_bits() == nearest.to_bits() {
                    return 0.0;
                }
                let moved = (f64::from(got[c]) - f64::from(nearest)).abs();
                let ratio = moved / (MARGIN * self.spread[c] + ulp(f64::from(nearest)));
                // A non-finite color, or a nearest evaluation that is not
                // finite where the color is (inf / inf), is outside any
                // envelope (f64::max would drop the NaN).
                if ratio.is_nan() {
                    f64::INFINITY
                } else {
                    ratio
                }
            })
            .fold(0.0, f64::max)
    }
}

/// [`Envelope::ratio`] of `got` in the envelope of `point`.
pub fn envelope_ratio(
    point: &SurfacePoint,
    u: &ShadeUniforms,
    math: ShaderMath,
    got: &[f32; 4],
) -> f64 {
    Envelope::around(point, u, math).ratio(got)
}

/// What the tests allow beyond the worst error the search finds: the search
/// returns an error some conformant device can produce, not a proof that
/// none does worse, so the portable bound of a case is this many times its
/// search result.
pub const MARGIN: f64 = 2.0;

/// How hard [`worst_case`] searches.
#[derive(Clone, Copy, Debug)]
pub struct Search {
    /// Evaluations with random choices (half at the ends of the ranges, half
    /// anywhere in them).
    pub random: usize,
    /// Also the guided corners (two evaluations per choice of the nearest
    /// evaluation to find each choice's effect, then eight corners).
    pub guided: bool,
    /// Seed of the random choices.
    pub seed: u64,
    /// The float controls the shader declares (what the devices may do
    /// depends on them).
    pub controls: FloatControls,
}

impl Default for Search {
    fn default() -> Self {
        Search {
            random: 16,
            guided: true,
            seed: 1,
            controls: FloatControls::NONE,
        }
    }
}

impl Search {
    /// This search for a shader that declares `controls`.
    pub fn with_controls(self, controls: FloatControls) -> Self {
        Search { controls, ..self }
    }
}

/// What [`worst_case`] found for one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Worst {
    /// The largest absolute error of a channel found (infinite where some
    /// device returns a non-finite value, or where an operation's result is
    /// not bounded by the specification).
    pub max_abs: f64,
    /// The device output with that error.
    pub value: [f32; 4],
    /// The error of the nearest evaluation.
    pub nearest_abs: f64,
    /// Choices in the nearest evaluation.
    pub choices: usize,
    /// A result the specification leaves undefined reached the output.
    pub undefined: bool,
    /// Evaluations made.
    pub evaluations: usize,
}

fn error_of(value: &[f32; 4], want: &[f64; 4]) -> f64 {
    let mut e = 0.0f64;
    for c in 0..4 {
        let v = value[c];
        if !v.is_finite() {
            return f64::INFINITY;
        }
        e = e.max((f64::from(v) - want[c]).abs());
    }
    e
}

/// The largest error against `want` that the search finds among the values
/// conformant devices may return for `eval` (a function of the device, such
/// as a closure around [`shade`]).
pub fn worst_case(
    eval: &dyn Fn(&mut Device) -> [f32; 4],
    want: &[f64; 4],
    search: &Search,
) -> Worst {
    let device = |d: Device| d.with_controls(search.controls);
    let (nearest, choices, undefined, evaluations) = run(eval, device(Device::nearest()));
    let mut w = Worst {
        max_abs: error_of(&nearest, want),
        value: nearest,
        nearest_abs: error_of(&nearest, want),
        choices,
        undefined,
        evaluations,
    };
    let consider = |dev: Device, w: &mut Worst| -> [f32; 4] {
        let (value, _, undefined, evaluations) = run(eval, dev);
        w.evaluations += evaluations;
        w.undefined |= undefined;
        let e = error_of(&value, want);
        if e > w.max_abs || (e.is_nan() && !w.max_abs.is_nan()) {
            w.max_abs = e;
            w.value = value;
        }
        value
    };
    if w.choices == 0 {
        return finish(w);
    }
    for k in 0..search.random {
        consider(
            device(Device::random(
                search.seed.wrapping_add(k as u64),
                k % 2 == 0,
            )),
            &mut w,
        );
    }
    for end in [-1.0f32, 1.0] {
        consider(device(Device::given(vec![end; w.choices])), &mut w);
    }
    if search.guided {
        // Each choice's effect on each channel, one choice at a time.
        let n = w.choices;
        let mut effect = vec![[[0.0f64; 4]; 2]; n];
        for (i, e) in effect.iter_mut().enumerate() {
            for (side, end) in [-1.0f32, 1.0].into_iter().enumerate() {
                let mut picks = vec![0.0f32; n];
                picks[i] = end;
                let v = consider(device(Device::given(picks)), &mut w);
                for c in 0..4 {
                    e[side][c] = f64::from(v[c]) - f64::from(nearest[c]);
                }
            }
        }
        for c in 0..4 {
            for dir in [-1.0f64, 1.0] {
                let picks: Vec<f32> = effect
                    .iter()
                    .map(|e| {
                        let (down, up) = (dir * e[0][c], dir * e[1][c]);
                        if down > up.max(0.0) {
                            -1.0
                        } else if up > 0.0 {
                            1.0
                        } else {
                            0.0
                        }
                    })
                    .collect();
                consider(device(Device::given(picks)), &mut w);
            }
        }
    }
    finish(w)
}

/// One evaluation on `dev`: its value, the choices it made, whether an
/// undefined result reached the output (the evaluation is replayed with
/// undefined results replaced by 0, 1 and +-1e30: if any output bit changes,
/// it did), and the evaluations made.
fn run(eval: &dyn Fn(&mut Device) -> [f32; 4], mut dev: Device) -> ([f32; 4], usize, bool, usize) {
    let value = eval(&mut dev);
    if !dev.undefined {
        return (value, dev.choices, false, 1);
    }
    let mut evaluations = 1;
    for poison in [0.0f32, 1.0, -1e30, 1e30] {
        let mut d = dev.replay_with_poison(poison);
        let v = eval(&mut d);
        evaluations += 1;
        if v.iter()
            .zip(&value)
            .any(|(a, b)| a.to_bits() != b.to_bits())
        {
            return (value, dev.choices, true, evaluations);
        }
    }
    (value, dev.choices, false, evaluations)
}

fn finish(mut w: Worst) -> Worst {
    if w.undefined {
        w.max_abs = f64::INFINITY;
    }
    w
}

/// The worst case over many pixels: every pixel with the random choices,
/// and the `guided` pixels with the largest errors found also with the
/// guided corners (the costly part: two evaluations per choice).
pub fn worst_over(
    pixels: &[(SurfacePoint, [f64; 4])],
    u: &ShadeUniforms,
    math: ShaderMath,
    search: &Search,
    guided: usize,
) -> Summary {
    let wants: Vec<[f64; 4]> = pixels.iter().map(|(_, w)| *w).collect();
    worst_over_eval(
        &wants,
        &|i, d| shade(d, &pixels[i].0, u, math),
        search,
        guided,
    )
}

/// Pixels whose nearest evaluation makes more choices than this get no
/// guided corners (they cost two evaluations per choice, so a pixel's
/// search grows with the square of its lights): only the random devices
/// and every choice at -1 and at 1. GL mode's pixels stay below it (eight
/// lights make about 1,300 choices); many-light pixels lit by a hundred
/// lights and more pass it.
pub const GUIDED_MAX_CHOICES: usize = 12_000;

/// [`worst_over`] of any evaluation: pixel `i` is `eval(i, device)`,
/// against `wants[i]`.
pub fn worst_over_eval(
    wants: &[[f64; 4]],
    eval: &dyn Fn(usize, &mut Device) -> [f32; 4],
    search: &Search,
    guided: usize,
) -> Summary {
    let random = Search {
        guided: false,
        ..*search
    };
    let mut found: Vec<(usize, Worst)> = (0..wants.len())
        .map(|i| (i, worst_case(&|d| eval(i, d), &wants[i], &random)))
        .collect();
    if search.guided {
        let mut order: Vec<usize> = (0..found.len())
            .filter(|&k| found[k].1.choices <= GUIDED_MAX_CHOICES)
            .collect();
        order.sort_by(|&a, &b| found[b].1.max_abs.total_cmp(&found[a].1.max_abs));
        for &k in order.iter().take(guided) {
            let i = found[k].0;
            found[k].1 = worst_case(&|d| eval(i, d), &wants[i], search);
        }
    }
    let mut s = Summary::default();
    for (i, w) in found {
        s.pixels += 1;
        s.evaluations += w.evaluations;
        s.undefined |= w.undefined;
        s.nearest_abs = s.nearest_abs.max(w.nearest_abs);
        if w.max_abs > s.max_abs || s.worst.is_none() {
            s.max_abs = w.max_abs;
            s.worst = Some((i, w));
        }
    }
    s
}

/// [`worst_over`]'s result.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Summary {
    /// Pixels evaluated.
    pub pixels: usize,
    /// The largest error found on any pixel.
    pub max_abs: f64,
    /// The largest error of the nearest evaluation.
    pub nearest_abs: f64,
    /// Some operation's result is not bounded by the specification.
    pub undefined: bool,
    /// Evaluations made.
    pub evaluations: usize,
    /// The pixel (index into the input) with the largest error, and what
    /// was found there.
    pub worst: Option<(usize, Worst)>,
}

/// Whether the model covers a scene's lighting pass: it does for every
/// scene, in GL and many-light mode, with every G-buffer encoding (the lossy
/// ones from their stored values, `bounds::SceneModel::read`). Kept so that
/// a mode the model does not mirror can say why.
pub fn covers(_scene: &deferlight::scene::Scene) -> std::result::Result<(), String> {
    Ok(())
}

/// The portable bound of a set of pixels: [`MARGIN`] times the worst error
/// against their wanted values that the search finds (every pixel with the
/// random choices, the `guided` worst of them also with the guided corners);
/// infinite where some operation's result is not bounded by the
/// specification.
pub fn portable_bound(
    pixels: &[(SurfacePoint, [f64; 4])],
    params: &deferlight::lighting::LightingParams,
    math: ShaderMath,
    search: &Search,
    guided: usize,
) -> deferlight::error::Result<f64> {
    let u = uniforms(params)?;
    let s = worst_over(pixels, &u, math, search, guided);
    Ok(if s.undefined {
        f64::INFINITY
    } else {
        MARGIN * s.max_abs
    })
}

#[cfg(test)]
#[path = "precision_tests.rs"]
mod tests;
