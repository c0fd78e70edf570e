//! `whiteout graph` as a user runs it: both DOT views of every built-in scene against
//! `ci/golden` (the pass graph in `<scene>.dot`, the resource versions in
//! `<scene>.resources.dot`), the same across processes and on lavapipe, accepted by Graphviz;
//! and the timeline SVG.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn whiteout() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whiteout"));
    c.env("WHITEOUT_VALIDATION", "1");
    c.env("WHITEOUT_CACHE", Path::new(env!("CARGO_TARGET_TMPDIR")).join("graph-cache"));
    c
}

/// Runs `whiteout` with the loader pointed at a driver file that does not exist, so the plan
/// comes from the null device.
fn run_without_driver(args: &[&str]) -> Output {
    let missing = std::env::temp_dir().join("whiteout-no-such-driver.json");
    whiteout().args(args).env("VK_DRIVER_FILES", &missing).env("VK_ICD_FILENAMES", &missing).output().expect("spawn whiteout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-graph-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn have(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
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

/// Where a golden that is missing or differs is written for review.
fn report_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_TARGET_TMPDIR")).parent().unwrap().to_path_buf());
    target.join("golden-report")
}

/// The golden contract: only `WHITEOUT_UPDATE_GOLDENS=1` (re)writes `ci/golden/<name>`;
/// otherwise a missing or different golden puts the actual file in `golden-report/` and is
/// returned as a failure.
fn check_golden(name: &str, actual: &str) -> Result<(), String> {
    let golden = repo().join("ci/golden").join(name);
    let expected = std::fs::read_to_string(&golden).ok();
    if expected.as_deref() == Some(actual) {
        return Ok(());
    }
    // `<scene>.dot` and `<scene>.resources.dot` belong to `<scene>` (ci/update-goldens.sh's list).
    if whiteout_ci::update_requested(name.split('.').next().unwrap_or(name)) {
        std::fs::write(&golden, actual).unwrap();
        eprintln!("WHITEOUT_UPDATE_GOLDENS=1: wrote {}", golden.display());
        return Ok(());
    }
    std::fs::create_dir_all(report_dir()).unwrap();
    let report = report_dir().join(name);
    std::fs::write(&report, actual).unwrap();
    let what = if expected.is_some() { "differs from" } else { "is missing:" };
    Err(format!("{what} {} (actual: {})", golden.display(), report.display()))
}

/// `whiteout graph` for every built-in scene and both `--dot-view`s, without a Vulkan driver:
/// byte-identical across processes (each has its own HashMap seeds), the resource view equal
/// to what `--device llvmpipe` plans on the real device (it shows every placement), both
/// equal to their goldens, and both accepted by Graphviz without a warning.
#[test]
fn graph_dot_is_deterministic_matches_golden_and_renders() {
    let dir = scratch("dot");
    let mut failures = Vec::new();
    for scene in built_in_scenes() {
        for (view, golden) in [("passes", format!("{scene}.dot")), ("resources", format!("{scene}.resources.dot"))] {
            let dot = |name: &str, device: &[&str]| {
                let path = dir.join(name);
                let mut args = vec!["graph", "--scene", &scene, "--dot-view", view, "-o", path.to_str().unwrap()];
                args.extend_from_slice(device);
                let o = if device.is_empty() { run_without_driver(&args) } else { whiteout().args(&args).output().unwrap() };
                assert!(o.status.success(), "{scene} {view}: {}", stderr(&o));
                assert!(o.stdout.is_empty(), "{scene} {view}: -o printed to stdout too");
                std::fs::read_to_string(path).unwrap()
            };
            let a = dot(&format!("{scene}-{view}-a.dot"), &[]);
            assert_eq!(a, dot(&format!("{scene}-{view}-b.dot"), &[]), "{scene} {view}: DOT differs between runs");
            if view == "resources" {
                let real = dot(&format!("{scene}-real.dot"), &["--device", "llvmpipe"]);
                assert_eq!(a, real, "{scene}: the null device's plan differs from lavapipe's");
            }
            if let Err(e) = check_golden(&golden, &a) {
                failures.push(e);
            }
            if have("dot") {
                let svg = Command::new("dot").arg("-Tsvg").arg(dir.join(format!("{scene}-{view}-a.dot"))).output().unwrap();
                assert!(svg.status.success() && svg.stderr.is_empty(), "{scene} {view}: dot rejected it: {}", String::from_utf8_lossy(&svg.stderr));
            } else {
                assert!(std::env::var_os("CI").is_none(), "graphviz is missing in CI");
            }
        }
    }
    assert!(failures.is_empty(), "goldens (rerun with WHITEOUT_UPDATE_GOLDENS=1 to accept):\n{}", failures.join("\n"));
}

/// `--timeline FILE.svg` writes the same SVG in two processes, prints no DOT without `-o`,
/// and writes both with it.
#[test]
fn graph_timeline_is_deterministic_and_replaces_stdout_dot() {
    let dir = scratch("timeline");
    let svg = |name: &str, extra: &[&str]| {
        let path = dir.join(name);
        let mut args = vec!["graph", "--scene", "whiteout", "--timeline", path.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = run_without_driver(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (std::fs::read_to_string(path).unwrap(), o.stdout)
    };
    let (a, stdout) = svg("a.svg", &[]);
    assert!(stdout.is_empty(), "printed DOT although --timeline was given without -o");
    assert!(a.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\"") && a.ends_with("</svg>\n"), "{a}");
    assert!(a.contains("class=\"bar\"") && a.contains("class=\"tick\"") && a.contains("heap 0 (images)"), "{a}");
    let dot = dir.join("with.dot");
    let (b, stdout) = svg("b.svg", &["-o", dot.to_str().unwrap()]);
    assert_eq!(a, b, "the timeline differs between runs");
    assert!(stdout.is_empty());
    assert!(std::fs::read_to_string(&dot).unwrap().starts_with("digraph passes {"));
}

#[test]
fn an_unknown_dot_view_is_a_clear_error() {
    let o = run_without_driver(&["graph", "--scene", "smoke", "--dot-view", "versions"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("invalid value 'versions'") && err.contains("passes") && err.contains("resources"), "{err}");
}
