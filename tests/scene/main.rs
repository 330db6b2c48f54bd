//! The library's tests without a device: scene files and glTF files (valid,
//! invalid, hostile, past the size caps), and the float64 reference against
//! the Mesa test vectors. One test program, one module per subject
//! (`cargo test --test scene -- scene_file::` runs one subject).
mod gltf_samples;
mod hostile_input;
mod limits;
mod reference_cpu;
mod scene_file;
