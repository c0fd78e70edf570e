//! The bench's copy-ratio targets (histogram ≤ 3×, `sh_project` ≤ 2× a same-run copy of their
//! input) where this device's timestamps do not measure passes: both sides timed by the wall
//! probe (`whiteout_engine::wall_probe`), a family of k and of 2k instances a graph.
use anyhow::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use whiteout_engine::context::Context;
use whiteout_engine::frame_state::{FrameGraph, FrameParams};
use whiteout_engine::memory::{Buffer, Image};
use whiteout_engine::seam::Bound;
use whiteout_engine::wall_probe::{self, InstanceWall};
use rendergraph::{Access, BufferHandle, ImageHandle, ResourceId};

/// A family's and the copy's per-instance wall times.
pub(crate) struct WallRatio {
    pub family: InstanceWall,
    pub copy: InstanceWall,
}

impl WallRatio {
    pub fn ratio(&self) -> f64 {
        self.family.per_instance_ms / self.copy.per_instance_ms.max(1e-9)
    }

    /// The note's clause: both times, the ratio and the verdict against `target`.
    pub fn clause(&self, target: f64) -> String {
        let (f, c) = (&self.family, &self.copy);
        let verdict = match (f.measured && c.measured, self.ratio() <= target) {
            (false, _) => format!("not measured: a wall difference stayed under {} ms", wall_probe::MIN_DIFFERENCE_MS),
            (true, true) => "met".into(),
            (true, false) => "not met".into(),
        };
        format!(
            "by wall time (graphs of k and 2k instances, submit → fence; k = {} and {}): {:.3} ms / {:.3} ms an instance = {:.2}× (target ≤ {target}×: {verdict})",
            f.instances,
            c.instances,
            f.per_instance_ms,
            c.per_instance_ms,
            self.ratio()
        )
    }
}

/// What one family instance adds to a graph that imported the input as `input`: its output.
pub(crate) type Instance<'a> = dyn Fn(&mut FrameGraph, &ImageHandle) -> BufferHandle + 'a;

/// Times `instance` over `src` (held in `held` outside the graphs) against copies of `src`.
pub(crate) fn measure(ctx: &Context, src: &Image, held: Access, params: FrameParams, runs: u32, instance: &Instance) -> Result<WallRatio> {
    // SAMPLED: an image view needs a usage that views serve; nothing samples it.
    let dst = Image::new(ctx, "wall_probe_copy", &src.desc, vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED)?;
    let sink = Buffer::new(ctx, "wall_probe_sink", 4, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly);
    let result = sink.map_err(anyhow::Error::from).and_then(|sink| {
        let state = params.into();
        let family = |n: u32| -> whiteout_engine::error::Result<(FrameGraph, Vec<(ResourceId, Bound)>)> {
            let mut g = FrameGraph::typed();
            let (input, bind) = wall_probe::import_input(&mut g, "wall_probe_input", src, held);
            let outputs: Vec<BufferHandle> = (0..n).map(|_| instance(&mut g, &input)).collect();
            let keep = wall_probe::keep(&mut g, &outputs, sink.buffer);
            Ok((g, vec![bind, keep]))
        };
        let measured = wall_probe::per_instance(ctx, state, runs, &family).and_then(|family| {
            let copy = wall_probe::per_instance(ctx, state, runs, &|n| Ok(wall_probe::copies(src, held, &dst, n)))?;
            Ok(WallRatio { family, copy })
        });
        sink.destroy(ctx);
        Ok(measured?)
    });
    dst.destroy(ctx);
    result
}
