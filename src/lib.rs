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
//! - [`trace`]: Chrome trace files of the pass timestamps.
//!
//! The measurement lab (report, stability catalogue, benchmarks, plots) and
//! the command-line program live in the `deferlight-cli` package under
//! `tools/`: this library compiles only what rendering needs.
#![warn(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod error;
pub mod gpu_types;
pub mod lighting;
pub mod renderer;
pub mod scene;
mod setup_timing;
/// Constants shared with the shaders (passed to shaderc as macros).
pub mod shader_defs;
pub mod trace;
pub mod variant;
pub mod vk;

pub use error::{Error, Result};
