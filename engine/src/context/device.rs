//! The device: instance, physical device, queue, allocator, command pool and validation
//! counters, brought up and torn down in order.
use super::debug::{ValidationCounters, ValidationCounts};
use super::{instance, select};
use crate::error::{vk_err, EngineError, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_char, CString};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// How to bring the context up.
#[derive(Clone, Debug, Default)]
pub struct ContextDesc {
    /// Khronos validation with synchronization validation. Tests always set it.
    pub validation: bool,
    /// `--device NAME`: a substring of the device name, or its index.
    pub device: Option<String>,
}

impl ContextDesc {
    /// Validation from `WHITEOUT_VALIDATION=1`, the device from `--device`.
    pub fn from_env(device: Option<String>) -> Self {
        let validation = std::env::var("WHITEOUT_VALIDATION").is_ok_and(|v| v == "1");
        ContextDesc { validation, device }
    }
}

pub struct Context {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub properties: vk::PhysicalDeviceProperties,
    pub device_name: String,
    pub validation: bool,
    pub push_descriptor: ash::khr::push_descriptor::Device,
    pub(super) debug_instance: Option<ash::ext::debug_utils::Instance>,
    pub(super) debug_device: Option<ash::ext::debug_utils::Device>,
    pub(super) messenger: vk::DebugUtilsMessengerEXT,
    /// `None` on the null device, and once the context is torn down. Shared with the objects
    /// that free themselves on `Drop` (`Releaser`).
    pub(super) allocator: Arc<Mutex<Option<Allocator>>>,
    /// False once the device is destroyed: objects dropped after that leak (and the final
    /// report has named them) instead of calling into a dead device.
    pub(super) alive: Arc<AtomicBool>,
    /// The null device's model (`None`: a real device, or RADV's compile-only one).
    pub(super) model: Option<super::null::DeviceModel>,
    /// RADV's compile-only device (`context::compile_only`): pipelines and their reports.
    pub(super) compiler: Option<Box<super::executables::Compiler>>,
    pub(super) counters: Box<ValidationCounters>,
    pub(super) pool: vk::CommandPool,
    pub(super) owned: Mutex<super::owned::Owned>,
    /// Shader sources that replace the embedded ones for run-time permutations (hot reload,
    /// tests of a broken tree); `None`: the sources embedded at build time.
    pub(super) shaders: Mutex<Option<whiteout_spirv::SourceTree>>,
    /// Set once the device and instance are destroyed (`finish` or drop).
    pub(super) torn_down: bool,
    /// Whether `pipelineStatisticsQuery` was turned on at device creation (never on the null
    /// or a compile-only device, which record nothing).
    pub(super) pipeline_statistics: bool,
}

/// The validation layer's final word on a context: every message counted up to and including
/// those raised while the device and instance were destroyed (leaked objects are reported
/// there).
#[derive(Clone, Debug)]
pub struct ValidationReport {
    pub counts: ValidationCounts,
    pub messages: Vec<String>,
}

impl ValidationReport {
    /// No error and no warning.
    pub fn is_clean(&self) -> bool {
        self.counts.errors == 0 && self.counts.warnings == 0
    }
}

/// Device features we turn on where the device has them (lavapipe has all of these).
pub(super) fn optional_features(have: &vk::PhysicalDeviceFeatures) -> vk::PhysicalDeviceFeatures {
    vk::PhysicalDeviceFeatures::default()
        .independent_blend(have.independent_blend == vk::TRUE)
        .geometry_shader(have.geometry_shader == vk::TRUE)
        .sample_rate_shading(have.sample_rate_shading == vk::TRUE)
        .shader_storage_image_multisample(have.shader_storage_image_multisample == vk::TRUE)
        .fill_mode_non_solid(have.fill_mode_non_solid == vk::TRUE)
        .pipeline_statistics_query(have.pipeline_statistics_query == vk::TRUE)
}

impl Context {
    /// A headless context.
    pub fn new(desc: &ContextDesc) -> Result<Self> {
        Self::new_with_instance_extensions(desc, &[])
    }

    /// A context with extra instance extensions (a window system's surface extensions, which
    /// also turn on the swapchain device extension).
    pub(crate) fn new_with_instance_extensions(desc: &ContextDesc, exts: &[*const c_char]) -> Result<Self> {
        let counters = Box::<ValidationCounters>::default();
        // Not while a compile-only context has the loader pointed at RADV alone.
        let env = instance::LOADER_ENV.lock().unwrap_or_else(|p| p.into_inner());
        let parts = instance::create(desc.validation, exts, &counters)?;
        let sel = select::pick(&parts.instance, desc.device.as_deref())?;
        drop(env);
        let windowed = !exts.is_empty();
        let (device, enabled) = create_device(&parts.instance, &sel, windowed)?;
        // SAFETY: family index was validated during selection; queue 0 exists.
        let queue = unsafe { device.get_device_queue(sel.queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: parts.instance.clone(),
            device: device.clone(),
            physical_device: sel.physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| EngineError::Memory(e.to_string()))?;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(sel.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device and create info.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }.map_err(vk_err("vkCreateCommandPool"))?;
        let debug_device = parts.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&parts.instance, &device));
        let push_descriptor = ash::khr::push_descriptor::Device::new(&parts.instance, &device);
        log::info!("device: {} (validation {})", sel.name, if desc.validation { "on" } else { "off" });
        Ok(Context {
            entry: parts.entry,
            instance: parts.instance,
            physical: sel.physical,
            device,
            queue,
            queue_family: sel.queue_family,
            properties: sel.properties,
            device_name: sel.name,
            validation: desc.validation,
            push_descriptor,
            debug_instance: parts.debug_utils,
            debug_device,
            messenger: parts.messenger,
            allocator: Arc::new(Mutex::new(Some(allocator))),
            alive: Arc::new(AtomicBool::new(true)),
            model: None,
            compiler: None,
            counters,
            pool,
            owned: Mutex::new(Default::default()),
            shaders: Mutex::new(None),
            torn_down: false,
            pipeline_statistics: enabled.pipeline_statistics_query == vk::TRUE,
        })
    }

    /// A context on the null device (`context::null`): set-up code runs, objects come back as
    /// null handles, features and memory requirements come from `model`. Needs no driver.
    pub fn null(model: super::null::DeviceModel) -> Self {
        let t = super::null::tables();
        let mut properties = vk::PhysicalDeviceProperties::default();
        properties.limits.timestamp_period = model.timestamp_period_ns;
        Context {
            entry: t.entry,
            instance: t.instance,
            physical: vk::PhysicalDevice::null(),
            device: t.device,
            queue: vk::Queue::null(),
            queue_family: 0,
            properties,
            device_name: model.name.to_string(),
            validation: false,
            push_descriptor: t.push_descriptor,
            debug_instance: None,
            debug_device: None,
            messenger: vk::DebugUtilsMessengerEXT::null(),
            allocator: Arc::new(Mutex::new(None)),
            alive: Arc::new(AtomicBool::new(false)),
            model: Some(model),
            compiler: None,
            counters: Box::default(),
            pool: vk::CommandPool::null(),
            owned: Mutex::new(Default::default()),
            shaders: Mutex::new(None),
            torn_down: false,
            pipeline_statistics: false,
        }
    }

    /// Destroys the device and the instance and returns the final validation report, which
    /// includes what the layer said during destruction (objects that were never destroyed).
    pub fn finish(mut self) -> ValidationReport {
        self.teardown();
        ValidationReport { counts: self.counters.counts(), messages: self.counters.messages() }
    }

    /// Compiles `name` (a path under `glsl/`) with extra `#define`s, from the shader sources in
    /// force: the embedded ones, or those given to [`Self::set_shader_sources`].
    pub fn compile_shader(&self, name: &str, defines: &[(&str, &str)]) -> Result<Vec<u32>> {
        let tree = self.shaders.lock().unwrap_or_else(|p| p.into_inner());
        let words = match tree.as_ref() {
            Some(t) => t.compile(name, defines)?,
            None => whiteout_spirv::compile(name, defines)?,
        };
        if let Some(c) = &self.compiler {
            c.note_permutation(&words, defines);
        }
        Ok(words)
    }

    /// Replaces the shader sources run-time permutations are compiled from (`None`: back to the
    /// embedded ones).
    pub fn set_shader_sources(&self, tree: Option<whiteout_spirv::SourceTree>) {
        *self.shaders.lock().unwrap_or_else(|p| p.into_inner()) = tree;
    }

    /// What an object needs to free itself when dropped; `None` on the null device (its
    /// objects hold nothing).
    pub fn releaser(&self) -> Option<Releaser> {
        (!self.is_null()).then(|| Releaser {
            device: self.device.clone(),
            allocator: self.allocator.clone(),
            alive: self.alive.clone(),
            pool: self.pool,
        })
    }

    /// Whether this is the null device, or RADV's compile-only one: nothing can be allocated,
    /// recorded or submitted (buffers, images and samplers are null handles).
    pub fn is_null(&self) -> bool {
        self.model.is_some() || self.compiler.is_some()
    }

    /// Whether pipelines are created for real (every device but the null one).
    pub(super) fn makes_pipelines(&self) -> bool {
        self.model.is_none()
    }

    /// Memory requirements for the aliasing planner: the device's own, or the null model's
    /// (lavapipe's on the compile-only device too, which cannot answer: it has no memory).
    pub fn requirements(&self) -> Box<dyn rendergraph::MemoryRequirements + '_> {
        match (&self.model, &self.compiler) {
            (Some(m), _) => Box::new(*m),
            (None, Some(_)) => Box::new(super::null::LAVAPIPE),
            (None, None) => Box::new(rendergraph::executor::DeviceRequirements(&self.device)),
        }
    }

    /// Validation messages counted so far.
    pub fn validation_counts(&self) -> ValidationCounts {
        self.counters.counts()
    }

    /// The text of every counted validation message.
    pub fn validation_messages(&self) -> Vec<String> {
        self.counters.messages()
    }

    /// The allocator, shared by memory helpers and the render graph's executor. The null
    /// device has none: memory helpers do not ask it there, and nothing else runs on it.
    pub fn allocator(&self) -> AllocatorGuard<'_> {
        AllocatorGuard(self.allocator.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// The debug-utils device functions, when the extension is there (for the executor's labels).
    pub fn debug_utils(&self) -> Option<&ash::ext::debug_utils::Device> {
        self.debug_device.as_ref()
    }

    /// Whether colour attachments of `format` can blend (`COLOR_ATTACHMENT_BLEND`): not
    /// mandatory for R32_SFLOAT, so the histogram scatter asks. `WHITEOUT_NO_FLOAT32_BLEND=1`
    /// answers no, so that the fallback can be exercised on a device that has it.
    pub fn can_blend(&self, format: vk::Format) -> bool {
        if std::env::var("WHITEOUT_NO_FLOAT32_BLEND").is_ok_and(|v| v == "1") && format == vk::Format::R32_SFLOAT {
            return false;
        }
        if let Some(m) = &self.model {
            return m.can_blend(format);
        }
        // SAFETY: plain query on this instance's physical device.
        let props = unsafe { self.instance.get_physical_device_format_properties(self.physical, format) };
        props.optimal_tiling_features.contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT_BLEND)
    }

    /// Whether `format` (optimal tiling) can be the source and destination of a linearly
    /// filtered blit (mip generation).
    pub fn can_blit_linear(&self, format: vk::Format) -> bool {
        if self.model.is_some() {
            return true;
        }
        // SAFETY: plain query on this instance's physical device.
        let props = unsafe { self.instance.get_physical_device_format_properties(self.physical, format) };
        let need = vk::FormatFeatureFlags::BLIT_SRC | vk::FormatFeatureFlags::BLIT_DST | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
        props.optimal_tiling_features.contains(need)
    }

    /// Whether geometry shaders are available (and turned on: `optional_features` enables them
    /// where the device has them). `WHITEOUT_NO_GEOMETRY_SHADER=1` answers no, so that the
    /// compute fallbacks can be exercised on a device that has them.
    pub fn has_geometry_shader(&self) -> bool {
        if std::env::var("WHITEOUT_NO_GEOMETRY_SHADER").is_ok_and(|v| v == "1") {
            return false;
        }
        if let Some(m) = &self.model {
            return m.geometry_shader;
        }
        // SAFETY: plain query on this instance's physical device.
        let have = unsafe { self.instance.get_physical_device_features(self.physical) };
        have.geometry_shader == vk::TRUE
    }

    /// Whether the graph's passes count their primitives and invocations (pipeline-statistics
    /// queries: `optional_features` turns the feature on where the device has it). Not on the
    /// null device or a compile-only one, which record nothing.
    pub fn has_pipeline_statistics(&self) -> bool {
        self.pipeline_statistics
    }

    /// The driver's `driverInfo` (Vulkan 1.2's `VkPhysicalDeviceDriverProperties`), e.g.
    /// "Mesa 22.3.6 (LLVM 15.0.6)": with the device name, the build a capture's bytes depend
    /// on (`ci/golden/MESA_VERSION` records it). The null device has none.
    pub fn driver_info(&self) -> String {
        if self.model.is_some() {
            return String::new();
        }
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: plain query on this instance's physical device (a Vulkan 1.2 device at least).
        unsafe { self.instance.get_physical_device_properties2(self.physical, &mut props) };
        driver.driver_info_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default()
    }

    /// Nanoseconds per timestamp tick.
    pub fn timestamp_period_ns(&self) -> f64 {
        self.properties.limits.timestamp_period as f64
    }

    /// Gives a Vulkan object a name that RenderDoc and validation messages show.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(du) = &self.debug_device else { return };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
        // SAFETY: the handle belongs to this device; naming is advisory and its failure harmless.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }

    /// Records `f` into a fresh command buffer, submits it, and waits for it to finish.
    pub fn submit_and_wait(&self, label: &str, f: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        if self.is_null() {
            return Ok(());
        }
        let alloc = vk::CommandBufferAllocateInfo::default().command_pool(self.pool).command_buffer_count(1);
        // SAFETY: pool belongs to this device; every object is waited on before it is freed.
        unsafe {
            let cmd = self.device.allocate_command_buffers(&alloc).map_err(vk_err("vkAllocateCommandBuffers"))?[0];
            self.set_name(cmd, label);
            let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            self.device.begin_command_buffer(cmd, &begin).map_err(vk_err("vkBeginCommandBuffer"))?;
            f(cmd);
            self.device.end_command_buffer(cmd).map_err(vk_err("vkEndCommandBuffer"))?;
            let result = self.submit_wait_raw(cmd);
            self.device.free_command_buffers(self.pool, &[cmd]);
            result
        }
    }

    fn submit_wait_raw(&self, cmd: vk::CommandBuffer) -> Result<()> {
        // SAFETY: `cmd` is a fully recorded primary command buffer of this device.
        unsafe {
            let fence = self.device.create_fence(&vk::FenceCreateInfo::default(), None).map_err(vk_err("vkCreateFence"))?;
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
            let r = self
                .device
                .queue_submit2(self.queue, &submit, fence)
                .map_err(vk_err("vkQueueSubmit2"))
                .and_then(|_| self.device.wait_for_fences(&[fence], true, u64::MAX).map_err(vk_err("vkWaitForFences")));
            self.device.destroy_fence(fence, None);
            r
        }
    }

    /// Waits for the device to go idle.
    pub fn wait_idle(&self) -> Result<()> {
        if self.is_null() {
            return Ok(());
        }
        // SAFETY: plain wait on a live device.
        unsafe { self.device.device_wait_idle() }.map_err(vk_err("vkDeviceWaitIdle"))
    }
}

/// The device, and the core features it was created with.
fn create_device(instance: &ash::Instance, sel: &select::Selected, windowed: bool) -> Result<(ash::Device, vk::PhysicalDeviceFeatures)> {
    // SAFETY: `sel.physical` came from this instance.
    let have = unsafe { instance.get_physical_device_features(sel.physical) };
    let features = optional_features(&have);
    let mut f11 = vk::PhysicalDeviceVulkan11Features::default();
    // The 1.3 features by their extension structs, which are valid on 1.3 (as aliases) and on
    // 1.2 with the extensions. maintenance4: glslang may emit LocalSizeId (toolchain notes).
    let mut dynamic_rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
    let mut sync2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
    let mut maintenance4 = vk::PhysicalDeviceMaintenance4Features::default().maintenance4(true);
    let mut extensions = vec![ash::khr::push_descriptor::NAME.as_ptr()];
    let core13 = sel.api >= vk::API_VERSION_1_3;
    if !core13 {
        extensions.extend(select::VK12_EXTENSIONS.iter().map(|e| e.as_ptr()));
    }
    if windowed {
        extensions.push(ash::khr::swapchain::NAME.as_ptr());
    }
    let priorities = [1.0];
    let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(sel.queue_family).queue_priorities(&priorities)];
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&extensions)
        .enabled_features(&features)
        .push_next(&mut f11)
        .push_next(&mut dynamic_rendering)
        .push_next(&mut sync2)
        .push_next(&mut maintenance4);
    // SAFETY: every pointer in `info` outlives this call.
    let device = unsafe { instance.create_device(sel.physical, &info, None) }.map_err(|e| match e {
        vk::Result::ERROR_EXTENSION_NOT_PRESENT | vk::Result::ERROR_FEATURE_NOT_PRESENT => {
            EngineError::NoDevice(format!(" ({} lacks push descriptors, dynamic rendering or synchronization2)", sel.name))
        }
        e => vk_err("vkCreateDevice")(e),
    })?;
    if core13 {
        return Ok((device, features));
    }
    // On a 1.2 device the 1.3 entry points exist only under their KHR names; load those into
    // the 1.3 slots so the rest of the engine calls one API.
    let raw = device.handle();
    // SAFETY: the names are valid C strings; each KHR function has the core signature.
    let device = unsafe {
        ash::Device::load_with(
            |name| {
                let f = instance.get_device_proc_addr(raw, name.as_ptr());
                let f = f.or_else(|| {
                    let khr = CString::new([name.to_bytes(), b"KHR"].concat()).ok()?;
                    instance.get_device_proc_addr(raw, khr.as_ptr())
                });
                f.map_or(std::ptr::null(), |f| f as *const std::ffi::c_void)
            },
            raw,
        )
    };
    Ok((device, features))
}

/// How GPU objects free themselves on `Drop`: the device's functions, the allocator, and
/// whether the device still lives. Dropped after the context's teardown, an object frees
/// nothing (the final validation report already listed it as leaked).
#[derive(Clone)]
pub struct Releaser {
    device: ash::Device,
    allocator: Arc<Mutex<Option<Allocator>>>,
    alive: Arc<AtomicBool>,
    pool: vk::CommandPool,
}

impl Releaser {
    /// What an owner of a graph executor and the frame slot it records into does when dropped:
    /// waits for the slot's last frame, frees the slot, then the executor's transients.
    pub fn free_executor_and_slot<F>(&self, executor: &mut rendergraph::executor::Executor<F>, slot: &super::frames::FrameSlot) {
        self.free_frame_slot(slot);
        self.with(|device, allocator, _| executor.release(device, allocator));
    }

    /// Waits for a frame slot's last submission and frees its fence and command buffer.
    pub fn free_frame_slot(&self, slot: &super::frames::FrameSlot) {
        if !self.alive.load(Ordering::SeqCst) {
            return;
        }
        // SAFETY: the wait guarantees the command buffer and fence are idle; both are forgotten.
        unsafe {
            let _ = self.device.wait_for_fences(&[slot.fence], true, u64::MAX);
            self.device.destroy_fence(slot.fence, None);
            self.device.free_command_buffers(self.pool, &[slot.cmd]);
        }
    }

    /// Runs `f` with the device, the allocator and the command pool while the device lives.
    pub fn with(&self, f: impl FnOnce(&ash::Device, &mut Allocator, vk::CommandPool)) {
        if !self.alive.load(Ordering::SeqCst) {
            return;
        }
        let mut guard = self.allocator.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(a) = guard.as_mut() {
            f(&self.device, a, self.pool);
        }
    }
}

/// The allocator behind the context's lock (see [`Context::allocator`]).
pub struct AllocatorGuard<'a>(std::sync::MutexGuard<'a, Option<Allocator>>);

impl std::ops::Deref for AllocatorGuard<'_> {
    type Target = Allocator;
    fn deref(&self) -> &Allocator {
        self.0.as_ref().expect("the null device has no allocator")
    }
}

impl std::ops::DerefMut for AllocatorGuard<'_> {
    fn deref_mut(&mut self) -> &mut Allocator {
        self.0.as_mut().expect("the null device has no allocator")
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        self.teardown();
    }
}

impl Context {
    fn teardown(&mut self) {
        if self.model.is_some() || self.torn_down {
            return;
        }
        self.torn_down = true;
        // SAFETY: destruction in reverse order of creation after the device is idle; the
        // allocator is dropped before the device it references, and objects still alive
        // after this see `alive == false` and free nothing.
        unsafe {
            // The compile-only device ran nothing (and its null winsys has no queue to wait on).
            if self.compiler.is_none() {
                let _ = self.device.device_wait_idle();
            }
            self.alive.store(false, Ordering::SeqCst);
            self.device.destroy_command_pool(self.pool, None);
            self.owned.get_mut().unwrap_or_else(|p| p.into_inner()).destroy(&self.device);
            let mut allocator = self.allocator.lock().unwrap_or_else(|p| p.into_inner());
            // gpu-allocator's leak report, counted in the final report: every buffer and image
            // must be freed before the context is.
            if let Some(live) = allocator.as_ref().map(|a| a.generate_report().allocations).filter(|l| !l.is_empty()) {
                let names: Vec<&str> = live.iter().take(8).map(|a| a.name.as_str()).collect();
                self.counters.shutdown_error(format!("gpu-allocator: {} allocations still live at shutdown: {}{}", live.len(), names.join(", "), if live.len() > 8 { ", …" } else { "" }));
            }
            *allocator = None;
            drop(allocator);
            self.device.destroy_device(None);
            if let Some(du) = &self.debug_instance {
                du.destroy_debug_utils_messenger(self.messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
