//! Base color textures: an RGBA8 sampled image, its sampler, and the
//! descriptor set that binds them. In GL's colour pipeline the image is
//! UNORM (a texel is its bytes / 255, as GL reads an RGBA8 texture); in the
//! linear workflow it is sRGB, so sampling returns linear colour.
use ash::vk;

use crate::error::Result;
use crate::error::VkContext;
use crate::scene::{Sampler, Texture, Wrap};
use crate::shader_defs::BINDING_GBUF_TEXTURE;
use crate::vk::guard::Guard;
use crate::vk::sync::{transition, ImageTransition};
use crate::vk::{Buffer, Context, Image};

/// A texture on the GPU.
pub struct GpuTexture {
    image: Image,
    sampler: vk::Sampler,
    /// Descriptor set (set 1 of the G-buffer pass) binding it; see [`GpuTexture::bind`].
    pub set: vk::DescriptorSet,
}

impl GpuTexture {
    /// Uploads `texture` (blocking); `srgb`: decode its colour from sRGB
    /// when sampled.
    pub fn new(ctx: &Context, name: &str, texture: &Texture, srgb: bool) -> Result<Self> {
        check_texture(texture)?;
        let extent = vk::Extent2D {
            width: texture.width.max(1),
            height: texture.height.max(1),
        };
        let image = Image::new(
            ctx,
            name,
            if srgb {
                vk::Format::R8G8B8A8_SRGB
            } else {
                vk::Format::R8G8B8A8_UNORM
            },
            extent,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )?;
        // SAFETY (both guards): the one submission that uses them is waited
        // for (`submit_and_wait`), unless the wait itself fails (a lost
        // device), when they go as they always did.
        let image = unsafe { Guard::new(ctx, image) };
        let staging = Buffer::with_data(
            ctx,
            &format!("{name}.staging"),
            &texture.rgba8,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        let staging = unsafe { Guard::new(ctx, staging) };
        ctx.submit_and_wait(|cmd| {
            // SAFETY: `cmd` is recording; the staging buffer holds the
            // texels; the submission is waited for.
            unsafe { upload(ctx, cmd, &staging, &image) };
            Ok(())
        })?;
        drop(staging);
        let info = sampler_info(&texture.sampler);
        // SAFETY: valid device and create info.
        let sampler = unsafe { ctx.device.create_sampler(&info, None) }.vk("vkCreateSampler")?;
        crate::vk::live::created(sampler);
        ctx.set_name(sampler, name);
        Ok(GpuTexture {
            image: image.keep(),
            sampler,
            set: vk::DescriptorSet::null(),
        })
    }

    /// A 1×1 white texture, bound for untextured draws.
    pub fn white(ctx: &Context) -> Result<Self> {
        let t = Texture {
            width: 1,
            height: 1,
            rgba8: vec![255; 4],
            sampler: Sampler {
                mag_linear: false,
                min_linear: false,
                wrap_u: Wrap::Repeat,
                wrap_v: Wrap::Repeat,
            },
        };
        GpuTexture::new(ctx, "texture.white", &t, false)
    }

    /// Makes `set` (a set-1 descriptor set of the G-buffer pass) bind this texture.
    pub fn bind(&mut self, ctx: &Context, set: vk::DescriptorSet) {
        self.set = set;
        let info = [vk::DescriptorImageInfo {
            sampler: self.sampler,
            image_view: self.image.view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(BINDING_GBUF_TEXTURE)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&info);
        // SAFETY: the set is not in use.
        unsafe { ctx.device.update_descriptor_sets(&[write], &[]) };
    }

    /// Destroys the sampler and image (the set is freed with its pool).
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        crate::vk::live::destroyed(self.sampler);
        // SAFETY: as this function's contract says.
        unsafe {
            ctx.device.destroy_sampler(self.sampler, None);
            self.image.destroy(ctx);
        }
    }
}

/// Records the copy of `staging` into `image` and its transitions.
///
/// # Safety
/// `cmd` is recording on `ctx`'s device, outside a render pass; `staging`
/// holds the image's texels; both stay alive until the submission completes.
unsafe fn upload(ctx: &Context, cmd: vk::CommandBuffer, staging: &Buffer, image: &Image) {
    let color = vk::ImageAspectFlags::COLOR;
    // SAFETY (both transitions): as this function's contract says.
    unsafe {
        transition(
            ctx,
            cmd,
            &[ImageTransition {
                image: image.raw,
                aspect: color,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::NONE,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_WRITE,
            }],
        )
    };
    let region = vk::BufferImageCopy {
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: color,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_extent: vk::Extent3D {
            width: image.extent.width,
            height: image.extent.height,
            depth: 1,
        },
        ..Default::default()
    };
    // SAFETY: `cmd` is recording; the buffer holds width*height*4 bytes.
    unsafe {
        ctx.device.cmd_copy_buffer_to_image(
            cmd,
            staging.raw,
            image.raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        )
    };
    unsafe {
        transition(
            ctx,
            cmd,
            &[ImageTransition {
                image: image.raw,
                aspect: color,
                old_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                new_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COPY,
                src_access: vk::AccessFlags2::TRANSFER_WRITE,
                dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
                dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
            }],
        )
    };
}

fn sampler_info(s: &Sampler) -> vk::SamplerCreateInfo<'static> {
    let filter = |linear: bool| {
        if linear {
            vk::Filter::LINEAR
        } else {
            vk::Filter::NEAREST
        }
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    vk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag_linear))
        .min_filter(filter(s.min_linear))
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(wrap(s.wrap_u))
        .address_mode_v(wrap(s.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .max_lod(0.0)
}

/// Ensures the texture's pixel data matches its size (the loader guarantees it;
/// this keeps a malformed `Texture` from reading past the staging buffer).
pub fn check_texture(t: &Texture) -> Result<()> {
    let want = t.width as usize * t.height as usize * 4;
    if t.rgba8.len() != want || t.width == 0 || t.height == 0 {
        return Err(crate::Error::invalid(
            "texture.rgba8",
            format!(
                "texture of {}x{} has {} bytes, expected {want}",
                t.width,
                t.height,
                t.rgba8.len()
            ),
        ));
    }
    Ok(())
}
