//! Every output-directory flag behaves alike (issue 26, item 12): `capture --out`, `tonemap
//! --out-dir`, `bench --out` and `shaders --out` create a missing directory (nested too) when
//! they write, and refuse a path that exists and is not a directory with one line, before any
//! work starts and without touching it.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SUNRISE: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";

fn whiteout(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whiteout")).args(args).env("WHITEOUT_VALIDATION", "1").output().expect("spawn whiteout")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-outdirs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn every_output_directory_flag_refuses_a_file_in_one_line() {
    let dir = scratch("file");
    let file = dir.join("a-file");
    std::fs::write(&file, b"keep me").unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["capture", "--scene", "smoke", "--out", s(&file)], "--out"),
        (&["tonemap", "--input", SUNRISE, "--out-dir", s(&file)], "--out-dir"),
        (&["bench", "--filter", "histogram", "--out", s(&file)], "--out"),
        (&["shaders", "--family", "navi21", "--scene", "smoke", "--out", s(&file)], "--out"),
    ];
    for (args, flag) in cases {
        let o = whiteout(args);
        let e = err(&o);
        assert!(!o.status.success(), "{args:?} succeeded: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: not one line: {e}");
        let expected = format!("{}: {flag} must be a directory", file.display());
        assert!(e.contains(&expected) && !e.contains("panicked"), "{args:?}: expected {expected:?}: {e}");
        assert_eq!(std::fs::read(&file).unwrap(), b"keep me", "{args:?} touched the file");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn capture_and_tonemap_create_a_missing_nested_directory() {
    let dir = scratch("nested");
    let shots = dir.join("a/b/shots");
    let o = whiteout(&["capture", "--scene", "smoke", "--width", "64", "--height", "36", "--out", s(&shots)]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(shots.join("smoke.png").is_file(), "capture wrote no PNG into the directory it created: {}", err(&o));
    let toned = dir.join("c/d/toned");
    let o = whiteout(&["tonemap", "--input", SUNRISE, "--out-dir", s(&toned)]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(toned.join("sunrise.png").is_file(), "tonemap wrote no PNG into the directory it created: {}", err(&o));
    std::fs::remove_dir_all(&dir).ok();
}
