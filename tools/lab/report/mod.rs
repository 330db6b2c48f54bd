//! Error against run time: every G-buffer and shader-math variant measured on
//! the same scenes against the float64 reference, next to CPU peers, written
//! as a Markdown table, a CSV and one PNG plot per scene (`deferlight report`).
//!
//! The reference is evaluated on the exact geometry: the float32 G-buffer of
//! the exact variant (the scene's own positions, normals and materials at each
//! pixel center, to float32 precision), so the error of a variant includes
//! what its G-buffer encoding loses.

pub mod cpu;
pub mod metrics;
pub mod plot;
pub mod run;
pub mod table;

pub use metrics::{error_metrics, ErrorMetrics};

/// Median and spread of a series of timings, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Median.
    pub median: f64,
    /// 10th percentile.
    pub p10: f64,
    /// 90th percentile.
    pub p90: f64,
}

impl Timing {
    /// From samples (sorted in place); all zero for an empty series.
    pub fn of(samples: &mut [f64]) -> Timing {
        if samples.is_empty() {
            return Timing::default();
        }
        samples.sort_by(f64::total_cmp);
        let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
        let n = samples.len();
        // The middle value, or the mean of the two middle values.
        let median = (samples[(n - 1) / 2] + samples[n / 2]) / 2.0;
        Timing {
            median,
            p10: at(0.1),
            p90: at(0.9),
        }
    }
}

/// One row of the report: one scene × one variant (or CPU peer).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Scene name.
    pub scene: String,
    /// Variant name, e.g. `exact`, `normal=oct16`, `cpu-f32-simd`.
    pub variant: String,
    /// What runs it: `gpu` or `cpu`.
    pub kind: &'static str,
    /// G-buffer bytes per pixel (0 for CPU peers).
    pub gbuffer_bytes_per_pixel: u32,
    /// Lighting (shading) time: GPU timestamps, or CPU wall time for peers.
    pub shade_ms: Timing,
    /// G-buffer pass GPU time (GPU variants).
    pub gbuffer_ms: Option<Timing>,
    /// Whole-frame wall time (record, submit, wait).
    pub frame_ms: Timing,
    /// Error against the float64 reference on the exact geometry.
    pub error: ErrorMetrics,
    /// GPU variants: what any conformant device may differ by
    /// ([`ModelBound`]).
    pub model: Option<ModelBound>,
}

/// A GPU variant's error against the exact geometry on any conformant
/// device: the encoding's own quantization (the float64 reference on the
/// G-buffer as stored against the one on the exact geometry, the same on
/// every device that stores the same values) plus the precision model's
/// portable bound of the lighting pass on the stored values
/// (`deferlight_verify::bounds`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelBound {
    /// Largest channel difference of the two references.
    pub quantization: f64,
    /// The portable bound on the stored values (over the sampled pixels).
    pub portable: f64,
    /// Pixels the model searched: a sample (every k-th lit pixel, and the
    /// ones with the largest errors on this device).
    pub sampled: usize,
}

impl ModelBound {
    /// The bound against the exact geometry's reference.
    pub fn total(&self) -> f64 {
        self.quantization + self.portable
    }
}
