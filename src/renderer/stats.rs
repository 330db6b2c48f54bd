//! What a device's shader compiler makes of the pipelines a renderer
//! builds: the statistics of `VK_KHR_pipeline_executable_properties`
//! (registers, spills, scratch, waves, instruction counts and, on RADV, ACO's
//! latency and throughput estimates) and the ISA text, per pipeline.
//!
//! [`renderer_pipelines`] builds, on a [`Context::for_statistics`] context,
//! exactly the pipelines [`super::Renderer::with_config`] would build for a
//! scene on that device (the same features, defines, SPIR-V and layouts,
//! through the same code: `GBufferPass`, `ShadePass` and `CullPass` build
//! their layouts and pipelines and stop before any descriptor set or
//! memory), reads their statistics and destroys them. That is what a
//! compile-only device allows: RADV's null device (`RADV_FORCE_FAMILY`
//! without an AMD GPU) compiles with AMD's production compiler but has no
//! memory. These are compiler statistics and static estimates, not run
//! times.
use ash::vk;

use super::cull::CullPass;
use super::features::{DeviceClass, Features};
use super::gbuffer::GBufferPass;
use super::shade::ShadePass;
use super::RendererConfig;
use crate::error::{Error, Result, VkContext};
use crate::lighting::Culling;
use crate::scene::Scene;
use crate::vk::guard::Guard;
use crate::vk::Context;

/// One statistic's value, as the driver types it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StatValue {
    /// A yes/no statistic.
    Bool(bool),
    /// A signed count.
    Int(i64),
    /// An unsigned count (registers, instructions, bytes).
    Uint(u64),
    /// An estimate.
    Float(f64),
}

impl StatValue {
    /// The value as a number (a bool as 0 or 1).
    pub fn as_f64(self) -> f64 {
        match self {
            StatValue::Bool(b) => b as u8 as f64,
            StatValue::Int(v) => v as f64,
            StatValue::Uint(v) => v as f64,
            StatValue::Float(v) => v,
        }
    }
}

impl std::fmt::Display for StatValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StatValue::Bool(b) => write!(f, "{b}"),
            StatValue::Int(v) => write!(f, "{v}"),
            StatValue::Uint(v) => write!(f, "{v}"),
            StatValue::Float(v) => write!(f, "{v}"),
        }
    }
}

/// One statistic of an executable.
#[derive(Clone, Debug, PartialEq)]
pub struct Statistic {
    /// The driver's name ("VGPRs", "Spilled SGPRs", "Inverse Throughput").
    pub name: String,
    /// The driver's description of it.
    pub description: String,
    /// Its value.
    pub value: StatValue,
}

/// One executable of a pipeline (a shader stage as the driver compiled it).
#[derive(Clone, Debug, PartialEq)]
pub struct Executable {
    /// The driver's name ("Compute Shader", "Vertex Shader").
    pub name: String,
    /// The subgroup (wave) size it was compiled for.
    pub subgroup_size: u32,
    /// Its statistics, in the driver's order.
    pub statistics: Vec<Statistic>,
    /// Its internal representations by name (ISA text), when asked for.
    pub representations: Vec<(String, String)>,
}

impl Executable {
    /// The statistic called `name`, if the driver reports it.
    pub fn get(&self, name: &str) -> Option<StatValue> {
        self.statistics
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.value)
    }
}

/// The statistics of one pipeline a renderer builds.
#[derive(Clone, Debug, PartialEq)]
pub struct PipelineStats {
    /// Which pipeline: "G-buffer (triangles)", "culling (tiles)",
    /// "lighting", "lighting (long lists)", ...
    pub pipeline: &'static str,
    /// Its executables.
    pub executables: Vec<Executable>,
}

/// The pipelines of one renderer configuration on one device.
#[derive(Clone, Debug, PartialEq)]
pub struct RendererStats {
    /// The device class the lighting pass was shaped for.
    pub device_class: DeviceClass,
    /// Each pipeline's statistics, in the frame's order.
    pub pipelines: Vec<PipelineStats>,
}

/// Builds the pipelines a renderer of `scene` with `config` would build on
/// `ctx`'s device, reads their statistics (and, with `isa`, their internal
/// representations) and destroys them. `ctx` must come from
/// [`Context::for_statistics`] (an [`Error::Unsupported`] otherwise).
pub fn renderer_pipelines(
    ctx: &Context,
    scene: &Scene,
    config: &RendererConfig,
    isa: bool,
) -> Result<RendererStats> {
    if !ctx.captures_statistics() {
        return Err(Error::Unsupported(
            "pipeline statistics need a context from Context::for_statistics".into(),
        ));
    }
    let features = Features::for_renderer(
        scene,
        config,
        DeviceClass::of(ctx),
        super::features::FloatControls::of(ctx),
    )?;
    // SAFETY (every guard): nothing is ever submitted with these pipelines.
    let gbuffer = unsafe { Guard::new(ctx, GBufferPass::pipelines_only(ctx, scene, &features)?) };
    let shade = unsafe { Guard::new(ctx, ShadePass::pipelines_only(ctx, &features)?) };
    let cull = match features.permutation.many {
        Some(Culling::Tiled) => Some(CullPass::for_features(ctx, &features, &shade, 1)?),
        _ => None,
    };
    let cull = unsafe { Guard::new(ctx, cull) };
    let mut named = gbuffer.pipelines();
    if let Some(c) = cull.as_ref() {
        named.extend(c.pipelines());
    }
    named.extend(shade.pipelines());
    let loader = ash::khr::pipeline_executable_properties::Device::new(&ctx.instance, &ctx.device);
    let pipelines = named
        .into_iter()
        .map(|(name, pipeline)| {
            Ok(PipelineStats {
                pipeline: name,
                executables: executables(&loader, pipeline, isa)?,
            })
        })
        .collect::<Result<_>>()?;
    Ok(RendererStats {
        device_class: features.device_class,
        pipelines,
    })
}

/// The executables of `pipeline` with their statistics.
fn executables(
    loader: &ash::khr::pipeline_executable_properties::Device,
    pipeline: vk::Pipeline,
    isa: bool,
) -> Result<Vec<Executable>> {
    let info = vk::PipelineInfoKHR::default().pipeline(pipeline);
    // SAFETY: `pipeline` was created on the loader's device with
    // CAPTURE_STATISTICS (Context::for_statistics).
    let props = unsafe { loader.get_pipeline_executable_properties(&info) }
        .vk("vkGetPipelineExecutablePropertiesKHR")?;
    let mut out = Vec::new();
    for (index, p) in props.iter().enumerate() {
        let exec = vk::PipelineExecutableInfoKHR::default()
            .pipeline(pipeline)
            .executable_index(index as u32);
        // SAFETY: as above; `index` is one of the pipeline's executables.
        let stats = unsafe { loader.get_pipeline_executable_statistics(&exec) }
            .vk("vkGetPipelineExecutableStatisticsKHR")?;
        let representations = match isa {
            true => representations(loader, &exec)?,
            false => Vec::new(),
        };
        out.push(Executable {
            name: c_text(p.name_as_c_str()),
            subgroup_size: p.subgroup_size,
            statistics: stats.iter().map(statistic).collect(),
            representations,
        });
    }
    Ok(out)
}

fn statistic(s: &vk::PipelineExecutableStatisticKHR) -> Statistic {
    // SAFETY: `format` says which member of the union the driver wrote.
    let value = unsafe {
        match s.format {
            vk::PipelineExecutableStatisticFormatKHR::BOOL32 => StatValue::Bool(s.value.b32 != 0),
            vk::PipelineExecutableStatisticFormatKHR::INT64 => StatValue::Int(s.value.i64),
            vk::PipelineExecutableStatisticFormatKHR::FLOAT64 => StatValue::Float(s.value.f64),
            _ => StatValue::Uint(s.value.u64),
        }
    };
    Statistic {
        name: c_text(s.name_as_c_str()),
        description: c_text(s.description_as_c_str()),
        value,
    }
}

/// The internal representations (ISA text) of one executable: sizes first,
/// then the text into buffers of those sizes.
fn representations(
    loader: &ash::khr::pipeline_executable_properties::Device,
    exec: &vk::PipelineExecutableInfoKHR,
) -> Result<Vec<(String, String)>> {
    // SAFETY: as in `executables`; the first call only fills the sizes.
    let mut reps = unsafe { loader.get_pipeline_executable_internal_representations(exec) }
        .vk("vkGetPipelineExecutableInternalRepresentationsKHR")?;
    let mut buffers: Vec<Vec<u8>> = reps.iter().map(|r| vec![0u8; r.data_size]).collect();
    for (r, b) in reps.iter_mut().zip(&mut buffers) {
        r.p_data = b.as_mut_ptr().cast();
    }
    let mut count = reps.len() as u32;
    // SAFETY: `reps` holds `count` structs whose p_data point at buffers of
    // their data_size bytes, alive until the call returns.
    unsafe {
        (loader
            .fp()
            .get_pipeline_executable_internal_representations_khr)(
            loader.device(),
            exec,
            &mut count,
            reps.as_mut_ptr(),
        )
    }
    .result()
    .vk("vkGetPipelineExecutableInternalRepresentationsKHR")?;
    Ok(reps
        .iter()
        .zip(&buffers)
        .take(count as usize)
        .map(|(r, b)| {
            let len = r.data_size.min(b.len());
            let text = String::from_utf8_lossy(&b[..len]);
            (
                c_text(r.name_as_c_str()),
                text.trim_end_matches('\0').to_string(),
            )
        })
        .collect())
}

fn c_text(s: std::result::Result<&std::ffi::CStr, std::ffi::FromBytesUntilNulError>) -> String {
    s.map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
