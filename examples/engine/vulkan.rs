//! The engine's own Vulkan, as any engine already has it before it meets
//! deferlight: an instance with the validation layer and a messenger, a
//! device with a graphics + compute queue, a memory allocator, and a command
//! buffer and fence per frame in flight. `main.rs` is the integration.
use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

use ash::vk;
use deferlight::vk::{required_vulkan13_features, ExternalDevice};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

/// Frames the engine keeps in flight.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The engine's own Vulkan objects.
pub struct Engine {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub messenger: (ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT),
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub family: u32,
    /// The engine's memory allocator, which deferlight shares.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
}

unsafe extern "system" fn collect(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data; `user` is the engine's
    // Mutex, which outlives the messenger.
    let (messages, text) = unsafe {
        let text = (*data).message_as_c_str().map(CStr::to_string_lossy);
        (
            &*(user as *const Mutex<Vec<String>>),
            text.unwrap_or_default().into_owned(),
        )
    };
    messages.lock().expect("log").push(text);
    vk::FALSE
}

/// An instance with the validation layer (synchronization validation on) and
/// a messenger that collects every warning and error into `messages`.
fn create_instance(
    entry: &ash::Entry,
    messages: &Mutex<Vec<String>>,
) -> Result<
    (
        ash::Instance,
        ash::ext::debug_utils::Instance,
        vk::DebugUtilsMessengerEXT,
    ),
    String,
> {
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    let extensions = [
        ash::ext::debug_utils::NAME.as_ptr(),
        ash::ext::validation_features::NAME.as_ptr(),
    ];
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions)
        .push_next(&mut features);
    // SAFETY: valid create info.
    let instance = unsafe { entry.create_instance(&info, None) }
        .map_err(|e| format!("vkCreateInstance with validation: {e}"))?;
    let loader = ash::ext::debug_utils::Instance::new(entry, &instance);
    let severity = vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR;
    let types = vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
        | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL;
    let messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(severity)
        .message_type(types)
        .pfn_user_callback(Some(collect))
        .user_data(messages as *const _ as *mut c_void);
    // SAFETY: valid instance; `messages` outlives the messenger.
    let messenger = unsafe { loader.create_debug_utils_messenger(&messenger_info, None) }
        .map_err(|e| format!("messenger: {e}"))?;
    Ok((instance, loader, messenger))
}

/// A Vulkan 1.3 device with a graphics + compute queue family, preferring a
/// real GPU; `DEFERLIGHT_DEVICE` picks one by name.
fn pick_device(instance: &ash::Instance) -> Result<(vk::PhysicalDevice, u32), String> {
    let wanted = std::env::var(deferlight::vk::ENV_DEVICE)
        .ok()
        .map(|w| w.to_lowercase());
    // SAFETY: valid instance.
    let devices = unsafe { instance.enumerate_physical_devices() }.map_err(|e| e.to_string())?;
    let mut picked = None;
    for pd in devices {
        // SAFETY: `pd` comes from this instance (both calls).
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(CStr::to_string_lossy)
            .unwrap_or_default();
        let named = wanted
            .as_ref()
            .is_none_or(|w| name.to_lowercase().contains(w));
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let family = families.iter().position(|f| f.queue_flags.contains(want));
        if let (true, true, Some(f)) = (props.api_version >= vk::API_VERSION_1_3, named, family) {
            let rank = (props.device_type != vk::PhysicalDeviceType::DISCRETE_GPU) as u8
                + (props.device_type == vk::PhysicalDeviceType::CPU) as u8;
            if picked.is_none_or(|(r, _, _)| rank < r) {
                picked = Some((rank, pd, f as u32));
            }
        }
    }
    picked
        .map(|(_, pd, f)| (pd, f))
        .ok_or_else(|| "no Vulkan 1.3 device".into())
}

impl Engine {
    /// The engine's instance, device (created with deferlight's required
    /// Vulkan 1.3 features), queue and allocator; validation messages go to
    /// `messages`.
    pub fn new(messages: &Mutex<Vec<String>>) -> Result<Engine, String> {
        // SAFETY: loading the system loader; used only while `entry` lives.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| format!("no Vulkan loader: {e}"))?;
        let (instance, loader, messenger) = create_instance(&entry, messages)?;
        let (physical_device, family) = pick_device(&instance)?;
        let mut f13 = required_vulkan13_features();
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .push_next(&mut f13);
        // SAFETY: valid physical device and create info; one queue in `family`.
        let device = unsafe { instance.create_device(physical_device, &info, None) }
            .map_err(|e| format!("vkCreateDevice: {e}"))?;
        let queue = unsafe { device.get_device_queue(family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| format!("allocator: {e}"))?;
        let messenger = (loader, messenger);
        let allocator = Some(Arc::new(Mutex::new(allocator)));
        Ok(Engine {
            entry,
            instance,
            messenger,
            physical_device,
            device,
            queue,
            family,
            allocator,
        })
    }

    /// The handles deferlight borrows.
    pub fn external(&self) -> ExternalDevice {
        ExternalDevice {
            entry: self.entry.clone(),
            instance: self.instance.clone(),
            physical_device: self.physical_device,
            device: self.device.clone(),
            queue: self.queue,
            queue_family: self.family,
            allocator: self.allocator.clone(),
        }
    }

    /// Tears down what the engine created (after deferlight's context is gone).
    pub fn destroy(mut self) {
        // The allocator frees its memory blocks before the device goes.
        if let Some(a) = self.allocator.take() {
            drop(Arc::into_inner(a).expect("deferlight released the allocator"));
        }
        // SAFETY: reverse creation order; nothing uses them any more.
        unsafe {
            self.device.destroy_device(None);
            self.messenger
                .0
                .destroy_debug_utils_messenger(self.messenger.1, None);
            self.instance.destroy_instance(None);
        }
    }
}

/// The engine's per-frame objects: a command buffer and a fence per frame
/// in flight.
pub struct Frames {
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: Vec<vk::Fence>,
}

impl Frames {
    pub fn new(e: &Engine) -> Result<Frames, vk::Result> {
        let d = &e.device;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(e.family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create infos; a failure destroys what was
        // made (nothing was submitted).
        unsafe {
            let pool = d.create_command_pool(&pool_info, None)?;
            let mut frames = Frames {
                pool,
                cmds: Vec::new(),
                fences: Vec::new(),
            };
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .command_buffer_count(FRAMES_IN_FLIGHT as u32);
            let signaled = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            let mut build = || -> Result<(), vk::Result> {
                frames.cmds = d.allocate_command_buffers(&alloc)?;
                for _ in 0..FRAMES_IN_FLIGHT {
                    frames.fences.push(d.create_fence(&signaled, None)?);
                }
                Ok(())
            };
            match build() {
                Ok(()) => Ok(frames),
                Err(err) => {
                    frames.destroy(e);
                    Err(err)
                }
            }
        }
    }

    /// Records frame `k` (slot `k mod FRAMES_IN_FLIGHT`) with `record`
    /// after waiting for the slot's previous frame, and submits it.
    pub fn submit(
        &self,
        e: &Engine,
        k: usize,
        record: impl FnOnce(vk::CommandBuffer) -> Result<(), String>,
    ) -> Result<(), String> {
        let (d, slot) = (&e.device, k % FRAMES_IN_FLIGHT);
        let (cmd, fence) = (self.cmds[slot], self.fences[slot]);
        // SAFETY: the slot's previous frame completed (its fence was waited
        // for) before its command buffer is reset and recorded again. The
        // fence is reset only just before the submission that signals it, so
        // a frame that fails to record leaves it signalled (`destroy` waits).
        unsafe {
            d.wait_for_fences(&[fence], true, u64::MAX)
                .map_err(|e| e.to_string())?;
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .map_err(|e| e.to_string())?;
            d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
                .map_err(|e| e.to_string())?;
            record(cmd)?;
            d.end_command_buffer(cmd).map_err(|e| e.to_string())?;
            d.reset_fences(&[fence]).map_err(|e| e.to_string())?;
            let cmds = [cmd];
            let submit = vk::SubmitInfo::default().command_buffers(&cmds);
            d.queue_submit(e.queue, &[submit], fence)
                .map_err(|e| e.to_string())
        }
    }

    pub fn destroy(self, e: &Engine) {
        // SAFETY: waiting for every frame before destroying what it used.
        unsafe {
            let _ = e.device.wait_for_fences(&self.fences, true, u64::MAX);
            self.fences
                .iter()
                .for_each(|f| e.device.destroy_fence(*f, None));
            e.device.destroy_command_pool(self.pool, None);
        }
    }
}
