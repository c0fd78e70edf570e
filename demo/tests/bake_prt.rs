//! `whiteout bake-prt` as a user runs it, on real glTF files from Debian's assimp-testmodels
//! (installed by ci/setup.sh) and the skinned character ci/setup.sh converts from it.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use whiteout_engine::assets::load_gltf;
use whiteout_engine::techniques::prt::bake::{read_prt, read_prt_for, PrtMesh};

const BOX_GLB: &str = "/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb";
const SIMPLE_SKIN: &str = "/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf";
const CHARACTER: &str = "/root/.cache/whiteout/assets/epileptic.glb";

fn whiteout(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_whiteout"));
    c.args(args).envs(env.iter().copied());
    c.output().expect("spawn whiteout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-bake-prt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Bakes `mesh` into `dir/out.prt` and checks the command's report and what it left.
fn bake_ok(dir: &Path, mesh: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join("out.prt");
    let mut args = vec!["bake-prt", "--mesh", mesh, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = whiteout(&args, &[]);
    let err = stderr(&o);
    assert!(o.status.success(), "bake-prt failed: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one report line (no progress bar off a terminal): {err}");
    assert!(err.starts_with("baked ") && err.contains(mesh), "{err}");
    assert_eq!(files_in(dir), vec!["out.prt".to_string()], "only the .prt, no temporary file");
    out
}

#[test]
fn help_lists_bake_prt() {
    let o = whiteout(&["--help"], &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("bake-prt"));
}

#[test]
fn bake_prt_bakes_a_real_glb_and_the_file_loads_for_that_mesh() {
    let dir = scratch("box");
    let out = bake_ok(&dir, BOX_GLB, &["--order", "3", "--samples", "64", "--bounces", "2", "--seed", "5"]);
    let mesh = PrtMesh::load(Path::new(BOX_GLB)).unwrap();
    let bake = read_prt_for(&out, &mesh).unwrap_or_else(|e| panic!("{e}"));
    let h = bake.header;
    assert_eq!((h.order, h.samples, h.bounces, h.seed, h.albedo), (3, 64, 2, 5, 0.8));
    assert_eq!(h.vertex_count as usize, mesh.vertex_count());
    assert_eq!(h.mesh_hash, mesh.hash());
    // A convex box: every face sees the whole sky above it, so each vertex's exit radiance
    // under a unit sky (T₀·2√π) is near 1 (within 4 standard errors of the 64-sample
    // estimator (2/N)Σ cosθ·Y₀₀, whose σ² = 4·Y₀₀²·(E[cos²θ] − E[cosθ]²) = 4·Y₀₀²/12).
    let y00 = 0.282_094_791_773_878_143f64;
    let sigma = (4.0 * y00 * y00 / 12.0 / 64.0).sqrt();
    let tol = 4.0 * sigma * 2.0 * std::f64::consts::PI.sqrt();
    for v in 0..mesh.vertex_count() {
        let radiance = bake.transfer_of(v)[0] as f64 * 2.0 * std::f64::consts::PI.sqrt();
        assert!((radiance - 1.0).abs() <= tol, "vertex {v}: {radiance} ± {tol}");
    }
}

#[test]
fn bake_prt_takes_world_space_for_static_nodes_and_the_bind_pose_for_skinned_ones() {
    // simple_skin: a skinned mesh under a node hierarchy. Bind pose = the stored positions
    // (every joint matrix world·IBM is the identity there).
    let scene = load_gltf(Path::new(SIMPLE_SKIN)).unwrap();
    let mesh = PrtMesh::load(Path::new(SIMPLE_SKIN)).unwrap();
    let mut want = Vec::new();
    for node in scene.nodes.iter().filter(|n| n.mesh.is_some()) {
        for p in &scene.meshes[node.mesh.unwrap()].primitives {
            for pos in &p.positions {
                let world = if node.skin.is_some() { *pos } else { node.world.transform_point3((*pos).into()).to_array() };
                want.push(world);
            }
        }
    }
    assert!(scene.nodes.iter().any(|n| n.skin.is_some()), "simple_skin has a skinned node");
    assert_eq!(mesh.positions, want);
    let dir = scratch("skin");
    let out = bake_ok(&dir, SIMPLE_SKIN, &["--order", "2", "--samples", "16", "--quiet"]);
    assert!(read_prt_for(&out, &mesh).is_ok());
}

#[test]
fn bake_prt_bakes_the_skinned_character_identically_on_one_or_two_threads() {
    let (one, two) = (scratch("char1"), scratch("char2"));
    let args = |dir: &Path| vec!["bake-prt".to_string(), "--mesh".into(), CHARACTER.into(), "--order".into(), "4".into(), "--samples".into(), "16".into(), "--out".into(), dir.join("c.prt").to_str().unwrap().into()];
    for (dir, threads) in [(&one, "1"), (&two, "2")] {
        let a = args(dir);
        let o = whiteout(&a.iter().map(String::as_str).collect::<Vec<_>>(), &[("RAYON_NUM_THREADS", threads)]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (a, b) = (std::fs::read(one.join("c.prt")).unwrap(), std::fs::read(two.join("c.prt")).unwrap());
    assert_eq!(a, b, "1 and 2 threads baked different files");
    let bake = read_prt(&one.join("c.prt")).unwrap();
    assert!(bake.header.vertex_count > 3000, "the character has ~3,000 vertices");
    // Some vertices are shadowed (arms against the body), none get more than the open sky.
    let t0: Vec<f32> = (0..bake.header.vertex_count as usize).map(|v| bake.transfer_of(v)[0]).collect();
    let open = 0.5 / std::f32::consts::PI.sqrt(); // (1/π)·√π/2: an unshadowed vertex
    assert!(t0.iter().any(|&t| t < 0.5 * open), "no vertex is shadowed");
}

#[test]
fn bake_prt_rejects_bad_input_with_one_line_and_writes_nothing() {
    let dir = scratch("bad");
    let not_gltf = dir.join("not.glb");
    std::fs::write(&not_gltf, b"this is not a glTF file").unwrap();
    let empty = dir.join("empty.gltf");
    std::fs::write(&empty, br#"{"asset":{"version":"2.0"}}"#).unwrap();
    let out = dir.join("out.prt");
    let o = out.to_str().unwrap();
    let sub = dir.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let missing_dir = dir.join("nope/out.prt");
    let bin = dir.join("out.bin");
    let cases: &[(&[&str], &str)] = &[
        (&["--mesh", "/nonexistent/m.glb", "--order", "3", "--out", o], "/nonexistent/m.glb: cannot open: No such file or directory"),
        (&["--mesh", not_gltf.to_str().unwrap(), "--order", "3", "--out", o], "not.glb: not a glTF 2.0 file"),
        (&["--mesh", empty.to_str().unwrap(), "--order", "3", "--out", o], "empty.gltf: no triangles to bake"),
        (&["--mesh", BOX_GLB, "--order", "1", "--out", o], "--order 1 (expected 2, 3 or 4 SH bands)"),
        (&["--mesh", BOX_GLB, "--order", "5", "--out", o], "--order 5 (expected 2, 3 or 4 SH bands)"),
        (&["--mesh", BOX_GLB, "--order", "3", "--samples", "0", "--out", o], "--samples 0 (expected 1..="),
        (&["--mesh", BOX_GLB, "--order", "3", "--albedo", "2", "--out", o], "--albedo 2 (expected 0..=1)"),
        (&["--mesh", BOX_GLB, "--order", "3", "--out", sub.to_str().unwrap()], "is a directory"),
        (&["--mesh", BOX_GLB, "--order", "3", "--out", bin.to_str().unwrap()], "--out must name a .prt file"),
        (&["--mesh", BOX_GLB, "--order", "3", "--out", missing_dir.to_str().unwrap()], "does not exist"),
    ];
    for (args, needle) in cases {
        let mut full = vec!["bake-prt"];
        full.extend_from_slice(args);
        let r = whiteout(&full, &[]);
        let err = stderr(&r);
        assert!(!r.status.success(), "{args:?} succeeded");
        assert!(err.contains(needle), "{args:?}: stderr lacks {needle:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        assert_eq!(err.matches(needle).count(), 1, "{args:?}: said once: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(files_in(&dir), vec!["empty.gltf", "not.glb", "sub"], "{args:?} wrote something");
        assert!(files_in(&sub).is_empty());
    }
}
