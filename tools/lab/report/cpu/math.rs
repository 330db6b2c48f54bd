//! Branch-free float32 `exp` and `ln` for the float32 peer's inner loops.
//!
//! libm's `expf`/`logf` are calls, and a call in a loop body stops LLVM from
//! vectorizing it; these are straight-line code (bit manipulation, a
//! polynomial, selects), so a loop over pixels that uses them still runs
//! eight pixels per instruction. `FMA` picks fused multiply-adds for the
//! polynomials (only where the caller was compiled with the `fma` target
//! feature: without it `mul_add` is a library call).
//!
//! Measured errors (the unit tests below, against float64 `exp`/`ln` of the
//! same float32 argument): see [`exp`] and [`ln`].

/// `a · b + c`, fused when `FMA`.
#[inline(always)]
pub fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `x as u32` (saturating: NaN and negatives 0, from 2³² `u32::MAX`) in
/// operations that vectorize: Rust's saturating `as` conversions are
/// expanded lane by lane.
#[inline(always)]
pub fn to_u32_saturating(x: f32) -> u32 {
    const TWO_31: f32 = 2_147_483_648.0;
    const TWO_32: f32 = 4_294_967_296.0;
    let x = if x > 0.0 { x } else { 0.0 }; // NaN too
    let high = x >= TWO_31;
    let y = if high { x - TWO_31 } else { x };
    let y = if y < TWO_31 { y } else { 0.0 };
    // SAFETY: 0 ≤ y < 2³¹ (x − 2³¹ is exact there, and x ≥ 2³² is replaced
    // below), so y truncates to an i32.
    let i = unsafe { y.to_int_unchecked::<i32>() } as u32;
    let i = if high { i.wrapping_add(1 << 31) } else { i };
    if x >= TWO_32 {
        u32::MAX
    } else {
        i
    }
}

/// `e^x`. Cody–Waite reduction `x = k ln 2 + r`, `|r| ≤ ln 2 / 2`, then the
/// degree-7 Taylor polynomial of `e^r` (truncation below 6e-9 relative) and
/// `2^k` from the exponent bits. Within 2 float32 ulps of the correctly
/// rounded value for `x` in [−87.3, 88] (the test measures 2·10⁶ arguments);
/// a subnormal from −87.3 down to −88 (the true values are below 1.2e-38), 0
/// below −88, +inf from about 88.4 (early: the true overflow is at 88.72; the
/// peer's arguments are never positive). Never NaN for a non-NaN `x`.
#[inline(always)]
pub fn exp<const FMA: bool>(x: f32) -> f32 {
    // ln 2 in two parts: C1 has 9 significant bits, so k · C1 is exact.
    const C1: f32 = 0.693_359_4;
    const C2: f32 = -2.121_944_4e-4;
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    // k in [−127, 128]: 2^−127 has exponent bits 0 (the result 0), 2^128 is
    // +inf. The comparisons keep NaN out of the clamp only for ordered x.
    let xc = if x < -88.0 { -88.0 } else { x };
    let xc = if xc > 88.5 { 88.5 } else { xc };
    // k = round(x log2 e) as a float and as an integer, by the magic
    // number 1.5 · 2²³: in [2²³, 2²⁴) floats are the integers, so the sum
    // rounds to one, whose mantissa bits are 0x40_0000 + k. (`as i32` would
    // be expanded lane by lane.)
    const MAGIC: f32 = 12_582_912.0;
    let shifted = xc * LOG2E + MAGIC;
    let k = shifted - MAGIC;
    let ki = shifted.to_bits() as i32 - 0x4b40_0000;
    let r = madd::<FMA>(-k, C2, madd::<FMA>(-k, C1, xc));
    let mut p = 1.0 / 5040.0;
    p = madd::<FMA>(p, r, 1.0 / 720.0);
    p = madd::<FMA>(p, r, 1.0 / 120.0);
    p = madd::<FMA>(p, r, 1.0 / 24.0);
    p = madd::<FMA>(p, r, 1.0 / 6.0);
    p = madd::<FMA>(p, r, 0.5);
    p = madd::<FMA>(p, r, 1.0);
    p = madd::<FMA>(p, r, 1.0);
    let scale = f32::from_bits(((ki + 127) as u32) << 23);
    p * scale
}

/// `x = 2^k · m` with `m` in [√½, √2), for `x > 0` (subnormals included):
/// `(k, m)`, both exact. Finite, not meaningful, for `x ≤ 0`.
#[inline(always)]
pub fn split(x: f32) -> (f32, f32) {
    const TWO_24: f32 = 16_777_216.0;
    let subnormal = x < f32::MIN_POSITIVE;
    let xs = if subnormal { x * TWO_24 } else { x };
    let bits = xs.to_bits();
    let mut k = ((bits >> 23) & 0xff) as i32 - 127 - if subnormal { 24 } else { 0 };
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    k += i32::from(big);
    (k as f32, m)
}

/// `k ln 2 + 2 atanh(s)` for `|s| ≤ 0.172`: the series of `atanh` to
/// `s⁹/9` (truncation below 3e-9 relative), `ln 2` in two parts. With
/// `s = (m − 1)/(m + 1)` from [`split`] it is `ln x`; with `k = 0` and
/// `s = −t/(2 − t)` it is `ln(1 − t)` to full relative precision for small
/// `t` (where `1 − t` itself would round).
#[inline(always)]
pub fn ln_atanh<const FMA: bool>(k: f32, s: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    let s2 = s * s;
    let mut p = 1.0 / 9.0;
    p = madd::<FMA>(p, s2, 1.0 / 7.0);
    p = madd::<FMA>(p, s2, 1.0 / 5.0);
    p = madd::<FMA>(p, s2, 1.0 / 3.0);
    p = madd::<FMA>(p, s2, 1.0);
    madd::<FMA>(k, LN2_HI, madd::<FMA>(k, LN2_LO, 2.0 * s * p))
}

/// `ln x` for `x > 0` (subnormals included): [`split`], then [`ln_atanh`]
/// with `s = (m − 1)/(m + 1)` (`m − 1` is exact). Measured within 2.5e-7
/// relative (2 ulps) of float64 `ln` over 10⁶ arguments from 1e-45 to 1
/// (the peer's domain); finite, not meaningful, for `x ≤ 0`.
#[inline(always)]
pub fn ln<const FMA: bool>(x: f32) -> f32 {
    let (k, m) = split(x);
    ln_atanh::<FMA>(k, (m - 1.0) / (m + 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in float32 ulps between `got` and `want` rounded to float32.
    fn ulps(got: f32, want: f64) -> u64 {
        crate::stability::ulps(got, want as f32)
    }

    /// Arguments: `n` evenly spaced in [lo, hi], plus the ends.
    fn grid(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> {
        (0..=n).map(move |i| lo + (hi - lo) * (i as f32 / n as f32))
    }

    fn worst_exp<const FMA: bool>() -> u64 {
        grid(-87.3, 0.0, 1_000_000)
            .chain(grid(0.0, 88.0, 1_000_000))
            .chain(grid(-1e-3, 1e-3, 10_000))
            .map(|x| ulps(exp::<FMA>(x), f64::from(x).exp()))
            .max()
            .unwrap()
    }

    #[test]
    fn exp_is_within_two_ulps() {
        for (name, worst) in [
            ("mul+add", worst_exp::<false>()),
            ("fma", worst_exp::<true>()),
        ] {
            println!("exp ({name}): max {worst} ulp over [-87.3, 88]");
            assert!(worst <= 2, "exp ({name}): {worst} ulp");
        }
    }

    #[test]
    fn to_u32_saturating_is_as_u32() {
        let mut r = 0x2545_f491_4f6c_dd1du64;
        let specials = [
            0.0f32,
            -0.0,
            0.5,
            1.0,
            2.9,
            3.0,
            1e9,
            2_147_483_520.0, // the largest float below 2^31
            2_147_483_648.0,
            2_147_483_904.0,
            4_294_967_040.0, // the largest float below 2^32
            4_294_967_296.0,
            1e30,
            -1.0,
            -1e30,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            f32::MIN_POSITIVE,
        ];
        let random = (0..100_000).map(|_| {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            f32::from_bits(r as u32)
        });
        for x in specials.into_iter().chain(random) {
            assert_eq!(to_u32_saturating(x), x as u32, "{x:e}");
        }
    }

    #[test]
    fn exp_ends_cleanly() {
        for x in [-88.5f32, -100.0, -1e30, f32::NEG_INFINITY] {
            assert_eq!(exp::<false>(x), 0.0, "exp({x})");
        }
        assert_eq!(exp::<false>(0.0), 1.0);
        assert_eq!(exp::<false>(-0.0), 1.0);
        assert_eq!(exp::<false>(89.0), f32::INFINITY);
        assert_eq!(exp::<false>(f32::INFINITY), f32::INFINITY);
    }

    fn worst_ln<const FMA: bool>() -> (f64, u64) {
        // Log-uniform over [1e-45, 1] (subnormals included), and near 1.
        let log_uniform = (0..=1_000_000).map(|i| {
            let t = i as f64 / 1e6;
            (1e-45f64.ln() * (1.0 - t)).exp() as f32
        });
        let near_one = grid(0.9, 1.0, 100_000);
        log_uniform
            .chain(near_one)
            .chain([f32::MIN_POSITIVE, 1e-45, 0.5, 1.0])
            .filter(|x| *x > 0.0)
            .map(|x| {
                let (got, want) = (ln::<FMA>(x), f64::from(x).ln());
                let rel = if want == 0.0 {
                    f64::from(got).abs()
                } else {
                    ((f64::from(got) - want) / want).abs()
                };
                (rel, ulps(got, want))
            })
            .fold((0.0f64, 0u64), |(r, u), (r2, u2)| (r.max(r2), u.max(u2)))
    }

    #[test]
    fn ln_is_within_a_few_ulps() {
        for (name, (rel, ulp)) in [
            ("mul+add", worst_ln::<false>()),
            ("fma", worst_ln::<true>()),
        ] {
            println!("ln ({name}): max relative {rel:.2e}, {ulp} ulp over [1e-45, 1]");
            assert!(rel < 2.5e-7 && ulp <= 3, "ln ({name}): {rel:e}, {ulp} ulp");
        }
        assert_eq!(ln::<false>(1.0), 0.0);
    }

    /// `ln(1 − t)` from `t` alone, as the peer's powers near 1 take it.
    #[test]
    fn ln_of_one_minus_t_is_relatively_exact_for_small_t() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            // t log-uniform in [1e-30, 0.1].
            let t = (0.1 * (1e-29f64.ln() * (1.0 - i as f64 / 1e5)).exp()) as f32;
            let got = ln_atanh::<false>(0.0, -t / (2.0 - t));
            let want = (-f64::from(t)).ln_1p();
            worst = worst.max(((f64::from(got) - want) / want).abs());
        }
        println!("ln(1 - t): max relative {worst:.2e} for t in [1e-30, 0.1]");
        assert!(worst < 3e-7, "{worst:e}");
    }
}
