//! `whiteout shaders`: every pipeline of every built-in scene compiled by ACO for navi21 (RDNA2)
//! and gfx1100 (RDNA3) on RADV's compile-only device, checked against what a lavapipe capture
//! creates, and held to the budgets docs/radeon.md states: no spills, and an occupancy floor.
//! Under CI=1 a missing RADV driver fails these tests; elsewhere they say so and pass.
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const FAMILIES: [&str; 2] = ["navi21", "gfx1100"];

/// Fragment and compute shaders keep at least this many waves of their own size on a SIMD
/// (half of RDNA's 16 slots; docs/radeon.md, "Occupancy floor").
const OCCUPANCY_FLOOR: f64 = 8.0;

/// Serial by construction (one invocation, dispatched once: Ward's histogram adjustment), so
/// waves per SIMD say nothing about how well it fills the GPU; docs/radeon.md says why.
const SERIAL: [&str; 1] = ["tonemap.ward_adjust"];

/// Below the floor and not yet fixed (docs/radeon.md, "Occupancy floor"). Each must still miss it,
/// so that a fixed shader leaves this list. Empty since `prt.prt_transfer` was streamed (120 →
/// 56 VGPRs on navi21).
const NOT_YET_MET: [&str; 0] = [];

fn whiteout() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whiteout"));
    c.env("WHITEOUT_VALIDATION", "1");
    c
}

fn radv_present() -> bool {
    whiteout_ci::radv_present(whiteout_engine::context::compile_only::RADV_ICD)
}

fn out_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("shaders-all")
}

/// `whiteout shaders --family navi21,gfx1100 --all --json --out DIR`, run once for every test.
fn report() -> &'static Value {
    static REPORT: OnceLock<Value> = OnceLock::new();
    REPORT.get_or_init(|| {
        let start = std::time::Instant::now();
        let o = whiteout().args(["shaders", "--family", &FAMILIES.join(","), "--all", "--json", "--out"]).arg(out_dir()).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "whiteout shaders failed: {err}");
        // Logged, not asserted (no timed assertions): docs/radeon.md quotes it.
        eprintln!("whiteout shaders --family {} --all took {:.1} s", FAMILIES.join(","), start.elapsed().as_secs_f64());
        serde_json::from_slice(&o.stdout).expect("shaders --json is JSON")
    })
}

fn families() -> &'static [Value] {
    report()["families"].as_array().unwrap()
}

/// (pipeline id, executable) for every executable of a family.
fn executables(family: &Value) -> Vec<(String, &Value)> {
    let mut out = Vec::new();
    for p in family["pipelines"].as_array().unwrap() {
        for e in p["executables"].as_array().unwrap() {
            out.push((p["name"].as_str().unwrap().to_string(), e));
        }
    }
    out
}

fn stat(e: &Value, name: &str) -> f64 {
    e["statistics"][name].as_f64().unwrap_or_else(|| panic!("no statistic {name:?} in {e}"))
}

/// Pipeline names per scene as a lavapipe capture creates them (one frame, in process).
fn lavapipe_pipelines() -> BTreeMap<String, Vec<String>> {
    use whiteout_engine::capture::{render_frames, CaptureRequest};
    use whiteout_engine::context::{Context, ContextDesc};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let scene = whiteout_engine::scene::Scene::load(&path).unwrap();
        let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
        assert!(ctx.device_name.contains("llvmpipe"), "compared against lavapipe, not {}", ctx.device_name);
        render_frames(&ctx, &CaptureRequest::new(scene, 64, 36)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut names = ctx.pipeline_names();
        names.sort();
        let report = ctx.finish();
        assert!(report.is_clean(), "{name}: {:#?}", report.messages);
        out.insert(name, names);
    }
    out
}

/// The pipelines compiled for each scene are the pipelines a lavapipe capture of that scene
/// creates: same names, as many of each. (Seen to fail with the shaders command skipping the
/// frustum view's pipeline.)
#[test]
fn shaders_compiles_per_scene_what_a_lavapipe_capture_creates() {
    if !radv_present() {
        return;
    }
    // The PRT bake of a capture stays apart from the user's cache.
    std::env::set_var("WHITEOUT_CACHE", Path::new(env!("CARGO_TARGET_TMPDIR")).join("shaders-cache"));
    let captured = lavapipe_pipelines();
    for f in families() {
        let family = f["family"].as_str().unwrap();
        let mut compiled = BTreeMap::new();
        for s in f["scenes"].as_array().unwrap() {
            let mut names: Vec<String> = s["pipeline_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap().to_string()).collect();
            names.sort();
            compiled.insert(s["scene"].as_str().unwrap().to_string(), names);
        }
        assert_eq!(compiled.keys().collect::<Vec<_>>(), captured.keys().collect::<Vec<_>>(), "{family}: not the same scenes");
        for (scene, names) in &captured {
            assert_eq!(&compiled[scene], names, "{family}: {scene}: compiled (left) and captured (right) pipelines differ");
        }
    }
}

/// No pipeline of any built-in scene spills registers on navi21 or gfx1100. (Seen to fail
/// before sh_project and sh_reduce went through their tree 4 coefficients at a time: 154 and
/// 189 spilled VGPRs on gfx1100.)
#[test]
fn no_pipeline_spills_on_navi21_or_gfx1100() {
    if !radv_present() {
        return;
    }
    for f in families() {
        let family = f["family"].as_str().unwrap();
        for (name, e) in executables(f) {
            let spilled = stat(e, "Spilled VGPRs") + stat(e, "Spilled SGPRs");
            assert_eq!(spilled, 0.0, "{family}: {name} ({}) spills {spilled} registers", e["stage"]);
        }
    }
}

/// Every fragment and compute shader keeps OCCUPANCY_FLOOR waves per SIMD, but for the serial
/// ones and those listed as not yet met, which must still be below it. (Seen to fail with
/// sh_project at 3 waves per SIMD before its fix.)
#[test]
fn fragment_and_compute_shaders_keep_the_occupancy_floor() {
    if !radv_present() {
        return;
    }
    let mut still_missing = Vec::new();
    for f in families() {
        let family = f["family"].as_str().unwrap();
        for (name, e) in executables(f) {
            let stage = e["stage"].as_str().unwrap();
            if !(stage == "frag" || stage == "comp") || SERIAL.contains(&name.as_str()) {
                continue;
            }
            let waves = e["waves_per_simd"].as_f64().unwrap();
            if NOT_YET_MET.contains(&name.as_str()) {
                if waves < OCCUPANCY_FLOOR {
                    still_missing.push(name.clone());
                }
                continue;
            }
            assert!(waves >= OCCUPANCY_FLOOR, "{family}: {name} ({stage}) keeps {waves} waves per SIMD, below {OCCUPANCY_FLOOR}");
        }
    }
    for n in NOT_YET_MET {
        assert!(still_missing.iter().any(|m| m == n), "{n} now meets the floor on both families: take it off NOT_YET_MET and docs/radeon.md's list");
    }
}

/// The outputs: the Markdown with the seed's column, the JSON on disk equal to stdout's, and
/// one ISA file per executable named in the JSON.
#[test]
fn shaders_writes_markdown_json_and_one_isa_file_per_stage() {
    if !radv_present() {
        return;
    }
    let dir = out_dir();
    let json: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("shaders.json")).unwrap()).unwrap();
    assert_eq!(&json, report(), "shaders.json differs from --json's stdout");
    let md = std::fs::read_to_string(dir.join("shaders.md")).unwrap();
    for needle in ["210 pixel shaders", "| navi21 |", "| gfx1100 |", "unweighted"] {
        assert!(md.contains(needle), "shaders.md lacks {needle:?}");
    }
    for f in families() {
        for (name, e) in executables(f) {
            let isa = std::fs::read_to_string(dir.join(e["isa_file"].as_str().unwrap())).unwrap();
            assert!(isa.contains("s_endpgm"), "{name}: {} holds no ISA", e["isa_file"]);
            assert!(stat(e, "Instructions") > 0.0, "{name}: no instructions");
        }
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_one_line_failure(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

#[test]
fn an_unknown_family_is_one_error_listing_the_known_ones() {
    let o = whiteout().args(["shaders", "--family", "navi31", "--scene", "smoke"]).output().unwrap();
    assert_one_line_failure(&o, &["unknown AMD GPU family \"navi31\"", "navi21", "gfx1100", "polaris10"]);
}

#[test]
fn no_radv_driver_is_one_clear_error() {
    let missing = std::env::temp_dir().join("whiteout-no-radv.json");
    let o = whiteout().args(["shaders", "--family", "navi21", "--scene", "smoke"]).env("WHITEOUT_RADV_ICD", &missing).output().unwrap();
    assert_one_line_failure(&o, &["no RADV Vulkan driver", "whiteout-no-radv.json", "mesa-vulkan-drivers"]);
}

/// With RADV_FORCE_FAMILY set the compile-only device is listed by the loader; naming it with
/// --device is refused with the reason, and without --device a capture goes to lavapipe.
#[test]
fn capture_never_picks_the_compile_only_device() {
    if !radv_present() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("whiteout-shaders-capture-{}", std::process::id()));
    let forced = |args: &[&str]| whiteout().args(args).env("RADV_FORCE_FAMILY", "navi21").env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    let o = forced(&["capture", "--scene", "smoke", "--device", "null hardware", "--out", dir.to_str().unwrap()]);
    assert_one_line_failure(&o, &["RADV's compile-only device", "cannot render", "whiteout shaders"]);
    assert!(!dir.exists(), "a refused capture wrote {}", dir.display());
    let o = forced(&["capture", "--scene", "smoke", "--width", "64", "--height", "36", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("on llvmpipe"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `whiteout gpu-model --scene S --gpu G --width W --height H --json`.
fn gpu_model(scene: &str, gpu: &str, w: u32, h: u32) -> Value {
    let o = whiteout().args(["gpu-model", "--scene", scene, "--gpu", gpu, "--width", &w.to_string(), "--height", &h.to_string(), "--json"]).output().unwrap();
    assert!(o.status.success(), "gpu-model failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).expect("gpu-model --json is JSON")
}

fn model_pass<'a>(m: &'a Value, name: &str) -> &'a Value {
    m["passes"].as_array().unwrap().iter().find(|p| p["pass"] == name).unwrap_or_else(|| panic!("no pass {name} in {m}"))
}

#[test]
fn gpu_model_counts_full_screen_work_exactly_and_scales_with_the_pixels() {
    if !radv_present() {
        return;
    }
    let (small, large) = (gpu_model("smoke", "rx6800xt", 64, 32), gpu_model("smoke", "rx6800xt", 128, 64));
    for (m, pixels) in [(&small, 64.0 * 32.0), (&large, 128.0 * 64.0)] {
        assert!(m["kind"].as_str().unwrap().contains("lower bound from a model, not a measurement"));
        // The point-scatter histogram draws one point a pixel; sRGB encoding runs at least one
        // invocation a pixel (whole workgroups).
        assert_eq!(model_pass(m, "histogram_scatter")["invocations"]["vertex"].as_f64().unwrap(), pixels);
        assert!(model_pass(m, "encode_srgb")["invocations"]["compute"].as_f64().unwrap() >= pixels);
        // No pass's work is dropped: one with invocations has an ALU time, and the capture's
        // host readbacks are not part of the frame.
        for p in m["passes"].as_array().unwrap() {
            let i = &p["invocations"];
            let work = ["vertex", "fragment", "compute"].iter().map(|k| i[*k].as_f64().unwrap()).sum::<f64>();
            assert!(work == 0.0 || p["alu_us"].as_f64().unwrap() > 0.0, "{p}");
            assert!(!p["pass"].as_str().unwrap().starts_with("readback_"), "{p}");
        }
    }
    // encode_srgb reads and writes whole-frame images only: its declared bytes scale with the
    // pixels exactly.
    let bytes = |m: &Value| {
        let b = &model_pass(m, "encode_srgb")["bytes"];
        b["read"].as_u64().unwrap() + b["written"].as_u64().unwrap()
    };
    assert!(bytes(&small) > 0 && bytes(&large) == 4 * bytes(&small), "{} vs {}", bytes(&small), bytes(&large));
}

#[test]
fn gpu_model_refuses_an_unknown_gpu_listing_the_known_ones() {
    let o = whiteout().args(["gpu-model", "--scene", "smoke", "--gpu", "rx9999"]).output().unwrap();
    assert_one_line_failure(&o, &["rx9999", "rx6800xt", "rx7900xtx", "rx580"]);
}

/// The summary's ALU:Tex weighted by the passes' fragment invocations is there for each
/// family, and is not the unweighted figure relabelled.
#[test]
fn the_summary_weights_alu_tex_by_fragment_invocations() {
    if !radv_present() {
        return;
    }
    for f in families() {
        let s = &f["summary"];
        let (weighted, plain) = (s["alu_tex_weighted"].as_f64(), s["alu_tex"].as_f64().unwrap());
        let w = weighted.unwrap_or_else(|| panic!("{}: no weighted ALU:Tex: {s}", f["family"]));
        assert!(w.is_finite() && w > 0.0 && w != plain, "{}: weighted {w}, unweighted {plain}", f["family"]);
    }
}
