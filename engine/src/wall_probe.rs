//! A pass's time from the wall clock, for devices whose timestamps do not measure passes
//! (llvmpipe: `timestamp_check`). The same graph is built holding k and 2k instances of a
//! pass family, and `(wall(2k) − wall(k)) / k` is one instance's time: the difference cancels
//! what every run pays once (submit, fence wait, the graph's other passes). Walls run from
//! the submit to the fence, so the executor's recording is not in them. An instance is the
//! family's passes as the graph schedules them, their barriers included.
//!
//! k doubles from 1 until the difference reaches [`MIN_DIFFERENCE_MS`] (well above the
//! run-to-run scatter of a whole-graph wall time here, about a millisecond), the 2k graph's
//! wall reaches [`WALL_CAP_MS`], or k reaches [`MAX_INSTANCES`].
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::Result;
use crate::frame_state::{FrameGraph, FrameState};
use crate::seam::Bound;
use crate::stats::median;
use crate::memory::Image;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport, ImageHandle, ImageImport, PassKind, ResourceId, Stage};
use serde::Serialize;

/// The wall difference (ms) taken as a measurement.
pub const MIN_DIFFERENCE_MS: f64 = 50.0;
/// The 2k graph's wall (ms) past which k stops growing.
pub const WALL_CAP_MS: f64 = 2000.0;
/// The most instances of the k graph.
pub const MAX_INSTANCES: u32 = 1024;

/// One family's reading.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct InstanceWall {
    /// k: instances in the smaller graph.
    pub instances: u32,
    /// Median walls (submit → fence) of the k and 2k graphs.
    pub wall_k_ms: f64,
    pub wall_2k_ms: f64,
    /// `(wall_2k − wall_k) / k`; 0 where the difference was not positive.
    pub per_instance_ms: f64,
    /// The difference reached [`MIN_DIFFERENCE_MS`].
    pub measured: bool,
}

impl InstanceWall {
    fn new(instances: u32, wall_k_ms: f64, wall_2k_ms: f64) -> Self {
        let diff = wall_2k_ms - wall_k_ms;
        InstanceWall { instances, wall_k_ms, wall_2k_ms, per_instance_ms: (diff / instances as f64).max(0.0), measured: diff >= MIN_DIFFERENCE_MS }
    }
}

/// What builds a graph with `n` instances of the family: the graph and the bindings of its
/// imports.
pub type Build<'a> = dyn Fn(u32) -> Result<(FrameGraph, Vec<(ResourceId, Bound)>)> + 'a;

/// One instance's wall time (`runs` runs of each graph; their medians are read).
pub fn per_instance(ctx: &Context, state: FrameState, runs: u32, build: &Build) -> Result<InstanceWall> {
    let wall = |n: u32| -> Result<f64> {
        let (g, binds) = build(n)?;
        let r = crate::graph_run::run_graph(ctx, g, &binds, runs, &mut |_| Ok(state))?;
        Ok(median(&r.execute_ms))
    };
    let mut k = 1;
    loop {
        let reading = InstanceWall::new(k, wall(k)?, wall(2 * k)?);
        if reading.measured || reading.wall_2k_ms >= WALL_CAP_MS || k >= MAX_INSTANCES {
            return Ok(reading);
        }
        k *= 2;
    }
}

/// Keeps `outputs` live: one pass (it records nothing) reads them all and writes `sink`, an
/// exported buffer of the caller's (4 bytes or more). Without it the graph culls instances
/// whose results nobody reads.
pub fn keep(g: &mut FrameGraph, outputs: &[BufferHandle], sink: ash::vk::Buffer) -> (ResourceId, Bound) {
    let import = BufferImport { initial: None, final_access: Access::StorageWrite(Stage::Compute), read_only: false };
    let mut h = g.import_buffer("wall_probe_sink", BufferDesc { size: 4, usage: ash::vk::BufferUsageFlags::empty() }, import);
    let mut pass = g.add_pass("wall_probe_keep", PassKind::Compute);
    for o in outputs {
        pass.read_buffer(o, Access::StorageRead(Stage::Compute));
    }
    pass.write_buffer(&mut h, Access::StorageWrite(Stage::Compute));
    pass.record(|_| {});
    g.export_buffer(&h);
    (h.id(), Bound::Buffer(sink))
}

/// Imports `image` (an image of the caller's, held in `held` before and after the graph) read
/// only, with its binding.
pub fn import_input(g: &mut FrameGraph, name: &str, image: &Image, held: Access) -> (ImageHandle, (ResourceId, Bound)) {
    let h = g.import_image(name, image.desc.clone(), ImageImport { initial: Some(held), final_access: held, read_only: true });
    let id = h.id();
    (h, (id, Bound::Image { image: image.image, view: image.view }))
}

/// The yardstick family: `n` copies of `src` (held in `held`) into `dst` (same description,
/// TRANSFER_DST). Each copy waits for the one before it (they write the same image).
pub fn copies(src: &Image, held: Access, dst: &Image, n: u32) -> (FrameGraph, Vec<(ResourceId, Bound)>) {
    let mut g = FrameGraph::typed();
    let (input, bind) = import_input(&mut g, "wall_probe_input", src, held);
    let import = ImageImport { initial: None, final_access: Access::TransferDst, read_only: false };
    let mut target = g.import_image("wall_probe_copy", dst.desc.clone(), import);
    for _ in 0..n {
        crate::display::add_image_copy(&mut g, "copy_reference", &input, &mut target);
    }
    g.export_image(&target);
    (g, vec![bind, (target.id(), Bound::Image { image: dst.image, view: dst.view })])
}

#[cfg(test)]
mod tests {
    use super::{InstanceWall, MIN_DIFFERENCE_MS};

    #[test]
    fn an_instance_is_the_difference_over_k_and_is_measured_only_above_the_floor() {
        let r = InstanceWall::new(4, 10.0, 10.0 + 2.0 * MIN_DIFFERENCE_MS);
        assert!(r.measured && (r.per_instance_ms - MIN_DIFFERENCE_MS / 2.0).abs() < 1e-12, "{r:?}");
        let small = InstanceWall::new(4, 10.0, 10.0 + 0.5 * MIN_DIFFERENCE_MS);
        assert!(!small.measured, "{small:?}");
        let negative = InstanceWall::new(2, 30.0, 25.0);
        assert!(!negative.measured && negative.per_instance_ms == 0.0, "{negative:?}");
    }
}
