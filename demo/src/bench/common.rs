//! What every bench file shares: the registry's types (`Group`, `Knob`, `Setup`, `Output`),
//! a row and its timing, the checks that a row's passes ran, the tone-map runner the tone and
//! Ward rows time, the wall probe of the copy-ratio targets, and the frame comparisons.
//!
//! This is the bench's one leaf: it imports nothing else of `crate` (no `crate::`, no
//! `super::`), and the group files import only it, so the bench has no import circle
//! (`demo/tests/bench_modules.rs` holds both).
use anyhow::{Context as _, Result};
use ash::vk;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::Context;
use whiteout_engine::frame::FrameParams;
use whiteout_engine::scene::{Scene, ToneOperator};
use whiteout_engine::stats::{median, quantile, Stats};
use whiteout_engine::timestamp_check::TimestampCheck;
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun, ToneRunner};
use whiteout_engine::techniques::tonemap::{ShotTone, Tonemap};

/// One knob group of `whiteout bench`, registered by one line in `bench::GROUPS`.
pub(crate) struct Group {
    /// The progress bar's label while the group runs.
    pub name: &'static str,
    /// The words that select it: `--filter F` runs the groups with a word containing F.
    pub words: &'static [&'static str],
    /// Every knob its rows carry, with its technique and reference; a row whose knob no group
    /// lists is an error, so a new row cannot go out unlabelled.
    pub knobs: &'static [Knob],
    pub run: fn(&Setup) -> Result<Output>,
}

/// A knob: the technique module it belongs to (bench.csv's `technique`, the plot's panel) and
/// what its error is measured against: `f64 twin`, `fp32 render`, `1024-ray`, or `none` with
/// the reason.
pub(crate) struct Knob {
    pub name: &'static str,
    pub technique: &'static str,
    pub reference: &'static str,
}

/// What a group measures with: the device and the command line's settings.
pub(crate) struct Setup<'a> {
    pub ctx: &'a Context,
    pub width: u32,
    pub height: u32,
    /// Frames per configuration (`--runs`).
    pub runs: u32,
    /// Whether the timestamp check found that this device's timestamps measure passes.
    pub stamps_trusted: bool,
}

/// A group's rows and the notes bench.md lists under the table.
#[derive(Default)]
pub(crate) struct Output {
    pub rows: Vec<Row>,
    pub notes: Vec<String>,
}

pub(crate) struct Row {
    pub knob: &'static str,
    pub value: String,
    pub error: f64,
    pub metric: String,
    pub time: Timing,
    /// Whether `value` is what the engine uses when a scene leaves the knob out
    /// (`scene::defaults` and the knobs' `Default`s); the plot marks it.
    pub default: bool,
}

/// A row's time over its runs: the GPU time of the passes it measures (median and 90th
/// percentile of the per-run sums, from timestamp queries) and the wall time of each whole run
/// of the graph that holds them (host: recording → fence signalled; the figure that holds on
/// llvmpipe, whose draw timestamps do not measure the draws).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Timing {
    pub gpu_median: f64,
    pub gpu_p90: f64,
    pub wall_median: f64,
}

impl Timing {
    pub fn of(gpu: &[f64], wall: &[f64]) -> Self {
        Timing { gpu_median: median(gpu), gpu_p90: quantile(gpu, 0.9), wall_median: median(wall) }
    }

    /// A capture's time for the passes named by `pick`, summed frame by frame; none ran: an
    /// error.
    pub fn of_capture(stats: &Stats, pick: &dyn Fn(&str) -> bool, what: &str) -> Result<Self> {
        Ok(Timing::of(&pass_samples(stats, pick, what)?, &stats.frame_wall_samples))
    }
}

/// Runs `f`, returning its result and its wall time in ms.
pub(crate) fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = std::time::Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64() * 1e3)
}

/// A bench row's time comes from passes that ran: none of `names` matching is an error (the
/// graph culled or renamed the pass), not a 0 ms row.
pub(crate) fn require_passes(names: &[String], pick: &dyn Fn(&str) -> bool, what: &str) -> Result<()> {
    if names.iter().any(|n| pick(n)) {
        return Ok(());
    }
    anyhow::bail!("bench: the pass this row times did not run in {what} (live passes: {})", names.join(", "))
}

/// A capture's GPU ms per frame for the passes named by `pick`, summed; none ran: an error.
pub(crate) fn pass_samples(stats: &Stats, pick: &dyn Fn(&str) -> bool, what: &str) -> Result<Vec<f64>> {
    let names: Vec<String> = stats.pass_gpu_samples.keys().cloned().collect();
    require_passes(&names, pick, what)?;
    let mut sums = vec![0.0; stats.frame_wall_samples.len()];
    for (_, samples) in stats.pass_gpu_samples.iter().filter(|(k, _)| pick(k)) {
        for (s, v) in sums.iter_mut().zip(samples) {
            *s += v;
        }
    }
    Ok(sums)
}

/// A pass-time target's verdict: met or not, or not measurable where the timestamp check
/// found that this device's timestamps do not measure passes.
pub(crate) fn target_verdict(met: bool, stamps_trusted: bool) -> &'static str {
    match (stamps_trusted, met) {
        (false, _) => "not measurable here: this device's timestamps do not measure passes (timestamp check)",
        (true, true) => "met",
        (true, false) => "not met",
    }
}

/// What the timestamp check found, for bench.md and frame.md: a line, and whether both pairs
/// held.
pub(crate) fn stamps_line(s: &TimestampCheck) -> (String, bool) {
    let trusted = s.draw.trusted && s.dispatch.trusted;
    let verdict = if trusted { "they measure passes" } else { "they do not measure passes here, so the wall time is the figure that holds" };
    let line = format!(
        "Timestamp check on {}: a pass doing twice another's work read {:.2}× as draws and {:.2}× as dispatches (about 2× expected): {verdict}.",
        s.device, s.draw.ratio, s.dispatch.ratio
    );
    (line, trusted)
}

/// `demo/scenes/`, the built-in scenes.
pub(crate) fn scenes_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// A built-in scene, by file name.
pub(crate) fn scene_path(file: &str) -> std::path::PathBuf {
    scenes_dir().join(file)
}

/// Built-in scene `file` with `edit` applied, rendered `frames` frames at `w`×`h`: its sRGB
/// pixels and the capture's stats.
pub(crate) fn render_scene(ctx: &Context, (w, h): (u32, u32), file: &str, frames: u32, edit: impl FnOnce(&mut Scene)) -> Result<(Vec<u8>, Stats)> {
    let mut scene = Scene::load(&scene_path(file))?;
    edit(&mut scene);
    let (f, stats) = render_frames(ctx, &CaptureRequest { frames, ..CaptureRequest::new(scene, w, h) })?;
    Ok((f.ldr, stats))
}

/// An RGBA8 frame as FLIP's RGB image.
pub(crate) fn rgb(ldr: &[u8], w: u32, h: u32) -> whiteout_ci::Rgb {
    whiteout_ci::Rgb { width: w, height: h, data: ldr.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect() }
}

/// Mean absolute sRGB difference of two frames, in code values / 255.
pub(crate) fn mean_diff(a: &[u8], b: &[u8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y) as f64).sum::<f64>() / a.len().max(1) as f64 / 255.0
}

pub(crate) fn default_shot(op: ToneOperator, lut: u32) -> ShotTone {
    ShotTone { lut_size: lut, ..ShotTone::for_image(op, 0.0, 100.0) }
}

/// Runs `runs` frames; returns the last run, the time of the passes whose names satisfy
/// `pick` (summed per run) and the time of the same-run `copy_reference`.
pub(crate) fn measure(ctx: &Context, tone: &Tonemap, px: &[[f32; 4]], w: u32, h: u32, opts: RunnerOptions, runs: u32, pick: &dyn Fn(&str) -> bool) -> Result<(ToneRun, Timing, Timing)> {
    measure_format(ctx, tone, px, (w, h, vk::Format::R16G16B16A16_SFLOAT), opts, runs, pick)
}

/// As `measure`, with the HDR image stored in `format`.
pub(crate) fn measure_format(ctx: &Context, tone: &Tonemap, px: &[[f32; 4]], (w, h, format): (u32, u32, vk::Format), opts: RunnerOptions, runs: u32, pick: &dyn Fn(&str) -> bool) -> Result<(ToneRun, Timing, Timing)> {
    let image = upload_rgba(ctx, w, h, format, px)?;
    let mut runner = match ToneRunner::new(ctx, tone, w, h, format, RunnerOptions { copy_reference: true, ..opts }) {
        Ok(r) => r,
        Err(e) => {
            image.destroy(ctx);
            return Err(e.into());
        }
    };
    let result = frames(ctx, &mut runner, &image, w, h, runs, pick);
    runner.destroy(ctx);
    image.destroy(ctx);
    result
}

fn frames(ctx: &Context, runner: &mut ToneRunner, image: &whiteout_engine::memory::Image, w: u32, h: u32, runs: u32, pick: &dyn Fn(&str) -> bool) -> Result<(ToneRun, Timing, Timing)> {
    let names = runner.pass_names().to_vec();
    require_passes(&names, pick, "the tone map's graph")?;
    require_passes(&names, &|n| n == "copy_reference", "the tone map's graph")?;
    let (mut picked, mut copy, mut walls, mut last) = (Vec::new(), Vec::new(), Vec::new(), None);
    for _ in 0..runs.max(1) {
        let (run, wall) = timed(|| runner.run(ctx, image, &FrameParams { width: w, height: h, reset: true, ..Default::default() }));
        let run = run?;
        walls.push(wall);
        picked.push(names.iter().zip(&run.pass_ms).filter(|(n, _)| pick(n)).map(|(_, m)| m).sum::<f64>());
        copy.push(names.iter().zip(&run.pass_ms).filter(|(n, _)| *n == "copy_reference").map(|(_, m)| *m).sum::<f64>());
        last = Some(run);
    }
    let last = last.context("no frame ran")?;
    Ok((last, Timing::of(&picked, &walls), Timing::of(&copy, &walls)))
}

/// The copy-ratio targets (histogram ≤ 3×, `sh_project` ≤ 2× a same-run copy of their input)
/// where this device's timestamps do not measure passes: both sides timed by the wall probe
/// (`whiteout_engine::wall_probe`), a family of k and of 2k instances a graph.
pub(crate) mod wall {
    use anyhow::Result;
    use ash::vk;
    use gpu_allocator::MemoryLocation;
    use rendergraph::{Access, BufferHandle, ImageHandle, ResourceId};
    use whiteout_engine::context::Context;
    use whiteout_engine::frame_state::{FrameGraph, FrameParams};
    use whiteout_engine::memory::{Buffer, Image};
    use whiteout_engine::seam::Bound;
    use whiteout_engine::wall_probe::{self, InstanceWall};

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
}
