//! `whiteout tonemap`: the tone map's GPU passes on one EXR, taken as the resolved HDR image
//! (design.md). Writes a PNG of the same size; `--json` prints the histogram and the map
//! (conventions.md, `whiteout tonemap --json`).
use crate::cli::TonemapArgs;
use anyhow::{bail, Result};
use ash::vk;
use whiteout_engine::assets::load_exr_rgb;
use whiteout_engine::capture::{write_png_atomically, CapturedFrame};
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

pub fn tonemap_cmd(a: TonemapArgs) -> Result<()> {
    let layout = BinLayout { bins: a.bins, log2_min: a.log2_min, log2_max: a.log2_max };
    layout.validate().map_err(|e| anyhow::anyhow!("--bins/--log2-min/--log2-max: {e}"))?;
    let path = HistogramPath::parse(&a.histogram).map_err(|e| anyhow::anyhow!("--histogram: {e}"))?;
    let s = shot(&a)?;
    if a.output.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        bail!("{}: --output must name a .png file", a.output.display());
    }
    let img = load_exr_rgb(&a.input)?;
    if img.width > MAX_SIDE || img.height > MAX_SIDE || img.width == 0 || img.height == 0 {
        bail!("{}: {}x{} pixels; the tone map takes 1..={MAX_SIDE} per side", a.input.display(), img.width, img.height);
    }
    let (w, h) = (img.width as u32, img.height as u32);
    let rgba: Vec<[f32; 4]> = img.data.iter().map(|p| [p[0], p[1], p[2], 1.0]).collect();
    let ctx = Context::new(&ContextDesc::from_env(a.device.clone()))?;
    let tone = Tonemap::with_layout(&ctx, layout, path, vec![s])?;
    let run = (|| {
        let format = vk::Format::R32G32B32A32_SFLOAT;
        let image = upload_rgba(&ctx, w, h, format, &rgba)?;
        let opts = RunnerOptions { overlay: a.overlay, histogram: true, ..Default::default() };
        let mut runner = ToneRunner::new(&ctx, &tone, w, h, format, opts)?;
        let params = FrameParams { width: w, height: h, reset: true, ..Default::default() };
        let run = runner.run(&ctx, &image, &params);
        runner.destroy(&ctx);
        image.destroy(&ctx);
        run
    })();
    tone.destroy(&ctx);
    let run = run?;
    let device = ctx.device_name.clone();
    crate::commands::finish_validated(ctx)?;
    let report = a.json.then(|| json(&a, &layout, &s, &run, img.nonfinite));
    write_png_atomically(&a.output, &CapturedFrame { width: w, height: h, ldr: run.ldr, hdr: Vec::new() })?;
    if let Some(report) = report {
        println!("{report}");
    }
    eprintln!("tone-mapped {} ({w}x{h}, {}) into {} on {}", a.input.display(), a.operator, a.output.display(), device);
    Ok(())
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
fn json(a: &TonemapArgs, layout: &BinLayout, s: &ShotTone, run: &ToneRun, nonfinite: usize) -> String {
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
    serde_json::json!({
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
    })
    .to_string()
}
