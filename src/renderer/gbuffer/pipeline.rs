//! The G-buffer pass's pipeline: descriptor set layouts (set 0: uniforms and
//! materials; set 1: the base color texture), push constants, and the graphics
//! pipelines for dynamic rendering into the exact G-buffer: one for
//! triangles, and one each for lines and points where the scene has them.
use ash::vk;

use super::targets::DEPTH_FORMAT;
use crate::error::{Result, VkContext};
use crate::gpu_types::{DrawConstants, Vertex};
use crate::renderer::features::Features;
use crate::scene::Topology;
use crate::setup_timing::{Phase, SetupClock};
use crate::shader_defs::{BINDING_GBUF_GLOBALS, BINDING_GBUF_MATERIALS, BINDING_GBUF_TEXTURE};
use crate::vk::descriptors::binding;
use crate::vk::guard::Guard;
use crate::vk::pipeline::{pipeline_layout, set_layout};
use crate::vk::{shader_module, Context};

/// The pipeline objects; each handle is null until created, so a partly built
/// value can be destroyed.
#[derive(Default)]
pub struct PipelineParts {
    /// Set 0 and set 1 layouts.
    pub set_layouts: [vk::DescriptorSetLayout; 2],
    /// The pipeline layout.
    pub layout: vk::PipelineLayout,
    /// The graphics pipelines: triangles, lines, points (null where the
    /// scene has none of a kind; triangles always built).
    pub pipelines: [vk::Pipeline; 3],
}

impl PipelineParts {
    /// The pipeline that draws `topology`.
    pub fn pipeline(&self, topology: Topology) -> vk::Pipeline {
        self.pipelines[topology_slot(topology)]
    }
}

fn topology_slot(t: Topology) -> usize {
    match t {
        Topology::Triangles => 0,
        Topology::Lines => 1,
        Topology::Points => 2,
    }
}

impl PipelineParts {
    /// Destroys whatever was created (null handles are skipped by Vulkan).
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe {
            for p in self.pipelines {
                crate::vk::live::destroyed(p);
                ctx.device.destroy_pipeline(p, None);
            }
            ctx.device.destroy_pipeline_layout(self.layout, None);
            for l in self.set_layouts {
                ctx.device.destroy_descriptor_set_layout(l, None);
            }
        }
    }
}

/// Creates the layouts and the pipelines into `parts`, one object at a
/// time: triangles, and `lines` and `points` where the scene draws them.
pub fn create_pipeline(
    ctx: &Context,
    parts: &mut PipelineParts,
    features: &Features,
    [lines, points]: [bool; 2],
    clock: &SetupClock,
) -> Result<()> {
    let frag_vert = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let frag = vk::ShaderStageFlags::FRAGMENT;
    let set0 = [
        binding(
            BINDING_GBUF_GLOBALS,
            vk::DescriptorType::UNIFORM_BUFFER,
            1,
            frag_vert,
        ),
        // Read by the vertex stage, passed to the fragment stage flat.
        binding(
            BINDING_GBUF_MATERIALS,
            vk::DescriptorType::STORAGE_BUFFER,
            1,
            vk::ShaderStageFlags::VERTEX,
        ),
    ];
    let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
    let set1 = [binding(BINDING_GBUF_TEXTURE, sampled, 1, frag)];
    for (k, bindings) in [&set0[..], &set1[..]].into_iter().enumerate() {
        parts.set_layouts[k] = set_layout(ctx, &format!("gbuffer.set{k}"), bindings)?;
    }
    let push = [vk::PushConstantRange {
        stage_flags: frag_vert,
        offset: 0,
        size: std::mem::size_of::<DrawConstants>() as u32,
    }];
    parts.layout = pipeline_layout(ctx, "gbuffer.layout", &parts.set_layouts, &push)?;
    let defines = features.defines();
    let module = |name: &str, words: &[u32]| {
        clock.measure(Phase::PipelineCreation, || shader_module(ctx, name, words))
    };
    let vert = module("gbuffer.vert", &clock.spirv(ctx, "gbuffer.vert", &defines)?)?;
    // SAFETY (both guards): the modules are no longer needed once the
    // pipelines exist, or when building them failed.
    let vert = unsafe { Guard::new(ctx, vert) };
    // A measurement floor draws depth only: no fragment shader, no colors.
    let depth_only = features.depth_only();
    let frag = if depth_only {
        Ok(vk::ShaderModule::null())
    } else {
        clock
            .spirv(ctx, "gbuffer.frag", &defines)
            .and_then(|w| module("gbuffer.frag", &w))
    };
    let frag = unsafe { Guard::new(ctx, frag?) };
    let formats: Vec<vk::Format> = if depth_only {
        Vec::new()
    } else {
        features
            .channels()
            .iter()
            .map(|c| features.format(*c))
            .collect()
    };
    build_topologies(
        ctx,
        parts,
        [*vert, *frag],
        &formats,
        &defines,
        [lines, points],
        clock,
    )
}

/// The triangle pipeline, then the line and point pipelines asked for (the
/// point pipeline's vertex stage writes a point size of 1, `GB_POINTS`).
fn build_topologies(
    ctx: &Context,
    parts: &mut PipelineParts,
    [vert, frag]: [vk::ShaderModule; 2],
    formats: &[vk::Format],
    defines: &[(String, String)],
    [lines, points]: [bool; 2],
    clock: &SetupClock,
) -> Result<()> {
    let layout = parts.layout;
    let build = |vert, topology| {
        clock.measure(Phase::PipelineCreation, || {
            build_graphics_pipeline(ctx, layout, vert, frag, formats, topology)
        })
    };
    parts.pipelines[0] = build(vert, vk::PrimitiveTopology::TRIANGLE_LIST)?;
    ctx.set_name(parts.pipelines[0], "gbuffer");
    if lines {
        parts.pipelines[1] = build(vert, vk::PrimitiveTopology::LINE_LIST)?;
        ctx.set_name(parts.pipelines[1], "gbuffer.lines");
    }
    if points {
        let mut defines = defines.to_vec();
        defines.push(("GB_POINTS".into(), "1".into()));
        let words = clock.spirv(ctx, "gbuffer.vert", &defines)?;
        let point_vert = clock.measure(Phase::PipelineCreation, || {
            shader_module(ctx, "gbuffer.vert (points)", &words)
        })?;
        let pipeline = build(point_vert, vk::PrimitiveTopology::POINT_LIST);
        // SAFETY: the module is no longer needed once the pipeline exists.
        unsafe { ctx.device.destroy_shader_module(point_vert, None) };
        parts.pipelines[2] = pipeline?;
        ctx.set_name(parts.pipelines[2], "gbuffer.points");
    }
    Ok(())
}

/// The graphics pipeline; a null `frag` builds it without a fragment stage.
fn build_graphics_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    vert: vk::ShaderModule,
    frag: vk::ShaderModule,
    formats: &[vk::Format],
    topology: vk::PrimitiveTopology,
) -> Result<vk::Pipeline> {
    let all_stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main"),
    ];
    let stages = if frag == vk::ShaderModule::null() {
        &all_stages[..1]
    } else {
        &all_stages[..]
    };
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attr = |location, format, offset| vk::VertexInputAttributeDescription {
        location,
        binding: 0,
        format,
        offset,
    };
    let attributes = [
        attr(0, vk::Format::R32G32B32_SFLOAT, 0),
        attr(1, vk::Format::R32G32B32_SFLOAT, 12),
        attr(2, vk::Format::R32G32B32A32_SFLOAT, 24),
        attr(3, vk::Format::R32G32_SFLOAT, 40),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(topology);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::LESS);
    let blend_one = vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA);
    let blends = vec![blend_one; formats.len()];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blends);
    let dynamic = [
        vk::DynamicState::VIEWPORT,
        vk::DynamicState::SCISSOR,
        vk::DynamicState::CULL_MODE,
        vk::DynamicState::FRONT_FACE,
    ];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic);
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(formats)
        .depth_attachment_format(DEPTH_FORMAT);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .flags(ctx.pipeline_flags())
        .stages(stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every pointer in `info` lives until the call returns.
    let pipelines = unsafe {
        ctx.device
            .create_graphics_pipelines(ctx.pipeline_cache, &[info], None)
    }
    .map_err(|(_, r)| r)
    .vk("vkCreateGraphicsPipelines")?;
    crate::vk::live::created(pipelines[0]);
    Ok(pipelines[0])
}
