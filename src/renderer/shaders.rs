//! Run-time shader compilation for pipeline variants: the GLSL of `glsl/` is
//! embedded in the library, compiled by shaderc with a feature set's defines
//! (plus the constants of `shader_defs`), and cached in memory by source and
//! defines, so each variant is compiled once per process.
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use crate::error::{Error, Result};
use crate::setup_timing::{count_shader, measure, Phase, ShaderSource};
use crate::shader_defs::shader_macros;

// Links glslang and SPIRV-Tools beside Debian's libshaderc (see build-support/).
extern crate shaderc_link;

/// Every GLSL file a variant may include, by its path under `glsl/`.
const SOURCES: &[(&str, &str)] = &[
    ("gbuffer.vert", include_str!("../../glsl/gbuffer.vert")),
    ("gbuffer.frag", include_str!("../../glsl/gbuffer.frag")),
    ("shade.comp", include_str!("../../glsl/shade.comp")),
    ("cull.comp", include_str!("../../glsl/cull.comp")),
    (
        "shared/types.glsl",
        include_str!("../../glsl/shared/types.glsl"),
    ),
    (
        "include/lighting.glsl",
        include_str!("../../glsl/include/lighting.glsl"),
    ),
    (
        "include/gbuffer_read.glsl",
        include_str!("../../glsl/include/gbuffer_read.glsl"),
    ),
    (
        "include/material.glsl",
        include_str!("../../glsl/include/material.glsl"),
    ),
];

fn source(name: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

type Key = (String, Vec<(String, String)>);

fn cache() -> &'static Mutex<HashMap<Key, Vec<u32>>> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Vec<u32>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// SPIR-V of `file` (under `glsl/`) compiled with `defines`, from the cache
/// when this variant was compiled before.
pub fn compile(file: &str, defines: &[(String, String)]) -> Result<Vec<u32>> {
    measure(Phase::ShaderCompile, || {
        let key = (file.to_string(), defines.to_vec());
        if let Some(words) = cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
            count_shader(ShaderSource::Memory);
            return Ok(words);
        }
        let words = compile_uncached(file, defines)?;
        count_shader(ShaderSource::Compiled);
        if let Ok(mut c) = cache().lock() {
            c.insert(key, words.clone());
        }
        Ok(words)
    })
}

fn compile_uncached(file: &str, defines: &[(String, String)]) -> Result<Vec<u32>> {
    let fail = |log: String| Error::ShaderCompile {
        file: file.to_string(),
        log,
    };
    // The crate compiles only the shaders it embeds (SOURCES).
    // `compile` is public: a name the caller got wrong is an error, not a panic.
    let text = source(file)
        .ok_or_else(|| Error::Request(format!("glsl/{file} is not one of the crate's shaders")))?;
    let kind = match file.rsplit('.').next() {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("frag") => shaderc::ShaderKind::Fragment,
        Some("comp") => shaderc::ShaderKind::Compute,
        _ => {
            return Err(Error::Request(format!(
                "glsl/{file} is not a shader stage (.vert, .frag, .comp)"
            )))
        }
    };
    let compiler = shaderc::Compiler::new().map_err(|e| fail(e.to_string()))?;
    let mut options = shaderc::CompileOptions::new().map_err(|e| fail(e.to_string()))?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    for (name, value) in shader_macros() {
        options.add_macro_definition(name, Some(&value));
    }
    for (name, value) in defines {
        options.add_macro_definition(name, Some(value));
    }
    options.set_include_callback(|name, _ty, _from, _depth| {
        source(name)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: name.to_string(),
                content: content.to_string(),
            })
            .ok_or_else(|| format!("include {name} not found"))
    });
    let artifact = compiler
        .compile_into_spirv(text, kind, file, "main", Some(&options))
        .map_err(|e| fail(e.to_string()))?;
    Ok(artifact.as_binary().to_vec())
}
