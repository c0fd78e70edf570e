//! RADV's compile-only device: a [`Context`] whose pipelines are compiled by ACO, the shader
//! compiler that RADV uses on Radeon hardware, for an AMD GPU family that is not present
//! (`RADV_FORCE_FAMILY`, Mesa's "null winsys"; `shared/notes/radeon.md`, `docs/radeon.md`).
//!
//! That device has no memory types and crashes on `vkCreateImage`, so the context is the null
//! device for everything but pipelines: buffers, images and samplers come back as null
//! handles with nothing allocated (as on [`super::null`]), nothing is recorded or submitted,
//! and pipeline layouts and pipelines are created for real, with
//! `VK_KHR_pipeline_executable_properties` capturing each stage's statistics and ISA
//! ([`super::executables`]). Features the engine chooses by (float blending, geometry shaders)
//! are the RADV device's own answers, so the pipelines are the ones a Radeon of that family
//! would get.
use super::debug::ValidationCounters;
use super::device::Context;
use super::executables::{Compiler, PipelineReport};
use super::{instance, select};
use crate::error::{vk_err, EngineError, Result};
use ash::vk;
use std::ffi::CStr;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

/// Where Debian's `mesa-vulkan-drivers` installs RADV's ICD manifest.
pub const RADV_ICD: &str = "/usr/share/vulkan/icd.d/radeon_icd.x86_64.json";

/// The RADV manifest to use: `WHITEOUT_RADV_ICD` when set (tests point it at a missing file),
/// else [`RADV_ICD`].
pub fn radv_icd() -> std::path::PathBuf {
    std::env::var_os("WHITEOUT_RADV_ICD").map_or_else(|| RADV_ICD.into(), Into::into)
}

/// The families this Mesa (22.3) accepts in `RADV_FORCE_FAMILY`, by generation, lowercase
/// (Mesa's `ac_get_family_name`, as `radv: Unknown family` checks them). `navi31` is not one
/// of them: RDNA3 is named by its GFX IP (`gfx1100`, the RX 7900). The compute-only CDNA
/// parts (`arcturus`, `aldebaran`) have no graphics and are left out.
pub const KNOWN_FAMILIES: &[&str] = &[
    // GCN1–GCN3
    "tahiti", "pitcairn", "verde", "oland", "hainan", "bonaire", "kaveri", "kabini", "hawaii", "tonga", "iceland", "carrizo",
    "fiji", "stoney",
    // GCN4 (Polaris, RX 480/580), GCN5 (Vega)
    "polaris10", "polaris11", "polaris12", "vegam", "vega10", "vega12", "vega20", "raven", "raven2", "renoir",
    // RDNA1, RDNA2 (RX 6000), RDNA3 (RX 7000)
    "navi10", "navi12", "navi14", "navi21", "navi22", "navi23", "navi24", "vangogh", "rembrandt", "gfx1036", "gfx1100",
    "gfx1101", "gfx1102", "gfx1103_r1", "gfx1103_r2",
];


/// The environment a compile-only instance is created under; restored when dropped.
struct ForcedEnv {
    saved: Vec<(&'static str, Option<std::ffi::OsString>)>,
}

impl ForcedEnv {
    fn set(family: &str, icd: &std::path::Path) -> Self {
        let runtime = std::env::var_os("XDG_RUNTIME_DIR").unwrap_or_else(|| std::env::temp_dir().into_os_string());
        let vars: [(&'static str, std::ffi::OsString); 4] = [
            ("VK_ICD_FILENAMES", icd.into()),
            ("VK_DRIVER_FILES", icd.into()),
            ("RADV_FORCE_FAMILY", family.into()),
            // RADV prints errors without one (radeon.md).
            ("XDG_RUNTIME_DIR", runtime),
        ];
        let saved = vars.iter().map(|(k, _)| (*k, std::env::var_os(k))).collect();
        for (k, v) in vars {
            std::env::set_var(k, v);
        }
        ForcedEnv { saved }
    }
}

impl Drop for ForcedEnv {
    fn drop(&mut self) {
        for (k, v) in self.saved.drain(..) {
            match v {
                Some(v) => std::env::set_var(k, v),
                None => std::env::remove_var(k),
            }
        }
    }
}

/// The family's name as `RADV_FORCE_FAMILY` takes it, or one error that lists the known ones.
pub fn check_family(family: &str) -> Result<String> {
    let f = family.trim().to_lowercase();
    if KNOWN_FAMILIES.contains(&f.as_str()) {
        return Ok(f);
    }
    Err(EngineError::CompileOnly(format!("unknown AMD GPU family {family:?}; known families (Mesa 22.3's RADV): {}", KNOWN_FAMILIES.join(", "))))
}


impl Context {
    /// A context on RADV's compile-only device for `family` (one of [`KNOWN_FAMILIES`]).
    /// Errors: an unknown family, no RADV ICD, or a RADV that creates no device for it.
    pub fn compile_only(family: &str, validation: bool) -> Result<Self> {
        let family = check_family(family)?;
        let icd = radv_icd();
        if !icd.is_file() {
            return Err(EngineError::CompileOnly(format!(
                "no RADV Vulkan driver: {} is missing (Mesa's Radeon driver compiles the shaders; install it: apt-get install mesa-vulkan-drivers)",
                icd.display()
            )));
        }
        let counters = Box::<ValidationCounters>::default();
        let _lock = instance::LOADER_ENV.lock().unwrap_or_else(|p| p.into_inner());
        let env = ForcedEnv::set(&family, &icd);
        let parts = instance::create(validation, &[], &counters)?;
        let made = pick_null_radv(&parts.instance, &family, &icd).and_then(|sel| Ok((create_device(&parts.instance, &sel)?, sel)));
        drop(env);
        let (device, sel) = match made {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: nothing was created from the instance but its messenger.
                unsafe {
                    if let Some(du) = &parts.debug_utils {
                        du.destroy_debug_utils_messenger(parts.messenger, None);
                    }
                    parts.instance.destroy_instance(None);
                }
                return Err(e);
            }
        };
        // SAFETY: the family index came from selection; queue 0 exists.
        let queue = unsafe { device.get_device_queue(sel.queue_family, 0) };
        let debug_device = parts.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&parts.instance, &device));
        let push_descriptor = ash::khr::push_descriptor::Device::new(&parts.instance, &device);
        let executables = Some(ash::khr::pipeline_executable_properties::Device::new(&parts.instance, &device));
        log::info!("compile-only device: {} (validation {})", sel.name, if validation { "on" } else { "off" });
        Ok(Context {
            entry: parts.entry,
            instance: parts.instance,
            physical: sel.physical,
            device,
            queue,
            queue_family: sel.queue_family,
            properties: sel.properties,
            device_name: sel.name,
            validation,
            push_descriptor,
            debug_instance: parts.debug_utils,
            debug_device,
            messenger: parts.messenger,
            allocator: Arc::new(Mutex::new(None)),
            alive: Arc::new(AtomicBool::new(false)),
            model: None,
            compiler: Some(Box::new(Compiler { family, executables, ..Default::default() })),
            counters,
            pool: vk::CommandPool::null(),
            owned: Mutex::new(Default::default()),
            shaders: Mutex::new(None),
            torn_down: false,
            pipeline_statistics: false,
        })
    }

    /// Whether this is RADV's compile-only device: pipelines are real, nothing else is.
    pub fn is_compile_only(&self) -> bool {
        self.compiler.is_some()
    }

    /// The AMD family a compile-only context compiles for.
    pub fn compile_family(&self) -> Option<&str> {
        self.compiler.as_ref().map(|c| c.family.as_str())
    }

    /// Takes the reports of the pipelines created since the last call (compile-only contexts;
    /// empty on any other).
    pub fn take_pipeline_reports(&self) -> Vec<PipelineReport> {
        match &self.compiler {
            Some(c) => std::mem::take(&mut *c.reports.lock().unwrap_or_else(|p| p.into_inner())),
            None => Vec::new(),
        }
    }
}

/// RADV's null device for `family` among the instance's devices (it is the only RADV one when
/// the loader sees RADV alone).
fn pick_null_radv(instance: &ash::Instance, family: &str, icd: &std::path::Path) -> Result<select::Selected> {
    // SAFETY: plain enumeration on a live instance.
    let devices = unsafe { instance.enumerate_physical_devices() }.map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    for pd in devices {
        // SAFETY: `pd` came from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props.device_name_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default();
        if !name.contains("RADV") || !select::is_compile_only(instance, pd, &name) {
            continue;
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let Some(queue_family) = families.iter().position(|f| f.queue_flags.contains(want)) else { continue };
        let api = vk::api_version_major(props.api_version) << 22 | vk::api_version_minor(props.api_version) << 12;
        return Ok(select::Selected { physical: pd, api, queue_family: queue_family as u32, name, properties: props });
    }
    Err(EngineError::CompileOnly(format!(
        "RADV created no compile-only device for {family:?} (RADV_FORCE_FAMILY={family}, driver {}): this Mesa may not know the family",
        icd.display()
    )))
}

/// The extensions the engine's pipelines need, plus the one that reports on them.
const EXTENSIONS: [&CStr; 2] = [ash::khr::push_descriptor::NAME, ash::khr::pipeline_executable_properties::NAME];

fn create_device(instance: &ash::Instance, sel: &select::Selected) -> Result<ash::Device> {
    if sel.api < vk::API_VERSION_1_3 {
        return Err(EngineError::CompileOnly(format!("{} reports Vulkan below 1.3", sel.name)));
    }
    // SAFETY: `sel.physical` came from this instance.
    let have = unsafe { instance.get_physical_device_features(sel.physical) };
    let features = super::device::optional_features(&have);
    let mut dynamic_rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
    let mut sync2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
    let mut maintenance4 = vk::PhysicalDeviceMaintenance4Features::default().maintenance4(true);
    let mut executable_info = vk::PhysicalDevicePipelineExecutablePropertiesFeaturesKHR::default().pipeline_executable_info(true);
    let extensions: Vec<_> = EXTENSIONS.iter().map(|e| e.as_ptr()).collect();
    let priorities = [1.0];
    let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(sel.queue_family).queue_priorities(&priorities)];
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&extensions)
        .enabled_features(&features)
        .push_next(&mut dynamic_rendering)
        .push_next(&mut sync2)
        .push_next(&mut maintenance4)
        .push_next(&mut executable_info);
    // SAFETY: every pointer in `info` outlives this call.
    unsafe { instance.create_device(sel.physical, &info, None) }.map_err(|e| match e {
        vk::Result::ERROR_EXTENSION_NOT_PRESENT | vk::Result::ERROR_FEATURE_NOT_PRESENT => {
            EngineError::CompileOnly(format!("{} lacks push descriptors or VK_KHR_pipeline_executable_properties", sel.name))
        }
        e => vk_err("vkCreateDevice")(e),
    })
}
