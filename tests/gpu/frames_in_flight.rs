//! `Renderer::record` into the caller's command buffers with two frames in
//! flight: the lights change every frame and the targets are resized between
//! frames, the second frame is recorded and submitted before the first has
//! completed, and every frame equals what `Renderer::render` gives for the
//! same lights and size; validation (with synchronization validation) is on
//! and must stay silent. Both a GL-mode and a tiled many-light scene.
use deferlight_test_support as common;

use std::path::Path;

use ash::vk;
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{FrameInputs, RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::vk::{Buffer, Context};
use gpu_allocator::MemoryLocation;

const FRAMES: usize = 2;

/// Frame k's lights: light 0's diffuse scaled, so every frame differs.
/// In many-light mode frames 0–2 have 250 lights and later ones all, so the
/// tile-mask buffer grows while a frame is pending.
fn lighting_for(scene: &Scene, k: usize) -> deferlight::lighting::LightingParams {
    let mut l = scene.lighting.clone();
    if scene.many_lights.is_some() && k < 3 {
        l.lights.truncate(250);
    }
    let s = 0.4 + 0.15 * k as f32;
    for c in 0..3 {
        l.lights[0].diffuse[c] *= s;
    }
    l
}

/// The size grows between frames 1 and 2 (more tiles, more tile masks).
fn size_for(k: usize) -> [u32; 2] {
    if k < 2 {
        [96, 64]
    } else {
        [128, 80]
    }
}

fn run(ctx: &Context, scene: &Scene) {
    let d = &ctx.device;
    let mut r = Renderer::with_config(
        ctx,
        scene,
        &RendererConfig {
            frames_in_flight: FRAMES,
            ..RendererConfig::default()
        },
    )
    .expect("renderer");
    // The caller's command pool, command buffers, fences and read-back buffers.
    // SAFETY: valid device and create infos; destroyed below.
    let pool = unsafe {
        d.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(ctx.queue_family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }
    .expect("pool");
    let cmds = unsafe {
        d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(FRAMES as u32),
        )
    }
    .expect("command buffers");
    let fences: Vec<vk::Fence> = (0..FRAMES)
        .map(|_| {
            unsafe {
                d.create_fence(
                    &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                    None,
                )
            }
            .expect("fence")
        })
        .collect();
    let max = 128 * 80 * 16;
    let readback: Vec<Buffer> = (0..FRAMES)
        .map(|k| {
            Buffer::new(
                ctx,
                &format!("test.readback[{k}]"),
                max,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )
            .expect("buffer")
        })
        .collect();
    let frames = 5;
    let mut got: Vec<Vec<[f32; 4]>> = Vec::new();
    let mut pending: [Option<usize>; FRAMES] = [None; FRAMES];
    let collect = |slot: usize, frame: usize, got: &mut Vec<Vec<[f32; 4]>>| {
        let [w, h] = size_for(frame);
        let bytes = readback[slot].read().expect("mapped");
        let px: Vec<[f32; 4]> =
            bytemuck::cast_slice::<u8, [f32; 4]>(&bytes[..(w * h * 16) as usize]).to_vec();
        if got.len() <= frame {
            got.resize(frame + 1, Vec::new());
        }
        got[frame] = px;
    };
    for k in 0..frames {
        let slot = k % FRAMES;
        // SAFETY: waiting for this slot's previous frame only; frame k − 1
        // (the other slot) may still be running.
        unsafe { d.wait_for_fences(&[fences[slot]], true, u64::MAX) }.expect("wait");
        if let Some(frame) = pending[slot].take() {
            collect(slot, frame, &mut got);
        }
        unsafe { d.reset_fences(&[fences[slot]]) }.expect("reset");
        if k == 2 {
            let [w, h] = size_for(k);
            r.resize(w, h).expect("resize");
        }
        r.set_lighting(lighting_for(scene, k)).expect("lights");
        let cmd = cmds[slot];
        unsafe {
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .expect("reset");
            d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
                .expect("begin");
        }
        // SAFETY: `cmd` is recording; this slot's previous frame completed
        // (its fence was waited for above); every frame is waited for before
        // the renderer is dropped and the command buffers are freed.
        unsafe { r.record(cmd, &FrameInputs { slot }) }.expect("record");
        // The caller reads the output back (GENERAL, written by the compute
        // shader). SAFETY: after the frame in the same command buffer; the
        // slot's read-back buffer holds the image and was last read before
        // the slot's fence was waited for.
        unsafe {
            deferlight::renderer::output::readback::record_readback(
                ctx,
                cmd,
                &[(r.output(), vk::ImageLayout::GENERAL)],
                &readback[slot],
            )
        };
        unsafe {
            d.end_command_buffer(cmd).expect("end");
            let c = [cmd];
            d.queue_submit(
                ctx.queue,
                &[vk::SubmitInfo::default().command_buffers(&c)],
                fences[slot],
            )
            .expect("submit");
        }
        pending[slot] = Some(k);
    }
    unsafe { d.wait_for_fences(&fences, true, u64::MAX) }.expect("wait all");
    for (slot, p) in pending.iter_mut().enumerate() {
        if let Some(frame) = p.take() {
            collect(slot, frame, &mut got);
        }
    }
    // Each frame against a fresh blocking render of the same lights and size.
    for (k, pixels) in got.iter().enumerate() {
        let mut s = scene.clone();
        s.resolution = size_for(k);
        s.lighting = lighting_for(scene, k);
        let mut fresh = Renderer::new(ctx, &s).expect("renderer");
        let want = fresh
            .render(RenderOptions::default())
            .expect("frame")
            .pixels;
        assert!(pixels == &want, "frame {k} differs from a blocking render");
    }
    // The same renderer still renders blocking frames after recorded ones.
    r.render(RenderOptions::default())
        .expect("blocking frame after recorded ones");
    // Slots go round-robin: after 5 frames the next is slot 1, so slot 0 is
    // refused (before anything is recorded).
    // SAFETY: the refused call records nothing (and every frame completed).
    assert!(unsafe { r.record(cmds[0], &FrameInputs { slot: 0 }) }.is_err());
    drop(r);
    unsafe {
        for f in fences {
            d.destroy_fence(f, None);
        }
        d.destroy_command_pool(pool, None);
    }
    for b in readback {
        // SAFETY: every frame that copied into them was waited for.
        unsafe { b.destroy(ctx) };
    }
}

#[test]
fn two_frames_in_flight_with_changing_lights_and_a_resize() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let small = LoadOverrides {
        width: Some(96),
        height: Some(64),
        ..Default::default()
    };
    let scenes = [
        scene::load_with(&root.join("assets/tests/spot.json"), &small).expect("scene"),
        scene::load_with(&root.join("assets/tests/many_lights.json"), &small).expect("scene"),
    ];
    common::with_gpu("frames_in_flight", |ctx| {
        for s in &scenes {
            run(ctx, s);
        }
    });
}
