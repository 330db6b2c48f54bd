//! The tests of the command-line program and the lab, on the Vulkan device
//! with the validation layer required: one test program, one module per
//! subject (`cargo test -p deferlight-cli --test lab -- cli::` runs one). The
//! measurement floors, whose check reads back-to-back timestamps, run alone
//! in `floors.rs`.
mod cli;
mod cpu_peer;
mod pipeline_cache;
mod shader_stats;
mod stability;
mod variants;
