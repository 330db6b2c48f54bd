//! Render targets: the G-buffer attachments of a pipeline's layout (formats
//! per channel, see `features`), the depth buffer and
//! the lighting output (RGBA32F or RGBA8, [`Features::output`]), all at one
//! size.
use ash::vk;

use crate::error::{Error, Result};
use crate::renderer::features::{Channel, Features, GBufferRead};
use crate::vk::guard::Guard;
use crate::vk::{Context, Image};

/// Format of the exact G-buffer's attachments and of the float output.
pub const COLOR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Depth buffer format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// The images one frame renders into.
pub struct Targets {
    /// Size.
    pub extent: vk::Extent2D,
    /// What each G-buffer attachment holds.
    pub channels: Vec<Channel>,
    /// G-buffer attachments, one per channel.
    pub gbuffer: Vec<Image>,
    /// Depth buffer.
    pub depth: Image,
    /// Lighting pass output.
    pub output: Image,
    /// How the lighting pass reads the G-buffer attachments.
    pub read: GBufferRead,
}

impl Targets {
    /// The layout the G-buffer attachments are in while the lighting pass
    /// reads them, and the access it reads them with.
    pub fn gbuffer_read_layout(&self) -> (vk::ImageLayout, vk::AccessFlags2) {
        gbuffer_read_layout(self.read)
    }

    /// Creates the targets; fails with a clear error when the size exceeds the
    /// device's limits or a format is unsupported.
    pub fn new(ctx: &Context, extent: vk::Extent2D, features: &Features) -> Result<Self> {
        let channels = features.channels();
        let usage = check_support(ctx, extent, features, &channels)?;
        let output_format = features.output.precision.format();
        // SAFETY (every guard): nothing is submitted with the new images
        // before they are kept.
        let mut gbuffer = unsafe { Guard::new(ctx, Vec::with_capacity(channels.len())) };
        for c in &channels {
            let name = format!("gbuffer.{}", c.name());
            gbuffer.push(Image::new(ctx, &name, features.format(*c), extent, usage)?);
        }
        let depth_usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_SRC;
        let depth = Image::new(ctx, "gbuffer.depth", DEPTH_FORMAT, extent, depth_usage)?;
        let depth = unsafe { Guard::new(ctx, depth) };
        let output_usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let output = Image::new(ctx, "shade.output", output_format, extent, output_usage)?;
        Ok(Targets {
            extent,
            channels,
            gbuffer: gbuffer.keep(),
            depth: depth.keep(),
            output,
            read: features.layout.read,
        })
    }

    /// Every image, to destroy or retire one by one.
    pub fn into_images(self) -> Vec<Image> {
        let mut images = self.gbuffer;
        images.push(self.depth);
        images.push(self.output);
        images
    }

    /// Destroys every image.
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        for img in self.into_images() {
            // SAFETY: as this function's contract says.
            unsafe { img.destroy(ctx) };
        }
    }
}

/// Checks what the targets of `features` at `extent` need of the device
/// (sizes, descriptor counts, formats); returns the G-buffer images' usage.
fn check_support(
    ctx: &Context,
    extent: vk::Extent2D,
    features: &Features,
    channels: &[Channel],
) -> Result<vk::ImageUsageFlags> {
    check_limits(ctx, channels.len() as u32)?;
    if features.layout.read == GBufferRead::Storage {
        // The lighting pass's G-buffer binding and its output.
        let (have, need) = (
            ctx.properties
                .limits
                .max_per_stage_descriptor_storage_images,
            channels.len() as u32 + 1,
        );
        if have < need {
            return Err(Error::MissingFeature(format!(
                "reading the G-buffer as storage images needs {need} storage images per \
                     stage (maxPerStageDescriptorStorageImages), {} has {have}",
                ctx.device_name()
            )));
        }
    }
    check_extent(ctx, extent)?;
    let sampled = vk::FormatFeatureFlags::SAMPLED_IMAGE;
    for c in channels {
        check_format(
            ctx,
            features.format(*c),
            vk::FormatFeatureFlags::COLOR_ATTACHMENT | sampled,
        )?;
    }
    let output_format = features.output.precision.format();
    check_format(ctx, output_format, vk::FormatFeatureFlags::STORAGE_IMAGE)?;
    check_format(
        ctx,
        DEPTH_FORMAT,
        vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT | sampled,
    )?;
    // The lighting pass samples the G-buffer (texelFetch): every format
    // the variants use can be sampled, not all can be storage images.
    // Where it reads them as storage images (RGBA32F only), they are
    // storage images too.
    let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
        | vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::TRANSFER_SRC
        | vk::ImageUsageFlags::TRANSFER_DST;
    if features.layout.read == GBufferRead::Storage {
        for c in channels {
            check_format(
                ctx,
                features.format(*c),
                vk::FormatFeatureFlags::STORAGE_IMAGE,
            )?;
        }
        usage |= vk::ImageUsageFlags::STORAGE;
    }
    Ok(usage)
}

/// Rejects a zero size or one beyond the device's image and framebuffer limits.
pub fn check_extent(ctx: &Context, extent: vk::Extent2D) -> Result<()> {
    let l = &ctx.properties.limits;
    let max_w = l.max_image_dimension2_d.min(l.max_framebuffer_width);
    let max_h = l.max_image_dimension2_d.min(l.max_framebuffer_height);
    if extent.width == 0 || extent.height == 0 {
        return Err(Error::invalid(
            "extent",
            format!(
                "resolution {}x{} has a zero side",
                extent.width, extent.height
            ),
        ));
    }
    if extent.width > max_w || extent.height > max_h {
        return Err(Error::DeviceLimit {
            what: format!("resolution {}x{}", extent.width, extent.height),
            limit: format!("{max_w}x{max_h}"),
            device: ctx.device_name(),
        });
    }
    Ok(())
}

/// Rejects a device whose limits are below what a pipeline with `channels`
/// G-buffer attachments uses (Vulkan only guarantees 4 color attachments).
pub fn check_limits(ctx: &Context, channels: u32) -> Result<()> {
    let l = &ctx.properties.limits;
    let push = std::mem::size_of::<crate::gpu_types::DrawConstants>() as u32;
    let needs = [
        ("maxColorAttachments", l.max_color_attachments, channels),
        (
            "maxFragmentOutputAttachments",
            l.max_fragment_output_attachments,
            channels,
        ),
        // The fragment stage writes the attachments (the vertex stage reads
        // the material buffer).
        (
            "maxFragmentCombinedOutputResources",
            l.max_fragment_combined_output_resources,
            channels,
        ),
        // The lighting pass samples the G-buffer (and maybe the depth buffer).
        (
            "maxPerStageDescriptorSamplers",
            l.max_per_stage_descriptor_samplers,
            channels + 1,
        ),
        (
            "maxPerStageDescriptorSampledImages",
            l.max_per_stage_descriptor_sampled_images,
            channels + 1,
        ),
        ("maxPushConstantsSize", l.max_push_constants_size, push),
    ];
    for (name, have, need) in needs {
        if have < need {
            return Err(Error::MissingFeature(format!(
                "{name} >= {need} (the device has {have})"
            )));
        }
    }
    Ok(())
}

fn check_format(ctx: &Context, format: vk::Format, needed: vk::FormatFeatureFlags) -> Result<()> {
    // SAFETY: plain query on the context's physical device.
    let props = unsafe {
        ctx.instance
            .get_physical_device_format_properties(ctx.physical_device, format)
    };
    if props.optimal_tiling_features.contains(needed) {
        Ok(())
    } else {
        Err(Error::MissingFeature(format!(
            "format {format:?} with {needed:?}"
        )))
    }
}

/// The layout G-buffer attachments read as `read` are in during the lighting
/// pass, and the access it reads them with.
pub fn gbuffer_read_layout(read: GBufferRead) -> (vk::ImageLayout, vk::AccessFlags2) {
    match read {
        GBufferRead::Sampled => (
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
        ),
        GBufferRead::Storage => (
            vk::ImageLayout::GENERAL,
            vk::AccessFlags2::SHADER_STORAGE_READ,
        ),
    }
}
