//! The passes and the frame: render targets ([`targets`]), the G-buffer raster
//! pass ([`gbuffer`]), the compute lighting pass ([`shade`]), host upload and
//! read-back of the G-buffer ([`gbuffer_data`], [`host`]) and image output
//! ([`output`]).
//!
//! Reads a [`Scene`] (CPU structs); owns every GPU resource it creates and frees
//! them on drop. It borrows the [`Context`], which must outlive it.

pub mod check;
pub mod features;
pub mod gbuffer;
pub mod gbuffer_data;
mod gbuffer_pipeline;
pub mod host;
pub mod output;
pub mod shade;
pub mod shaders;
pub mod targets;
mod texture;

use std::time::Instant;

use ash::vk;
use gpu_allocator::MemoryLocation;

pub use gbuffer_data::GBufferData;
pub use host::shade_gbuffer;

use crate::error::{Error, Result};
use crate::lighting::LightingParams;
use crate::scene::Scene;
use crate::vk::sync::{transition, ImageTransition};
use crate::vk::timing::Timestamps;
use crate::vk::{Buffer, Context};
use features::{Features, Variant};
use gbuffer::GBufferPass;
use shade::LightingPass;
use targets::Targets;

/// GPU time of each pass (timestamp queries) and the frame's wall time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PassTimings {
    /// G-buffer raster pass, milliseconds (None without timestamp support).
    pub gbuffer_ms: Option<f64>,
    /// Culling pass of tiled many-light mode, milliseconds (None in the
    /// other modes, or without timestamp support).
    pub cull_ms: Option<f64>,
    /// Lighting pass, milliseconds.
    pub shade_ms: Option<f64>,
    /// Start and end of the passes that ran (G-buffer, culling, lighting), in
    /// GPU milliseconds after the G-buffer pass started: for traces.
    pub spans: [Option<(f64, f64)>; 3],
    /// Record + submit + wait + read back, milliseconds of wall time.
    pub frame_ms: f64,
}

/// Names of the passes of [`PassTimings::spans`].
pub const PASS_NAMES: [&str; 3] = ["gbuffer", "cull", "shade"];

/// One rendered frame, read back to the host.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Lit RGBA (float32, exactly what the lighting pass wrote), row 0 at the top.
    pub pixels: Vec<[f32; 4]>,
    /// The G-buffer, when [`RenderOptions::read_gbuffer`] asked for it.
    pub gbuffer: Option<GBufferData>,
    /// Pass timings.
    pub timings: PassTimings,
}

/// What a frame reads back.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// Also read the G-buffer back (for the reference and for debugging dumps).
    pub read_gbuffer: bool,
}

/// Which pipeline renders a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PipelineKind {
    /// Every feature, decided at run time, and the exact 112-byte G-buffer.
    General,
    /// Only what the scene uses, compiled in, with the G-buffer layout that
    /// follows ([`features::Features::of`]).
    #[default]
    Specialized,
}

/// Renders one scene: uploads its geometry once, then renders frames.
pub struct Renderer<'a> {
    ctx: &'a Context,
    scene: Scene,
    targets: Option<Targets>,
    gbuffer: Option<GBufferPass>,
    shade: Option<LightingPass>,
    timestamps: Option<Timestamps>,
    features: Features,
    /// Frame slots for [`Renderer::record`] (frames in flight).
    frames: usize,
    /// Frames recorded so far by [`Renderer::record`].
    recorded: u64,
    /// Resources replaced while recorded frames may still use them, with the
    /// count of frames recorded when they were replaced.
    retired: Vec<(u64, Retired)>,
}

/// A resource waiting for the frames that may use it.
enum Retired {
    Targets(Targets),
    Buffer(Buffer),
}

impl Retired {
    fn destroy(self, ctx: &Context) {
        match self {
            Retired::Targets(t) => t.destroy(ctx),
            Retired::Buffer(b) => b.destroy(ctx),
        }
    }
}

/// What [`Renderer::record`] needs per frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameInputs {
    /// The frame's slot, `0..frames in flight`, round-robin (frame k uses
    /// slot k mod frames): the caller has waited for the previous frame
    /// recorded with this slot (e.g. on its fence).
    pub slot: usize,
}

impl<'a> Renderer<'a> {
    /// Uploads `scene` and creates the passes (specialized for it) and the
    /// targets at its resolution.
    pub fn new(ctx: &'a Context, scene: &Scene) -> Result<Self> {
        Renderer::with_pipeline(ctx, scene, PipelineKind::Specialized)
    }

    /// Like [`Renderer::new`], with the pipeline chosen. The scene's own
    /// variant (its `gbuffer` and `shader_math` keys) applies.
    pub fn with_pipeline(ctx: &'a Context, scene: &Scene, kind: PipelineKind) -> Result<Self> {
        Renderer::with_variant(ctx, scene, kind, scene.variant)
    }

    /// Like [`Renderer::with_pipeline`], with the G-buffer encodings and shader
    /// math of `variant` (see [`features::Variant`]).
    pub fn with_variant(
        ctx: &'a Context,
        scene: &Scene,
        kind: PipelineKind,
        variant: Variant,
    ) -> Result<Self> {
        Renderer::with_frames_in_flight(ctx, scene, kind, variant, 1)
    }

    /// Like [`Renderer::with_variant`], with per-frame uniforms and light
    /// buffers for `frames` frames in flight, for [`Renderer::record`].
    pub fn with_frames_in_flight(
        ctx: &'a Context,
        scene: &Scene,
        kind: PipelineKind,
        variant: Variant,
        frames: usize,
    ) -> Result<Self> {
        if frames == 0 || frames > 16 {
            return Err(Error::Invalid(format!(
                "{frames} frames in flight; 1 to 16 are supported"
            )));
        }
        let extent = vk::Extent2D {
            width: scene.resolution[0],
            height: scene.resolution[1],
        };
        targets::check_extent(ctx, extent)
            .map_err(|e| Error::scene(&scene.source, "resolution", e.to_string()))?;
        let features = match kind {
            PipelineKind::General => Features::general(),
            PipelineKind::Specialized => Features::of(scene),
        }
        .with_variant_for(variant, scene.materials.len())
        .map_err(|reason| Error::scene(&scene.source, "gbuffer", reason))?;
        let features = match scene.many_lights {
            Some(m) => features.with_many(m.culling, scene.lighting.lights.len()),
            None => features,
        };
        let mut r = Renderer {
            ctx,
            scene: scene.clone(),
            targets: None,
            gbuffer: None,
            shade: None,
            timestamps: None,
            features,
            frames,
            recorded: 0,
            retired: Vec::new(),
        };
        r.targets = Some(Targets::new(ctx, extent, &r.features).map_err(|e| match e {
            // Out of memory for the targets: the resolution is what to change.
            Error::Allocation(reason) => Error::scene(&scene.source, "resolution", reason),
            e => e,
        })?);
        r.gbuffer = Some(GBufferPass::new(ctx, scene, &r.features, frames)?);
        let table = if r.features.material_table {
            gbuffer::material_pairs(scene)
        } else {
            Vec::new()
        };
        let mut shade = LightingPass::with_frames(ctx, &r.features, &table, frames)?;
        let bound = shade.bind_targets(ctx, r.targets());
        r.shade = Some(shade);
        bound?;
        r.timestamps = Timestamps::new(ctx, 3)?;
        Ok(r)
    }

    /// Clip to eye space for the lighting pass (positions rebuilt from depth),
    /// inverted in float64.
    fn inv_projection(&self, extent: vk::Extent2D) -> [f32; 16] {
        let aspect = extent.width as f64 / extent.height as f64;
        gbuffer::projection_matrix(&self.scene.camera.projection, aspect)
            .inverse()
            .as_mat4()
            .to_cols_array()
    }

    /// Images read back: the output, plus the G-buffer attachments if asked.
    fn planes(&self, options: RenderOptions) -> usize {
        1 + if options.read_gbuffer {
            self.features.channels().len()
        } else {
            0
        }
    }

    /// The features the pipeline supports (what it compiled in, when specialized).
    pub fn features(&self) -> &Features {
        &self.features
    }

    fn targets(&self) -> &Targets {
        self.targets
            .as_ref()
            .expect("targets exist while the renderer lives")
    }

    /// The scene being rendered.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Replaces the lights, light model, fog and background for later frames.
    /// A specialized pipeline accepts only lighting with the same features it
    /// was compiled for (light kinds, local viewer, color control, fog mode);
    /// anything else is an error, and nothing is changed.
    pub fn set_lighting(&mut self, lighting: LightingParams) -> Result<()> {
        if !self.features.supports(&lighting) {
            return Err(Error::Invalid(
                "the new lighting uses features the specialized pipeline left out; \
                 create a new renderer (or use PipelineKind::General)"
                    .into(),
            ));
        }
        self.scene.lighting = lighting;
        Ok(())
    }

    /// Renders a frame and reads it back (blocking). Reading the G-buffer back
    /// needs float32 encodings (the exact variant).
    pub fn render(&mut self, options: RenderOptions) -> Result<Frame> {
        if options.read_gbuffer && !self.features.exact_storage() {
            return Err(Error::Invalid(format!(
                "reading the G-buffer back needs the float32 encodings; this renderer uses {}",
                self.features.variant.name()
            )));
        }
        let start = Instant::now();
        let ctx = self.ctx;
        let extent = self.targets().extent;
        let pixels = extent.width as u64 * extent.height as u64;
        let readback = Buffer::new(
            ctx,
            "frame.readback",
            self.planes(options) as u64 * pixels * 16,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let result = self.render_into(&readback, options, start);
        readback.destroy(ctx);
        result
    }

    /// Renders a frame without reading anything back and returns the pass
    /// timings (for benchmarks).
    pub fn render_timed(&mut self) -> Result<PassTimings> {
        let start = Instant::now();
        let mut t = self.record_and_submit(None, RenderOptions::default())?;
        t.frame_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(t)
    }

    /// Changes the many-light cut-off threshold ε for later frames (0: no
    /// cut-off). An error in GL mode, or for ε outside [0, 1).
    pub fn set_epsilon(&mut self, epsilon: f64) -> Result<()> {
        let Some(m) = self.scene.many_lights.as_mut() else {
            return Err(Error::Invalid(
                "the cut-off threshold applies to many-light mode only".into(),
            ));
        };
        if !(0.0..1.0).contains(&epsilon) {
            return Err(Error::Invalid(format!(
                "epsilon {epsilon} is outside [0, 1)"
            )));
        }
        m.epsilon = epsilon;
        Ok(())
    }

    /// Tiled many-light mode: after a frame, the number of lights in each
    /// tile's list (row-major tiles of [`crate::shader_defs::TILE_SIZE`]
    /// pixels), read back from the culling pass's masks. `None` in the other modes.
    pub fn tile_light_counts(&self) -> Result<Option<Vec<u32>>> {
        let Some(layout) = self.shade.as_ref().and_then(|s| s.tile_masks()) else {
            return Ok(None);
        };
        let (masks, stride, tiles) = (layout.buffer, layout.stride, layout.tiles);
        let mask_words = layout.mask_words as usize;
        let ctx = self.ctx;
        let bytes = tiles * stride as u64 * 4;
        let readback = Buffer::new(
            ctx,
            "cull.readback",
            bytes.max(4),
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let copied = ctx.submit_and_wait(|cmd| {
            crate::vk::sync::memory_barrier(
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
                size: bytes.max(4).min(masks.size),
            };
            // SAFETY: both buffers are large enough and not in use elsewhere.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, masks.raw, readback.raw, &[region])
            };
            crate::vk::sync::memory_barrier(
                ctx,
                cmd,
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_WRITE,
                ),
                (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
            );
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
                .map(|t| t[..mask_words].iter().map(|w| w.count_ones()).sum())
                .collect()
        });
        readback.destroy(ctx);
        result.map(Some)
    }

    /// Records and submits one frame (reading back into `readback` if given)
    /// and waits for it; returns the G-buffer and lighting pass times.
    fn record_and_submit(
        &mut self,
        readback: Option<&Buffer>,
        options: RenderOptions,
    ) -> Result<PassTimings> {
        let ctx = self.ctx;
        if self.recorded > 0 {
            // Frames recorded by `record` may still use slot 0.
            // SAFETY: waiting only.
            unsafe { ctx.device.device_wait_idle() }.map_err(|result| Error::Vulkan {
                call: "vkDeviceWaitIdle",
                result,
            })?;
        }
        // Blocking frames have completed; recorded ones too, after the wait.
        self.free_retired(u64::MAX);
        let extent = self.targets().extent;
        let inv_projection = self.inv_projection(extent);
        self.gbuffer
            .as_mut()
            .expect("pass")
            .update(0, &self.scene, extent)?;
        self.shade.as_mut().expect("pass").update(
            ctx,
            0,
            &self.scene.lighting,
            self.scene.many_lights.map_or(0.0, |m| m.epsilon),
            extent,
            inv_projection,
        )?;
        let (targets, gb, shade, ts) = (
            self.targets(),
            self.gbuffer.as_ref().expect("pass"),
            self.shade.as_ref().expect("pass"),
            &self.timestamps,
        );
        ctx.submit_and_wait(|cmd| {
            // Timestamps around each pass, when the queue has them.
            let stamp = |pass: u32, end: bool| {
                if let Some(ts) = ts {
                    ts.write(ctx, cmd, pass, end);
                }
            };
            if let Some(ts) = ts {
                ts.reset(ctx, cmd);
            }
            transition(ctx, cmd, &begin_frame_transitions(targets));
            stamp(0, false);
            gb.record(ctx, cmd, 0, targets);
            stamp(0, true);
            transition(ctx, cmd, &gbuffer_to_sampled(targets));
            // Written in every mode (an empty span without culling), so that
            // every query of the pool is available.
            stamp(1, false);
            shade.record_cull(ctx, cmd, 0, extent);
            stamp(1, true);
            stamp(2, false);
            shade.record(ctx, cmd, 0, extent);
            stamp(2, true);
            if let Some(readback) = readback {
                let mut list = vec![(&targets.output, vk::ImageLayout::GENERAL)];
                if options.read_gbuffer {
                    list.extend(
                        targets
                            .gbuffer
                            .iter()
                            .map(|g| (g, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)),
                    );
                }
                host::record_readback(ctx, cmd, &list, readback);
            }
            Ok(())
        })?;
        let has_cull = shade.has_cull();
        // The frame has completed: buffers the pass replaced are unused.
        for b in self.shade.as_mut().expect("pass").take_retired() {
            b.destroy(ctx);
        }
        let mut t = PassTimings::default();
        if let Some(ts) = &self.timestamps {
            let spans = ts.read_spans(ctx)?;
            let ran = [true, has_cull, true];
            for (k, (span, ran)) in spans.iter().zip(ran).enumerate() {
                if ran {
                    t.spans[k] = Some(*span);
                }
            }
            let ms = |k: usize| t.spans[k].map(|(a, b)| b - a);
            (t.gbuffer_ms, t.cull_ms, t.shade_ms) = (ms(0), ms(1), ms(2));
        }
        Ok(t)
    }

    /// Records the frame — G-buffer pass, culling pass (tiled mode),
    /// lighting pass — into the caller's command buffer `cmd` (recording,
    /// outside a render pass), with no submit and no wait, for frame slot
    /// `inputs.slot` of the frames in flight this renderer was built for
    /// ([`Renderer::with_frames_in_flight`]). The caller submits `cmd`, and
    /// waits for it before it records the same slot again.
    ///
    /// On entry the targets' layouts do not matter (their contents are
    /// discarded); earlier commands on the same queue that use them are
    /// ordered before by the frame's first barrier (all commands). On exit:
    /// the G-buffer attachments in `SHADER_READ_ONLY_OPTIMAL`, the depth
    /// image in `READ_ONLY_OPTIMAL`, and the output ([`Renderer::output`])
    /// in `GENERAL`, written by `COMPUTE_SHADER` with `SHADER_STORAGE_WRITE`:
    /// a reader needs a barrier from there. No timestamps are written.
    pub fn record(&mut self, cmd: vk::CommandBuffer, inputs: &FrameInputs) -> Result<()> {
        let expected = (self.recorded % self.frames as u64) as usize;
        if inputs.slot != expected {
            return Err(Error::Invalid(format!(
                "frame slot {}: slots go round-robin (this frame's is {expected} of {} frames in flight)",
                inputs.slot, self.frames
            )));
        }
        let ctx = self.ctx;
        // Frames 0..done have completed (the caller waited for this slot's
        // previous frame, and slots go round-robin): what was retired before
        // frame `done` was recorded is unused.
        let done = self.recorded.saturating_sub(self.frames as u64 - 1);
        self.free_retired(done);
        let extent = self.targets().extent;
        let inv_projection = self.inv_projection(extent);
        let slot = inputs.slot;
        self.gbuffer
            .as_mut()
            .expect("pass")
            .update(slot, &self.scene, extent)?;
        let shade = self.shade.as_mut().expect("pass");
        shade.update(
            ctx,
            slot,
            &self.scene.lighting,
            self.scene.many_lights.map_or(0.0, |m| m.epsilon),
            extent,
            inv_projection,
        )?;
        let recorded = self.recorded;
        for b in shade.take_retired() {
            self.retired.push((recorded, Retired::Buffer(b)));
        }
        let (targets, gb, shade) = (
            self.targets(),
            self.gbuffer.as_ref().expect("pass"),
            self.shade.as_ref().expect("pass"),
        );
        transition(ctx, cmd, &begin_frame_transitions(targets));
        gb.record(ctx, cmd, slot, targets);
        transition(ctx, cmd, &gbuffer_to_sampled(targets));
        shade.record_cull(ctx, cmd, slot, extent);
        shade.record(ctx, cmd, slot, extent);
        self.recorded += 1;
        Ok(())
    }

    /// Resizes the targets for later frames. The old targets stay alive
    /// until every frame recorded before has completed (one full round of
    /// frame slots), so frames in flight keep theirs.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        let extent = vk::Extent2D { width, height };
        targets::check_extent(self.ctx, extent)?;
        let new = Targets::new(self.ctx, extent, &self.features)?;
        let shade = self.shade.as_mut().expect("pass");
        if let Err(e) = shade.bind_targets(self.ctx, &new) {
            new.destroy(self.ctx);
            return Err(e);
        }
        let old = self.targets.replace(new).expect("targets");
        self.retired.push((self.recorded, Retired::Targets(old)));
        self.scene.resolution = [width, height];
        Ok(())
    }

    /// The output image (RGBA32F, `GENERAL` after a frame; see
    /// [`Renderer::record`]).
    pub fn output(&self) -> &crate::vk::Image {
        &self.targets().output
    }

    /// Frees what was retired when at most `done` frames had been recorded
    /// (frames `0..done` have completed).
    fn free_retired(&mut self, done: u64) {
        let (free, keep): (Vec<_>, Vec<_>) = std::mem::take(&mut self.retired)
            .into_iter()
            .partition(|(at, _)| *at <= done);
        self.retired = keep;
        for (_, r) in free {
            r.destroy(self.ctx);
        }
    }

    fn render_into(
        &mut self,
        readback: &Buffer,
        options: RenderOptions,
        start: Instant,
    ) -> Result<Frame> {
        let extent = self.targets().extent;
        let mut timings = self.record_and_submit(Some(readback), options)?;
        let mut planes = host::split_planes(readback, extent, self.planes(options))?;
        let pixels = planes.remove(0);
        let table = self
            .features
            .material_table
            .then(|| gbuffer_data::MaterialTable {
                faces: self
                    .scene
                    .materials
                    .iter()
                    .map(|m| (m.front, m.back))
                    .collect(),
                two_side: self.features.two_side,
            });
        let gbuffer = options.read_gbuffer.then_some(GBufferData {
            width: extent.width,
            height: extent.height,
            channels: self.features.channels(),
            attachments: planes,
            table,
        });
        Ok(Frame {
            width: extent.width,
            height: extent.height,
            pixels,
            gbuffer,
            timings: {
                timings.frame_ms = start.elapsed().as_secs_f64() * 1e3;
                timings
            },
        })
    }
}

impl Drop for Renderer<'_> {
    fn drop(&mut self) {
        // SAFETY: waiting for the device before destroying what it may still use.
        unsafe {
            let _ = self.ctx.device.device_wait_idle();
        }
        self.free_retired(u64::MAX);
        if let Some(t) = self.timestamps.take() {
            t.destroy(self.ctx);
        }
        if let Some(s) = self.shade.take() {
            s.destroy(self.ctx);
        }
        if let Some(g) = self.gbuffer.take() {
            g.destroy(self.ctx);
        }
        if let Some(t) = self.targets.take() {
            t.destroy(self.ctx);
        }
    }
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
    let mut list: Vec<ImageTransition> = t
        .gbuffer
        .iter()
        .map(|img| ImageTransition {
            image: img.raw,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            new_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            dst_stage: vk::PipelineStageFlags2::COMPUTE_SHADER,
            dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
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
