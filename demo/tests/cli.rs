//! The `whiteout` binary as a user runs it: help, errors, captures against golden frames, and
//! the window under Xvfb. GPU runs set WHITEOUT_VALIDATION=1 and fail on any message.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whiteout() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whiteout"));
    c.env("WHITEOUT_VALIDATION", "1");
    // The tests' PRT bakes stay apart from the user's cache.
    c.env("WHITEOUT_CACHE", std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-cache"));
    c
}

fn run(args: &[&str]) -> Output {
    whiteout().args(args).output().expect("spawn whiteout")
}

/// Runs `whiteout` on a machine with no Vulkan driver: the loader is pointed at a driver file
/// that does not exist (both the current and the older variable).
fn run_without_driver(args: &[&str]) -> Output {
    let missing = std::env::temp_dir().join("whiteout-no-such-driver.json");
    whiteout().args(args).env("VK_DRIVER_FILES", &missing).env("VK_ICD_FILENAMES", &missing).output().expect("spawn whiteout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn assert_clean_failure(o: &Output, needle: &str) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, got success; stderr: {err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
}

#[test]
fn help_and_version() {
    let o = run(&["--help"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for cmd in ["run", "capture", "graph"] {
        assert!(out.contains(cmd), "--help lacks {cmd}: {out}");
    }
    let v = run(&["--version"]);
    assert!(String::from_utf8_lossy(&v.stdout).starts_with(&format!("whiteout {}", env!("CARGO_PKG_VERSION"))));
}

#[test]
fn unknown_scene_is_a_clear_error() {
    let o = run(&["capture", "--scene", "nosuch", "--out", "/tmp/x"]);
    assert_clean_failure(&o, "unknown scene \"nosuch\"; built-in scenes: cloth, face, hair, height_fog, ice, lighting, lightmap, materials, particles, prt, smoke, terrain, tonemap, whiteout");
}

#[test]
fn bad_scene_file_gives_path_line_col_and_writes_nothing() {
    let dir = scratch("badscene");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(repo().join("demo/scenes/smoke.toml")).unwrap().replace("fov_deg = 45.0", "fov_deg = 45.0\nfov = 50.0");
    let path = dir.join("bad.toml");
    std::fs::write(&path, &text).unwrap();
    let line = text.lines().position(|l| l.starts_with("fov = ")).unwrap() + 1;
    let out = dir.join("out");
    let o = run(&["capture", "--scene", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_clean_failure(&o, &format!("{}:{line}:1: unknown field `fov`", path.display()));
    assert!(!out.exists(), "a failed capture wrote {}", out.display());
}

#[test]
fn scene_given_as_a_path_captures() {
    let dir = scratch("scenepath");
    let o = run(&["capture", "--scene", repo().join("demo/scenes/smoke.toml").to_str().unwrap(), "--out", dir.to_str().unwrap(), "--width", "64", "--height", "36"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("smoke.png").is_file());
}

#[test]
fn shot_out_of_range_is_rejected() {
    let o = run(&["capture", "--scene", "smoke", "--shot", "7", "--out", "/tmp/x"]);
    assert_clean_failure(&o, "--shot 7:");
}

#[test]
fn missing_scene_file_is_a_clear_error() {
    let o = run(&["capture", "--scene", "/no/such/scene.toml", "--out", "/tmp/x"]);
    assert_clean_failure(&o, "/no/such/scene.toml: no such scene file");
}

#[test]
fn unknown_flag_is_a_clear_error() {
    let o = run(&["capture", "--scene", "smoke", "--out", "/tmp/x", "--bogus"]);
    assert_clean_failure(&o, "unexpected argument '--bogus'");
}

#[test]
fn zero_width_is_rejected() {
    let o = run(&["capture", "--out", "/tmp/x", "--width", "0"]);
    assert_clean_failure(&o, "--width");
}

#[test]
fn out_path_that_is_a_file_is_rejected_and_nothing_is_written() {
    let dir = scratch("outfile");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let o = run(&["capture", "--out", file.to_str().unwrap()]);
    assert_clean_failure(&o, "--out must be a directory");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Captures a built-in scene as CI does and checks it against ci/golden with FLIP.
fn capture_matches_golden(scene: &str) {
    capture_matches_golden_with(scene, &[]);
}

fn capture_matches_golden_with(scene: &str, extra: &[&str]) {
    let dir = scratch(scene);
    let mut args = vec!["capture", "--scene", scene, "--out", dir.to_str().unwrap(), "--frames", "8"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "capture failed: {}", stderr(&o));
    for f in [format!("{scene}.png"), format!("{scene}.exr"), "stats.json".into()] {
        assert!(dir.join(&f).is_file(), "{f} missing");
    }
    let stats = read_json(&dir.join("stats.json"));
    assert_eq!(stats["validation_errors"], 0, "{stats}");
    assert_eq!(stats["validation_warnings"], 0, "{stats}");
    assert_eq!(stats["nonfinite_pixels"], 0, "{stats}");
    assert_eq!(stats["frames"], 8);
    assert_eq!((stats["width"].as_u64(), stats["height"].as_u64()), (Some(640), Some(360)));
    assert!(stats["device"].as_str().is_some_and(|d| !d.is_empty()));
    let (median, p90) = (stats["frame_wall_ms"]["median"].as_f64().unwrap(), stats["frame_wall_ms"]["p90"].as_f64().unwrap());
    assert!(median > 0.0 && p90 >= median, "frame_wall_ms: {stats}");
    let passes = stats["passes"].as_array().unwrap();
    assert!(!passes.is_empty());
    for p in passes {
        assert!(stats["pass_gpu_ms"][p.as_str().unwrap()].is_number(), "no GPU time for {p}");
    }
    assert_graph_plans_the_capture(scene, extra, &stats);
    assert_matches_golden(scene, &dir.join(format!("{scene}.png")), &stats);
}

/// The golden check (`whiteout_ci::check`): exact on the build recorded in
/// `ci/golden/MESA_VERSION`, no visible pixel on another; a failing or missing golden writes
/// the capture under the target directory's `golden-report/` and fails. Only
/// `WHITEOUT_UPDATE_GOLDENS=1` (`ci/update-goldens.sh`) writes `ci/golden`.
fn assert_matches_golden(scene: &str, png: &Path, stats: &serde_json::Value) {
    let field = |k: &str| stats[k].as_str().unwrap_or_else(|| panic!("stats.json lacks {k}: {stats}")).to_string();
    let running = whiteout_ci::Build { driver: field("driver"), device: field("device") };
    let report = whiteout_ci::report_dir(Path::new(env!("CARGO_TARGET_TMPDIR")));
    let update = whiteout_ci::update_requested(scene);
    match whiteout_ci::check(scene, png, &repo().join("ci/golden"), &report, &running, update) {
        Ok(whiteout_ci::Outcome::Pass(_)) => {}
        Ok(whiteout_ci::Outcome::Updated { golden, before }) => eprintln!("WHITEOUT_UPDATE_GOLDENS=1: wrote {} (was: {before:?})", golden.display()),
        Ok(whiteout_ci::Outcome::Fail { report, golden_build, actual, difference }) => panic!(
            "{scene} does not match its golden: {report} (golden from {golden_build}, this is {running}); see {} and {} (ci/update-goldens.sh {scene} accepts it)",
            actual.display(),
            difference.display()
        ),
        Ok(whiteout_ci::Outcome::MissingGolden { actual }) => panic!("{scene} has no golden; the capture is in {} (ci/update-goldens.sh {scene} records it)", actual.display()),
        Err(e) => panic!("{scene}: {e}"),
    }
}

/// `whiteout graph --json` without a Vulkan driver plans what the capture planned: the same
/// live and culled passes, barrier batches and transient bytes (stats.json).
fn assert_graph_plans_the_capture(scene: &str, extra: &[&str], stats: &serde_json::Value) {
    let mut args = vec!["graph", "--scene", scene, "--json", "--width", "640", "--height", "360"];
    args.extend(extra.iter().filter(|a| **a == "--overlay"));
    let o = run_without_driver(&args);
    assert!(o.status.success(), "graph without a driver failed: {}", stderr(&o));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["passes", "culled_passes", "barriers", "transient_bytes"] {
        assert_eq!(plan[key], stats[key], "{scene}: {key} of `graph` without a driver differs from the capture's");
    }
}

#[test]
fn smoke_capture_matches_golden() {
    capture_matches_golden("smoke");
}

/// The garment's wrinkles on the default path (the geometry shader on lavapipe) and on the
/// compute fallback: the same golden, and stats.json says which path ran.
#[test]
fn cloth_capture_matches_golden_on_both_wrinkle_paths() {
    // At 1.4 s into her dance the elbows and shoulders are bent (the golden's frame).
    for (extra, path) in [(&["--time", "1.4"][..], "gs"), (&["--time", "1.4", "--wrinkle-path", "compute"][..], "compute")] {
        capture_matches_golden_with("cloth", extra);
        let dir = std::env::temp_dir().join(format!("whiteout-cli-cloth-{}", std::process::id()));
        let stats = read_json(&dir.join("stats.json"));
        assert_eq!(stats["wrinkle_path"], path, "{stats}");
    }
}

/// `--wrinkle-path` on a scene without cloth is one clear error.
#[test]
fn wrinkle_path_without_cloth_is_an_error() {
    let dir = scratch("wrinkle-path-face");
    let o = run(&["capture", "--scene", "face", "--out", dir.to_str().unwrap(), "--wrinkle-path", "gs"]);
    assert_clean_failure(&o, "--wrinkle-path gs: the scene has no [cloth]");
    assert!(!dir.exists(), "nothing written");
}

/// The face rig blends more than 128 targets in the captured frame (stats.json says how many).
#[test]
fn face_capture_matches_golden() {
    capture_matches_golden("face");
    // capture_matches_golden's directory (scratch's name, without clearing it).
    let dir = std::env::temp_dir().join(format!("whiteout-cli-face-{}", std::process::id()));
    let stats = read_json(&dir.join("stats.json"));
    let active = stats["morph_targets_active"].as_u64().expect("stats.json has morph_targets_active");
    assert!(active > 128, "{active} targets active in the captured frame");
    assert!(stats["morph_chunks_visited"].as_u64().is_some_and(|v| v > 0), "{stats}");
}

/// Textured glTF models with their own materials (BoxTextured, TextureTransformTest,
/// ClearCoatTest's normal maps) under the sky.
#[test]
fn materials_capture_matches_golden() {
    capture_matches_golden("materials");
}

#[test]
fn lighting_capture_matches_golden() {
    capture_matches_golden("lighting");
}

#[test]
fn lightmap_capture_matches_golden() {
    capture_matches_golden("lightmap");
}

#[test]
fn whiteout_capture_matches_golden() {
    capture_matches_golden("whiteout");
}

/// The tone-map scene is captured with its overlay on (histogram, ceilings, map, curve).
#[test]
fn ice_capture_matches_golden() {
    capture_matches_golden("ice");
}

#[test]
fn terrain_capture_matches_golden() {
    capture_matches_golden("terrain");
}

#[test]
fn height_fog_capture_matches_golden() {
    capture_matches_golden("height_fog");
}

#[test]
fn hair_capture_matches_golden() {
    capture_matches_golden("hair");
}

#[test]
fn particles_capture_matches_golden() {
    capture_matches_golden("particles");
}

#[test]
fn prt_capture_matches_golden() {
    capture_matches_golden("prt");
}

#[test]
fn tonemap_capture_matches_golden() {
    capture_matches_golden_with("tonemap", &["--overlay"]);
}

#[test]
fn every_built_in_scene_has_a_golden_capture_test() {
    let tested = ["cloth", "face", "hair", "height_fog", "ice", "lighting", "lightmap", "materials", "particles", "prt", "smoke", "terrain", "tonemap", "whiteout"];
    assert_eq!(built_in_scenes(), tested, "add a *_capture_matches_golden test for each new scene");
}

#[test]
fn graph_json_lists_live_passes_and_transient_bytes() {
    let o = run(&["graph", "--scene", "smoke", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scene"], "smoke");
    assert_eq!(v["passes"][0], "forward");
    let tb = &v["transient_bytes"];
    assert!(tb["aliased"].as_u64().unwrap() <= tb["unaliased"].as_u64().unwrap());
    assert!(tb["peak_live"].as_u64().unwrap() <= tb["aliased"].as_u64().unwrap());
}

/// Tests that start Xvfb take turns: `xvfb-run -a` started by several tests at once can race
/// for the same display number.
fn xvfb_turn() -> std::sync::MutexGuard<'static, ()> {
    static XVFB: std::sync::Mutex<()> = std::sync::Mutex::new(());
    XVFB.lock().unwrap_or_else(|p| p.into_inner())
}

fn have(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
}

/// The window path under Xvfb: hundreds of presented frames, forced resizes (swapchain
/// re-creation), a screenshot, and zero validation messages.
#[test]
fn window_runs_under_xvfb_with_zero_validation_messages() {
    if !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI");
        eprintln!("skipping: xvfb-run not installed");
        return;
    }
    let _turn = xvfb_turn();
    let dir = scratch("window");
    std::fs::create_dir_all(&dir).unwrap();
    let (shot, stats) = (dir.join("live.png"), dir.join("run.json"));
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", env!("CARGO_BIN_EXE_whiteout"), "run", "--scene", "smoke"])
        .args(["--frames", "300", "--resize-every", "100", "--width", "320", "--height", "200"])
        .arg("--screenshot")
        .arg(&shot)
        .arg("--stats")
        .arg(&stats)
        .env("WHITEOUT_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "run failed: {}", stderr(&o));
    let s = read_json(&stats);
    assert_eq!(s["frames"], 300, "{s}");
    assert_eq!(s["validation_errors"], 0, "{s}");
    assert_eq!(s["validation_warnings"], 0, "{s}");
    assert!(s["swapchain_recreations"].as_u64().unwrap() >= 3, "resizes did not re-create the swapchain: {s}");
    // Two window sizes alternate, so the plan cache compiles exactly two graph shapes.
    assert_eq!(s["graph_compiles"], 2, "the plan cache did not serve repeated sizes: {s}");
    // The frame time: in the title (median of the last 60 frames) and in the stats.
    let (median, p90) = (s["frame_ms"]["median"].as_f64().unwrap(), s["frame_ms"]["p90"].as_f64().unwrap());
    assert!(median > 0.0 && p90 >= median, "frame_ms {s}");
    let title = s["title"].as_str().unwrap();
    assert!(title.starts_with("Whiteout — smoke — ") && title.ends_with(" fps)") && title.contains(" ms ("), "title {title:?}");
    for p in ["forward", "tonemap"] {
        assert!(s["pass_gpu_ms"][p].as_f64().is_some_and(|t| t >= 0.0), "no GPU time for {p}: {s}");
    }
    assert!(s["pass_gpu_ms_note"].as_str().is_some(), "{s}");
    let img = whiteout_ci::load_png(&shot).unwrap();
    assert!(img.width > 0 && img.data.iter().any(|&b| b > 150), "screenshot is blank");
}

/// Runs `scene` in a window under Xvfb with validation for `frames` frames at 640×360 with `n`
/// frames in flight; returns the stats and the last frame's PNG.
fn run_in_flight(scene: &str, frames: u32, n: u32, name: &str) -> (serde_json::Value, Vec<u8>) {
    let dir = scratch(name);
    std::fs::create_dir_all(&dir).unwrap();
    let (shot, stats) = (dir.join("last.png"), dir.join("run.json"));
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", env!("CARGO_BIN_EXE_whiteout"), "run", "--scene", scene, "--width", "640", "--height", "360"])
        .args(["--frames", &frames.to_string(), "--frames-in-flight", &n.to_string()])
        .arg("--screenshot")
        .arg(&shot)
        .arg("--stats")
        .arg(&stats)
        .env("WHITEOUT_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "run failed: {}", stderr(&o));
    (read_json(&stats), std::fs::read(&shot).unwrap())
}

/// The showcase with two frames in flight (the default) for 300 frames: synchronization
/// validation sees every frame, the swapchain and the per-frame buffers, and reports nothing.
#[test]
fn whiteout_runs_300_frames_with_two_in_flight_under_sync_validation() {
    if !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI");
        return;
    }
    let _turn = xvfb_turn();
    let (s, png) = run_in_flight("whiteout", 300, 2, "inflight300");
    assert_eq!((s["frames"].as_u64(), s["frames_in_flight"].as_u64()), (Some(300), Some(2)), "{s}");
    assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
    assert!(!png.is_empty());
}

/// Frames are deterministic (simulated time), so the last frame is byte-identical with one or
/// two frames in flight: the per-frame copies hold the same data.
#[test]
fn two_frames_in_flight_show_what_one_shows() {
    if !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI");
        return;
    }
    let _turn = xvfb_turn();
    let (s1, one) = run_in_flight("whiteout", 13, 1, "inflight1");
    let (s2, two) = run_in_flight("whiteout", 13, 2, "inflight2");
    for s in [&s1, &s2] {
        assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
    }
    assert!(one == two, "the last frame differs between one and two frames in flight");
}

#[test]
fn missing_vulkan_driver_says_what_to_install() {
    let o = whiteout().args(["capture", "--out", "/tmp/whiteout-no-driver"]).env("VK_ICD_FILENAMES", "/nonexistent/icd.json").env("VK_DRIVER_FILES", "/nonexistent/icd.json").output().unwrap();
    assert_clean_failure(&o, "apt-get install mesa-vulkan-drivers");
    assert!(!Path::new("/tmp/whiteout-no-driver/stats.json").exists(), "nothing may be written");
}

/// The built-in scenes (`demo/scenes/*.toml`), sorted.
fn built_in_scenes() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(repo().join("demo/scenes"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
        .collect();
    v.sort();
    v
}

// `whiteout graph`'s DOT goldens and timeline: tests/graph.rs.

/// GFXReconstruct (Debian 0.9.18) delimits frames by vkQueuePresentKHR, so it records the
/// window path: record frame N of `run` under Xvfb, replay it with a screenshot, and compare
/// the replayed frame with the screenshot `run` took of the same frame, with FLIP.
#[test]
fn gfxreconstruct_capture_replays_to_the_same_frame() {
    if !have("gfxrecon-replay") || !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "gfxreconstruct or xvfb-run is missing in CI");
        eprintln!("skipping: gfxreconstruct not installed");
        return;
    }
    let _turn = xvfb_turn();
    let dir = scratch("gfxr");
    std::fs::create_dir_all(dir.join("replay")).unwrap();
    let live = dir.join("live.png");
    let xvfb = ["-a", "-s", "-screen 0 800x600x24"];
    let o = Command::new("xvfb-run")
        .args(xvfb)
        .arg(env!("CARGO_BIN_EXE_whiteout"))
        .args(["run", "--scene", "smoke", "--frames", "5", "--width", "320", "--height", "200", "--screenshot"])
        .arg(&live)
        .arg("--stats")
        .arg(dir.join("run.json"))
        .env("WHITEOUT_VALIDATION", "1")
        .env("VK_INSTANCE_LAYERS", "VK_LAYER_LUNARG_gfxreconstruct")
        .env("GFXRECON_CAPTURE_FILE", dir.join("smoke.gfxr"))
        .env("GFXRECON_CAPTURE_FRAMES", "5")
        .output()
        .unwrap();
    assert!(o.status.success(), "recording failed: {}", stderr(&o));
    let s = read_json(&dir.join("run.json"));
    assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
    let capture = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "gfxr"))
        .expect("no .gfxr file was written");
    let r = Command::new("xvfb-run")
        .args(xvfb)
        // The recording enabled the validation layer's own VK_EXT_validation_features; the
        // replay runs without the layer, so it drops what its device lacks.
        .args(["gfxrecon-replay", "--remove-unsupported", "--screenshot-all", "--screenshot-dir"])
        .arg(dir.join("replay"))
        .arg(&capture)
        .output()
        .unwrap();
    assert!(r.status.success(), "replay failed: {}", String::from_utf8_lossy(&r.stdout));
    let shot = std::fs::read_dir(dir.join("replay")).unwrap().filter_map(|e| e.ok().map(|e| e.path())).next().expect("replay wrote no screenshot");
    let replayed = image::open(&shot).unwrap().to_rgb8();
    let replayed = whiteout_ci::Rgb { width: replayed.width(), height: replayed.height(), data: replayed.into_raw() };
    let (report, _) = whiteout_ci::flip(&whiteout_ci::load_png(&live).unwrap(), &replayed).unwrap();
    assert!(report.passes(), "the replayed frame differs from the live one: {report:?}");
}

/// The strings of `<string name="FIELD" ...>VALUE</string>` elements in RenderDoc's XML.
fn xml_strings(xml: &str, field: &str) -> Vec<String> {
    let open = format!("<string name=\"{field}\"");
    xml.lines()
        .filter_map(|l| l.trim().strip_prefix(open.as_str()))
        .filter_map(|rest| rest.split_once('>').and_then(|(_, v)| v.strip_suffix("</string>")).map(str::to_string))
        .collect()
}

/// `whiteout capture --renderdoc` under `renderdoccmd capture`: the .rdc, converted to XML,
/// holds every live pass's label and the debug name of every graph resource.
#[test]
fn renderdoc_capture_names_every_pass_and_graph_resource() {
    if !have("renderdoccmd") {
        assert!(std::env::var_os("CI").is_none(), "renderdoc is missing in CI");
        eprintln!("skipping: renderdoc not installed");
        return;
    }
    let dir = scratch("renderdoc");
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new("renderdoccmd")
        .args(["capture", "-c"])
        .arg(dir.join("smoke"))
        .args(["-w", env!("CARGO_BIN_EXE_whiteout"), "capture", "--scene", "smoke", "--frames", "3", "--renderdoc", "--out"])
        .arg(dir.join("out"))
        .env("WHITEOUT_VALIDATION", "1")
        .output()
        .unwrap();
    let stats = read_json(&dir.join("out/stats.json"));
    assert_eq!((stats["validation_errors"].as_u64(), stats["validation_warnings"].as_u64()), (Some(0), Some(0)), "{stats} {}", stderr(&o));
    let rdc = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok().map(|e| e.path())).find(|p| p.extension().is_some_and(|e| e == "rdc"));
    let rdc = rdc.unwrap_or_else(|| panic!("no .rdc written: {}", stderr(&o)));
    let xml_path = dir.join("smoke.xml");
    let c = Command::new("renderdoccmd").args(["convert", "-f"]).arg(&rdc).arg("-o").arg(&xml_path).args(["-c", "xml"]).output().unwrap();
    assert!(c.status.success(), "convert failed: {}", String::from_utf8_lossy(&c.stdout));
    let xml = std::fs::read_to_string(&xml_path).unwrap();
    let labels = xml_strings(&xml, "pLabelName");
    let names = xml_strings(&xml, "ObjectName");
    for pass in stats["passes"].as_array().unwrap() {
        assert!(labels.iter().any(|l| l == pass.as_str().unwrap()), "no label for pass {pass}: {labels:?}");
    }
    let dot = run(&["graph", "--scene", "smoke", "--dot-view", "resources"]);
    let dot = String::from_utf8_lossy(&dot.stdout);
    let resources: Vec<&str> = dot.lines().filter(|l| l.contains("shape=ellipse")).filter_map(|l| l.split("label=\"").nth(1)?.split('@').next()).collect();
    assert!(resources.len() >= 6, "{resources:?}");
    for r in resources {
        assert!(names.iter().any(|n| n == r), "graph resource {r} has no debug name in the capture");
    }
}

fn touch_with_age(path: &Path, text: &str, age: u64) {
    std::fs::write(path, text).unwrap();
    let t = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_800_000_000 + age);
    std::fs::File::options().write(true).open(path).unwrap().set_modified(t).unwrap();
}

/// Hot reload in the window: a bad edit is reported (PATH:LINE:COL) while the last good scene
/// keeps running; a good edit is swapped in. Waits on the program's own report of the bad
/// edit before making the good one, and on its first presented frame before the bad one, so it
/// does not depend on timing.
#[test]
fn run_hot_reloads_the_scene_and_survives_a_bad_edit() {
    use std::io::{BufRead, BufReader};
    if !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI");
        return;
    }
    let _turn = xvfb_turn();
    let dir = scratch("reload");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("live.toml");
    let good = std::fs::read_to_string(repo().join("demo/scenes/smoke.toml")).unwrap();
    touch_with_age(&scene, &good, 0);
    let stats = dir.join("run.json");
    let mut child = Command::new("xvfb-run")
        // --frames is only a backstop against a hang: the run ends when the test closes stdin.
        .args(["-a", "-s", "-screen 0 800x600x24", env!("CARGO_BIN_EXE_whiteout"), "run", "--frames", "100000", "--width", "160", "--height", "100"])
        .args(["--quit-on-stdin-close", "--no-shader-watch"])
        .arg("--scene")
        .arg(&scene)
        .arg("--stats")
        .arg(&stats)
        .env("WHITEOUT_VALIDATION", "1")
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stdin = child.stdin.take();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    // Edit only once the window is presenting, so the edit cannot race the first load.
    let started = lines.by_ref().map_while(Result::ok).find(|l| l.contains("Esc or closing the window quits"));
    assert!(started.is_some(), "run never started presenting");
    touch_with_age(&scene, &good.replace("fov_deg = 45.0", "fov_deg = 45.0\nzoom = 2"), 1);
    let reported = lines.by_ref().map_while(Result::ok).find(|l| l.contains("scene reload failed"));
    let reported = reported.expect("the bad edit was not reported");
    assert!(reported.contains("live.toml:") && reported.contains("unknown field `zoom`"), "{reported}");
    touch_with_age(&scene, &good.replace("[0.02, 0.025, 0.035]", "[0.2, 0.1, 0.05]"), 2);
    // Waits for the run's own report of the swap, not for a frame count.
    let swapped = lines.by_ref().map_while(Result::ok).find(|l| l.starts_with("scene reload at frame"));
    assert!(swapped.is_some(), "the run ended before reporting the good edit");
    drop(stdin);
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(child.wait().unwrap().success(), "{rest:?}");
    let s = read_json(&stats);
    assert_eq!(s["scene_reload_errors"], 1, "{s}");
    assert_eq!(s["scene_reloads"], 1, "{s}");
    assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
}

/// `--view shadow_frustum` adds its pass to the graph and draws the frustum into the capture;
/// without a shadow light, or with an unknown view, it is a clear error.
#[test]
fn shadow_frustum_view_is_a_pass_that_draws_lines() {
    let dir = scratch("frustum");
    let (plain, viewed) = (dir.join("plain"), dir.join("viewed"));
    let o = run(&["capture", "--scene", "lighting", "--out", plain.to_str().unwrap(), "--width", "320", "--height", "180"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["capture", "--scene", "lighting", "--view", "shadow_frustum", "--out", viewed.to_str().unwrap(), "--width", "320", "--height", "180"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stats = read_json(&viewed.join("stats.json"));
    assert!(stats["passes"].as_array().unwrap().iter().any(|p| p == "shadow_frustum"), "{stats}");
    assert!(!read_json(&plain.join("stats.json"))["passes"].as_array().unwrap().iter().any(|p| p == "shadow_frustum"));
    assert_eq!(stats["validation_errors"], 0, "{stats}");
    let (a, b) = (whiteout_ci::load_png(&plain.join("lighting.png")).unwrap(), whiteout_ci::load_png(&viewed.join("lighting.png")).unwrap());
    let changed = a.data.chunks_exact(3).zip(b.data.chunks_exact(3)).filter(|(x, y)| x != y).count();
    assert!(changed > 50, "the frustum lines changed only {changed} pixels");
    assert_clean_failure(&run(&["capture", "--scene", "smoke", "--view", "shadow_frustum", "--out", dir.join("x").to_str().unwrap()]), "needs a scene with a [shadow] light");
    assert_clean_failure(&run(&["capture", "--view", "bogus", "--out", dir.join("y").to_str().unwrap()]), "unknown view \"bogus\"");
}

const SUNRISE: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";

/// `whiteout tonemap --json` on a real HDR sky: the keys of conventions.md, `bins + 1`
/// counts that sum to the pixel count exactly, a LUT in [0, 1] that never decreases, and a
/// PNG of the input's size.
#[test]
fn tonemap_command_writes_the_png_and_the_json_of_conventions() {
    let dir = scratch("tonemap-cmd");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("sunrise.png");
    for op in ["ward", "curve", "ward+curve"] {
        let o = run(&["tonemap", "--input", SUNRISE, "--output", png.to_str().unwrap(), "--operator", op, "--bins", "64", "--json"]);
        assert!(o.status.success(), "{op}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for key in ["operator", "bins", "log2_min", "log2_max", "counts", "underflow", "nonfinite_input_pixels", "iterations", "fallback", "exposure", "lut"] {
            assert!(!v[key].is_null(), "{op}: no {key:?} in {v}");
        }
        let counts: Vec<u64> = v["counts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).collect();
        assert_eq!(counts.len(), 65);
        assert_eq!(counts.iter().sum::<u64>(), 1024 * 512, "{op}: counts must sum to the pixel count");
        assert_eq!(v["underflow"].as_u64(), Some(counts[0]));
        let lut: Vec<f64> = v["lut"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
        assert_eq!(lut.len(), 64);
        assert!(lut.iter().all(|x| (0.0..=1.0).contains(x)) && lut.windows(2).all(|w| w[1] >= w[0]), "{op}: {lut:?}");
        assert!(v["iterations"].as_u64().unwrap() <= 40);
        assert!(v["exposure"].as_f64().is_some_and(|e| e.is_finite() && e > 0.0));
        let img = image::open(&png).unwrap();
        assert_eq!((img.width(), img.height()), (1024, 512));
    }
}

/// `--ward-loop` on a peaky image (90 % of the pixels in two adjacent bins): the strict loop's
/// final map stays within 1.05 of its ceiling, Radiance's does not, and `ceiling_excess` says
/// so in the JSON (null for `curve`, which has no Ward map).
#[test]
fn tonemap_ward_loop_strict_keeps_the_ceiling_that_radiance_overshoots() {
    use whiteout_engine::techniques::tonemap::histogram::BinLayout;
    let dir = scratch("tonemap-ward-loop");
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (256u32, 128u32);
    let layout = BinLayout::default();
    let lum = whiteout_engine::techniques::tonemap::ward::peaky_image((w * h) as usize, layout.centre_log2(64), layout.width(), 0.9, 16.0, 5);
    let hdr = lum.iter().flat_map(|&l| [half::f16::from_f32(l); 3].into_iter().chain([half::f16::ONE])).collect();
    let exr = dir.join("peaky.exr");
    whiteout_engine::capture::write_exr(&exr, &whiteout_engine::capture::CapturedFrame { width: w, height: h, ldr: Vec::new(), hdr }).unwrap();
    let png = dir.join("peaky.png");
    let excess = |ward_loop: &str, op: &str| {
        let o = run(&["tonemap", "--input", exr.to_str().unwrap(), "--output", png.to_str().unwrap(), "--operator", op, "--ward-loop", ward_loop, "--json"]);
        assert!(o.status.success(), "{ward_loop}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["ward_loop"], ward_loop, "{v}");
        if op == "ward" {
            assert_eq!(v["fallback"], "none", "{ward_loop}: {v}");
        }
        v["ceiling_excess"].as_f64()
    };
    let strict = excess("strict", "ward").expect("ceiling_excess for ward");
    let radiance = excess("radiance", "ward").expect("ceiling_excess for ward");
    assert!(strict <= 1.05, "strict: final slope / ceiling {strict}");
    assert!(radiance > 1.5, "radiance: final slope / ceiling {radiance}");
    assert_eq!(excess("strict", "curve"), None, "curve has no Ward map");
    assert_clean_failure(&run(&["tonemap", "--input", exr.to_str().unwrap(), "--output", png.to_str().unwrap(), "--ward-loop", "loose"]), "--ward-loop");
}

#[test]
fn tonemap_command_rejects_bad_input_with_one_line_and_writes_nothing() {
    let dir = scratch("tonemap-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("out.png");
    let not_exr = dir.join("not.exr");
    std::fs::write(&not_exr, b"this is not an EXR").unwrap();
    let out = png.to_str().unwrap();
    let jpg = dir.join("out.jpg");
    // A missing --out-dir is created only when a PNG is written (a failed run leaves none).
    let fresh = dir.join("fresh");
    let cases: &[(&[&str], &str)] = &[
        (&["tonemap", "--input", "/nonexistent.exr", "--output", out], "nonexistent.exr"),
        (&["tonemap", "--input", not_exr.to_str().unwrap(), "--output", out], "not.exr"),
        (&["tonemap", "--input", SUNRISE, "--output", out, "--operator", "reinhard"], "--operator"),
        (&["tonemap", "--input", SUNRISE, "--output", out, "--bins", "0"], "bins"),
        (&["tonemap", "--input", SUNRISE, "--output", out, "--log2-min", "5", "--log2-max", "1"], "log2_min < log2_max"),
        (&["tonemap", "--input", SUNRISE, "--output", jpg.to_str().unwrap()], ".png"),
        (&["tonemap", "--input", SUNRISE, SUNRISE, "--output", out], "--out-dir"),
        (&["tonemap", "--input", SUNRISE, "--output", out, "--out-dir", dir.to_str().unwrap()], "--out-dir"),
        (&["tonemap", "--input", SUNRISE, "/elsewhere/sunrise.exr", "--out-dir", dir.to_str().unwrap()], "would both be written"),
        (&["tonemap", "--input", SUNRISE, "--out-dir", not_exr.to_str().unwrap()], "--out-dir must be a directory"),
        (&["tonemap", "--input", "/nonexistent.exr", "--out-dir", fresh.to_str().unwrap()], "nonexistent.exr"),
        (&["tonemap", "--input", SUNRISE], "--output"),
    ];
    for (args, needle) in cases {
        let o = run(args);
        assert_clean_failure(&o, needle);
        assert_eq!(stderr(&o).trim().lines().count(), 1, "one line: {}", stderr(&o));
        assert!(!png.exists() && !dir.join("out.png.partial").exists() && !fresh.exists(), "{args:?} wrote output");
    }
}

/// Batch `tonemap` over Blender's 8 skies in one process writes DIR/<stem>.png for each, byte
/// for byte what one process per image writes, and one JSON line per image naming its input.
#[test]
fn batch_tonemap_matches_single_image_tonemap_bit_for_bit() {
    let skies = ["city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset"].map(|n| format!("/usr/share/blender/datafiles/studiolights/world/{n}.exr"));
    let dir = scratch("tonemap-batch");
    let (batch, single) = (dir.join("batch"), dir.join("single"));
    for d in [&batch, &single] {
        std::fs::create_dir_all(d).unwrap();
    }
    let mut args = vec!["tonemap", "--json", "--out-dir", batch.to_str().unwrap(), "--input"];
    args.extend(skies.iter().map(String::as_str));
    let o = run(&args);
    assert!(o.status.success(), "batch: {}", stderr(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), skies.len(), "one JSON line per image");
    for (sky, line) in skies.iter().zip(&lines) {
        assert_eq!(line["input"].as_str(), Some(sky.as_str()));
        let stem = Path::new(sky).file_stem().unwrap().to_str().unwrap();
        let one = single.join(format!("{stem}.png"));
        let o = run(&["tonemap", "--input", sky, "--output", one.to_str().unwrap()]);
        assert!(o.status.success(), "{sky}: {}", stderr(&o));
        let (a, b) = (std::fs::read(batch.join(format!("{stem}.png"))).unwrap(), std::fs::read(&one).unwrap());
        assert!(a == b, "{stem}: the batch PNG differs from the single-image one");
    }
}

/// `whiteout bench` at the configuration of the README's accuracy bands: the CSV and markdown
/// table with a row per knob value (error against its reference beside the median GPU time,
/// and the device), the PNG plot, and every README band held.
fn bench_once() -> &'static (String, String) {
    static RUN: std::sync::OnceLock<(String, String)> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch("bench");
        let o = whiteout().args(["bench", "--out", dir.to_str().unwrap(), "--runs", "1", "--width", "96", "--height", "54"]).env("WHITEOUT_VALIDATION", "1").output().unwrap();
        assert!(o.status.success(), "bench failed (it fails on any validation message): {}", stderr(&o));
        let csv = std::fs::read_to_string(dir.join("bench.csv")).unwrap();
        let md = std::fs::read_to_string(dir.join("bench.md")).unwrap();
        // One 520 × 420 panel per technique, four to a row (bench::plot::size).
        let mut techniques: Vec<String> = csv_rows(&csv).into_iter().map(|r| r["technique"].clone()).collect();
        techniques.sort();
        techniques.dedup();
        let n = techniques.len() as u32;
        let plot = image::open(dir.join("bench.png")).unwrap();
        assert_eq!((plot.width(), plot.height()), (520 * n.min(4), 420 * n.div_ceil(4)), "one panel per technique ({techniques:?})");
        (csv, md)
    })
}

/// bench.csv's header.
const BENCH_COLUMNS: [&str; 10] = ["technique", "knob", "value", "error", "error_metric", "reference", "gpu_ms_median", "gpu_ms_p90", "wall_ms_median", "device"];

/// bench.csv's records after the header (RFC 4180: the device name holds a comma), by column.
fn csv_rows(csv: &str) -> Vec<std::collections::HashMap<&'static str, String>> {
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    assert_eq!(r.headers().unwrap().iter().collect::<Vec<_>>(), BENCH_COLUMNS);
    r.records().map(|rec| BENCH_COLUMNS.into_iter().zip(rec.unwrap().iter().map(str::to_string)).collect()).collect()
}

#[test]
fn bench_writes_csv_and_markdown_rows_for_each_knob() {
    let (csv, md) = bench_once();
    let rows = csv_rows(csv);
    for (knob, n) in [("bins", 4), ("histogram", 2), ("curve", 5), ("tone_input", 2), ("ward_loop", 6), ("ice_rays", 5), ("terrain_lod_distance", 5), ("terrain_shader", 3), ("snow", 2), ("scene_colour", 2), ("sh_project_coeffs", 15), ("sh_project_irradiance", 15), ("sh_weights", 2), ("prt_l1", 2), ("prt_window", 3), ("particle_shadow", 2), ("min_max_size", 4), ("min_max_blur", 4), ("particle_count", 3), ("morph_targets", 5), ("morph_storage", 2), ("wrinkle_path", 2), ("texture_lod", 5), ("height_fog_steps", 5)] {
        assert_eq!(rows.iter().filter(|r| r["knob"] == knob).count(), n, "{knob} rows in {csv}");
    }
    let techniques = ["tonemap", "prt", "particles", "shadow", "terrain", "snow", "ice", "morph", "cloth", "materials", "height_fog"];
    for r in &rows {
        assert_eq!(r.len(), BENCH_COLUMNS.len(), "{r:?}");
        let (err, ms): (f64, f64) = (r["error"].parse().unwrap(), r["gpu_ms_median"].parse().unwrap());
        let (p90, wall): (f64, f64) = (r["gpu_ms_p90"].parse().unwrap(), r["wall_ms_median"].parse().unwrap());
        assert!(err.is_finite() && err >= 0.0 && ms.is_finite() && ms >= 0.0, "{r:?}");
        // Nearest-rank p90 ≥ median; a run's passes lie inside its wall time, run by run, so
        // the medians keep that order (the CSV's 4 decimals round each by ≤ 5e-5 ms).
        assert!(p90 >= ms && wall.is_finite() && wall > 0.0 && wall + 1e-4 >= ms, "{r:?}");
        assert!(!r["device"].is_empty(), "no device in {r:?}");
        assert!(techniques.contains(&r["technique"].as_str()), "technique {:?} is not a module's name: {r:?}", r["technique"]);
        let reference = r["reference"].as_str();
        let named = ["f64 twin", "fp32 render", "1024-ray"].contains(&reference) || (reference.starts_with("none (") && reference.ends_with(')') && reference.len() > 8);
        assert!(named, "reference {reference:?} is not one of f64 twin, fp32 render, 1024-ray or none (reason): {r:?}");
    }
    assert!(md.contains("| knob |") && md.contains("histogram_scatter / copy_reference") && md.contains("sh_project (order 4, 64²) / copy_reference") && md.contains("min_max_depth / depth-only pass"), "{md}");
    assert!(md.contains("max \\|c − c_ref\\| / c0"), "a | inside a metric must be escaped in the markdown table: {md}");
    assert!(md.contains("Timestamp check on "), "bench.md must say whether the device's timestamps measure passes: {md}");
    if md.contains("they do not measure passes here") {
        // Then the copy-ratio targets are timed by the wall probe instead.
        for family in ["histogram_scatter", "histogram_compute", "sh_project (order 4, 64²)"] {
            assert!(md.contains(&format!("{family} / copy_reference by wall time")), "no wall-time ratio for {family}: {md}");
        }
    }
    // The engine's default is starred in bench.md: once a knob (once per input for ward_loop),
    // never for the workloads and scene choices.
    let starred = |knob: &str| md.lines().filter(|l| l.split('|').nth(2).is_some_and(|k| k.trim() == knob) && l.split('|').nth(3).is_some_and(|v| v.trim().ends_with(" *"))).count();
    for (knob, n) in [("bins", 1), ("histogram", 1), ("curve", 1), ("tone_input", 1), ("ward_loop", 3), ("scene_colour", 1), ("ice_rays", 1), ("terrain_lod_distance", 1), ("terrain_shader", 1), ("sh_project_coeffs", 1), ("sh_weights", 1), ("prt_l1", 1), ("prt_window", 1), ("particle_shadow", 1), ("min_max_size", 1), ("min_max_blur", 1), ("morph_storage", 1), ("wrinkle_path", 1), ("texture_lod", 1), ("height_fog_steps", 1), ("morph_targets", 0), ("particle_count", 0), ("snow", 0)] {
        assert_eq!(starred(knob), n, "default rows of {knob} in {md}");
    }
}

/// A `--filter` that selects no knob is one clear error, before any device work, and writes
/// nothing.
#[test]
fn bench_with_a_filter_that_matches_no_knob_names_the_words_it_takes() {
    let dir = scratch("bench-no-knob");
    let o = run(&["bench", "--out", dir.to_str().unwrap(), "--filter", "no_such_knob"]);
    let e = stderr(&o);
    assert!(!o.status.success() && e.trim().lines().count() == 1, "{e}");
    assert!(e.contains("\"no_such_knob\" matches no knob") && e.contains("sh_project") && e.contains("texture_lod"), "{e}");
    assert!(!dir.join("bench.csv").exists(), "nothing may be written");
}

/// `bench --frame`: frame.json holds the whole whiteout frame's figures — per-pass GPU time
/// for every live pass, frame wall time, the ratio to a plain forward frame, compile times
/// cold and cached, transient bytes, barriers and each target with its verdict — and frame.md
/// says what llvmpipe's times mean.
#[test]
fn bench_frame_writes_the_whole_frame_s_figures() {
    let dir = scratch("bench-frame");
    let o = whiteout().args(["bench", "--frame", "--out", dir.to_str().unwrap(), "--runs", "2", "--width", "320", "--height", "180"]).output().unwrap();
    assert!(o.status.success(), "bench --frame failed: {}", stderr(&o));
    let f = read_json(&dir.join("frame.json"));
    for p in ["forward", "cube_capture", "shadow_map", "particles", "terrain", "ice", "morph", "cloth", "tonemap"] {
        assert!(f["pass_gpu_ms"][p].as_f64().is_some_and(|t| t >= 0.0), "no GPU time for {p}: {f}");
    }
    let wall = f["frame_wall_ms"]["median"].as_f64().unwrap();
    let plain = f["plain_forward_frame_wall_ms"]["median"].as_f64().unwrap();
    assert!(wall > 0.0 && plain > 0.0 && (f["frame_over_plain_forward"].as_f64().unwrap() - wall / plain).abs() < 1e-9, "{f}");
    let c = &f["compile_ms"];
    assert!(c["cold"].as_f64().unwrap() > 0.0 && c["cached"].as_f64().unwrap() >= 0.0 && c["passes"].as_u64().unwrap() >= 30, "{f}");
    let t = &f["transient_bytes"];
    let (u, a, p) = (t["unaliased"].as_u64().unwrap(), t["aliased"].as_u64().unwrap(), t["peak_live"].as_u64().unwrap());
    assert!(p <= a && a <= u && a > 0, "transient bytes {t}");
    assert!(f["barriers"].as_u64().unwrap() > 0);
    for k in ["synthetic_deferred_aliased_over_unaliased", "worst_scene_aliased_over_peak_live", "compile_us_per_pass"] {
        let target = &f["targets"][k];
        assert!(target["value"].as_f64().is_some() && target["met"].is_boolean(), "{k}: {target}");
    }
    let md = std::fs::read_to_string(dir.join("frame.md")).unwrap();
    assert!(md.contains("frame wall time") && md.contains("plain forward"), "{md}");
    let stamps = &f["timestamp_check"];
    for pair in ["draw", "dispatch"] {
        let p = &stamps[pair];
        assert!(p["once_ms"].as_f64().is_some() && p["twice_ms"].as_f64().is_some() && p["ratio"].as_f64().is_some() && p["trusted"].is_boolean(), "{pair}: {stamps}");
    }
    let trusted = f["pass_gpu_ms_trusted"].as_bool().expect("pass_gpu_ms_trusted");
    assert_eq!(trusted, stamps["draw"]["trusted"] == true && stamps["dispatch"]["trusted"] == true, "{f}");
    assert!(md.contains("Timestamp check on ") && md.contains("| pass | GPU ms") == trusted, "per-pass times in frame.md exactly where the timestamps hold: {md}");
    if f["device"].as_str().unwrap().contains("llvmpipe") {
        assert!(md.contains("rasterized after their timestamps") && !trusted, "frame.md must say what llvmpipe's times mean: {md}");
    }
}

/// docs/benchmarks.md's "Accuracy bands that CI holds": each row's error in bench.csv (same
/// configuration) lies within its band, and each stated figure within its own band.
#[test]
fn bench_accuracy_stays_within_the_documented_bands() {
    let doc = std::fs::read_to_string(repo().join("docs/benchmarks.md")).unwrap();
    let table = doc.split("<!-- bench-bands:begin -->").nth(1).and_then(|t| t.split("<!-- bench-bands:end -->").next()).expect("docs/benchmarks.md's band table");
    let bands: Vec<Vec<String>> = table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| knob"))
        .map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert!(bands.len() >= 20, "{table}");
    let (csv, _) = bench_once();
    for b in &bands {
        let [knob, value, figure, low, high] = &b[..] else { panic!("band row {b:?}") };
        let (figure, low, high): (f64, f64, f64) = (figure.parse().unwrap(), low.parse().unwrap(), high.parse().unwrap());
        assert!(low <= figure && figure <= high, "docs/benchmarks.md figure {figure} of {knob} {value} outside its own band [{low}, {high}]");
        let row = csv_rows(csv).into_iter().find(|r| r["knob"] == *knob && r["value"] == *value).unwrap_or_else(|| panic!("no bench row {knob} {value} in {csv}"));
        let err: f64 = row["error"].parse().unwrap();
        assert!(low <= err && err <= high, "{knob} {value}: error {err} outside docs/benchmarks.md's band [{low}, {high}] (figure {figure})");
    }
}

/// A user's window session under a window manager (openbox), driven by xdotool
/// (`ci/window-sequence.sh`): resizes, minimize and restore, 20 rapid resizes, Escape. No
/// validation message, no crash, a swapchain re-creation at most once per size change (plus
/// the first and the restore), and a minimized window that sleeps instead of spinning.
#[test]
fn a_window_session_with_resizes_and_minimize_stays_clean_and_idle_when_minimized() {
    for tool in ["xvfb-run", "xdotool", "openbox"] {
        if !have(tool) {
            assert!(std::env::var_os("CI").is_none(), "{tool} is missing in CI");
            eprintln!("skipping: {tool} not installed");
            return;
        }
    }
    let _turn = xvfb_turn();
    let dir = scratch("window-session");
    std::fs::create_dir_all(&dir).unwrap();
    let stats = dir.join("run.json");
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", "bash"])
        .arg(repo().join("ci/window-sequence.sh"))
        .arg(env!("CARGO_BIN_EXE_whiteout"))
        .arg(&stats)
        .env("WHITEOUT_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "the session failed: {}", stderr(&o));
    let changes: u64 = String::from_utf8_lossy(&o.stdout).trim().parse().expect("the script prints its size changes");
    let s = read_json(&stats);
    assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
    let made = s["swapchain_recreations"].as_u64().unwrap();
    // The first swapchain, one per size change, and at most two for minimize and restore.
    assert!(made >= 2 && made <= 1 + changes + 2, "{made} swapchains for {changes} size changes: {s}");
    // Minimized, the loop waits: every wake-up is a wait that ran out or an event, none is a
    // poll that went round without waiting, and no frame is drawn. Counted by what woke the
    // loop, not by time, so a loaded machine neither fails nor passes it.
    let m = &s["minimized"];
    let count = |k: &str| m[k].as_u64().unwrap_or_else(|| panic!("no minimized.{k}: {s}"));
    assert!(count("timeouts") + count("events") >= 2, "the window was never seen minimized and waiting: {s}");
    assert_eq!((count("spins"), count("redraws")), (0, 0), "minimized, the loop spun or drew: {s}");
}

/// Every built-in scene under the best-practices and AMD checks raises only the messages
/// docs/checks.md explains ("Best-practices and AMD checks"), no error, and each explained one
/// is still raised somewhere (a fixed warning leaves the table).
#[test]
fn best_practices_and_amd_warnings_are_only_the_documented_ones() {
    let doc = std::fs::read_to_string(repo().join("docs/checks.md")).unwrap();
    let table = doc.split("<!-- best-practices:begin -->").nth(1).and_then(|t| t.split("<!-- best-practices:end -->").next()).expect("docs/checks.md's table");
    let explained: Vec<String> = table.lines().filter_map(|l| l.strip_prefix("| UNASSIGNED-")).map(|l| format!("UNASSIGNED-{}", l.split(' ').next().unwrap())).collect();
    assert!(explained.len() >= 3, "{table}");
    let mut seen = std::collections::BTreeSet::new();
    for scene in built_in_scenes() {
        let dir = scratch(&format!("best-practices-{scene}"));
        let o = whiteout()
            .args(["capture", "--scene", &scene, "--out", dir.to_str().unwrap(), "--frames", "1", "--width", "96", "--height", "64"])
            .env("VK_LAYER_ENABLES", "VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT:VALIDATION_CHECK_ENABLE_VENDOR_SPECIFIC_AMD")
            .output()
            .unwrap();
        let err = stderr(&o);
        // The debug messenger logs each message as "[… LEVEL …context::debug] <message id>: …".
        let logged: Vec<(&str, &str)> = err.lines().filter_map(|l| l.split_once("context::debug] ")).collect();
        assert!(logged.iter().all(|(head, _)| !head.contains("ERROR")), "{scene}: a validation error: {err}");
        // Best-practices messages are warnings, and a capture that raised one writes nothing
        // (docs/checks.md): it fails naming 0 errors, or succeeds when the scene raised none.
        assert!(o.status.success() == logged.is_empty(), "{scene}: exit {:?} with {} messages: {err}", o.status, logged.len());
        assert!(o.status.success() || err.contains("validation reported 0 errors"), "{scene}: {err}");
        for id in logged.iter().filter_map(|(_, t)| t.split(':').next()) {
            assert!(explained.iter().any(|e| e == id), "{scene}: {id} is not explained in docs/checks.md: {err}");
            seen.insert(id.to_string());
        }
    }
    for e in &explained {
        assert!(seen.contains(e), "{e} is explained in docs/checks.md but no scene raises it any more: remove it");
    }
}
