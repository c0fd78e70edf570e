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
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::scene::{Scene, SceneColour, ToneOperator};
use whiteout_engine::stats::{median, quantile, Stats};
use whiteout_engine::timestamp_check::TimestampCheck;
use whiteout_engine::techniques::tonemap::histogram::{compare_with_twin, histogram_f64, BinLayout, HistogramPath};
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun, ToneRunner};
use whiteout_engine::techniques::tonemap::ward::ward_f64;
use whiteout_engine::techniques::tonemap::{tonemap_pixel_f64, ward_map_f64, ShotTone, Tonemap};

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

/// A deterministic HDR test image: log-uniform luminance over 2^−8 … 2^14 with random hues.
fn image(w: u32, h: u32) -> Vec<[f32; 4]> {
    let mut rng = whiteout_engine::rng::XorShift64(0x9E3779B97F4A7C15);
    let mut next = || rng.next_f64();
    (0..w * h)
        .map(|_| {
            let l = (-8.0 + 22.0 * next()).exp2();
            [(l * (0.5 + next())) as f32, (l * (0.5 + next())) as f32, (l * (0.5 + next())) as f32, 1.0]
        })
        .collect()
}

pub(crate) fn default_shot(op: ToneOperator, lut: u32) -> ShotTone {
    ShotTone { lut_size: lut, ..ShotTone::for_image(op, 0.0, 100.0) }
}

/// Runs `runs` frames; returns the last run, the time of the passes whose names satisfy
/// `pick` (summed per run) and the time of the same-run `copy_reference`.
fn measure(ctx: &Context, tone: &Tonemap, px: &[[f32; 4]], w: u32, h: u32, opts: RunnerOptions, runs: u32, pick: &dyn Fn(&str) -> bool) -> Result<(ToneRun, Timing, Timing)> {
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

pub fn bench_cmd(a: BenchArgs) -> Result<()> {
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
    let px = image(w, h);
    let stored: Vec<[f64; 3]> = px.iter().map(|p| [0, 1, 2].map(|c| half::f16::from_f32(p[c]).to_f64())).collect();
    let want = |k: &str| a.filter.as_deref().is_none_or(|f| k.contains(f));
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let is_hist = |n: &str| n.starts_with("histogram");
    if want("bins") {
        // Reference map: Ward on a 2048-bin f64 histogram of the same pixels.
        let fine = BinLayout { bins: 2048, ..BinLayout::default() };
        let s = default_shot(ToneOperator::Ward, 0);
        let ref_lut = ward_f64(&histogram_f64(&fine, stored.iter().copied()).counts, fine.log2_min as f64, fine.log2_max as f64, &s.ward).lut;
        for bins in [64u32, 128, 256, 1024] {
            let layout = BinLayout { bins, ..BinLayout::default() };
            let tone = Tonemap::with_layout(&ctx, layout, HistogramPath::Scatter, vec![s])?;
            let (run, ms, _) = measure(&ctx, &tone, &px, w, h, RunnerOptions::default(), a.runs, &|n| is_hist(n) || n == "ward_adjust")?;
            let gpu: Vec<f64> = run.state.lut.iter().map(|&v| v as f64).collect();
            let err = stored
                .iter()
                .step_by(7)
                .map(|c| whiteout_engine::techniques::tonemap::histogram::luminance_f64(*c))
                .map(|l| (ward_map_f64(l, &layout, &gpu) - ward_map_f64(l, &fine, &ref_lut)).abs())
                .fold(0.0, f64::max);
            rows.push(Row { knob: "bins", value: bins.to_string(), error: err, metric: "map L∞ vs 2048-bin f64 Ward".into(), time: ms, default: bins == BinLayout::default().bins });
            tone.destroy(&ctx);
        }
    }
    if want("histogram") {
        let layout = BinLayout::default();
        let tone = Tonemap::with_layout(&ctx, layout, HistogramPath::Scatter, vec![default_shot(ToneOperator::Ward, 0)])?;
        let cpu = histogram_f64(&layout, stored.iter().copied());
        for path in [HistogramPath::Scatter, HistogramPath::Compute] {
            let (run, ms, copy) = measure(&ctx, &tone, &px, w, h, RunnerOptions { path: Some(path), ..Default::default() }, a.runs, &is_hist)?;
            let off: u64 = run.counts.iter().zip(&cpu.counts).map(|(g, c)| g.abs_diff(*c)).sum();
            let within = compare_with_twin(&run.counts, &cpu).is_ok();
            rows.push(Row { knob: "histogram", value: path.name().into(), error: off as f64, metric: "pixels binned unlike the f64 twin".into(), time: ms, default: path == HistogramPath::default() });
            let (ms, copy) = (ms.gpu_median, copy.gpu_median);
            let ratio = ms / copy.max(1e-9);
            notes.push(format!(
                "histogram_{} / copy_reference = {ms:.3} ms / {copy:.3} ms = {ratio:.2}× on {} (target ≤ 3×: {}); twin agreement within near-edge pixels: {within}",
                path.name(),
                ctx.device_name,
                target_verdict(ratio <= 3.0, stamps_trusted)
            ));
        }
        tone.destroy(&ctx);
    }
    if want("curve") {
        let layout = BinLayout::default();
        let analytic = default_shot(ToneOperator::Curve, 0);
        for lut in [0u32, 64, 256, 1024, 4096] {
            let s = default_shot(ToneOperator::Curve, lut);
            let tone = Tonemap::with_layout(&ctx, layout, HistogramPath::Scatter, vec![s])?;
            let (run, ms, _) = measure(&ctx, &tone, &px, w, h, RunnerOptions::default(), a.runs, &|n| n == "tonemap" || n == "s_curve_lut")?;
            let err = display_error(&run, &stored, &analytic, &layout, w, h);
            let value = if lut == 0 { "analytic".to_string() } else { format!("lut {lut}") };
            rows.push(Row { knob: "curve", value, error: err, metric: "display L∞ vs analytic f64 curve".into(), time: ms, default: lut == whiteout_engine::scene::Tone::default().lut_size });
            tone.destroy(&ctx);
        }
    }
    if want("tone_input") {
        // The HDR image the tone map reads, stored in float16 or float32; the error is against
        // the f64 curve on the unrounded pixels, so it shows what float16 storage costs.
        let layout = BinLayout::default();
        let s = default_shot(ToneOperator::Curve, 0);
        let exact: Vec<[f64; 3]> = px.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect();
        for (name, format) in [("fp16", vk::Format::R16G16B16A16_SFLOAT), ("fp32", vk::Format::R32G32B32A32_SFLOAT)] {
            let tone = Tonemap::with_layout(&ctx, layout, HistogramPath::Scatter, vec![s])?;
            let pick = |n: &str| is_hist(n) || n == "tonemap";
            let (run, ms, _) = measure_format(&ctx, &tone, &px, (w, h, format), RunnerOptions { histogram: true, ..Default::default() }, a.runs, &pick)?;
            let err = display_error(&run, &exact, &s, &layout, w, h);
            let default = (format == vk::Format::R16G16B16A16_SFLOAT) == (SceneColour::default() == SceneColour::Fp16);
            rows.push(Row { knob: "tone_input", value: name.into(), error: err, metric: "display L∞ vs f64 curve on the unrounded image".into(), time: ms, default });
            tone.destroy(&ctx);
        }
    }
    if want("ward_loop") {
        crate::bench_ward::ward_loop_rows(&ctx, a.runs, &mut rows)?;
    }
    if want("ice") {
        crate::bench_ice::ice_rows(&ctx, w, h, a.runs, &mut rows)?;
    }
    if want("morph") {
        crate::bench_morph::morph_rows(&ctx, a.runs, &mut rows)?;
    }
    if want("materials") || want("texture_lod") {
        crate::bench_materials::materials_rows(&ctx, w, h, a.runs, &mut rows)?;
    }
    if want("cloth") || want("wrinkle") {
        crate::bench_morph::cloth_rows(&ctx, a.runs, &mut rows)?;
    }
    if want("terrain") || want("snow") {
        crate::bench_terrain::terrain_rows(&ctx, w, h, a.runs, &mut rows)?;
    }
    if want("scene_colour") {
        scene_colour_rows(&ctx, w, h, a.runs, &mut rows, &mut notes)?;
    }
    if want("sh_project") {
        crate::bench_sh::sh_project_rows(&ctx, a.runs, stamps_trusted, &mut rows, &mut notes)?;
    }
    if want("prt") {
        crate::bench_sh::prt_rows(&ctx, w, h, a.runs, &mut rows)?;
    }
    if want("particle") || want("min_max") {
        crate::bench_particles::particle_rows(&ctx, w, h, a.runs, &mut rows, &mut notes)?;
    }
    // Timings taken while validation complained are not results: fail, write nothing.
    crate::commands::finish_validated(ctx)?;
    write_outputs(&a, &stamps, w, h, &rows, &notes)
}

/// The `tonemap` scene rendered with a float16 and a float32 scene colour. A whole frame has
/// no f64 twin, so the float32 render is the reference: the error is the largest sRGB
/// difference of the fp16 frame from it (code values / 255); the time is `forward` + `sky`,
/// the passes that write the scene colour.
fn scene_colour_rows(ctx: &Context, w: u32, h: u32, runs: u32, rows: &mut Vec<Row>, notes: &mut Vec<String>) -> Result<()> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/tonemap.toml");
    let mut frames = Vec::new();
    for colour in [SceneColour::Fp32, SceneColour::Fp16] {
        let mut scene = Scene::load(&path)?;
        scene.scene_colour = colour;
        let req = CaptureRequest { frames: runs.max(1), ..CaptureRequest::new(scene, w, h) };
        let (frame, stats) = render_frames(ctx, &req)?;
        let ms = Timing::of_capture(&stats, &|p| p == "forward" || p == "sky", "the tonemap scene")?;
        notes.push(format!("scene_colour {colour:?}: {} non-finite scene-colour pixels", frame.nonfinite_pixels()));
        frames.push((colour, frame, ms));
    }
    let reference = frames[0].1.ldr.clone();
    for (colour, frame, ms) in &frames {
        let err = frame.ldr.iter().zip(&reference).map(|(a, b)| a.abs_diff(*b)).max().unwrap_or(0) as f64 / 255.0;
        let value = if *colour == SceneColour::Fp16 { "fp16" } else { "fp32" };
        rows.push(Row { knob: "scene_colour", value: value.into(), error: err, metric: "tonemap scene: sRGB L∞ vs the fp32 render".into(), time: *ms, default: *colour == SceneColour::default() });
    }
    Ok(())
}

/// The largest channel difference between the GPU's display image and the f64 twin of the
/// `curve` operator on `pixels` (every third pixel).
fn display_error(run: &ToneRun, pixels: &[[f64; 3]], s: &ShotTone, layout: &BinLayout, w: u32, h: u32) -> f64 {
    pixels
        .iter()
        .enumerate()
        .step_by(3)
        .map(|(i, c)| {
            let uv = [((i as u32 % w) as f64 + 0.5) / w as f64, ((i as u32 / w) as f64 + 0.5) / h as f64];
            let want = tonemap_pixel_f64(*c, s, layout, &[0.0; 128], None, uv);
            (0..3).map(|k| (run.display[i][k] as f64 - want[k]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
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
        "sh_project_coeffs" | "sh_project_irradiance" | "prt_window" => ("prt", "f64 twin"),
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
