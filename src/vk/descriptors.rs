//! Descriptor helpers shared by every pass: layout bindings, pools, set
//! allocation and the writes that point a set's binding at a buffer, a texel
//! buffer view or images. Callers guarantee (as the `# Safety` sections of
//! their own functions say) that a set they write is not in use by a pending
//! submission.
use ash::vk;

use super::{Buffer, Context};
use crate::error::{Result, VkContext};

/// One layout binding of `count` descriptors of `ty`, visible to `stages`.
pub fn binding(
    index: u32,
    ty: vk::DescriptorType,
    count: u32,
    stages: vk::ShaderStageFlags,
) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(index)
        .descriptor_type(ty)
        .descriptor_count(count)
        .stage_flags(stages)
}

/// Creates a descriptor pool for `max_sets` sets holding `sizes`.
pub fn pool(
    ctx: &Context,
    name: &str,
    max_sets: u32,
    sizes: &[vk::DescriptorPoolSize],
) -> Result<vk::DescriptorPool> {
    let info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(max_sets)
        .pool_sizes(sizes);
    // SAFETY: valid device and create info.
    let pool =
        unsafe { ctx.device.create_descriptor_pool(&info, None) }.vk("vkCreateDescriptorPool")?;
    super::live::pool_created(pool);
    ctx.set_name(pool, name);
    Ok(pool)
}

/// Allocates one set of `layout` per entry of `layouts` from `pool`.
pub fn allocate(
    ctx: &Context,
    pool: vk::DescriptorPool,
    layouts: &[vk::DescriptorSetLayout],
) -> Result<Vec<vk::DescriptorSet>> {
    let info = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(pool)
        .set_layouts(layouts);
    // SAFETY: the caller sized the pool for these sets.
    let sets =
        unsafe { ctx.device.allocate_descriptor_sets(&info) }.vk("vkAllocateDescriptorSets")?;
    super::live::sets_allocated(pool, sets.len());
    Ok(sets)
}

/// Points `binding` of `set` at the whole of `buffer` (a uniform or storage buffer).
pub fn write_buffer(
    ctx: &Context,
    set: vk::DescriptorSet,
    binding: u32,
    ty: vk::DescriptorType,
    buffer: &Buffer,
) {
    let info = [vk::DescriptorBufferInfo {
        buffer: buffer.raw,
        offset: 0,
        range: vk::WHOLE_SIZE,
    }];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(ty)
        .buffer_info(&info);
    // SAFETY: the caller's set is not in use by a pending submission.
    unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
}

/// Points `binding` of `set` at the uniform texel buffer `view`.
pub fn write_texel_buffer(
    ctx: &Context,
    set: vk::DescriptorSet,
    binding: u32,
    view: vk::BufferView,
) {
    let views = [view];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
        .texel_buffer_view(&views);
    // SAFETY: the caller's set is not in use by a pending submission.
    unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
}

/// Points `binding` of `set` (descriptors `0..images.len()`) at `images`.
pub fn write_images(
    ctx: &Context,
    set: vk::DescriptorSet,
    binding: u32,
    ty: vk::DescriptorType,
    images: &[vk::DescriptorImageInfo],
) {
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(binding)
        .descriptor_type(ty)
        .image_info(images);
    // SAFETY: the caller's set is not in use by a pending submission.
    unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
}

/// Creates an RGBA32F view of the whole of `buffer` (a uniform texel buffer).
pub fn rgba32f_view(ctx: &Context, name: &str, buffer: &Buffer) -> Result<vk::BufferView> {
    let info = vk::BufferViewCreateInfo::default()
        .buffer(buffer.raw)
        .format(vk::Format::R32G32B32A32_SFLOAT)
        .offset(0)
        .range(vk::WHOLE_SIZE);
    // SAFETY: the caller created the buffer with UNIFORM_TEXEL_BUFFER usage.
    let view = unsafe { ctx.device.create_buffer_view(&info, None) }.vk("vkCreateBufferView")?;
    super::live::created(view);
    ctx.set_name(view, name);
    Ok(view)
}
