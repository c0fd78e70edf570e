//! `whiteout bench`'s tone-map rows, on a deterministic HDR test image: the histogram's bin
//! count (the Ward map against a 2048-bin f64 Ward), its scatter and compute paths (pixels
//! binned unlike the f64 twin, and the ratio to a same-run copy of the image), the S-curve's
//! LUT size (against the analytic f64 curve), the tone map's input stored in float16 or
//! float32, and the `tonemap` scene rendered into a float16 or float32 scene colour.
use super::common::{default_shot, measure, measure_format, scene_path, target_verdict, wall, Group, Knob, Output, Row, Setup, Timing};
use anyhow::Result;
use ash::vk;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::Context;
use whiteout_engine::scene::{Scene, SceneColour, ToneOperator};
use whiteout_engine::techniques::tonemap::histogram::{compare_with_twin, histogram_f64, luminance_f64, BinLayout, HistogramPath};
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun};
use whiteout_engine::frame_state::FrameParams;
use rendergraph::{Access, Stage};
use whiteout_engine::techniques::tonemap::ward::ward_f64;
use whiteout_engine::techniques::tonemap::{tonemap_pixel_f64, ward_map_f64, ShotTone, Tonemap};

/// The tone map's groups, in bench::GROUPS; every knob of theirs is `tonemap`'s.
pub(super) const BINS: Group = Group { name: "bins", words: &["bins"], knobs: &[twin("bins")], run: bins_rows };
pub(super) const HISTOGRAM: Group = Group { name: "histogram", words: &["histogram"], knobs: &[twin("histogram")], run: histogram_rows };
pub(super) const CURVE: Group = Group { name: "curve", words: &["curve"], knobs: &[twin("curve")], run: curve_rows };
pub(super) const TONE_INPUT: Group = Group { name: "tone_input", words: &["tone_input"], knobs: &[twin("tone_input")], run: tone_input_rows };
pub(super) const SCENE_COLOUR: Group = Group {
    name: "scene_colour",
    words: &["scene_colour"],
    knobs: &[Knob { name: "scene_colour", technique: "tonemap", reference: "fp32 render" }],
    run: scene_colour_rows,
};

const fn twin(name: &'static str) -> Knob {
    Knob { name, technique: "tonemap", reference: "f64 twin" }
}

/// The test image, as uploaded (f32) and as the float16 HDR target stores it (f64).
struct ToneInput {
    w: u32,
    h: u32,
    px: Vec<[f32; 4]>,
    stored: Vec<[f64; 3]>,
}

impl ToneInput {
    /// At the command's size. Each group builds its own: the image is a fixed function of the
    /// size (a seeded generator), so every group reads the same pixels.
    fn of(setup: &Setup) -> Self {
        let (w, h) = (setup.width, setup.height);
        let px = image(w, h);
        let stored = px.iter().map(|p| [0, 1, 2].map(|c| half::f16::from_f32(p[c]).to_f64())).collect();
        ToneInput { w, h, px, stored }
    }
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

fn is_hist(n: &str) -> bool {
    n.starts_with("histogram")
}

fn bins_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, t, mut out) = (setup.ctx, setup.runs, &ToneInput::of(setup), Output::default());
    // Reference map: Ward on a 2048-bin f64 histogram of the same pixels.
    let fine = BinLayout { bins: 2048, ..BinLayout::default() };
    let s = default_shot(ToneOperator::Ward, 0);
    let ref_lut = ward_f64(&histogram_f64(&fine, t.stored.iter().copied()).counts, fine.log2_min as f64, fine.log2_max as f64, &s.ward).lut;
    for bins in [64u32, 128, 256, 1024] {
        let layout = BinLayout { bins, ..BinLayout::default() };
        let tone = Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, vec![s])?;
        let measured = measure(ctx, &tone, &t.px, t.w, t.h, RunnerOptions::default(), runs, &|n| is_hist(n) || n == "ward_adjust");
        tone.destroy(ctx);
        let (run, ms, _) = measured?;
        let gpu: Vec<f64> = run.state.lut.iter().map(|&v| v as f64).collect();
        let err = t.stored.iter().step_by(7).map(|c| luminance_f64(*c)).map(|l| (ward_map_f64(l, &layout, &gpu) - ward_map_f64(l, &fine, &ref_lut)).abs()).fold(0.0, f64::max);
        out.rows.push(Row { knob: "bins", value: bins.to_string(), error: err, metric: "map L∞ vs 2048-bin f64 Ward".into(), time: ms, default: bins == BinLayout::default().bins });
    }
    Ok(out)
}

fn histogram_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, stamps_trusted, t, mut out) = (setup.ctx, setup.runs, setup.stamps_trusted, &ToneInput::of(setup), Output::default());
    let layout = BinLayout::default();
    let tone = Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, vec![default_shot(ToneOperator::Ward, 0)])?;
    let cpu = histogram_f64(&layout, t.stored.iter().copied());
    let result = (|| -> Result<()> {
        for path in [HistogramPath::Scatter, HistogramPath::Compute] {
            let (run, ms, copy) = measure(ctx, &tone, &t.px, t.w, t.h, RunnerOptions { path: Some(path), ..Default::default() }, runs, &is_hist)?;
            let off: u64 = run.counts.iter().zip(&cpu.counts).map(|(g, c)| g.abs_diff(*c)).sum();
            let within = compare_with_twin(&run.counts, &cpu).is_ok();
            out.rows.push(Row { knob: "histogram", value: path.name().into(), error: off as f64, metric: "pixels binned unlike the f64 twin".into(), time: ms, default: path == HistogramPath::default() });
            let (ms, copy) = (ms.gpu_median, copy.gpu_median);
            let ratio = ms / copy.max(1e-9);
            out.notes.push(format!(
                "histogram_{} / copy_reference = {ms:.3} ms / {copy:.3} ms = {ratio:.2}× on {} (target ≤ 3×: {}); twin agreement within near-edge pixels: {within}",
                path.name(),
                ctx.device_name,
                target_verdict(ratio <= 3.0, stamps_trusted)
            ));
            if !stamps_trusted {
                let wall = histogram_wall(ctx, &tone, t, path, runs)?;
                out.notes.push(format!("histogram_{} / copy_reference {}", path.name(), wall.clause(3.0)));
            }
        }
        Ok(())
    })();
    tone.destroy(ctx);
    result.map(|()| out)
}

/// The histogram's `path` against copies of its input, by wall time (`common::wall`).
fn histogram_wall(ctx: &Context, tone: &Tonemap, t: &ToneInput, path: HistogramPath, runs: u32) -> Result<wall::WallRatio> {
    let image = upload_rgba(ctx, t.w, t.h, vk::Format::R16G16B16A16_SFLOAT, &t.px)?;
    let params = FrameParams { width: t.w, height: t.h, reset: true, ..Default::default() };
    let held = Access::SampledRead(Stage::Fragment);
    let wall = wall::measure(ctx, &image, held, params, runs, &|g, input| tone.histogram.add_path(g, path, input, t.w, t.h));
    image.destroy(ctx);
    wall
}

fn curve_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, t, mut out) = (setup.ctx, setup.runs, &ToneInput::of(setup), Output::default());
    let layout = BinLayout::default();
    let analytic = default_shot(ToneOperator::Curve, 0);
    for lut in [0u32, 64, 256, 1024, 4096] {
        let s = default_shot(ToneOperator::Curve, lut);
        let tone = Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, vec![s])?;
        let measured = measure(ctx, &tone, &t.px, t.w, t.h, RunnerOptions::default(), runs, &|n| n == "tonemap" || n == "s_curve_lut");
        tone.destroy(ctx);
        let (run, ms, _) = measured?;
        let err = display_error(&run, &t.stored, &analytic, &layout, t.w, t.h);
        let value = if lut == 0 { "analytic".to_string() } else { format!("lut {lut}") };
        out.rows.push(Row { knob: "curve", value, error: err, metric: "display L∞ vs analytic f64 curve".into(), time: ms, default: lut == whiteout_engine::scene::Tone::default().lut_size });
    }
    Ok(out)
}

/// The HDR image the tone map reads, stored in float16 or float32; the error is against the
/// f64 curve on the unrounded pixels, so it shows what float16 storage costs.
fn tone_input_rows(setup: &Setup) -> Result<Output> {
    let (ctx, runs, t, mut out) = (setup.ctx, setup.runs, &ToneInput::of(setup), Output::default());
    let layout = BinLayout::default();
    let s = default_shot(ToneOperator::Curve, 0);
    let exact: Vec<[f64; 3]> = t.px.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect();
    for (name, format) in [("fp16", vk::Format::R16G16B16A16_SFLOAT), ("fp32", vk::Format::R32G32B32A32_SFLOAT)] {
        let tone = Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, vec![s])?;
        let pick = |n: &str| is_hist(n) || n == "tonemap";
        let measured = measure_format(ctx, &tone, &t.px, (t.w, t.h, format), RunnerOptions { histogram: true, ..Default::default() }, runs, &pick);
        tone.destroy(ctx);
        let (run, ms, _) = measured?;
        let err = display_error(&run, &exact, &s, &layout, t.w, t.h);
        let default = (format == vk::Format::R16G16B16A16_SFLOAT) == (SceneColour::default() == SceneColour::Fp16);
        out.rows.push(Row { knob: "tone_input", value: name.into(), error: err, metric: "display L∞ vs f64 curve on the unrounded image".into(), time: ms, default });
    }
    Ok(out)
}

/// The `tonemap` scene rendered with a float16 and a float32 scene colour. A whole frame has
/// no f64 twin, so the float32 render is the reference: the error is the largest sRGB
/// difference of the fp16 frame from it (code values / 255); the time is `forward` + `sky`,
/// the passes that write the scene colour.
fn scene_colour_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let path = scene_path("tonemap.toml");
    let mut frames = Vec::new();
    for colour in [SceneColour::Fp32, SceneColour::Fp16] {
        let mut scene = Scene::load(&path)?;
        scene.scene_colour = colour;
        let req = CaptureRequest { frames: runs.max(1), ..CaptureRequest::new(scene, w, h) };
        let (frame, stats) = render_frames(ctx, &req)?;
        let ms = Timing::of_capture(&stats, &|p| p == "forward" || p == "sky", "the tonemap scene")?;
        out.notes.push(format!("scene_colour {colour:?}: {} non-finite scene-colour pixels", frame.nonfinite_pixels()));
        frames.push((colour, frame, ms));
    }
    let reference = frames[0].1.ldr.clone();
    for (colour, frame, ms) in &frames {
        let err = frame.ldr.iter().zip(&reference).map(|(a, b)| a.abs_diff(*b)).max().unwrap_or(0) as f64 / 255.0;
        let value = if *colour == SceneColour::Fp16 { "fp16" } else { "fp32" };
        out.rows.push(Row { knob: "scene_colour", value: value.into(), error: err, metric: "tonemap scene: sRGB L∞ vs the fp32 render".into(), time: *ms, default: *colour == SceneColour::default() });
    }
    Ok(out)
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

