//! Debian's `libshaderc_combined.a` does not contain glslang and SPIRV-Tools, so a
//! final link that uses the `shaderc` crate fails with undefined glslang symbols.
//! This script adds those static libraries (from `glslang-dev` and `spirv-tools`)
//! to every binary that depends on this crate, in dependency order. Libraries
//! that a glslang version no longer ships (OGLCompiler and OSDependent were
//! folded into glslang in newer releases) are skipped when absent.
use std::path::Path;

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let dir = std::env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| {
        let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_else(|_| "x86_64".into());
        format!("/usr/lib/{arch}-linux-gnu")
    });
    println!("cargo:rustc-link-search=native={dir}");
    for lib in [
        "shaderc_combined",
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "OSDependent",
        "OGLCompiler",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
        "glslang-default-resource-limits",
    ] {
        if Path::new(&dir).join(format!("lib{lib}.a")).exists() {
            println!("cargo:rustc-link-lib=static={lib}");
        } else {
            println!("cargo:warning=shaderc-link: lib{lib}.a not in {dir}; skipped");
        }
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
}
