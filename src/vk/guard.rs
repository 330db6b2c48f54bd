//! Scope guards for what is being built: a value (a raw handle, an
//! allocation, a buffer, a pass under construction) is destroyed when its
//! [`Guard`] goes out of scope, unless [`Guard::keep`] took it out first. A
//! constructor that fails half way returns with `?` and what it had built
//! goes, in reverse order of creation, with no destroy chain written by hand.
use std::ops::{Deref, DerefMut};

use ash::vk;
use gpu_allocator::vulkan::Allocation;

use super::Context;

/// What a [`Guard`] can destroy.
pub trait Destroy {
    /// Destroys `self` with `ctx`'s device.
    ///
    /// # Safety
    /// `self` belongs to `ctx`'s device and no pending submission uses it.
    unsafe fn destroy_with(self, ctx: &Context);
}

/// Owns a value until [`Guard::keep`], and destroys it if dropped before.
pub struct Guard<'c, T: Destroy> {
    ctx: &'c Context,
    value: Option<T>,
}

impl<'c, T: Destroy> Guard<'c, T> {
    /// Guards `value`, an object of `ctx`'s device.
    ///
    /// # Safety
    /// No submission that uses `value` is pending whenever the guard may be
    /// dropped without [`Guard::keep`] (on a construction path, where nothing
    /// was submitted with it yet, or after waiting for what was).
    pub unsafe fn new(ctx: &'c Context, value: T) -> Self {
        Guard {
            ctx,
            value: Some(value),
        }
    }

    /// Takes the value out: the guard destroys nothing.
    pub fn keep(mut self) -> T {
        self.value
            .take()
            .expect("a guard holds its value until kept")
    }
}

impl<T: Destroy> Deref for Guard<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.value
            .as_ref()
            .expect("a guard holds its value until kept")
    }
}

impl<T: Destroy> DerefMut for Guard<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.value
            .as_mut()
            .expect("a guard holds its value until kept")
    }
}

impl<T: Destroy> Drop for Guard<'_, T> {
    fn drop(&mut self) {
        if let Some(value) = self.value.take() {
            // SAFETY: as `Guard::new`'s contract says.
            unsafe { value.destroy_with(self.ctx) };
        }
    }
}

impl<T: Destroy> Destroy for Option<T> {
    unsafe fn destroy_with(self, ctx: &Context) {
        if let Some(value) = self {
            // SAFETY: as this function's contract says.
            unsafe { value.destroy_with(ctx) };
        }
    }
}

impl<T: Destroy> Destroy for Vec<T> {
    unsafe fn destroy_with(self, ctx: &Context) {
        for value in self {
            // SAFETY: as this function's contract says.
            unsafe { value.destroy_with(ctx) };
        }
    }
}

impl Destroy for vk::ShaderModule {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says (a null module is a no-op).
        unsafe { ctx.device.destroy_shader_module(self, None) };
    }
}

impl Destroy for vk::Buffer {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_buffer(self, None) };
    }
}

impl Destroy for vk::Image {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_image(self, None) };
    }
}

impl Destroy for vk::Pipeline {
    unsafe fn destroy_with(self, ctx: &Context) {
        super::live::destroyed(self);
        // SAFETY: as this function's contract says.
        unsafe { ctx.device.destroy_pipeline(self, None) };
    }
}

impl Destroy for Allocation {
    unsafe fn destroy_with(self, ctx: &Context) {
        super::memory::free(ctx, self);
    }
}

impl Destroy for super::Buffer {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for super::Image {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}

impl Destroy for super::timing::Timestamps {
    unsafe fn destroy_with(self, ctx: &Context) {
        // SAFETY: as this function's contract says.
        unsafe { self.destroy(ctx) };
    }
}
