//! What each subcommand does.
use crate::cli::{CaptureArgs, Cli, Command, Common, GraphArgs, RunArgs};
use anyhow::{bail, Context as _, Result};
use std::path::Path;
use whiteout_engine::capture::{capture, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::Target;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scenes::BUILT_IN;
use whiteout_engine::window::{run, RunOptions};

pub fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Capture(a) => capture_cmd(a),
        Command::Graph(a) => graph_cmd(a),
    }
}

/// Resolves `--scene`: a built-in name. Scene files (`demo/scenes/<name>.toml`, or a path) come
/// with the scene-file work; until then a path is rejected with a clear message.
fn scene_name(common: &Common) -> Result<String> {
    let s = common.scene.as_str();
    if BUILT_IN.contains(&s) {
        return Ok(s.to_string());
    }
    if s.ends_with(".toml") || s.contains('/') {
        if !Path::new(s).exists() {
            bail!("{s}: no such scene file");
        }
        bail!("{s}: scene files are not supported yet; built-in scenes: {}", BUILT_IN.join(", "));
    }
    bail!("unknown scene {s:?}; built-in scenes: {}", BUILT_IN.join(", "))
}

fn context(common: &Common) -> Result<Context> {
    Ok(Context::new(&ContextDesc::from_env(common.device.clone()))?)
}

fn capture_cmd(a: CaptureArgs) -> Result<()> {
    let scene = scene_name(&a.common)?;
    if a.out.exists() && !a.out.is_dir() {
        bail!("{}: --out must be a directory", a.out.display());
    }
    let ctx = context(&a.common)?;
    let req = CaptureRequest { scene: scene.clone(), out_dir: a.out.clone(), frames: a.frames, width: a.width, height: a.height, fps: a.common.fps, time: a.time, renderdoc: a.renderdoc };
    let stats = capture(&ctx, &req)?;
    eprintln!(
        "captured {scene} ({}x{}, {} frames) on {} into {}: {} validation errors, {} warnings, {} non-finite pixels",
        stats.width,
        stats.height,
        stats.frames,
        stats.device,
        a.out.display(),
        stats.validation_errors,
        stats.validation_warnings,
        stats.nonfinite_pixels
    );
    Ok(())
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let scene = scene_name(&a.common)?;
    let opts = RunOptions {
        scene,
        context: ContextDesc::from_env(a.common.device.clone()),
        width: a.width,
        height: a.height,
        fps: a.common.fps,
        frames: a.frames,
        screenshot: a.screenshot.clone(),
        resize_every: a.resize_every,
    };
    let report = run(opts)?;
    eprintln!(
        "presented {} frames on {} ({} swapchain (re)creations): {} validation errors, {} warnings",
        report.frames, report.device, report.swapchain_recreations, report.validation_errors, report.validation_warnings
    );
    if let Some(path) = a.stats {
        let json = serde_json::json!({
            "frames": report.frames,
            "swapchain_recreations": report.swapchain_recreations,
            "graph_compiles": report.graph_compiles,
            "validation_errors": report.validation_errors,
            "validation_warnings": report.validation_warnings,
            "device": report.device,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n").with_context(|| format!("{}", path.display()))?;
    }
    Ok(())
}

fn graph_cmd(a: GraphArgs) -> Result<()> {
    let scene = scene_name(&a.common)?;
    let ctx = context(&a.common)?;
    let objects = SceneObjects::new(&ctx, &scene)?;
    let (graph, _) = objects.build(Target::Capture, a.width, a.height);
    let plan = compile(&ctx, &graph);
    objects.destroy(&ctx);
    let plan = plan?;
    if a.json {
        println!("{}", plan.summary().to_json(&scene));
        return Ok(());
    }
    let dot = graph.to_dot(&plan);
    match a.output {
        Some(path) => std::fs::write(&path, dot).with_context(|| format!("{}: cannot write DOT", path.display()))?,
        None => print!("{dot}"),
    }
    Ok(())
}
