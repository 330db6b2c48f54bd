//! A thin ash layer: context creation (instance, validation messenger, device
//! choice), memory-backed buffers and images, descriptor and pipeline helpers,
//! the deferred-destruction queue, barriers, shader modules and timestamp
//! queries. It knows nothing of lighting.

mod context;
mod debug;
pub mod lavapipe;
pub mod live;
// Crate-internal: their preconditions (sets not in use, layouts alive) are
// kept by the passes that call them.
pub(crate) mod descriptors;
pub(crate) mod guard;
mod memory;
pub(crate) mod pipeline;
pub mod retire;
pub mod sync;
pub mod timing;

pub use context::{
    required_vulkan13_features, Context, ContextOptions, ExternalDevice, MemoryUsage, Validation,
    ENV_DEVICE, ENV_PIPELINE_CACHE, ENV_VALIDATION, REQUIRED_DEVICE_EXTENSIONS,
};
pub use debug::ValidationLog;
pub use memory::{aspect_of, full_range, live_objects, Buffer, Image};
pub use retire::{RetireQueue, Retired};

use ash::vk;

use crate::error::{Result, VkContext};

/// Creates a shader module from SPIR-V words.
pub fn shader_module(ctx: &Context, name: &str, words: &[u32]) -> Result<vk::ShaderModule> {
    let info = vk::ShaderModuleCreateInfo::default().code(words);
    // SAFETY: valid SPIR-V words produced by shaderc.
    let module =
        unsafe { ctx.device.create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
    ctx.set_name(module, name);
    Ok(module)
}
