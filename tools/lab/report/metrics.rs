//! Error statistics of one rendered frame against the float64 reference, over
//! the pixels with geometry only (background pixels are a copy of a constant
//! and would dilute every average).

use deferlight::renderer::output::to_u8;

/// Error of a frame against the float64 reference, over lit pixels.
///
/// Every statistic except `non_finite` is over the lit pixels whose four test
/// channels are all finite; a pixel with a NaN or infinite channel is counted
/// in `non_finite` and left out of the others.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorMetrics {
    /// Pixels with geometry (finite or not).
    pub lit_pixels: usize,
    /// Largest absolute error over all RGBA channels.
    pub max_abs: f64,
    /// Root mean square error over all RGBA channel values.
    pub rmse: f64,
    /// `20 log10(1 / rmse)` (peak 1.0); infinite when `rmse == 0`.
    pub psnr_db: f64,
    /// 99.9th percentile of each pixel's largest channel error.
    pub p999_abs: f64,
    /// Percentage of pixels whose 8-bit value differs in any channel.
    pub pct_8bit_differ: f64,
    /// Lit pixels with a non-finite test channel.
    pub non_finite: usize,
}

/// The 99.9th percentile, nearest rank (`ceil(0.999 n)`-th smallest).
const PERCENTILE: f64 = 0.999;

/// Error statistics of `test` against `reference`, over the pixels where
/// `lit` is true. The three slices are indexed alike; pixels beyond the
/// shortest are ignored. A non-finite reference value (which the reference
/// never produces for finite input) makes its pixel count as non-finite too.
pub fn error_metrics(test: &[[f32; 4]], reference: &[[f64; 4]], lit: &[bool]) -> ErrorMetrics {
    let mut m = ErrorMetrics::default();
    let mut per_pixel = Vec::new();
    let (mut sum_sq, mut differ) = (0.0_f64, 0usize);
    for ((t, r), _) in test.iter().zip(reference).zip(lit).filter(|(_, lit)| **lit) {
        m.lit_pixels += 1;
        if !t.iter().all(|c| c.is_finite()) || !r.iter().all(|c| c.is_finite()) {
            m.non_finite += 1;
            continue;
        }
        let mut worst = 0.0_f64;
        let mut differs = false;
        for (&tc, &rc) in t.iter().zip(r) {
            let e = (f64::from(tc) - rc).abs();
            worst = worst.max(e);
            sum_sq += e * e;
            differs |= to_u8(tc) != to_u8(rc as f32);
        }
        differ += usize::from(differs);
        per_pixel.push(worst);
    }
    let n = per_pixel.len();
    if n == 0 {
        return m;
    }
    per_pixel.sort_by(f64::total_cmp);
    m.max_abs = per_pixel[n - 1];
    m.rmse = (sum_sq / (4 * n) as f64).sqrt();
    m.psnr_db = if m.rmse > 0.0 {
        20.0 * (1.0 / m.rmse).log10()
    } else {
        f64::INFINITY
    };
    let rank = ((PERCENTILE * n as f64).ceil() as usize).clamp(1, n);
    m.p999_abs = per_pixel[rank - 1];
    m.pct_8bit_differ = 100.0 * differ as f64 / n as f64;
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn identical_frames_have_zero_error_and_infinite_psnr() {
        let t = [[0.25f32, 0.5, 0.75, 1.0]; 3];
        let r = [[0.25f64, 0.5, 0.75, 1.0]; 3];
        let m = error_metrics(&t, &r, &[true, true, false]);
        assert_eq!(m.lit_pixels, 2);
        assert_eq!(m.max_abs, 0.0);
        assert_eq!(m.rmse, 0.0);
        assert_eq!(m.psnr_db, f64::INFINITY);
        assert_eq!(m.p999_abs, 0.0);
        assert_eq!(m.pct_8bit_differ, 0.0);
        assert_eq!(m.non_finite, 0);
    }

    #[test]
    fn hand_computed_two_pixel_errors() {
        // Pixel 0: errors (0.5, 0, 0, 0); pixel 1: errors (0, 0.25, 0, 0).
        // Exact in binary, so the f32 test values carry no rounding.
        let t = [[0.5f32, 0.0, 0.0, 1.0], [0.0, 0.75, 0.0, 1.0], [9.0; 4]];
        let r = [[0.0f64, 0.0, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0], [0.0; 4]];
        let m = error_metrics(&t, &r, &[true, true, false]);
        assert_eq!(m.lit_pixels, 2);
        assert_eq!(m.max_abs, 0.5);
        // sum of squares 0.25 + 0.0625 = 0.3125 over 8 values.
        let rmse = (0.3125f64 / 8.0).sqrt();
        assert!(close(m.rmse, rmse), "{}", m.rmse);
        assert!(close(m.psnr_db, -20.0 * rmse.log10()), "{}", m.psnr_db);
        // Nearest rank: ceil(0.999 * 2) = 2nd smallest of {0.25, 0.5}.
        assert_eq!(m.p999_abs, 0.5);
        assert_eq!(m.pct_8bit_differ, 100.0);
    }

    #[test]
    fn percentile_and_8bit_count_on_a_thousand_pixels() {
        // 1000 lit pixels: 998 exact, one off by 0.001 (8-bit equal: 0.5 and
        // 0.501 both round to 128), one off by 0.1 (8-bit differs).
        let mut t = vec![[0.5f32, 0.5, 0.5, 1.0]; 1000];
        let r = vec![[0.5f64, 0.5, 0.5, 1.0]; 1000];
        t[10][0] = 0.501;
        t[20][1] = 0.6;
        let m = error_metrics(&t, &r, &[true; 1000]);
        // ceil(0.999 * 1000) = 999th smallest: the 0.001 error.
        assert!(
            close(m.p999_abs, f64::from(0.501f32) - 0.5),
            "{}",
            m.p999_abs
        );
        assert!(close(m.max_abs, f64::from(0.6f32) - 0.5));
        assert!(close(m.pct_8bit_differ, 0.1), "{}", m.pct_8bit_differ);
    }

    #[test]
    fn non_finite_pixels_are_counted_and_excluded() {
        let t = [
            [f32::NAN, 0.0, 0.0, 1.0],
            [0.0, f32::INFINITY, 0.0, 1.0],
            [0.25, 0.0, 0.0, 1.0],
        ];
        let r = [[0.0f64, 0.0, 0.0, 1.0]; 3];
        let m = error_metrics(&t, &r, &[true; 3]);
        assert_eq!(m.lit_pixels, 3);
        assert_eq!(m.non_finite, 2);
        assert_eq!(m.max_abs, 0.25);
        assert!(close(m.rmse, (0.0625f64 / 4.0).sqrt()));
        assert_eq!(m.pct_8bit_differ, 100.0);
    }

    #[test]
    fn no_lit_pixels_and_mismatched_lengths_do_not_panic() {
        assert_eq!(error_metrics(&[], &[], &[]), ErrorMetrics::default());
        let m = error_metrics(&[[0.0; 4]; 2], &[[0.0; 4]; 3], &[false; 1]);
        assert_eq!(m, ErrorMetrics::default());
        let m = error_metrics(&[[f32::NAN; 4]], &[[0.0; 4]], &[true]);
        assert_eq!((m.lit_pixels, m.non_finite, m.rmse), (1, 1, 0.0));
    }
}
