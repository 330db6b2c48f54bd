//! Pipeline objects shared by every pass: descriptor set layouts, pipeline
//! layouts and compute pipelines, each created, named and returned (or an
//! error naming the Vulkan call).
use ash::vk;

use super::Context;
use crate::error::{Result, VkContext};

/// Creates a descriptor set layout of `bindings`, named `name`.
pub fn set_layout(
    ctx: &Context,
    name: &str,
    bindings: &[vk::DescriptorSetLayoutBinding],
) -> Result<vk::DescriptorSetLayout> {
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
    // SAFETY: valid device and create info.
    let layout = unsafe { ctx.device.create_descriptor_set_layout(&info, None) }
        .vk("vkCreateDescriptorSetLayout")?;
    ctx.set_name(layout, name);
    Ok(layout)
}

/// Creates a pipeline layout of `set_layouts` and `push` constant ranges.
pub fn pipeline_layout(
    ctx: &Context,
    name: &str,
    set_layouts: &[vk::DescriptorSetLayout],
    push: &[vk::PushConstantRange],
) -> Result<vk::PipelineLayout> {
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(set_layouts)
        .push_constant_ranges(push);
    // SAFETY: valid device and create info; the set layouts are alive.
    let layout =
        unsafe { ctx.device.create_pipeline_layout(&info, None) }.vk("vkCreatePipelineLayout")?;
    ctx.set_name(layout, name);
    Ok(layout)
}

/// Creates a compute pipeline from SPIR-V `spirv` (entry point `main`) with
/// `layout`, through the context's pipeline cache; named `name`.
pub fn compute_pipeline(
    ctx: &Context,
    name: &str,
    spirv: &[u32],
    layout: vk::PipelineLayout,
) -> Result<vk::Pipeline> {
    let module = super::shader_module(ctx, name, spirv)?;
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main");
    let info = vk::ComputePipelineCreateInfo::default()
        .stage(stage)
        .layout(layout)
        .flags(ctx.pipeline_flags());
    // SAFETY: valid device, module and layout.
    let pipeline = unsafe {
        ctx.device
            .create_compute_pipelines(ctx.pipeline_cache, &[info], None)
    }
    .map_err(|(_, r)| r)
    .vk("vkCreateComputePipelines");
    // SAFETY: the module is no longer needed once the pipeline exists.
    unsafe { ctx.device.destroy_shader_module(module, None) };
    let pipeline = pipeline?[0];
    super::live::created(pipeline);
    ctx.set_name(pipeline, name);
    Ok(pipeline)
}
