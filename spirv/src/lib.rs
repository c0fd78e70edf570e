//! GLSL → SPIR-V for Whiteout, with shaderc (glslang).
//!
//! * [`get`] returns a shader compiled at build time by `build.rs` (every file under `glsl/`).
//! * [`compile`] compiles a shader at run time with extra `#define`s, from the embedded sources:
//!   this is how knobs such as SH order or histogram bin counts pick a permutation.
//! * [`SourceTree::read_dir`] reads a tree from disk, for hot reload and for tests; `deps`
//!   says which shaders an edit affects and rebuilds a build-time shader from an edited tree.
#![deny(unsafe_code)]

mod compile;
mod deps;

pub use compile::{compile_all, shader_kind, walk, ShaderError, SourceTree};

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
    embedded_ref().clone()
}

pub(crate) fn embedded_ref() -> &'static SourceTree {
    static TREE: std::sync::OnceLock<SourceTree> = std::sync::OnceLock::new();
    TREE.get_or_init(|| SourceTree::from_sources("glsl", embedded::SOURCES.iter().copied()))
}

/// The `glsl/` directory of the source tree this crate was built from: what `whiteout run`
/// watches for shader hot reload unless told otherwise.
pub const SOURCE_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../glsl");

/// Which build-time shader `words` are, if they are one: the very slice [`get`] returns, or a
/// copy of it.
pub fn embedded_name(words: &[u32]) -> Option<&'static str> {
    let same = |w: &[u32]| std::ptr::eq(w, words) || w == words;
    embedded::SHADERS.iter().find(|(_, w)| same(w)).map(|(n, _)| *n)
}

/// Compiles an embedded shader at run time with extra `#define NAME VALUE`s.
pub fn compile(name: &str, defines: &[(&str, &str)]) -> Result<Vec<u32>, ShaderError> {
    embedded_ref().compile(name, defines)
}
