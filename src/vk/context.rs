//! The Vulkan context: instance (+ validation messenger), the chosen physical
//! device, a device with one graphics+compute queue, the memory allocator and a
//! command pool for one-shot submissions. Headless: no surface, no swapchain.
use std::ffi::{c_char, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::debug::{messenger_info, ValidationLog};
use crate::error::{Error, Result, VkContext};
use crate::renderer::shaders::ShaderCache;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Environment variable: pick the device whose name contains this substring.
pub const ENV_DEVICE: &str = "DEFERLIGHT_DEVICE";
/// Environment variable: `1` enables the Khronos validation layer when installed.
pub const ENV_VALIDATION: &str = "DEFERLIGHT_VALIDATION";
/// Environment variable: a file for the Vulkan pipeline cache, read at start
/// (when it exists; the driver ignores data from another device) and written
/// when the context ends.
pub const ENV_PIPELINE_CACHE: &str = "DEFERLIGHT_PIPELINE_CACHE";

/// Whether to load the validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// Never.
    Off,
    /// When it is installed (silently without it).
    IfInstalled,
    /// Always; creating the context fails when the layer is missing.
    Required,
}

/// How to create a [`Context`].
#[derive(Clone, Debug)]
pub struct ContextOptions {
    /// Validation layer policy.
    pub validation: Validation,
    /// Pick the first device whose name contains this (case-insensitive).
    pub device_name: Option<String>,
}

impl ContextOptions {
    /// Options from the environment: [`ENV_VALIDATION`]` = 1` turns validation
    /// on (when installed), [`ENV_DEVICE`] selects a device.
    pub fn from_env() -> Self {
        let validation = match std::env::var(ENV_VALIDATION).as_deref() {
            Ok("1") | Ok("true") | Ok("on") => Validation::IfInstalled,
            _ => Validation::Off,
        };
        let device_name = std::env::var(ENV_DEVICE).ok().filter(|s| !s.is_empty());
        ContextOptions {
            validation,
            device_name,
        }
    }
}

/// What the memory allocator holds ([`Context::memory_usage`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryUsage {
    /// Live sub-allocations.
    pub allocations: usize,
    /// Bytes they hold.
    pub allocated_bytes: u64,
    /// Device memory blocks the allocator holds (kept for reuse when empty).
    pub blocks: usize,
    /// Bytes of those blocks.
    pub capacity_bytes: u64,
}

/// A headless Vulkan 1.3 device and what every pass needs from it.
pub struct Context {
    /// The loader entry points.
    pub entry: ash::Entry,
    /// The instance.
    pub instance: ash::Instance,
    /// The physical device in use.
    pub physical_device: vk::PhysicalDevice,
    /// The logical device.
    pub device: ash::Device,
    /// The graphics + compute queue.
    pub queue: vk::Queue,
    /// Its family index.
    pub queue_family: u32,
    /// Device properties (limits, name, timestamp period).
    pub properties: vk::PhysicalDeviceProperties,
    /// Valid bits of timestamps on the queue family (0: no timestamps).
    pub timestamp_valid_bits: u32,
    pub(crate) allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    pub(crate) command_pool: vk::CommandPool,
    /// The pipeline cache every pipeline of this context is created with.
    pub pipeline_cache: vk::PipelineCache,
    cache_file: Option<std::path::PathBuf>,
    debug_utils: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    debug_device: Option<ash::ext::debug_utils::Device>,
    log: Box<ValidationLog>,
    validation_on: bool,
    /// False for [`Context::from_external`]: the device and instance are the
    /// caller's, and are not destroyed here.
    owns_device: bool,
    /// One command pool and queue without a lock: submissions must come from
    /// one thread at a time, so the context is `Send` but not `Sync`.
    _not_sync: std::marker::PhantomData<std::cell::Cell<()>>,
    /// The SPIR-V cache the renderers and passes on this context compile
    /// through.
    shaders: Arc<ShaderCache>,
    /// Built by [`Context::for_statistics`]: pipelines capture their
    /// statistics.
    statistics: bool,
}

impl Context {
    /// Creates a headless context: a real GPU when there is one, else a CPU
    /// implementation such as lavapipe; `options.device_name` overrides. A
    /// compile-only device (no device memory: RADV's null device) is never
    /// chosen; naming one is an error that points to
    /// [`Context::for_statistics`].
    pub fn new(options: &ContextOptions) -> Result<Self> {
        Context::create(options, Purpose::Render)
    }

    /// A context for pipeline statistics only
    /// ([`crate::renderer::stats`]): on the first device (a GPU before a CPU
    /// device; `options.device_name` picks) that reports them through
    /// `VK_KHR_pipeline_executable_properties`, compile-only devices
    /// included (RADV's null device under `RADV_FORCE_FAMILY`, read when the
    /// instance is created). Every pipeline built on it captures its
    /// statistics and internal representations. Build pipelines on it, never
    /// buffers or images: a compile-only device has no memory.
    pub fn for_statistics(options: &ContextOptions) -> Result<Self> {
        Context::create(options, Purpose::Statistics)
    }

    fn create(options: &ContextOptions, purpose: Purpose) -> Result<Self> {
        // SAFETY: loading the system Vulkan loader; its entry points are only
        // used while `entry` lives (it is stored in the context).
        let entry = unsafe { ash::Entry::load() }.map_err(|e| {
            Error::NoDevice(format!("cannot load the Vulkan loader (libvulkan): {e}"))
        })?;
        let log = Box::new(ValidationLog::default());
        let validation_on = match options.validation {
            Validation::Off => false,
            v => {
                let found = layer_installed(&entry)?;
                if !found && v == Validation::Required {
                    return Err(Error::MissingFeature(
                        "the Khronos validation layer VK_LAYER_KHRONOS_validation \
                         (install vulkan-validationlayers)"
                            .into(),
                    ));
                }
                found
            }
        };
        let instance = create_instance(&entry, validation_on, &log)?;
        let debug_utils = if validation_on {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: valid instance; the create info's user data (`log`) is boxed
            // and outlives the messenger (destroyed in Drop before `log`).
            let messenger =
                unsafe { loader.create_debug_utils_messenger(&messenger_info(&log), None) };
            match messenger {
                Ok(m) => Some((loader, m)),
                Err(result) => {
                    // SAFETY: nothing else was created from this instance yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(Error::Vulkan {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result,
                    });
                }
            }
        } else {
            None
        };
        let mut partial = Partial {
            instance: Some(instance.clone()),
            debug: debug_utils.clone(),
        };
        let (physical_device, queue_family, properties, timestamp_valid_bits) =
            pick_device(&instance, options.device_name.as_deref(), purpose)?;
        if device_name_of(&properties).contains("llvmpipe") {
            if let Some(width) = super::lavapipe::shared_cache_width() {
                return Err(Error::NoDevice(super::lavapipe::shared_cache_error(&width)));
            }
        }
        let device = create_device(&instance, physical_device, queue_family, purpose)?;
        // SAFETY: the family was created with one queue.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let objects = match DeviceObjects::new(&instance, &device, physical_device, queue_family) {
            Ok(o) => o,
            Err(e) => {
                // SAFETY: the device has no child objects left.
                unsafe { device.destroy_device(None) };
                return Err(e);
            }
        };
        let debug_device =
            validation_on.then(|| ash::ext::debug_utils::Device::new(&instance, &device));
        partial.instance = None;
        partial.debug = None;
        Ok(Context {
            entry,
            instance,
            physical_device,
            device,
            queue,
            queue_family,
            properties,
            timestamp_valid_bits,
            allocator: ManuallyDrop::new(objects.allocator),
            command_pool: objects.command_pool,
            pipeline_cache: objects.pipeline_cache,
            cache_file: objects.cache_file,
            debug_utils,
            debug_device,
            log,
            validation_on,
            owns_device: true,
            _not_sync: std::marker::PhantomData,
            shaders: Arc::new(ShaderCache::new()),
            statistics: purpose == Purpose::Statistics,
        })
    }

    /// A context on a device the caller created and keeps (an engine's): it
    /// creates only its own command pool and pipeline cache, and its own
    /// allocator unless `external.allocator` shares the caller's, and never
    /// destroys the device or the instance. The crate installs no debug
    /// messenger on the caller's instance: validation messages go wherever
    /// the caller's own messenger sends them.
    ///
    /// Checked here: the physical device's API version (1.3), that the queue
    /// family exists and supports graphics and compute, and that the
    /// physical device supports [`required_vulkan13_features`].
    ///
    /// # Safety
    /// - `entry`, `instance`, `physical_device`, `device` and `queue` are
    ///   valid handles of one another: the device was created from this
    ///   physical device of this instance, and `queue` was obtained from
    ///   `device` in family `queue_family`.
    /// - The instance was created with API version 1.3 or later, and the
    ///   device with the features of [`required_vulkan13_features`] and the
    ///   extensions of [`REQUIRED_DEVICE_EXTENSIONS`] enabled (what is enabled
    ///   on a device cannot be queried).
    /// - A shared `allocator` was created for this instance, device and
    ///   physical device.
    /// - The device, instance and allocator outlive the context (drop the
    ///   context, and every renderer and pass built on it, first).
    /// - The queue is shared without a lock: submissions to it (the caller's
    ///   and the crate's blocking renders) come from one thread at a time.
    pub unsafe fn from_external(external: ExternalDevice) -> Result<Self> {
        let ExternalDevice {
            entry,
            instance,
            physical_device,
            device,
            queue,
            queue_family,
            allocator,
        } = external;
        // SAFETY: the caller's valid instance and physical device.
        let properties = unsafe { instance.get_physical_device_properties(physical_device) };
        if properties.api_version < vk::API_VERSION_1_3 {
            return Err(Error::MissingFeature("a Vulkan 1.3 device".into()));
        }
        // SAFETY: as above.
        let families =
            unsafe { instance.get_physical_device_queue_family_properties(physical_device) };
        let family = families.get(queue_family as usize).ok_or_else(|| {
            Error::invalid(
                "queue_family",
                format!(
                    "queue family {queue_family} does not exist ({} families)",
                    families.len()
                ),
            )
        })?;
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        if !family.queue_flags.contains(want) {
            return Err(Error::MissingFeature(format!(
                "graphics and compute on queue family {queue_family}"
            )));
        }
        check_vulkan13_features(&instance, physical_device)?;
        let timestamp_valid_bits = family.timestamp_valid_bits;
        let objects = DeviceObjects::with_allocator(
            &instance,
            &device,
            physical_device,
            queue_family,
            allocator,
        )?;
        Ok(Context {
            entry,
            instance,
            physical_device,
            device,
            queue,
            queue_family,
            properties,
            timestamp_valid_bits,
            allocator: ManuallyDrop::new(objects.allocator),
            command_pool: objects.command_pool,
            pipeline_cache: objects.pipeline_cache,
            cache_file: objects.cache_file,
            debug_utils: None,
            debug_device: None,
            log: Box::default(),
            validation_on: false,
            owns_device: false,
            _not_sync: std::marker::PhantomData,
            shaders: Arc::new(ShaderCache::new()),
            statistics: false,
        })
    }

    /// Whether pipelines built on this context capture their statistics
    /// ([`Context::for_statistics`]).
    pub fn captures_statistics(&self) -> bool {
        self.statistics
    }

    /// The flags every pipeline of the crate is created with on this
    /// context: the capture of statistics and internal representations on
    /// a [`Context::for_statistics`] context, none otherwise.
    pub(crate) fn pipeline_flags(&self) -> vk::PipelineCreateFlags {
        if self.statistics {
            vk::PipelineCreateFlags::CAPTURE_STATISTICS_KHR
                | vk::PipelineCreateFlags::CAPTURE_INTERNAL_REPRESENTATIONS_KHR
        } else {
            vk::PipelineCreateFlags::empty()
        }
    }

    /// The shader cache this context's renderers and passes compile through:
    /// its own, or the one [`Context::set_shader_cache`] gave it.
    pub fn shader_cache(&self) -> &ShaderCache {
        &self.shaders
    }

    /// Makes the renderers and passes built on this context from now on
    /// compile through `cache`, which other contexts may share (a variant
    /// compiled for one then serves them all; its disk cache setting and
    /// warnings are the shared cache's).
    pub fn set_shader_cache(&mut self, cache: Arc<ShaderCache>) {
        self.shaders = cache;
    }

    /// The device's subgroup size (lanes that run in lockstep: 8 on
    /// lavapipe with 256-bit vectors).
    pub fn subgroup_size(&self) -> u32 {
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
        // SAFETY: the physical device belongs to this instance.
        unsafe {
            self.instance
                .get_physical_device_properties2(self.physical_device, &mut props)
        };
        subgroup.subgroup_size
    }

    /// The device's name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub fn device_name(&self) -> String {
        device_name_of(&self.properties)
    }

    /// The memory allocator's live allocations and the bytes they hold
    /// (gpu-allocator's report), for leak checks.
    pub fn memory_usage(&self) -> MemoryUsage {
        let report = match self.allocator.lock() {
            Ok(a) => a.generate_report(),
            Err(poisoned) => poisoned.into_inner().generate_report(),
        };
        MemoryUsage {
            allocations: report.allocations.len(),
            allocated_bytes: report.total_allocated_bytes,
            blocks: report.blocks.len(),
            capacity_bytes: report.total_capacity_bytes,
        }
    }

    /// True when the validation layer is loaded.
    pub fn validation_enabled(&self) -> bool {
        self.validation_on
    }

    /// The validation messages recorded so far (shared handle: it stays valid
    /// after the context is dropped, and then includes teardown messages such as
    /// leaked objects).
    pub fn validation_log(&self) -> ValidationLog {
        (*self.log).clone()
    }

    /// Gives a Vulkan object a debug name (when validation is on), so that
    /// validation messages say which object they are about.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let Some(du) = &self.debug_device {
            if let Ok(name) = CString::new(name) {
                let info = vk::DebugUtilsObjectNameInfoEXT::default()
                    .object_handle(handle)
                    .object_name(&name);
                // SAFETY: the handle belongs to this device; naming cannot fail in a
                // way that matters (the result is ignored on purpose).
                let _ = unsafe { du.set_debug_utils_object_name(&info) };
            }
        }
    }

    /// Records commands with `record` into a fresh command buffer, submits it and
    /// waits for completion.
    pub fn submit_and_wait(
        &self,
        record: impl FnOnce(vk::CommandBuffer) -> Result<()>,
    ) -> Result<()> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device and is used from one thread
        // at a time (`Context` is not `Sync`).
        let cmd = unsafe { self.device.allocate_command_buffers(&alloc) }
            .vk("vkAllocateCommandBuffers")?[0];
        let result = self.record_submit_wait(cmd, record);
        // SAFETY: the submission has completed (or never started) when we get here.
        unsafe { self.device.free_command_buffers(self.command_pool, &[cmd]) };
        result
    }

    fn record_submit_wait(
        &self,
        cmd: vk::CommandBuffer,
        record: impl FnOnce(vk::CommandBuffer) -> Result<()>,
    ) -> Result<()> {
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: `cmd` is a fresh primary command buffer of this device.
        unsafe { self.device.begin_command_buffer(cmd, &begin) }.vk("vkBeginCommandBuffer")?;
        record(cmd)?;
        // SAFETY: recording began above.
        unsafe { self.device.end_command_buffer(cmd) }.vk("vkEndCommandBuffer")?;
        // SAFETY: plain fence creation.
        let fence = unsafe {
            self.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .vk("vkCreateFence")?;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = vk::SubmitInfo2::default().command_buffer_infos(&cmds);
        // SAFETY: the command buffer is fully recorded; the fence is unsignaled.
        let result = unsafe { self.device.queue_submit2(self.queue, &[submit], fence) }
            .vk("vkQueueSubmit2")
            // SAFETY: waiting on our own fence.
            .and_then(|_| {
                unsafe { self.device.wait_for_fences(&[fence], true, u64::MAX) }
                    .vk("vkWaitForFences")
            });
        // SAFETY: the fence is not in use any more (signaled, or the submit failed).
        unsafe { self.device.destroy_fence(fence, None) };
        result
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: teardown in reverse creation order after the device is idle;
        // every object created from this context has been destroyed by its owner
        // (owners borrow the context, so they are gone before it).
        unsafe {
            // A statistics context never submits (and RADV's null device
            // crashes on a wait).
            if !self.statistics {
                let _ = self.device.device_wait_idle();
            }
            // A statistics context's pipelines are no render's: it leaves
            // the render's pipeline cache file alone.
            if let Some(path) = self.cache_file.as_ref().filter(|_| !self.statistics) {
                if let Ok(data) = self.device.get_pipeline_cache_data(self.pipeline_cache) {
                    // Best effort: a cache that cannot be written only costs
                    // compile time. Whole or not at all: a torn cache file is
                    // never handed to a driver.
                    let _ = crate::renderer::output::write_atomically(path, |w| {
                        std::io::Write::write_all(w, &data)
                    });
                }
            }
            self.device
                .destroy_pipeline_cache(self.pipeline_cache, None);
            self.device.destroy_command_pool(self.command_pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            if !self.owns_device {
                // The caller's device and instance: theirs to destroy.
                return;
            }
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug_utils.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Destroys what was created if `Context::new` fails half way.
struct Partial {
    instance: Option<ash::Instance>,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl Drop for Partial {
    fn drop(&mut self) {
        // SAFETY: only reached on an error path, with no device-level objects alive.
        unsafe {
            if let Some((loader, m)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(m, None);
            }
            if let Some(i) = self.instance.take() {
                i.destroy_instance(None);
            }
        }
    }
}

fn layer_installed(entry: &ash::Entry) -> Result<bool> {
    // SAFETY: plain enumeration call.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }
        .vk("vkEnumerateInstanceLayerProperties")?;
    Ok(layers.iter().any(|l| {
        l.layer_name_as_c_str()
            .map(|n| n == VALIDATION_LAYER)
            .unwrap_or(false)
    }))
}

fn layer_has_extension(entry: &ash::Entry, name: &CStr) -> Result<bool> {
    // SAFETY: plain enumeration call on the validation layer.
    let exts = unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
        .vk("vkEnumerateInstanceExtensionProperties")?;
    Ok(exts.iter().any(|e| {
        e.extension_name_as_c_str()
            .map(|n| n == name)
            .unwrap_or(false)
    }))
}

fn create_instance(
    entry: &ash::Entry,
    validation: bool,
    log: &ValidationLog,
) -> Result<ash::Instance> {
    // SAFETY: plain query.
    let version = unsafe { entry.try_enumerate_instance_version() }
        .vk("vkEnumerateInstanceVersion")?
        .unwrap_or(vk::API_VERSION_1_0);
    if version < vk::API_VERSION_1_3 {
        return Err(Error::NoDevice(format!(
            "the Vulkan loader supports {}.{}, deferlight needs 1.3",
            vk::api_version_major(version),
            vk::api_version_minor(version)
        )));
    }
    let app = vk::ApplicationInfo::default()
        .application_name(c"deferlight")
        .engine_name(c"deferlight")
        .api_version(vk::API_VERSION_1_3);
    let layers: Vec<*const c_char> = if validation {
        vec![VALIDATION_LAYER.as_ptr()]
    } else {
        vec![]
    };
    let mut exts: Vec<*const c_char> = if validation {
        vec![ash::ext::debug_utils::NAME.as_ptr()]
    } else {
        vec![]
    };
    // Synchronization validation (hazards between passes, copies and host
    // reads) on top of the core checks, where the layer offers it.
    let sync_validation =
        validation && layer_has_extension(entry, ash::ext::validation_features::NAME)?;
    if sync_validation {
        exts.push(ash::ext::validation_features::NAME.as_ptr());
    }
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    // Chained so that instance creation and destruction are validated too.
    let mut chained = messenger_info(log);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&exts);
    if validation {
        info = info.push_next(&mut chained);
    }
    if sync_validation {
        info = info.push_next(&mut features);
    }
    // SAFETY: all pointers in `info` live until the call returns.
    unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
            Error::NoDevice("no Vulkan driver (ICD) is installed".into())
        }
        result => Error::Vulkan {
            call: "vkCreateInstance",
            result,
        },
    })
}

type Picked = (vk::PhysicalDevice, u32, vk::PhysicalDeviceProperties, u32);

/// What a context's device is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// Rendering: a device with memory.
    Render,
    /// Pipeline statistics only ([`Context::for_statistics`]): any device
    /// with `VK_KHR_pipeline_executable_properties`, compile-only ones too.
    Statistics,
}

/// Whether `pd` has no device memory at all: a compile-only device such as
/// RADV's null device (`RADV_FORCE_FAMILY` without an AMD GPU), which
/// creates pipelines but crashes on the first image.
pub(crate) fn compile_only(instance: &ash::Instance, pd: vk::PhysicalDevice) -> bool {
    // SAFETY: `pd` comes from this instance.
    let memory = unsafe { instance.get_physical_device_memory_properties(pd) };
    memory.memory_heap_count == 0 || memory.memory_type_count == 0
}

/// Whether `pd` offers `VK_KHR_pipeline_executable_properties`.
fn has_statistics(instance: &ash::Instance, pd: vk::PhysicalDevice) -> bool {
    // SAFETY: `pd` comes from this instance.
    unsafe { instance.enumerate_device_extension_properties(pd) }.is_ok_and(|exts| {
        exts.iter().any(|e| {
            e.extension_name_as_c_str() == Ok(ash::khr::pipeline_executable_properties::NAME)
        })
    })
}

fn pick_device(instance: &ash::Instance, wanted: Option<&str>, purpose: Purpose) -> Result<Picked> {
    // SAFETY: valid instance.
    let devices =
        unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    let mut candidates = Vec::new();
    let mut names = Vec::new();
    let mut compile_only_names = Vec::new();
    let mut without_statistics = Vec::new();
    for pd in devices {
        // SAFETY: `pd` comes from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        names.push(name.clone());
        if props.api_version < vk::API_VERSION_1_3 {
            continue;
        }
        if let Some(w) = wanted {
            if !name.to_lowercase().contains(&w.to_lowercase()) {
                continue;
            }
        }
        match purpose {
            Purpose::Render if compile_only(instance, pd) => {
                compile_only_names.push(name);
                continue;
            }
            Purpose::Statistics if !has_statistics(instance, pd) => {
                without_statistics.push(name);
                continue;
            }
            _ => {}
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        if let Some((i, fam)) = families
            .iter()
            .enumerate()
            .find(|(_, f)| f.queue_flags.contains(want))
        {
            let rank = match props.device_type {
                vk::PhysicalDeviceType::DISCRETE_GPU => 0,
                vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
                vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
                vk::PhysicalDeviceType::CPU => 3,
                _ => 4,
            };
            candidates.push((rank, pd, i as u32, props, fam.timestamp_valid_bits));
        }
    }
    candidates.sort_by_key(|c| c.0);
    match candidates.into_iter().next() {
        Some((_, pd, fam, props, bits)) => Ok((pd, fam, props, bits)),
        None if !compile_only_names.is_empty() => Err(Error::NoDevice(format!(
            "{compile_only_names:?} are compile-only (no device memory, like RADV's null device \
             under RADV_FORCE_FAMILY) and cannot render; their compiler statistics come from \
             Context::for_statistics (`deferlight shader-stats`)"
        ))),
        None if !without_statistics.is_empty() => Err(Error::NoDevice(format!(
            "{without_statistics:?} do not report pipeline statistics \
             (VK_KHR_pipeline_executable_properties)"
        ))),
        None => Err(Error::NoDevice(match wanted {
            Some(w) => format!("no Vulkan 1.3 device with graphics+compute whose name contains {w:?} (devices: {names:?})"),
            None if names.is_empty() => "no Vulkan device found (install mesa-vulkan-drivers for lavapipe)".into(),
            None => format!("no Vulkan 1.3 device with graphics+compute (devices: {names:?})"),
        })),
    }
}

/// The caller's Vulkan objects for [`Context::from_external`]. The crate
/// uses them and never destroys them.
pub struct ExternalDevice {
    /// The loader entry points the instance was created with.
    pub entry: ash::Entry,
    /// The caller's instance (Vulkan 1.3).
    pub instance: ash::Instance,
    /// The physical device of `device`.
    pub physical_device: vk::PhysicalDevice,
    /// The caller's device, created with [`required_vulkan13_features`].
    pub device: ash::Device,
    /// A queue of `queue_family` (graphics and compute) the crate may submit to.
    pub queue: vk::Queue,
    /// Its family index.
    pub queue_family: u32,
    /// The caller's gpu-allocator `Allocator` for this device, shared (the
    /// crate allocates its buffers and images from it); `None`: the crate
    /// creates its own.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
}

/// The Vulkan 1.3 features a device must have enabled for this crate (chain
/// it into `VkDeviceCreateInfo`): dynamic rendering (the G-buffer pass),
/// synchronization2 (every barrier) and maintenance4 (shaderc's SPIR-V 1.6
/// compute shaders declare `LocalSizeId`). No device extensions are needed.
pub fn required_vulkan13_features() -> vk::PhysicalDeviceVulkan13Features<'static> {
    vk::PhysicalDeviceVulkan13Features::default()
        .dynamic_rendering(true)
        .synchronization2(true)
        .maintenance4(true)
}

/// Device extensions this crate needs beyond Vulkan 1.3: none.
pub const REQUIRED_DEVICE_EXTENSIONS: &[&std::ffi::CStr] = &[];

/// Checks that `pd` supports [`required_vulkan13_features`].
fn check_vulkan13_features(instance: &ash::Instance, pd: vk::PhysicalDevice) -> Result<()> {
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: valid physical device; the chain lives on this stack frame.
    unsafe { instance.get_physical_device_features2(pd, &mut f2) };
    for (have, name) in [
        (f13.dynamic_rendering, "dynamicRendering (Vulkan 1.3)"),
        (f13.synchronization2, "synchronization2 (Vulkan 1.3)"),
        (f13.maintenance4, "maintenance4 (Vulkan 1.3)"),
    ] {
        if have == vk::FALSE {
            return Err(Error::MissingFeature(name.into()));
        }
    }
    Ok(())
}

/// What a context creates on its device, whoever owns the device.
struct DeviceObjects {
    allocator: Arc<Mutex<Allocator>>,
    command_pool: vk::CommandPool,
    pipeline_cache: vk::PipelineCache,
    cache_file: Option<std::path::PathBuf>,
}

impl DeviceObjects {
    fn new(
        instance: &ash::Instance,
        device: &ash::Device,
        physical_device: vk::PhysicalDevice,
        queue_family: u32,
    ) -> Result<Self> {
        DeviceObjects::with_allocator(instance, device, physical_device, queue_family, None)
    }

    fn with_allocator(
        instance: &ash::Instance,
        device: &ash::Device,
        physical_device: vk::PhysicalDevice,
        queue_family: u32,
        allocator: Option<Arc<Mutex<Allocator>>>,
    ) -> Result<Self> {
        let allocator = match allocator {
            Some(a) => a,
            None => Arc::new(Mutex::new(
                Allocator::new(&AllocatorCreateDesc {
                    instance: instance.clone(),
                    device: device.clone(),
                    physical_device,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                })
                .map_err(|e| Error::Allocation {
                    what: "the memory allocator".into(),
                    reason: e.to_string(),
                })?,
            )),
        };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and family index.
        let command_pool =
            unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
        let cache_file = std::env::var_os(ENV_PIPELINE_CACHE).map(std::path::PathBuf::from);
        let initial = cache_file
            .as_ref()
            .and_then(|p| std::fs::read(p).ok())
            .unwrap_or_default();
        // SAFETY: valid device; the initial data lives until the call returns.
        // Data the driver does not accept leaves an empty cache.
        let pipeline_cache = unsafe {
            device
                .create_pipeline_cache(
                    &vk::PipelineCacheCreateInfo::default().initial_data(&initial),
                    None,
                )
                .or_else(|_| {
                    device.create_pipeline_cache(&vk::PipelineCacheCreateInfo::default(), None)
                })
        }
        .unwrap_or(vk::PipelineCache::null());
        Ok(DeviceObjects {
            allocator,
            command_pool,
            pipeline_cache,
            cache_file,
        })
    }
}

fn create_device(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    family: u32,
    purpose: Purpose,
) -> Result<ash::Device> {
    check_vulkan13_features(instance, pd)?;
    let mut enable13 = required_vulkan13_features();
    let mut executable_info = vk::PhysicalDevicePipelineExecutablePropertiesFeaturesKHR::default()
        .pipeline_executable_info(true);
    let statistics_ext = [ash::khr::pipeline_executable_properties::NAME.as_ptr()];
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&priorities)];
    let mut info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .push_next(&mut enable13);
    if purpose == Purpose::Statistics {
        info = info
            .enabled_extension_names(&statistics_ext)
            .push_next(&mut executable_info);
    }
    // SAFETY: all pointers in `info` live until the call returns.
    unsafe { instance.create_device(pd, &info, None) }.vk("vkCreateDevice")
}

/// The device name in `properties` ("(unnamed)" if it is not a C string).
fn device_name_of(properties: &vk::PhysicalDeviceProperties) -> String {
    properties
        .device_name_as_c_str()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|_| "(unnamed)".into())
}
