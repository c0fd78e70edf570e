//! Runs a standalone graph (no scene, no window) a number of times and keeps what each run
//! measured: the timestamp probe (`timestamp_check`), the wall probe (`wall_probe`) and the
//! bench's graphs outside scenes. Each run records, submits and waits for its fence, so the
//! next run starts on an idle device.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::{exec_err, Result};
use crate::frame_state::{FrameGraph, FrameState};
use crate::seam::Bound;
use rendergraph::executor::Executor;
use rendergraph::ResourceId;

/// What the runs measured, one entry a run.
#[derive(Clone, Debug, Default)]
pub struct GraphRuns {
    /// The live passes, in plan order (the order of each `pass_ms` row).
    pub names: Vec<String>,
    /// GPU ms of each live pass (timestamp queries).
    pub pass_ms: Vec<Vec<f64>>,
    /// Wall ms from the start of recording to the fence.
    pub wall_ms: Vec<f64>,
    /// Wall ms from the submit to the fence: the device's execution, without the recording.
    pub execute_ms: Vec<f64>,
}

impl GraphRuns {
    /// The GPU ms of the passes whose names satisfy `pick`, summed, one entry a run.
    pub fn picked_ms(&self, pick: &dyn Fn(&str) -> bool) -> Vec<f64> {
        self.pass_ms.iter().map(|ms| self.names.iter().zip(ms).filter(|(n, _)| pick(n)).map(|(_, m)| m).sum()).collect()
    }
}

/// Compiles `g`, binds `binds`, and runs it `runs` times (at least once). Before each run,
/// `before(k)` gives run `k`'s frame state (and may write host-visible inputs: the device is
/// idle then).
pub fn run_graph(ctx: &Context, mut g: FrameGraph, binds: &[(ResourceId, Bound)], runs: u32, before: &mut dyn FnMut(u32) -> Result<FrameState>) -> Result<GraphRuns> {
    let plan = crate::renderer::compile(ctx, &g)?;
    let gpu = ctx.gpu();
    let mut exec: Executor<FrameState> = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).map_err(exec_err)?;
    for (id, b) in binds {
        match *b {
            Bound::Buffer(buffer) => exec.bind_buffer(*id, buffer),
            Bound::Image { image, view } => exec.bind_image(*id, image, view),
        }
    }
    let mut out = GraphRuns { names: exec.pass_names().to_vec(), ..Default::default() };
    let result = ctx.frame_slot("graph-run").and_then(|slot| {
        let mut one = |k: u32| -> Result<()> {
            let state = before(k)?;
            ctx.begin_frame(&slot)?;
            let start = std::time::Instant::now();
            exec.record(&gpu, slot.cmd, &state).map_err(exec_err)?;
            let submitted = std::time::Instant::now();
            ctx.submit_frame(&slot, None, None)?;
            ctx.wait_frame(&slot)?;
            out.wall_ms.push(start.elapsed().as_secs_f64() * 1e3);
            out.execute_ms.push(submitted.elapsed().as_secs_f64() * 1e3);
            out.pass_ms.push(exec.read_pass_ms(&gpu).map_err(exec_err)?.to_vec());
            Ok(())
        };
        let outcome = (0..runs.max(1)).try_for_each(&mut one);
        ctx.destroy_frame_slot(slot);
        outcome
    });
    exec.destroy(&gpu, &mut ctx.allocator());
    result.map(|()| out)
}
