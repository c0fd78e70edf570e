//! Owns a compiled frame graph and its executor, and runs frames through it.
#![deny(unsafe_code)]
use crate::context::{Context, FrameSlot};
use crate::error::{exec_err, Result};
use crate::frame::{Outputs, Target, Views};
use crate::frame_state::FrameState;
pub use crate::objects::SceneObjects;
use rendergraph::executor::Executor;
use rendergraph::{Plan, PlanCache, PlanSummary};

/// A frame graph made ready to execute. Frees its executor (transients, query pool) and its
/// frame slot on `Drop`, after waiting for the slot's last frame.
pub struct Renderer {
    pub executor: Executor<FrameState>,
    pub outputs: Outputs,
    pub summary: PlanSummary,
    pub dot: String,
    pub slot: FrameSlot,
    releaser: Option<crate::context::Releaser>,
}

impl Drop for Renderer {
    fn drop(&mut self) {
        if let Some(r) = self.releaser.take() {
            r.free_executor_and_slot(&mut self.executor, &self.slot);
        }
    }
}

/// Compiles a graph against the real device's memory requirements.
pub fn compile<F>(ctx: &Context, graph: &rendergraph::Graph<F>) -> Result<Plan> {
    Ok(graph.compile(ctx.requirements().as_ref())?)
}

impl Renderer {
    /// Builds the scene's graph for `target` and makes it executable. `cache` skips compiling
    /// when a graph of the same shape was compiled before (a window resized back, say).
    pub fn new(ctx: &Context, objects: &SceneObjects, target: Target, views: Views, size: (u32, u32), cache: &mut PlanCache) -> Result<Self> {
        Self::in_slot(ctx, objects, target, views, size, cache, 0)
    }

    /// As [`Self::new`], for in-flight slot `slot`: the graph reads that slot's per-frame
    /// buffers, and the renderer has its own transients, command buffer and fence, so it can
    /// record while another slot's frame still runs.
    pub fn in_slot(ctx: &Context, objects: &SceneObjects, target: Target, views: Views, size: (u32, u32), cache: &mut PlanCache, slot: usize) -> Result<Self> {
        let (mut graph, outputs) = crate::frame::build(objects, target, views, size.0, size.1, slot);
        let plan = cache.get_or_compile(&graph, ctx.requirements().as_ref())?.clone();
        let summary = plan.summary();
        let dot = graph.to_dot(&plan);
        let mut executor = Executor::new(&ctx.gpu(), &mut ctx.allocator(), &mut graph, plan).map_err(exec_err)?;
        objects.bind_static(&mut executor, &outputs);
        match ctx.frame_slot(&format!("frame[{slot}]")) {
            Ok(fs) => Ok(Renderer { executor, outputs, summary, dot, slot: fs, releaser: ctx.releaser() }),
            Err(e) => {
                executor.destroy(&ctx.gpu(), &mut ctx.allocator());
                Err(e)
            }
        }
    }

    /// Records the frame into the slot's command buffer (already begun).
    pub fn record(&mut self, ctx: &Context, state: &FrameState) -> Result<()> {
        self.executor.record(&ctx.gpu(), self.slot.cmd, state).map_err(exec_err)
    }

    /// Frees it now (what dropping it does).
    pub fn destroy(self, _ctx: &Context) {
        drop(self);
    }
}
