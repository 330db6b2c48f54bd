//! GPU timestamps around passes: a query pool with two queries per pass.
use ash::vk;

use super::Context;
use crate::error::{Result, VkContext};

/// Timestamp queries for a fixed number of passes.
pub struct Timestamps {
    pool: vk::QueryPool,
    passes: u32,
    period_ns: f64,
}

impl Timestamps {
    /// A pool for `passes` passes, or `None` when the queue has no timestamps.
    pub fn new(ctx: &Context, passes: u32) -> Result<Option<Self>> {
        if ctx.timestamp_valid_bits == 0 || ctx.properties.limits.timestamp_period <= 0.0 {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(passes * 2);
        // SAFETY: valid device and create info.
        let pool = unsafe { ctx.device.create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        ctx.set_name(pool, "timestamps");
        Ok(Some(Timestamps {
            pool,
            passes,
            period_ns: ctx.properties.limits.timestamp_period as f64,
        }))
    }

    /// Resets all queries; record before the first pass.
    ///
    /// # Safety
    /// `cmd` is a command buffer of `ctx`'s device (this pool's) in the
    /// recording state, outside a render pass, and no pending submission
    /// uses the pool.
    pub unsafe fn reset(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        // SAFETY: as this function's contract says.
        unsafe {
            ctx.device
                .cmd_reset_query_pool(cmd, self.pool, 0, self.passes * 2)
        };
    }

    /// Writes the start (`end == false`) or end timestamp of pass `pass`. Both
    /// wait for all earlier commands, so a pass's start is not written while
    /// the previous pass still runs. Panics when `pass` is not one of the
    /// pool's passes.
    ///
    /// # Safety
    /// `cmd` is a command buffer of `ctx`'s device (this pool's) in the
    /// recording state, and [`Timestamps::reset`] was recorded before in the
    /// same submission.
    pub unsafe fn write(&self, ctx: &Context, cmd: vk::CommandBuffer, pass: u32, end: bool) {
        assert!(
            pass < self.passes,
            "timestamp pass {pass} of a pool for {} passes",
            self.passes
        );
        let stage = vk::PipelineStageFlags2::ALL_COMMANDS;
        // SAFETY: as this function's contract says; the index is within the
        // pool (checked above).
        unsafe {
            ctx.device
                .cmd_write_timestamp2(cmd, stage, self.pool, pass * 2 + end as u32)
        };
    }

    /// Milliseconds of each pass, after the submission completed.
    pub fn read_ms(&self, ctx: &Context) -> Result<Vec<f64>> {
        let mut data = vec![0u64; (self.passes * 2) as usize];
        // SAFETY: the queries were written by a completed submission; WAIT
        // guarantees availability.
        unsafe {
            ctx.device.get_query_pool_results(
                self.pool,
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        Ok(data
            .chunks(2)
            .map(|p| p[1].saturating_sub(p[0]) as f64 * self.period_ns / 1e6)
            .collect())
    }

    /// Start and end of each pass in milliseconds after the first pass's
    /// start, after the submission completed (for traces).
    pub fn read_spans(&self, ctx: &Context) -> Result<Vec<(f64, f64)>> {
        let mut data = vec![0u64; (self.passes * 2) as usize];
        // SAFETY: as in `read_ms`.
        unsafe {
            ctx.device.get_query_pool_results(
                self.pool,
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        let origin = data[0];
        let ms = |t: u64| t.saturating_sub(origin) as f64 * self.period_ns / 1e6;
        Ok(data.chunks(2).map(|p| (ms(p[0]), ms(p[1]))).collect())
    }

    /// Destroys the pool.
    ///
    /// # Safety
    /// No pending submission uses it (every frame recorded with it has
    /// completed), and it belongs to `ctx`'s device.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_query_pool(self.pool, None) };
    }
}
