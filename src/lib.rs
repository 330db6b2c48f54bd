//! # deferlight
//!
//! A headless deferred renderer on Vulkan. A raster pass writes a G-buffer of
//! eye-space positions, normals and material coefficients; a GLSL compute pass
//! lights every pixel with the OpenGL fixed-function lighting model (eight
//! lights, light model, two-sided materials, color material, fog), as defined
//! in `docs/lighting.md`, plus the lecture notes' models (Warn lights,
//! clamped attenuation, reflection-vector Phong, depth cueing) and a
//! many-light mode with tiled culling (`docs/many-lights.md`).
//!
//! - [`scene`]: scene file + glTF → CPU structs.
//! - [`lighting`]: the model's types and the float64 CPU reference.
//! - [`vk`]: a thin ash layer (context, validation, memory, images).
//! - [`renderer`]: the G-buffer pass, the culling and lighting passes.
//! - [`sweep`], [`trace`], [`labels`]: the light-count benchmark, Chrome
//!   trace files of the pass timestamps, text labels on figures.
#![warn(missing_docs)]

/// The specialization benchmark (`deferlight bench`).
pub mod bench;
pub mod error;
pub mod gpu_types;
pub mod labels;
pub mod lighting;
pub mod renderer;
/// Error against run time of every G-buffer and shader-math variant (`deferlight report`).
pub mod report;
pub mod scene;
/// Constants shared with the shaders (passed to shaderc as macros).
pub mod shader_defs;
pub mod stability;
pub mod sweep;
pub mod trace;
pub mod variant;
pub mod vk;

pub use error::{Error, Result};
