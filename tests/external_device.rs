//! Bring your own device: an "engine" creates its own instance (validation
//! layer, synchronization validation, its own messenger) and device with
//! `required_vulkan13_features`, hands them to `Context::from_external`, and
//! gets pixel-identical frames to the crate's own headless context, with no
//! validation message; the crate destroys neither the device nor the instance.
mod common;

use std::ffi::{c_void, CStr};
use std::path::Path;
use std::sync::Mutex;

use ash::vk;
use deferlight::renderer::{RenderOptions, Renderer};
use deferlight::scene::{self, LoadOverrides};
use deferlight::vk::{required_vulkan13_features, Context, ExternalDevice};

unsafe extern "system" fn collect(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid callback data; `user` is the test's
    // Mutex, which outlives the messenger.
    unsafe {
        let messages = &*(user as *const Mutex<Vec<String>>);
        let text = (*data)
            .message_as_c_str()
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default();
        messages.lock().expect("log").push(text);
    }
    vk::FALSE
}

/// The engine's own objects.
struct Engine {
    entry: ash::Entry,
    instance: ash::Instance,
    messenger: (ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT),
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    family: u32,
}

fn create_engine(messages: &Mutex<Vec<String>>) -> Result<Engine, String> {
    // SAFETY: loading the system loader; used only while `entry` lives.
    let entry = unsafe { ash::Entry::load() }.map_err(|e| format!("no Vulkan loader: {e}"))?;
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
    let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
    let messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
                | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL,
        )
        .pfn_user_callback(Some(collect))
        .user_data(messages as *const _ as *mut c_void);
    // SAFETY: valid instance; `messages` outlives the messenger.
    let messenger = unsafe { loader.create_debug_utils_messenger(&messenger_info, None) }
        .map_err(|e| format!("messenger: {e}"))?;
    let wanted = std::env::var(deferlight::vk::ENV_DEVICE).ok();
    // SAFETY: valid instance.
    let devices = unsafe { instance.enumerate_physical_devices() }.map_err(|e| e.to_string())?;
    let mut picked = None;
    for pd in devices {
        // SAFETY: `pd` comes from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(CStr::to_string_lossy)
            .unwrap_or_default()
            .to_lowercase();
        if props.api_version < vk::API_VERSION_1_3
            || wanted
                .as_ref()
                .is_some_and(|w| !name.contains(&w.to_lowercase()))
        {
            continue;
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        if let Some(f) = families.iter().position(|f| f.queue_flags.contains(want)) {
            // Prefer a real GPU, like the crate's own context does.
            let rank = (props.device_type != vk::PhysicalDeviceType::DISCRETE_GPU) as u8
                + (props.device_type == vk::PhysicalDeviceType::CPU) as u8;
            if picked.is_none_or(|(r, _, _)| rank < r) {
                picked = Some((rank, pd, f as u32));
            }
        }
    }
    let (_, physical_device, family) = picked.ok_or("no Vulkan 1.3 device")?;
    let mut f13 = required_vulkan13_features();
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&priorities)];
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .push_next(&mut f13);
    // SAFETY: valid physical device and create info.
    let device = unsafe { instance.create_device(physical_device, &info, None) }
        .map_err(|e| format!("vkCreateDevice: {e}"))?;
    // SAFETY: one queue in that family.
    let queue = unsafe { device.get_device_queue(family, 0) };
    Ok(Engine {
        entry,
        instance,
        messenger: (loader, messenger),
        physical_device,
        device,
        queue,
        family,
    })
}

#[test]
fn an_engines_own_device_renders_the_same_pixels() {
    let messages = Mutex::new(Vec::new());
    let engine = match create_engine(&messages) {
        Ok(e) => e,
        Err(e) if common::gpu_required() => panic!("the engine's device: {e}"),
        Err(e) => {
            eprintln!("SKIPPED: {e}");
            return;
        }
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let small = LoadOverrides {
        width: Some(160),
        height: Some(90),
    };
    let mut scenes = Vec::new();
    for f in [
        "assets/default.json",
        "assets/tests/many_lights.json",
        "assets/figures/warn.json",
    ] {
        scenes.push(scene::load_with(&root.join(f), &small).expect("scene"));
    }
    let external: Vec<Vec<[f32; 4]>> = {
        let ctx = Context::from_external(ExternalDevice {
            entry: engine.entry.clone(),
            instance: engine.instance.clone(),
            physical_device: engine.physical_device,
            device: engine.device.clone(),
            queue: engine.queue,
            queue_family: engine.family,
        })
        .expect("context on the engine's device");
        let out = scenes
            .iter()
            .map(|s| {
                let mut r = Renderer::new(&ctx, s).expect("renderer");
                r.render(RenderOptions::default()).expect("frame").pixels
            })
            .collect();
        drop(ctx);
        out
    };
    // The crate destroyed neither: the engine's device still works.
    // SAFETY: the device is valid and idle.
    unsafe { engine.device.device_wait_idle() }.expect("the engine's device survives");
    let owned: Vec<Vec<[f32; 4]>> = common::with_gpu("owned context", |ctx| {
        scenes
            .iter()
            .map(|s| {
                let mut r = Renderer::new(ctx, s).expect("renderer");
                r.render(RenderOptions::default()).expect("frame").pixels
            })
            .collect()
    })
    .expect("owned context");
    for (k, (a, b)) in external.iter().zip(&owned).enumerate() {
        assert!(
            a == b,
            "scene {k}: the external-device frame differs from the owned one"
        );
    }
    // SAFETY: the engine tears down what it created, in reverse order.
    unsafe {
        engine.device.destroy_device(None);
        engine
            .messenger
            .0
            .destroy_debug_utils_messenger(engine.messenger.1, None);
        engine.instance.destroy_instance(None);
    }
    let m = messages.lock().expect("log");
    assert!(
        m.is_empty(),
        "{} validation message(s):\n{}",
        m.len(),
        m.join("\n")
    );
}
