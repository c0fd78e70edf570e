//! Instance creation: loader, validation layers with synchronization validation, debug utils.
use super::debug::{messenger_info, ValidationCounters};
use crate::error::{vk_err, EngineError, Result};
use ash::vk;
use std::ffi::{c_char, CStr};
use std::sync::Mutex;

/// Serialises changes to the Vulkan loader's environment: a compile-only context points the
/// loader at RADV alone for the time it takes to create its instance and device, and another
/// context created meanwhile (on another thread) would see that.
pub(crate) static LOADER_ENV: Mutex<()> = Mutex::new(());

pub(crate) const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

pub(crate) struct InstanceParts {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub debug_utils: Option<ash::ext::debug_utils::Instance>,
    pub messenger: vk::DebugUtilsMessengerEXT,
}

fn has_layer(entry: &ash::Entry, name: &CStr) -> Result<bool> {
    // SAFETY: plain enumeration call on a loaded entry.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }.map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
    Ok(layers.iter().any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == name)))
}

fn has_extension(entry: &ash::Entry, layer: Option<&CStr>, name: &CStr) -> Result<bool> {
    // SAFETY: plain enumeration call on a loaded entry.
    let exts = unsafe { entry.enumerate_instance_extension_properties(layer) }
        .map_err(vk_err("vkEnumerateInstanceExtensionProperties"))?;
    Ok(exts.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name)))
}

/// Creates the instance. `surface_exts` are the window system's extensions (empty headless).
pub(crate) fn create(validation: bool, surface_exts: &[*const c_char], counters: &ValidationCounters) -> Result<InstanceParts> {
    // SAFETY: loading libvulkan runs its initialisers; failure is reported, not UB.
    let entry = unsafe { ash::Entry::load() }.map_err(|e| EngineError::NoLoader(e.to_string()))?;
    if validation && !has_layer(&entry, VALIDATION_LAYER)? {
        return Err(EngineError::NoValidationLayer);
    }
    let debug = has_extension(&entry, None, ash::ext::debug_utils::NAME)?;
    let mut extensions: Vec<*const c_char> = surface_exts.to_vec();
    if debug {
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    // VkValidationFeaturesEXT (synchronization validation) belongs to the layer's own
    // VK_EXT_validation_features, which must be enabled for the struct to be valid.
    if validation {
        if !has_extension(&entry, Some(VALIDATION_LAYER), ash::ext::validation_features::NAME)? {
            return Err(EngineError::NoValidationLayer);
        }
        extensions.push(ash::ext::validation_features::NAME.as_ptr());
    }
    let layers: Vec<*const c_char> = if validation { vec![VALIDATION_LAYER.as_ptr()] } else { vec![] };
    let app = vk::ApplicationInfo::default()
        .application_name(c"whiteout")
        .engine_name(c"whiteout")
        .api_version(vk::API_VERSION_1_3);
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    let mut messenger_ci = messenger_info(counters);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    if validation {
        info = info.push_next(&mut features);
    }
    if debug {
        info = info.push_next(&mut messenger_ci);
    }
    // SAFETY: every pointer in `info` outlives this call.
    let instance = unsafe { entry.create_instance(&info, None) }.map_err(|e| match e {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => EngineError::NoDevice(" (no Vulkan 1.3 driver is installed)".into()),
        e => vk_err("vkCreateInstance")(e),
    })?;
    let (debug_utils, messenger) = if debug {
        let du = ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: the counters outlive the messenger (the context destroys it first).
        let m = unsafe { du.create_debug_utils_messenger(&messenger_info(counters), None) }
            .map_err(vk_err("vkCreateDebugUtilsMessengerEXT"))?;
        (Some(du), m)
    } else {
        (None, vk::DebugUtilsMessengerEXT::null())
    };
    Ok(InstanceParts { entry, instance, debug_utils, messenger })
}
