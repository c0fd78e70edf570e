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

/// One graph's wall times (submit → fence) over its runs.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Walls {
    pub median_ms: f64,
    /// The runs' range, max − min: how far one median could sit from another run's.
    pub spread_ms: f64,
}

impl Walls {
    pub fn of(samples: &[f64]) -> Self {
        let (lo, hi) = samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        Walls { median_ms: median(samples), spread_ms: if samples.is_empty() { 0.0 } else { hi - lo } }
    }
}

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
    /// The probe's stated scatter of `per_instance_ms`: the two graphs' run ranges added, over
    /// k (each median lies within its runs' range, so their difference moves by at most that).
    pub scatter_ms: f64,
    /// The difference reached [`MIN_DIFFERENCE_MS`].
    pub measured: bool,
}

impl InstanceWall {
    pub fn new(instances: u32, k: Walls, two_k: Walls) -> Self {
        let diff = two_k.median_ms - k.median_ms;
        let n = instances as f64;
        InstanceWall {
            instances,
            wall_k_ms: k.median_ms,
            wall_2k_ms: two_k.median_ms,
            per_instance_ms: (diff / n).max(0.0),
            scatter_ms: (k.spread_ms + two_k.spread_ms) / n,
            measured: diff >= MIN_DIFFERENCE_MS,
        }
    }
}

/// What builds a graph with `n` instances of the family: the graph and the bindings of its
/// imports.
pub type Build<'a> = dyn Fn(u32) -> Result<(FrameGraph, Vec<(ResourceId, Bound)>)> + 'a;

/// The walls of the graph with `n` instances, `runs` runs.
fn walls(ctx: &Context, state: FrameState, runs: u32, build: &Build, n: u32) -> Result<Walls> {
    let (g, binds) = build(n)?;
    let r = crate::graph_run::run_graph(ctx, g, &binds, runs, &mut |_| Ok(state))?;
    Ok(Walls::of(&r.execute_ms))
}

/// One instance's wall time (`runs` runs of each graph; their medians are read).
pub fn per_instance(ctx: &Context, state: FrameState, runs: u32, build: &Build) -> Result<InstanceWall> {
    grow(&mut |n| walls(ctx, state, runs, build, n))
}

/// The reading at exactly k instances (the k and 2k graphs), whatever its difference.
pub fn at(ctx: &Context, state: FrameState, runs: u32, build: &Build, k: u32) -> Result<InstanceWall> {
    Ok(InstanceWall::new(k, walls(ctx, state, runs, build, k)?, walls(ctx, state, runs, build, 2 * k)?))
}

/// Doubles k from 1 until the difference is measured, the 2k graph's wall reaches
/// [`WALL_CAP_MS`] or k reaches [`MAX_INSTANCES`]; `wall(n)` runs the graph of n instances.
pub fn grow(wall: &mut dyn FnMut(u32) -> Result<Walls>) -> Result<InstanceWall> {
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
    use super::{grow, InstanceWall, Walls, MAX_INSTANCES, MIN_DIFFERENCE_MS, WALL_CAP_MS};

    /// A made-up device: `fixed` ms a run plus `per` ms an instance, each run off by up to
    /// ±`jitter` ms in a fixed pattern of four (so the medians of three runs differ from graph
    /// to graph); three runs a graph.
    fn device(fixed: f64, per: f64, jitter: f64) -> impl FnMut(u32) -> crate::error::Result<Walls> {
        let mut run = 0u32;
        move |n| {
            let runs: Vec<f64> = (0..3)
                .map(|_| {
                    run += 1;
                    fixed + per * n as f64 + jitter * [-1.0, 0.3, 1.0, -0.6][run as usize % 4]
                })
                .collect();
            Ok(Walls::of(&runs))
        }
    }

    #[test]
    fn the_probe_finds_a_known_per_instance_time_within_its_stated_scatter() {
        let mut off = 0.0f64;
        for (fixed, per, jitter) in [(5.0, 0.3, 0.5), (40.0, 7.0, 2.0), (1.0, 0.1, 0.2)] {
            let r = grow(&mut device(fixed, per, jitter)).unwrap();
            assert!(r.measured, "{r:?}");
            assert!((r.per_instance_ms - per).abs() <= r.scatter_ms, "per-instance {per} ms, read {r:?}");
            off = off.max((r.per_instance_ms - per).abs());
            assert!(r.scatter_ms <= 4.0 * jitter / r.instances as f64 + 1e-12, "{r:?}");
            // The first k whose difference reaches the floor: k·per ≥ 50 ms, k/2·per below.
            assert!(r.instances as f64 * per + 2.0 * jitter >= MIN_DIFFERENCE_MS && (r.instances as f64 / 2.0) * per - 2.0 * jitter < MIN_DIFFERENCE_MS, "{r:?}");
        }
        assert!(off > 0.0, "the jitter moved no reading: the scatter went untested");
    }

    #[test]
    fn a_family_that_costs_nothing_is_never_measured() {
        let r = grow(&mut device(5.0, 0.0, 0.5)).unwrap();
        assert!(!r.measured && r.instances == MAX_INSTANCES && r.per_instance_ms <= r.scatter_ms, "{r:?}");
        // A slow device stops at the wall cap, not at MAX_INSTANCES.
        let slow = grow(&mut device(WALL_CAP_MS, 0.0001, 0.0)).unwrap();
        assert!(!slow.measured && slow.wall_2k_ms >= WALL_CAP_MS && slow.instances == 1, "{slow:?}");
    }

    #[test]
    fn a_negative_difference_reads_zero_and_unmeasured() {
        let r = InstanceWall::new(2, Walls { median_ms: 30.0, spread_ms: 1.0 }, Walls { median_ms: 25.0, spread_ms: 1.0 });
        assert!(!r.measured && r.per_instance_ms == 0.0 && r.scatter_ms == 1.0, "{r:?}");
    }

    #[test]
    fn walls_are_the_median_and_the_range_of_the_runs() {
        assert_eq!(Walls::of(&[3.0, 1.0, 2.5]), Walls { median_ms: 2.5, spread_ms: 2.0 });
    }
}
