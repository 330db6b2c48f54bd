//! The lighting pass alone, run on a G-buffer the host gives (one surface
//! point per pixel): how external test vectors and cases no raster pass
//! produces are checked. Only with the `host-gbuffer` feature, which the
//! verification crate turns on; an engine's build leaves it out.
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::features::FloatControls;
use super::gbuffer::data::GBufferData;
use super::gbuffer::targets::Targets;
use super::output::readback::{plane_bytes, plane_region, record_readback, split_planes};
use super::shade::{ShadeInputs, ShadePass};
use crate::error::{Error, Result};
use crate::lighting::LightingParams;
use crate::vk::guard::Guard;
use crate::vk::sync::{transition, ImageTransition};
use crate::vk::{Buffer, Context, Image};

/// Runs only the lighting pass on a G-buffer given by the host and returns the
/// lit pixels (blocking). The G-buffer uses the exact layout. The pass
/// declares every float control the device supports, as a renderer on it
/// would.
pub fn shade_gbuffer(
    ctx: &Context,
    params: &LightingParams,
    data: &GBufferData,
) -> Result<Vec<[f32; 4]>> {
    shade_gbuffer_with(ctx, params, data, FloatControls::of(ctx))
}

/// [`shade_gbuffer`] with the lighting pass declaring `controls` (which the
/// device must support).
pub fn shade_gbuffer_with(
    ctx: &Context,
    params: &LightingParams,
    data: &GBufferData,
    controls: FloatControls,
) -> Result<Vec<[f32; 4]>> {
    let extent = vk::Extent2D {
        width: data.width,
        height: data.height,
    };
    let n = data.width as usize * data.height as usize;
    if data.channels != super::features::ALL_CHANNELS
        || data.table.is_some()
        || data.attachments.len() != data.channels.len()
        || data.attachments.iter().any(|a| a.len() != n)
    {
        return Err(Error::invalid(
            "data",
            "a host G-buffer uses the exact layout (GBufferData::from_points) and one value per pixel",
        ));
    }
    // Shaped for this device, as a renderer on it would be.
    let features = super::features::Features::general()
        .with_device_class(super::features::DeviceClass::of(ctx))
        .with_float_controls(controls);
    // SAFETY (both guards): shade_with waits for its one submission.
    let targets = unsafe { Guard::new(ctx, Targets::new(ctx, extent, &features)?) };
    let mut pass = unsafe { Guard::new(ctx, ShadePass::new(ctx, &features, &[])?) };
    shade_with(ctx, &mut pass, &targets, params, data)
}

fn shade_with(
    ctx: &Context,
    pass: &mut ShadePass,
    targets: &Targets,
    params: &LightingParams,
    data: &GBufferData,
) -> Result<Vec<[f32; 4]>> {
    let extent = targets.extent;
    pass.bind_targets(targets)?;
    let inputs = ShadeInputs {
        params,
        epsilon: 0.0,
        extent,
        inv_projection: glam::Mat4::IDENTITY.to_cols_array(),
    };
    // SAFETY: nothing was submitted with the pass yet; the targets outlive it.
    unsafe { pass.update(ctx, 0, &inputs) }?;
    let upload_bytes: Vec<u8> = data
        .attachments
        .iter()
        .flat_map(|a| bytemuck::cast_slice::<_, u8>(a).to_vec())
        .collect();
    let upload = Buffer::with_data(
        ctx,
        "gbuffer.upload",
        &upload_bytes,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    // SAFETY (both guards): the one submission that uses the buffers is
    // waited for (`submit_and_wait`).
    let upload = unsafe { Guard::new(ctx, upload) };
    let readback = Buffer::new(
        ctx,
        "shade.readback",
        extent.width as u64 * extent.height as u64 * 16,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    let readback = unsafe { Guard::new(ctx, readback) };
    ctx.submit_and_wait(|cmd| {
        // SAFETY: `cmd` is recording; the upload leaves the G-buffer
        // sampled and the output in GENERAL, which the lighting pass and
        // the read-back expect; the buffers and targets outlive the
        // submission, which is waited for.
        unsafe {
            record_upload(ctx, cmd, &upload, targets);
            pass.record(ctx, cmd, 0, extent);
            record_readback(
                ctx,
                cmd,
                &[(&targets.output, vk::ImageLayout::GENERAL)],
                &readback,
            );
        }
        Ok(())
    })?;
    split_planes(&readback, extent, 1).map(|mut p| p.remove(0))
}

/// Records the copy of `upload` into the G-buffer planes and the transitions
/// around it (the G-buffer to its read layout, the output to `GENERAL`).
///
/// # Safety
/// `cmd` is recording on `ctx`'s device, outside a render pass; `upload`
/// holds every plane; both stay alive until the submission completes.
unsafe fn record_upload(ctx: &Context, cmd: vk::CommandBuffer, upload: &Buffer, targets: &Targets) {
    let to = |img: &Image,
              old,
              new,
              src: (vk::PipelineStageFlags2, vk::AccessFlags2),
              dst: (vk::PipelineStageFlags2, vk::AccessFlags2)| {
        ImageTransition {
            image: img.raw,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: old,
            new_layout: new,
            src_stage: src.0,
            src_access: src.1,
            dst_stage: dst.0,
            dst_access: dst.1,
        }
    };
    let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    let copy_write = (
        vk::PipelineStageFlags2::COPY,
        vk::AccessFlags2::TRANSFER_WRITE,
    );
    let before: Vec<_> = targets
        .gbuffer
        .iter()
        .map(|img| {
            to(
                img,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                none,
                copy_write,
            )
        })
        .chain(std::iter::once(to(
            &targets.output,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::GENERAL,
            none,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
        )))
        .collect();
    // SAFETY: as this function's contract says.
    unsafe { transition(ctx, cmd, &before) };
    let mut offset = 0;
    for img in &targets.gbuffer {
        let region = plane_region(offset, img);
        offset += plane_bytes(img);
        // SAFETY: `cmd` is recording; the buffer holds every plane.
        unsafe {
            ctx.device.cmd_copy_buffer_to_image(
                cmd,
                upload.raw,
                img.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }
    let (read_layout, read_access) = targets.gbuffer_read_layout();
    let after: Vec<_> = targets
        .gbuffer
        .iter()
        .map(|img| {
            to(
                img,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                read_layout,
                copy_write,
                (vk::PipelineStageFlags2::COMPUTE_SHADER, read_access),
            )
        })
        .collect();
    // SAFETY: as this function's contract says.
    unsafe { transition(ctx, cmd, &after) };
}
