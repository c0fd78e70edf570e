//! The build-time compiler (the same `SourceTree` code `build.rs` runs) on a test-only tree of
//! deliberately broken shaders.
use std::path::Path;
use whiteout_spirv::{ShaderError, SourceTree};

fn broken_tree() -> SourceTree {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/broken-glsl");
    SourceTree::read_dir(&root, "glsl").expect("read test tree")
}

#[test]
fn glsl_error_names_file_and_line() {
    let err = broken_tree().compile("sub/bad.frag", &[]).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, ShaderError::Compile { .. }), "{err:?}");
    assert!(text.starts_with("glsl/sub/bad.frag:4: error:"), "got: {text}");
    assert!(text.contains("undeclared_thing"), "got: {text}");
}

#[test]
fn missing_include_is_a_clear_error() {
    let text = broken_tree().compile("missing_include.frag", &[]).unwrap_err().to_string();
    assert!(text.starts_with("glsl/missing_include.frag:3: error:"), "got: {text}");
    assert!(text.contains("nowhere.glsl"), "got: {text}");
}

#[test]
fn include_resolves_from_include_dir_and_defines_select_permutation() {
    let tree = broken_tree();
    let words = tree.compile("uses_include.frag", &[("RED", "1")]).expect("compiles with RED");
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    let err = tree.compile("uses_include.frag", &[]).unwrap_err().to_string();
    assert!(err.contains("glsl/uses_include.frag:9:"), "without RED the #else branch fails: {err}");
}

#[test]
fn compile_all_reports_every_broken_shader() {
    let errors = whiteout_spirv::compile_all(&broken_tree()).unwrap_err();
    let names: Vec<String> = errors.iter().map(|e| e.to_string().split(':').next().unwrap_or("").to_string()).collect();
    assert_eq!(names, ["glsl/missing_include.frag", "glsl/sub/bad.frag", "glsl/uses_include.frag"]);
}

#[test]
fn every_project_shader_is_embedded() {
    let names: Vec<&str> = whiteout_spirv::names().collect();
    assert!(names.contains(&"display/encode_srgb.comp"), "{names:?}");
    for n in names {
        assert_eq!(whiteout_spirv::get(n).unwrap()[0], 0x0723_0203, "{n}");
    }
}

#[test]
fn unknown_shader_name_is_an_error() {
    let err = whiteout_spirv::compile("no/such.frag", &[]).unwrap_err();
    assert_eq!(err.to_string(), "glsl/no/such.frag: no such shader (expected a .vert, .frag, .comp or .geom file under glsl/)");
}
