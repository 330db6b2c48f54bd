//! `deferlight report`: error against run time of every G-buffer and
//! shader-math variant and the CPU peers, per scene.
use std::path::PathBuf;

use anyhow::Result;
use deferlight::scene::{self, LoadOverrides};

use crate::common::{bench_scenes, check_runs, context, scene_name, shipped};

#[derive(clap::Args)]
pub struct ReportArgs {
    /// Scene files (default: assets/default.json and the GL-mode scenes of
    /// assets/bench; many-light scenes have their own sweep, `bench`).
    pub scenes: Vec<PathBuf>,
    /// Width (default 1920).
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    /// Height (default 1080).
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
    /// Timed runs per variant (at least 20 for the published tables).
    #[arg(long, default_value_t = 20)]
    pub runs: usize,
    /// Untimed runs first.
    #[arg(long, default_value_t = 2)]
    pub warmup: usize,
    /// Output folder for report.md, report.csv and <scene>.png.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    pub device: Option<String>,
    /// Measure nothing: redraw report.md, report.csv and the plots of --out
    /// from its report.csv (the device as its report.md names it), e.g.
    /// after a change to the plots.
    #[arg(long, conflicts_with_all = ["scenes", "device"])]
    pub replot: bool,
}

/// `--replot`: the table and plots again from the measured CSV.
fn replot(args: &ReportArgs) -> Result<()> {
    use anyhow::Context as _;
    let csv = args.out.join("report.csv");
    let text =
        std::fs::read_to_string(&csv).with_context(|| format!("reading {}", csv.display()))?;
    let rows = deferlight_lab::report::table::read_csv(&text)
        .map_err(|e| anyhow::anyhow!("{}: {e}", csv.display()))?;
    let md = args.out.join("report.md");
    let device = std::fs::read_to_string(&md)
        .ok()
        .and_then(|t| {
            t.lines()
                .next()
                .and_then(|l| l.strip_prefix("Device: "))
                .map(|d| d.trim_end_matches('.').to_string())
        })
        .with_context(|| format!("{}: no \"Device: ...\" first line", md.display()))?;
    for p in deferlight_lab::report::run::write(&args.out, &rows, &device)? {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// Measures every variant on every scene and writes the report.
pub fn run(args: ReportArgs) -> Result<()> {
    if args.replot {
        return replot(&args);
    }
    let overrides = LoadOverrides {
        width: Some(args.width),
        height: Some(args.height),
        ..Default::default()
    };
    // Without scene arguments: the default scene and the GL-mode benchmark
    // scenes (many-light scenes have their own sweep, `deferlight bench`).
    let scenes = if args.scenes.is_empty() {
        let default = shipped("default.json")?;
        let mut v = vec![(default.clone(), scene::load_with(&default, &overrides)?)];
        v.extend(bench_scenes(&overrides)?);
        v
    } else {
        let mut v = Vec::new();
        for path in &args.scenes {
            v.push((path.clone(), scene::load_with(path, &overrides)?));
        }
        v
    };
    check_runs(args.runs, 20, "variant")?;
    let ctx = context(&args.device, false)?;
    let device = ctx.device_name();
    println!("device: {device}");
    let variants = deferlight_lab::report::run::default_variants();
    let bar = deferlight_lab::report::table::progress(
        (scenes.len() * (variants.len() + 2)) as u64,
        "report",
    );
    let mut rows = Vec::new();
    for (path, scene) in &scenes {
        let name = scene_name(path);
        let r = deferlight_lab::report::run::run_scene(
            &ctx,
            &name,
            scene,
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
    let written = deferlight_lab::report::run::write(&args.out, &rows, &device)?;
    for r in &rows {
        println!(
            "{:24} {:58} {:>4} B/px  shade {:9.2} ms  max abs {:.2e}  PSNR {:6.1} dB  8-bit differ {:6.3}%",
            r.scene, r.variant, r.gbuffer_bytes_per_pixel, r.shade_ms.median, r.error.max_abs, r.error.psnr_db, r.error.pct_8bit_differ
        );
    }
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
