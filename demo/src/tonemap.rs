//! `whiteout tonemap`: the tone map's GPU passes on EXRs, each taken as the resolved HDR image
//! (design.md). Writes a PNG of the same size per input (`--output` for one, `--out-dir` for
//! several, one Vulkan start-up for all); `--json` prints the histogram and the map per image,
//! one line each (conventions.md, `whiteout tonemap --json`).
use crate::cli::TonemapArgs;
use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};
use ash::vk;
use whiteout_engine::assets::load_exr_rgb;
use whiteout_engine::capture::{write_png, CapturedFrame};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::scene::ToneOperator;
use whiteout_engine::techniques::tonemap::histogram::{BinLayout, HistogramPath};
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun, ToneRunner};
use whiteout_engine::techniques::tonemap::ward::ward_f64;
use whiteout_engine::techniques::tonemap::{ward_map_f64, ShotTone, Tonemap};

/// The largest image side the command takes (the device limit on lavapipe and most GPUs).
const MAX_SIDE: usize = 16384;

fn operator(name: &str) -> Result<ToneOperator> {
    Ok(match name {
        "ward" => ToneOperator::Ward,
        "curve" => ToneOperator::Curve,
        "ward+curve" => ToneOperator::WardCurve,
        other => bail!("--operator {other:?}: expected ward, curve or ward+curve"),
    })
}

fn shot(a: &TonemapArgs) -> Result<ShotTone> {
    let mut s = ShotTone::for_image(operator(&a.operator)?, a.exposure, a.luminance_scale);
    s.ward.ward_loop = a.ward_loop.engine();
    Ok(s)
}

/// Each input and the PNG it is written to: `--output` for one input, or
/// `--out-dir/<input stem>.png` for each.
fn jobs(a: &TonemapArgs) -> Result<Vec<(PathBuf, PathBuf)>> {
    let jobs: Vec<(PathBuf, PathBuf)> = match (&a.output, &a.out_dir) {
        (Some(out), None) => {
            if a.input.len() != 1 {
                bail!("--output names one PNG but {} inputs were given; use --out-dir DIR for several", a.input.len());
            }
            if out.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
                bail!("{}: --output must name a .png file", out.display());
            }
            vec![(a.input[0].clone(), out.clone())]
        }
        (None, Some(dir)) => {
            crate::commands::out_dir_flag(dir, "--out-dir")?;
            let mut v: Vec<(PathBuf, PathBuf)> = Vec::new();
            for i in &a.input {
                let stem = i.file_stem().ok_or_else(|| anyhow::anyhow!("{}: an input needs a file name", i.display()))?;
                let out = dir.join(stem).with_extension("png");
                if let Some((other, _)) = v.iter().find(|(_, o)| *o == out) {
                    bail!("{} and {} would both be written to {}", other.display(), i.display(), out.display());
                }
                v.push((i.clone(), out));
            }
            v
        }
        _ => bail!("give either --output FILE.png (one input) or --out-dir DIR"),
    };
    Ok(jobs)
}

/// A loaded input: its pixels as RGBA and its count of non-finite pixels.
struct Input {
    width: u32,
    height: u32,
    rgba: Vec<[f32; 4]>,
    nonfinite: usize,
}

fn load(path: &Path) -> Result<Input> {
    let img = load_exr_rgb(path)?.require_a_finite_pixel()?;
    if img.width > MAX_SIDE || img.height > MAX_SIDE || img.width == 0 || img.height == 0 {
        bail!("{}: {}x{} pixels; the tone map takes 1..={MAX_SIDE} per side", path.display(), img.width, img.height);
    }
    let rgba = img.data.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect();
    Ok(Input { width: img.width as u32, height: img.height as u32, rgba, nonfinite: img.nonfinite })
}

/// The tone map's passes on one image, in a runner made for its size.
fn tone_map(ctx: &Context, tone: &Tonemap, input: &Input, overlay: bool) -> Result<ToneRun> {
    let (w, h) = (input.width, input.height);
    let format = vk::Format::R32G32B32A32_SFLOAT;
    let image = upload_rgba(ctx, w, h, format, &input.rgba)?;
    let opts = RunnerOptions { overlay, histogram: true, ..Default::default() };
    let runner = ToneRunner::new(ctx, tone, w, h, format, opts);
    let run = runner.and_then(|mut runner| {
        let params = FrameParams { width: w, height: h, reset: true, ..Default::default() };
        let run = runner.run(ctx, &image, &params);
        runner.destroy(ctx);
        run
    });
    image.destroy(ctx);
    Ok(run?)
}

/// Tone-maps each input into its PNG. Each PNG is written under a temporary name and renamed
/// only once every image is done and the context's final report (after `vkDestroyDevice`) is
/// clean, so a command that fails, validation at teardown included, leaves no PNG behind and
/// prints no JSON line.
pub fn tonemap_cmd(a: TonemapArgs) -> Result<()> {
    let layout = BinLayout { bins: a.bins, log2_min: a.log2_min, log2_max: a.log2_max };
    layout.validate().map_err(|e| anyhow::anyhow!("--bins/--log2-min/--log2-max: {e}"))?;
    let path = HistogramPath::parse(&a.histogram).map_err(|e| anyhow::anyhow!("--histogram: {e}"))?;
    let s = shot(&a)?;
    let jobs = jobs(&a)?;
    // A single input is read before Vulkan starts, so a bad file costs no start-up.
    let mut first = Some(load(&jobs[0].0)?);
    let ctx = Context::new(&ContextDesc::from_env(a.device.clone()))?;
    crate::test_hooks::leak_a_buffer_if_asked(&ctx)?;
    let tone = Tonemap::with_layout(&ctx, layout, path, vec![s])?;
    let bar = crate::progress::bar(jobs.len(), "images");
    let mut written: Vec<(PathBuf, &Path, Option<String>)> = Vec::new();
    // The --out-dir this run created, removed again (when empty) if the run fails.
    let mut made_dir: Option<&Path> = None;
    let mut done = Ok(());
    for (input, output) in &jobs {
        let step = first.take().map_or_else(|| load(input), Ok).and_then(|img| {
            let mut run = tone_map(&ctx, &tone, &img, a.overlay)?;
            // A frame the layers complained about is not written.
            let c = ctx.validation_counts();
            if ctx.validation && c.errors + c.warnings > 0 {
                bail!("{}: validation reported {} errors and {} warnings", input.display(), c.errors, c.warnings);
            }
            // The JSON line does not read the pixels; it is printed once the PNG is in place.
            let line = a.json.then(|| json(&a, &layout, &s, &run, img.nonfinite, a.out_dir.is_some().then_some(input.as_path())));
            let partial = partial_name(output);
            if let Some(dir) = a.out_dir.as_deref().filter(|d| !d.exists()) {
                std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
                made_dir = Some(dir);
            }
            written.push((partial.clone(), output.as_path(), line));
            write_png(&partial, &CapturedFrame { width: img.width, height: img.height, ldr: std::mem::take(&mut run.ldr), hdr: Vec::new() })?;
            bar.suspend(|| eprintln!("tone-mapped {} ({}x{}, {}) on {}", input.display(), img.width, img.height, a.operator, ctx.device_name));
            Ok(())
        });
        bar.inc(1);
        if let Err(e) = step {
            done = Err(e);
            break;
        }
    }
    bar.finish_and_clear();
    tone.destroy(&ctx);
    let finished = crate::commands::finish_validated(ctx);
    let all = done.and(finished).and_then(|_| {
        for (partial, output, _) in &written {
            std::fs::rename(partial, output).with_context(|| format!("{}: cannot write the PNG", output.display()))?;
        }
        Ok(())
    });
    if all.is_err() {
        for (partial, _, _) in &written {
            let _ = std::fs::remove_file(partial);
        }
        if let Some(dir) = made_dir {
            let _ = std::fs::remove_dir(dir);
        }
        return all;
    }
    for (_, output, line) in &written {
        eprintln!("wrote {}", output.display());
        if let Some(line) = line {
            println!("{line}");
        }
    }
    Ok(())
}

/// `<output>.partial`, beside the output (a rename within one folder).
fn partial_name(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    output.with_file_name(name)
}

/// The largest ratio of the final Ward map's slope to its ceiling over occupied bins, by the
/// f64 twin on the GPU's histogram with the same settings (the GPU's map agrees with the
/// twin's within the tested tolerance); null for the linear map and for `curve`.
fn ceiling_excess(layout: &BinLayout, s: &ShotTone, run: &ToneRun) -> Option<f64> {
    if !s.uses_ward() || run.counts.is_empty() {
        return None;
    }
    ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward).ceiling_excess
}

/// The JSON of conventions.md. `lut` and `exposure` describe the operator's whole map (Ward's
/// LUT, then the curve where the operator has one), evaluated with the f64 twin from the
/// GPU's Ward state.
fn json(a: &TonemapArgs, layout: &BinLayout, s: &ShotTone, run: &ToneRun, nonfinite: usize, input: Option<&Path>) -> String {
    let ward_lut: Vec<f64> = run.state.lut.iter().map(|&v| v as f64).collect();
    let curve = &s.curve;
    let ev = s.exposure_scale as f64;
    let map = |lum: f64| match s.operator {
        ToneOperator::Ward => ward_map_f64(lum, layout, &ward_lut),
        ToneOperator::WardCurve => curve.eval(ward_map_f64(lum, layout, &ward_lut) * ev),
        ToneOperator::Curve => curve.eval(lum * ev),
    };
    let lut: Vec<f64> = (1..=layout.bins as usize).map(|k| map(layout.centre_log2(k).exp2())).collect();
    let avg = (run.state.log2_average as f64).exp2();
    let exposure = if run.counts.iter().skip(1).any(|&c| c > 0) { map(avg) / avg } else { run.state.exposure as f64 };
    let mut j = serde_json::json!({
        "operator": a.operator,
        "bins": layout.bins,
        "log2_min": layout.log2_min,
        "log2_max": layout.log2_max,
        "counts": run.counts,
        "underflow": run.counts.first().copied().unwrap_or(0),
        "nonfinite_input_pixels": nonfinite,
        "iterations": run.state.iterations,
        "fallback": if run.state.fallback == 0 { "none" } else { "linear" },
        "ward_loop": format!("{:?}", s.ward.ward_loop).to_lowercase(),
        "ceiling_excess": ceiling_excess(layout, s, run),
        "exposure": exposure,
        "lut": lut,
    });
    // Batch lines say which image they describe.
    if let Some(i) = input {
        j["input"] = serde_json::json!(i.display().to_string());
    }
    j.to_string()
}
