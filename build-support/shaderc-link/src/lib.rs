//! # shaderc-link
//!
//! A link-only crate with no items: its `build.rs` adds the glslang and
//! SPIRV-Tools static libraries that Debian's `libshaderc_combined.a` leaves
//! out, so that the `shaderc` crate links against the system's libshaderc
//! (`SHADERC_LIB_DIR`) instead of building shaderc from source. Depend on it
//! next to `shaderc` and name it once (`extern crate shaderc_link;`).
#![no_std]
#![warn(missing_docs)]
