//! Run-time shader compilation for pipeline variants: the GLSL of `glsl/` is
//! embedded in the library, compiled by shaderc with a feature set's defines
//! (plus the constants of `shader_defs`), and cached in memory by source and
//! defines in a [`ShaderCache`], the context's (or one that several contexts
//! share), so each variant is compiled once per cache.
//!
//! # The disk cache (opt-in)
//!
//! Compiling a scene's shaders takes shaderc about half a second on the
//! 2-core test machine, in every process (docs/startup.md).
//! [`ShaderCache::set_disk_cache`] with a
//! folder keeps the SPIR-V of every variant compiled there, and later
//! processes read it instead of compiling. It is off unless turned on: an
//! engine may not want disk writes (the `deferlight` program turns it on,
//! in `$DEFERLIGHT_SHADER_CACHE`, `$XDG_CACHE_HOME/deferlight/spirv` or
//! `~/.cache/deferlight/spirv`).
//!
//! An entry's key is the full text of [`cache_key`]: the shader's name, every
//! macro definition, the compile options, the identity of the compiler
//! libraries linked in, and the full text of **every** embedded GLSL file (a
//! superset of what the shader includes: any shader edit invalidates the
//! whole cache, which costs one compile per variant and can never serve
//! stale SPIR-V). The file is named by a hash of the key and stores the key
//! itself, a magic and format version and a checksum; a truncated, corrupt,
//! foreign or mismatched file, or one whose words do not start like SPIR-V,
//! is ignored with a warning naming it, and the shader is compiled and the
//! file rewritten. Files are written atomically (a temporary file renamed
//! over the entry), so concurrent processes sharing a folder see whole
//! entries. A folder that cannot be created or written is a warning, and
//! the cache goes on read-only for the process. Nothing here panics or
//! fails a compile because of the cache.
//!
//! Warnings are not printed: [`ShaderCache::take_warnings`] returns them.
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Result};
use crate::setup_timing::ShaderSource;
use crate::shader_defs::shader_macros;

pub mod contraction;
mod disk;

// Links glslang and SPIRV-Tools beside Debian's libshaderc (see build-support/).
extern crate shaderc_link;

/// Every GLSL file a variant may include, by its path under `glsl/`.
const SOURCES: &[(&str, &str)] = &[
    ("gbuffer.vert", include_str!("../../glsl/gbuffer.vert")),
    ("gbuffer.frag", include_str!("../../glsl/gbuffer.frag")),
    ("shade.comp", include_str!("../../glsl/shade.comp")),
    ("cull.comp", include_str!("../../glsl/cull.comp")),
    #[cfg(feature = "bench-floors")]
    ("floor.comp", include_str!("../../glsl/floor.comp")),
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

/// Compiled SPIR-V by shader and defines, in memory and (opt-in) in a disk
/// cache, with the disk cache's warnings. Each [`crate::vk::Context`] holds
/// one ([`crate::vk::Context::shader_cache`]), which contexts may share
/// ([`crate::vk::Context::set_shader_cache`]): a variant is then compiled once
/// for all of them.
#[derive(Default)]
pub struct ShaderCache {
    memory: Mutex<HashMap<Key, Vec<u32>>>,
    disk: Mutex<Option<DiskCache>>,
    warnings: Mutex<Vec<String>>,
}

impl std::fmt::Debug for ShaderCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShaderCache")
            .field("disk_cache", &self.disk_cache())
            .finish_non_exhaustive()
    }
}

/// The disk cache's folder, and whether writing there has failed already
/// (then it is only read, and the failure was warned about once).
struct DiskCache {
    dir: PathBuf,
    write_failed: bool,
}

/// Most warnings kept for [`ShaderCache::take_warnings`]; later ones are
/// dropped (an engine that never takes them does not grow without bound).
const MAX_WARNINGS: usize = 64;

impl ShaderCache {
    /// An empty cache, with the disk cache off.
    pub fn new() -> Self {
        ShaderCache::default()
    }

    fn warn(&self, message: String) {
        if let Ok(mut w) = self.warnings.lock() {
            if w.len() < MAX_WARNINGS {
                w.push(message);
            }
        }
    }

    /// Turns the SPIR-V disk cache on in folder `dir` (created when the
    /// first entry is written), or off with `None` (the default). See the
    /// [module documentation](self) for what it keys on and how it treats
    /// bad files.
    pub fn set_disk_cache(&self, dir: Option<PathBuf>) {
        let cache = dir.map(|dir| DiskCache {
            dir,
            write_failed: false,
        });
        match self.disk.lock() {
            Ok(mut d) => *d = cache,
            Err(poisoned) => *poisoned.into_inner() = cache,
        }
    }

    /// The disk cache's folder, `None` when it is off.
    pub fn disk_cache(&self) -> Option<PathBuf> {
        self.disk
            .lock()
            .ok()
            .and_then(|d| d.as_ref().map(|c| c.dir.clone()))
    }

    /// The disk cache's warnings since the last call (files ignored, folders
    /// that could not be written), oldest first; each names the file or
    /// folder.
    pub fn take_warnings(&self) -> Vec<String> {
        self.warnings
            .lock()
            .map(|mut w| std::mem::take(&mut *w))
            .unwrap_or_default()
    }

    /// SPIR-V of `file` (under `glsl/`) compiled with `defines`, from this
    /// cache when the variant was compiled before: in memory, or (with
    /// [`ShaderCache::set_disk_cache`]) in the disk cache.
    pub fn compile(&self, file: &str, defines: &[(String, String)]) -> Result<Vec<u32>> {
        self.lookup(file, defines).map(|(words, _)| words)
    }

    /// [`ShaderCache::compile`], also saying where the SPIR-V came from.
    pub(crate) fn lookup(
        &self,
        file: &str,
        defines: &[(String, String)],
    ) -> Result<(Vec<u32>, ShaderSource)> {
        let key = (file.to_string(), defines.to_vec());
        if let Some(words) = self.memory.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Ok((words, ShaderSource::Memory));
        }
        let (dir, writable) = match self.disk.lock() {
            Ok(d) => match d.as_ref() {
                Some(c) => (Some(c.dir.clone()), !c.write_failed),
                None => (None, false),
            },
            Err(_) => (None, false),
        };
        let mut notes = Vec::new();
        let (words, source) = through_disk(file, defines, dir.as_deref(), writable, &mut notes)?;
        for note in notes {
            if let Note::WriteFailed(_) = note {
                if let Ok(mut d) = self.disk.lock() {
                    if let Some(c) = d.as_mut().filter(|c| Some(&c.dir) == dir.as_ref()) {
                        c.write_failed = true;
                    }
                }
            }
            self.warn(note.into_message());
        }
        if let Ok(mut c) = self.memory.lock() {
            c.insert(key, words.clone());
        }
        Ok((words, source))
    }
}

/// What a disk look-up or write had to say.
#[derive(Debug)]
enum Note {
    /// A cache file was ignored (it names the file and why).
    Ignored(String),
    /// An entry could not be written (the folder or file and why); the
    /// process stops writing to that folder.
    WriteFailed(String),
}

impl Note {
    fn into_message(self) -> String {
        match self {
            Note::Ignored(m) => m,
            Note::WriteFailed(m) => {
                format!("{m}; the shader cache is read-only for the rest of this process")
            }
        }
    }
}

/// The variant's SPIR-V from the disk cache in `dir`, else compiled (and
/// written there when `writable`), with where it came from. Without `dir`,
/// compiled. Only compile errors are errors; cache trouble goes to `notes`.
fn through_disk(
    file: &str,
    defines: &[(String, String)],
    dir: Option<&Path>,
    writable: bool,
    notes: &mut Vec<Note>,
) -> Result<(Vec<u32>, ShaderSource)> {
    let Some(dir) = dir else {
        return Ok((compile_uncached(file, defines)?, ShaderSource::Compiled));
    };
    // A name that is not one of the crate's shaders fails in compile_uncached,
    // before anything is looked up or written.
    let key = match source(file) {
        Some(_) => cache_key(file, defines),
        None => return Ok((compile_uncached(file, defines)?, ShaderSource::Compiled)),
    };
    match disk::load(dir, file, &key) {
        disk::Lookup::Hit(words) => return Ok((words, ShaderSource::Disk)),
        disk::Lookup::Miss => {}
        disk::Lookup::Unusable(why) => notes.push(Note::Ignored(why)),
    }
    let words = compile_uncached(file, defines)?;
    if writable {
        if let Err(why) = disk::store(dir, file, &key, &words) {
            notes.push(Note::WriteFailed(why));
        }
    }
    Ok((words, ShaderSource::Compiled))
}

/// How shaders are compiled: used by [`compile_uncached`] and written into
/// every disk cache key ([`cache_key`]), so that changing one changes both.
const TARGET_ENV: shaderc::TargetEnv = shaderc::TargetEnv::Vulkan;
const TARGET_ENV_VERSION: shaderc::EnvVersion = shaderc::EnvVersion::Vulkan1_3;
const OPTIMIZATION: shaderc::OptimizationLevel = shaderc::OptimizationLevel::Performance;
const ENTRY_POINT: &str = "main";
/// The shader whose floating-point operations all get NoContraction
/// ([`contraction`]): the lighting pass, whose error bounds assume it.
const LIGHTING_PASS: &str = "shade.comp";
/// The lighting pass's measurement floors (feature `bench-floors`).
const FLOOR_PASS: &str = "floor.comp";

/// The optimization level of `file`. The lighting pass is not optimized by
/// SPIRV-Tools: its optimizer fuses `a * b + c` into `Fma` (seen in its
/// output for the attenuation polynomial, the log series and the cone's
/// cross product) before [`contraction`] could forbid it. The driver's
/// compiler optimizes the decorated module instead (1.5-3.6% slower on
/// lavapipe: docs/experiments/precision.md).
///
/// The measurement floors (`floor.comp`) are compiled as the lighting pass
/// they bound.
fn optimization(file: &str) -> shaderc::OptimizationLevel {
    if file == LIGHTING_PASS || file == FLOOR_PASS {
        shaderc::OptimizationLevel::Zero
    } else {
        OPTIMIZATION
    }
}

/// The shaderc, glslang and SPIRV-Tools libraries linked in, as the build
/// found them (names, sizes, modification times; see build.rs).
const COMPILER_LIBRARIES: &str = env!("DEFERLIGHT_SHADERC_ID");

/// The full disk cache key of `file` compiled with `defines`: everything
/// that decides the SPIR-V.
pub fn cache_key(file: &str, defines: &[(String, String)]) -> String {
    use std::fmt::Write as _;
    let mut key = String::new();
    let (spv_version, spv_revision) = shaderc::get_spirv_version();
    let _ = writeln!(
        key,
        "deferlight SPIR-V cache key, format {}",
        disk::FORMAT_VERSION
    );
    let _ = writeln!(key, "deferlight {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(key, "compiler libraries: {COMPILER_LIBRARIES}");
    let _ = writeln!(
        key,
        "shaderc SPIR-V version {spv_version:#x} revision {spv_revision}"
    );
    let _ = writeln!(
        key,
        "options: target {TARGET_ENV:?} {TARGET_ENV_VERSION:?} ({}), optimization {OPTIMIZATION:?}, entry point {ENTRY_POINT}",
        TARGET_ENV_VERSION as u32
    );
    let _ = writeln!(
        key,
        "{LIGHTING_PASS}: optimization {:?}, then NoContraction on every float operation",
        optimization(LIGHTING_PASS)
    );
    let _ = writeln!(key, "file: {file}");
    for (name, value) in shader_macros() {
        let _ = writeln!(key, "macro {name:?}={value:?}");
    }
    for (name, value) in defines {
        let _ = writeln!(key, "define {name:?}={value:?}");
    }
    for (name, text) in SOURCES {
        let _ = writeln!(key, "source {name}, {} bytes:", text.len());
        key.push_str(text);
        key.push('\n');
    }
    key
}

fn compile_uncached(file: &str, defines: &[(String, String)]) -> Result<Vec<u32>> {
    let words = compile_glsl(file, defines)?;
    Ok(if file == LIGHTING_PASS || file == FLOOR_PASS {
        contraction::decorate(words)
    } else {
        words
    })
}

/// shaderc's SPIR-V of `file` with `defines`, before [`contraction`].
fn compile_glsl(file: &str, defines: &[(String, String)]) -> Result<Vec<u32>> {
    let fail = |log: String| Error::ShaderCompile {
        file: file.to_string(),
        log,
    };
    // The crate compiles only the shaders it embeds (SOURCES).
    // `compile` is public: a name the caller got wrong is an error, not a panic.
    let text = source(file).ok_or_else(|| {
        Error::invalid(
            "file",
            format!("glsl/{file} is not one of the crate's shaders"),
        )
    })?;
    let kind = match file.rsplit('.').next() {
        Some("vert") => shaderc::ShaderKind::Vertex,
        Some("frag") => shaderc::ShaderKind::Fragment,
        Some("comp") => shaderc::ShaderKind::Compute,
        _ => {
            return Err(Error::invalid(
                "file",
                format!("glsl/{file} is not a shader stage (.vert, .frag, .comp)"),
            ))
        }
    };
    let compiler = shaderc::Compiler::new().map_err(|e| fail(e.to_string()))?;
    let mut options = shaderc::CompileOptions::new().map_err(|e| fail(e.to_string()))?;
    options.set_target_env(TARGET_ENV, TARGET_ENV_VERSION as u32);
    options.set_optimization_level(optimization(file));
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
        .compile_into_spirv(text, kind, file, ENTRY_POINT, Some(&options))
        .map_err(|e| fail(e.to_string()))?;
    Ok(artifact.as_binary().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lighting pass's variants: general, specialized for every feature,
    /// many-light brute force and tiled, each shaped for a GPU and for a CPU
    /// device (whose shape lavapipe runs).
    fn lighting_variants() -> Vec<Vec<(String, String)>> {
        use crate::lighting::Culling;
        use crate::renderer::features::{
            DeviceClass, Features, GBufferLayout, GBufferRead, OutputDesc, Permutation, Variant,
        };
        let mut v: Vec<Features> = vec![Features::general()];
        for name in [
            "warn_cone_flaps.json",
            "fog_linear.json",
            "separate_specular.json",
        ] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/tests")
                .join(name);
            let scene = crate::scene::load(&path).expect("test scene loads");
            v.push(Features::of(&scene));
        }
        for culling in [Culling::Brute, Culling::Tiled] {
            v.push(
                Features::new(
                    Permutation::general().with_many(culling, 5000),
                    GBufferLayout::new(
                        &Permutation::general(),
                        Variant::default(),
                        0,
                        GBufferRead::Sampled,
                    )
                    .expect("the exact layout"),
                    OutputDesc::default(),
                )
                .expect("features"),
            );
        }
        v.iter()
            .flat_map(|f| {
                [DeviceClass::Gpu, DeviceClass::Cpu]
                    .map(|class| f.clone().with_device_class(class).defines())
            })
            .collect()
    }

    /// Every floating-point operation of the lighting pass carries
    /// NoContraction (the precision model assumes it), and shaderc alone
    /// leaves most of them without it, so this check can fail.
    #[test]
    fn every_float_operation_of_the_lighting_pass_is_no_contraction() {
        for defines in lighting_variants() {
            let raw = compile_glsl(LIGHTING_PASS, &defines).expect("compiles");
            let (ops, decorated) = contraction::float_results(&raw);
            let bare = ops.iter().filter(|id| !decorated.contains(id)).count();
            assert!(
                bare > 50,
                "shaderc decorated {} of {} operations itself",
                ops.len() - bare,
                ops.len()
            );
            let words = ShaderCache::new()
                .compile(LIGHTING_PASS, &defines)
                .expect("compiles");
            let (ops, decorated) = contraction::float_results(&words);
            let missing: Vec<_> = ops.iter().filter(|id| !decorated.contains(id)).collect();
            assert!(
                missing.is_empty(),
                "{} of {} float operations lack NoContraction: ids {missing:?}",
                missing.len(),
                ops.len()
            );
            assert_eq!(
                words.len(),
                raw.len() + 3 * bare,
                "only the decorations were added"
            );
            let compound = contraction::compound_instructions(&words);
            assert!(
                compound.is_empty(),
                "the lighting pass uses {compound:?}, which carry no NoContraction"
            );
        }
    }

    /// A fresh folder under the system's temporary folder (removed by the test).
    fn temp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("deferlight-spirv-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn defines(lights: u32) -> Vec<(String, String)> {
        vec![
            ("SPECIALIZED".to_string(), "1".to_string()),
            ("SPEC_LIGHT_COUNT".to_string(), lights.to_string()),
        ]
    }

    fn entries(dir: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        v.sort();
        v
    }

    #[test]
    fn a_disk_hit_returns_the_words_of_a_fresh_compile() {
        let dir = temp_dir("hit");
        let d = defines(2);
        let fresh = compile_uncached("gbuffer.vert", &d).unwrap();
        let mut notes = Vec::new();
        let (first, src) = through_disk("gbuffer.vert", &d, Some(&dir), true, &mut notes).unwrap();
        assert_eq!(src, ShaderSource::Compiled);
        assert_eq!(first, fresh);
        let (again, src) = through_disk("gbuffer.vert", &d, Some(&dir), true, &mut notes).unwrap();
        assert_eq!(src, ShaderSource::Disk);
        assert_eq!(again, fresh);
        assert!(notes.is_empty(), "{notes:?}");
        // One entry, no temporary files left behind.
        let files = entries(&dir);
        assert_eq!(files.len(), 1, "{files:?}");
        assert_eq!(
            files[0],
            disk::entry_path(&dir, "gbuffer.vert", &cache_key("gbuffer.vert", &d))
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn other_defines_or_another_shader_miss() {
        let dir = temp_dir("miss");
        let mut notes = Vec::new();
        let (a, _) =
            through_disk("gbuffer.vert", &defines(1), Some(&dir), true, &mut notes).unwrap();
        let (b, src) =
            through_disk("gbuffer.vert", &defines(3), Some(&dir), true, &mut notes).unwrap();
        assert_eq!(src, ShaderSource::Compiled, "other defines must miss");
        assert_eq!(b, compile_uncached("gbuffer.vert", &defines(3)).unwrap());
        let (_, src) =
            through_disk("gbuffer.frag", &defines(1), Some(&dir), true, &mut notes).unwrap();
        assert_eq!(src, ShaderSource::Compiled, "another shader must miss");
        assert_eq!(entries(&dir).len(), 3);
        assert!(notes.is_empty(), "{notes:?}");
        // The key holds every input.
        let k = cache_key("gbuffer.vert", &defines(1));
        assert_ne!(k, cache_key("gbuffer.vert", &defines(3)));
        for (name, text) in SOURCES {
            assert!(k.contains(text), "the key lacks the text of {name}");
        }
        assert!(
            k.contains(COMPILER_LIBRARIES) && k.contains("Vulkan1_3") && k.contains("Performance")
        );
        let (again, src) =
            through_disk("gbuffer.vert", &defines(1), Some(&dir), true, &mut notes).unwrap();
        assert_eq!((again, src), (a, ShaderSource::Disk));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_corrupt_truncated_or_foreign_entry_is_recompiled_with_a_warning() {
        let dir = temp_dir("corrupt");
        let d = defines(1);
        let key = cache_key("gbuffer.vert", &d);
        let path = disk::entry_path(&dir, "gbuffer.vert", &key);
        let fresh = compile_uncached("gbuffer.vert", &d).unwrap();
        let good = disk::encode(&key, &fresh);
        let mut flipped = good.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        let mut not_spirv = fresh.clone();
        not_spirv[0] = 0xdead_beef;
        let damage: Vec<(&str, Vec<u8>)> = vec![
            ("empty", Vec::new()),
            ("truncated", good[..good.len() / 2].to_vec()),
            ("a flipped bit", flipped),
            (
                "garbage",
                b"not a cache file at all, just some bytes".to_vec(),
            ),
            (
                "another variant's entry",
                disk::encode(&cache_key("gbuffer.vert", &defines(2)), &fresh),
            ),
            ("words that are not SPIR-V", disk::encode(&key, &not_spirv)),
        ];
        for (what, bytes) in damage {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &bytes).unwrap();
            let mut notes = Vec::new();
            let (words, src) =
                through_disk("gbuffer.vert", &d, Some(&dir), true, &mut notes).unwrap();
            assert_eq!(src, ShaderSource::Compiled, "{what}");
            assert_eq!(words, fresh, "{what}");
            assert_eq!(notes.len(), 1, "{what}: {notes:?}");
            let m = format!("{:?}", notes[0]);
            assert!(
                m.contains("Ignored") && m.contains(&path.display().to_string()),
                "{what}: {m}"
            );
            // The entry was rewritten: the next look-up hits.
            let mut notes = Vec::new();
            let (words, src) =
                through_disk("gbuffer.vert", &d, Some(&dir), true, &mut notes).unwrap();
            assert_eq!((src, notes.len()), (ShaderSource::Disk, 0), "{what}");
            assert_eq!(words, fresh, "{what}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_that_cannot_be_created_is_a_warning_not_an_error() {
        let base = temp_dir("unwritable");
        std::fs::create_dir_all(&base).unwrap();
        let blocker = base.join("a-file");
        std::fs::write(&blocker, b"x").unwrap();
        // A folder inside a regular file can be neither read nor created.
        let dir = blocker.join("spirv");
        let mut notes = Vec::new();
        let (words, src) =
            through_disk("gbuffer.vert", &defines(1), Some(&dir), true, &mut notes).unwrap();
        assert_eq!(src, ShaderSource::Compiled);
        assert_eq!(
            words,
            compile_uncached("gbuffer.vert", &defines(1)).unwrap()
        );
        assert_eq!(notes.len(), 1, "{notes:?}");
        let m = format!("{:?}", notes[0]);
        assert!(m.contains("WriteFailed") && m.contains("a-file"), "{m}");
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn compile_errors_stay_errors_and_write_nothing() {
        let dir = temp_dir("errors");
        let mut notes = Vec::new();
        assert!(through_disk("nope.comp", &[], Some(&dir), true, &mut notes).is_err());
        assert!(notes.is_empty(), "{notes:?}");
        assert!(entries(&dir).is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
