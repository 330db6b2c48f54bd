//! The culling pass of tiled many-light mode (`glsl/cull.comp`): its compute
//! pipeline (on the lighting pass's pipeline layout, so both share one
//! descriptor set), the tile-mask storage buffer it writes and the lighting
//! pass reads, the record of its dispatch and the barriers around it, and the
//! read-back of the masks ([`tile_light_counts`]).
//!
//! A tile-mask buffer that grows (a resize, more lights) is retired into the
//! owner's [`RetireQueue`]: frames recorded before may still use the old one.
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::pack::tile_words;
use crate::error::{Error, Result};
use crate::shader_defs::{BINDING_SHADE_TILES, CULL_BOX_WORDS, TILE_SIZE};
use crate::vk::pipeline::compute_pipeline;
use crate::vk::sync::{copies_to_host, memory_barrier};
use crate::vk::{descriptors, Buffer, Context, RetireQueue};

/// The tile masks of the last frame (see [`CullPass::tile_masks`]).
pub struct TileMasks<'a> {
    /// The storage buffer.
    pub buffer: &'a Buffer,
    /// Mask words per tile (one bit per light).
    pub mask_words: u32,
    /// Words per tile: the mask, then the summary words.
    pub stride: u32,
    /// Tiles, row-major.
    pub tiles: u64,
}

/// The culling pass and its tile masks.
pub struct CullPass {
    pipeline: vk::Pipeline,
    tiles: Option<Buffer>,
    /// Per frame slot: its set still points at an older tile buffer (set
    /// again at the slot's next [`CullPass::flush`]).
    stale: Vec<bool>,
    /// Lights and extent of the last [`CullPass::prepare`].
    lights: u32,
    extent: vk::Extent2D,
}

/// Fails when the device's compute shared memory cannot hold the tile lists
/// of `capacity` lights (the larger of the two passes' needs: the masks, the
/// summary words and the culling pass's box).
pub fn check_shared_memory(ctx: &Context, capacity: u32) -> Result<()> {
    let (words, summary) = tile_words(capacity);
    let shared = 4 * (words + summary + 2 * CULL_BOX_WORDS) as u64;
    let max = ctx.properties.limits.max_compute_shared_memory_size as u64;
    if shared > max {
        return Err(Error::MissingFeature(format!(
            "{shared} bytes of compute shared memory for the tile masks of {capacity} lights (the device has {max})"
        )));
    }
    Ok(())
}

impl CullPass {
    /// Creates the culling pipeline from SPIR-V `spirv` on the lighting
    /// pass's `layout`, for `frames` frame slots.
    pub fn new(
        ctx: &Context,
        spirv: &[u32],
        layout: vk::PipelineLayout,
        frames: usize,
    ) -> Result<Self> {
        Ok(CullPass {
            pipeline: compute_pipeline(ctx, "cull.comp", spirv, layout)?,
            tiles: None,
            stale: vec![false; frames],
            lights: 0,
            extent: vk::Extent2D::default(),
        })
    }

    /// Makes the tile-mask buffer hold the lists of `lights` lights at
    /// `extent`. A smaller one is retired into `retire` (frames `0..recorded`
    /// may still use it), and every slot's set is repointed at its next flush.
    pub fn prepare(
        &mut self,
        ctx: &Context,
        lights: u32,
        extent: vk::Extent2D,
        retire: &mut RetireQueue,
        recorded: u64,
    ) -> Result<()> {
        let (words, summary) = tile_words(lights);
        let bytes = tile_count(extent) * (words + summary) as u64 * 4;
        if self.tiles.as_ref().is_some_and(|t| t.size >= bytes) {
            self.lights = lights;
            self.extent = extent;
            return Ok(());
        }
        let max = ctx.properties.limits.max_storage_buffer_range as u64;
        if bytes > max {
            return Err(Error::MissingFeature(format!(
                "the tile light masks need {} MiB for {} lights at {}x{} (maxStorageBufferRange is {} MiB); \
                 use fewer lights, a lower resolution or brute-force culling",
                bytes.div_ceil(1 << 20),
                lights,
                extent.width,
                extent.height,
                max >> 20
            )));
        }
        let tiles = Buffer::new(
            ctx,
            "cull.tile_masks",
            bytes.max(4),
            // TRANSFER_SRC: tile_light_counts reads the masks back.
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        if let Some(old) = self.tiles.replace(tiles) {
            retire.retire(recorded, old);
        }
        // Only now: a refused or failed grow keeps the layout that matches
        // the buffer (tile_light_counts reads it).
        self.lights = lights;
        self.extent = extent;
        self.stale.fill(true);
        Ok(())
    }

    /// Points `set` (frame slot `slot`'s) at the current tile buffer if it
    /// still points at an older one.
    ///
    /// # Safety
    /// The slot's previous frame has completed (its set is not in use).
    pub unsafe fn flush(&mut self, ctx: &Context, set: vk::DescriptorSet, slot: usize) {
        if !self.stale[slot] {
            return;
        }
        if let Some(tiles) = &self.tiles {
            let ty = vk::DescriptorType::STORAGE_BUFFER;
            descriptors::write_buffer(ctx, set, BINDING_SHADE_TILES, ty, tiles);
        }
        self.stale[slot] = false;
    }

    /// Records the culling pass (one workgroup per tile) with `set` bound on
    /// `layout`, and the barriers before it (the previous frame's masks) and
    /// after it (before the lighting pass reads them).
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass, on the context's device;
    /// `set` was flushed for this frame and the images it points at are in
    /// the layouts of [`super::shade`]'s module docs, and stay alive until
    /// the frame completes.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        layout: vk::PipelineLayout,
        set: vk::DescriptorSet,
        extent: vk::Extent2D,
    ) {
        let storage = |access| (vk::PipelineStageFlags2::COMPUTE_SHADER, access);
        // The previous frame's culling pass wrote, and its lighting pass read,
        // the masks this pass overwrites.
        memory_barrier(
            ctx,
            cmd,
            storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
            storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
        );
        let group = (TILE_SIZE, TILE_SIZE);
        // SAFETY: as this function's contract says.
        unsafe { dispatch(ctx, cmd, self.pipeline, layout, set, extent, group) };
        memory_barrier(
            ctx,
            cmd,
            storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
            storage(vk::AccessFlags2::SHADER_STORAGE_READ),
        );
    }

    /// The tile-mask buffer as the last [`CullPass::prepare`] laid it out
    /// (for read-back in tests and statistics).
    pub fn tile_masks(&self) -> Option<TileMasks<'_>> {
        let (mask_words, summary) = tile_words(self.lights);
        self.tiles.as_ref().map(|buffer| TileMasks {
            buffer,
            mask_words,
            stride: mask_words + summary,
            tiles: tile_count(self.extent),
        })
    }

    /// Destroys the pipeline and the tile buffer.
    ///
    /// # Safety
    /// No pending submission uses them.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_pipeline(self.pipeline, None) };
        if let Some(t) = self.tiles {
            t.destroy(ctx);
        }
    }
}

fn tile_count(extent: vk::Extent2D) -> u64 {
    extent.width.div_ceil(TILE_SIZE) as u64 * extent.height.div_ceil(TILE_SIZE) as u64
}

/// Binds `pipeline` with `set` and dispatches one workgroup per `group`
/// pixels of `extent`.
///
/// # Safety
/// `cmd` is recording outside a render pass; `set` matches `layout` and
/// `pipeline`, and what it points at outlives the submission.
pub(super) unsafe fn dispatch(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set: vk::DescriptorSet,
    extent: vk::Extent2D,
    group: (u32, u32),
) {
    let d = &ctx.device;
    // SAFETY: as this function's contract says.
    unsafe {
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
        let bind = vk::PipelineBindPoint::COMPUTE;
        d.cmd_bind_descriptor_sets(cmd, bind, layout, 0, &[set], &[]);
        d.cmd_dispatch(
            cmd,
            extent.width.div_ceil(group.0),
            extent.height.div_ceil(group.1),
            1,
        );
    }
}

/// The number of lights in each tile's list, read back from `masks` after
/// the frames that wrote them completed (one blocking submission).
pub fn tile_light_counts(ctx: &Context, masks: &TileMasks) -> Result<Vec<u32>> {
    Ok(tile_mask_words(ctx, masks)?
        .iter()
        .map(|t| t.iter().map(|w| w.count_ones()).sum())
        .collect())
}

/// Each tile's list of lights (ascending indices), read back from `masks`
/// after the frames that wrote them completed (one blocking submission).
pub fn tile_light_lists(ctx: &Context, masks: &TileMasks) -> Result<Vec<Vec<u32>>> {
    Ok(tile_mask_words(ctx, masks)?
        .iter()
        .map(|t| {
            let mut lights = Vec::new();
            for (w, bits) in t.iter().enumerate() {
                let mut b = *bits;
                while b != 0 {
                    lights.push(w as u32 * 32 + b.trailing_zeros());
                    b &= b - 1;
                }
            }
            lights
        })
        .collect())
}

/// Each tile's mask words (bit i of the list: light i reaches the tile).
fn tile_mask_words(ctx: &Context, masks: &TileMasks) -> Result<Vec<Vec<u32>>> {
    let (stride, tiles) = (masks.stride, masks.tiles);
    let mask_words = masks.mask_words as usize;
    let bytes = tiles * stride as u64 * 4;
    let readback = Buffer::new(
        ctx,
        "cull.readback",
        bytes.max(4),
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    let copied = ctx.submit_and_wait(|cmd| {
        memory_barrier(
            ctx,
            cmd,
            (
                vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            ),
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
        );
        let region = vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size: bytes.max(4).min(masks.buffer.size),
        };
        // SAFETY: both buffers are large enough and not in use elsewhere.
        unsafe {
            ctx.device
                .cmd_copy_buffer(cmd, masks.buffer.raw, readback.raw, &[region])
        };
        copies_to_host(ctx, cmd);
        Ok(())
    });
    let result = copied.and_then(|_| readback.read()).map(|bytes| {
        let words: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        words
            .chunks(stride as usize)
            .take(tiles as usize)
            .map(|t| t[..mask_words].to_vec())
            .collect()
    });
    readback.destroy(ctx);
    result
}
