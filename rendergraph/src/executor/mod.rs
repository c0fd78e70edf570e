//! The executor: the only part of the render graph that touches a device.
//!
//! It creates the plan's transient resources at their alias offsets, then records each frame:
//! one barrier batch per pass boundary, dynamic rendering from the declared attachments, the
//! pass's closure, a timestamp pair, a pipeline-statistics query (where the device counts) and
//! a debug label per pass. After construction, recording a frame does not allocate.
mod barriers;
mod context;
mod requirements;
mod resources;
mod statistics;
mod traffic;

pub use context::{Binding, Clipped, PassContext, Pipeline, MAX_BINDINGS};
pub use requirements::{image_info, DeviceRequirements};
pub use resources::create_view;
pub use statistics::{Drew, PassStatistics};
pub use traffic::PassTraffic;

use crate::{Access, Graph, ImageDesc, LoadOp, Plan, RecordFn, ResourceId};
use ash::vk;
use barriers::BarrierScratch;
use gpu_allocator::vulkan::Allocator;
use resources::Physical;
use std::ffi::CString;

/// Why the executor could not set up or run.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    #[error("Vulkan call {call} failed: {result:?}")]
    Vk { call: &'static str, result: vk::Result },
    #[error("render-graph memory: {0}")]
    Memory(String),
    #[error("imported resource {0:?} was not bound before recording")]
    Unbound(String),
    /// A pass bound a graph resource it did not declare, or declared with another access
    /// (checked in debug builds).
    #[error("pass {pass:?} binds {resource:?} as {bound_as}, but {declared}")]
    Undeclared { pass: String, resource: String, bound_as: &'static str, declared: &'static str },
}

impl ExecError {
    pub(crate) fn vk(call: &'static str) -> impl Fn(vk::Result) -> ExecError {
        move |result| ExecError::Vk { call, result }
    }
}

/// The device functions the executor needs.
#[derive(Clone, Copy)]
pub struct Gpu<'a> {
    pub device: &'a ash::Device,
    pub push_descriptor: &'a ash::khr::push_descriptor::Device,
    pub debug_utils: Option<&'a ash::ext::debug_utils::Device>,
    pub timestamp_period_ns: f64,
    /// Whether the device has `pipelineStatisticsQuery` turned on: each pass then counts its
    /// primitives and invocations ([`Executor::read_pass_statistics`]).
    pub pipeline_statistics: bool,
}

const MAX_COLOR: usize = 8;

pub struct Executor<F = ()> {
    plan: Plan,
    phys: Physical,
    records: Vec<Option<Box<RecordFn<F>>>>,
    labels: Vec<CString>,
    names: Vec<String>,
    /// Resource names, for reporting a binding that does not match its declaration.
    resource_names: Vec<String>,
    descs: Vec<Option<ImageDesc>>,
    buffer_sizes: Vec<u64>,
    imported: Vec<ResourceId>,
    scratch: BarrierScratch,
    query_pool: vk::QueryPool,
    ticks: Vec<u64>,
    pass_ms: Vec<f64>,
    period_ns: f64,
    statistics: statistics::Statistics,
    /// The pipelines each live pass bound in the last recorded frame, first bind first.
    bound: Vec<Vec<vk::Pipeline>>,
}

impl<F> Executor<F> {
    /// Creates the plan's resources and takes the pass closures out of `graph`.
    pub fn new(gpu: &Gpu, allocator: &mut Allocator, graph: &mut Graph<F>, plan: Plan) -> Result<Self, ExecError> {
        Self::within_budget(gpu, allocator, graph, plan, None)
    }

    /// As [`Self::new`], refusing to allocate more than `budget` bytes of transient heaps (an
    /// out-of-memory stand-in for tests and for devices with a memory budget). A failure
    /// part-way frees everything made so far.
    pub fn within_budget(gpu: &Gpu, allocator: &mut Allocator, graph: &mut Graph<F>, plan: Plan, budget: Option<u64>) -> Result<Self, ExecError> {
        let name_object = |raw: u64, ty: vk::ObjectType, name: &str| set_name(gpu, raw, ty, name);
        let mut phys = Physical::new(gpu.device, allocator, graph.declarations(), &plan, budget, &name_object)?;
        let n = plan.resources.len();
        let ids = (0..n as u32).map(ResourceId);
        let descs = ids.clone().map(|id| graph.image_desc(id).cloned()).collect();
        let buffer_sizes = ids.clone().map(|id| graph.buffer_desc(id).map_or(0, |d| d.size)).collect();
        // Imports a live pass uses, and imports no pass uses that the final barriers still move
        // to their final access: both are recorded against the bound handle.
        let finals = &plan.final_barriers;
        let in_final = |id: ResourceId| finals.images.iter().any(|b| b.image == id) || finals.buffers.iter().any(|b| b.buffer == id);
        let imported = ids.filter(|id| graph.is_imported(*id) && (plan.resources[id.0 as usize].live || in_final(*id))).collect();
        let records = plan.passes.iter().map(|p| graph.take_record(p.id)).collect();
        let names: Vec<String> = plan.passes.iter().map(|p| p.name.clone()).collect();
        let resource_names = (0..n as u32).map(|i| graph.resource_name(ResourceId(i)).to_string()).collect();
        let labels = names.iter().map(|n| CString::new(n.replace('\0', " ")).unwrap_or_default()).collect();
        let queries = (2 * plan.passes.len()).max(2) as u32;
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(queries);
        // SAFETY: valid create info; destroyed in `destroy`.
        let query_pool = match unsafe { gpu.device.create_query_pool(&info, None) } {
            Ok(q) => q,
            Err(e) => {
                phys.destroy(gpu.device, allocator);
                return Err(ExecError::vk("vkCreateQueryPool")(e));
            }
        };
        let statistics = match statistics::Statistics::new(gpu, plan.passes.len()) {
            Ok(s) => s,
            Err(e) => {
                // SAFETY: nothing has used the timestamp pool yet.
                unsafe { gpu.device.destroy_query_pool(query_pool, None) };
                phys.destroy(gpu.device, allocator);
                return Err(e);
            }
        };
        Ok(Executor {
            bound: vec![Vec::new(); plan.passes.len()],
            statistics,
            ticks: vec![0; queries as usize],
            pass_ms: vec![0.0; plan.passes.len()],
            plan,
            phys,
            records,
            labels,
            names,
            resource_names,
            descs,
            buffer_sizes,
            imported,
            scratch: BarrierScratch::default(),
            query_pool,
            period_ns: gpu.timestamp_period_ns,
        })
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Binds an imported image (the swapchain image of this frame, a history texture ...).
    pub fn bind_image(&mut self, id: ResourceId, image: vk::Image, view: vk::ImageView) {
        self.phys.images[id.0 as usize] = image;
        self.phys.views[id.0 as usize] = view;
    }

    /// Binds an imported buffer (a readback buffer, persistent history ...).
    pub fn bind_buffer(&mut self, id: ResourceId, buffer: vk::Buffer) {
        self.phys.buffers[id.0 as usize] = buffer;
    }

    /// The image behind a transient id (for tests that inspect aliased memory).
    pub fn image(&self, id: ResourceId) -> vk::Image {
        self.phys.images[id.0 as usize]
    }

    /// The device memory and base offset of alias heap `index`.
    pub fn heap_memory(&self, index: usize) -> Option<(vk::DeviceMemory, u64)> {
        // SAFETY: reading handles of a live allocation.
        self.phys.heap(index).map(|a| unsafe { (a.memory(), a.offset()) })
    }

    fn check_bound(&self) -> Result<(), ExecError> {
        for id in &self.imported {
            let i = id.0 as usize;
            if self.phys.images[i] == vk::Image::null() && self.phys.buffers[i] == vk::Buffer::null() {
                return Err(ExecError::Unbound(format!("resource #{i}")));
            }
        }
        Ok(())
    }

    /// Records the whole frame into `cmd` (which must be recording). `frame` is handed to every
    /// pass closure through [`PassContext::frame`].
    pub fn record(&mut self, gpu: &Gpu, cmd: vk::CommandBuffer, frame: &F) -> Result<(), ExecError> {
        self.check_bound()?;
        let device = gpu.device;
        // SAFETY: `cmd` is recording; the query pool is ours and sized for two queries per pass.
        unsafe { device.cmd_reset_query_pool(cmd, self.query_pool, 0, self.ticks.len() as u32) };
        self.statistics.reset(device, cmd);
        let mut first_violation = None;
        for i in 0..self.plan.passes.len() {
            if let Some(v) = self.record_pass(gpu, cmd, i, frame) {
                first_violation.get_or_insert((i, v));
            }
        }
        self.scratch.record(device, cmd, &self.plan.final_barriers, &self.phys);
        match first_violation {
            None => Ok(()),
            Some((i, v)) => Err(ExecError::Undeclared {
                pass: self.names[i].clone(),
                resource: self.resource_names[v.resource.0 as usize].clone(),
                bound_as: v.bound_as,
                declared: if v.declared { "the pass declared it with another access" } else { "the pass did not declare it" },
            }),
        }
    }

    /// Records pass `i`; returns the first binding that did not match its declarations.
    fn record_pass(&mut self, gpu: &Gpu, cmd: vk::CommandBuffer, i: usize, frame: &F) -> Option<context::Violation> {
        let device = gpu.device;
        if let Some(du) = gpu.debug_utils {
            let label = vk::DebugUtilsLabelEXT::default().label_name(&self.labels[i]);
            // SAFETY: `cmd` is recording; the label string outlives the call.
            unsafe { du.cmd_begin_debug_utils_label(cmd, &label) };
        }
        let pass = &self.plan.passes[i];
        self.scratch.record(device, cmd, &pass.barriers, &self.phys);
        // SAFETY: queries 2i and 2i+1 were reset at the start of this frame.
        unsafe { device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, self.query_pool, 2 * i as u32) };
        self.statistics.begin(device, cmd, i);
        let extent = pass.rendering.as_ref().map(|r| r.extent);
        if let Some(r) = &pass.rendering {
            begin_rendering(device, cmd, r, &self.phys, &self.descs);
        }
        let mut violation = None;
        if let Some(f) = self.records[i].as_mut() {
            let bound = &mut self.bound[i];
            bound.clear();
            let mut ctx = PassContext {
                device,
                push: gpu.push_descriptor,
                cmd,
                phys: &self.phys,
                descs: &self.descs,
                buffer_sizes: &self.buffer_sizes,
                frame,
                extent,
                uses: &pass.uses,
                violation: None,
                drew: Drew::default(),
                bound,
            };
            f(&mut ctx);
            violation = ctx.violation;
            let drew = ctx.drew;
            self.statistics.drew(i, drew);
        }
        // SAFETY: matching end for the rendering begun above; timestamp as for the first one.
        unsafe {
            if pass.rendering.is_some() {
                device.cmd_end_rendering(cmd);
            }
            device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, self.query_pool, 2 * i as u32 + 1);
        }
        self.statistics.end(device, cmd, i);
        if let Some(du) = gpu.debug_utils {
            // SAFETY: closes the label opened above.
            unsafe { du.cmd_end_debug_utils_label(cmd) };
        }
        violation
    }

    /// After the frame's submission has completed: the GPU time of each live pass, in ms, in
    /// execution order, from the timestamp pairs.
    pub fn read_pass_ms(&mut self, gpu: &Gpu) -> Result<&[f64], ExecError> {
        let flags = vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT;
        // SAFETY: the pool's queries were all written by the completed frame.
        unsafe { gpu.device.get_query_pool_results(self.query_pool, 0, &mut self.ticks, flags) }
            .map_err(ExecError::vk("vkGetQueryPoolResults"))?;
        for (i, ms) in self.pass_ms.iter_mut().enumerate() {
            let dt = self.ticks[2 * i + 1].saturating_sub(self.ticks[2 * i]);
            *ms = dt as f64 * self.period_ns * 1e-6;
        }
        Ok(&self.pass_ms)
    }

    /// After the frame's submission has completed: what each live pass made the device do, in
    /// execution order ([`Self::pass_names`]); `None` where the device does not count.
    pub fn read_pass_statistics(&mut self, gpu: &Gpu) -> Result<Option<&[PassStatistics]>, ExecError> {
        self.statistics.read(gpu)
    }

    /// The passes' times as [`Self::read_pass_ms`] last read them (zeros before), in
    /// [`Self::pass_names`] order.
    pub fn pass_ms(&self) -> &[f64] {
        &self.pass_ms
    }

    /// The pipelines each live pass bound in the last recorded frame (first bind first, each
    /// once), in [`Self::pass_names`] order.
    pub fn pass_pipelines(&self) -> &[Vec<vk::Pipeline>] {
        &self.bound
    }

    /// What each live pass declares it reads and writes, in bytes ([`PassTraffic`]), in
    /// [`Self::pass_names`] order.
    pub fn pass_traffic(&self) -> Vec<PassTraffic> {
        traffic::traffic(&self.plan, &self.descs, &self.buffer_sizes)
    }

    /// Names of the live passes, in execution order (matches [`Self::read_pass_ms`]).
    pub fn pass_names(&self) -> &[String] {
        &self.names
    }

    /// Frees everything the executor created. The GPU must be idle.
    pub fn destroy(mut self, gpu: &Gpu, allocator: &mut Allocator) {
        self.release(gpu.device, allocator);
    }

    /// Frees everything the executor created, in place (for owners that free it on `Drop`);
    /// a second call frees nothing. The GPU must be done with the executor's frames.
    pub fn release(&mut self, device: &ash::Device, allocator: &mut Allocator) {
        self.phys.destroy(device, allocator);
        self.statistics.release(device);
        if self.query_pool != vk::QueryPool::null() {
            // SAFETY: the caller waited for the GPU; the pool is forgotten here.
            unsafe { device.destroy_query_pool(self.query_pool, None) };
            self.query_pool = vk::QueryPool::null();
        }
    }
}

fn set_name(gpu: &Gpu, raw: u64, ty: vk::ObjectType, name: &str) {
    let (Some(du), Ok(name)) = (gpu.debug_utils, CString::new(name)) else { return };
    let mut info = vk::DebugUtilsObjectNameInfoEXT::default().object_name(&name);
    info.object_type = ty;
    info.object_handle = raw;
    // SAFETY: `raw` is a live object of this device; naming failures are harmless.
    let _ = unsafe { du.set_debug_utils_object_name(&info) };
}

fn load_op(load: &LoadOp) -> (vk::AttachmentLoadOp, vk::ClearValue) {
    match *load {
        LoadOp::Clear(c) => (vk::AttachmentLoadOp::CLEAR, vk::ClearValue { color: vk::ClearColorValue { float32: c } }),
        LoadOp::ClearDepth(d) => {
            (vk::AttachmentLoadOp::CLEAR, vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: d, stencil: 0 } })
        }
        LoadOp::Load => (vk::AttachmentLoadOp::LOAD, vk::ClearValue::default()),
        LoadOp::DontCare => (vk::AttachmentLoadOp::DONT_CARE, vk::ClearValue::default()),
    }
}

fn begin_rendering(device: &ash::Device, cmd: vk::CommandBuffer, r: &crate::RenderingInfo, phys: &Physical, descs: &[Option<ImageDesc>]) {
    let mut colors = [vk::RenderingAttachmentInfo::default(); MAX_COLOR];
    let n = r.color.len().min(MAX_COLOR);
    for (slot, a) in colors.iter_mut().zip(&r.color) {
        let (load, clear) = load_op(&a.load);
        *slot = vk::RenderingAttachmentInfo::default()
            .image_view(phys.views[a.image.0 as usize])
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(load)
            .store_op(a.store)
            .clear_value(clear);
        if let Some(target) = a.resolve {
            *slot = slot
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(phys.views[target.0 as usize])
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
    }
    let depth = r.depth.as_ref().map(|d| {
        let (load, clear) = load_op(&d.load);
        let access = if d.read_only { Access::DepthAttachmentRead } else { Access::DepthAttachmentWrite };
        let aspect = descs[d.image.0 as usize].as_ref().map_or(vk::ImageAspectFlags::DEPTH, |x| x.aspect());
        let layout = access.image_layout(aspect);
        vk::RenderingAttachmentInfo::default()
            .image_view(phys.views[d.image.0 as usize])
            .image_layout(layout)
            .load_op(load)
            .store_op(d.store)
            .clear_value(clear)
    });
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: r.extent };
    let mut info = vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&colors[..n]);
    if let Some(d) = depth.as_ref() {
        info = info.depth_attachment(d);
    }
    let viewport = vk::Viewport { x: 0.0, y: 0.0, width: r.extent.width as f32, height: r.extent.height as f32, min_depth: 0.0, max_depth: 1.0 };
    // SAFETY: the attachments are bound and transitioned to the layouts named above.
    unsafe {
        device.cmd_begin_rendering(cmd, &info);
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[area]);
    }
}
