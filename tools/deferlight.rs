//! `deferlight`: render a scene file headlessly with the deferred pipeline.
//!
//! ```text
//! deferlight render [SCENE.json] [-o out.png|out.exr] [--width W] [--height H]
//!                   [--device NAME] [--validation] [--dump-gbuffer] [--check]
//! ```
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use clap::{Parser, Subcommand};
use deferlight::lighting::Culling;
use deferlight::renderer::{check, output, PipelineKind, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides};
use deferlight::variant::{
    by_name, Variant, MATERIAL_NAMES, MATH_NAMES, NORMAL_NAMES, POSITION_NAMES,
};
use deferlight::vk::{Context, ContextOptions, Validation};

#[derive(Parser)]
#[command(
    name = "deferlight",
    version,
    about = "Headless deferred renderer with OpenGL fixed-function lighting on Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (default: the shipped default scene) to PNG or EXR.
    Render(RenderArgs),
    /// Run the numerical-stability catalogue against the float64 reference;
    /// exits non-zero if any case misses its bound or produces a non-finite pixel.
    Stability(StabilityArgs),
    /// Benchmark the lighting pass, general against specialized pipeline.
    Bench(BenchArgs),
    /// Error against run time of every G-buffer and shader-math variant (and
    /// CPU peers), as a Markdown table, a CSV and a plot per scene.
    Report(ReportArgs),
}

#[derive(clap::Args)]
struct ReportArgs {
    /// Scene files (default: assets/default.json and assets/bench/*.json).
    scenes: Vec<PathBuf>,
    /// Width (default 1920).
    #[arg(long, default_value_t = 1920)]
    width: u32,
    /// Height (default 1080).
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Timed runs per variant (at least 20 for the published tables).
    #[arg(long, default_value_t = 20)]
    runs: usize,
    /// Untimed runs first.
    #[arg(long, default_value_t = 2)]
    warmup: usize,
    /// Output folder for report.md, report.csv and <scene>.png.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    device: Option<String>,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Scene files (default: the GL-mode scenes of assets/bench). A
    /// many-light scene (with "many_lights", e.g. assets/bench/many_lights.json)
    /// runs the light-count sweep instead: its first N lights for each
    /// --lights count, brute force and tiled, at 640x360 and 1280x720.
    scenes: Vec<PathBuf>,
    /// Timed runs per point (default 25 for the specialization benchmark, 10
    /// for the light-count sweep).
    #[arg(long)]
    runs: Option<usize>,
    /// Untimed runs first (lavapipe compiles shaders at the first dispatch).
    #[arg(long, default_value_t = 3)]
    warmup: usize,
    /// Light-count sweep: the light counts.
    #[arg(long, value_delimiter = ',', default_values_t = [8, 64, 256, 1024, 4096, 16384, 65536])]
    lights: Vec<usize>,
    /// Light-count sweep: the culling modes.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [CullingArg::Brute, CullingArg::Tiled])]
    mode: Vec<CullingArg>,
    /// Light-count sweep: brute force stops at the first count whose frame
    /// takes longer than this many seconds.
    #[arg(long, default_value_t = 20.0)]
    brute_limit_s: f64,
    /// Light-count sweep: scale every cut-off radius by sqrt(first count / N)
    /// so that the lights per tile stay about constant while N grows.
    #[arg(long)]
    constant_tile_load: bool,
    /// Light-count sweep: write the plot (time against lights, log-log) as PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Override the scenes' width.
    #[arg(long)]
    width: Option<u32>,
    /// Override the scenes' height.
    #[arg(long)]
    height: Option<u32>,
    /// Also write the table as Markdown.
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Also write the table as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    device: Option<String>,
}

#[derive(clap::Args)]
struct StabilityArgs {
    /// Also write the table as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also write the table as Markdown.
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    device: Option<String>,
    /// Run only the cases whose name contains this.
    #[arg(long)]
    only: Option<String>,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (JSON), or a bare .gltf/.glb (default camera and lights);
    /// without it, assets/default.json.
    scene: Option<PathBuf>,
    /// Output image: .png (8-bit) or .exr (32-bit float).
    #[arg(short, long, default_value = "deferlight.png")]
    output: PathBuf,
    /// Output width in pixels (overrides the scene's resolution).
    #[arg(long)]
    width: Option<u32>,
    /// Output height in pixels (overrides the scene's resolution).
    #[arg(long)]
    height: Option<u32>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    device: Option<String>,
    /// Enable the Khronos validation layer (fails if it is not installed).
    #[arg(long)]
    validation: bool,
    /// Also write the G-buffer as <output>.gbuffer.<attachment>.exr.
    #[arg(long)]
    dump_gbuffer: bool,
    /// Compare the frame with the float64 CPU reference and print the error.
    #[arg(long)]
    check: bool,
    /// `specialized` (default): only what the scene uses, compiled in, and the
    /// G-buffer layout that follows; `general`: every feature, decided at run time.
    #[arg(long, value_enum, default_value_t = Pipeline::Specialized)]
    pipeline: Pipeline,
    /// Many-light mode: `tiled` culling or `brute` force (overrides the
    /// scene's `many_lights.culling`).
    #[arg(long, value_enum)]
    culling: Option<CullingArg>,
    /// Many-light mode: the cut-off threshold ε (overrides
    /// `many_lights.epsilon`; 0: no cut-off).
    #[arg(long)]
    epsilon: Option<f64>,
    /// Draw text labels at world positions onto the PNG (a labels file:
    /// {"labels": [{"at": [x, y, z], "text": "..."}]}), e.g. the parameters
    /// under the spheres of assets/figures/*.json.
    #[arg(long)]
    labels: Option<PathBuf>,
    /// Write a Chrome trace-event file of the passes (chrome://tracing, Perfetto).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Render this many frames (the trace holds them all; the printed pass
    /// times are the last frame's).
    #[arg(long, default_value_t = 1)]
    frames: usize,
    /// Print the feature set, what was left out and why, and the G-buffer layout.
    #[arg(long)]
    explain: bool,
    /// G-buffer position encoding (overrides the scene file's `gbuffer.position`).
    #[arg(long, value_parser = ["f32", "f16", "depth"])]
    position: Option<String>,
    /// G-buffer normal encoding (overrides `gbuffer.normal`).
    #[arg(long, value_parser = ["f32", "f16", "oct16", "oct8"])]
    normal: Option<String>,
    /// G-buffer material encoding (overrides `gbuffer.material`).
    #[arg(long, value_parser = ["auto", "f32", "unorm8", "table"])]
    material: Option<String>,
    /// How powers are evaluated (overrides `shader_math`).
    #[arg(long, value_parser = ["exact", "exp2", "schlick"])]
    math: Option<String>,
}

/// The scene's variant with the command line's overrides (clap has checked
/// the names against the same tables).
fn variant_of(args: &RenderArgs, mut v: Variant) -> Variant {
    if let Some(p) = args
        .position
        .as_deref()
        .and_then(|n| by_name(&POSITION_NAMES, n))
    {
        v.position = p;
    }
    if let Some(n) = args
        .normal
        .as_deref()
        .and_then(|n| by_name(&NORMAL_NAMES, n))
    {
        v.normal = n;
    }
    if let Some(m) = args
        .material
        .as_deref()
        .and_then(|n| by_name(&MATERIAL_NAMES, n))
    {
        v.material = m;
    }
    if let Some(m) = args.math.as_deref().and_then(|n| by_name(&MATH_NAMES, n)) {
        v.math = m;
    }
    v
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Pipeline {
    General,
    Specialized,
}

impl From<Pipeline> for PipelineKind {
    fn from(p: Pipeline) -> Self {
        match p {
            Pipeline::General => PipelineKind::General,
            Pipeline::Specialized => PipelineKind::Specialized,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
enum CullingArg {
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

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Stability(args) => stability(args),
        Command::Bench(args) => bench(args),
        Command::Report(args) => report(args),
    };
    if let Err(e) = result {
        eprintln!("deferlight: error: {e:#}");
        std::process::exit(1);
    }
}

fn stability(args: StabilityArgs) -> Result<()> {
    let ctx = context(&args.device, false)?;
    println!("device: {}", ctx.device_name());
    let mut results = Vec::new();
    for case in deferlight::stability::catalogue() {
        if args.only.as_deref().is_some_and(|o| !case.name.contains(o)) {
            continue;
        }
        let r = deferlight::stability::run_case(&ctx, &case)?;
        println!(
            "{:22} max abs {:9.2e}  float ulps {:>10}  8-bit {:>3}  non-finite {}  bound {:.0e}  {}",
            r.name,
            r.max_abs,
            r.max_float_ulps,
            r.max_u8_diff,
            r.non_finite,
            r.bound,
            if r.passed() { "pass" } else { "FAIL" }
        );
        if let (false, Some((at, gpu, want))) = (r.passed(), r.worst) {
            println!("    worst at point {at}: gpu {gpu:?}, reference {want:?}");
        }
        results.push(r);
    }
    if let Some(p) = &args.csv {
        std::fs::write(p, deferlight::stability::csv(&results))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.markdown {
        std::fs::write(p, deferlight::stability::markdown(&results))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.passed())
        .map(|r| r.name.as_str())
        .collect();
    if !failed.is_empty() {
        bail!(
            "{} case(s) missed their bound: {}",
            failed.len(),
            failed.join(", ")
        );
    }
    println!(
        "all {} cases within their bounds, no non-finite pixel",
        results.len()
    );
    Ok(())
}

fn bench(args: BenchArgs) -> Result<()> {
    let overrides = LoadOverrides {
        width: args.width,
        height: args.height,
    };
    let explicit = !args.scenes.is_empty();
    let scenes = if explicit {
        args.scenes.clone()
    } else {
        json_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/bench"))?
    };
    let mut loaded = Vec::new();
    for path in &scenes {
        let scene = scene::load_with(path, &overrides)?;
        if scene.many_lights.is_some() {
            if explicit {
                return light_sweep(&args, path, scene);
            }
            continue; // the default run is the specialization benchmark
        }
        loaded.push((path, scene));
    }
    let runs = args.runs.unwrap_or(25);
    if runs < 20 {
        bail!("--runs must be at least 20 for a meaningful median");
    }
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    let mut rows = Vec::new();
    for (path, scene) in loaded {
        let name = scene_name(path);
        let r = deferlight::bench::run_scene(&ctx, &name, &scene, args.warmup, runs)?;
        println!(
            "{name:24} {}x{}  G-buffer {} -> {} B/px  lighting pass {:.2} -> {:.2} ms  ({:.2}x)",
            r.resolution[0],
            r.resolution[1],
            r.bytes_per_pixel.0,
            r.bytes_per_pixel.1,
            r.shade.0.median,
            r.shade.1.median,
            r.shade_speedup()
        );
        rows.push(r);
    }
    if let Some(p) = &args.markdown {
        std::fs::write(p, deferlight::bench::markdown(&rows, &device))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.csv {
        std::fs::write(p, deferlight::bench::csv(&rows))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// `deferlight bench MANY_LIGHT_SCENE`: the light-count sweep.
fn light_sweep(args: &BenchArgs, path: &Path, scene: scene::Scene) -> Result<()> {
    use deferlight::sweep;
    let runs = args.runs.unwrap_or(10);
    if runs < 10 {
        bail!("--runs must be at least 10 for the light-count sweep");
    }
    let resolutions = match (args.width, args.height) {
        (None, None) => vec![[640, 360], [1280, 720]],
        _ => vec![scene.resolution],
    };
    let mut modes: Vec<Culling> = Vec::new();
    // Brute force first: each tiled frame is compared with it.
    for m in [CullingArg::Brute, CullingArg::Tiled] {
        if args.mode.contains(&m) {
            modes.push(m.into());
        }
    }
    let options = sweep::SweepOptions {
        counts: args.lights.clone(),
        modes,
        resolutions,
        runs,
        warmup: args.warmup,
        brute_limit_ms: args.brute_limit_s * 1e3,
        constant_tile_load: args.constant_tile_load,
    };
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    println!(
        "scene: {} ({} lights)",
        path.display(),
        scene.lighting.lights.len()
    );
    let steps = options.resolutions.len() * options.counts.len() * options.modes.len();
    let bar = deferlight::report::table::progress(steps as u64, "light-count sweep");
    let rows = sweep::run(&ctx, &scene, &options, |what| {
        bar.set_message(what.to_string());
        bar.inc(1);
    });
    bar.finish_and_clear();
    let rows = rows?;
    for r in &rows {
        println!(
            "{:5} {:>5}x{:<4} {:6} lights  cull {:>9} ms  shade {:9.2} ms  total {:9.2} ms{}{}",
            format!("{:?}", r.mode).to_lowercase(),
            r.width,
            r.height,
            r.lights,
            r.cull_ms.map_or("-".into(), |c| format!("{:.2}", c.median)),
            r.shade_ms.median,
            r.total_ms.median,
            r.max_abs_error_vs_brute
                .map_or(String::new(), |e| format!("  vs brute {e:.1e}")),
            if r.over_limit {
                "  (over the limit: brute force stops here)"
            } else {
                ""
            }
        );
    }
    let md = sweep::markdown(&rows, &device, options.brute_limit_ms);
    print!("{md}");
    if let Some(p) = &args.markdown {
        std::fs::write(p, &md).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.csv {
        std::fs::write(p, sweep::csv(&rows)).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.plot {
        let title = format!(
            "{}: many-light passes against light count{}",
            scene_name(path),
            if args.constant_tile_load {
                " (constant lights per tile)"
            } else {
                ""
            }
        );
        sweep::plot(p, &rows, &title)?;
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn report(args: ReportArgs) -> Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenes = if args.scenes.is_empty() {
        let mut v = vec![root.join("assets/default.json")];
        v.extend(json_files(&root.join("assets/bench"))?);
        v
    } else {
        args.scenes.clone()
    };
    if args.runs < 20 {
        eprintln!(
            "deferlight: note: {} runs per variant; the published tables use at least 20",
            args.runs
        );
    }
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    let variants = deferlight::report::run::default_variants();
    let bar =
        deferlight::report::table::progress((scenes.len() * (variants.len() + 2)) as u64, "report");
    let overrides = LoadOverrides {
        width: Some(args.width),
        height: Some(args.height),
    };
    let mut rows = Vec::new();
    for path in &scenes {
        let scene = scene::load_with(path, &overrides)?;
        let name = scene_name(path);
        let r = deferlight::report::run::run_scene(
            &ctx,
            &name,
            &scene,
            &variants,
            args.runs,
            args.warmup,
            |v| {
                bar.set_message(format!("{name}: {v}"));
                bar.inc(1);
            },
        )?;
        rows.extend(r);
    }
    bar.finish_and_clear();
    deferlight::report::run::write(&args.out, &rows, &device)?;
    for r in &rows {
        println!(
            "{:24} {:58} {:>4} B/px  shade {:9.2} ms  max abs {:.2e}  PSNR {:6.1} dB  8-bit differ {:6.3}%",
            r.scene, r.variant, r.gbuffer_bytes_per_pixel, r.shade_ms.median, r.error.max_abs, r.error.psnr_db, r.error.pct_8bit_differ
        );
    }
    println!(
        "wrote {}/report.md, report.csv and one plot per scene",
        args.out.display()
    );
    Ok(())
}

/// A context from the environment, with `--device` taking precedence.
fn context(device: &Option<String>, validation: bool) -> Result<Context> {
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
fn scene_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The `.json` files of a folder, sorted.
fn json_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    Ok(v)
}

fn default_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join("default.json")
}

fn render(args: RenderArgs) -> Result<()> {
    // Fail before any GPU work on an output name we cannot write.
    output::OutputFormat::from_path(&args.output)?;
    let path = args.scene.clone().unwrap_or_else(default_scene);
    let overrides = LoadOverrides {
        width: args.width,
        height: args.height,
    };
    let is_gltf = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    let scene = if is_gltf {
        let res = [
            args.width.unwrap_or(scene::DEFAULT_RESOLUTION[0]),
            args.height.unwrap_or(scene::DEFAULT_RESOLUTION[1]),
        ];
        scene::from_gltf(&path, res)?
    } else {
        scene::load_with(&path, &overrides)?
    };
    let mut scene = scene;
    if args.culling.is_some() || args.epsilon.is_some() {
        let Some(m) = scene.many_lights.as_mut() else {
            bail!(
                "--culling and --epsilon apply to many-light mode; {} has no \"many_lights\"",
                path.display()
            );
        };
        if let Some(c) = args.culling {
            m.culling = c.into();
        }
        if let Some(e) = args.epsilon {
            if !(0.0..1.0).contains(&e) {
                bail!("--epsilon {e} is outside [0, 1)");
            }
            m.epsilon = e;
        }
    }
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let labels = match &args.labels {
        Some(p) => {
            if output::OutputFormat::from_path(&args.output)? != output::OutputFormat::Png {
                bail!("--labels draws onto an 8-bit image: the output must be .png");
            }
            Some(deferlight::labels::load(p)?)
        }
        None => None,
    };
    let ctx = context(&args.device, args.validation)?;
    println!(
        "device: {}{}",
        ctx.device_name(),
        if ctx.validation_enabled() {
            " (validation on)"
        } else {
            ""
        }
    );
    let log = ctx.validation_log();
    let [w, h] = scene.resolution;
    println!(
        "scene: {} ({w}x{h}, {} meshes, {} lights)",
        path.display(),
        scene.meshes.len(),
        scene.lighting.lights.len()
    );
    {
        let variant = variant_of(&args, scene.variant);
        let mut renderer = Renderer::with_variant(&ctx, &scene, args.pipeline.into(), variant)?;
        if args.explain {
            print!("{}", renderer.features().explain());
        }
        let exact = renderer.features().exact_storage();
        if (args.dump_gbuffer || args.check) && !exact {
            bail!("--dump-gbuffer and --check read the G-buffer back, which needs the float32 encodings (not {})", variant.name());
        }
        let want_gbuffer = args.dump_gbuffer || args.check;
        let mut timings = Vec::new();
        for _ in 1..args.frames {
            timings.push(renderer.render_timed()?);
        }
        let frame = renderer.render(RenderOptions {
            read_gbuffer: want_gbuffer,
        })?;
        timings.push(frame.timings);
        let ms = |v: Option<f64>| {
            v.map(|v| format!("{v:.3} ms"))
                .unwrap_or_else(|| "n/a".into())
        };
        println!("gbuffer pass: {}", ms(frame.timings.gbuffer_ms));
        if frame.timings.cull_ms.is_some() {
            println!("culling pass: {}", ms(frame.timings.cull_ms));
        }
        println!("lighting pass: {}", ms(frame.timings.shade_ms));
        if let Some(m) = scene.many_lights {
            println!(
                "many-light mode: {:?} culling, cut-off epsilon {}",
                m.culling, m.epsilon
            );
        }
        if let Some(p) = &args.trace {
            let label = format!("deferlight {} on {}", path.display(), ctx.device_name());
            std::fs::write(p, deferlight::trace::chrome_trace(&label, &timings))
                .with_context(|| format!("writing {}", p.display()))?;
            println!("wrote {} ({} frames)", p.display(), timings.len());
        }
        println!(
            "frame (record, submit, wait, read back): {:.3} ms",
            frame.timings.frame_ms
        );
        match &labels {
            None => output::save(&args.output, frame.width, frame.height, &frame.pixels)
                .with_context(|| format!("writing {}", args.output.display()))?,
            Some(labels) => {
                let mut rgba: Vec<u8> = frame
                    .pixels
                    .iter()
                    .flat_map(|p| p.map(output::to_u8))
                    .collect();
                deferlight::labels::draw(&mut rgba, &scene, labels)?;
                image::RgbaImage::from_raw(frame.width, frame.height, rgba)
                    .context("image size")?
                    .save_with_format(&args.output, image::ImageFormat::Png)
                    .with_context(|| format!("writing {}", args.output.display()))?;
            }
        }
        println!("wrote {}", args.output.display());
        if let Some(g) = &frame.gbuffer {
            if args.dump_gbuffer {
                for f in output::save_gbuffer(&args.output, g)? {
                    println!("wrote {}", f.display());
                }
            }
            if args.check {
                let reference = check::reference_for(&scene, g);
                let stats = check::compare(&frame.pixels, &reference, g);
                println!(
                    "float64 reference: max abs error {:.3e} over {} lit pixels, {} non-finite",
                    stats.max_abs, stats.covered, stats.non_finite
                );
            }
        }
    }
    drop(ctx);
    if !log.is_empty() {
        bail!("{} validation message(s) (printed above)", log.len());
    }
    Ok(())
}
