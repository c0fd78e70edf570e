//! `whiteout sh` as a user runs it: the GPU path against `--cpu` (the f64 twin) on a real sky
//! within a tolerance derived from float16 storage and the fp32 tree sum, conventions.md's JSON,
//! and bad input. GPU runs set WHITEOUT_VALIDATION=1; the command fails on any message.
use std::process::{Command, Output};
use whiteout_engine::assets::load_exr_rgb;
use whiteout_engine::lighting::equirect::EquirectImage;
use whiteout_engine::sh::project::equirect_to_atlas;
use whiteout_engine::techniques::prt::run::stored_atlas;
use whiteout_engine::techniques::prt::sh_project::tree_error_bound;
use whiteout_engine::sh::cube::projection_lut;

const SUNRISE: &str = "/usr/share/blender/datafiles/studiolights/world/sunrise.exr";

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whiteout")).env("WHITEOUT_VALIDATION", "1").args(args).output().expect("spawn whiteout")
}

fn coefficients(o: &Output) -> (usize, Vec<[f64; 3]>) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(v["convention"], "real-cs-dxsh");
    let c = v["coefficients"].as_array().unwrap().iter().map(|rgb| std::array::from_fn(|k| rgb[k].as_f64().unwrap())).collect();
    (v["order"].as_u64().unwrap() as usize, c)
}

#[test]
fn sh_command_gpu_and_cpu_agree_within_the_derived_tolerance() {
    let (order, face) = (4usize, 32usize);
    let args = ["sh", "--env", SUNRISE, "--order", "4", "--face-size", "32", "--json"];
    let (o_gpu, gpu) = coefficients(&run(&args));
    let (o_cpu, cpu) = coefficients(&run(&[&args[..], &["--cpu"]].concat()));
    assert_eq!((o_gpu, o_cpu, gpu.len(), cpu.len()), (4, 4, 16, 16));
    // The two paths share the CPU resample; they differ by the atlas's float16 storage
    // (≤ 2⁻¹¹ relative per texel, weighted by |Ω·Y|) and the GPU's fp32 sum (tree_error_bound).
    let img = load_exr_rgb(std::path::Path::new(SUNRISE)).unwrap();
    let env = EquirectImage { width: img.width, height: img.height, data: img.data };
    let atlas = equirect_to_atlas(&env, face);
    let bound = tree_error_bound(order, face, &stored_atlas(&atlas), None);
    let lut = projection_lut(face, order);
    let mut storage = vec![[0.0; 3]; 16];
    for (t, p) in atlas.iter().enumerate() {
        for c in 0..16 {
            for ch in 0..3 {
                storage[c][ch] += (lut[t * 16 + c] * p[ch]).abs() * 2f64.powi(-11);
            }
        }
    }
    let mut differ = false;
    for c in 0..16 {
        for ch in 0..3 {
            let e = (gpu[c][ch] - cpu[c][ch]).abs();
            assert!(e <= storage[c][ch] + bound[c][ch], "c{c}[{ch}]: gpu {} cpu {} (tolerance {})", gpu[c][ch], cpu[c][ch], storage[c][ch] + bound[c][ch]);
            differ |= e > 0.0;
        }
    }
    // The GPU really ran: its fp32/fp16 result is not the f64 one bit for bit.
    assert!(differ, "GPU and CPU coefficients are identical");
}

#[test]
fn sh_command_rejects_bad_input_with_one_line() {
    let dir = std::env::temp_dir().join(format!("whiteout-sh-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let not_exr = dir.join("not.exr");
    std::fs::write(&not_exr, b"this is not an EXR").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["sh", "--env", "/nonexistent.exr", "--order", "3"], "nonexistent.exr"),
        (&["sh", "--env", not_exr.to_str().unwrap(), "--order", "3"], "not.exr"),
        (&["sh", "--env", SUNRISE, "--order", "5"], "order"),
        (&["sh", "--env", SUNRISE, "--order", "3", "--face-size", "0"], "face size"),
    ];
    for (args, needle) in cases {
        let o = run(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(o.stdout.is_empty(), "{args:?} printed {:?}", String::from_utf8_lossy(&o.stdout));
    }
}
