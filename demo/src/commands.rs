//! What each subcommand does.
use crate::cli::{CaptureArgs, Cli, Command, Common, GraphArgs, RunArgs, WrinklePathArg};
use crate::tonemap::tonemap_cmd;
use anyhow::{bail, Context as _, Result};
use std::path::Path;
use whiteout_engine::capture::{capture, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::{Target, Views};
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;
use whiteout_engine::window::{run, RunOptions};

pub fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Capture(a) => capture_cmd(a),
        Command::Graph(a) => graph_cmd(a),
        Command::Tonemap(a) => tonemap_cmd(a),
        Command::Bench(a) => crate::bench::bench_cmd(a),
        Command::Sh(a) => crate::sh::sh_cmd(a),
        Command::BakePrt(a) => crate::bake_prt::bake_prt_cmd(a),
        Command::Shaders(a) => crate::shaders::shaders_cmd(a),
        Command::GpuModel(a) => crate::gpu_model::gpu_model_cmd(a),
    }
}

/// Where the built-in scene files live.
const SCENE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");

/// The names of the built-in scenes (`demo/scenes/*.toml`), sorted.
pub(crate) fn built_in() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(SCENE_DIR)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Resolves `--scene`: a built-in name (`demo/scenes/<name>.toml`) or a path to a `.toml`
/// file. Returns the output stem and the validated scene.
fn load_scene(common: &Common) -> Result<(String, Scene)> {
    let (stem, scene, _) = load_scene_path(common)?;
    Ok((stem, scene))
}

/// As [`load_scene`], with the file's path (for hot reload).
fn load_scene_path(common: &Common) -> Result<(String, Scene, std::path::PathBuf)> {
    let (stem, scene, path) = scene_path(&common.scene)?;
    if common.shot >= scene.shots.len() {
        bail!("--shot {}: {} has {} shot(s), numbered from 0", common.shot, path.display(), scene.shots.len());
    }
    Ok((stem, scene, path))
}

/// A `--scene` value, resolved and loaded: its output stem and the scene.
pub(crate) fn scene_by_name(s: &str) -> Result<(String, Scene)> {
    scene_path(s).map(|(stem, scene, _)| (stem, scene))
}

fn scene_path(s: &str) -> Result<(String, Scene, std::path::PathBuf)> {
    let looks_like_path = s.ends_with(".toml") || s.contains('/');
    let path = if looks_like_path { Path::new(s).to_path_buf() } else { Path::new(SCENE_DIR).join(format!("{s}.toml")) };
    if !path.is_file() {
        if looks_like_path {
            bail!("{s}: no such scene file");
        }
        bail!("unknown scene {s:?}; built-in scenes: {}", built_in().join(", "));
    }
    let stem = path.file_stem().and_then(|x| x.to_str()).unwrap_or("scene").to_string();
    let scene = Scene::load(&path)?;
    Ok((stem, scene, path))
}

fn context(common: &Common) -> Result<Context> {
    Ok(Context::new(&ContextDesc::from_env(common.device.clone()))?)
}

fn capture_cmd(a: CaptureArgs) -> Result<()> {
    let (name, mut scene) = load_scene(&a.common)?;
    whiteout_engine::window::apply_wrinkle_path(&mut scene, a.wrinkle_path.map(WrinklePathArg::engine))?;
    let views = parse_views(&a.views, a.overlay)?;
    out_dir_flag(&a.out, "--out")?;
    let ctx = context(&a.common)?;
    crate::test_hooks::leak_a_buffer_if_asked(&ctx)?;
    let req = CaptureRequest { name: name.clone(), scene, out_dir: a.out.clone(), frames: a.frames, width: a.width, height: a.height, fps: a.common.fps, time: a.time, shot: a.common.shot, renderdoc: a.renderdoc, views };
    let stats = capture(ctx, &req)?;
    eprintln!(
        "captured {name} ({}x{}, {} frames) on {} into {}: {} validation errors, {} warnings, {} non-finite pixels",
        stats.width,
        stats.height,
        stats.frames,
        stats.device,
        a.out.display(),
        stats.validation_errors,
        stats.validation_warnings,
        stats.nonfinite_pixels
    );
    // `capture` fails before writing anything when validation reported a message.
    Ok(())
}

fn run_cmd(a: RunArgs) -> Result<()> {
    let (_, scene, path) = load_scene_path(&a.common)?;
    let opts = RunOptions {
        scene,
        shot: a.common.shot,
        context: ContextDesc::from_env(a.common.device.clone()),
        width: a.width,
        height: a.height,
        fps: a.common.fps,
        frames: a.frames,
        screenshot: a.screenshot.clone(),
        resize_every: a.resize_every,
        scene_path: Some(path),
        views: Default::default(),
        frames_in_flight: a.frames_in_flight as usize,
        wrinkle_path: a.wrinkle_path.map(WrinklePathArg::engine),
        shader_dir: shader_dir(&a),
        quit_on_stdin_close: a.quit_on_stdin_close,
    };
    let report = run(opts)?;
    eprintln!(
        "presented {} frames on {} ({} swapchain (re)creations): {} validation errors, {} warnings",
        report.frames, report.device, report.swapchain_recreations, report.validation_errors, report.validation_warnings
    );
    if let Some(path) = a.stats {
        let mut json = serde_json::json!({
            "frames": report.frames,
            "swapchain_recreations": report.swapchain_recreations,
            "graph_compiles": report.graph_compiles,
            "scene_reloads": report.scene_reloads,
            "scene_reload_errors": report.scene_reload_errors,
            "shader_reloads": report.shader_reloads,
            "shader_reload_errors": report.shader_reload_errors,
            "shader_error": report.shader_error,
            "validation_errors": report.validation_errors,
            "validation_warnings": report.validation_warnings,
            "frames_in_flight": a.frames_in_flight,
            "device": report.device,
            "frame_ms": { "median": whiteout_engine::stats::median(&report.clock.all_ms), "p90": whiteout_engine::frame_clock::quantile(&report.clock.all_ms, 0.9) },
            "pass_gpu_ms": report.clock.pass_ms.iter().map(|(k, v)| (k.clone(), whiteout_engine::stats::median(v))).collect::<std::collections::BTreeMap<_, _>>(),
            "pass_gpu_ms_note": whiteout_engine::stats::pass_time_note(&report.device),
            "minimized_wakeups": report.minimized_wakeups,
            "minimized_s": report.minimized_s,
            "minimized": { "timeouts": report.minimized_timeouts, "events": report.minimized_events, "spins": report.minimized_spins, "redraws": report.minimized_redraws },
            "title": report.title,
        });
        // What the scene's techniques measured (`seam::Technique::stats`), beside the rest.
        json.as_object_mut().expect("a JSON object").extend(report.techniques.clone());
        std::fs::write(&path, serde_json::to_string_pretty(&json)? + "\n").with_context(|| format!("{}", path.display()))?;
    }
    if report.validation_errors + report.validation_warnings > 0 {
        bail!("validation reported {} errors and {} warnings", report.validation_errors, report.validation_warnings);
    }
    Ok(())
}

/// The GLSL tree `run` watches: `--shader-dir`, else the source tree's `glsl/` (built-in
/// scenes resolve to the source tree too) when it is there.
fn shader_dir(a: &RunArgs) -> Option<std::path::PathBuf> {
    let source = Path::new(whiteout_engine::shader_watch::SOURCE_DIR);
    match &a.shader_dir {
        _ if a.no_shader_watch => None,
        Some(d) => Some(d.clone()),
        None => source.is_dir().then(|| source.to_path_buf()),
    }
}

fn graph_cmd(a: GraphArgs) -> Result<()> {
    let (name, scene) = load_scene(&a.common)?;
    let views = parse_views(&a.views, a.overlay)?;
    // Without --device the plan comes from the null device (lavapipe's model): no driver is
    // opened, nothing is baked or uploaded. With --device NAME, that device is asked.
    let ctx = match &a.common.device {
        None => Context::null(whiteout_engine::context::null::LAVAPIPE),
        Some(_) => context(&a.common)?,
    };
    let objects = SceneObjects::new(&ctx, &scene)?;
    let (graph, _) = objects.build(Target::Capture, views, a.width, a.height);
    let plan = compile(&ctx, &graph);
    objects.destroy(&ctx);
    let plan = plan?;
    if let Some(path) = &a.timeline {
        let svg = plan.timeline_svg();
        std::fs::write(path, svg).with_context(|| format!("{}: cannot write the timeline", path.display()))?;
    }
    if a.json {
        println!("{}", plan.summary().to_json(&name));
        return Ok(());
    }
    let dot = graph.to_dot_view(&plan, a.dot_view.rendergraph());
    match a.output {
        Some(path) => std::fs::write(&path, dot).with_context(|| format!("{}: cannot write DOT", path.display()))?,
        None if a.timeline.is_some() => {}
        None => print!("{dot}"),
    }
    Ok(())
}

/// Every output-directory flag behaves alike (`capture --out`, `tonemap --out-dir`, `bench
/// --out`, `shaders --out`): a missing directory is created when the command writes, and a path
/// that exists but is not a directory is refused before any work starts.
pub fn out_dir_flag(dir: &Path, flag: &str) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        bail!("{}: {flag} must be a directory (it exists and is not one)", dir.display());
    }
    Ok(())
}

/// Tears the context down and fails a command whose GPU work drew validation messages (when
/// validation is on), those raised at teardown (objects never freed) included. Call it before
/// writing any output: a failing command writes nothing.
pub fn finish_validated(ctx: whiteout_engine::context::Context) -> anyhow::Result<()> {
    let validation = ctx.validation;
    let report = ctx.finish();
    let counts = report.counts;
    if validation && counts.errors + counts.warnings > 0 {
        anyhow::bail!("validation reported {} errors and {} warnings", counts.errors, counts.warnings);
    }
    Ok(())
}

/// `--view NAME…` (the registered techniques' views) and `--overlay` (the tone map's).
fn parse_views(names: &[String], overlay: bool) -> Result<Views> {
    let mut views = Views::parse(names, &whiteout_engine::techniques::views()).map_err(anyhow::Error::msg)?;
    if overlay {
        views.set(whiteout_engine::techniques::tonemap::OVERLAY_VIEW.name, true);
    }
    Ok(views)
}
