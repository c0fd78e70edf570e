//! `whiteout gpu-model`: a lower bound on a Radeon's frame time, from a model, not a
//! measurement. Per pass it takes the shader invocations a capture counts (pipeline-statistics
//! queries, on lavapipe in CI) at the asked resolution, ACO's inverse throughput for the GPU's
//! family (RADV's compile-only device, as `whiteout shaders`), and the bytes the plan declares;
//! `docs/gpu-model.md` gives the formulas, the GPU table's sources and the assumptions.
pub mod gpus;
pub mod model;

use anyhow::{bail, Context as _, Result};
use model::{Costs, FrameBound, Limit, PassInput};
use serde_json::json;
use std::fmt::Write as _;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::stats::Stats;

/// Said wherever a figure of this command is shown.
pub const LABEL: &str = "a lower bound from a model, not a measurement";

/// The model's assumptions, in the report and the JSON.
pub const ASSUMPTIONS: [&str; 6] = [
    "caches are ignored: every declared byte crosses DRAM once per direction (all mips, layers and MSAA samples of each resource a pass reads or writes)",
    "so a pass that covers a small part of its attachments is charged for all of them: its memory term can exceed what it moves (cloth: some 54,000 fragments at 1080p, charged for two whole 4x MSAA targets), and there the figure is the model's, not a bound",
    "within a pass, ALU, memory and ROP work overlap perfectly: the pass takes the largest of the three",
    "passes do not overlap: the frame takes their sum",
    "raster, geometry, primitive and command-processor throughput are not modelled, nor are barriers' drains",
    "invocations are lavapipe's counts (no helper lanes, no partial waves: waves = invocations / wave size); the clock is the boost clock; a pass binding several pipelines costs its cheapest",
];

#[derive(clap::Args, Debug)]
pub struct GpuModelArgs {
    /// The scene: a built-in name or a path to a .toml file.
    #[arg(long)]
    pub scene: String,
    /// The GPU modelled: rx6800xt, rx7900xtx or rx580.
    #[arg(long)]
    pub gpu: String,
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
    /// Print JSON on stdout instead of the Markdown report.
    #[arg(long)]
    pub json: bool,
    /// The device that counts the invocations (default: the first, lavapipe in CI).
    #[arg(long)]
    pub device: Option<String>,
}

pub fn gpu_model_cmd(a: GpuModelArgs) -> Result<()> {
    let gpu = gpus::by_name(&a.gpu)?;
    if a.width == 0 || a.height == 0 {
        bail!("--width and --height must be at least 1 (got {}x{})", a.width, a.height);
    }
    let (name, scene) = crate::commands::scene_by_name(&a.scene)?;
    whiteout_engine::context::compile_only::check_family(gpu.family)?;
    let stats = measure(&scene, a.width, a.height, a.device.clone()).with_context(|| format!("{name}: counting the passes' work"))?;
    let validation = std::env::var("WHITEOUT_VALIDATION").is_ok_and(|v| v == "1");
    let run = crate::shaders::compile_family(gpu.family, &[(name.clone(), scene)], validation)?;
    let passes = inputs(&stats)?;
    let bound = model::frame_bound(&gpu, &passes, &costs(&run))?;
    let alu_tex = weighted_alu_tex(&run, &passes);
    if a.json {
        let mut j = to_json(&gpu, &name, &stats, &bound);
        j["alu_tex_weighted_by_fragments"] = json!(alu_tex);
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        print!("{}", markdown(&gpu, &name, &stats, &bound));
        match alu_tex {
            Some(r) => println!("\nALU:Tex weighted by fragment invocations: {r:.1}:1 (the seed: 13:1; static instruction counts, loops counted once; a pass's fragment pipelines share its invocations equally)."),
            None => println!("\nALU:Tex weighted by fragment invocations: no fragment shader samples a texture."),
        }
    }
    Ok(())
}

/// One frame of the scene at `width`×`height`, with its passes' statistics; nothing written.
pub(crate) fn measure(scene: &whiteout_engine::scene::Scene, width: u32, height: u32, device: Option<String>) -> Result<Stats> {
    let ctx = Context::new(&ContextDesc::from_env(device))?;
    if !ctx.has_pipeline_statistics() {
        bail!("{} does not count pipeline statistics (pipelineStatisticsQuery): the model needs its invocation counts", ctx.device_name);
    }
    let req = CaptureRequest::new(scene.clone(), width, height);
    let result = render_frames(&ctx, &req).map(|(_, s)| s);
    crate::commands::finish_validated(ctx)?;
    Ok(result?)
}

/// The model's per-pass inputs from a capture's statistics, in execution order, without the
/// capture's host readbacks (a displayed frame has none; its present blit is not modelled).
pub fn inputs(stats: &Stats) -> Result<Vec<PassInput>> {
    let Some(inv) = &stats.invocations else { bail!("{}: the capture counted no pipeline statistics", stats.device) };
    stats
        .passes
        .iter()
        .filter(|p| !whiteout_engine::frame::CAPTURE_READBACKS.contains(&p.as_str()))
        .map(|p| {
            let (Some(i), Some(b)) = (inv.get(p), stats.pass_bytes.get(p)) else { bail!("pass {p}: no statistics or declared bytes") };
            Ok(PassInput {
                name: p.clone(),
                invocations: [i.vertex, i.fragment, i.compute],
                read_bytes: b.read,
                written_bytes: b.written,
                colour_attachments: b.colour_attachments,
                pipelines: stats.pass_pipelines.get(p).cloned().unwrap_or_default(),
            })
        })
        .collect()
}

/// ACO's per-invocation cost of every compiled pipeline's stages.
pub fn costs(run: &crate::shaders::FamilyRun) -> Costs {
    let mut c = Costs::default();
    for p in &run.pipelines {
        for e in &p.report.executables {
            for stage in model::STAGES.iter().filter(|s| e.stages.contains(s)) {
                c.add(&p.report.name, stage, e.stat("Inverse Throughput"), e.subgroup_size);
            }
        }
    }
    c
}

/// The fragment stages' VALU ÷ texture instructions, each pass's fragment pipelines weighted by
/// its fragment invocations (shared equally among them, every permutation of a name averaged).
pub fn weighted_alu_tex(run: &crate::shaders::FamilyRun, passes: &[PassInput]) -> Option<f64> {
    let frag = |name: &str| -> Option<(f64, f64)> {
        let found: Vec<&crate::shaders::IsaCounts> = run.pipelines.iter().filter(|c| c.report.name == name).flat_map(|c| c.stages.iter().filter(|s| s.stage == "frag").map(|s| &s.counts)).collect();
        let n = found.len() as f64;
        (n > 0.0).then(|| (found.iter().map(|c| f64::from(c.valu)).sum::<f64>() / n, found.iter().map(|c| f64::from(c.texture)).sum::<f64>() / n))
    };
    let (mut alu, mut tex) = (0.0, 0.0);
    for p in passes.iter().filter(|p| p.invocations[1] > 0.0) {
        let shaders: Vec<(f64, f64)> = p.pipelines.iter().filter_map(|n| frag(n)).collect();
        let share = p.invocations[1] / shaders.len().max(1) as f64;
        for (a, t) in shaders {
            alu += share * a;
            tex += share * t;
        }
    }
    (tex > 0.0).then(|| alu / tex)
}

fn us(s: f64) -> String {
    format!("{:.1}", s * 1e6)
}

fn markdown(gpu: &gpus::Gpu, scene: &str, stats: &Stats, b: &FrameBound) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# {scene} on a modelled {}: {:.3} ms a frame at {}x{}, {LABEL}\n", gpu.marketing, b.frame_s * 1e3, stats.width, stats.height);
    let _ = writeln!(
        md,
        "{} CUs × {} SIMDs, wave{}, {} MHz boost, {} GB/s, {} ROPs; ACO for {} (RADV compile-only); invocations counted on {}.\n",
        gpu.compute_units, gpu.simds_per_cu, gpu.wave_size, gpu.boost_clock_mhz, gpu.bandwidth_gb_s, gpu.rops, gpu.family, stats.device
    );
    let _ = writeln!(md, "| pass | vertex | fragment | compute | MB read + written | ALU µs | memory µs | ROP µs | bound µs | limit |");
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for p in &b.passes {
        let i = stats.invocations.as_ref().and_then(|m| m.get(&p.pass)).copied().unwrap_or_default();
        let bytes = stats.pass_bytes.get(&p.pass).map_or(0, |x| x.read + x.written);
        let _ = writeln!(
            md,
            "| {} | {:.0} | {:.0} | {:.0} | {:.2} | {} | {} | {} | {} | {:?} |",
            p.pass, i.vertex, i.fragment, i.compute, bytes as f64 / 1e6, us(p.alu_s), us(p.memory_s), us(p.rop_s), us(p.bound_s), p.limit
        );
    }
    let part = |l: Limit| b.by_limit(l) * 1e3;
    let _ = writeln!(md, "\nFrame: {:.3} ms ({:.3} ALU-limited, {:.3} memory-limited, {:.3} ROP-limited).", b.frame_s * 1e3, part(Limit::Alu), part(Limit::Memory), part(Limit::Rop));
    let top: Vec<String> = b.dominant(3).iter().map(|p| format!("{} {} µs ({:?})", p.pass, us(p.bound_s), p.limit)).collect();
    let _ = writeln!(md, "Dominant: {}.\n\nAssumptions:", top.join(", "));
    for a in ASSUMPTIONS {
        let _ = writeln!(md, "- {a}");
    }
    md
}

fn to_json(gpu: &gpus::Gpu, scene: &str, stats: &Stats, b: &FrameBound) -> serde_json::Value {
    json!({
        "kind": LABEL,
        "scene": scene,
        "width": stats.width,
        "height": stats.height,
        "counted_on": stats.device,
        "gpu": { "name": gpu.name, "marketing": gpu.marketing, "family": gpu.family, "compute_units": gpu.compute_units, "simds_per_cu": gpu.simds_per_cu, "wave_size": gpu.wave_size, "boost_clock_mhz": gpu.boost_clock_mhz, "bandwidth_gb_s": gpu.bandwidth_gb_s, "rops": gpu.rops },
        "frame_bound_ms": b.frame_s * 1e3,
        "by_limit_ms": { "alu": b.by_limit(Limit::Alu) * 1e3, "memory": b.by_limit(Limit::Memory) * 1e3, "rop": b.by_limit(Limit::Rop) * 1e3 },
        "passes": b.passes.iter().map(|p| json!({ "pass": p.pass, "alu_us": p.alu_s * 1e6, "memory_us": p.memory_s * 1e6, "rop_us": p.rop_s * 1e6, "bound_us": p.bound_s * 1e6, "limit": p.limit, "pipelines": stats.pass_pipelines.get(&p.pass), "invocations": stats.invocations.as_ref().and_then(|m| m.get(&p.pass)), "bytes": stats.pass_bytes.get(&p.pass) })).collect::<Vec<_>>(),
        "assumptions": ASSUMPTIONS,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::{Compiled, FamilyRun, IsaCounts, StageFigures};
    use whiteout_engine::context::PipelineReport;

    fn pipeline(name: &str, valu: u32, texture: u32) -> Compiled {
        let report = PipelineReport { name: name.into(), bind_point: "graphics", shaders: vec![], executables: vec![] };
        let stages = vec![StageFigures { stage: "frag".into(), counts: IsaCounts { valu, texture, ..Default::default() }, waves: 16.0 }];
        Compiled { id: name.into(), report, scenes: vec![], stages }
    }

    #[test]
    fn alu_tex_is_weighted_by_each_pass_fragment_invocations() {
        let run = FamilyRun { family: "navi21".into(), device: String::new(), scenes: vec![], pipelines: vec![pipeline("p1", 10, 1), pipeline("p2", 30, 0), pipeline("p3", 10, 2)], weighted_alu_tex: None };
        let pass = |frag: f64, pipelines: &[&str]| PassInput { invocations: [0.0, frag, 0.0], pipelines: pipelines.iter().map(|s| s.to_string()).collect(), ..Default::default() };
        // 1,000 fragments of p1; 3,000 shared by p2 and p3: ALU 1000·10 + 1500·30 + 1500·10 =
        // 70,000 over texture 1000·1 + 1500·2 = 4,000 (each permutation once would be 50 ÷ 3).
        let r = weighted_alu_tex(&run, &[pass(1000.0, &["p1"]), pass(3000.0, &["p2", "p3"])]).unwrap();
        assert_eq!(r, 17.5);
        assert_eq!(weighted_alu_tex(&run, &[pass(1000.0, &["p2"])]), None, "no texture instruction, no ratio");
    }
}
