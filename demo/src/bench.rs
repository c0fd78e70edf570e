//! `whiteout bench`: what each knob costs in time beside what it buys in accuracy against its
//! reference (an f64 twin where one exists). Each row: technique, knob, value, error (with its
//! metric and reference), GPU ms (median and p90 of `--runs`, from timestamp queries), the
//! median wall time of the runs, and the device. Writes DIR/bench.csv, DIR/bench.md (defaults
//! starred) and DIR/bench.png (`bench_plot`: a panel per technique).
//!
//! The timestamp check (`timestamp_check`) runs first: where this device's timestamps do not
//! measure passes (llvmpipe), bench.md says so, the pass-time targets read "not measurable
//! here", and the plot's x axis is wall time.
use crate::cli::BenchArgs;
use anyhow::{Context as _, Result};
use ash::vk;
use std::fmt::Write as _;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::scene::ToneOperator;
use whiteout_engine::stats::{median, quantile, Stats};
use whiteout_engine::timestamp_check::TimestampCheck;
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun, ToneRunner};
use whiteout_engine::techniques::tonemap::{ShotTone, Tonemap};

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

/// The knob groups in the order they run, each with the words that select it: `--filter F`
/// runs the groups with a word containing F.
const GROUPS: [(&str, &[&str]); 14] = [
    ("bins", &["bins"]),
    ("histogram", &["histogram"]),
    ("curve", &["curve"]),
    ("tone_input", &["tone_input"]),
    ("ward_loop", &["ward_loop"]),
    ("ice", &["ice"]),
    ("morph", &["morph"]),
    ("materials", &["materials", "texture_lod"]),
    ("cloth", &["cloth", "wrinkle"]),
    ("terrain", &["terrain", "snow"]),
    ("scene_colour", &["scene_colour"]),
    ("sh_project", &["sh_project", "sh_weights"]),
    ("prt", &["prt"]),
    ("particles", &["particle", "min_max"]),
];

/// The groups `filter` selects (all without one); none: an error naming the words.
fn selected(filter: Option<&str>) -> Result<Vec<&'static str>> {
    let picked: Vec<&str> = GROUPS.iter().filter(|(_, words)| filter.is_none_or(|f| words.iter().any(|w| w.contains(f)))).map(|(g, _)| *g).collect();
    if picked.is_empty() {
        let words: Vec<&str> = GROUPS.iter().flat_map(|(_, w)| w.iter().copied()).collect();
        anyhow::bail!("bench: --filter {:?} matches no knob (expected part of one of: {})", filter.unwrap_or(""), words.join(", "));
    }
    Ok(picked)
}

pub fn bench_cmd(a: BenchArgs) -> Result<()> {
    let groups = selected(a.filter.as_deref())?;
    let ctx = Context::new(&ContextDesc::from_env(a.device.clone()))?;
    if a.frame {
        let result = crate::bench_frame::frame_cmd(&ctx, &a);
        // Timings taken while validation complained are not results.
        crate::commands::finish_validated(ctx)?;
        return result;
    }
    // Whether this device's timestamps measure passes decides what the plot's x axis is.
    let stamps = whiteout_engine::timestamp_check::check(&ctx, 3)?;
    let stamps_trusted = stamps_line(&stamps).1;
    let (w, h) = (a.width, a.height);
    let input = crate::bench_tone::ToneInput::new(w, h);
    let (mut rows, mut notes) = (Vec::new(), Vec::new());
    let bar = crate::progress::bar(groups.len(), "knob groups");
    let mut result = Ok(());
    for g in groups {
        bar.set_message(g);
        result = run_group(g, &ctx, &a, &input, stamps_trusted, &mut rows, &mut notes);
        if result.is_err() {
            break;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    // Timings taken while validation complained are not results: fail, write nothing.
    crate::commands::finish_validated(ctx)?;
    result?;
    write_outputs(&a, &stamps, w, h, &rows, &notes)
}

/// Runs knob group `g` (one of [`GROUPS`]), adding its rows and notes.
fn run_group(g: &str, ctx: &Context, a: &BenchArgs, input: &crate::bench_tone::ToneInput, stamps_trusted: bool, rows: &mut Vec<Row>, notes: &mut Vec<String>) -> Result<()> {
    use crate::bench_tone as tone;
    let (w, h, runs) = (a.width, a.height, a.runs);
    match g {
        "bins" => tone::bins_rows(ctx, input, runs, rows),
        "histogram" => tone::histogram_rows(ctx, input, runs, stamps_trusted, rows, notes),
        "curve" => tone::curve_rows(ctx, input, runs, rows),
        "tone_input" => tone::tone_input_rows(ctx, input, runs, rows),
        "ward_loop" => crate::bench_ward::ward_loop_rows(ctx, runs, rows),
        "ice" => crate::bench_ice::ice_rows(ctx, w, h, runs, rows),
        "morph" => crate::bench_morph::morph_rows(ctx, runs, rows),
        "materials" => crate::bench_materials::materials_rows(ctx, w, h, runs, rows),
        "cloth" => crate::bench_morph::cloth_rows(ctx, runs, rows),
        "terrain" => crate::bench_terrain::terrain_rows(ctx, w, h, runs, rows),
        "scene_colour" => tone::scene_colour_rows(ctx, w, h, runs, rows, notes),
        "sh_project" => crate::bench_sh::sh_project_rows(ctx, runs, stamps_trusted, rows, notes),
        "prt" => crate::bench_sh::prt_rows(ctx, w, h, runs, rows),
        "particles" => crate::bench_particles::particle_rows(ctx, w, h, runs, stamps_trusted, rows, notes),
        other => anyhow::bail!("bench: no knob group {other:?} (bench::GROUPS)"),
    }
}

/// The technique module a knob belongs to and what its error is measured against: `f64 twin`,
/// `fp32 render`, `1024-ray`, or `none` with the reason. A knob missing here is an error, so a
/// new row cannot go out unlabelled.
fn classify(knob: &str) -> Result<(&'static str, &'static str)> {
    Ok(match knob {
        "bins" | "histogram" | "curve" | "tone_input" | "ward_loop" => ("tonemap", "f64 twin"),
        "scene_colour" => ("tonemap", "fp32 render"),
        "ice_rays" => ("ice", "1024-ray"),
        "terrain_lod_distance" => ("terrain", "none (the full-detail render; no f64 twin of a frame)"),
        "terrain_shader" => ("terrain", "none (the main shader everywhere; no f64 twin of a frame)"),
        "snow" => ("snow", "none (time only: snow changes the image by design)"),
        "sh_project_coeffs" | "sh_project_irradiance" | "sh_weights" | "prt_window" => ("prt", "f64 twin"),
        "prt_l1" => ("prt", "none (band 1 per pixel; no f64 twin of a frame)"),
        "particle_shadow" => ("particles", "none (per-pixel lookups; no f64 twin of a frame)"),
        "min_max_size" => ("particles", "none (a 1024² target; no f64 twin of a frame)"),
        "min_max_blur" => ("particles", "none (no blur; no f64 twin of a frame)"),
        "particle_count" => ("particles", "none (time only)"),
        "morph_targets" | "morph_storage" => ("morph", "f64 twin"),
        "wrinkle_path" => ("cloth", "f64 twin"),
        "texture_lod" => ("materials", "none (a 2×2-supersampled render; no f64 twin of a frame)"),
        other => anyhow::bail!("bench: knob {other:?} has no technique and reference (bench::classify)"),
    })
}

/// The CSV's columns, in order (README's `whiteout bench` section).
pub(crate) const COLUMNS: [&str; 10] = ["technique", "knob", "value", "error", "error_metric", "reference", "gpu_ms_median", "gpu_ms_p90", "wall_ms_median", "device"];

/// A pass-time target's verdict: met or not, or not measurable where the timestamp check
/// found that this device's timestamps do not measure passes.
pub(crate) fn target_verdict(met: bool, stamps_trusted: bool) -> &'static str {
    match (stamps_trusted, met) {
        (false, _) => "not measurable here: this device's timestamps do not measure passes (timestamp check)",
        (true, true) => "met",
        (true, false) => "not met",
    }
}

/// What the timestamp check found, for bench.md: a line, and whether both pairs held.
pub(crate) fn stamps_line(s: &TimestampCheck) -> (String, bool) {
    let trusted = s.draw.trusted && s.dispatch.trusted;
    let verdict = if trusted { "they measure passes" } else { "they do not measure passes here, so the wall time is the figure that holds" };
    let line = format!(
        "Timestamp check on {}: a pass doing twice another's work read {:.2}× as draws and {:.2}× as dispatches (about 2× expected): {verdict}.",
        s.device, s.draw.ratio, s.dispatch.ratio
    );
    (line, trusted)
}

fn write_outputs(a: &BenchArgs, stamps: &TimestampCheck, w: u32, h: u32, rows: &[Row], notes: &[String]) -> Result<()> {
    let device = stamps.device.as_str();
    let (stamps_line, trusted) = stamps_line(stamps);
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}: cannot create", a.out.display()))?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(COLUMNS)?;
    let mut md = format!(
        "# whiteout bench ({w}x{h}, {} runs a row, {device})\n\n{}\n\n{stamps_line}\n\nGPU ms: the row's passes, median and 90th percentile over the runs (timestamp queries); wall ms: the whole graph run that holds them (median). `*`: the engine's default.\n\n| technique | knob | value | error | metric | reference | GPU ms | GPU ms p90 | wall ms | device |\n|---|---|---|---|---|---|---|---|---|---|\n",
        a.runs,
        whiteout_engine::stats::pass_time_note(device)
    );
    for r in rows {
        let (technique, reference) = classify(r.knob)?;
        let t = &r.time;
        let f = |v: f64| format!("{v:.4}");
        csv.write_record([technique, r.knob, &r.value, &format!("{:.6e}", r.error), &r.metric, reference, &f(t.gpu_median), &f(t.gpu_p90), &f(t.wall_median), device])?;
        let star = if r.default { " *" } else { "" };
        writeln!(md, "| {technique} | {} | {}{star} | {:.3e} | {} | {reference} | {:.3} | {:.3} | {:.2} | {} |", r.knob, r.value, r.error, r.metric.replace('|', "\\|"), t.gpu_median, t.gpu_p90, t.wall_median, device).unwrap();
    }
    if !notes.is_empty() {
        md.push('\n');
        for n in notes {
            writeln!(md, "- {n}").unwrap();
        }
    }
    let csv = String::from_utf8(csv.into_inner()?)?;
    for (name, text) in [("bench.csv", &csv), ("bench.md", &md)] {
        let path = a.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let points = rows
        .iter()
        .map(|r| {
            let ms = if trusted { r.time.gpu_median } else { r.time.wall_median };
            Ok(crate::bench_plot::Point { technique: classify(r.knob)?.0, knob: r.knob, value: &r.value, error: r.error, ms, default: r.default })
        })
        .collect::<Result<Vec<_>>>()?;
    let x_axis = if trusted { "GPU ms (median, timestamps)" } else { "wall ms (median; this device's timestamps do not measure passes)" };
    crate::bench_plot::plot(&a.out.join("bench.png"), &format!("whiteout bench, {w}x{h}, {device}"), x_axis, &points)?;
    eprint!("{md}");
    Ok(())
}
