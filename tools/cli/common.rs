//! What the subcommands share: the Vulkan context from the command line, scene
//! names, the shipped benchmark scenes, the culling-mode argument and the
//! check of a run count.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use deferlight::lighting::Culling;
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::vk::{Context, ContextOptions, Validation};

/// A context from the environment, with `--device` taking precedence.
pub fn context(device: &Option<String>, validation: bool) -> Result<Context> {
    let mut options = ContextOptions::from_env();
    if device.is_some() {
        options.device_name = device.clone();
    }
    if validation {
        options.validation = Validation::Required;
    }
    Ok(Context::new(&options)?)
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
