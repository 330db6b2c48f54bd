//! Read-back: copies of images into consecutive planes of a host-visible
//! buffer, and their decoding on the host.
use ash::vk;

use crate::error::{Error, Result};
use crate::vk::sync::{copies_to_host, transition, ImageTransition};
use crate::vk::{Buffer, Context, Image};

/// Records copies of `images` (RGBA32F or RGBA8; each with the layout it is in and
/// the stage and access that last wrote it, e.g. `GENERAL` after a compute
/// write or `SHADER_READ_ONLY_OPTIMAL` after sampling) into consecutive planes
/// of `buffer` (each [`plane_bytes`] long, tightly packed), then makes them
/// visible to the host. The images are left in
/// `TRANSFER_SRC_OPTIMAL`.
///
/// # Safety
/// `cmd` is a command buffer of `ctx`'s device in the recording state,
/// outside a render pass; the images are in the layouts given, their last
/// writes by the stages above, and they and `buffer` (which holds every
/// plane) stay alive until the submission completes.
pub unsafe fn record_readback(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    images: &[(&Image, vk::ImageLayout)],
    buffer: &Buffer,
) {
    let to_src: Vec<ImageTransition> = images
        .iter()
        .map(|(img, layout)| {
            let depth = aspect(img.format) == vk::ImageAspectFlags::DEPTH;
            ImageTransition {
                image: img.raw,
                aspect: aspect(img.format),
                old_layout: *layout,
                new_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: if depth {
                    vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS
                        | vk::PipelineStageFlags2::COMPUTE_SHADER
                } else {
                    vk::PipelineStageFlags2::COMPUTE_SHADER
                        | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
                },
                src_access: if depth {
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                } else {
                    vk::AccessFlags2::SHADER_STORAGE_WRITE
                        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
                },
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            }
        })
        .collect();
    // SAFETY: as this function's contract says.
    unsafe { transition(ctx, cmd, &to_src) };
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
    // SAFETY: as this function's contract says.
    unsafe { copies_to_host(ctx, cmd) };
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
        return Err(Error::invalid(
            "bytes",
            format!(
                "{} bytes hold fewer than {count} planes of {n} RGBA32F pixels",
                bytes.len()
            ),
        ));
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

/// Bytes per texel of the formats read back: the output's (RGBA32F,
/// RGBA8) and every G-buffer encoding's, and the depth buffer's (D32).
pub fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R16G16_UNORM
        | vk::Format::R32_SFLOAT
        | vk::Format::D32_SFLOAT => 4,
        vk::Format::R8G8_UNORM | vk::Format::R16_SFLOAT => 2,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 16,
    }
}

/// The aspect a read-back copies: depth for the depth buffer, else color.
fn aspect(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT => vk::ImageAspectFlags::DEPTH,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// A float16 value as float32 (exact).
fn f16_to_f32(h: u16) -> f32 {
    let sign = u32::from(h >> 15) << 31;
    let exp = u32::from((h >> 10) & 0x1f);
    let frac = u32::from(h & 0x3ff);
    let bits = match (exp, frac) {
        (0, 0) => sign,
        // Subnormal: frac * 2^-24, exact in float32.
        (0, f) => {
            let v = f as f32 * 2f32.powi(-24);
            return if sign != 0 { -v } else { v };
        }
        (31, 0) => sign | 0x7f80_0000,
        (31, f) => sign | 0x7f80_0000 | (f << 13),
        (e, f) => sign | ((e + 112) << 23) | (f << 13),
    };
    f32::from_bits(bits)
}

/// One plane of `n` texels of `format` from the start of `bytes`, as RGBA
/// float32: float formats exactly, UNORM ones as `c / (2^b - 1)` rounded to
/// nearest (what their stored integers mean), channels the format lacks 0.
pub fn decode_plane(bytes: &[u8], n: usize, format: vk::Format) -> Result<Vec<[f32; 4]>> {
    let size = texel_bytes(format) as usize;
    if bytes.len() < n * size {
        return Err(Error::invalid(
            "bytes",
            format!(
                "{} bytes hold fewer than {n} {format:?} texels",
                bytes.len()
            ),
        ));
    }
    let unorm = |c: u32, max: u32| (f64::from(c) / f64::from(max)) as f32;
    Ok(bytes[..n * size]
        .chunks_exact(size)
        .map(|c| {
            let u16_at = |k: usize| u16::from_le_bytes([c[2 * k], c[2 * k + 1]]);
            let f32_at =
                |k: usize| f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]]);
            match format {
                vk::Format::R8G8B8A8_UNORM => [0, 1, 2, 3].map(|k| unorm(u32::from(c[k]), 255)),
                vk::Format::R8G8_UNORM => [
                    unorm(u32::from(c[0]), 255),
                    unorm(u32::from(c[1]), 255),
                    0.0,
                    0.0,
                ],
                vk::Format::R16G16_UNORM => [
                    unorm(u32::from(u16_at(0)), 65535),
                    unorm(u32::from(u16_at(1)), 65535),
                    0.0,
                    0.0,
                ],
                vk::Format::R16_SFLOAT => [f16_to_f32(u16_at(0)), 0.0, 0.0, 0.0],
                vk::Format::R16G16B16A16_SFLOAT => [0, 1, 2, 3].map(|k| f16_to_f32(u16_at(k))),
                vk::Format::R32_SFLOAT | vk::Format::D32_SFLOAT => [f32_at(0), 0.0, 0.0, 0.0],
                _ => [f32_at(0), f32_at(1), f32_at(2), f32_at(3)],
            }
        })
        .collect())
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
pub(crate) fn plane_region(offset: u64, img: &Image) -> vk::BufferImageCopy {
    vk::BufferImageCopy {
        buffer_offset: offset,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: aspect(img.format),
            ..color_layers()
        },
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
