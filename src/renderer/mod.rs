//! The passes and the frame. Each stage of a frame lives in one folder or
//! file, in the order the frame runs them: the G-buffer raster pass with its
//! pipeline, textures, render targets and host-side data ([`gbuffer`]), the
//! culling pass of tiled many-light mode ([`cull`]), the compute lighting
//! pass ([`shade`]), read-back and image output ([`output`]), and the frame's
//! command sequence (`frame`). Beside them: what a scene needs of the
//! pipeline ([`features`]), the CPU packing of what the passes read
//! ([`pack`]) and the shader variants ([`shaders`]).
//!
//! Reads a [`Scene`] (CPU structs) once, uploads it, and keeps only what later
//! frames need ([`Renderer::lighting`], the camera, color material, material
//! faces); owns every GPU resource it creates and frees them on drop, replaced
//! ones through one [`RetireQueue`]. It borrows the [`Context`], which must
//! outlive it.

pub mod cull;
mod explain;
pub mod features;
mod frame;
pub mod gbuffer;
#[cfg(feature = "host-gbuffer")]
pub mod host_gbuffer;
pub mod output;
pub mod pack;
pub mod shade;
pub mod shaders;
pub mod stats;

use std::mem::ManuallyDrop;
use std::time::Instant;

use ash::vk;
use gpu_allocator::MemoryLocation;

pub use crate::setup_timing::SetupTimings;
pub use gbuffer::GBufferData;

use crate::error::{Error, Result};
use crate::lighting::{LightingParams, ManyLights, Material};
use crate::scene::{Camera, ColorMaterial, Scene};
use crate::vk::timing::Timestamps;
use crate::vk::{Buffer, Context, RetireQueue};
#[cfg(feature = "bench-floors")]
pub use features::Floor;
use features::{Features, Variant};
pub use features::{GBufferRead, OutputPrecision};
use frame::Passes;
use gbuffer::targets::{self, Targets};
use output::readback;
use shade::ShadeInputs;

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
    /// Of a frame read back ([`Renderer::render`]): the GPU time of the
    /// copies of the images into the host-visible buffer (timestamps around
    /// them, inside the frame's submission). None without read-back or
    /// without timestamp support.
    pub readback_copy_ms: Option<f64>,
    /// Of a frame read back: the host's wall time to map the buffer and
    /// convert it into RGBA float planes, after the submission completed.
    /// None without read-back. `frame_ms` includes both read-back times.
    pub readback_convert_ms: Option<f64>,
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
    /// Lit RGBA, row 0 at the top: exactly what the lighting pass wrote with
    /// a float32 output; with an 8-bit output ([`OutputPrecision::Unorm8`])
    /// each byte of [`Frame::rgba8`] divided by 255.
    pub pixels: Vec<[f32; 4]>,
    /// The bytes of an 8-bit output ([`OutputPrecision::Unorm8`]), as the
    /// device rounded them; `None` with a float32 output.
    pub rgba8: Option<Vec<[u8; 4]>>,
    /// The G-buffer, when [`RenderOptions::read_gbuffer`] asked for it.
    pub gbuffer: Option<GBufferData>,
    /// Pass timings.
    pub timings: PassTimings,
    /// The scene's colour pipeline: in the linear workflow a float32 output
    /// holds linear values and an 8-bit output sRGB-encoded bytes (and
    /// `pixels` those bytes / 255).
    pub color_space: crate::scene::ColorSpace,
}

/// What a frame reads back.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// Also read the G-buffer back (for the reference and for debugging dumps).
    pub read_gbuffer: bool,
}

/// How to build a [`Renderer`] ([`Renderer::with_config`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RendererConfig {
    /// General or specialized pipeline.
    pub pipeline: PipelineKind,
    /// G-buffer encodings and shader math (`None`: the scene's own, from its
    /// `gbuffer` and `shader_math` keys).
    pub variant: Option<Variant>,
    /// Frames in flight for [`Renderer::record`], 1 to 16.
    pub frames_in_flight: usize,
    /// What the lighting pass writes: float32, or the 8 bits a PNG holds.
    pub output: OutputPrecision,
    /// A measurement floor instead of the real passes (benchmarks only; see
    /// `Floor`; feature `bench-floors`).
    #[cfg(feature = "bench-floors")]
    pub floor: Option<Floor>,
    /// How the lighting pass reads the G-buffer. `None`: storage images on a
    /// CPU device (lavapipe) where the layout allows them
    /// ([`features::GBufferLayout::storage_read_possible`]), sampled images otherwise. An
    /// explicit [`GBufferRead::Storage`] the layout cannot have is an error.
    pub gbuffer_read: Option<GBufferRead>,
    /// The device class the lighting pass is shaped for (`None`: the
    /// device's own, [`features::DeviceClass::of`]). The output is
    /// bit-identical either way; a test renders one class on the other's
    /// device to show it.
    pub device_class: Option<features::DeviceClass>,
    /// The float controls the lighting pass declares (`None`: every one the
    /// device supports, [`features::FloatControls::of`]; the precision model
    /// bounds both). One the device lacks is an error.
    pub float_controls: Option<features::FloatControls>,
}

impl Default for RendererConfig {
    fn default() -> Self {
        RendererConfig {
            pipeline: PipelineKind::Specialized,
            variant: None,
            frames_in_flight: 1,
            output: OutputPrecision::Float32,
            #[cfg(feature = "bench-floors")]
            floor: None,
            gbuffer_read: None,
            device_class: None,
            float_controls: None,
        }
    }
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

/// What a renderer keeps of its scene after upload: what later frames,
/// [`Renderer::set_lighting`], [`Renderer::set_epsilon`] and G-buffer
/// read-back need (no vertex arrays, no texture pixels).
struct SceneState {
    camera: Camera,
    lighting: LightingParams,
    color_material: Option<ColorMaterial>,
    many_lights: Option<ManyLights>,
    /// Front and back of each material, with a material table (for
    /// [`GBufferData::table`]); empty without.
    material_faces: Vec<(Material, Material)>,
    color_space: crate::scene::ColorSpace,
}

/// Renders one scene: uploads its geometry once, then renders frames.
pub struct Renderer<'a> {
    ctx: &'a Context,
    state: SceneState,
    /// Destroyed once, in `Drop`.
    passes: ManuallyDrop<Passes>,
    features: Features,
    /// Frame slots for [`Renderer::record`] (frames in flight).
    frames: usize,
    /// Frames recorded so far by [`Renderer::record`].
    recorded: u64,
    /// Resources replaced while recorded frames may still use them.
    retired: RetireQueue,
    /// Where construction spent its time.
    setup: SetupTimings,
    /// Timestamps around a blocking frame's read-back copies.
    readback_stamps: Option<Timestamps>,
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
    /// Uploads `scene` and creates the passes (specialized for it, with the
    /// scene's own G-buffer encodings and shader math) and the targets at its
    /// resolution: [`Renderer::with_config`] with the default configuration.
    pub fn new(ctx: &'a Context, scene: &Scene) -> Result<Self> {
        Renderer::with_config(ctx, scene, &RendererConfig::default())
    }

    /// Uploads `scene` and creates the passes and targets as `config` says.
    pub fn with_config(ctx: &'a Context, scene: &Scene, config: &RendererConfig) -> Result<Self> {
        let frames = config.frames_in_flight;
        if frames == 0 || frames > 16 {
            return Err(Error::invalid(
                "config.frames_in_flight",
                format!("{frames} frames in flight; 1 to 16 are supported"),
            ));
        }
        let extent = vk::Extent2D {
            width: scene.resolution[0],
            height: scene.resolution[1],
        };
        targets::check_extent(ctx, extent)
            .map_err(|e| Error::scene(&scene.source, "resolution", e.to_string()))?;
        let features = Features::for_renderer(
            scene,
            config,
            features::DeviceClass::of(ctx),
            features::FloatControls::of(ctx),
        )?;
        let clock = crate::setup_timing::SetupClock::new();
        let setup_start = Instant::now();
        let passes = Passes::new(ctx, scene, &features, extent, frames, &clock);
        let mut setup = clock.finish(setup_start.elapsed().as_secs_f64() * 1e3);
        // SAFETY: nothing is submitted with the passes before they are kept.
        let passes = unsafe { crate::vk::guard::Guard::new(ctx, passes?) };
        let stamps_start = Instant::now();
        let readback_stamps = Timestamps::new(ctx, 1)?;
        setup.total_ms += stamps_start.elapsed().as_secs_f64() * 1e3;
        let material_faces = match features.layout.material_table {
            true => scene.materials.iter().map(|m| (m.front, m.back)).collect(),
            false => Vec::new(),
        };
        Ok(Renderer {
            ctx,
            state: SceneState {
                camera: scene.camera,
                lighting: scene.lighting.clone(),
                color_material: scene.color_material,
                many_lights: scene.many_lights,
                material_faces,
                color_space: scene.color_space,
            },
            passes: ManuallyDrop::new(passes.keep()),
            features,
            frames,
            recorded: 0,
            retired: RetireQueue::new(),
            setup,
            readback_stamps,
        })
    }

    /// Where building this renderer spent its time: shader compilation (and
    /// how many shaders came from a cache), pipeline creation, uploads, and
    /// the whole construction (wall clock).
    pub fn setup_timings(&self) -> &SetupTimings {
        &self.setup
    }

    /// Clip to eye space for the lighting pass (positions rebuilt from depth),
    /// inverted in float64.
    fn inv_projection(&self, extent: vk::Extent2D) -> [f32; 16] {
        let aspect = extent.width as f64 / extent.height as f64;
        gbuffer::projection_matrix(&self.state.camera.projection, aspect)
            .inverse()
            .as_mat4()
            .to_cols_array()
    }

    /// The inverse projection in float64 (what positions rebuilt from depth
    /// mean exactly).
    fn inv_projection64(&self, extent: vk::Extent2D) -> [f64; 16] {
        let aspect = extent.width as f64 / extent.height as f64;
        gbuffer::projection_matrix(&self.state.camera.projection, aspect)
            .inverse()
            .to_cols_array()
    }

    /// The formats of the G-buffer planes read back, as stored: every
    /// attachment if asked, and the depth buffer where positions are rebuilt
    /// from it; else none.
    fn gbuffer_planes(&self, options: RenderOptions) -> Vec<vk::Format> {
        if !options.read_gbuffer {
            return Vec::new();
        }
        let layout = &self.features.layout;
        let mut formats: Vec<vk::Format> = layout
            .channels()
            .iter()
            .map(|c| layout.format(*c))
            .collect();
        if layout.variant.position == features::PositionFormat::Depth {
            formats.push(targets::DEPTH_FORMAT);
        }
        formats
    }

    /// Bytes read back: the output, plus the G-buffer planes if asked (each
    /// plane's span rounded up to 16 bytes).
    fn readback_bytes(&self, options: RenderOptions) -> u64 {
        let extent = self.passes.targets.extent;
        let pixels = extent.width as u64 * extent.height as u64;
        let gbuffer: u64 = self
            .gbuffer_planes(options)
            .iter()
            .map(|f| readback::plane_span(pixels * readback::texel_bytes(*f)))
            .sum();
        readback::plane_span(pixels * self.features.output.precision.bytes_per_pixel() as u64)
            + gbuffer
    }

    /// The features the pipeline supports (what it compiled in, when specialized).
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// The lighting later frames use (the scene's, or the last
    /// [`Renderer::set_lighting`]).
    pub fn lighting(&self) -> &LightingParams {
        &self.state.lighting
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.state.camera
    }

    /// The targets' size, [width, height] (the scene's resolution or the last
    /// [`Renderer::resize`]).
    pub fn resolution(&self) -> [u32; 2] {
        let e = self.passes.targets.extent;
        [e.width, e.height]
    }

    /// Replaces the lights, light model, fog and background for later frames.
    /// A specialized pipeline accepts only lighting with the same features it
    /// was compiled for (light kinds, local viewer, color control, fog mode);
    /// anything else is an error, and nothing is changed.
    pub fn set_lighting(&mut self, lighting: LightingParams) -> Result<()> {
        if !self.features.supports(&lighting) {
            return Err(Error::Unsupported(
                "the new lighting uses features the specialized pipeline left out; \
                 create a new renderer (or use PipelineKind::General)"
                    .into(),
            ));
        }
        self.state.lighting = lighting;
        Ok(())
    }

    /// Renders a frame and reads it back (blocking). The G-buffer comes back
    /// as stored ([`GBufferData::stored`] describes a lossy encoding).
    pub fn render(&mut self, options: RenderOptions) -> Result<Frame> {
        let start = Instant::now();
        let ctx = self.ctx;
        let readback = Buffer::new(
            ctx,
            "frame.readback",
            self.readback_bytes(options),
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let result = self.render_into(&readback, options, start);
        // SAFETY: render_into waited for the frame that copied into it.
        unsafe { readback.destroy(ctx) };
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
        let Some(m) = self.state.many_lights.as_mut() else {
            return Err(Error::Unsupported(
                "the cut-off threshold applies to many-light mode only".into(),
            ));
        };
        if !(0.0..1.0).contains(&epsilon) {
            return Err(Error::invalid(
                "epsilon",
                format!("{epsilon} is outside [0, 1)"),
            ));
        }
        m.epsilon = epsilon;
        Ok(())
    }

    /// Tiled many-light mode: after a frame, the number of lights in each
    /// tile's lists (every depth slice's, without repeats; row-major tiles of [`crate::shader_defs::TILE_SIZE`]
    /// pixels), read back from the culling pass's masks. `None` in the other modes.
    pub fn tile_light_counts(&self) -> Result<Option<Vec<u32>>> {
        match self.passes.cull.as_ref().and_then(|c| c.tile_masks()) {
            Some(masks) => cull::tile_light_counts(self.ctx, &masks).map(Some),
            None => Ok(None),
        }
    }

    /// Tiled many-light mode: after a frame, each tile's depth range and the
    /// light list of each of its depth slices (ascending indices; tiles as in
    /// [`Renderer::tile_light_counts`]). `None` in the other modes.
    pub fn tile_light_lists(&self) -> Result<Option<Vec<cull::TileLists>>> {
        match self.passes.cull.as_ref().and_then(|c| c.tile_masks()) {
            Some(masks) => cull::tile_light_lists(self.ctx, &masks).map(Some),
            None => Ok(None),
        }
    }

    /// Writes frame slot `slot`'s uniforms for the current camera and
    /// lighting (its previous frame has completed).
    fn update_passes(&mut self, slot: usize) -> Result<()> {
        let extent = self.passes.targets.extent;
        let inputs = ShadeInputs {
            params: &self.state.lighting,
            epsilon: self.state.many_lights.map_or(0.0, |m| m.epsilon),
            extent,
            inv_projection: self.inv_projection(extent),
        };
        let two_side = self.state.lighting.light_model.two_side;
        let passes = &mut *self.passes;
        let cm = self.state.color_material;
        passes
            .gbuffer
            .update(slot, &self.state.camera, two_side, cm, extent)?;
        // SAFETY: the callers (record_and_submit, record) ensure the slot's
        // previous frame has completed; the bound views are the targets',
        // alive (replaced ones wait in `retired`).
        let cull_inputs = unsafe { passes.shade.update(self.ctx, slot, &inputs) }?;
        if let (Some(cull), Some(cull_inputs)) = (passes.cull.as_mut(), cull_inputs) {
            let (retired, recorded) = (&mut self.retired, self.recorded);
            // SAFETY: as above.
            unsafe {
                cull.update(
                    self.ctx,
                    &passes.shade,
                    slot,
                    cull_inputs,
                    retired,
                    recorded,
                )
            }?;
        }
        Ok(())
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
        // SAFETY: no frame that may use a retired resource is pending.
        unsafe { self.retired.free_all(ctx) };
        self.update_passes(0)?;
        let p = &*self.passes;
        let targets = &p.targets;
        ctx.submit_and_wait(|cmd| {
            // SAFETY: `cmd` is recording; the passes were updated for slot
            // 0; the submission is waited for before anything changes.
            unsafe { frame::record_frame(ctx, cmd, 0, p, true) };
            if let Some(readback) = readback {
                let mut list = vec![(&targets.output, vk::ImageLayout::GENERAL)];
                if options.read_gbuffer {
                    list.extend(
                        targets
                            .gbuffer
                            .iter()
                            .map(|g| (g, targets.gbuffer_read_layout().0)),
                    );
                    if self.features.layout.variant.position == features::PositionFormat::Depth {
                        list.push((&targets.depth, vk::ImageLayout::READ_ONLY_OPTIMAL));
                    }
                }
                // SAFETY: `cmd` is recording outside a render pass, after the
                // frame, which leaves the images in the layouts listed; the
                // read-back buffer holds every plane; the submission is
                // waited for. The query pool was reset before its writes.
                unsafe {
                    let stamps = self.readback_stamps.as_ref();
                    if let Some(ts) = stamps {
                        ts.reset(ctx, cmd);
                        ts.write(ctx, cmd, 0, false);
                    }
                    readback::record_readback(ctx, cmd, &list, readback);
                    if let Some(ts) = stamps {
                        ts.write(ctx, cmd, 0, true);
                    }
                }
            }
            Ok(())
        })?;
        // The frame has completed: what it replaced is unused.
        // SAFETY: this blocking frame waited; earlier ones were waited for
        // before it was recorded.
        unsafe { self.retired.free_all(ctx) };
        let mut t = PassTimings::default();
        if let Some(ts) = &self.passes.timestamps {
            let spans = ts.read_spans(ctx)?;
            let ran = [true, self.passes.cull.is_some(), true];
            for (k, (span, ran)) in spans.iter().zip(ran).enumerate() {
                if ran {
                    t.spans[k] = Some(*span);
                }
            }
            let ms = |k: usize| t.spans[k].map(|(a, b)| b - a);
            (t.gbuffer_ms, t.cull_ms, t.shade_ms) = (ms(0), ms(1), ms(2));
        }
        if let (Some(ts), Some(_)) = (&self.readback_stamps, readback) {
            t.readback_copy_ms = ts.read_ms(ctx)?.first().copied();
        }
        Ok(t)
    }

    /// Records the frame — G-buffer pass, culling pass (tiled mode),
    /// lighting pass — into the caller's command buffer `cmd`, with no
    /// submit and no wait, for frame slot `inputs.slot` of the frames in
    /// flight this renderer was built for
    /// ([`RendererConfig::frames_in_flight`]). Slots must go round-robin
    /// (checked: another slot is an error, and nothing is recorded).
    ///
    /// On entry the targets' layouts do not matter (their contents are
    /// discarded); earlier commands on the same queue that use them are
    /// ordered before by the frame's first barrier (all commands). On exit:
    /// the G-buffer attachments in `SHADER_READ_ONLY_OPTIMAL` (in `GENERAL`
    /// where the lighting pass reads them as storage images:
    /// `features().gbuffer_read`, [`GBufferRead`]), the depth image in
    /// `READ_ONLY_OPTIMAL`, and the output ([`Renderer::output`])
    /// in `GENERAL`, written by `COMPUTE_SHADER` with `SHADER_STORAGE_WRITE`:
    /// a reader needs a barrier from there. No timestamps are written.
    ///
    /// # Safety
    /// - `cmd` is a primary command buffer of this renderer's device, in the
    ///   recording state, outside a render pass, and is submitted to the
    ///   context's queue (or one ordered with it) before the next `record`
    ///   or blocking render, and submitted once: later frames may free what
    ///   it uses once it has completed.
    /// - The previous frame recorded with `inputs.slot` has completed on the
    ///   GPU (the caller waited for its fence or timeline value): its
    ///   uniform buffers and descriptor set are rewritten now.
    /// - Every frame recorded with this renderer completes before the
    ///   renderer is dropped (drop waits for the device, so a submitted
    ///   frame is enough) and before `cmd` is freed or reset.
    pub unsafe fn record(&mut self, cmd: vk::CommandBuffer, inputs: &FrameInputs) -> Result<()> {
        let expected = (self.recorded % self.frames as u64) as usize;
        if inputs.slot != expected {
            return Err(Error::invalid(
                "inputs.slot",
                format!(
                    "slot {}: slots go round-robin (this frame's is {expected} of {} frames in flight)",
                    inputs.slot, self.frames
                ),
            ));
        }
        let ctx = self.ctx;
        // Frames 0..done have completed (the caller waited for this slot's
        // previous frame, and slots go round-robin): what was retired before
        // frame `done` was recorded is unused.
        let done = self.recorded.saturating_sub(self.frames as u64 - 1);
        // SAFETY: frames 0..done have completed, as this function's contract
        // (the slot's previous frame completed) and round-robin slots imply.
        unsafe { self.retired.free_completed(ctx, done) };
        let slot = inputs.slot;
        self.update_passes(slot)?;
        let p = &*self.passes;
        // SAFETY: as this function's contract says; the passes were just
        // updated for `slot`.
        unsafe { frame::record_frame(ctx, cmd, slot, p, false) };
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
        if let Err(e) = self.passes.shade.bind_targets(&new) {
            // SAFETY: nothing was recorded with the new targets.
            unsafe { new.destroy(self.ctx) };
            return Err(e);
        }
        let old = std::mem::replace(&mut self.passes.targets, new);
        for image in old.into_images() {
            self.retired.retire(self.recorded, image);
        }
        Ok(())
    }

    /// The output image (RGBA32F, or RGBA8 with [`OutputPrecision::Unorm8`];
    /// `GENERAL` after a frame; see [`Renderer::record`]).
    pub fn output(&self) -> &crate::vk::Image {
        &self.passes.targets.output
    }

    fn render_into(
        &mut self,
        readback: &Buffer,
        options: RenderOptions,
        start: Instant,
    ) -> Result<Frame> {
        let extent = self.passes.targets.extent;
        let mut timings = self.record_and_submit(Some(readback), options)?;
        let convert = Instant::now();
        let bytes = readback.read()?;
        let n = extent.width as usize * extent.height as usize;
        let output_bytes = n * self.features.output.precision.bytes_per_pixel() as usize;
        // The G-buffer planes start at the output plane's 16-byte span.
        let gbuffer_start = readback::plane_span(output_bytes as u64) as usize;
        // The renderer sized the read-back buffer for these options.
        assert!(
            bytes.len() as u64 >= self.readback_bytes(options),
            "read-back buffer smaller than the frame's planes"
        );
        let (pixels, rgba8) = match self.features.output.precision {
            OutputPrecision::Float32 => (readback::decode_f32_planes(bytes, n, 1)?.remove(0), None),
            OutputPrecision::Unorm8 => {
                let rgba8: Vec<[u8; 4]> = bytes[..output_bytes]
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect();
                let pixels = rgba8.iter().map(|c| c.map(|b| f32::from(b) / 255.0));
                (pixels.collect(), Some(rgba8))
            }
        };
        let mut planes = Vec::new();
        let mut at = gbuffer_start;
        for format in self.gbuffer_planes(options) {
            planes.push(readback::decode_plane(&bytes[at..], n, format)?);
            at += readback::plane_span(n as u64 * readback::texel_bytes(format)) as usize;
        }
        let depth = (self.features.layout.variant.position == features::PositionFormat::Depth
            && options.read_gbuffer)
            .then(|| {
                planes
                    .pop()
                    .expect("the depth plane")
                    .iter()
                    .map(|d| d[0])
                    .collect()
            });
        timings.readback_convert_ms = Some(convert.elapsed().as_secs_f64() * 1e3);
        let table = self
            .features
            .layout
            .material_table
            .then(|| gbuffer::data::MaterialTable {
                faces: self.state.material_faces.clone(),
                two_side: self.features.permutation.two_side,
            });
        let stored = (!self.features.exact_storage()).then(|| gbuffer::data::StoredEncoding {
            variant: self.features.layout.variant,
            depth: depth.unwrap_or_default(),
            inv_projection: self.inv_projection(extent),
            inv_projection64: self.inv_projection64(extent),
        });
        let gbuffer = options.read_gbuffer.then_some(GBufferData {
            width: extent.width,
            height: extent.height,
            channels: self.features.channels(),
            attachments: planes,
            table,
            stored,
        });
        timings.frame_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(Frame {
            width: extent.width,
            height: extent.height,
            pixels,
            rgba8,
            gbuffer,
            timings,
            color_space: self.state.color_space,
        })
    }
}

impl Drop for Renderer<'_> {
    fn drop(&mut self) {
        // SAFETY: waiting for the device before destroying what it may still use.
        unsafe {
            let _ = self.ctx.device.device_wait_idle();
        }
        // SAFETY: the device is idle.
        unsafe { self.retired.free_all(self.ctx) };
        // SAFETY: `passes` is taken once, here, and not used afterwards.
        let passes = unsafe { ManuallyDrop::take(&mut self.passes) };
        // SAFETY: the device is idle: every frame has completed.
        unsafe {
            passes.destroy(self.ctx);
            if let Some(t) = self.readback_stamps.take() {
                t.destroy(self.ctx);
            }
        }
    }
}
