//! Host side of the G-buffer: read-back of images into a host buffer, and the
//! lighting pass run on a G-buffer uploaded from the host (one surface point
//! per pixel), which is how external test vectors are checked.
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::gbuffer_data::GBufferData;
use super::shade::{LightingPass, ShadeInputs};
use super::targets::Targets;
use crate::error::{Error, Result};
use crate::lighting::LightingParams;
use crate::vk::sync::{copies_to_host, transition, ImageTransition};
use crate::vk::{Buffer, Context, Image, RetireQueue};

/// Records copies of `images` (RGBA32F or RGBA8; each with the layout it is in and
/// the stage and access that last wrote it, e.g. `GENERAL` after a compute
/// write or `SHADER_READ_ONLY_OPTIMAL` after sampling) into consecutive planes
/// of `buffer` (each [`plane_bytes`] long, tightly packed), then makes them
/// visible to the host. The images are left in
/// `TRANSFER_SRC_OPTIMAL`.
pub fn record_readback(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    images: &[(&Image, vk::ImageLayout)],
    buffer: &Buffer,
) {
    let to_src: Vec<ImageTransition> = images
        .iter()
        .map(|(img, layout)| ImageTransition {
            image: img.raw,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: *layout,
            new_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            src_stage: vk::PipelineStageFlags2::COMPUTE_SHADER
                | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            src_access: vk::AccessFlags2::SHADER_STORAGE_WRITE
                | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            dst_stage: vk::PipelineStageFlags2::COPY,
            dst_access: vk::AccessFlags2::TRANSFER_READ,
        })
        .collect();
    transition(ctx, cmd, &to_src);
    let mut offset = 0;
    for (img, _) in images {
        let region = plane_region(offset, img);
        offset += plane_bytes(img);
        // SAFETY: `cmd` is recording; the buffer holds every plane.
        unsafe {
            ctx.device.cmd_copy_image_to_buffer(
                cmd,
                img.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &[region],
            )
        };
    }
    copies_to_host(ctx, cmd);
}

/// Splits a read-back buffer into `count` RGBA32F planes of `extent`.
pub fn split_planes(
    buffer: &Buffer,
    extent: vk::Extent2D,
    count: usize,
) -> Result<Vec<Vec<[f32; 4]>>> {
    let n = extent.width as usize * extent.height as usize;
    decode_f32_planes(buffer.read()?, n, count)
}

/// `count` consecutive RGBA32F planes of `n` pixels from the start of `bytes`.
pub fn decode_f32_planes(bytes: &[u8], n: usize, count: usize) -> Result<Vec<Vec<[f32; 4]>>> {
    if bytes.len() < count * n * 16 {
        return Err(Error::Request("read-back buffer too small".into()));
    }
    Ok((0..count)
        .map(|p| {
            bytes[p * n * 16..(p + 1) * n * 16]
                .chunks_exact(16)
                .map(|c| {
                    let f = |k: usize| {
                        f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]])
                    };
                    [f(0), f(1), f(2), f(3)]
                })
                .collect()
        })
        .collect())
}

/// Bytes per texel of the formats read back (RGBA32F and RGBA8).
pub fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R8G8B8A8_UNORM => 4,
        _ => 16,
    }
}

/// Bytes of `img` as one tightly packed plane of a read-back buffer.
pub fn plane_bytes(img: &Image) -> u64 {
    plane_span(img.extent.width as u64 * img.extent.height as u64 * texel_bytes(img.format))
}

/// The buffer span of a plane of `bytes` bytes: rounded up to 16, so that the
/// next plane starts at a multiple of every texel size the planes use (an
/// RGBA8 plane of a width × height that is not a multiple of 4 would leave
/// the next RGBA32F plane misaligned for its copy).
pub fn plane_span(bytes: u64) -> u64 {
    bytes.div_ceil(16) * 16
}

/// The copy of image `img` to or from the plane at byte `offset` of a buffer.
fn plane_region(offset: u64, img: &Image) -> vk::BufferImageCopy {
    vk::BufferImageCopy {
        buffer_offset: offset,
        image_subresource: color_layers(),
        image_extent: vk::Extent3D {
            width: img.extent.width,
            height: img.extent.height,
            depth: 1,
        },
        ..Default::default()
    }
}

fn color_layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// Runs only the lighting pass on a G-buffer given by the host and returns the
/// lit pixels (blocking). The G-buffer uses the exact layout.
pub fn shade_gbuffer(
    ctx: &Context,
    params: &LightingParams,
    data: &GBufferData,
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
        return Err(Error::Request(
            "a host G-buffer uses the exact layout (GBufferData::from_points) and one value per pixel".into(),
        ));
    }
    let features = super::features::Features::general();
    let targets = Targets::new(ctx, extent, &features)?;
    let result = LightingPass::new(ctx, &features, &[]).and_then(|mut pass| {
        let r = shade_with(ctx, &mut pass, &targets, params, data);
        // SAFETY: shade_with waited for its one submission.
        unsafe { pass.destroy(ctx) };
        r
    });
    targets.destroy(ctx);
    result
}

fn shade_with(
    ctx: &Context,
    pass: &mut LightingPass,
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
    // GL mode (the general pass) retires nothing.
    let mut retire = RetireQueue::new();
    // SAFETY: nothing was submitted with the pass yet; the targets outlive it.
    unsafe { pass.update(ctx, 0, &inputs, &mut retire, 0) }?;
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
    let readback = Buffer::new(
        ctx,
        "shade.readback",
        extent.width as u64 * extent.height as u64 * 16,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    );
    let readback = match readback {
        Ok(b) => b,
        Err(e) => {
            upload.destroy(ctx);
            return Err(e);
        }
    };
    let submitted = ctx.submit_and_wait(|cmd| {
        record_upload(ctx, cmd, &upload, targets);
        // SAFETY: `cmd` is recording; the upload above left the G-buffer
        // sampled and the output in GENERAL; the submission is waited for.
        unsafe { pass.record(ctx, cmd, 0, extent) };
        record_readback(
            ctx,
            cmd,
            &[(&targets.output, vk::ImageLayout::GENERAL)],
            &readback,
        );
        Ok(())
    });
    let result = submitted
        .and_then(|_| split_planes(&readback, extent, 1))
        .map(|mut p| p.remove(0));
    upload.destroy(ctx);
    readback.destroy(ctx);
    result
}

fn record_upload(ctx: &Context, cmd: vk::CommandBuffer, upload: &Buffer, targets: &Targets) {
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
    transition(ctx, cmd, &before);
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
    transition(ctx, cmd, &after);
}
