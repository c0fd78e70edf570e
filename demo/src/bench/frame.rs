//! `whiteout bench --frame --out DIR`: the whole `whiteout` frame (1280×720 by default, 4×
//! MSAA) measured against the targets: per-pass GPU time and whole-frame wall time over
//! `--runs` frames, the frame as a ratio to a plain forward frame of the same meshes, graph
//! compile time cold and from the plan cache, transient memory (unaliased, aliased,
//! peak-live), barriers, and the render graph's own targets (the synthetic deferred frame, and
//! aliased against peak-live on every built-in scene). Writes DIR/frame.json and DIR/frame.md.
//! Per-pass GPU times are reported as measurements only where the timestamp check
//! (`timestamp_check`: one pass doing twice another's work must read about twice, as draws and
//! as dispatches) holds; elsewhere — llvmpipe, which rasterizes draws after their timestamps —
//! frame.json flags them (`pass_gpu_ms_trusted: false`), frame.md leaves them out, and the
//! frame's wall time is the figure that holds.
use anyhow::{Context as _, Result};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::Context;
use whiteout_engine::frame::Target;
use whiteout_engine::renderer::SceneObjects;
use whiteout_engine::scene::Scene;
use whiteout_engine::stats::{median, Stats};
use super::common::{scene_path, scenes_dir, stamps_line};
use whiteout_engine::timestamp_check::TimestampCheck;

/// Compiles of each graph timed (the median is reported).
const COMPILES: usize = 21;

/// The same meshes, instances, lights and camera with every technique block taken out: what
/// `forward` alone costs for this geometry (morph meshes still blend; terrain, particles,
/// hair, ice and cloth are techniques, so they are not in it).
fn plain_forward(s: &Scene) -> Scene {
    let mut p = s.clone();
    p.sky = None;
    p.shadow = None;
    p.prt = None;
    p.light_cards.clear();
    p.particles = None;
    p.blocks.remove("hair");
    p.terrain = None;
    p.snow = None;
    p.blocks.remove("ice");
    p.cloth = None;
    p
}

/// Median compile time (ms) of `scene`'s frame graph, cold and from a warm plan cache, and its
/// live pass count.
fn compile_times(ctx: &Context, scene: &Scene, w: u32, h: u32) -> Result<(f64, f64, usize)> {
    let objects = SceneObjects::new(ctx, scene)?;
    let (graph, _) = objects.build(Target::Capture, Default::default(), w, h);
    let reqs = ctx.requirements();
    let timed = |f: &mut dyn FnMut()| {
        let v: Vec<f64> = (0..COMPILES)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        median(&v)
    };
    let mut passes = 0;
    let mut failed = None;
    let cold = timed(&mut || match graph.compile(reqs.as_ref()) {
        Ok(p) => passes = p.summary().passes.len(),
        Err(e) => failed = Some(e),
    });
    let mut cache = rendergraph::PlanCache::new();
    let _ = cache.get_or_compile(&graph, reqs.as_ref());
    let cached = timed(&mut || {
        if let Err(e) = cache.get_or_compile(&graph, reqs.as_ref()) {
            failed = Some(e);
        }
    });
    drop(reqs);
    objects.destroy(ctx);
    if let Some(e) = failed {
        anyhow::bail!("bench --frame: the whiteout graph does not compile: {e}");
    }
    Ok((cold, cached, passes))
}

/// Every built-in scene's planned transient bytes (640×360, this device's requirements):
/// (scene, aliased, peak-live).
fn scene_aliasing(ctx: &Context) -> Result<Vec<(String, u64, u64)>> {
    let mut names: Vec<String> = std::fs::read_dir(scenes_dir())?
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
        .collect();
    names.sort();
    let mut out = Vec::new();
    for n in names {
        let scene = Scene::load(&scene_path(&format!("{n}.toml")))?;
        let objects = SceneObjects::new(ctx, &scene)?;
        let (graph, _) = objects.build(Target::Capture, Default::default(), 640, 360);
        let plan = graph.compile(ctx.requirements().as_ref());
        objects.destroy(ctx);
        let t = plan.with_context(|| format!("{n}: the graph does not compile"))?.summary().transient_bytes;
        out.push((n, t.aliased, t.peak_live));
    }
    Ok(out)
}

fn capture(ctx: &Context, scene: Scene, (w, h): (u32, u32), runs: u32) -> Result<Stats> {
    let req = CaptureRequest { frames: runs.max(1), ..CaptureRequest::new(scene, w, h) };
    Ok(render_frames(ctx, &req)?.1)
}

/// `bench --frame`: writes `out`/frame.json and frame.md for the frame at `size`, `runs` frames.
pub(super) fn frame_cmd(ctx: &Context, out: &Path, size: (u32, u32), runs: u32) -> Result<()> {
    let stamps = whiteout_engine::timestamp_check::check(ctx, 3)?;
    let scene = Scene::load(&scene_path("whiteout.toml"))?;
    let full = capture(ctx, scene.clone(), size, runs)?;
    let plain = capture(ctx, plain_forward(&scene), size, runs)?;
    let (cold, cached, passes) = compile_times(ctx, &scene, size.0, size.1)?;
    let deferred = rendergraph::synthetic::deferred_frame(1920, 1080).compile(&rendergraph::NullDevice).context("the synthetic deferred frame does not compile")?.summary().transient_bytes;
    let scenes = scene_aliasing(ctx)?;
    let ratio = full.frame_wall_ms.median / plain.frame_wall_ms.median.max(1e-9);
    let per_pass_us = cold * 1e3 / passes.max(1) as f64;
    let t = &full.transient_bytes;
    let deferred_ratio = deferred.aliased as f64 / deferred.unaliased.max(1) as f64;
    let worst = scenes.iter().map(|(n, a, p)| (n.clone(), *a as f64 / (*p).max(1) as f64)).fold((String::new(), 0.0), |m, x| if x.1 > m.1 { x } else { m });
    let note = whiteout_engine::stats::pass_time_note(&ctx.device_name);
    let report = json!({
        "scene": "whiteout",
        "device": ctx.device_name,
        "width": size.0,
        "height": size.1,
        "msaa": 4,
        "frames": runs.max(1),
        "validation": ctx.validation,
        "pass_gpu_ms": full.pass_gpu_ms,
        "pass_gpu_ms_note": note,
        "pass_gpu_ms_trusted": stamps.draw.trusted && stamps.dispatch.trusted,
        "timestamp_check": stamps,
        "frame_wall_ms": full.frame_wall_ms,
        "plain_forward_frame_wall_ms": plain.frame_wall_ms,
        "frame_over_plain_forward": ratio,
        "compile_ms": { "cold": cold, "cached": cached, "passes": passes, "cold_us_per_pass": per_pass_us },
        "transient_bytes": { "unaliased": t.unaliased, "aliased": t.aliased, "peak_live": t.peak_live },
        "barriers": full.barriers,
        "targets": {
            "synthetic_deferred_aliased_over_unaliased": { "value": deferred_ratio, "target": 0.6, "met": deferred_ratio <= 0.6 },
            "worst_scene_aliased_over_peak_live": { "scene": worst.0, "value": worst.1, "target": 1.05, "met": worst.1 <= 1.05 },
            "compile_us_per_pass": { "value": per_pass_us, "target": 10.0, "met": per_pass_us <= 10.0 },
            "histogram_and_sh_project_over_copy": "in bench.md (whiteout bench --filter histogram, --filter sh_project): same-run copies",
        },
    });
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let md = markdown(&report, &scenes, &stamps);
    for (name, text) in [("frame.json", serde_json::to_string_pretty(&report)? + "\n"), ("frame.md", md.clone())] {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    eprint!("{md}");
    Ok(())
}

fn markdown(r: &serde_json::Value, scenes: &[(String, u64, u64)], stamps: &TimestampCheck) -> String {
    let mut md = format!(
        "# whiteout frame ({}x{}, 4× MSAA, {} frames, {})\n\n{}\n\n",
        r["width"], r["height"], r["frames"], r["device"].as_str().unwrap_or(""), r["pass_gpu_ms_note"].as_str().unwrap_or("")
    );
    let f = &r["frame_wall_ms"];
    writeln!(md, "- frame wall time: median {:.1} ms, p90 {:.1} ms", f["median"].as_f64().unwrap_or(0.0), f["p90"].as_f64().unwrap_or(0.0)).unwrap();
    writeln!(md, "- against a plain forward frame of the same meshes: {:.2}× ({:.1} ms)", r["frame_over_plain_forward"].as_f64().unwrap_or(0.0), r["plain_forward_frame_wall_ms"]["median"].as_f64().unwrap_or(0.0)).unwrap();
    let c = &r["compile_ms"];
    writeln!(md, "- graph compile: cold {:.3} ms ({} passes, {:.2} µs a pass), from the plan cache {:.4} ms", c["cold"].as_f64().unwrap_or(0.0), c["passes"], c["cold_us_per_pass"].as_f64().unwrap_or(0.0), c["cached"].as_f64().unwrap_or(0.0)).unwrap();
    let t = &r["transient_bytes"];
    writeln!(md, "- transient bytes: unaliased {}, aliased {}, peak-live {}; {} barrier batches", t["unaliased"], t["aliased"], t["peak_live"], r["barriers"]).unwrap();
    md.push_str("\n| target | value | target | met |\n|---|---|---|---|\n");
    for (k, v) in r["targets"].as_object().into_iter().flatten() {
        if let Some(value) = v["value"].as_f64() {
            writeln!(md, "| {k}{} | {value:.3} | {} | {} |", v["scene"].as_str().map(|s| format!(" ({s})")).unwrap_or_default(), v["target"], if v["met"].as_bool() == Some(true) { "met" } else { "not met" }).unwrap();
        }
    }
    let (line, trusted) = stamps_line(stamps);
    writeln!(md, "\n{line}").unwrap();
    if trusted {
        md.push_str("\n| pass | GPU ms (median) |\n|---|---|\n");
        for (p, ms) in r["pass_gpu_ms"].as_object().into_iter().flatten() {
            writeln!(md, "| {p} | {:.3} |", ms.as_f64().unwrap_or(0.0)).unwrap();
        }
    } else {
        md.push_str("Per-pass GPU times are left out (frame.json keeps them, flagged `pass_gpu_ms_trusted: false`).\n");
    }
    md.push_str("\n| scene (640×360) | aliased | peak-live | aliased / peak-live |\n|---|---|---|---|\n");
    for (n, a, p) in scenes {
        writeln!(md, "| {n} | {a} | {p} | {:.3} |", *a as f64 / (*p).max(1) as f64).unwrap();
    }
    md
}
