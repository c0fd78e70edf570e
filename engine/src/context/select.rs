//! Physical device and queue family selection.
use crate::error::{vk_err, EngineError, Result};
use ash::vk;

pub(crate) struct Selected {
    pub physical: vk::PhysicalDevice,
    /// The device's Vulkan version; below 1.3 the 1.3 features come from extensions.
    pub api: u32,
    pub queue_family: u32,
    pub name: String,
    pub properties: vk::PhysicalDeviceProperties,
}

/// Discrete GPUs first, then integrated, virtual, and finally CPU devices (lavapipe).
fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn graphics_compute_family(instance: &ash::Instance, pd: vk::PhysicalDevice) -> Option<u32> {
    // SAFETY: `pd` came from this instance.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
    families.iter().position(|f| f.queue_flags.contains(want) && f.timestamp_valid_bits > 0).map(|i| i as u32)
}

/// Extensions that provide what the engine takes from Vulkan 1.3 on a 1.2 device (RenderDoc
/// 1.24, for one, reports lavapipe as 1.2).
pub(crate) const VK12_EXTENSIONS: [&std::ffi::CStr; 3] =
    [ash::khr::dynamic_rendering::NAME, ash::khr::synchronization2::NAME, ash::khr::maintenance4::NAME];

fn has_extensions(instance: &ash::Instance, pd: vk::PhysicalDevice, names: &[&std::ffi::CStr]) -> bool {
    // SAFETY: `pd` came from this instance.
    let Ok(exts) = (unsafe { instance.enumerate_device_extension_properties(pd) }) else { return false };
    names.iter().all(|n| exts.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|x| x == *n)))
}

/// Picks a Vulkan 1.3 device (or 1.2 with the extensions that make up for it). `wanted` (from `--device NAME`) matches a case-insensitive
/// substring of the device name, or its index in enumeration order.
pub(crate) fn pick(instance: &ash::Instance, wanted: Option<&str>) -> Result<Selected> {
    // SAFETY: plain enumeration on a live instance.
    let devices = unsafe { instance.enumerate_physical_devices() }.map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    let mut candidates = Vec::new();
    let mut compile_only = Vec::new();
    for (index, pd) in devices.iter().copied().enumerate() {
        // SAFETY: `pd` came from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props.device_name_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default();
        // RADV's compile-only device (RADV_FORCE_FAMILY) has no memory: never a renderer.
        if is_compile_only(instance, pd, &name) {
            compile_only.push((index, name));
            continue;
        }
        let api = vk::api_version_major(props.api_version) << 22 | vk::api_version_minor(props.api_version) << 12;
        let usable = has_extensions(instance, pd, &[ash::khr::push_descriptor::NAME])
            && (api >= vk::API_VERSION_1_3 || (api >= vk::API_VERSION_1_2 && has_extensions(instance, pd, &VK12_EXTENSIONS)));
        if let (true, Some(family)) = (usable, graphics_compute_family(instance, pd)) {
            candidates.push((index, Selected { physical: pd, api, queue_family: family, name, properties: props }));
        }
    }
    let available = candidates.iter().map(|(i, s)| format!("[{i}] {}", s.name)).collect::<Vec<_>>().join(", ");
    if let Some(w) = wanted {
        refuse_compile_only(w, &compile_only)?;
        // A number is an index; anything else a substring of the name (names hold digits too).
        let lw = w.to_lowercase();
        let pos = match w.parse::<usize>() {
            Ok(n) => candidates.iter().position(|(i, _)| *i == n),
            Err(_) => candidates.iter().position(|(_, s)| s.name.to_lowercase().contains(&lw)),
        };
        return match pos {
            Some(p) => Ok(candidates.swap_remove(p).1),
            None => Err(EngineError::DeviceNotFound { wanted: w.to_string(), available: if available.is_empty() { "none".into() } else { available } }),
        };
    }
    candidates.sort_by_key(|(i, s)| (type_rank(s.properties.device_type), *i));
    candidates.into_iter().next().map(|(_, s)| s).ok_or_else(|| {
        EngineError::NoDevice(if devices.is_empty() { String::new() } else { format!(" ({} devices lack Vulkan 1.3, push descriptors or a graphics+compute queue with timestamps)", devices.len()) })
    })
}

/// `--device` naming RADV's compile-only device is an error that says why, not "not found".
fn refuse_compile_only(wanted: &str, compile_only: &[(usize, String)]) -> Result<()> {
    let lw = wanted.to_lowercase();
    let hit = compile_only.iter().find(|(i, name)| wanted.parse::<usize>().map_or(name.to_lowercase().contains(&lw), |n| n == *i));
    match hit {
        Some((_, name)) => Err(EngineError::CompileOnly(format!(
            "--device {wanted:?} is {name}, RADV's compile-only device (RADV_FORCE_FAMILY is set): it has no memory, so it cannot render, capture or time a frame; it only compiles pipelines (`whiteout shaders --family F`)"
        ))),
        None => Ok(()),
    }
}

/// Whether a physical device is RADV's compile-only one: no memory types (it cannot allocate)
/// or Mesa's null-winsys name. `pick` never picks it for rendering.
pub(crate) fn is_compile_only(instance: &ash::Instance, pd: vk::PhysicalDevice, name: &str) -> bool {
    // SAFETY: `pd` came from this instance; a plain query.
    let memory = unsafe { instance.get_physical_device_memory_properties(pd) };
    memory.memory_type_count == 0 || name.starts_with("Null hardware")
}
