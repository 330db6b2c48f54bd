//! `make-assets`: writes the scenes under `assets/` (the default scene and the
//! small test scenes) and the glTF files, buffers and PNGs they use.
//! Deterministic: a rerun rewrites byte-identical files.
//!
//! Usage: `cargo run -p deferlight-cli --bin make-assets [-- --out assets]`

#[path = "make_assets/bench_scenes.rs"]
mod bench_scenes;
#[path = "make_assets/default_scene.rs"]
mod default_scene;
#[path = "make_assets/feature_gltf.rs"]
mod feature_gltf;
#[path = "make_assets/figures.rs"]
mod figures;
#[path = "make_assets/gltf.rs"]
mod gltf;
#[path = "make_assets/json.rs"]
mod json;
#[path = "make_assets/many_scenes.rs"]
mod many_scenes;
#[path = "make_assets/mesh.rs"]
mod mesh;
#[path = "make_assets/scene.rs"]
mod scene;
#[path = "make_assets/test_gltf.rs"]
mod test_gltf;
#[path = "make_assets/test_scenes.rs"]
mod test_scenes;
#[path = "make_assets/textures.rs"]
mod textures;

use anyhow::Result;
use clap::Parser;
use std::path::PathBuf;

/// Regenerates the scenes and glTF files under `assets/`.
#[derive(Parser)]
struct Args {
    /// Output folder (its `tests/` subfolder gets the test scenes).
    #[arg(long, default_value = "assets")]
    out: PathBuf,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let tests = args.out.join("tests");
    std::fs::create_dir_all(&tests)?;
    default_scene::write(&args.out)?;
    test_gltf::write(&tests)?;
    test_scenes::write(&tests)?;
    feature_gltf::write(&tests.join("gltf_features"))?;
    let bench = args.out.join("bench");
    std::fs::create_dir_all(&bench)?;
    bench_scenes::write(&bench)?;
    many_scenes::write(&args.out)?;
    let figures = args.out.join("figures");
    std::fs::create_dir_all(&figures)?;
    figures::write(&figures)?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
