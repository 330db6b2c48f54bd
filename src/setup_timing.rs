//! Wall-clock accounting of a renderer's construction: time spent compiling
//! shaders, creating Vulkan pipelines and uploading geometry and textures,
//! gathered by [`collect`] around the construction and reported as
//! [`SetupTimings`] (`Renderer::setup_timings`). The stages call [`measure`]
//! where they do that work; outside [`collect`] it only runs the work.
//!
//! Thread-local: only work on the thread that runs [`collect`] is counted
//! (a renderer is built on one thread). A phase measured inside another
//! measured phase is counted once, by the outer one.
use std::cell::RefCell;
use std::time::Instant;

/// Where a renderer's construction spent its time (wall clock, milliseconds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SetupTimings {
    /// Compiling GLSL to SPIR-V (shaderc), including cache look-ups: in
    /// memory, and on disk when [`crate::renderer::shaders::ShaderCache::set_disk_cache`]
    /// turned the disk cache on.
    pub shader_compile_ms: f64,
    /// Shaders compiled by shaderc.
    pub shaders_compiled: u32,
    /// Shaders found in the process's memory cache.
    pub shaders_from_memory: u32,
    /// Shaders read from the disk cache.
    pub shaders_from_disk: u32,
    /// Creating shader modules and Vulkan pipelines (through the context's
    /// pipeline cache). lavapipe compiles the shaders to machine code at the
    /// first dispatch instead, so that cost shows in the first frame's pass
    /// times, not here.
    pub pipeline_creation_ms: f64,
    /// Uploading geometry, materials and textures: building the vertex
    /// arrays, staging buffers, the copies and their waits.
    pub upload_ms: f64,
    /// The whole construction (the phases above plus targets, descriptor
    /// sets, layouts, timestamp pools).
    pub total_ms: f64,
}

/// The phases [`measure`] accounts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Phase {
    ShaderCompile,
    PipelineCreation,
    Upload,
}

/// Where a shader's SPIR-V came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ShaderSource {
    Compiled,
    Memory,
    Disk,
}

#[derive(Default)]
struct State {
    /// Some while [`collect`] runs.
    timings: Option<SetupTimings>,
    /// The phase being measured, if any (inner measurements are not counted).
    running: Option<Phase>,
}

thread_local! {
    static STATE: RefCell<State> = RefCell::default();
}

/// Runs `work`, adding its wall time to `phase` when [`collect`] is running
/// on this thread and no other phase is being measured.
pub(crate) fn measure<T>(phase: Phase, work: impl FnOnce() -> T) -> T {
    let outer = STATE.with(|s| {
        let mut s = s.borrow_mut();
        if s.timings.is_some() && s.running.is_none() {
            s.running = Some(phase);
            true
        } else {
            false
        }
    });
    if !outer {
        return work();
    }
    let start = Instant::now();
    let out = work();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    STATE.with(|s| {
        let mut s = s.borrow_mut();
        s.running = None;
        if let Some(t) = s.timings.as_mut() {
            match phase {
                Phase::ShaderCompile => t.shader_compile_ms += ms,
                Phase::PipelineCreation => t.pipeline_creation_ms += ms,
                Phase::Upload => t.upload_ms += ms,
            }
        }
    });
    out
}

/// Counts one shader obtained from `source` when [`collect`] is running.
pub(crate) fn count_shader(source: ShaderSource) {
    STATE.with(|s| {
        if let Some(t) = s.borrow_mut().timings.as_mut() {
            match source {
                ShaderSource::Compiled => t.shaders_compiled += 1,
                ShaderSource::Memory => t.shaders_from_memory += 1,
                ShaderSource::Disk => t.shaders_from_disk += 1,
            }
        }
    });
}

/// Runs `work` and returns what [`measure`] and [`count_shader`] accounted
/// during it, with its total wall time. Not reentrant: a nested `collect`
/// returns zeros except its total, and the outer one keeps counting.
pub(crate) fn collect<T>(work: impl FnOnce() -> T) -> (T, SetupTimings) {
    let started = STATE.with(|s| {
        let mut s = s.borrow_mut();
        if s.timings.is_none() {
            s.timings = Some(SetupTimings::default());
            true
        } else {
            false
        }
    });
    let start = Instant::now();
    let out = work();
    let total_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut timings = if started {
        STATE
            .with(|s| s.borrow_mut().timings.take())
            .unwrap_or_default()
    } else {
        SetupTimings::default()
    };
    timings.total_ms = total_ms;
    (out, timings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_counted_inside_collect_only_and_once_when_nested() {
        measure(Phase::Upload, || {
            std::thread::sleep(std::time::Duration::from_millis(2))
        });
        let ((), t) = collect(|| {
            measure(Phase::Upload, || {
                measure(Phase::Upload, || {
                    std::thread::sleep(std::time::Duration::from_millis(5))
                })
            });
            measure(Phase::ShaderCompile, || count_shader(ShaderSource::Disk));
            count_shader(ShaderSource::Compiled);
        });
        assert!(
            t.upload_ms >= 5.0 && t.upload_ms < t.total_ms + 1e-9,
            "{t:?}"
        );
        assert_eq!(t.pipeline_creation_ms, 0.0);
        assert_eq!(
            (
                t.shaders_compiled,
                t.shaders_from_disk,
                t.shaders_from_memory
            ),
            (1, 1, 0)
        );
        assert!(t.total_ms >= t.upload_ms + t.shader_compile_ms);
        // Nothing leaks into the next collection.
        let ((), u) = collect(|| ());
        assert_eq!((u.upload_ms, u.shaders_compiled), (0.0, 0));
    }
}
