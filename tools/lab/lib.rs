//! # deferlight-lab
//!
//! The measurement lab around the `deferlight` library: what the `deferlight`
//! command-line program runs besides rendering. It uses the library's public
//! API only, and engines that link `deferlight` compile none of it.
//!
//! - [`report`]: error against run time of every G-buffer and shader-math
//!   variant, with CPU peers, tables and plots (`deferlight report`).
//! - [`stability`]: the catalogue of extreme inputs against the float64
//!   reference (`deferlight stability`).
//! - [`bench`](mod@bench): the specialization benchmark (`deferlight bench`).
//! - [`sweep`]: the many-light light-count sweep (`deferlight bench
//!   MANY_LIGHT_SCENE`).
//! - [`files`]: every file written whole or not at all.
//! - [`labels`]: text labels at world points on figures (`render --labels`).
#![warn(missing_docs)]

pub mod bench;
pub mod csv_out;
pub mod files;
pub mod heatmap;
pub mod labels;
pub mod light_stats;
pub mod mesa_vectors;
/// Error against run time of every G-buffer and shader-math variant (`deferlight report`).
pub mod report;
pub mod stability;
pub mod sweep;
