//! Counts of the Vulkan objects the crate has created and not destroyed, by
//! kind, process-wide: the leak check of long runs (`examples/soak.rs`). A
//! per-frame pipeline, descriptor pool or view shows as growth here even when
//! everything is destroyed at the end, which the validation layer's report
//! at device destruction cannot show.
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::Mutex;

use ash::vk;
use ash::vk::Handle;

/// Live objects of each kind counted here.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LiveObjects {
    /// Buffers, images and image views of [`super::Buffer`] and
    /// [`super::Image`] ([`super::live_objects`]).
    pub buffers_and_images: i64,
    /// Compute and graphics pipelines.
    pub pipelines: i64,
    /// Descriptor pools.
    pub descriptor_pools: i64,
    /// Descriptor sets allocated from live pools.
    pub descriptor_sets: i64,
    /// Samplers.
    pub samplers: i64,
    /// Buffer views (texel buffers).
    pub buffer_views: i64,
}

static PIPELINES: AtomicI64 = AtomicI64::new(0);
static POOLS: AtomicI64 = AtomicI64::new(0);
static SETS: AtomicI64 = AtomicI64::new(0);
static SAMPLERS: AtomicI64 = AtomicI64::new(0);
static BUFFER_VIEWS: AtomicI64 = AtomicI64::new(0);

/// Sets allocated from each live pool (they go with it): a handful of
/// pools, so a list.
static SETS_BY_POOL: Mutex<Vec<(u64, i64)>> = Mutex::new(Vec::new());

fn sets_by_pool() -> std::sync::MutexGuard<'static, Vec<(u64, i64)>> {
    SETS_BY_POOL.lock().unwrap_or_else(|e| e.into_inner())
}

/// What is alive now.
pub fn live_by_kind() -> LiveObjects {
    let get = |c: &AtomicI64| c.load(Ordering::Relaxed);
    LiveObjects {
        buffers_and_images: super::live_objects(),
        pipelines: get(&PIPELINES),
        descriptor_pools: get(&POOLS),
        descriptor_sets: get(&SETS),
        samplers: get(&SAMPLERS),
        buffer_views: get(&BUFFER_VIEWS),
    }
}

/// One object of a kind counted here.
pub(crate) trait Counted: Handle + Copy {
    fn counter() -> &'static AtomicI64;
}

impl Counted for vk::Pipeline {
    fn counter() -> &'static AtomicI64 {
        &PIPELINES
    }
}

impl Counted for vk::Sampler {
    fn counter() -> &'static AtomicI64 {
        &SAMPLERS
    }
}

impl Counted for vk::BufferView {
    fn counter() -> &'static AtomicI64 {
        &BUFFER_VIEWS
    }
}

/// `handle` was created.
pub(crate) fn created<T: Counted>(_handle: T) {
    T::counter().fetch_add(1, Ordering::Relaxed);
}

/// `handle` is being destroyed (a null handle, which Vulkan ignores, counts
/// nothing).
pub(crate) fn destroyed<T: Counted>(handle: T) {
    if handle.as_raw() != 0 {
        T::counter().fetch_sub(1, Ordering::Relaxed);
    }
}

/// `pool` was created.
pub(crate) fn pool_created(pool: vk::DescriptorPool) {
    POOLS.fetch_add(1, Ordering::Relaxed);
    sets_by_pool().push((pool.as_raw(), 0));
}

/// `n` sets were allocated from `pool`.
pub(crate) fn sets_allocated(pool: vk::DescriptorPool, n: usize) {
    SETS.fetch_add(n as i64, Ordering::Relaxed);
    let mut pools = sets_by_pool();
    match pools.iter_mut().find(|(p, _)| *p == pool.as_raw()) {
        Some((_, sets)) => *sets += n as i64,
        None => pools.push((pool.as_raw(), n as i64)),
    }
}

/// `pool` is being destroyed, and its sets with it (null: nothing).
pub(crate) fn pool_destroyed(pool: vk::DescriptorPool) {
    if pool.as_raw() == 0 {
        return;
    }
    POOLS.fetch_sub(1, Ordering::Relaxed);
    let mut pools = sets_by_pool();
    let sets = match pools.iter().position(|(p, _)| *p == pool.as_raw()) {
        Some(i) => pools.swap_remove(i).1,
        None => 0,
    };
    SETS.fetch_sub(sets, Ordering::Relaxed);
}
