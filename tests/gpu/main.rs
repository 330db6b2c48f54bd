//! The library's tests on the Vulkan device (lavapipe without a GPU), with
//! the validation layer required: one test program, one module per subject,
//! so that the library, ash and shaderc are linked once for all of them
//! (`cargo test --test gpu -- many_lights::` runs one subject). A missing
//! device fails a test when `CI` or `REQUIRE_GPU` is set.

/// The engine example (`examples/engine/main.rs`), whose device and frames two
/// modules test.
#[path = "../../examples/engine/main.rs"]
mod engine;

mod device_class;
mod encodings;
mod engine_gbuffer;
mod external_device;
mod float_controls;
mod frames_in_flight;
mod gbuffer_read;
mod gltf_features;
mod gltf_samples_gpu;
mod golden;
mod gpu_layout;
mod lecture_models;
mod many_lights;
mod mesa_vectors_gpu;
mod output_precision;
mod raster_conventions;
mod scenes_reference;
mod specialization;
mod validation_harness;
