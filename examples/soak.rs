//! A soak run of the engine path: `Renderer::record` into the caller's
//! command buffers with two frames in flight, the lights edited every few
//! frames and the targets resized between two sizes every few frames, for
//! many frames. It samples the live Vulkan objects of each kind the crate
//! creates (`deferlight::vk::live::live_by_kind`: buffers and images,
//! pipelines, descriptor pools and sets, samplers, buffer views), the
//! allocator's live allocations and bytes (`Context::memory_usage`), the
//! live bytes of the Rust heap (a counting global allocator: the crate's,
//! ash's and gpu-allocator's host memory), the process's anonymous
//! executable mappings (a JIT driver's shader code: lavapipe's) and its
//! resident memory at frames with the same history (same size, same retired
//! resources waiting), and reports the growth between the first sample after
//! warm-up and the last.
//!
//! Resident memory also holds the Vulkan driver's own allocations. It once
//! grew 395 KiB a frame in tiled mode, where lavapipe (Mesa 22.3) compiled
//! and kept a new copy of the lighting shader at every dispatch
//! (docs/lavapipe.md); that shows in the executable mappings too.
//!
//! `cargo run --release --example soak -- [FRAMES] [MODE|SCENE]` (default
//! 2000 frames of each mode: `gl` (`assets/tests/spot.json`), `brute` and
//! `tiled` (`assets/tests/many_lights.json` with each culling), each with
//! the specialized pipeline and with the general one (`gl-general`, …), at
//! 64×48 and 80×56; validation as `DEFERLIGHT_VALIDATION` says).
//! `tests/soak.rs` runs shorter ones.
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use ash::vk;
use deferlight::lighting::{Culling, LightingParams};
use deferlight::renderer::RendererConfig;
use deferlight::renderer::{FrameInputs, PipelineKind, Renderer};
use deferlight::scene::{self, LoadOverrides, Scene};
use deferlight::vk::live::{live_by_kind, LiveObjects};
use deferlight::vk::Context;

/// The system allocator, counting the bytes live on the Rust heap.
struct Counting;

static HEAP_BYTES: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; the counter has no effect on
// the memory handed out.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's layout, as GlobalAlloc requires.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            HEAP_BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) };
        HEAP_BYTES.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Frames in flight.
pub const FRAMES_IN_FLIGHT: usize = 2;
/// The lights change every this many frames.
pub const EDIT_EVERY: usize = 3;
/// The targets switch size every this many frames.
pub const RESIZE_EVERY: usize = 5;
/// Samples are taken every this many frames (a whole number of edit, resize
/// and slot cycles, so the sampled frames have the same history).
pub const SAMPLE_EVERY: usize = 2 * EDIT_EVERY * RESIZE_EVERY;
/// The two sizes.
pub const SIZES: [[u32; 2]; 2] = [[64, 48], [80, 56]];

/// What is alive at one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sample {
    /// Frame index the sample was taken before.
    pub frame: usize,
    /// Live Vulkan objects of each kind.
    pub live: LiveObjects,
    /// Live allocator sub-allocations.
    pub allocations: usize,
    /// Bytes they hold.
    pub allocated_bytes: u64,
    /// Device memory blocks the allocator keeps.
    pub blocks: usize,
    /// Live bytes on the Rust heap.
    pub heap_bytes: usize,
    /// Anonymous executable mappings of the process (`/proc/self/maps`).
    pub jit_mappings: usize,
    /// Resident set size of the process, bytes (`/proc/self/statm`).
    pub rss_bytes: u64,
}

impl Sample {
    /// What `later` holds beyond `self` other than resident memory, named
    /// (empty: nothing grew).
    pub fn growth(&self, later: &Sample) -> Vec<String> {
        let mut out = Vec::new();
        let mut check = |what: &str, a: i64, b: i64| {
            if a != b {
                out.push(format!("{what}: {a} -> {b}"));
            }
        };
        let (x, y) = (&self.live, &later.live);
        check(
            "buffers and images",
            x.buffers_and_images,
            y.buffers_and_images,
        );
        check("pipelines", x.pipelines, y.pipelines);
        check("descriptor pools", x.descriptor_pools, y.descriptor_pools);
        check("descriptor sets", x.descriptor_sets, y.descriptor_sets);
        check("samplers", x.samplers, y.samplers);
        check("buffer views", x.buffer_views, y.buffer_views);
        check(
            "allocations",
            self.allocations as i64,
            later.allocations as i64,
        );
        check(
            "device bytes",
            self.allocated_bytes as i64,
            later.allocated_bytes as i64,
        );
        check("memory blocks", self.blocks as i64, later.blocks as i64);
        check(
            "heap bytes",
            self.heap_bytes as i64,
            later.heap_bytes as i64,
        );
        check(
            "executable mappings",
            self.jit_mappings as i64,
            later.jit_mappings as i64,
        );
        out
    }
}

/// The first sample after warm-up and the last.
#[derive(Clone, Copy, Debug)]
pub struct SoakReport {
    /// Frames recorded.
    pub frames: usize,
    /// After warm-up.
    pub first: Sample,
    /// At the end.
    pub last: Sample,
}

/// The modes a soak covers: each light mode with the specialized pipeline
/// and with the general one (`-general`).
pub const MODES: [&str; 6] = [
    "gl",
    "brute",
    "tiled",
    "gl-general",
    "brute-general",
    "tiled-general",
];

/// The pipeline of `mode` ([`MODES`]).
pub fn mode_kind(mode: &str) -> PipelineKind {
    if mode.ends_with("-general") {
        PipelineKind::General
    } else {
        PipelineKind::Specialized
    }
}

/// The scene of `mode` ([`MODES`]), at the first size.
pub fn mode_scene(root: &Path, mode: &str) -> Scene {
    let mode = mode.trim_end_matches("-general");
    let small = LoadOverrides {
        width: Some(SIZES[0][0]),
        height: Some(SIZES[0][1]),
        ..Default::default()
    };
    let file = if mode == "gl" {
        "spot.json"
    } else {
        "many_lights.json"
    };
    let mut scene = scene::load_with(&root.join("assets/tests").join(file), &small).expect("scene");
    if mode == "brute" {
        scene
            .many_lights
            .as_mut()
            .expect("many-light scene")
            .culling = Culling::Brute;
    }
    scene
}

/// The process's anonymous executable mappings: code a JIT driver made.
fn jit_mappings() -> usize {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap_or_default();
    maps.lines()
        .filter(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.len() == 5 && f[1].contains('x')
        })
        .count()
}

fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

fn sample(ctx: &Context, frame: usize) -> Sample {
    let m = ctx.memory_usage();
    Sample {
        frame,
        live: live_by_kind(),
        allocations: m.allocations,
        allocated_bytes: m.allocated_bytes,
        blocks: m.blocks,
        heap_bytes: HEAP_BYTES.load(Ordering::Relaxed),
        jit_mappings: jit_mappings(),
        rss_bytes: rss_bytes(),
    }
}

/// Frame k's lighting: light 0's diffuse scaled (the same light kinds, so
/// a specialized renderer accepts it).
fn lighting_for(scene: &Scene, k: usize) -> LightingParams {
    let mut l = scene.lighting.clone();
    let s = 0.5 + 0.1 * (k / EDIT_EVERY % 5) as f32;
    for c in 0..3 {
        l.lights[0].diffuse[c] *= s;
    }
    l
}

/// The caller's side of the engine path: a command pool, one command buffer
/// and one fence per frame in flight.
struct Caller {
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: Vec<vk::Fence>,
}

impl Caller {
    fn new(ctx: &Context) -> Caller {
        let d = &ctx.device;
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create infos; destroyed in `destroy`.
        unsafe {
            let pool = d.create_command_pool(&info, None).expect("pool");
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(FRAMES_IN_FLIGHT as u32);
            let cmds = d.allocate_command_buffers(&alloc).expect("command buffers");
            let signaled = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            let fences = (0..FRAMES_IN_FLIGHT)
                .map(|_| d.create_fence(&signaled, None).expect("fence"))
                .collect();
            Caller { pool, cmds, fences }
        }
    }

    fn destroy(self, ctx: &Context) {
        // SAFETY: every frame completed (the caller waited for all fences).
        unsafe {
            for f in self.fences {
                ctx.device.destroy_fence(f, None);
            }
            ctx.device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records and submits frame `k` in slot `k mod FRAMES_IN_FLIGHT`.
fn frame(ctx: &Context, r: &mut Renderer, caller: &Caller, k: usize) {
    let d = &ctx.device;
    let (cmd, fence) = (
        caller.cmds[k % FRAMES_IN_FLIGHT],
        caller.fences[k % FRAMES_IN_FLIGHT],
    );
    // SAFETY: `cmd` is this slot's, whose previous frame completed (its fence
    // was waited for); the submission is waited for before anything it uses
    // is destroyed.
    unsafe {
        d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
            .expect("reset");
        d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            .expect("begin");
        let slot = k % FRAMES_IN_FLIGHT;
        r.record(cmd, &FrameInputs { slot }).expect("record");
        d.end_command_buffer(cmd).expect("end");
        let c = [cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&c);
        d.queue_submit(ctx.queue, &[submit], fence).expect("submit");
    }
}

/// Runs `frames` frames of `scene` with the `kind` pipeline (at least two
/// sample periods after a warm-up of one) and reports what was alive after
/// warm-up and at the end.
pub fn soak(ctx: &Context, scene: &Scene, kind: PipelineKind, frames: usize) -> SoakReport {
    let frames = frames.max(3 * SAMPLE_EVERY);
    let mut r = Renderer::with_config(
        ctx,
        scene,
        &RendererConfig {
            pipeline: kind,
            frames_in_flight: FRAMES_IN_FLIGHT,
            ..RendererConfig::default()
        },
    )
    .expect("renderer");
    let caller = Caller::new(ctx);
    let d = &ctx.device;
    let (mut first, mut last) = (None, None);
    for k in 0..frames {
        let fence = caller.fences[k % FRAMES_IN_FLIGHT];
        // SAFETY: waiting for this slot's previous frame only.
        unsafe { d.wait_for_fences(&[fence], true, u64::MAX) }.expect("wait");
        if k % SAMPLE_EVERY == 0 && k >= SAMPLE_EVERY {
            let s = sample(ctx, k);
            first.get_or_insert(s);
            last = Some(s);
        }
        // SAFETY: the fence was waited for above.
        unsafe { d.reset_fences(&[fence]) }.expect("reset");
        if k % RESIZE_EVERY == 0 {
            let [w, h] = SIZES[k / RESIZE_EVERY % 2];
            r.resize(w, h).expect("resize");
        }
        if k % EDIT_EVERY == 0 {
            r.set_lighting(lighting_for(scene, k)).expect("lights");
        }
        frame(ctx, &mut r, &caller, k);
    }
    // SAFETY: waiting only.
    unsafe { d.wait_for_fences(&caller.fences, true, u64::MAX) }.expect("wait all");
    drop(r);
    caller.destroy(ctx);
    SoakReport {
        frames,
        first: first.expect("sampled"),
        last: last.expect("sampled"),
    }
}

#[allow(dead_code)]
fn main() {
    // SAFETY: one thread, before Vulkan is loaded.
    unsafe { deferlight::vk::lavapipe::use_cache_for_width() };
    let mut args = std::env::args().skip(1);
    let frames: usize = args.next().map_or(2000, |a| a.parse().expect("FRAMES"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let runs: Vec<(String, Scene, PipelineKind)> = match args.next() {
        Some(m) if MODES.contains(&m.as_str()) => {
            vec![(m.clone(), mode_scene(root, &m), mode_kind(&m))]
        }
        Some(path) => vec![(
            path.clone(),
            scene::load(Path::new(&path)).expect("scene"),
            PipelineKind::Specialized,
        )],
        None => MODES
            .iter()
            .map(|m| (m.to_string(), mode_scene(root, m), mode_kind(m)))
            .collect(),
    };
    let options = deferlight::vk::ContextOptions::from_env();
    let ctx = Context::new(&options).expect("Vulkan context");
    let log = ctx.validation_log();
    let mut grew = false;
    for (name, scene, kind) in &runs {
        let report = soak(&ctx, scene, *kind, frames);
        let (a, b) = (report.first, report.last);
        println!("{name}: {} frames on {}", report.frames, ctx.device_name());
        println!("  after warm-up: {a:?}");
        println!("  at the end:    {b:?}");
        let growth = a.growth(&b);
        println!(
            "  growth: {}; resident memory {} KiB over {} frames",
            if growth.is_empty() {
                "none".to_string()
            } else {
                growth.join(", ")
            },
            (b.rss_bytes as i64 - a.rss_bytes as i64) / 1024,
            b.frame - a.frame
        );
        grew |= !growth.is_empty();
    }
    drop(ctx);
    let messages = log.messages();
    println!("validation messages: {}", messages.len());
    if grew || !messages.is_empty() {
        std::process::exit(1);
    }
}
