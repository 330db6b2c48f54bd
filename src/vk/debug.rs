//! Validation messages: a debug-utils messenger that records every warning and
//! error into a [`ValidationLog`] the caller can inspect (tests fail on any).
use std::ffi::CStr;
use std::sync::{Arc, Mutex};

use ash::vk;

/// Messages the validation layer (and loader) reported, shared with the caller.
#[derive(Clone, Debug, Default)]
pub struct ValidationLog(Arc<Mutex<Vec<String>>>);

impl ValidationLog {
    /// A snapshot of every recorded message.
    pub fn messages(&self) -> Vec<String> {
        self.0.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Number of recorded messages.
    pub fn len(&self) -> usize {
        self.0.lock().map(|m| m.len()).unwrap_or(0)
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn push(&self, message: String) {
        if let Ok(mut m) = self.0.lock() {
            m.push(message);
        }
    }
}

/// Severities that are recorded: warnings and errors. Info and verbose
/// messages (loader chatter, object tracking) are not.
pub(crate) fn recorded_severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
}

/// Messenger create info whose user data points at `log` (which must outlive
/// the messenger: the context keeps it boxed until the instance is gone).
pub(crate) fn messenger_info(log: &ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(recorded_severities())
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(log as *const ValidationLog as *mut std::ffi::c_void)
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut std::ffi::c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data pointer for the duration of
    // the call; `user` is the `ValidationLog` the context keeps alive.
    let (text, log) = unsafe {
        let text = if data.is_null() || (*data).p_message.is_null() {
            String::from("(no message)")
        } else {
            CStr::from_ptr((*data).p_message)
                .to_string_lossy()
                .into_owned()
        };
        (text, (user as *const ValidationLog).as_ref())
    };
    let line = format!("[{severity:?} {kind:?}] {text}");
    eprintln!("vulkan: {line}");
    if let Some(log) = log {
        log.push(line);
    }
    vk::FALSE
}
