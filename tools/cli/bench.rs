//! `deferlight bench`: the specialization benchmark (general against
//! specialized pipeline) on GL-mode scenes, or the light-count sweep on a
//! many-light scene.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use deferlight::lighting::Culling;
use deferlight::renderer::OutputPrecision;
use deferlight::scene::{self, LoadOverrides};

use crate::common::{bench_scenes, check_runs, context, scene_name, write_output, CullingArg};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files (default: the GL-mode scenes of assets/bench). A
    /// many-light scene (with "many_lights", e.g. assets/bench/many_lights.json)
    /// runs the light-count sweep instead: its first N lights for each
    /// --lights count, brute force and tiled, at 640x360 and 1280x720.
    pub scenes: Vec<PathBuf>,
    /// Timed runs per point (default 25 for the specialization benchmark, 10
    /// for the light-count sweep).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Untimed runs first (lavapipe compiles shaders at the first dispatch).
    #[arg(long, default_value_t = 3)]
    pub warmup: usize,
    /// Light-count sweep: the light counts (default
    /// 8,64,256,1024,4096,16384,65536).
    #[arg(long, value_delimiter = ',')]
    pub lights: Vec<usize>,
    /// Light-count sweep: the culling modes (default brute,tiled).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub mode: Vec<CullingArg>,
    /// Light-count sweep: brute force stops at the first count whose frame
    /// takes longer than this many seconds (default 20).
    #[arg(long)]
    pub brute_limit_s: Option<f64>,
    /// Light-count sweep: scale every cut-off radius by sqrt(first count / N)
    /// so that the lights per tile stay about constant while N grows.
    #[arg(long)]
    pub constant_tile_load: bool,
    /// Light-count sweep: write the plot (time against lights, log-log) as PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Light-count sweep: measure nothing, draw --plot from this sweep CSV
    /// (written by --csv), e.g. after a change to the plot.
    #[arg(long, value_name = "CSV", requires = "plot", conflicts_with_all = ["markdown", "csv"])]
    pub replot: Option<PathBuf>,
    /// Override the scenes' width.
    #[arg(long)]
    pub width: Option<u32>,
    /// Override the scenes' height.
    #[arg(long)]
    pub height: Option<u32>,
    /// Also write the table as Markdown.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Also write the table as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    pub device: Option<String>,
    /// Specialization benchmark: the output the lighting pass writes, as a
    /// render to this format does: `png` (8 bits per channel) or `exr`
    /// (float32). Default png.
    #[arg(long, value_enum)]
    pub output: Option<OutputArg>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputArg {
    Png,
    Exr,
}

impl From<OutputArg> for OutputPrecision {
    fn from(o: OutputArg) -> Self {
        match o {
            OutputArg::Png => OutputPrecision::Unorm8,
            OutputArg::Exr => OutputPrecision::Float32,
        }
    }
}

/// The light-count sweep's counts without --lights.
const DEFAULT_LIGHT_COUNTS: [usize; 7] = [8, 64, 256, 1024, 4096, 16384, 65536];

impl BenchArgs {
    /// The flags given that apply to one kind of benchmark only: the
    /// sweep's (for the specialization benchmark) or the specialization
    /// benchmark's (for the sweep).
    fn misplaced(&self, sweep: bool) -> Vec<&'static str> {
        let sweep_only = [
            ("--lights", !self.lights.is_empty()),
            ("--mode", !self.mode.is_empty()),
            ("--brute-limit-s", self.brute_limit_s.is_some()),
            ("--constant-tile-load", self.constant_tile_load),
            ("--plot", self.plot.is_some()),
            ("--replot", self.replot.is_some()),
        ];
        let specialization_only = [("--output", self.output.is_some())];
        let given = if sweep {
            &specialization_only[..]
        } else {
            &sweep_only[..]
        };
        given.iter().filter(|(_, g)| *g).map(|(f, _)| *f).collect()
    }

    /// Refuses a --markdown, --csv or --plot whose folder does not exist,
    /// before any work.
    fn check_outputs(&self) -> Result<()> {
        crate::common::check_output_folders(&[
            ("--markdown", self.markdown.as_ref()),
            ("--csv", self.csv.as_ref()),
            ("--plot", self.plot.as_ref()),
        ])
    }

    /// Refuses the flags that do not apply to this benchmark, before any work.
    fn check_flags(&self, sweep: bool) -> Result<()> {
        let wrong = self.misplaced(sweep);
        if wrong.is_empty() {
            return Ok(());
        }
        if sweep {
            bail!(
                "{} applies to the specialization benchmark of GL-mode scenes, not to a \
                 many-light scene's light-count sweep",
                wrong.join(", ")
            );
        }
        bail!(
            "{} {} to the light-count sweep of a many-light scene (e.g. \
             assets/bench/many_lights.json); these scenes are in GL mode",
            wrong.join(", "),
            if wrong.len() == 1 { "applies" } else { "apply" }
        );
    }
}

/// Runs the benchmark the scenes call for.
pub fn run(args: BenchArgs) -> Result<()> {
    let overrides = LoadOverrides {
        width: args.width,
        height: args.height,
        ..Default::default()
    };
    let loaded = if args.scenes.is_empty() {
        bench_scenes(&overrides)?
    } else {
        let mut loaded = Vec::new();
        for path in &args.scenes {
            let scene = scene::load_with(path, &overrides)?;
            crate::common::print_scene_warnings(&scene);
            if scene.many_lights.is_some() {
                if args.scenes.len() > 1 {
                    bail!(
                        "{} is a many-light scene, whose light-count sweep runs alone: \
                         pass it without other scenes",
                        path.display()
                    );
                }
                args.check_flags(true)?;
                args.check_outputs()?;
                return light_sweep(&args, path, scene);
            }
            loaded.push((path.clone(), scene));
        }
        loaded
    };
    args.check_flags(false)?;
    args.check_outputs()?;
    let runs = args.runs.unwrap_or(25);
    check_runs(runs, 20, "pipeline and scene")?;
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    let mut rows = Vec::new();
    let bar = deferlight_lab::report::table::progress(loaded.len() as u64, "bench");
    for (path, scene) in loaded {
        let name = scene_name(&path);
        bar.set_message(name.clone());
        let output = args.output.unwrap_or(OutputArg::Png).into();
        let r = deferlight_lab::bench::run_scene(&ctx, &name, &scene, output, args.warmup, runs)?;
        bar.inc(1);
        bar.suspend(|| print_bench_row(&name, &r));
        rows.push(r);
    }
    bar.finish_and_clear();
    if let Some(p) = &args.markdown {
        write_output(p, deferlight_lab::bench::markdown(&rows, &device))?;
    }
    if let Some(p) = &args.csv {
        write_output(p, deferlight_lab::bench::csv(&rows))?;
    }
    Ok(())
}

/// One scene's line of the specialization benchmark.
fn print_bench_row(name: &str, r: &deferlight_lab::bench::BenchRow) {
    println!(
        "{name:24} {}x{}  G-buffer {} -> {} B/px  lighting pass {:.2} -> {:.2} ms  ({:.2}x)  \
         floors: empty {:.2}, store {:.2}, fetch {:.2} ms ({:.1}x empty, {:.2}x fetch)  G-buffer {:.2} ms, depth-only {:.2} ms ({:.2}x){}",
        r.resolution[0],
        r.resolution[1],
        r.bytes_per_pixel.0,
        r.bytes_per_pixel.1,
        r.shade.0.median,
        r.shade.1.median,
        r.shade_speedup(),
        r.floor_empty.median,
        r.floor_store.median,
        r.floor_fetch.median,
        r.shade_over_floor_empty(),
        r.shade_over_floor_fetch(),
        r.gbuffer.1.median,
        r.floor_depth.median,
        r.gbuffer_over_floor_depth(),
        r.ns_per_pixel_light()
            .map_or(String::new(), |n| format!("  {n:.2} ns per pixel-light beyond the first"))
    );
    if let Some(sampled) = &r.shade_sampled {
        println!(
            "{:24} G-buffer read {}: {:.2} ms, sampled {:.2} ms ({:.2}x)",
            "",
            deferlight_lab::bench::read_name(r.gbuffer_read),
            r.shade.1.median,
            sampled.median,
            sampled.median / r.shade.1.median
        );
    }
}

/// The sweep plot's title.
fn sweep_title(args: &BenchArgs, path: &Path) -> String {
    format!(
        "{}: many-light passes against light count{}",
        scene_name(path),
        if args.constant_tile_load {
            " (constant lights per tile)"
        } else {
            ""
        }
    )
}

/// `deferlight bench MANY_LIGHT_SCENE`: the light-count sweep.
fn light_sweep(args: &BenchArgs, path: &Path, scene: scene::Scene) -> Result<()> {
    use deferlight_lab::sweep;
    let runs = args.runs.unwrap_or(10);
    check_runs(runs, 10, "light count and mode")?;
    let resolutions = match (args.width, args.height) {
        (None, None) => vec![[640, 360], [1280, 720]],
        _ => vec![scene.resolution],
    };
    let mut modes: Vec<Culling> = Vec::new();
    // Brute force first: each tiled frame is compared with it.
    for m in [CullingArg::Brute, CullingArg::Tiled] {
        if args.mode.is_empty() || args.mode.contains(&m) {
            modes.push(m.into());
        }
    }
    let counts = if args.lights.is_empty() {
        DEFAULT_LIGHT_COUNTS.to_vec()
    } else {
        args.lights.clone()
    };
    if let Some(n) = sweep::bad_count(&scene, &counts) {
        let available = scene.lighting.lights.len();
        bail!(
            "--lights {n}: {} has {available} lights (counts are 1 to {available})",
            scene.source.display()
        );
    }
    if let (Some(csv), Some(plot)) = (&args.replot, &args.plot) {
        let text =
            std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
        let rows =
            sweep::read_plot_rows(&text).map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
        sweep::plot(plot, &rows, &sweep_title(args, path))?;
        println!("wrote {}", plot.display());
        return Ok(());
    }
    if let Some(l) = args.brute_limit_s.filter(|l| !(l.is_finite() && *l > 0.0)) {
        bail!("--brute-limit-s {l}: a number of seconds above 0");
    }
    let options = sweep::SweepOptions {
        counts,
        modes,
        resolutions,
        runs,
        warmup: args.warmup,
        brute_limit_ms: args.brute_limit_s.unwrap_or(20.0) * 1e3,
        constant_tile_load: args.constant_tile_load,
    };
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    println!(
        "scene: {} ({})",
        path.display(),
        crate::common::count(scene.lighting.lights.len(), "light", "lights")
    );
    let steps = options.resolutions.len() * options.counts.len() * options.modes.len();
    let bar = deferlight_lab::report::table::progress(steps as u64, "light-count sweep");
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
        write_output(p, &md)?;
    }
    if let Some(p) = &args.csv {
        write_output(p, sweep::csv(&rows))?;
    }
    if let Some(p) = &args.plot {
        sweep::plot(p, &rows, &sweep_title(args, path))?;
        println!("wrote {}", p.display());
    }
    Ok(())
}
