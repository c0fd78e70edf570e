//! Shader hot reload in `whiteout run`, under Xvfb with validation: a copy of glsl/ is watched
//! (`--shader-dir`), a shader the scene uses is broken and then mended, and each step waits on
//! the run's own report of it on stderr, never on a frame count or the clock.
use std::io::{BufRead, BufReader, Lines};
use std::path::Path;
use std::process::{ChildStderr, Command, Stdio};

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn have(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        let dest = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &dest);
        } else {
            std::fs::copy(&path, &dest).unwrap();
        }
    }
}

/// Writes `text` with an explicit modification time, so a coarse file-system clock cannot hide
/// the edit from the watcher.
fn edit(path: &Path, text: &str, age: u64) {
    std::fs::write(path, text).unwrap();
    let t = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_800_000_000 + age);
    std::fs::File::options().write(true).open(path).unwrap().set_modified(t).unwrap();
}

/// The next line that reports a shader reload, good or bad (`None`: the run ended first); the
/// lines passed over are kept in `seen` for the failure message.
fn next_shader_report(lines: &mut Lines<BufReader<ChildStderr>>, seen: &mut Vec<String>) -> Option<String> {
    for line in lines.map_while(Result::ok) {
        seen.push(line.clone());
        if line.starts_with("shader reload") {
            return Some(line);
        }
    }
    None
}

/// The frame number in "… at frame N…".
fn frame_of(line: &str) -> u64 {
    let rest = line.split(" at frame ").nth(1).unwrap_or_else(|| panic!("no frame in {line:?}"));
    rest.split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
}

/// A broken edit to tonemap/apply.comp (which smoke draws with) is reported as
/// `FILE:LINE: error: …` while frames keep presenting with the last good pipelines; mending it
/// so that the pass writes magenta swaps the new shader in: the last frame is magenta, and
/// validation stays clean throughout.
#[test]
fn run_hot_reloads_an_edited_shader_and_survives_a_broken_one() {
    if !have("xvfb-run") {
        assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI");
        eprintln!("skipping: xvfb-run not installed");
        return;
    }
    let dir = std::env::temp_dir().join(format!("whiteout-shader-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let glsl = dir.join("glsl");
    copy_tree(&repo().join("glsl"), &glsl);
    let shader = glsl.join("tonemap/apply.comp");
    let original = std::fs::read_to_string(&shader).unwrap();
    let (shot, stats) = (dir.join("last.png"), dir.join("run.json"));
    // --frames is only a backstop against a hang: the run ends when the test closes stdin.
    let mut child = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 800x600x24", env!("CARGO_BIN_EXE_whiteout"), "run", "--scene", "smoke"])
        .args(["--frames", "100000", "--width", "160", "--height", "100", "--quit-on-stdin-close"])
        .arg("--shader-dir")
        .arg(&glsl)
        .arg("--screenshot")
        .arg(&shot)
        .arg("--stats")
        .arg(&stats)
        .env("WHITEOUT_VALIDATION", "1")
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdin = child.stdin.take();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    // Edit only once the window is presenting, so the edit cannot race the first load.
    let started = lines.by_ref().map_while(Result::ok).find(|l| l.contains("Esc or closing the window quits"));
    assert!(started.is_some(), "run never started presenting");

    let main_line = original[..original.find("void main() {").expect("apply.comp has a main")].matches('\n').count() + 1;
    edit(&shader, &original.replacen("void main() {\n", "void main() {\n    undeclared_on_purpose = 1.0;\n", 1), 1);
    let bad = next_shader_report(&mut lines, &mut seen).unwrap_or_else(|| panic!("the run ended before reporting the broken shader: {seen:?}"));
    let at = format!("{}:{}: error:", shader.canonicalize().unwrap().display(), main_line + 1);
    assert!(bad.starts_with("shader reload failed") && bad.contains(&at) && bad.contains("undeclared_on_purpose"), "expected {at:?}: {bad}");

    let store = "imageStore(display, p, vec4(clamp(tone_clean(outc), 0.0, 1.0), 1.0));";
    assert!(original.contains(store), "apply.comp no longer ends with the store this test rewrites");
    edit(&shader, &original.replace(store, "imageStore(display, p, vec4(1.0, 0.0, 1.0, 1.0));"), 2);
    let good = next_shader_report(&mut lines, &mut seen).unwrap_or_else(|| panic!("the run ended before reporting the mended shader: {seen:?}"));
    assert!(good.contains("tonemap/apply.comp recompiled"), "{good} (after {seen:?})");
    // Polls happen on presented frames: a later one means frames went on with the last good
    // pipelines while the broken shader was on disk.
    assert!(frame_of(&good) > frame_of(&bad), "{bad} / {good}");

    drop(stdin);
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(child.wait().unwrap().success(), "{seen:?} {rest:?}");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!((s["validation_errors"].as_u64(), s["validation_warnings"].as_u64()), (Some(0), Some(0)), "{s}");
    assert_eq!((s["shader_reload_errors"].as_u64(), s["shader_reloads"].as_u64()), (Some(1), Some(1)), "{s}");
    assert!(s["shader_error"].is_null(), "the good edit clears the error: {s}");
    assert!(s["frames"].as_u64().unwrap() > frame_of(&good), "{s}");
    let img = whiteout_ci::load_png(&shot).unwrap();
    let off = img.data.chunks(3).filter(|p| *p != [255, 0, 255]).count();
    assert_eq!(off, 0, "{off} of {} pixels of the last frame are not the mended shader's magenta", img.data.len() / 3);
    std::fs::remove_dir_all(&dir).ok();
}
