//! Compiles every shader in `glsl/` (`.vert`, `.frag`, `.comp`) to SPIR-V in
//! `OUT_DIR` with shaderc. Constants shared with Rust come from
//! `src/shader_defs.rs` as macro definitions. A compile error fails the build and
//! shows the shader file and line.
use std::path::{Path, PathBuf};

// Links glslang and SPIRV-Tools beside Debian's libshaderc (see build-support/).
extern crate shaderc_link;

#[allow(dead_code)]
mod defs {
    include!("src/shader_defs.rs");
}

fn main() {
    let glsl = Path::new("glsl");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    println!("cargo:rerun-if-changed=src/shader_defs.rs");
    watch(glsl);
    println!(
        "cargo:rustc-env=DEFERLIGHT_SHADERC_ID={}",
        compiler_libraries()
    );

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut failed = Vec::new();
    for entry in std::fs::read_dir(glsl).expect("glsl/") {
        let path = entry.expect("glsl entry").path();
        let kind = match path.extension().and_then(|e| e.to_str()) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            _ => continue,
        };
        let source = std::fs::read_to_string(&path).expect("read shader");
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_3 as u32,
        );
        options.set_generate_debug_info();
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        for (name, value) in defs::shader_macros() {
            options.add_macro_definition(name, Some(&value));
        }
        options.set_include_callback(|name, _ty, from, _depth| {
            let base = Path::new(from)
                .parent()
                .unwrap_or(Path::new("glsl"))
                .to_path_buf();
            for dir in [base, PathBuf::from("glsl")] {
                let candidate = dir.join(name);
                if let Ok(content) = std::fs::read_to_string(&candidate) {
                    return Ok(shaderc::ResolvedInclude {
                        resolved_name: candidate.to_string_lossy().into_owned(),
                        content,
                    });
                }
            }
            Err(format!("include {name} not found (from {from})"))
        });
        let name = path.to_string_lossy().into_owned();
        match compiler.compile_into_spirv(&source, kind, &name, "main", Some(&options)) {
            Ok(artifact) => {
                let file = path.file_name().unwrap().to_string_lossy().into_owned();
                std::fs::write(out.join(format!("{file}.spv")), artifact.as_binary_u8())
                    .expect("write spv");
                if artifact.get_num_warnings() > 0 {
                    for line in artifact.get_warning_messages().lines() {
                        println!("cargo:warning={line}");
                    }
                }
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    if !failed.is_empty() {
        for f in &failed {
            eprintln!("{f}");
        }
        panic!("shader compilation failed:\n{}", failed.join("\n"));
    }
}

fn watch(dir: &Path) {
    println!("cargo:rerun-if-changed={}", dir.display());
    for entry in std::fs::read_dir(dir).expect("read glsl dir").flatten() {
        let p = entry.path();
        if p.is_dir() {
            watch(&p);
        } else {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
}

/// The shaderc, glslang and SPIRV-Tools static libraries the library links
/// (the folder build-support/shaderc-link links from), each as name, size
/// and modification time: part of the run-time SPIR-V disk cache's key
/// (src/renderer/shaders.rs), so that another compiler build misses.
fn compiler_libraries() -> String {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let dir = std::env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| {
        let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_else(|_| "x86_64".into());
        format!("/usr/lib/{arch}-linux-gnu")
    });
    let mut parts = Vec::new();
    for lib in [
        "shaderc_combined",
        "glslang",
        "MachineIndependent",
        "GenericCodeGen",
        "SPIRV",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ] {
        let path = Path::new(&dir).join(format!("lib{lib}.a"));
        let Ok(meta) = std::fs::metadata(&path) else {
            continue;
        };
        println!("cargo:rerun-if-changed={}", path.display());
        let mtime = meta
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_secs());
        parts.push(format!("{lib} {} bytes mtime {mtime}", meta.len()));
    }
    if parts.is_empty() {
        // shaderc built from source by its crate: its version decides.
        "shaderc built from source".into()
    } else {
        format!("{dir}: {}", parts.join(", "))
    }
}
