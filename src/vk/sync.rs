//! synchronization2 barriers: one helper for image layout transitions.
use ash::vk;

use super::Context;

/// One image layout transition with its stages and accesses.
#[derive(Clone, Copy, Debug)]
pub struct ImageTransition {
    /// The image.
    pub image: vk::Image,
    /// Its aspect (color or depth).
    pub aspect: vk::ImageAspectFlags,
    /// Layout before.
    pub old_layout: vk::ImageLayout,
    /// Layout after.
    pub new_layout: vk::ImageLayout,
    /// Stages that wrote or read before.
    pub src_stage: vk::PipelineStageFlags2,
    /// Accesses to make available.
    pub src_access: vk::AccessFlags2,
    /// Stages that use the image after.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses after.
    pub dst_access: vk::AccessFlags2,
}

/// Records all `transitions` as one `vkCmdPipelineBarrier2`.
///
/// # Safety
/// `cmd` is a command buffer of `ctx`'s device in the recording state, and
/// the images are that device's, alive until the submission completes.
pub unsafe fn transition(ctx: &Context, cmd: vk::CommandBuffer, transitions: &[ImageTransition]) {
    let barriers: Vec<vk::ImageMemoryBarrier2> = transitions
        .iter()
        .map(|t| {
            vk::ImageMemoryBarrier2::default()
                .image(t.image)
                .old_layout(t.old_layout)
                .new_layout(t.new_layout)
                .src_stage_mask(t.src_stage)
                .src_access_mask(t.src_access)
                .dst_stage_mask(t.dst_stage)
                .dst_access_mask(t.dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .subresource_range(super::full_range(t.aspect))
        })
        .collect();
    let dep = vk::DependencyInfo::default().image_memory_barriers(&barriers);
    // SAFETY: as this function's contract says.
    unsafe { ctx.device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// A global memory barrier (e.g. transfer writes before host reads).
///
/// # Safety
/// `cmd` is a command buffer of `ctx`'s device in the recording state.
pub unsafe fn memory_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: as this function's contract says.
    unsafe { ctx.device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Copies recorded before become visible to host reads after the fence: the
/// last command of every read-back.
///
/// # Safety
/// `cmd` is a command buffer of `ctx`'s device in the recording state.
pub unsafe fn copies_to_host(ctx: &Context, cmd: vk::CommandBuffer) {
    let copy = (
        vk::PipelineStageFlags2::COPY,
        vk::AccessFlags2::TRANSFER_WRITE,
    );
    let host = (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ);
    // SAFETY: as this function's contract says.
    unsafe { memory_barrier(ctx, cmd, copy, host) };
}
