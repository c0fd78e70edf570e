//! The one GLSL → SPIR-V path, shared by `build.rs` (through `#[path]`) and the run-time API, so
//! build-time and run-time compiles cannot drift apart.
//!
//! Sources are looked up through a [`SourceTree`]: a map from paths relative to the GLSL root
//! (`smoke/mesh.vert`, `include/color.glsl`) to their text. `#include "x"` resolves relative to the
//! including file first and then from `include/`; `#include <x>` only from `include/`.
//! Error messages name files as `<prefix>/<relative path>`, with `prefix = "glsl"` for the
//! project's own tree, so glslang's diagnostics read `glsl/<file>:<line>: error: ...`.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// Shader stages we compile, chosen by file extension.
pub const EXTENSIONS: [(&str, shaderc::ShaderKind); 4] = [
    ("vert", shaderc::ShaderKind::Vertex),
    ("frag", shaderc::ShaderKind::Fragment),
    ("comp", shaderc::ShaderKind::Compute),
    ("geom", shaderc::ShaderKind::Geometry),
];

/// Why a shader did not compile. `Display` is the whole diagnostic, one line per glslang message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShaderError {
    /// A file could not be read.
    Io { path: String, reason: String },
    /// The name is not a shader this tree knows (wrong extension or absent).
    Unknown { name: String },
    /// glslang reported errors; `log` already reads `glsl/<file>:<line>: error: ...`.
    Compile { name: String, log: String },
    /// shaderc itself failed to start.
    Compiler(String),
}

impl fmt::Display for ShaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShaderError::Io { path, reason } => write!(f, "{path}: cannot read shader source: {reason}"),
            ShaderError::Unknown { name } => write!(
                f,
                "{name}: no such shader (expected a .vert, .frag, .comp or .geom file under glsl/)"
            ),
            ShaderError::Compile { log, .. } => write!(f, "{}", log.trim_end()),
            ShaderError::Compiler(why) => write!(f, "shaderc could not start: {why}"),
        }
    }
}

impl std::error::Error for ShaderError {}

/// Shader sources keyed by their path relative to the GLSL root, with `/` separators.
#[derive(Debug, Clone, Default)]
pub struct SourceTree {
    prefix: String,
    files: BTreeMap<String, String>,
}

impl SourceTree {
    /// Builds a tree from in-memory sources (the embedded copy, or a test's).
    pub fn from_sources<'a>(prefix: &str, files: impl IntoIterator<Item = (&'a str, &'a str)>) -> Self {
        let files = files.into_iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        SourceTree { prefix: prefix.to_string(), files }
    }

    /// Reads every file under `root` (recursively, sorted) into a tree.
    pub fn read_dir(root: &Path, prefix: &str) -> Result<Self, ShaderError> {
        let mut files = BTreeMap::new();
        for path in walk(root)? {
            let rel = relative_name(root, &path);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| ShaderError::Io { path: format!("{prefix}/{rel}"), reason: e.to_string() })?;
            files.insert(rel, text);
        }
        Ok(SourceTree { prefix: prefix.to_string(), files })
    }

    /// Every compilable shader (not includes), in sorted order.
    pub fn shaders(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str).filter(|k| shader_kind(k).is_some() && !k.starts_with("include/"))
    }

    /// All files with their text, sorted (for embedding).
    pub fn files(&self) -> impl Iterator<Item = (&str, &str)> {
        self.files.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// The text of one file, by its path relative to the root.
    pub fn text(&self, rel: &str) -> Option<&str> {
        self.files.get(rel).map(String::as_str)
    }

    /// How file names start in this tree's diagnostics (`glsl`, or a watched directory).
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    fn display(&self, rel: &str) -> String {
        format!("{}/{}", self.prefix, rel)
    }

    fn resolve_include(&self, requested: &str, kind: shaderc::IncludeType, includer: &str) -> Option<String> {
        let includer_rel = includer.strip_prefix(&format!("{}/", self.prefix)).unwrap_or(includer);
        self.resolve(requested, kind == shaderc::IncludeType::Relative, includer_rel)
    }

    /// The file an `#include` names: next to `includer_rel` first when `relative` (`"x"`), then
    /// under `include/`.
    pub(crate) fn resolve(&self, requested: &str, relative: bool, includer_rel: &str) -> Option<String> {
        let mut candidates = Vec::new();
        if relative {
            if let Some((dir, _)) = includer_rel.rsplit_once('/') {
                candidates.push(normalize(&format!("{dir}/{requested}")));
            } else {
                candidates.push(normalize(requested));
            }
        }
        candidates.push(normalize(&format!("include/{requested}")));
        candidates.into_iter().flatten().find(|c| self.files.contains_key(c))
    }

    /// Compiles `name` (relative to the root) with extra `#define NAME VALUE`s.
    pub fn compile(&self, name: &str, defines: &[(&str, &str)]) -> Result<Vec<u32>, ShaderError> {
        let kind = shader_kind(name).ok_or_else(|| ShaderError::Unknown { name: self.display(name) })?;
        let text = self.files.get(name).ok_or_else(|| ShaderError::Unknown { name: self.display(name) })?;
        let compiler = shaderc::Compiler::new().map_err(|e| ShaderError::Compiler(e.to_string()))?;
        let mut options = shaderc::CompileOptions::new().map_err(|e| ShaderError::Compiler(e.to_string()))?;
        // Vulkan 1.2 (SPIR-V 1.5): runs on 1.3 devices and on the 1.2 that RenderDoc 1.24 reports.
        options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_2 as u32);
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        options.set_generate_debug_info();
        for (k, v) in defines {
            options.add_macro_definition(k, Some(v));
        }
        options.set_include_callback(|requested, kind, includer, _depth| {
            let rel = self.resolve_include(requested, kind, includer).ok_or_else(|| {
                format!("cannot find \"{requested}\" (looked next to the including file and in {}/include/)", self.prefix)
            })?;
            Ok(shaderc::ResolvedInclude { resolved_name: self.display(&rel), content: self.files[&rel].clone() })
        });
        compiler
            .compile_into_spirv(text, kind, &self.display(name), "main", Some(&options))
            .map(|a| a.as_binary().to_vec())
            .map_err(|e| ShaderError::Compile { name: self.display(name), log: compile_log(e) })
    }
}

fn compile_log(e: shaderc::Error) -> String {
    match e {
        shaderc::Error::CompilationError(_, log) => log,
        other => other.to_string(),
    }
}

/// The stage for a file name, from its extension.
pub fn shader_kind(name: &str) -> Option<shaderc::ShaderKind> {
    let ext = name.rsplit_once('.')?.1;
    EXTENSIONS.iter().find(|(e, _)| *e == ext).map(|(_, k)| *k)
}

/// Resolves `.` and `..` in a `/`-separated relative path; `None` if it escapes the root.
fn normalize(path: &str) -> Option<String> {
    let mut parts: Vec<&str> = Vec::new();
    for p in path.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                parts.pop()?;
            }
            p => parts.push(p),
        }
    }
    Some(parts.join("/"))
}

fn relative_name(root: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(root).unwrap_or(path);
    rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
}

/// Every file under `root`, sorted, so embedding and builds are deterministic.
pub fn walk(root: &Path) -> Result<Vec<PathBuf>, ShaderError> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries = std::fs::read_dir(&dir)
            .map_err(|e| ShaderError::Io { path: dir.display().to_string(), reason: e.to_string() })?;
        for entry in entries {
            let path = entry.map_err(|e| ShaderError::Io { path: dir.display().to_string(), reason: e.to_string() })?.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Compiles every shader of a tree, collecting all failures rather than stopping at the first.
pub fn compile_all(tree: &SourceTree) -> Result<Vec<(String, Vec<u32>)>, Vec<ShaderError>> {
    let mut ok = Vec::new();
    let mut errors = Vec::new();
    for name in tree.shaders() {
        match tree.compile(name, &[]) {
            Ok(words) => ok.push((name.to_string(), words)),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() { Ok(ok) } else { Err(errors) }
}
