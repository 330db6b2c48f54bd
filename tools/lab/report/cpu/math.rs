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

/// Rounds to the nearest integer (ties to even) for `|x| < 2²²`, without a
/// call: `round`/`floor` are library calls without SSE4.1.
#[inline(always)]
fn round_small(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2²³
    (x + MAGIC) - MAGIC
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
    let k = round_small(xc * LOG2E);
    let r = madd::<FMA>(-k, C2, madd::<FMA>(-k, C1, xc));
    let mut p = 1.0 / 5040.0;
    p = madd::<FMA>(p, r, 1.0 / 720.0);
    p = madd::<FMA>(p, r, 1.0 / 120.0);
    p = madd::<FMA>(p, r, 1.0 / 24.0);
    p = madd::<FMA>(p, r, 1.0 / 6.0);
    p = madd::<FMA>(p, r, 0.5);
    p = madd::<FMA>(p, r, 1.0);
    p = madd::<FMA>(p, r, 1.0);
    let scale = f32::from_bits(((k as i32 + 127) as u32) << 23);
    p * scale
}

/// `ln x` for `x > 0` (subnormals included). `x = 2^e · m` with `m` in
/// [√½, √2), then `ln m = 2 atanh(s)`, `s = (m − 1)/(m + 1)` (`|s| ≤ 0.172`),
/// by its series to `s⁹/9` (truncation below 3e-9 relative), and `e ln 2` in
/// two parts. Measured within 2.5e-7 relative (about 2 ulps) of float64 `ln`
/// over 10⁶ arguments from 1e-45 to 1 (the peer's domain); finite, not
/// meaningful, for `x ≤ 0`.
#[inline(always)]
pub fn ln<const FMA: bool>(x: f32) -> f32 {
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    const TWO_24: f32 = 16_777_216.0;
    let subnormal = x < f32::MIN_POSITIVE;
    let xs = if subnormal { x * TWO_24 } else { x };
    let bits = xs.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127 - if subnormal { 24 } else { 0 };
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e += i32::from(big);
    // m − 1 is exact (Sterbenz).
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut p = 1.0 / 9.0;
    p = madd::<FMA>(p, s2, 1.0 / 7.0);
    p = madd::<FMA>(p, s2, 1.0 / 5.0);
    p = madd::<FMA>(p, s2, 1.0 / 3.0);
    p = madd::<FMA>(p, s2, 1.0);
    let ln_m = 2.0 * s * p;
    let ef = e as f32;
    madd::<FMA>(ef, LN2_HI, madd::<FMA>(ef, LN2_LO, ln_m))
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
}
