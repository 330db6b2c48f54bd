//! Wall-clock accounting of a renderer's construction: time spent compiling
//! shaders, creating Vulkan pipelines and uploading geometry and textures,
//! reported as [`SetupTimings`] (`Renderer::setup_timings`).
//!
//! No process state: the renderer makes a [`SetupClock`] for its
//! construction and hands it to the passes it builds, which wrap that work
//! in [`SetupClock::measure`]. A pass built on its own (an engine's
//! `ShadePass::new`) gets [`SetupClock::off`], which only runs the work. A
//! phase measured inside another measured phase is counted once, by the
//! outer one.
use std::cell::Cell;
use std::time::Instant;

use crate::error::Result;
use crate::vk::Context;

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

/// Accounts the work of one construction ([`SetupClock::new`]), or none
/// ([`SetupClock::off`]). Single-threaded by design (`Cell`s): a renderer is
/// built on one thread, and its passes get the clock by reference.
#[derive(Debug, Default)]
pub(crate) struct SetupClock {
    /// `None` when off.
    timings: Cell<Option<SetupTimings>>,
    /// A phase is being measured (inner measurements are not counted).
    running: Cell<bool>,
}

impl SetupClock {
    /// A clock that accounts what it measures.
    pub(crate) fn new() -> Self {
        SetupClock {
            timings: Cell::new(Some(SetupTimings::default())),
            running: Cell::new(false),
        }
    }

    /// A clock that only runs the work.
    pub(crate) fn off() -> Self {
        SetupClock::default()
    }

    /// Runs `work`, adding its wall time to `phase` unless the clock is off
    /// or another phase is being measured.
    pub(crate) fn measure<T>(&self, phase: Phase, work: impl FnOnce() -> T) -> T {
        if self.running.get() || self.timings.get().is_none() {
            return work();
        }
        self.running.set(true);
        let start = Instant::now();
        let out = work();
        let ms = start.elapsed().as_secs_f64() * 1e3;
        self.running.set(false);
        self.update(|t| match phase {
            Phase::ShaderCompile => t.shader_compile_ms += ms,
            Phase::PipelineCreation => t.pipeline_creation_ms += ms,
            Phase::Upload => t.upload_ms += ms,
        });
        out
    }

    /// The SPIR-V of `file` with `defines` from the context's shader cache,
    /// timed as shader compilation and counted by where it came from.
    pub(crate) fn spirv(
        &self,
        ctx: &Context,
        file: &str,
        defines: &[(String, String)],
    ) -> Result<Vec<u32>> {
        let (words, source) = self.measure(Phase::ShaderCompile, || {
            ctx.shader_cache().lookup(file, defines)
        })?;
        self.update(|t| match source {
            ShaderSource::Compiled => t.shaders_compiled += 1,
            ShaderSource::Memory => t.shaders_from_memory += 1,
            ShaderSource::Disk => t.shaders_from_disk += 1,
        });
        Ok(words)
    }

    /// What the clock accounted, with `total_ms` as the whole
    /// construction's time (zeros when off).
    pub(crate) fn finish(self, total_ms: f64) -> SetupTimings {
        SetupTimings {
            total_ms,
            ..self.timings.get().unwrap_or_default()
        }
    }

    fn update(&self, f: impl FnOnce(&mut SetupTimings)) {
        if let Some(mut t) = self.timings.get() {
            f(&mut t);
            self.timings.set(Some(t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_counted_when_on_and_once_when_nested() {
        let off = SetupClock::off();
        off.measure(Phase::Upload, || {
            std::thread::sleep(std::time::Duration::from_millis(2))
        });
        assert_eq!(
            off.finish(1.0),
            SetupTimings {
                total_ms: 1.0,
                ..Default::default()
            }
        );
        let clock = SetupClock::new();
        let start = Instant::now();
        clock.measure(Phase::Upload, || {
            clock.measure(Phase::Upload, || {
                std::thread::sleep(std::time::Duration::from_millis(5))
            })
        });
        clock.measure(Phase::ShaderCompile, || {
            clock.measure(Phase::PipelineCreation, || ())
        });
        clock.update(|t| t.shaders_from_disk += 1);
        let t = clock.finish(start.elapsed().as_secs_f64() * 1e3);
        assert!(
            t.upload_ms >= 5.0 && t.upload_ms <= t.total_ms,
            "counted once: {t:?}"
        );
        assert_eq!(t.pipeline_creation_ms, 0.0, "inside another phase: {t:?}");
        assert_eq!(t.shaders_from_disk, 1);
        assert!(t.total_ms >= t.upload_ms + t.shader_compile_ms);
    }
}
