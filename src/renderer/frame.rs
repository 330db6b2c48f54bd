//! The frame, in one place: the GPU side of a renderer ([`Passes`]: targets,
//! G-buffer pass, culling pass (tiled mode), lighting pass, timestamps), built
//! before the renderer exists, and the frame's command sequence: the barriers
//! that start a frame, the G-buffer pass, the barrier to the compute passes,
//! the culling pass (tiled mode) and the lighting pass, with optional
//! timestamps around each pass. Both the blocking render and
//! [`super::Renderer::record`] record through [`record_frame`].
use ash::vk;

use super::cull::CullPass;
use super::features::Features;
use super::gbuffer::targets::Targets;
use super::gbuffer::GBufferPass;
use super::shade::ShadePass;
use crate::error::Result;
use crate::scene::Scene;
use crate::setup_timing::SetupClock;
use crate::vk::guard::{Destroy, Guard};
use crate::vk::sync::{transition, ImageTransition};
use crate::vk::timing::Timestamps;
use crate::vk::Context;

/// The GPU side of a renderer, built before the renderer exists.
pub(super) struct Passes {
    pub targets: Targets,
    pub gbuffer: GBufferPass,
    /// Tiled many-light mode's culling pass (on the lighting pass's layout).
    pub cull: Option<CullPass>,
    pub shade: ShadePass,
    pub timestamps: Option<Timestamps>,
}

impl Passes {
    /// Builds the targets and passes for `scene` at `extent`, accounting
    /// the setup's phases on `clock`; a failure destroys what was built.
    pub fn new(
        ctx: &Context,
        scene: &Scene,
        features: &Features,
        extent: vk::Extent2D,
        frames: usize,
        clock: &SetupClock,
    ) -> Result<Self> {
        // SAFETY (every guard): nothing is submitted with what is built here
        // before it is kept.
        let targets = unsafe { Guard::new(ctx, Targets::new(ctx, extent, features)?) };
        let gbuffer = GBufferPass::timed(ctx, scene, features, frames, clock)?;
        let gbuffer = unsafe { Guard::new(ctx, gbuffer) };
        let table = if features.layout.material_table {
            super::gbuffer::material_pairs(scene)
        } else {
            Vec::new()
        };
        let shade = ShadePass::timed(ctx, features, &table, frames, clock)?;
        let mut shade = unsafe { Guard::new(ctx, shade) };
        shade.bind_targets(&targets)?;
        let cull = match shade.tiled() {
            true => Some(CullPass::timed(ctx, features, &shade, frames, clock)?),
            false => None,
        };
        let cull = unsafe { Guard::new(ctx, cull) };
        let timestamps = Timestamps::new(ctx, 3)?;
        Ok(Passes {
            targets: targets.keep(),
            gbuffer: gbuffer.keep(),
            cull: cull.keep(),
            shade: shade.keep(),
            timestamps,
        })
    }

    /// Destroys everything, in reverse order of creation.
    ///
    /// # Safety
    /// Every frame recorded with the passes has completed.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe {
            if let Some(t) = self.timestamps {
                t.destroy(ctx);
            }
            if let Some(c) = self.cull {
                c.destroy(ctx);
            }
            self.shade.destroy(ctx);
            self.gbuffer.destroy(ctx);
            self.targets.destroy(ctx);
        }
    }
}

impl Destroy for Passes {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for Targets {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for GBufferPass {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for ShadePass {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for CullPass {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

/// Records one frame of frame slot `slot` into `cmd`. With `timed`, the
/// query pool is reset and each pass is timed (the culling span is written
/// in every mode, empty without culling, so every query is available).
///
/// # Safety
/// `cmd` is recording, outside a render pass, on the context's device; the
/// passes were updated for `slot` since the slot's last frame; `targets` are
/// the ones the lighting pass is bound to; the submission completes before
/// the slot is updated again or any of these is destroyed.
pub(super) unsafe fn record_frame(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    slot: usize,
    passes: &Passes,
    timed: bool,
) {
    let Passes {
        targets,
        gbuffer: gb,
        cull,
        shade,
        timestamps: stamps,
    } = passes;
    let stamps = stamps.as_ref().filter(|_| timed);
    let extent = targets.extent;
    let stamp = |pass: u32, end: bool| {
        if let Some(ts) = stamps {
            // SAFETY: `cmd` is recording on the pool's device; the pool was
            // reset below, before the first write.
            unsafe { ts.write(ctx, cmd, pass, end) };
        }
    };
    if let Some(ts) = stamps {
        // SAFETY: as this function's contract says (the previous frame that
        // used the pool completed).
        unsafe { ts.reset(ctx, cmd) };
    }
    // SAFETY: as this function's contract says.
    unsafe { transition(ctx, cmd, &begin_frame_transitions(targets)) };
    stamp(0, false);
    // SAFETY: as this function's contract says; the transitions above put
    // the targets in the layouts the G-buffer pass documents.
    unsafe { gb.record(ctx, cmd, slot, targets) };
    stamp(0, true);
    // SAFETY: as this function's contract says.
    unsafe { transition(ctx, cmd, &gbuffer_to_sampled(targets)) };
    stamp(1, false);
    if let Some(cull) = cull {
        // SAFETY: as this function's contract says; the barrier above made
        // the G-buffer and depth writes visible to the compute passes.
        unsafe { cull.record(ctx, cmd, shade, slot, extent) };
    }
    stamp(1, true);
    stamp(2, false);
    // SAFETY: as above; the culling pass was recorded just before.
    unsafe { shade.record(ctx, cmd, slot, extent) };
    stamp(2, true);
}

fn begin_frame_transitions(t: &Targets) -> Vec<ImageTransition> {
    let mut list: Vec<ImageTransition> = t
        .gbuffer
        .iter()
        .map(|img| ImageTransition {
            image: img.raw,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            // Whatever used these images before (the previous frame's lighting
            // pass, a caller's read-back or blit) finishes first.
            src_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
            src_access: vk::AccessFlags2::NONE,
            dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        })
        .collect();
    list.push(ImageTransition {
        image: t.depth.raw,
        aspect: vk::ImageAspectFlags::DEPTH,
        old_layout: vk::ImageLayout::UNDEFINED,
        new_layout: vk::ImageLayout::ATTACHMENT_OPTIMAL,
        // The previous frame's depth test and (with positions from depth) its
        // lighting pass, or any use by the caller.
        src_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        src_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        dst_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
    });
    list.push(ImageTransition {
        image: t.output.raw,
        aspect: vk::ImageAspectFlags::COLOR,
        old_layout: vk::ImageLayout::UNDEFINED,
        new_layout: vk::ImageLayout::GENERAL,
        // The previous frame's lighting pass wrote it (write after write); a
        // caller may have read it in any stage.
        src_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        src_access: vk::AccessFlags2::SHADER_STORAGE_WRITE,
        dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
        dst_access: vk::AccessFlags2::SHADER_STORAGE_WRITE,
    });
    list
}

fn gbuffer_to_sampled(t: &Targets) -> Vec<ImageTransition> {
    let (read_layout, read_access) = t.gbuffer_read_layout();
    let mut list: Vec<ImageTransition> = t
        .gbuffer
        .iter()
        .map(|img| ImageTransition {
            image: img.raw,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            new_layout: read_layout,
            src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
            dst_access: read_access,
        })
        .collect();
    list.push(ImageTransition {
        image: t.depth.raw,
        aspect: vk::ImageAspectFlags::DEPTH,
        old_layout: vk::ImageLayout::ATTACHMENT_OPTIMAL,
        new_layout: vk::ImageLayout::READ_ONLY_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        src_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
        dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
    });
    list
}
