//! Whether this device's timestamps measure a pass's work: "one pass drawn twice must read
//! about twice". Two probe graphs, each a pass doing a fixed amount of work and a pass doing
//! exactly twice that: a full-target triangle drawn n and 2n times (`drawn_once`,
//! `drawn_twice`), and a compute shader over a grid of workgroups and twice that grid
//! (`dispatched_once`, `dispatched_twice`). Where timestamps hold, the second pass of each pair
//! reads about twice the first, and `whiteout bench --frame` reports per-pass times; where
//! they do not, it reports the frame's wall time only.
//!
//! llvmpipe (Mesa 22.3, measured here) fails both pairs: it bins draws and rasterizes them
//! after their closing timestamps (the draw pair read 8.0 ms and 2.1 ms), and its timestamps
//! around dispatches read ~0.05 ms while the run's wall time grew 4× with each 4× of work, to
//! 1.4 s.
//!
//! The work grows ×4 from a small start until the single pass reads [`MIN_MS`] (a reading
//! well above the timestamp's resolution and the pass's fixed cost), a run's wall time reaches
//! [`WALL_CAP_MS`] (a device whose timestamps read ~0 would otherwise grow the work without
//! end) or the work its largest.
#![deny(unsafe_code)]
use crate::context::{additive_blend, Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame::FrameParams;
use crate::frame_state::{FrameGraph, FrameState};
use crate::memory::{Buffer, Image};
use ash::vk;
use gpu_allocator::MemoryLocation;
use crate::seam::Bound;
use crate::stats::median;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferImport, ImageDesc, ImageImport, LoadOp, PassKind, Stage};
use serde::Serialize;

/// A pair reads "about twice" when the double pass takes this many times the single one.
pub const TRUSTED: std::ops::RangeInclusive<f64> = 1.6..=2.4;
/// The single pass's reading (ms) taken as a measurement.
pub const MIN_MS: f64 = 1.0;
/// The wall time (ms) of one probe run past which the work stops growing.
pub const WALL_CAP_MS: f64 = 400.0;
/// The draw target's side (texels).
const SIDE: u32 = 256;
/// Compute: workgroups along x (the grid's y grows past it).
const GRID_X: u32 = 4096;
const TARGET_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// One pair's medians over the runs.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct PairReading {
    /// Draws: instances of the single pass; dispatches: its workgroups.
    pub work: u64,
    pub once_ms: f64,
    pub twice_ms: f64,
    /// twice / once (0 when the single pass read 0).
    pub ratio: f64,
    /// The single pass read at least [`MIN_MS`] and the ratio is within [`TRUSTED`].
    pub trusted: bool,
}

impl PairReading {
    fn new(work: u64, once_ms: f64, twice_ms: f64) -> Self {
        let ratio = if once_ms > 0.0 { twice_ms / once_ms } else { 0.0 };
        PairReading { work, once_ms, twice_ms, ratio, trusted: once_ms >= MIN_MS && TRUSTED.contains(&ratio) }
    }
}

/// The check's verdicts, with the device that gave them.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TimestampCheck {
    pub device: String,
    pub draw: PairReading,
    pub dispatch: PairReading,
}

struct Probe {
    draw: Pipeline,
    dispatch: Pipeline,
    target: Image,
    sink: Buffer,
}

impl Probe {
    fn new(ctx: &Context) -> Result<Self> {
        let gd = GraphicsDesc {
            color_formats: &[TARGET_FORMAT],
            blend: Some(additive_blend(vk::ColorComponentFlags::RGBA)),
            ..GraphicsDesc::new(whiteout_spirv::get("debug/timestamp_probe.vert")?, whiteout_spirv::get("debug/timestamp_probe.frag")?)
        };
        let draw = ctx.graphics_pipeline("timestamp_probe_draw", &gd)?;
        let slots = [SlotDesc { binding: 0, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE }];
        let dispatch = ctx.compute_pipeline("timestamp_probe_dispatch", whiteout_spirv::get("debug/timestamp_probe.comp")?, &slots, 0)?;
        let target = Image::new(ctx, "timestamp_probe_target", &ImageDesc::new_2d(TARGET_FORMAT, SIDE, SIDE), vk::ImageUsageFlags::COLOR_ATTACHMENT)?;
        let sink = Buffer::new(ctx, "timestamp_probe_sink", 256, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly)?;
        Ok(Probe { draw, dispatch, target, sink })
    }

    /// The probe graph of one pair at `work` (draws: instances; dispatches: workgroups), the
    /// pair alone: on llvmpipe a dispatch between draws is timed into the draws' passes.
    fn graph(&self, pair: Pair, work: u64) -> (FrameGraph, rendergraph::ResourceId) {
        let mut g = FrameGraph::typed();
        let [once, twice] = pair.passes();
        let id = match pair {
            Pair::Draw => {
                let import = ImageImport { initial: None, final_access: Access::ColorAttachmentWrite, read_only: false };
                let mut target = g.import_image("timestamp_probe_target", self.target.desc.clone(), import);
                let n = work as u32;
                for (name, n, load) in [(once, n, LoadOp::Clear([0.0; 4])), (twice, 2 * n, LoadOp::Load)] {
                    let pipeline = self.draw;
                    let mut pass = g.add_pass(name, PassKind::Raster);
                    pass.color_attachment(&mut target, load);
                    pass.record(move |c| {
                        c.bind_pipeline(&pipeline);
                        c.draw(3, n);
                    });
                }
                g.export_image(&target);
                target.id()
            }
            Pair::Dispatch => {
                let import = BufferImport { initial: None, final_access: Access::StorageWrite(Stage::Compute), read_only: false };
                let mut sink = g.import_buffer("timestamp_probe_sink", BufferDesc { size: 256, usage: vk::BufferUsageFlags::empty() }, import);
                let (x, y) = grid(work);
                for (name, y) in [(once, y), (twice, 2 * y)] {
                    let (pipeline, buffer) = (self.dispatch, sink.id());
                    let mut pass = g.add_pass(name, PassKind::Compute);
                    pass.write_buffer(&mut sink, Access::StorageWrite(Stage::Compute));
                    pass.record(move |c| {
                        c.bind_pipeline(&pipeline);
                        c.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer }]);
                        c.dispatch(x, y, 1);
                    });
                }
                g.export_buffer(&sink);
                sink.id()
            }
        };
        (g, id)
    }

    /// Runs `pair`'s graph `runs` times: the two passes' median ms and the median wall ms.
    fn run(&self, ctx: &Context, pair: Pair, work: u64, runs: u32) -> Result<([f64; 2], f64)> {
        let (g, id) = self.graph(pair, work);
        let bound = match pair {
            Pair::Draw => Bound::Image { image: self.target.image, view: self.target.view },
            Pair::Dispatch => Bound::Buffer(self.sink.buffer),
        };
        let state: FrameState = FrameParams { width: SIDE, height: SIDE, ..Default::default() }.into();
        let r = crate::graph_run::run_graph(ctx, g, &[(id, bound)], runs, &mut |_| Ok(state))?;
        let [once, twice] = pair.passes().map(|name| median(&r.picked_ms(&|n| n == name)));
        Ok(([once, twice], median(&r.wall_ms)))
    }

    fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.draw);
        ctx.release_pipeline(&self.dispatch);
        self.target.destroy(ctx);
        self.sink.destroy(ctx);
    }
}

/// `groups` workgroups as a grid: up to [`GRID_X`] along x, the rest along y.
fn grid(groups: u64) -> (u32, u32) {
    let x = groups.min(GRID_X as u64) as u32;
    (x, groups.div_ceil(x as u64) as u32)
}

/// The two pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pair {
    Draw,
    Dispatch,
}

impl Pair {
    fn passes(self) -> [&'static str; 2] {
        match self {
            Pair::Draw => ["drawn_once", "drawn_twice"],
            Pair::Dispatch => ["dispatched_once", "dispatched_twice"],
        }
    }

    /// The first work and the largest: 1 … 2^20 instances; 16 … 4096 × 4096 workgroups (the
    /// double pass's grid stays within the 65535 a side every device allows).
    fn range(self) -> (u64, u64) {
        match self {
            Pair::Draw => (1, 1 << 20),
            Pair::Dispatch => (16, GRID_X as u64 * GRID_X as u64),
        }
    }
}

/// Runs the check (`runs` frames a work level; their medians are read).
pub fn check(ctx: &Context, runs: u32) -> Result<TimestampCheck> {
    let probe = Probe::new(ctx)?;
    let read = |pair: Pair| grow(pair.range(), &mut |work| probe.run(ctx, pair, work, runs));
    let result = read(Pair::Draw).and_then(|d| Ok((d, read(Pair::Dispatch)?)));
    probe.destroy(ctx);
    let (draw, dispatch) = result?;
    Ok(TimestampCheck { device: ctx.device_name.clone(), draw, dispatch })
}

/// Grows the work ×4 from `range`'s first until its single pass reads [`MIN_MS`], a run's wall
/// time reaches [`WALL_CAP_MS`] or the work its largest; the reading at that work. `read(work)`
/// gives the two passes' median ms and the median wall ms.
fn grow((mut work, max): (u64, u64), read: &mut dyn FnMut(u64) -> Result<([f64; 2], f64)>) -> Result<PairReading> {
    loop {
        let ([once, twice], wall) = read(work)?;
        if once >= MIN_MS || wall >= WALL_CAP_MS || work >= max {
            return Ok(PairReading::new(work, once, twice));
        }
        work *= 4;
    }
}

#[cfg(test)]
mod tests {
    use super::{grow, PairReading, MIN_MS, WALL_CAP_MS};

    /// Made-up devices, as `read(work)` sees them: the two passes' ms and the run's wall ms.
    /// Where timestamps hold, each pass reads its work (`ms` a unit) plus a fixed cost.
    fn honest(ms: f64, fixed: f64) -> impl FnMut(u64) -> crate::error::Result<([f64; 2], f64)> {
        move |w| {
            let (once, twice) = (fixed + ms * w as f64, fixed + 2.0 * ms * w as f64);
            Ok(([once, twice], once + twice + 0.2))
        }
    }

    #[test]
    fn timestamps_that_measure_the_work_are_trusted() {
        for (ms, fixed) in [(1e-3, 0.0), (0.02, 0.05), (2.0, 0.0)] {
            let r = grow((16, 1 << 24), &mut honest(ms, fixed)).unwrap();
            assert!(r.trusted && r.once_ms >= MIN_MS, "{ms} ms a unit: {r:?}");
            // The first work (16 · 4^i) whose single pass reads MIN_MS.
            assert!(r.work == 16 || fixed + ms * ((r.work / 4) as f64) < MIN_MS, "{r:?}");
        }
    }

    #[test]
    fn timestamps_that_do_not_measure_the_work_are_not_trusted() {
        // llvmpipe's dispatches: ~0.05 ms whatever the work, while the wall grows with it.
        let r = grow((16, 1 << 24), &mut |w| Ok(([0.05, 0.05], 1e-3 * w as f64))).unwrap();
        assert!(!r.trusted && r.once_ms < MIN_MS, "{r:?}");
        assert!(1e-3 * r.work as f64 >= WALL_CAP_MS && 1e-3 * ((r.work / 4) as f64) < WALL_CAP_MS, "stops at the wall cap: {r:?}");
        // llvmpipe's draws: rasterized after the closing timestamp, so the double pass reads
        // less than the single one (8.0 and 2.1 ms measured).
        let r = grow((1, 1 << 20), &mut |w| Ok(([8.0, 2.1], 10.0 + w as f64))).unwrap();
        assert!(!r.trusted && r.work == 1, "{r:?}");
        // Reading a fixed cost only: twice ≈ once.
        let r = grow((16, 1 << 24), &mut honest(0.0, 3.0)).unwrap();
        assert!(!r.trusted, "{r:?}");
        // A device with nothing to read at the largest work.
        let r = grow((16, 256), &mut |_| Ok(([0.0, 0.0], 1.0))).unwrap();
        assert!(!r.trusted && r.work == 256 && r.ratio == 0.0, "{r:?}");
    }

    #[test]
    fn a_pair_is_trusted_only_when_the_single_pass_reads_enough_and_the_double_about_twice() {
        assert!(PairReading::new(4, 2.0, 4.1).trusted);
        assert!(!PairReading::new(4, 2.0, 2.1).trusted, "1.05×: the double pass did not read twice");
        assert!(!PairReading::new(4, 8.0, 2.1).trusted, "0.26× (llvmpipe's draws)");
        assert!(!PairReading::new(4, 0.5 * MIN_MS, MIN_MS).trusted, "2× of a reading below MIN_MS is not a measurement");
        let zero = PairReading::new(4, 0.0, 0.0);
        assert!(!zero.trusted && zero.ratio == 0.0, "{zero:?}");
    }
}
