//! Deferred destruction, in one place: resources replaced while recorded
//! frames may still use them wait here, keyed on the number of frames
//! recorded when they were retired, and are destroyed (by value, once) when
//! those frames have completed. (Granite keeps per-frame destroyed-object
//! lists and kajiya a `defer_release` queue for the same job.)
use super::{Buffer, Context, Image};

/// A resource waiting for the frames that may use it.
pub enum Retired {
    /// A buffer.
    Buffer(Buffer),
    /// An image and its view.
    Image(Image),
}

impl From<Buffer> for Retired {
    fn from(b: Buffer) -> Self {
        Retired::Buffer(b)
    }
}

impl From<Image> for Retired {
    fn from(i: Image) -> Self {
        Retired::Image(i)
    }
}

impl Retired {
    /// # Safety
    /// No pending submission uses the resource.
    unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe {
            match self {
                Retired::Buffer(b) => b.destroy(ctx),
                Retired::Image(i) => i.destroy(ctx),
            }
        }
    }
}

/// Resources retired while frames were in flight, each with the count of
/// frames recorded before it was retired.
///
/// Dropping a queue that still holds resources would leak them (it has no
/// device to destroy them with): empty it with [`RetireQueue::free_all`]
/// first. A debug build panics on such a drop.
#[derive(Default)]
pub struct RetireQueue {
    pending: Vec<(u64, Retired)>,
}

impl Drop for RetireQueue {
    fn drop(&mut self) {
        debug_assert!(
            self.pending.is_empty() || std::thread::panicking(),
            "a RetireQueue dropped with {} resource(s) still queued: call free_all first",
            self.pending.len()
        );
    }
}

impl RetireQueue {
    /// An empty queue.
    pub fn new() -> Self {
        RetireQueue::default()
    }

    /// Queues `resource`, which frames `0..recorded` may still use.
    pub fn retire(&mut self, recorded: u64, resource: impl Into<Retired>) {
        self.pending.push((recorded, resource.into()));
    }

    /// Destroys what only frames `0..completed` could use.
    ///
    /// # Safety
    /// Frames `0..completed` (counted as the `recorded` values given to
    /// [`RetireQueue::retire`]) have completed on the GPU, and nothing else
    /// still uses the resources queued with those counts.
    pub unsafe fn free_completed(&mut self, ctx: &Context, completed: u64) {
        let (free, keep): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|(recorded, _)| *recorded <= completed);
        self.pending = keep;
        for (_, r) in free {
            // SAFETY: as this function's contract says.
            unsafe { r.destroy(ctx) };
        }
    }

    /// Destroys everything queued.
    ///
    /// # Safety
    /// Every frame that may use a queued resource has completed (the caller
    /// waited for the device or the queue).
    pub unsafe fn free_all(&mut self, ctx: &Context) {
        // SAFETY: every frame has completed, as this function's contract says.
        unsafe { self.free_completed(ctx, u64::MAX) };
    }

    /// Resources waiting.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// Whether nothing waits.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}
