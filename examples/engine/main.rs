//! An engine's integration, written as an engine would: it creates its own
//! Vulkan instance (with the validation layer and its own messenger), device,
//! queue and memory allocator, and lends them to deferlight
//! (`Context::from_external`; deferlight shares the allocator and destroys
//! none of them). deferlight's `Renderer` records each frame into the
//! engine's command buffers, two frames in flight, which the engine submits
//! with its own fences. On the way the engine edits a light and resizes the
//! targets; it reads the last frame's output image back itself, and checks
//! it against deferlight's own blocking frame (the same bits) and the float64
//! reference (within the portable bound, `deferlight_verify`).
//!
//! The engine's own Vulkan objects are in `vulkan.rs`; this file is what it
//! takes to render with deferlight on them. Run: `cargo run --release
//! --example engine` (`tests/gpu/external_device.rs` runs it as a test,
//! validation on, zero messages required).
mod vulkan;

use std::path::Path;
use std::sync::Mutex;

use ash::vk;
use deferlight::renderer::{FrameInputs, RenderOptions, Renderer, RendererConfig};
use deferlight::scene::{self, LoadOverrides};
use deferlight::vk::{Buffer, Context};
use deferlight_verify::{verify_frame, Bound, Search};
use gpu_allocator::MemoryLocation;
pub use vulkan::Engine;
use vulkan::{Frames, FRAMES_IN_FLIGHT};

/// Records the copy of the renderer's output image (`GENERAL`, written by
/// the lighting pass, as `Renderer::record` leaves it) into `buffer`.
///
/// # Safety
/// `cmd` is recording, after the renderer's frame in the same command stream.
unsafe fn record_output_copy(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    r: &Renderer,
    buffer: &Buffer,
) {
    let image = r.output();
    let range = vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .level_count(1)
        .layer_count(1);
    let to_src = [vk::ImageMemoryBarrier2::default()
        .image(image.raw)
        .subresource_range(range)
        .old_layout(vk::ImageLayout::GENERAL)
        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
        .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::COPY)
        .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)];
    let to_host = [vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    let layers = vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .layer_count(1);
    let (width, height) = (image.extent.width, image.extent.height);
    let extent = vk::Extent3D {
        width,
        height,
        depth: 1,
    };
    let region = vk::BufferImageCopy::default()
        .image_subresource(layers)
        .image_extent(extent);
    // SAFETY: as this function's contract says.
    unsafe {
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_src),
        );
        d.cmd_copy_image_to_buffer(
            cmd,
            image.raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.raw,
            &[region],
        );
        d.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().memory_barriers(&to_host),
        );
    }
}

/// What the engine's frames gave.
pub struct Report {
    /// Pixels lit in the last frame.
    pub covered: usize,
    /// Its largest error against the float64 reference on its G-buffer.
    pub max_abs_error: f64,
    /// The error any conformant device stays within there.
    pub portable_bound: f64,
    /// The engine's read-back equals deferlight's own blocking frame.
    pub identical: bool,
}

/// Six frames in the engine's command buffers: a light edit before the
/// third, a resize from half size to `width` × `height` before the fifth;
/// the engine reads the last one back, and it is checked.
pub fn frames(e: &Engine, ctx: &Context, width: u32, height: u32) -> Result<Report, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.json");
    let half = LoadOverrides {
        width: Some(width / 2),
        height: Some(height / 2),
        ..Default::default()
    };
    let scene = scene::load_with(&path, &half).map_err(|e| e.to_string())?;
    let config = RendererConfig {
        frames_in_flight: FRAMES_IN_FLIGHT,
        ..Default::default()
    };
    let mut r = Renderer::with_config(ctx, &scene, &config).map_err(|e| e.to_string())?;
    let bytes = 16 * width as u64 * height as u64;
    let frames = Frames::new(e).map_err(|e| e.to_string())?;
    let buffer = Buffer::new(
        ctx,
        "engine.readback",
        bytes,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    );
    let buffer = match buffer {
        Ok(b) => b,
        Err(err) => {
            frames.destroy(e);
            return Err(err.to_string());
        }
    };
    let mut result = Ok(());
    for k in 0..6 {
        if k == 2 {
            let mut lighting = r.lighting().clone();
            lighting.lights[0].diffuse = [0.2, 0.4, 1.0, 1.0];
            result = result.and_then(|()| r.set_lighting(lighting).map_err(|e| e.to_string()));
        }
        if k == 4 {
            result = result.and_then(|()| r.resize(width, height).map_err(|e| e.to_string()));
        }
        let slot = k % FRAMES_IN_FLIGHT;
        result = result.and_then(|()| {
            frames.submit(e, k, |cmd| {
                // SAFETY: `cmd` is recording and submitted once, after this
                // slot's previous frame completed; the engine waits for
                // every frame before the renderer is dropped.
                unsafe { r.record(cmd, &FrameInputs { slot }) }.map_err(|e| e.to_string())?;
                if k == 5 {
                    // SAFETY: after the frame, in the same command buffer.
                    unsafe { record_output_copy(&e.device, cmd, &r, &buffer) };
                }
                Ok(())
            })
        });
    }
    frames.destroy(e);
    let engine_pixels =
        result.and_then(|()| buffer.read().map(<[u8]>::to_vec).map_err(|e| e.to_string()));
    // SAFETY: `frames.destroy` waited for every frame that copied into it.
    unsafe { buffer.destroy(ctx) };
    check(&scene, &mut r, &engine_pixels?)
}

/// The engine's read-back against deferlight's blocking frame of the same
/// state and against the float64 reference.
fn check(scene: &scene::Scene, r: &mut Renderer, engine_pixels: &[u8]) -> Result<Report, String> {
    let frame = r
        .render(RenderOptions { read_gbuffer: true })
        .map_err(|e| e.to_string())?;
    let mut edited = scene.clone();
    (edited.lighting, edited.resolution) = (r.lighting().clone(), r.resolution());
    let verdict = verify_frame(&edited, &frame, &Search::default()).map_err(|e| e.to_string())?;
    let Bound::Portable(portable_bound) = verdict.bound else {
        return Err(format!(
            "the precision model does not cover the scene: {:?}",
            verdict.bound
        ));
    };
    let error = verdict.error;
    Ok(Report {
        covered: error.covered,
        max_abs_error: if error.non_finite > 0 {
            f64::INFINITY
        } else {
            error.max_abs
        },
        portable_bound,
        identical: bytemuck::cast_slice::<[f32; 4], u8>(&frame.pixels) == engine_pixels,
    })
}

/// The whole integration: engine, deferlight on its device, the frames.
pub fn run(width: u32, height: u32) -> Result<(Report, Vec<String>), String> {
    let messages = Mutex::new(Vec::new());
    let engine = Engine::new(&messages)?;
    let report = {
        // SAFETY: the engine's handles belong together (one instance, its
        // physical device, a device created from it with the 1.3 features, a
        // queue of that device's graphics + compute family); the engine
        // outlives the context, which is dropped in this block; one thread.
        let ctx =
            unsafe { Context::from_external(engine.external()) }.map_err(|e| e.to_string())?;
        frames(&engine, &ctx, width, height)
    };
    engine.destroy();
    report.map(|r| (r, messages.into_inner().expect("log")))
}

#[allow(dead_code)]
fn main() {
    // SAFETY: one thread, before Vulkan is loaded: lavapipe at a non-default
    // LP_NATIVE_VECTOR_WIDTH gets a shader cache of its own.
    unsafe { deferlight::vk::lavapipe::use_cache_for_width() };
    match run(320, 180) {
        Ok((r, messages)) => {
            println!(
                "engine frames: {} lit pixels, max abs error vs float64 {:.2e} (portable bound {:.2e}), same bits as a blocking frame: {}, {} validation messages",
                r.covered, r.max_abs_error, r.portable_bound, r.identical, messages.len()
            );
            messages.iter().for_each(|m| eprintln!("{m}"));
            if !messages.is_empty() || r.max_abs_error > r.portable_bound || !r.identical {
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("engine: {e}");
            std::process::exit(1);
        }
    }
}
