//! GLSL → SPIR-V for Whiteout, with shaderc (glslang).
//!
//! * [`get`] returns a shader compiled at build time by `build.rs` (every file under `glsl/`).
//! * [`compile`] compiles a shader at run time with extra `#define`s, from the embedded sources:
//!   this is how knobs such as SH order or histogram bin counts pick a permutation.
//! * [`SourceTree::read_dir`] reads a tree from disk, for hot reload and for tests.
#![deny(unsafe_code)]

mod compile;

pub use compile::{compile_all, shader_kind, ShaderError, SourceTree};

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// A shader compiled at build time, by its path relative to `glsl/` (`"smoke/mesh.vert"`).
pub fn get(name: &str) -> Result<&'static [u32], ShaderError> {
    embedded::SHADERS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, w)| *w)
        .ok_or_else(|| ShaderError::Unknown { name: format!("glsl/{name}") })
}

/// Names of every embedded shader.
pub fn names() -> impl Iterator<Item = &'static str> {
    embedded::SHADERS.iter().map(|(n, _)| *n)
}

/// The embedded copy of `glsl/` (shaders and includes), as it was at build time.
pub fn embedded_tree() -> SourceTree {
    SourceTree::from_sources("glsl", embedded::SOURCES.iter().copied())
}

/// Compiles an embedded shader at run time with extra `#define NAME VALUE`s.
pub fn compile(name: &str, defines: &[(&str, &str)]) -> Result<Vec<u32>, ShaderError> {
    embedded_tree().compile(name, defines)
}
