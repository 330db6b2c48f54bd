//! `deferlight render`: one scene (a scene file, a bare glTF file, or the
//! built-in default scene) to PNG or EXR, with the checks and dumps around it.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use deferlight::renderer::{
    output, OutputPrecision, PipelineKind, RenderOptions, Renderer, RendererConfig,
};
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::variant::{
    by_name, Variant, MATERIAL_NAMES, MATH_NAMES, NORMAL_NAMES, POSITION_NAMES,
};
use deferlight_verify::compare;

use crate::common::{context, print_shader_cache_warnings, CullingArg};
use crate::out::{self, say};
use crate::timings::Phases;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (JSON), or a bare .gltf/.glb (default camera and lights);
    /// without it, assets/default.json.
    pub scene: Option<PathBuf>,
    /// Output image: .png (8-bit) or .exr (32-bit float).
    #[arg(short, long, default_value = "deferlight.png")]
    pub output: PathBuf,
    /// Output width in pixels (overrides the scene's resolution).
    #[arg(long)]
    pub width: Option<u32>,
    /// Output height in pixels (overrides the scene's resolution).
    #[arg(long)]
    pub height: Option<u32>,
    /// Use the first Vulkan device whose name contains this.
    #[arg(long)]
    pub device: Option<String>,
    /// Enable the Khronos validation layer (fails if it is not installed).
    #[arg(long)]
    pub validation: bool,
    /// The float controls the lighting pass declares: `device` (every one
    /// the device supports: round to nearest, infinities kept), or `none`
    /// (docs/precision.md bounds both).
    #[arg(long, value_enum, default_value_t = crate::common::ControlsArg::Device)]
    pub float_controls: crate::common::ControlsArg,
    /// Also write the G-buffer as <output>.gbuffer.<attachment>.exr.
    #[arg(long)]
    pub dump_gbuffer: bool,
    /// Compare the frame with the float64 CPU reference on its read-back
    /// G-buffer and print the error; exit non-zero beyond the tolerance
    /// (--tolerance; by default the frame's portable bound: what the
    /// precision model lets any conformant device differ by with this
    /// pipeline's encodings and float controls and the exact shader math,
    /// searched on about 2,000 of its pixels and the 64 with the largest
    /// errors, plus each many-light pixel's cut-off allowance; so
    /// `--math exp2` or `schlick` fails it by what the approximation loses;
    /// docs/precision.md).
    #[arg(long)]
    pub check: bool,
    /// With --check: the largest error per channel allowed, instead of the
    /// portable bound.
    #[arg(long, requires = "check")]
    pub tolerance: Option<f64>,
    /// `specialized` (default): only what the scene uses, compiled in, and the
    /// G-buffer layout that follows; `general`: every feature, decided at run time.
    #[arg(long, value_enum, default_value_t = Pipeline::Specialized)]
    pub pipeline: Pipeline,
    /// Many-light mode: `tiled` culling or `brute` force (overrides the
    /// scene's `many_lights.culling`).
    #[arg(long, value_enum)]
    pub culling: Option<CullingArg>,
    /// Many-light mode: the cut-off threshold ε (overrides
    /// `many_lights.epsilon`; 0: no cut-off).
    #[arg(long)]
    pub epsilon: Option<f64>,
    /// Draw text labels at world positions onto the PNG (a labels file:
    /// {"labels": [{"at": [x, y, z], "text": "..."}]}), e.g. the parameters
    /// under the spheres of assets/figures/*.json.
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// Write a Chrome trace-event file of the passes (chrome://tracing, Perfetto).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Render this many frames (the trace holds them all; the printed pass
    /// times are the last frame's).
    #[arg(long, default_value_t = 1)]
    pub frames: usize,
    /// Print the feature set, what was left out and why, and the G-buffer layout.
    #[arg(long)]
    pub explain: bool,
    /// G-buffer position encoding (overrides the scene file's `gbuffer.position`).
    #[arg(long, value_parser = ["f32", "f16", "depth"])]
    pub position: Option<String>,
    /// G-buffer normal encoding (overrides `gbuffer.normal`).
    #[arg(long, value_parser = ["f32", "f16", "oct16", "oct8"])]
    pub normal: Option<String>,
    /// G-buffer material encoding (overrides `gbuffer.material`).
    #[arg(long, value_parser = ["auto", "f32", "unorm8", "table"])]
    pub material: Option<String>,
    /// How powers are evaluated (overrides `shader_math`).
    #[arg(long, value_parser = ["exact", "exp2", "schlick"])]
    pub math: Option<String>,
    /// Light into a float32 image even for a PNG, and round on the host.
    /// Without it a PNG render without --check stores the 8 bits per channel
    /// the PNG holds, rounded by the device (4 bytes a pixel instead of 16).
    #[arg(long)]
    pub float_output: bool,
    /// Print where the run's time went: scene load, device creation, shader
    /// compilation, pipeline creation, upload, each pass of the first frame
    /// (GPU timestamps), read-back, image encoding, teardown, with ms and %
    /// of the total wall time.
    #[arg(long)]
    pub timings: bool,
    /// Many-light mode: print the per-pixel efficiency counters over the
    /// covered pixels: lights tested, lights within their cut-off radius (the
    /// physical floor), lights each pixel's group of subgroup lanes evaluates,
    /// and the efficiency R = tested ÷ in range
    #[arg(long)]
    pub stats: bool,
    /// Many-light mode: also write the light-complexity heatmap as PNG: the
    /// lights each pixel tests and the lights within their cut-off radius of
    /// it, side by side on one logarithmic colour scale with a legend (the
    /// per-pixel view of --stats)
    #[arg(long, value_name = "PNG")]
    pub heatmap: Option<std::path::PathBuf>,
    /// The colour pipeline, replacing the scene file's "color_space": gl
    /// (texels and PNG bytes are the values lit, as fixed-function GL) or
    /// linear (sRGB texels decoded, PNG encoded to sRGB, EXR linear)
    #[arg(long, value_enum)]
    pub color_space: Option<ColorSpaceArg>,
    /// Pose the glTF by this animation (its index, or its name) before
    /// skins and morph targets apply; without it the rest pose is rendered
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// The time in seconds at which --animation is sampled (default 0)
    #[arg(long, value_name = "SECONDS", requires = "animation")]
    pub time: Option<f64>,
    /// Print one JSON document on stdout instead of the text (device, scene,
    /// pass times, files written, and what --check, --stats and --timings
    /// measured; docs/cli-json.md), also when the command fails.
    #[arg(long)]
    pub json: bool,
}

/// `--color-space`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ColorSpaceArg {
    /// Fixed-function GL's.
    Gl,
    /// The linear workflow of glTF viewers.
    Linear,
}

impl From<ColorSpaceArg> for scene::ColorSpace {
    fn from(c: ColorSpaceArg) -> Self {
        match c {
            ColorSpaceArg::Gl => scene::ColorSpace::Gl,
            ColorSpaceArg::Linear => scene::ColorSpace::Linear,
        }
    }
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
pub enum Pipeline {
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

/// The default scene, built into the binary so that an installed `deferlight`
/// renders it from any directory: `assets/default.json` and the files it
/// names, written to a temporary folder only while the scene loads.
const DEFAULT_SCENE: [(&str, &[u8]); 4] = [
    (
        "default.json",
        include_bytes!("../default-scene/default.json"),
    ),
    (
        "default.gltf",
        include_bytes!("../default-scene/default.gltf"),
    ),
    (
        "default.bin",
        include_bytes!("../default-scene/default.bin"),
    ),
    (
        "checker.png",
        include_bytes!("../default-scene/checker.png"),
    ),
];

/// How the default scene is named in the output.
pub(crate) const DEFAULT_SCENE_NAME: &str = "assets/default.json (built in)";

/// Loads the built-in default scene from a private temporary folder (created
/// afresh, never reused, removed when the load is done).
pub(crate) fn load_default(overrides: &LoadOverrides) -> Result<Scene> {
    let dir = tempfile::Builder::new()
        .prefix("deferlight-default-")
        .tempdir()
        .context("creating a temporary folder for the built-in default scene")?;
    for (name, bytes) in DEFAULT_SCENE {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    // The scene holds everything it read; the folder goes with `dir`.
    Ok(scene::load_with(
        &dir.path().join("default.json"),
        overrides,
    )?)
}

/// The scene the arguments name (or the default scene) and its name for the output.
fn load(args: &RenderArgs) -> Result<(String, Scene)> {
    if let Some(t) = args.time.filter(|t| !t.is_finite()) {
        bail!("--time {t} is not finite");
    }
    let animation = args.animation.as_ref().map(|a| scene::AnimationPick {
        which: a
            .parse()
            .unwrap_or_else(|e: std::convert::Infallible| match e {}),
        time: args.time.unwrap_or(0.0),
    });
    let overrides = LoadOverrides {
        width: args.width,
        height: args.height,
        color_space: args.color_space.map(Into::into),
        animation: animation.clone(),
    };
    let Some(path) = &args.scene else {
        return Ok((DEFAULT_SCENE_NAME.into(), load_default(&overrides)?));
    };
    let scene = if crate::common::is_gltf(path) {
        let res = [
            args.width.unwrap_or(scene::DEFAULT_RESOLUTION[0]),
            args.height.unwrap_or(scene::DEFAULT_RESOLUTION[1]),
        ];
        let mut s = scene::from_gltf_posed(path, res, animation.as_ref())?;
        if let Some(c) = args.color_space {
            s.color_space = c.into();
        }
        s
    } else {
        scene::load_with(path, &overrides)?
    };
    Ok((path.display().to_string(), scene))
}

/// `--culling` and `--epsilon`, which apply to many-light scenes only.
fn apply_many_light_args(args: &RenderArgs, name: &str, scene: &mut Scene) -> Result<()> {
    if args.culling.is_none() && args.epsilon.is_none() {
        return Ok(());
    }
    let Some(m) = scene.many_lights.as_mut() else {
        bail!("--culling and --epsilon apply to many-light mode; {name} has no \"many_lights\"");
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
    Ok(())
}

/// Renders the scene and writes the image.
pub fn run(args: RenderArgs) -> Result<()> {
    let mut phases = Phases::start();
    if args.json {
        out::start_json("render");
    }
    // Fail before any GPU work on an output name we cannot write.
    let format = output::OutputFormat::from_path(&args.output)?;
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let (name, scene, labels) = phases.time("load (scene, glTF, textures)", || {
        let (name, mut scene) = load(&args)?;
        crate::common::print_scene_warnings(&scene);
        apply_many_light_args(&args, &name, &mut scene)?;
        let labels = match &args.labels {
            Some(p) => {
                if format != output::OutputFormat::Png {
                    bail!("--labels draws onto an 8-bit image: the output must be .png");
                }
                Some(deferlight_lab::labels::load(p)?)
            }
            None => None,
        };
        anyhow::Ok((name, scene, labels))
    })?;
    // Everything that can be checked before any GPU work: the many-light
    // flags' mode, and the folders every output goes to.
    check_readback(&args, &name, &scene)?;
    crate::common::check_output_folders(&[
        ("-o", Some(&args.output)),
        ("--heatmap", args.heatmap.as_ref()),
        ("--trace", args.trace.as_ref()),
    ])?;
    let ctx = phases.time("device (Vulkan instance, device)", || {
        context(&args.device, args.validation)
    })?;
    out::set(
        "device",
        serde_json::json!({"name": ctx.device_name(), "validation": ctx.validation_enabled()}),
    );
    say!(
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
    out::set(
        "scene",
        serde_json::json!({
            "name": name,
            "width": w,
            "height": h,
            "meshes": scene.meshes.len(),
            "lights": scene.lighting.lights.len(),
        }),
    );
    say!(
        "scene: {name} ({w}x{h}, {}, {})",
        crate::common::count(scene.meshes.len(), "mesh", "meshes"),
        crate::common::count(scene.lighting.lights.len(), "light", "lights")
    );
    render_frames(&args, &ctx, &name, &scene, labels.as_deref(), &mut phases)?;
    phases.time("teardown (device)", || drop(ctx));
    if !log.is_empty() {
        bail!("{} validation message(s) (printed above)", log.len());
    }
    if args.timings {
        out::set("timings", phases.json());
        if !out::json() {
            print!("{}", phases.table());
        }
    }
    Ok(())
}

/// Builds the renderer, renders `--frames` frames and writes what was asked for.
fn render_frames(
    args: &RenderArgs,
    ctx: &deferlight::vk::Context,
    name: &str,
    scene: &Scene,
    labels: Option<&[deferlight_lab::labels::Label]>,
    phases: &mut Phases,
) -> Result<()> {
    let variant = variant_of(args, scene.variant);
    let config = RendererConfig {
        pipeline: args.pipeline.into(),
        variant: Some(variant),
        output: output_precision(args)?,
        float_controls: Some(args.float_controls.resolve(ctx)),
        ..RendererConfig::default()
    };
    let built = Renderer::with_config(ctx, scene, &config);
    print_shader_cache_warnings();
    let mut renderer = built?;
    phases.add_setup(renderer.setup_timings());
    if args.explain {
        let text = renderer.features().explain();
        out::set("explain", &text);
        if !out::json() {
            print!("{text}");
        }
    }
    let counting = counts_lights(args);
    let want_gbuffer = args.dump_gbuffer || args.check || counting;
    let mut timings = Vec::new();
    for _ in 1..args.frames {
        timings.push(renderer.render_timed()?);
    }
    let frame = renderer.render(RenderOptions {
        read_gbuffer: want_gbuffer,
    })?;
    timings.push(frame.timings);
    phases.add_frames(&timings);
    print_timings(&frame.timings, scene);
    if let Some(p) = &args.trace {
        let label = format!("deferlight {name} on {}", ctx.device_name());
        deferlight_lab::files::write(p, deferlight::trace::chrome_trace(&label, &timings))
            .with_context(|| format!("writing {}", p.display()))?;
        out::wrote_as(p, format!(" ({} frames)", timings.len()));
    }
    out::set("frame_ms", out::num(frame.timings.frame_ms));
    out::set("frames", timings.len());
    say!(
        "frame (record, submit, wait, read back): {:.3} ms",
        frame.timings.frame_ms
    );
    let encode = match output::OutputFormat::from_path(&args.output)? {
        output::OutputFormat::Png => "encode (PNG)",
        output::OutputFormat::Exr => "encode (EXR)",
    };
    phases.time(encode, || write_image(&args.output, &frame, scene, labels))?;
    if let (true, Some(m), Some(g)) = (counting, scene.many_lights, &frame.gbuffer) {
        light_stats(args, ctx, &renderer, name, m, g)?;
    }
    let checks = std::time::Instant::now();
    if let Some(g) = &frame.gbuffer {
        let checked = (variant.math, renderer.features().float_controls());
        dump_and_check(args, (scene, checked), &frame, g)?;
        let ms = checks.elapsed().as_secs_f64() * 1e3;
        phases.add("G-buffer dump, reference check", ms, "");
    }
    phases.time("teardown (renderer)", || drop(renderer));
    Ok(())
}

/// Whether the many-light counters (`--stats`, `--heatmap`) are asked for.
fn counts_lights(args: &RenderArgs) -> bool {
    args.stats || args.heatmap.is_some()
}

/// Refuses the many-light counters for a scene in GL mode. (Every layout
/// reads its G-buffer back, as stored.)
fn check_readback(args: &RenderArgs, name: &str, scene: &Scene) -> Result<()> {
    let flag = if args.stats { "--stats" } else { "--heatmap" };
    if counts_lights(args) && scene.many_lights.is_none() {
        bail!("{flag} counts the lights of many-light mode; {name} has no \"many_lights\"");
    }
    Ok(())
}

/// `--stats` and `--heatmap`: the per-pixel light counters of many-light mode.
fn light_stats(
    args: &RenderArgs,
    ctx: &deferlight::vk::Context,
    renderer: &Renderer,
    name: &str,
    m: deferlight::lighting::ManyLights,
    g: &deferlight::renderer::GBufferData,
) -> Result<()> {
    let lights = &renderer.lighting().lights;
    let radii = deferlight::lighting::cutoff::radii(lights, m.epsilon);
    let tiles = renderer.tile_light_lists()?;
    let (s, pixels) = deferlight_lab::light_stats::light_stats_per_pixel(
        g,
        lights,
        &radii,
        tiles.as_deref(),
        ctx.subgroup_size(),
    );
    if let Some(p) = &args.heatmap {
        let title = format!(
            "{name}: {}, {:?}, R = {:.2}",
            crate::common::count(lights.len(), "light", "lights"),
            m.culling,
            s.efficiency()
        );
        let text = deferlight_lab::heatmap::write(p, &pixels, lights.len(), &title)?;
        if !text {
            eprintln!(
                "warning: {} has no text (the font {} is missing; Debian: fonts-dejavu-core)",
                p.display(),
                deferlight_lab::report::plot::FONT_PATH
            );
        }
        out::wrote(p);
    }
    out::set(
        "stats",
        serde_json::json!({
            "culling": deferlight_lab::sweep::culling_name(m.culling),
            "covered_pixels": s.covered,
            "light_tests_per_pixel_mean": out::num(s.tests),
            "lights_in_range_per_pixel_mean": out::num(s.in_range),
            "lane_evaluations_per_pixel_mean": out::num(s.lane_evaluations),
            "lanes": s.lanes,
            "efficiency": out::num(s.efficiency()),
        }),
    );
    say!(
        "stats ({:?}, {} covered pixels): light_tests_per_pixel_mean {:.2}, \
         lights_in_range_per_pixel_mean {:.2}, lane_evaluations_per_pixel_mean {:.2} \
         ({} lanes), R = tests / in range = {:.2}",
        m.culling,
        s.covered,
        s.tests,
        s.in_range,
        s.lane_evaluations,
        s.lanes,
        s.efficiency()
    );
    Ok(())
}

/// `--dump-gbuffer` and `--check` on the frame's read-back G-buffer.
fn dump_and_check(
    args: &RenderArgs,
    (scene, (math, controls)): (
        &Scene,
        (
            deferlight::variant::ShaderMath,
            deferlight::renderer::features::FloatControls,
        ),
    ),
    frame: &deferlight::renderer::Frame,
    g: &deferlight::renderer::GBufferData,
) -> Result<()> {
    if args.dump_gbuffer {
        for f in output::save_gbuffer(&args.output, g)? {
            out::wrote(&f);
        }
    }
    if args.check {
        let reference = compare::reference_for(scene, g);
        let stats = compare::error_stats(&frame.pixels, &reference, g);
        let stored = g
            .stored
            .as_ref()
            .map(|e| format!(" (on the G-buffer as stored: {})", e.variant.name()))
            .unwrap_or_default();
        say!(
            "float64 reference{stored}: max abs error {:.3e} over {} lit pixels, {} non-finite",
            stats.max_abs,
            stats.covered,
            stats.non_finite
        );
        let search = deferlight_verify::precision::Search::default().with_controls(controls);
        // The exact equation's bound: an approximate shader math is held to
        // it too, and fails by what it loses.
        let b = deferlight_verify::bounds::sampled_bound(
            (scene, deferlight::variant::ShaderMath::Exact),
            g,
            (&frame.pixels, &reference),
            (CHECK_SAMPLE, CHECK_WORST),
            &search,
        )?;
        let cut = if b.boundary_pixels > 0 {
            format!(
                " (beyond the cut-off allowances of {} pixels: {:.3e})",
                b.boundary_pixels, b.excess
            )
        } else {
            String::new()
        };
        let (tolerance, what) = match args.tolerance {
            Some(t) => (t, "--tolerance".to_string()),
            None => (
                b.search,
                format!(
                    "the portable bound, searched on {} pixels{}",
                    b.sampled,
                    if math == deferlight::variant::ShaderMath::Exact {
                        ""
                    } else {
                        ", of the exact shader math: the approximation's own error is not in it"
                    }
                ),
            ),
        };
        say!("tolerance {tolerance:.3e} ({what}){cut}");
        // A NaN excess (never expected: non-finite pixels fail below) fails too.
        let within = stats.non_finite == 0 && b.excess <= tolerance;
        out::set(
            "check",
            serde_json::json!({
                "passed": within,
                "max_abs": out::num(stats.max_abs),
                "lit_pixels": stats.covered,
                "non_finite": stats.non_finite,
                "tolerance": out::num(tolerance),
                "tolerance_from": if args.tolerance.is_some() { "--tolerance" } else { "portable_bound" },
                "portable_bound": out::num(b.search),
                "pixels_searched": b.sampled,
                "shader_math": deferlight::variant::MATH_NAMES
                    .iter()
                    .find(|(_, m)| *m == math)
                    .map(|(n, _)| *n),
                "stored_encoding": g.stored.as_ref().map(|e| e.variant.name()),
                "boundary_pixels": b.boundary_pixels,
                "error_beyond_cut_off_allowances": out::num(b.excess),
            }),
        );
        if stats.non_finite > 0 {
            bail!("--check: {} non-finite pixels", stats.non_finite);
        }
        if !within {
            bail!(
                "--check: max abs error {:.3e}{cut} beyond the tolerance {tolerance:.3e} ({what})",
                stats.max_abs
            );
        }
    }
    Ok(())
}

/// `--check`'s sample: about this many pixels, plus the worst on the device.
const CHECK_SAMPLE: usize = 2048;
const CHECK_WORST: usize = 64;

/// What the lighting pass writes: the 8 bits a PNG holds, unless the float
/// values are asked for (EXR, --check, --float-output).
fn output_precision(args: &RenderArgs) -> Result<OutputPrecision> {
    let png = output::OutputFormat::from_path(&args.output)? == output::OutputFormat::Png;
    Ok(if png && !args.check && !args.float_output {
        OutputPrecision::Unorm8
    } else {
        OutputPrecision::Float32
    })
}

/// The pass times of the last frame, and the many-light settings.
fn print_timings(t: &deferlight::renderer::PassTimings, scene: &Scene) {
    let ms = |v: Option<f64>| {
        v.map(|v| format!("{v:.3} ms"))
            .unwrap_or_else(|| "n/a".into())
    };
    out::set(
        "passes_ms",
        serde_json::json!({
            "gbuffer": t.gbuffer_ms.map(out::num),
            "cull": t.cull_ms.map(out::num),
            "lighting": t.shade_ms.map(out::num),
        }),
    );
    say!("gbuffer pass: {}", ms(t.gbuffer_ms));
    if t.cull_ms.is_some() {
        say!("culling pass: {}", ms(t.cull_ms));
    }
    say!("lighting pass: {}", ms(t.shade_ms));
    if let Some(m) = scene.many_lights {
        out::set(
            "many_lights",
            serde_json::json!({
                "culling": deferlight_lab::sweep::culling_name(m.culling),
                "epsilon": out::num(m.epsilon),
            }),
        );
        say!(
            "many-light mode: {:?} culling, cut-off epsilon {}",
            m.culling,
            m.epsilon
        );
    }
}

/// The frame as PNG or EXR, with the labels drawn on when there are any.
fn write_image(
    out: &Path,
    frame: &deferlight::renderer::Frame,
    scene: &Scene,
    labels: Option<&[deferlight_lab::labels::Label]>,
) -> Result<()> {
    match labels {
        None => {
            output::save_frame(out, frame).with_context(|| format!("writing {}", out.display()))?
        }
        Some(labels) => {
            let mut rgba = output::frame_bytes(frame);
            deferlight_lab::labels::draw(&mut rgba, scene, labels)?;
            let img = image::RgbaImage::from_raw(frame.width, frame.height, rgba)
                .context("image size")?;
            deferlight_lab::files::save_image(out, |w| img.write_to(w, image::ImageFormat::Png))
                .with_context(|| format!("writing {}", out.display()))?;
        }
    }
    out::wrote(out);
    Ok(())
}
