//! The tests' shared harness (package `deferlight-test-support`, used by the
//! tests of the library and of `tools/`): a headless Vulkan context with the
//! validation layer required, and a check that no validation message was
//! emitted — including at device destruction, where leaked objects are
//! reported; the repository's scenes and external reference data.

use std::path::{Path, PathBuf};

use deferlight::vk::{Context, ContextOptions, Validation};

/// The SPIR-V disk cache folder for `deferlight` processes the tests start
/// (`DEFERLIGHT_SHADER_CACHE`): under the target folder of the test
/// program (`target/tmp`, where cargo's `CARGO_TARGET_TMPDIR` points), never
/// the user's home, where the program would put it by default.
pub fn shader_cache_dir() -> PathBuf {
    // The test program is target/<profile>/deps/<name>.
    let exe = std::env::current_exe().expect("the test program's path");
    let target = exe
        .ancestors()
        .nth(3)
        .expect("target/<profile>/deps/<test>");
    target.join("tmp").join("spirv-cache")
}

/// The Mesa test vectors of the external reference data.
pub mod mesa {
    pub use deferlight_verify::mesa::{try_load, try_load_all, vectors_dir, MesaCase};

    /// Every case in the vector folder, sorted by file name. Panics with a
    /// clear message when the folder is missing, empty or malformed: a
    /// failure, never a skip.
    pub fn load_all() -> Vec<MesaCase> {
        try_load_all(&vectors_dir()).unwrap_or_else(|e| panic!("{e}"))
    }
}

/// True when a missing GPU must fail the test instead of skipping it.
pub fn gpu_required() -> bool {
    ["CI", "REQUIRE_GPU", "DEFERLIGHT_REQUIRE_GPU"]
        .iter()
        .any(|v| {
            std::env::var(v)
                .map(|s| !s.is_empty() && s != "0" && s != "false")
                .unwrap_or(false)
        })
}

/// Whether `ctx` is lavapipe (llvmpipe), whose arithmetic is closer to
/// correctly rounded than Vulkan requires: there the tests also hold every
/// pixel within the precision model's envelope (`precision::Envelope`),
/// which ties the model to the compiled shader. Other devices are held to
/// the portable bounds only.
pub fn is_lavapipe(ctx: &Context) -> bool {
    ctx.device_name().contains("llvmpipe")
}

/// Gives a non-default `LP_NATIVE_VECTOR_WIDTH` its own Mesa shader cache
/// (`deferlight::vk::lavapipe`), once per test process, before its first
/// Vulkan context: `Context::new` refuses lavapipe otherwise.
pub fn lavapipe_cache_for_width() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: this runs before the process's first Vulkan context (every
        // test reaches Vulkan through here, and the other tests' threads
        // wait on ONCE), so no driver thread reads the environment; the
        // test harness's threads read it through std, which locks.
        if let Some((var, value)) = unsafe { deferlight::vk::lavapipe::use_cache_for_width() } {
            eprintln!("lavapipe: {var}={}", value.to_string_lossy());
        }
    });
}

/// The shader cache the contexts of [`with_gpu`] share.
fn shared_shader_cache() -> &'static std::sync::Arc<deferlight::renderer::shaders::ShaderCache> {
    static CACHE: std::sync::OnceLock<std::sync::Arc<deferlight::renderer::shaders::ShaderCache>> =
        std::sync::OnceLock::new();
    CACHE.get_or_init(Default::default)
}

/// Runs `body` with a validated context, then drops the context and fails the
/// test if the validation layer said anything. Without a Vulkan device the test
/// prints `SKIPPED` — and fails when `CI` or `REQUIRE_GPU` is set.
pub fn with_gpu<T>(name: &str, body: impl FnOnce(&Context) -> T) -> Option<T> {
    lavapipe_cache_for_width();
    let options = ContextOptions {
        validation: Validation::Required,
        device_name: std::env::var(deferlight::vk::ENV_DEVICE)
            .ok()
            .filter(|s| !s.is_empty()),
    };
    let mut ctx = match Context::new(&options) {
        Ok(c) => c,
        Err(e) => {
            if gpu_required() {
                panic!("{name}: no usable Vulkan device with validation, and CI/REQUIRE_GPU is set: {e}");
            }
            eprintln!("SKIPPED: {name}: {e}");
            return None;
        }
    };
    // One shader cache for every test of the program, as the process-wide
    // cache was: each variant is compiled once, not once per test.
    ctx.set_shader_cache(shared_shader_cache().clone());
    eprintln!("{name}: device {}", ctx.device_name());
    let log = ctx.validation_log();
    let out = body(&ctx);
    drop(ctx);
    let messages = log.messages();
    assert!(
        messages.is_empty(),
        "{name}: {} validation message(s):\n{}",
        messages.len(),
        messages.join("\n")
    );
    Some(out)
}

/// Largest absolute component difference between two RGBA lists, with the
/// index where it occurs.
pub fn max_abs_diff(a: &[[f32; 4]], b: &[[f64; 4]]) -> (f64, usize) {
    let mut worst = (0.0f64, 0usize);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for c in 0..4 {
            let d = (x[c] as f64 - y[c]).abs();
            if d.is_nan() || d > worst.0 {
                worst = (if d.is_nan() { f64::INFINITY } else { d }, i);
            }
        }
    }
    worst
}

/// The external reference data ([`deferlight_verify::mesa::shared_dir`]:
/// `$DEFERLIGHT_SHARED_DIR`, by default the vendored `tests/data/external`).
/// Missing data fails the test that reads it.
pub use deferlight_verify::mesa::shared_dir;

/// The repository's top folder (the library's package), also for the tests
/// of the `tools/` package that share this module.
pub fn repo_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .find(|p| p.join("glsl").is_dir() && p.join("assets").is_dir())
        .unwrap_or(manifest)
        .to_path_buf()
}

/// A real glTF file of the external `gltf-samples`; a missing folder fails the test.
pub fn gltf_sample(rel: &str) -> PathBuf {
    let dir = shared_dir().join("gltf-samples");
    assert!(
        dir.is_dir(),
        "the glTF sample files are missing: expected the folder {}",
        dir.display()
    );
    dir.join(rel)
}

/// Every test scene (`assets/tests/*.json`), the default scene at 192×108 and
/// five glTF samples at 96×72, by name: the set the pipeline-equivalence
/// tests render.
pub fn small_scene_set() -> Vec<(String, deferlight::scene::Scene)> {
    use deferlight::scene::{self, LoadOverrides};
    let root = repo_root();
    let mut out = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("assets/tests"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    for f in files {
        out.push((
            f.file_name().unwrap().to_string_lossy().into_owned(),
            scene::load(&f).expect("test scene"),
        ));
    }
    let small = LoadOverrides {
        width: Some(192),
        height: Some(108),
        ..Default::default()
    };
    out.push((
        "default.json".into(),
        scene::load_with(&root.join("assets/default.json"), &small).unwrap(),
    ));
    let shared = shared_dir().join("gltf-samples");
    for sample in [
        "Box/Box.gltf",
        "BoxVertexColors/BoxVertexColors.gltf",
        "TextureCoordinateTest/TextureCoordinateTest.gltf",
        "LightsSpot/LightsSpot.gltf",
        "OrientationTest/OrientationTest.gltf",
    ] {
        let s = scene::from_gltf(&shared.join(sample), [96, 72]).unwrap_or_else(|e| panic!("{e}"));
        out.push((sample.into(), s));
    }
    out
}

/// The bits of each pixel's components, to compare frames bit for bit.
pub fn bits(pixels: &[[f32; 4]]) -> Vec<[u32; 4]> {
    pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

/// Renders `scene` (float output, G-buffer read back) and compares it with
/// the float64 reference on that G-buffer; prints the error as `what`.
pub fn render_checked(
    ctx: &Context,
    scene: &deferlight::scene::Scene,
    what: &str,
) -> (deferlight::renderer::Frame, deferlight_verify::ErrorStats) {
    let mut r = deferlight::renderer::Renderer::new(ctx, scene).expect("renderer");
    let frame = r
        .render(deferlight::renderer::RenderOptions { read_gbuffer: true })
        .expect("frame");
    let g = frame.gbuffer.as_ref().expect("G-buffer");
    let s = deferlight_verify::compare::error_stats(
        &frame.pixels,
        &deferlight_verify::compare::reference_for(scene, g),
        g,
    );
    println!("{what}: {s:?}");
    (frame, s)
}
