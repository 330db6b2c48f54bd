//! The culling pass of tiled many-light mode (`glsl/cull.comp`), a stage of
//! the frame between the G-buffer pass and the lighting pass: its compute
//! pipelines (on the lighting pass's pipeline layout, so both bind the
//! lighting pass's descriptor set of the frame slot), the tile-mask storage
//! buffer it writes and the lighting pass reads, the record of its dispatch
//! and the barriers around it, and the read-back of the masks
//! ([`tile_light_counts`]).
//!
//! A tile-mask buffer that grows (a resize, more lights) is retired into the
//! owner's [`RetireQueue`]: frames recorded before may still use the old one.
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::features::{DeviceClass, Features};
use super::pack::{tile_slices, tile_stride, tile_words};
use super::shade::ShadePass;
use crate::error::{Error, Result};
use crate::setup_timing::{Phase, SetupClock};
use crate::shader_defs::{
    BINDING_SHADE_TILES, CULL_BOX_WORDS, SUPER_TILE, TILE_HEADER_WORDS, TILE_SIZE,
};
use crate::vk::guard::Guard;
use crate::vk::pipeline::compute_pipeline;
use crate::vk::sync::{copies_to_host, memory_barrier};
use crate::vk::{descriptors, Buffer, Context, RetireQueue};

/// The tile masks of the last frame (see [`CullPass::tile_masks`]).
pub struct TileMasks<'a> {
    /// The storage buffer.
    pub buffer: &'a Buffer,
    /// Words per mask (one bit per light).
    pub mask_words: u32,
    /// Summary words per mask (one bit per mask word).
    pub summary_words: u32,
    /// Depth slices per tile (one mask each).
    pub slices: u32,
    /// Words per tile: `TILE_HEADER_WORDS`, then each slice's mask and
    /// summary words.
    pub stride: u32,
    /// Tiles, row-major.
    pub tiles: u64,
    /// Which light of the scene each light buffer slot (mask bit) holds
    /// ([`super::pack::spatial_order`]).
    pub order: &'a [u32],
}

/// What a frame's culling needs from the lighting pass's update
/// ([`ShadePass::update`] returns it in tiled mode).
#[derive(Clone, Debug, PartialEq)]
pub struct CullInputs {
    /// Lights in the light buffer.
    pub lights: u32,
    /// Which light of the scene each light buffer slot holds.
    pub order: Vec<u32>,
    /// The output's size.
    pub extent: vk::Extent2D,
}

/// The culling pass and its tile masks.
pub struct CullPass {
    /// The tile level (`cull.comp` with `CULL_SUPER` 0).
    pipeline: vk::Pipeline,
    /// The super-tile level (`CULL_SUPER` 1).
    super_pipeline: vk::Pipeline,
    tiles: Option<Buffer>,
    /// Per frame slot: its set still points at an older tile buffer (set
    /// again at the slot's next [`CullPass::flush`]).
    stale: Vec<bool>,
    /// Depth slices per tile (fixed by the pass's light capacity).
    slices: u32,
    /// Lights, their order and the extent of the last [`CullPass::update`].
    lights: u32,
    order: Vec<u32>,
    extent: vk::Extent2D,
}

/// Fails when the device's compute shared memory cannot hold the tile lists
/// of `capacity` lights (the larger of the two passes' needs: the lighting
/// pass's masks where `class` copies them there, word lists, summary words,
/// counts and depth range; the culling pass's boxes and summary words).
pub fn check_shared_memory(ctx: &Context, capacity: u32, class: DeviceClass) -> Result<()> {
    let (words, summary) = tile_words(capacity);
    let slices = tile_slices(capacity);
    // Per slice: the mask (a CPU device's copy), its word list (16-bit
    // indices), the summary words and the words before each, the list's
    // length; the depth range.
    let mask = match class {
        DeviceClass::Cpu => words,
        DeviceClass::Gpu => 0,
    };
    let shade = slices * (mask + words.div_ceil(2) + 2 * summary + 1) + 2;
    let cull = 2 * CULL_BOX_WORDS * (slices + 1) + slices * summary;
    let shared = 4 * shade.max(cull) as u64;
    let max = ctx.properties.limits.max_compute_shared_memory_size as u64;
    if shared > max {
        return Err(Error::DeviceLimit {
            what: format!(
                "{shared} bytes of compute shared memory for the tile lists of {capacity} lights"
            ),
            limit: format!("{max} bytes"),
            device: ctx.device_name(),
        });
    }
    Ok(())
}

impl CullPass {
    /// The culling pass of `features` (tiled many-light mode) beside the
    /// lighting pass `shade` built from the same features, for `frames`
    /// frame slots.
    pub fn for_features(
        ctx: &Context,
        features: &Features,
        shade: &ShadePass,
        frames: usize,
    ) -> Result<Self> {
        CullPass::timed(ctx, features, shade, frames, &SetupClock::off())
    }

    /// [`CullPass::for_features`], with its shader compilation and pipeline
    /// creation accounted on `clock`.
    pub(super) fn timed(
        ctx: &Context,
        features: &Features,
        shade: &ShadePass,
        frames: usize,
        clock: &SetupClock,
    ) -> Result<Self> {
        let defines = features.defines();
        let spirv = clock.spirv(ctx, "cull.comp", &defines)?;
        let mut super_defines = defines;
        super_defines.push(("CULL_SUPER".into(), "1".into()));
        let super_spirv = clock.spirv(ctx, "cull.comp", &super_defines)?;
        let spirv = [spirv.as_slice(), super_spirv.as_slice()];
        clock.measure(Phase::PipelineCreation, || {
            CullPass::new(
                ctx,
                spirv,
                shade.layout(),
                frames,
                features.permutation.many_capacity,
            )
        })
    }

    /// Creates the culling pipelines from SPIR-V `spirv` (the tile level)
    /// and `super_spirv` (the super-tile level) on the lighting pass's
    /// `layout`, for `frames` frame slots and passes built for `capacity`
    /// lights.
    pub fn new(
        ctx: &Context,
        [spirv, super_spirv]: [&[u32]; 2],
        layout: vk::PipelineLayout,
        frames: usize,
        capacity: u32,
    ) -> Result<Self> {
        let super_pipeline = compute_pipeline(ctx, "cull.comp (super-tiles)", super_spirv, layout)?;
        // SAFETY: nothing was submitted with it.
        let super_pipeline = unsafe { Guard::new(ctx, super_pipeline) };
        let pipeline = compute_pipeline(ctx, "cull.comp", spirv, layout)?;
        Ok(CullPass {
            pipeline,
            super_pipeline: super_pipeline.keep(),
            tiles: None,
            stale: vec![false; frames],
            slices: tile_slices(capacity),
            lights: 0,
            order: Vec::new(),
            extent: vk::Extent2D::default(),
        })
    }

    /// The pass's pipelines by name: super-tiles, then tiles.
    pub(crate) fn pipelines(&self) -> Vec<(&'static str, vk::Pipeline)> {
        vec![
            ("culling (super-tiles)", self.super_pipeline),
            ("culling (tiles)", self.pipeline),
        ]
    }

    /// Makes the tile-mask buffer hold the lists of `lights` lights, held in
    /// the light buffer in `order`, at `extent`. A smaller one is retired into `retire` (frames `0..recorded`
    /// may still use it), and every slot's set is repointed at its next flush.
    fn prepare(
        &mut self,
        ctx: &Context,
        lights: u32,
        order: Vec<u32>,
        extent: vk::Extent2D,
        retire: &mut RetireQueue,
        recorded: u64,
    ) -> Result<()> {
        self.order = order;
        let supers = super_count(extent) * tile_words(lights).0 as u64;
        let bytes = (tile_count(extent) * tile_stride(lights, self.slices) as u64 + supers) * 4;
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
            // TRANSFER_SRC: tile_light_counts reads the masks back;
            // TRANSFER_DST: each frame clears them first.
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::TRANSFER_DST,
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

    /// Prepares frame slot `slot`'s culling after the lighting pass's
    /// [`ShadePass::update`] of the slot returned `inputs`: the tile-mask
    /// buffer holds their lists (a smaller one is retired into `retire`:
    /// frames `0..recorded` may still use it), and the slot's set of `shade`
    /// points at it.
    ///
    /// # Safety
    /// The slot's previous frame has completed (its set is not in use).
    pub unsafe fn update(
        &mut self,
        ctx: &Context,
        shade: &ShadePass,
        slot: usize,
        inputs: CullInputs,
        retire: &mut RetireQueue,
        recorded: u64,
    ) -> Result<()> {
        let CullInputs {
            lights,
            order,
            extent,
        } = inputs;
        self.prepare(ctx, lights, order, extent, retire, recorded)?;
        // SAFETY: as this function's contract says.
        unsafe { self.flush(ctx, shade.set(slot), slot) };
        Ok(())
    }

    /// Points `set` (frame slot `slot`'s) at the current tile buffer if it
    /// still points at an older one.
    ///
    /// # Safety
    /// The slot's previous frame has completed (its set is not in use).
    unsafe fn flush(&mut self, ctx: &Context, set: vk::DescriptorSet, slot: usize) {
        if !self.stale[slot] {
            return;
        }
        if let Some(tiles) = &self.tiles {
            let ty = vk::DescriptorType::STORAGE_BUFFER;
            descriptors::write_buffer(ctx, set, BINDING_SHADE_TILES, ty, tiles);
        }
        self.stale[slot] = false;
    }

    /// Records the culling pass (one workgroup per tile) with `shade`'s set
    /// of frame slot `slot` bound on its layout, and the barriers before it
    /// (the previous frame's masks) and after it (before the lighting pass
    /// reads them).
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass, on the context's device;
    /// [`CullPass::update`] ran for `slot` since the slot's last frame, and
    /// the images the set points at are in the layouts of
    /// [`super::shade`]'s module docs, with their writes visible to
    /// `COMPUTE_SHADER`, and stay alive until the frame completes.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        shade: &ShadePass,
        slot: usize,
        extent: vk::Extent2D,
    ) {
        let (layout, set) = (shade.layout(), shade.set(slot));
        let storage = |access| (vk::PipelineStageFlags2::COMPUTE_SHADER, access);
        let clear = (
            vk::PipelineStageFlags2::ALL_TRANSFER,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        // The previous frame's culling pass wrote, and its lighting pass read,
        // the masks this frame clears: the culling pass writes only the
        // nonzero words.
        // SAFETY: as this function's contract says.
        unsafe {
            memory_barrier(
                ctx,
                cmd,
                storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
                clear,
            )
        };
        if let Some(tiles) = &self.tiles {
            // SAFETY: `cmd` is recording outside a render pass.
            unsafe {
                ctx.device
                    .cmd_fill_buffer(cmd, tiles.raw, 0, vk::WHOLE_SIZE, 0)
            };
        }
        // SAFETY: as this function's contract says.
        unsafe {
            memory_barrier(
                ctx,
                cmd,
                clear,
                storage(
                    vk::AccessFlags2::SHADER_STORAGE_WRITE | vk::AccessFlags2::SHADER_STORAGE_READ,
                ),
            )
        };
        let side = TILE_SIZE * SUPER_TILE;
        // SAFETY: as this function's contract says.
        unsafe {
            dispatch(
                ctx,
                cmd,
                self.super_pipeline,
                layout,
                set,
                extent,
                (side, side),
            )
        };
        // The tile level reads the super-tiles' masks.
        // SAFETY: as this function's contract says.
        unsafe {
            memory_barrier(
                ctx,
                cmd,
                storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
                storage(
                    vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::SHADER_STORAGE_WRITE,
                ),
            )
        };
        let group = (TILE_SIZE, TILE_SIZE);
        // SAFETY: as this function's contract says.
        unsafe { dispatch(ctx, cmd, self.pipeline, layout, set, extent, group) };
        // SAFETY: as this function's contract says.
        unsafe {
            memory_barrier(
                ctx,
                cmd,
                storage(vk::AccessFlags2::SHADER_STORAGE_WRITE),
                storage(vk::AccessFlags2::SHADER_STORAGE_READ),
            )
        };
    }

    /// The tile-mask buffer as the last [`CullPass::update`] laid it out
    /// (for read-back in tests and statistics).
    pub fn tile_masks(&self) -> Option<TileMasks<'_>> {
        let (mask_words, summary_words) = tile_words(self.lights);
        self.tiles.as_ref().map(|buffer| TileMasks {
            buffer,
            mask_words,
            summary_words,
            slices: self.slices,
            stride: tile_stride(self.lights, self.slices),
            tiles: tile_count(self.extent),
            order: &self.order,
        })
    }

    /// Destroys the pipeline and the tile buffer.
    ///
    /// # Safety
    /// No pending submission uses them.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        crate::vk::live::destroyed(self.pipeline);
        crate::vk::live::destroyed(self.super_pipeline);
        unsafe {
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline(self.super_pipeline, None);
        }
        if let Some(t) = self.tiles {
            // SAFETY: as this function's contract says.
            unsafe { t.destroy(ctx) };
        }
    }
}

fn super_count(extent: vk::Extent2D) -> u64 {
    let side = TILE_SIZE * SUPER_TILE;
    extent.width.div_ceil(side) as u64 * extent.height.div_ceil(side) as u64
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
        // One workgroup deep: the general lighting pipeline reads its
        // feature words at index `gl_NumWorkGroups.z - 1`
        // (glsl/include/lighting.glsl, docs/lavapipe.md).
        d.cmd_dispatch(
            cmd,
            extent.width.div_ceil(group.0),
            extent.height.div_ceil(group.1),
            1,
        );
    }
}

/// One tile's light lists, read back from the tile buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct TileLists {
    /// The depth range `[lo, hi]` of the tile's covered pixels (eye-space z).
    pub depth: [f32; 2],
    /// Each depth slice's lights, ascending indices.
    pub slices: Vec<Vec<u32>>,
}

impl TileLists {
    /// The lights of the slice that holds eye-space depth `z`, computed as
    /// the shaders compute it (`tile_depth_t`, `tile_depth_slice` in
    /// `glsl/include/lighting.glsl`; float32, as lavapipe rounds).
    pub fn at_depth(&self, z: f32) -> &[u32] {
        &self.slices[depth_slice(z, self.depth, self.slices.len() as u32) as usize]
    }

    /// The lights of every slice, ascending and without repeats.
    pub fn union(&self) -> Vec<u32> {
        let mut all: Vec<u32> = self.slices.concat();
        all.sort_unstable();
        all.dedup();
        all
    }
}

/// The slice of eye-space depth `z` among `slices` in a tile of depth range
/// `[lo, hi]`, as `glsl/include/lighting.glsl` computes it.
pub fn depth_slice(z: f32, [lo, hi]: [f32; 2], slices: u32) -> u32 {
    let range = hi - lo;
    let t = if range > 1e-3 * lo.abs().max(hi.abs()) {
        ((z - lo) / range).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((t * slices as f32) as u32).min(slices - 1)
}

/// The number of lights in each tile's lists (every slice's, without
/// repeats), read back from `masks` after the frames that wrote them
/// completed (one blocking submission).
pub fn tile_light_counts(ctx: &Context, masks: &TileMasks) -> Result<Vec<u32>> {
    Ok(tile_light_lists(ctx, masks)?
        .iter()
        .map(|t| t.union().len() as u32)
        .collect())
}

/// Each tile's lists of lights, read back from `masks` after the frames that
/// wrote them completed (one blocking submission).
pub fn tile_light_lists(ctx: &Context, masks: &TileMasks) -> Result<Vec<TileLists>> {
    let words = tile_buffer_words(ctx, masks)?;
    let header = TILE_HEADER_WORDS as usize;
    let per_slice = (masks.mask_words + masks.summary_words) as usize;
    Ok(words
        .chunks(masks.stride as usize)
        .take(masks.tiles as usize)
        .map(|t| TileLists {
            depth: [f32::from_bits(t[0]), f32::from_bits(t[1])],
            slices: (0..masks.slices as usize)
                .map(|sl| {
                    let start = header + sl * per_slice;
                    let mut lights = mask_lights(&t[start..start + masks.mask_words as usize]);
                    for l in &mut lights {
                        *l = masks.order[*l as usize];
                    }
                    lights.sort_unstable();
                    lights
                })
                .collect(),
        })
        .collect())
}

/// The lights of a mask (bit i: light i), ascending.
fn mask_lights(mask: &[u32]) -> Vec<u32> {
    let mut lights = Vec::new();
    for (w, bits) in mask.iter().enumerate() {
        let mut b = *bits;
        while b != 0 {
            lights.push(w as u32 * 32 + b.trailing_zeros());
            b &= b - 1;
        }
    }
    lights
}

/// The tile buffer's words, as the last frame left them.
fn tile_buffer_words(ctx: &Context, masks: &TileMasks) -> Result<Vec<u32>> {
    let bytes = masks.tiles * masks.stride as u64 * 4;
    let readback = Buffer::new(
        ctx,
        "cull.readback",
        bytes.max(4),
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    let copied = ctx.submit_and_wait(|cmd| {
        // SAFETY (the barriers and the copy): `cmd` is recording on this
        // device, outside a render pass; both buffers are large enough and
        // not in use elsewhere; the submission is waited for.
        unsafe {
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
            )
        };
        let region = vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size: bytes.max(4).min(masks.buffer.size),
        };
        unsafe {
            ctx.device
                .cmd_copy_buffer(cmd, masks.buffer.raw, readback.raw, &[region]);
            copies_to_host(ctx, cmd);
        }
        Ok(())
    });
    let result = copied.and_then(|_| readback.read()).map(|bytes| {
        bytes
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    });
    // SAFETY: the copy into it was waited for (`submit_and_wait`).
    unsafe { readback.destroy(ctx) };
    result
}
