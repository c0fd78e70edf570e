//! A command whose validation fails writes nothing: `capture` and `tonemap` with a validation
//! error provoked at the very end (`WHITEOUT_TEST_LEAK_BUFFER=1`, a test-only hook in
//! `demo/src/test_hooks.rs`: one buffer leaked, so the final report after `vkDestroyDevice`
//! names it) exit non-zero, say so in one line, and leave no file, partial or whole. Without
//! the hook the same commands write their files (so the checks can fail).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SUNRISE: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";

fn whiteout(leak: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whiteout"));
    c.env("WHITEOUT_VALIDATION", "1");
    c.env("WHITEOUT_CACHE", Path::new(env!("CARGO_TARGET_TMPDIR")).join("validation-cache"));
    if leak {
        c.env("WHITEOUT_TEST_LEAK_BUFFER", "1");
    } else {
        c.env_remove("WHITEOUT_TEST_LEAK_BUFFER");
    }
    c
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-validation-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()?.file_name().into_string().ok()).collect();
    v.sort();
    v
}

fn assert_validation_failure(o: &Output) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected a failure: {err}");
    // The final report names the leaked buffer, and the command's one error line says why.
    assert!(err.contains("leaked_by_WHITEOUT_TEST_LEAK_BUFFER"), "the leak was not reported: {err}");
    let last = err.trim().lines().last().unwrap_or_default();
    assert!(last.starts_with("error: validation reported"), "last line: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn capture_failing_validation_at_teardown_writes_nothing() {
    let dir = scratch("capture");
    let out = dir.join("out");
    let args = ["capture", "--scene", "smoke", "--out", out.to_str().unwrap(), "--frames", "1", "--width", "96", "--height", "64"];
    let o = whiteout(true).args(args).output().unwrap();
    assert_validation_failure(&o);
    assert!(!out.exists() || listing(&out).is_empty(), "left behind: {:?}", listing(&out));
    let o = whiteout(false).args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(listing(&out), ["smoke.exr", "smoke.png", "stats.json"]);
}

#[test]
fn tonemap_failing_validation_at_teardown_writes_nothing_single_or_batch() {
    if !Path::new(SUNRISE).exists() {
        assert!(std::env::var_os("CI").is_none(), "{SUNRISE} is missing in CI");
        return;
    }
    let dir = scratch("tonemap");
    let png = dir.join("one.png");
    let batch = dir.join("batch");
    std::fs::create_dir_all(&batch).unwrap();
    let other = dir.join("other.exr");
    std::fs::copy(SUNRISE, &other).unwrap();
    let single = ["tonemap", "--input", SUNRISE, "--output", png.to_str().unwrap(), "--json"];
    let many = ["tonemap", "--input", SUNRISE, other.to_str().unwrap(), "--out-dir", batch.to_str().unwrap(), "--json"];
    for args in [&single[..], &many[..]] {
        let o = whiteout(true).args(args).output().unwrap();
        assert_validation_failure(&o);
        assert!(o.stdout.is_empty(), "{args:?}: printed JSON for images it did not write");
        assert_eq!(listing(&dir), ["batch", "other.exr"], "{args:?}");
        assert!(listing(&batch).is_empty(), "{args:?}: {:?}", listing(&batch));
    }
    for args in [&single[..], &many[..]] {
        let o = whiteout(false).args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(listing(&dir), ["batch", "one.png", "other.exr"]);
    assert_eq!(listing(&batch), ["other.png", "sunrise.png"]);
}
