//! What the subcommands share: the Vulkan context from the command line, scene
//! names, the shipped benchmark scenes, the culling-mode argument and the
//! check of a run count.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use deferlight::lighting::Culling;
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::vk::{Context, ContextOptions, Validation};

/// The program's one SPIR-V cache, which every context it creates shares
/// (`--no-shader-cache` leaves its disk cache off).
pub fn shader_cache() -> &'static std::sync::Arc<deferlight::renderer::shaders::ShaderCache> {
    static CACHE: std::sync::OnceLock<std::sync::Arc<deferlight::renderer::shaders::ShaderCache>> =
        std::sync::OnceLock::new();
    CACHE.get_or_init(Default::default)
}

/// A context from the environment, with `--device` taking precedence.
pub fn context(device: &Option<String>, validation: bool) -> Result<Context> {
    let mut options = ContextOptions::from_env();
    if device.is_some() {
        options.device_name = device.clone();
    }
    if validation {
        options.validation = Validation::Required;
    }
    let mut ctx = Context::new(&options)?;
    ctx.set_shader_cache(shader_cache().clone());
    Ok(ctx)
}

/// Where the SPIR-V disk cache lives: `$DEFERLIGHT_SHADER_CACHE` if set,
/// else `$XDG_CACHE_HOME/deferlight/spirv` (an absolute `XDG_CACHE_HOME`, as
/// the XDG base directory specification requires), else
/// `$HOME/.cache/deferlight/spirv`; `None` (no cache) without any of them.
/// Empty variables count as unset.
pub fn shader_cache_dir() -> Option<PathBuf> {
    shader_cache_dir_from(|name| std::env::var_os(name))
}

/// [`shader_cache_dir`] with the environment read through `env`.
fn shader_cache_dir_from(env: impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<PathBuf> {
    let var = |name: &str| env(name).filter(|v| !v.is_empty());
    if let Some(dir) = var(ENV_SHADER_CACHE) {
        return Some(PathBuf::from(dir));
    }
    if let Some(xdg) = var("XDG_CACHE_HOME").map(PathBuf::from) {
        if xdg.is_absolute() {
            return Some(xdg.join("deferlight/spirv"));
        }
    }
    var("HOME").map(|home| PathBuf::from(home).join(".cache/deferlight/spirv"))
}

/// The variable naming the SPIR-V disk cache's folder.
pub const ENV_SHADER_CACHE: &str = "DEFERLIGHT_SHADER_CACHE";

/// Prints what the scene's files hold that is not applied, to stderr.
/// Whether `path` names a bare glTF model (`.gltf` or `.glb`, any case)
/// rather than a scene file.
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

pub fn print_scene_warnings(scene: &deferlight::scene::Scene) {
    for w in &scene.warnings {
        eprintln!("deferlight: warning: {w}");
    }
}

/// Prints the shader cache's warnings (files ignored, folders that could not
/// be written) to stderr, once each.
pub fn print_shader_cache_warnings() {
    for w in shader_cache().take_warnings() {
        eprintln!("deferlight: warning: {w}");
    }
}

/// A scene's name in tables and plot file names: its file stem.
pub fn scene_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The `.json` files of a folder, sorted.
pub fn json_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    Ok(v)
}

/// The source tree's `assets/` folder, where the shipped benchmark scenes
/// are (an installed binary may outlive it: see [`bench_scenes`]).
pub fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// A shipped scene file or folder of the source tree's `assets/` (`rel`),
/// or a clear error when an installed binary no longer has the tree.
pub fn shipped(rel: &str) -> Result<PathBuf> {
    let p = assets_dir().join(rel);
    if !p.exists() {
        bail!(
            "the shipped scenes are not at {} (the source tree's assets/{rel}, absent from an \
             installed binary): pass the scene files to measure",
            p.display()
        );
    }
    Ok(p)
}

/// The GL-mode scenes of the source tree's `assets/bench`, loaded with
/// `overrides`, sorted by file name: what `bench` and `report` run without
/// scene arguments. Many-light scenes are left out (they have a benchmark of
/// their own: `deferlight bench assets/bench/many_lights.json`).
pub fn bench_scenes(overrides: &LoadOverrides) -> Result<Vec<(PathBuf, Scene)>> {
    let mut out = Vec::new();
    for path in json_files(&shipped("bench")?)? {
        let scene = scene::load_with(&path, overrides)?;
        if scene.many_lights.is_none() {
            out.push((path, scene));
        }
    }
    Ok(out)
}

/// `--runs`: any count of at least 1; below `meaningful` a warning says that
/// its median is not one to publish.
pub fn check_runs(runs: usize, meaningful: usize, what: &str) -> Result<()> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    if runs < meaningful {
        eprintln!(
            "deferlight: warning: {runs} timed run(s) per {what}; a median to publish needs at least {meaningful}"
        );
    }
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
pub enum CullingArg {
    Tiled,
    Brute,
}

impl From<CullingArg> for Culling {
    fn from(c: CullingArg) -> Self {
        match c {
            CullingArg::Tiled => Culling::Tiled,
            CullingArg::Brute => Culling::Brute,
        }
    }
}

/// Refuses, before any work, each output path given (flag and path) whose
/// folder does not exist.
pub fn check_output_folders(outputs: &[(&str, Option<&PathBuf>)]) -> Result<()> {
    for (flag, path) in outputs {
        if let Some(p) = path {
            check_output_folder(flag, p)?;
        }
    }
    Ok(())
}

/// Refuses an output `path` (given with `flag`) whose folder does not exist,
/// before any work is done.
fn check_output_folder(flag: &str, path: &Path) -> Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        bail!(
            "{flag} {}: the folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    Ok(())
}

/// Writes `contents` into `path` whole or not at all
/// ([`deferlight_lab::files::write`]), the error naming the path, and says
/// so once ([`crate::out::wrote`]).
pub fn write_output(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    deferlight_lab::files::write(path, contents)
        .with_context(|| format!("writing {}", path.display()))?;
    crate::out::wrote(path);
    Ok(())
}

/// `n` and the noun in its number: "1 light", "2 lights".
pub fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `--float-controls`: the float controls the lighting pass declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ControlsArg {
    /// Every float control the device supports (RoundingModeRTE,
    /// SignedZeroInfNanPreserve).
    Device,
    /// None: the rules of a device without them.
    None,
}

impl ControlsArg {
    /// The float controls this asks for on `ctx`'s device.
    pub fn resolve(
        self,
        ctx: &deferlight::vk::Context,
    ) -> deferlight::renderer::features::FloatControls {
        use deferlight::renderer::features::FloatControls;
        match self {
            ControlsArg::Device => FloatControls::of(ctx),
            ControlsArg::None => FloatControls::NONE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(vars: &[(&str, &str)]) -> Option<PathBuf> {
        shader_cache_dir_from(|name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| std::ffi::OsString::from(v))
        })
    }

    #[test]
    fn the_shader_cache_folder_follows_the_variables_in_order() {
        let all = [
            (ENV_SHADER_CACHE, "/c/dl"),
            ("XDG_CACHE_HOME", "/x"),
            ("HOME", "/h"),
        ];
        assert_eq!(dir(&all), Some(PathBuf::from("/c/dl")));
        assert_eq!(dir(&all[1..]), Some(PathBuf::from("/x/deferlight/spirv")));
        assert_eq!(
            dir(&all[2..]),
            Some(PathBuf::from("/h/.cache/deferlight/spirv"))
        );
        assert_eq!(dir(&[]), None);
        // Empty variables are unset; a relative XDG_CACHE_HOME is ignored.
        let empty = [
            (ENV_SHADER_CACHE, ""),
            ("XDG_CACHE_HOME", ""),
            ("HOME", "/h"),
        ];
        assert_eq!(
            dir(&empty),
            Some(PathBuf::from("/h/.cache/deferlight/spirv"))
        );
        let relative = [("XDG_CACHE_HOME", "rel"), ("HOME", "/h")];
        assert_eq!(
            dir(&relative),
            Some(PathBuf::from("/h/.cache/deferlight/spirv"))
        );
    }
}
