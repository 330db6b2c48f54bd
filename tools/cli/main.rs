//! `deferlight`: render a scene file headlessly with the deferred pipeline,
//! and run the measurement lab (stability catalogue, benchmarks, report).
//! One file per subcommand: [`render`], [`stability`], [`bench`](mod@bench), [`report`];
//! [`common`] holds what they share.
//!
//! ```text
//! deferlight render [SCENE.json | MODEL.gltf] [-o out.png|out.exr] ...
//! deferlight compare IMAGE REFERENCE [--tolerance X] [--diff D.png]
//! deferlight stability | bench | report | shader-stats ...
//! ```
// The argument structs' doc comments are clap's --help text, written for a
// terminal (`<output>.gbuffer.<attachment>.exr`), not as rustdoc HTML.
#![allow(rustdoc::invalid_html_tags)]

mod bench;
mod common;
mod compare;
mod out;
mod render;
mod report;
mod shader_stats;
mod stability;
mod timings;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "deferlight",
    version,
    about = "Headless deferred renderer with OpenGL fixed-function lighting on Vulkan"
)]
struct Cli {
    /// Neither read nor write the SPIR-V disk cache (by default in
    /// $DEFERLIGHT_SHADER_CACHE, else $XDG_CACHE_HOME/deferlight/spirv, else
    /// ~/.cache/deferlight/spirv): compile every shader with shaderc.
    #[arg(long, global = true)]
    no_shader_cache: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (default: the shipped default scene) to PNG or EXR.
    Render(render::RenderArgs),
    /// Compare two images (EXR or PNG) channel by channel: max abs, RMS,
    /// PSNR and the worst pixel; exits 1 beyond the tolerance.
    Compare(compare::CompareArgs),
    /// Run the numerical-stability catalogue against the float64 reference;
    /// exits non-zero if any case misses its bound or produces a non-finite pixel.
    Stability(stability::StabilityArgs),
    /// Benchmark the lighting pass, general against specialized pipeline.
    Bench(bench::BenchArgs),
    /// Error against run time of every G-buffer and shader-math variant (and
    /// CPU peers), as a Markdown table, a CSV and a plot per scene.
    Report(report::ReportArgs),
    /// What GPU compilers make of every pipeline the renderer builds for a
    /// scene (registers, spills, waves, instructions, ACO's estimates), on
    /// RADV's compile-only null device per AMD family, no GPU needed; or on
    /// a real device that reports pipeline statistics (--device).
    ShaderStats(shader_stats::ShaderStatsArgs),
}

fn main() {
    // SAFETY: the program has one thread here and has not loaded Vulkan.
    unsafe { deferlight::vk::lavapipe::use_cache_for_width() };
    let cli = Cli::parse();
    if !cli.no_shader_cache {
        common::shader_cache().set_disk_cache(common::shader_cache_dir());
    }
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Stability(args) => stability::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Report(args) => report::run(args),
        Command::ShaderStats(args) => shader_stats::run(args),
    };
    common::print_shader_cache_warnings();
    match result {
        Ok(()) => out::finish(None),
        Err(e) => {
            let message = describe(&e);
            eprintln!("deferlight: error: {message}");
            out::finish(Some(&message));
            std::process::exit(1);
        }
    }
}

/// The error and its causes on one line, each said once: the library's
/// errors already end with their cause's text (`path: No such file ...`),
/// which `{:#}` would repeat.
fn describe(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}
