//! The debug-utils messenger: counts validation messages by severity and logs them.
use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

/// Validation message counts. `stats.json` reports these; tests fail on any.
#[derive(Default, Debug)]
pub struct ValidationCounters {
    errors: AtomicU32,
    warnings: AtomicU32,
    messages: Mutex<Vec<String>>,
}

/// A snapshot of [`ValidationCounters`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ValidationCounts {
    pub errors: u32,
    pub warnings: u32,
}

impl ValidationCounters {
    pub fn counts(&self) -> ValidationCounts {
        ValidationCounts { errors: self.errors.load(Ordering::SeqCst), warnings: self.warnings.load(Ordering::SeqCst) }
    }

    /// Every counted message so far (`"ERROR VUID-...: text"`), for tests and reports.
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Counts an error the engine found itself at shutdown (GPU memory still allocated), so
    /// that the final report fails like a layer's leaked-object message does.
    pub(crate) fn shutdown_error(&self, text: String) {
        self.record(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR, text);
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: String) {
        let label = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            self.errors.fetch_add(1, Ordering::SeqCst);
            log::error!("{text}");
            "ERROR"
        } else {
            self.warnings.fetch_add(1, Ordering::SeqCst);
            log::warn!("{text}");
            "WARNING"
        };
        if let Ok(mut m) = self.messages.lock() {
            m.push(format!("{label} {text}"));
        }
    }
}

/// The messenger's create info; also chained into instance creation so that messages from
/// `vkCreateInstance` itself are counted.
pub(crate) fn messenger_info(counters: &ValidationCounters) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(counters as *const ValidationCounters as *mut c_void)
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user` is the `ValidationCounters` the context keeps alive (boxed) for as long as
    // the messenger and instance exist; `data` is valid for the duration of the callback.
    let counters = &*(user as *const ValidationCounters);
    let data = &*data;
    let text = |p: *const std::ffi::c_char| if p.is_null() { String::new() } else { CStr::from_ptr(p).to_string_lossy().into_owned() };
    let id = text(data.p_message_id_name);
    let message = text(data.p_message);
    // The loader's own notes (for example that VK_INSTANCE_LAYERS added a capture layer) are
    // not validation messages: log them, but do not count them.
    if types == vk::DebugUtilsMessageTypeFlagsEXT::GENERAL && id == "Loader Message" && !severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        log::info!("{id}: {message}");
        return vk::FALSE;
    }
    counters.record(severity, format!("{id}: {message}"));
    vk::FALSE
}
