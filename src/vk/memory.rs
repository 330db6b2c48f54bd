//! Buffers and images with their memory. Each is a plain struct (raw handle +
//! allocation + description) destroyed by a function that takes it by value,
//! so a double free does not compile.
use std::sync::atomic::{AtomicI64, Ordering};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::guard::Guard;
use super::Context;
use crate::error::{Error, Result, VkContext};

/// Vulkan objects made by [`Buffer`] and [`Image`] and not yet destroyed.
static LIVE: AtomicI64 = AtomicI64::new(0);

/// Live Vulkan objects (buffers, images and their views) that this crate's
/// [`Buffer`] and [`Image`] created and have not destroyed, process-wide:
/// a leak check for long runs.
pub fn live_objects() -> i64 {
    LIVE.load(Ordering::Relaxed)
}

/// A buffer and its memory.
pub struct Buffer {
    /// The Vulkan handle.
    pub raw: vk::Buffer,
    /// Size in bytes.
    pub size: vk::DeviceSize,
    allocation: Allocation,
}

impl Buffer {
    /// Creates a buffer of `size` bytes in `location` (host-visible locations
    /// are persistently mapped).
    pub fn new(
        ctx: &Context,
        name: &str,
        size: vk::DeviceSize,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info; a failure below destroys
        // the unused buffer (the guards, in reverse order).
        let raw = unsafe { ctx.device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        let raw = unsafe { Guard::new(ctx, raw) };
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { ctx.device.get_buffer_memory_requirements(*raw) };
        let allocation = allocate(ctx, name, requirements, location, true)?;
        // SAFETY: the memory is unused.
        let allocation = unsafe { Guard::new(ctx, allocation) };
        // SAFETY: memory from the allocator for this buffer's requirements.
        unsafe {
            ctx.device
                .bind_buffer_memory(*raw, allocation.memory(), allocation.offset())
        }
        .vk("vkBindBufferMemory")?;
        ctx.set_name(*raw, name);
        LIVE.fetch_add(1, Ordering::Relaxed);
        Ok(Buffer {
            raw: raw.keep(),
            size,
            allocation: allocation.keep(),
        })
    }

    /// A host-visible buffer filled with `data`.
    pub fn with_data(
        ctx: &Context,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let b = Buffer::new(
            ctx,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        // SAFETY: nothing was submitted with the new buffer.
        let mut b = unsafe { Guard::new(ctx, b) };
        b.write(0, data)?;
        Ok(b.keep())
    }

    /// A device-local buffer filled with `data` through a staging buffer
    /// (blocking). The copy is made visible to every later read.
    pub fn device_local(
        ctx: &Context,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let staging = Buffer::with_data(
            ctx,
            &format!("{name}.staging"),
            data,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        // SAFETY: the only submission with the two buffers is waited for
        // (`submit_and_wait`) before either guard can drop, unless the wait
        // itself fails (a lost device), when they go as they always did.
        let staging = unsafe { Guard::new(ctx, staging) };
        let buffer = Buffer::new(
            ctx,
            name,
            data.len() as u64,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let buffer = unsafe { Guard::new(ctx, buffer) };
        ctx.submit_and_wait(|cmd| {
            let region = vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: data.len().max(1) as u64,
            };
            // SAFETY: `cmd` is recording; both buffers hold at least `size`
            // bytes; the submission is waited for.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &[region])
            };
            unsafe {
                super::sync::memory_barrier(
                    ctx,
                    cmd,
                    (
                        vk::PipelineStageFlags2::COPY,
                        vk::AccessFlags2::TRANSFER_WRITE,
                    ),
                    (
                        vk::PipelineStageFlags2::ALL_COMMANDS,
                        vk::AccessFlags2::MEMORY_READ,
                    ),
                )
            };
            Ok(())
        })?;
        Ok(buffer.keep())
    }

    /// Copies `data` into the mapped buffer at `offset`.
    pub fn write(&mut self, offset: usize, data: &[u8]) -> Result<()> {
        let slice = self.allocation.mapped_slice_mut().ok_or_else(|| {
            Error::Unsupported("a write to a buffer that is not host visible".into())
        })?;
        let end = offset.saturating_add(data.len());
        if end > slice.len() {
            return Err(Error::invalid(
                "offset",
                format!(
                    "a write up to byte {end} runs past the buffer's {} bytes",
                    slice.len()
                ),
            ));
        }
        slice[offset..end].copy_from_slice(data);
        Ok(())
    }

    /// The mapped contents (host-visible buffers only).
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .mapped_slice()
            .map(|s| &s[..self.size as usize])
            .ok_or_else(|| {
                Error::Unsupported("a read from a buffer that is not host visible".into())
            })
    }

    /// Destroys the buffer and frees its memory.
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_buffer(self.raw, None) };
        free(ctx, self.allocation);
        LIVE.fetch_sub(1, Ordering::Relaxed);
    }
}

/// A 2D image, its memory and a full-image view.
pub struct Image {
    /// The Vulkan handle.
    pub raw: vk::Image,
    /// A view of the whole image (one mip, one layer).
    pub view: vk::ImageView,
    /// Format.
    pub format: vk::Format,
    /// Size.
    pub extent: vk::Extent2D,
    allocation: Allocation,
}

impl Image {
    /// Creates a device-local 2D image with one mip level and a view on it.
    pub fn new(
        ctx: &Context,
        name: &str,
        format: vk::Format,
        extent: vk::Extent2D,
        usage: vk::ImageUsageFlags,
    ) -> Result<Self> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info; a failure below destroys
        // the unused image (the guards, in reverse order).
        let raw = unsafe { ctx.device.create_image(&info, None) }.vk("vkCreateImage")?;
        let raw = unsafe { Guard::new(ctx, raw) };
        // SAFETY: `raw` was just created.
        let requirements = unsafe { ctx.device.get_image_memory_requirements(*raw) };
        let allocation = allocate(ctx, name, requirements, MemoryLocation::GpuOnly, false)?;
        // SAFETY: the memory is unused.
        let allocation = unsafe { Guard::new(ctx, allocation) };
        // SAFETY: memory sized for this image.
        unsafe {
            ctx.device
                .bind_image_memory(*raw, allocation.memory(), allocation.offset())
        }
        .vk("vkBindImageMemory")?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(*raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(full_range(aspect_of(format)));
        // SAFETY: the image is bound to memory.
        let view =
            unsafe { ctx.device.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
        let (raw, allocation) = (raw.keep(), allocation.keep());
        ctx.set_name(raw, name);
        ctx.set_name(view, name);
        LIVE.fetch_add(2, Ordering::Relaxed);
        Ok(Image {
            raw,
            view,
            format,
            extent,
            allocation,
        })
    }

    /// Destroys the view, the image and its memory.
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe {
            ctx.device.destroy_image_view(self.view, None);
            ctx.device.destroy_image(self.raw, None);
        }
        free(ctx, self.allocation);
        LIVE.fetch_sub(2, Ordering::Relaxed);
    }
}

/// The aspect of a format: depth for depth formats, else color.
pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// The one mip, one layer subresource range of `aspect`.
pub fn full_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

fn allocate(
    ctx: &Context,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
) -> Result<Allocation> {
    let mut alloc = ctx.allocator.lock().map_err(|_| Error::Allocation {
        what: name.into(),
        reason: "allocator lock poisoned".into(),
    })?;
    alloc
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|e| Error::Allocation {
            what: name.into(),
            reason: e.to_string(),
        })
}

pub(super) fn free(ctx: &Context, allocation: Allocation) {
    if let Ok(mut alloc) = ctx.allocator.lock() {
        // A failed free leaks memory until the allocator is dropped; nothing to do.
        let _ = alloc.free(allocation);
    }
}
