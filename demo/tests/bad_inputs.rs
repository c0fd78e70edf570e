//! The bad-input corpus (`ci/bad-inputs/`): truncated, corrupt and empty glTF; EXRs that are
//! not EXRs, are empty, claim absurd sizes, or hold nothing finite; scene files with each kind
//! of mistake; plus output paths that cannot be written and unknown flags. Each case must exit
//! non-zero with one line on stderr that names the file (with its line and column where the
//! file has lines), never panic, and leave no output behind. Every corpus file has a case.
use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../ci/bad-inputs")).to_path_buf()
}

const SKY: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";
const GLB: &str = "/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb";
/// The glTF-Asset-Generator's primitive-mode set (assimp-testmodels, as `GLB` above).
const MODES: &str = "/usr/share/assimp/models/glTF2/glTF-Asset-Generator/Mesh_PrimitiveMode";

/// One case: the arguments (`{in}`: the corpus file, `{out}`: an output path under a fresh
/// scratch directory) and what stderr's one line must hold besides the file's name.
struct Case {
    file: &'static str,
    args: &'static [&'static str],
    needle: &'static str,
}

const BAKE: &[&str] = &["bake-prt", "--mesh", "{in}", "--order", "2", "--samples", "4", "--quiet", "--out", "{out}/x.prt"];
const TONEMAP: &[&str] = &["tonemap", "--input", "{in}", "--output", "{out}/x.png"];
const CAPTURE: &[&str] = &["capture", "--scene", "{in}", "--out", "{out}", "--frames", "1"];

const CASES: &[Case] = &[
    Case { file: "gltf/empty.gltf", args: BAKE, needle: "the file is empty" },
    Case { file: "gltf/corrupt.gltf", args: BAKE, needle: "not a glTF 2.0 file" },
    Case { file: "gltf/truncated.gltf", args: BAKE, needle: "truncated.gltf:1:58: invalid JSON" },
    Case { file: "gltf/truncated.glb", args: BAKE, needle: "GLB header says 4696 bytes, file has 300" },
    Case { file: "gltf/missing-buffer.gltf", args: BAKE, needle: "missing.bin" },
    Case { file: "exr/empty.exr", args: TONEMAP, needle: "not an OpenEXR file" },
    Case { file: "exr/not-exr.exr", args: TONEMAP, needle: "not an OpenEXR file" },
    Case { file: "exr/absurd-dimensions.exr", args: TONEMAP, needle: "cannot decode" },
    Case { file: "exr/too-large.exr", args: TONEMAP, needle: "40000x40000 pixels: larger than this loader takes" },
    Case { file: "exr/all-nan.exr", args: TONEMAP, needle: "every pixel is NaN or infinite" },
    Case { file: "exr/all-inf.exr", args: &["sh", "--env", "{in}", "--order", "2", "--json"], needle: "every pixel is NaN or infinite" },
    Case { file: "scene/empty.toml", args: CAPTURE, needle: "empty.toml:1:1: missing field `scene`" },
    Case { file: "scene/syntax.toml", args: CAPTURE, needle: "syntax.toml:1:7: invalid table header" },
    Case { file: "scene/unknown-key.toml", args: CAPTURE, needle: "unknown-key.toml:3:1: unknown field `colour`" },
    Case { file: "scene/wrong-type.toml", args: CAPTURE, needle: "wrong-type.toml:3:11: invalid type" },
    Case { file: "scene/missing-mesh.toml", args: CAPTURE, needle: "missing-mesh.toml:7:8: unknown mesh \"nope\"" },
    Case { file: "scene/missing-camera.toml", args: CAPTURE, needle: "missing-camera.toml:10:10: unknown camera \"missing\"" },
    Case { file: "scene/duplicate-mesh.toml", args: CAPTURE, needle: "duplicate-mesh.toml:7:8: duplicate mesh name" },
    Case { file: "scene/negative-size.toml", args: CAPTURE, needle: "negative-size.toml:5:9: plane size must be positive" },
    Case { file: "scene/nan-ambient.toml", args: CAPTURE, needle: "must be finite" },
    Case { file: "scene/missing-gltf.toml", args: CAPTURE, needle: "missing-gltf.toml:5:8: glTF file" },
    Case { file: "scene/broken-gltf.toml", args: CAPTURE, needle: "broken-gltf.toml:5:8: mesh \"m\": " },
    Case { file: "scene/broken-sky.toml", args: CAPTURE, needle: "broken-sky.toml:4:7: sky: " },
    // A glTF that parses but holds only lines: refused, where it once captured nothing, exit 0.
    Case { file: "scene/lines-gltf.toml", args: CAPTURE, needle: "lines-gltf.toml:5:8: mesh \"m\": " },
];

fn run(args: &[String]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_whiteout"))
        .args(args)
        .env("WHITEOUT_VALIDATION", "1")
        .env("WHITEOUT_CACHE", Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-inputs-cache"))
        .output()
        .expect("spawn whiteout")
}

/// Runs `args` (with `{in}` and `{out}` filled) and checks the failure: non-zero, one line
/// holding `names` and `needle`, no panic, nothing under `{out}`.
fn check(label: &str, args: &[&str], input: &str, names: &str, needle: &str) {
    let out = std::env::temp_dir().join(format!("whiteout-bad-{}-{}", label.replace('/', "-"), std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let args: Vec<String> = args.iter().map(|a| a.replace("{in}", input).replace("{out}", out.to_str().unwrap())).collect();
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert!(!o.status.success(), "{label}: exited 0; stderr: {err}");
    assert!(!err.contains("panicked"), "{label}: panicked: {err}");
    assert_eq!(err.lines().count(), 1, "{label}: one line expected: {err}");
    assert!(err.contains(names), "{label}: the error does not name {names}: {err}");
    assert!(err.contains(needle), "{label}: the error lacks {needle:?}: {err}");
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert!(left.is_empty(), "{label}: left output behind: {left:?}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn every_corpus_file_is_a_clear_one_line_error_that_writes_nothing() {
    for c in CASES {
        let path = corpus().join(c.file);
        assert!(path.is_file(), "{}: missing from the corpus", c.file);
        let name = Path::new(c.file).file_name().unwrap().to_str().unwrap();
        check(c.file, c.args, path.to_str().unwrap(), name, c.needle);
    }
}

/// Adding a file to the corpus without a case fails here.
#[test]
fn every_corpus_file_has_a_case() {
    for dir in ["gltf", "exr", "scene"] {
        for e in std::fs::read_dir(corpus().join(dir)).unwrap() {
            let rel = format!("{dir}/{}", e.unwrap().file_name().to_string_lossy());
            assert!(CASES.iter().any(|c| c.file == rel), "{rel} has no case in bad_inputs.rs");
        }
    }
}

/// Outputs that cannot be written (a directory under /proc) and unknown flags.
#[test]
fn unwritable_outputs_and_unknown_flags_are_one_clear_line() {
    let proc = "/proc/whiteout-cannot-write";
    check("capture-out", &["capture", "--scene", "smoke", "--out", proc, "--frames", "1"], "", proc, proc);
    check("tonemap-out", &["tonemap", "--input", SKY, "--output", "/proc/whiteout-cannot-write.png"], "", "/proc/whiteout-cannot-write.png", "/proc/whiteout-cannot-write.png");
    check("bake-out", &["bake-prt", "--mesh", GLB, "--order", "2", "--samples", "4", "--quiet", "--out", "/proc/whiteout-cannot-write.prt"], "", "/proc/whiteout-cannot-write.prt", "cannot write");
    check("flag", &["capture", "--frobnicate"], "", "--frobnicate", "unexpected argument");
    check("tonemap-flag", &["tonemap", "--input", SKY, "--bogus"], "", "--bogus", "unexpected argument");
}

/// Each points or lines model of the Mesh_PrimitiveMode set, named by a scene: `capture`
/// refuses it at the scene's `gltf` line, naming the model, the mesh and the mode, and
/// `bake-prt` refuses it as a mesh.
#[test]
fn points_and_lines_gltf_models_fail_capture_and_bake_naming_the_mode() {
    let dir = std::env::temp_dir().join(format!("whiteout-bad-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let models = [(0, "POINTS (0)"), (1, "LINES (1)"), (2, "LINE_LOOP (2)"), (3, "LINE_STRIP (3)"), (7, "POINTS (0)"), (8, "LINES (1)"), (9, "LINE_LOOP (2)"), (10, "LINE_STRIP (3)")];
    for (n, mode) in models {
        let gltf = format!("{MODES}/Mesh_PrimitiveMode_{n:02}.gltf");
        let scene = dir.join(format!("mode-{n:02}.toml"));
        let text = format!("[scene]\nname = \"x\"\n[[mesh]]\nname = \"m\"\ngltf = {gltf:?}\n[[instance]]\nmesh = \"m\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n");
        std::fs::write(&scene, text).unwrap();
        let needle = format!("mode-{n:02}.toml:5:8: mesh \"m\": {gltf}: mesh 0 primitive 0: mode {mode} is not supported");
        check(&format!("capture-mode-{n:02}"), CAPTURE, scene.to_str().unwrap(), &gltf, &needle);
        let needle = format!("{gltf}: mesh 0 primitive 0: mode {mode} is not supported");
        check(&format!("bake-mode-{n:02}"), BAKE, &gltf, &gltf, &needle);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
