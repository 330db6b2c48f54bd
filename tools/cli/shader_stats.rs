//! `deferlight shader-stats`: what real GPU compilers make of every pipeline
//! the renderer builds for a scene, without a GPU.
//!
//! RADV (Mesa's AMD driver) exposes a compile-only "null" device for the
//! family `RADV_FORCE_FAMILY` names when no AMD GPU is present; it compiles
//! with ACO, AMD's production compiler, and reports each pipeline's
//! statistics. The variable is read when the Vulkan instance is created, so
//! this command runs one child process per family (itself, with
//! `--child`), each printing JSON, and merges what they print. With
//! `--device NAME` it reads a real device instead (any that implements
//! `VK_KHR_pipeline_executable_properties`), in this process.
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context as _, Result};
use deferlight::lighting::Culling;
use deferlight::renderer::features::DeviceClass;
use deferlight::renderer::stats::{renderer_pipelines, PipelineStats, StatValue};
use deferlight::renderer::{PipelineKind, RendererConfig};
use deferlight::scene::{self, Scene};
use deferlight::vk::{Context, ContextOptions, Validation};
use serde::{Deserialize, Serialize};

/// The families compiled for by default: one RDNA3, one RDNA2 and one GCN
/// (GCN5) chip, the three generations of AMD's current drivers.
pub const DEFAULT_FAMILIES: [&str; 3] = ["gfx1100", "navi21", "vega10"];

#[derive(clap::Args)]
pub struct ShaderStatsArgs {
    /// Scene files or glTF models (default: the built-in default scene).
    pub scenes: Vec<PathBuf>,
    /// AMD families for RADV's compile-only null device (RADV_FORCE_FAMILY
    /// names: gfx1100, navi21, vega10, navi10, polaris10, ...), one child
    /// process each; default gfx1100, navi21, vega10.
    #[arg(long = "family", value_delimiter = ',')]
    pub families: Vec<String>,
    /// A real device instead (the first whose name contains this) that
    /// reports pipeline statistics.
    #[arg(long, conflicts_with = "families")]
    pub device: Option<String>,
    /// Also the general pipeline (every feature, decided at run time).
    #[arg(long)]
    pub general: bool,
    /// Shape the lighting pass for this device class instead of the
    /// device's own (cpu: two pixels per invocation, as lavapipe gets).
    #[arg(long, value_enum)]
    pub device_class: Option<ClassArg>,
    /// Write the rows as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print every statistic of every executable as one JSON document on
    /// stdout instead of the table (docs/cli-json.md).
    #[arg(long)]
    pub json: bool,
    /// Write that JSON document into FILE (the table is still printed).
    #[arg(long, value_name = "FILE")]
    pub json_file: Option<PathBuf>,
    /// Write each executable's ISA text into DIR/<device>/<scene>/.
    #[arg(long, value_name = "DIR")]
    pub isa: Option<PathBuf>,
    /// Require the Vulkan validation layer (any message is an error).
    #[arg(long)]
    pub validation: bool,
    /// Internal: compile on this process's device and print JSON.
    #[arg(long, hide = true)]
    pub child: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
pub enum ClassArg {
    Cpu,
    Gpu,
}

impl From<ClassArg> for DeviceClass {
    fn from(c: ClassArg) -> Self {
        match c {
            ClassArg::Cpu => DeviceClass::Cpu,
            ClassArg::Gpu => DeviceClass::Gpu,
        }
    }
}

/// One device's report: the statistics of every pipeline of every scene.
#[derive(Serialize, Deserialize)]
pub struct DeviceReport {
    /// The device's name ("Null hardware (RADV NAVI21)").
    pub device: String,
    /// The family asked for, or the `--device` filter.
    pub asked: String,
    /// The scenes, in the order given.
    pub scenes: Vec<SceneReport>,
}

/// The pipelines of one scene in one configuration.
#[derive(Serialize, Deserialize)]
pub struct SceneReport {
    /// The scene's file.
    pub scene: String,
    /// "specialized" or "general", and the many-light culling where the
    /// scene has many lights.
    pub config: String,
    /// The device class the lighting pass was shaped for ("CPU device",
    /// "GPU").
    pub device_class: String,
    /// Its pipelines.
    pub pipelines: Vec<PipelineReport>,
}

/// One pipeline's executables.
#[derive(Serialize, Deserialize)]
pub struct PipelineReport {
    /// Which pipeline.
    pub pipeline: String,
    /// Its executables (stages).
    pub executables: Vec<ExecutableReport>,
}

/// One executable's statistics by the driver's names.
#[derive(Serialize, Deserialize)]
pub struct ExecutableReport {
    /// The driver's name of the stage.
    pub stage: String,
    /// The wave size.
    pub subgroup_size: u32,
    /// Every statistic, in the driver's order (integers stay integers).
    pub statistics: Vec<(String, serde_json::Value)>,
}

impl ExecutableReport {
    /// The statistic `name` as a number, if reported.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.statistics
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.as_f64().or(v.as_bool().map(|b| b as u8 as f64)))
    }
}

pub fn run(args: ShaderStatsArgs) -> Result<()> {
    if args.json && !args.child {
        crate::out::start_json("shader-stats");
    }
    let scenes = load_scenes(&args.scenes)?;
    if args.child || args.device.is_some() {
        let report = device_report(&args, &scenes)?;
        if args.child {
            println!("{}", serde_json::to_string(&report)?);
            return Ok(());
        }
        return finish(&args, vec![report]);
    }
    let families: Vec<String> = match args.families.is_empty() {
        true => DEFAULT_FAMILIES.iter().map(|f| f.to_string()).collect(),
        false => args.families.clone(),
    };
    let reports = families
        .iter()
        .map(|f| family_report(&args, f))
        .collect::<Result<Vec<_>>>()?;
    finish(&args, reports)
}

/// The scenes named (or the built-in default), each with its name.
fn load_scenes(paths: &[PathBuf]) -> Result<Vec<(String, Scene)>> {
    if paths.is_empty() {
        let s = crate::render::load_default(&Default::default())?;
        return Ok(vec![(crate::render::DEFAULT_SCENE_NAME.into(), s)]);
    }
    paths
        .iter()
        .map(|p| {
            let s = match crate::common::is_gltf(p) {
                true => scene::from_gltf(p, scene::DEFAULT_RESOLUTION)?,
                false => scene::load(p)?,
            };
            Ok((p.display().to_string(), s))
        })
        .collect()
}

/// Runs this program for `family` on RADV's null device and reads its JSON.
fn family_report(args: &ShaderStatsArgs, family: &str) -> Result<DeviceReport> {
    let exe = std::env::current_exe().context("finding this program to run it per family")?;
    let mut cmd = Command::new(exe);
    cmd.arg("shader-stats").arg("--child").args(&args.scenes);
    if args.general {
        cmd.arg("--general");
    }
    if let Some(c) = args.device_class {
        cmd.arg("--device-class").arg(match c {
            ClassArg::Cpu => "cpu",
            ClassArg::Gpu => "gpu",
        });
    }
    if args.validation {
        cmd.arg("--validation");
    }
    if let Some(dir) = &args.isa {
        cmd.arg("--isa").arg(dir);
    }
    // The child picks the null device of this family by its name
    // ("Null hardware (RADV NAVI21)").
    cmd.env("RADV_FORCE_FAMILY", family)
        .env("DEFERLIGHT_DEVICE", family);
    let out = cmd
        .output()
        .with_context(|| format!("running shader-stats for {family}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        if err.contains("Unknown family") {
            bail!(
                "--family {family}: RADV knows no such family (it takes RADV_FORCE_FAMILY's \
                 names: gfx1100, navi21, vega10, navi10, polaris10, ...)"
            );
        }
        let err = err.trim().trim_start_matches("deferlight: error: ");
        bail!("family {family}: {err}");
    }
    // The child's warnings (a shader cache file ignored, ...) reach the user.
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout)
        .with_context(|| format!("reading the statistics of family {family}"))
}

/// The statistics of every scene's pipelines on this process's device.
fn device_report(args: &ShaderStatsArgs, scenes: &[(String, Scene)]) -> Result<DeviceReport> {
    let mut options = ContextOptions::from_env();
    if let Some(d) = &args.device {
        options.device_name = Some(d.clone());
    }
    if args.validation {
        options.validation = Validation::Required;
    }
    let asked = options.device_name.clone().unwrap_or_default();
    let mut ctx = Context::for_statistics(&options)?;
    ctx.set_shader_cache(crate::common::shader_cache().clone());
    let device = ctx.device_name();
    let mut reports = Vec::new();
    for (name, scene) in scenes {
        for (config_name, mut config, s) in configs(scene, args.general) {
            config.device_class = args.device_class.map(Into::into);
            let stats = renderer_pipelines(&ctx, &s, &config, args.isa.is_some())
                .with_context(|| format!("{name} ({config_name})"))?;
            if let Some(dir) = &args.isa {
                write_isa(dir, &device, name, &config_name, &stats.pipelines)?;
            }
            reports.push(SceneReport {
                scene: name.clone(),
                config: config_name,
                device_class: stats.device_class.name().into(),
                pipelines: stats.pipelines.iter().map(pipeline_report).collect(),
            });
        }
    }
    let problems = ctx.validation_log().messages();
    if !problems.is_empty() {
        bail!("validation messages on {device}:\n{}", problems.join("\n"));
    }
    Ok(DeviceReport {
        device,
        asked,
        scenes: reports,
    })
}

/// The configurations a scene is compiled in: specialized (and general on
/// request), and for a many-light scene both culling modes.
fn configs(scene: &Scene, general: bool) -> Vec<(String, RendererConfig, Scene)> {
    let mut kinds = vec![(PipelineKind::Specialized, "specialized")];
    if general {
        kinds.push((PipelineKind::General, "general"));
    }
    let cullings: Vec<Option<Culling>> = match scene.many_lights {
        Some(_) => vec![Some(Culling::Tiled), Some(Culling::Brute)],
        None => vec![None],
    };
    let mut out = Vec::new();
    for (kind, kind_name) in kinds {
        for culling in &cullings {
            let mut s = scene.clone();
            let mut name = kind_name.to_string();
            if let (Some(c), Some(m)) = (culling, s.many_lights.as_mut()) {
                m.culling = *c;
                name += match c {
                    Culling::Tiled => ", tiled",
                    Culling::Brute => ", brute force",
                };
            }
            let config = RendererConfig {
                pipeline: kind,
                ..RendererConfig::default()
            };
            out.push((name, config, s));
        }
    }
    out
}

fn pipeline_report(p: &PipelineStats) -> PipelineReport {
    PipelineReport {
        pipeline: p.pipeline.to_string(),
        executables: p
            .executables
            .iter()
            .map(|e| ExecutableReport {
                stage: e.name.clone(),
                subgroup_size: e.subgroup_size,
                statistics: e
                    .statistics
                    .iter()
                    .map(|s| (s.name.clone(), json_value(s.value)))
                    .collect(),
            })
            .collect(),
    }
}

fn json_value(v: StatValue) -> serde_json::Value {
    match v {
        StatValue::Bool(b) => b.into(),
        StatValue::Int(i) => i.into(),
        StatValue::Uint(u) => u.into(),
        StatValue::Float(f) => f.into(),
    }
}

/// A file-name-safe version of `s`.
fn slug(s: &str) -> String {
    let s: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    s.split('_')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

fn write_isa(
    dir: &Path,
    device: &str,
    scene: &str,
    config: &str,
    pipelines: &[PipelineStats],
) -> Result<()> {
    let folder = dir.join(slug(device)).join(slug(scene));
    std::fs::create_dir_all(&folder).with_context(|| format!("creating {}", folder.display()))?;
    let mut written = 0;
    for p in pipelines {
        for e in &p.executables {
            let file = folder.join(format!(
                "{}.{}.{}.txt",
                slug(config),
                slug(p.pipeline),
                slug(&e.name)
            ));
            let text: String = e
                .representations
                .iter()
                .map(|(name, text)| format!("; {name}\n{text}\n"))
                .collect();
            deferlight_lab::files::write(&file, text)
                .with_context(|| format!("writing {}", file.display()))?;
            written += 1;
        }
    }
    // On stderr: a family's child process prints its report on stdout.
    eprintln!("wrote {written} ISA files into {}", folder.display());
    Ok(())
}

/// The columns of the table and the CSV: the driver's statistic names.
const COLUMNS: [(&str, &str); 9] = [
    ("VGPRs", "vgprs"),
    ("SGPRs", "sgprs"),
    ("Spilled VGPRs", "spilled_vgprs"),
    ("Spilled SGPRs", "spilled_sgprs"),
    ("Scratch size", "scratch"),
    ("Subgroups per SIMD", "waves_per_simd"),
    ("Instructions", "instructions"),
    ("Latency", "latency"),
    ("Inverse Throughput", "inverse_throughput"),
];

fn finish(args: &ShaderStatsArgs, reports: Vec<DeviceReport>) -> Result<()> {
    use std::fmt::Write as _;
    let mut table = String::from("compiler statistics and static estimates, not run times\n");
    let _ = write!(
        table,
        "{:<20} {:<34} {:<24} {:<5} {:<22} {:<9}",
        "device", "scene", "config", "class", "pipeline", "stage"
    );
    for (_, short) in COLUMNS {
        let _ = write!(
            table,
            " {:>8}",
            short.replace("inverse_throughput", "inv_thr")
        );
    }
    table.push('\n');
    let mut rows: Vec<Vec<String>> = Vec::new();
    for r in &reports {
        for s in &r.scenes {
            for p in &s.pipelines {
                for e in &p.executables {
                    let stage = e.stage.trim_end_matches(" Shader");
                    let class = s.device_class.trim_end_matches(" device");
                    let _ = write!(
                        table,
                        "{:<20} {:<34} {:<24} {:<5} {:<22} {:<9}",
                        short_device(&r.device),
                        s.scene,
                        s.config,
                        class,
                        p.pipeline,
                        stage
                    );
                    let mut row = vec![
                        r.device.clone(),
                        s.scene.clone(),
                        s.config.clone(),
                        s.device_class.clone(),
                        p.pipeline.clone(),
                        e.stage.clone(),
                        e.subgroup_size.to_string(),
                    ];
                    for (name, _) in COLUMNS {
                        let v = e.get(name).map(|v| v.to_string());
                        let _ = write!(table, " {:>8}", v.as_deref().unwrap_or("-"));
                        row.push(v.unwrap_or_default());
                    }
                    table.push('\n');
                    rows.push(row);
                }
            }
        }
    }
    if !crate::out::json() {
        print!("{table}");
    }
    if let Some(path) = &args.csv {
        let mut header = vec![
            "device",
            "scene",
            "config",
            "device_class",
            "pipeline",
            "stage",
            "subgroup_size",
        ];
        header.extend(COLUMNS.map(|(_, short)| short));
        crate::common::write_output(path, deferlight_lab::csv_out::to_csv(&header, rows))?;
    }
    if crate::out::json() {
        crate::out::set("devices", &reports);
    }
    if let Some(path) = &args.json_file {
        let doc = crate::out::ok_document("shader-stats", "devices", &reports);
        crate::common::write_output(path, doc)?;
    }
    Ok(())
}

/// "Null hardware (RADV NAVI21)" → "RADV NAVI21 (null)".
fn short_device(name: &str) -> String {
    match name
        .strip_prefix("Null hardware (")
        .and_then(|n| n.strip_suffix(')'))
    {
        Some(n) => format!("{n} (null)"),
        None => name.to_string(),
    }
}
