//! Shader hot reload for `whiteout run`. Every few frames the window polls a GLSL directory (the
//! source tree's `glsl/` unless `--shader-dir` names another): one walk that stats each file.
//! When a stamp of (path, size, mtime) changes, the tree is read, the files that differ from the
//! last read are found, and the shaders that are or include one of them are compiled with the
//! run-time compiler. If any fails, its glslang lines (`FILE:LINE: error: …`) are reported and
//! the last good pipelines keep running. If all compile and a pipeline of the run was made from
//! one of them, the new tree is given to the context (`Context::set_shader_sources`) and the
//! scene's GPU objects are rebuilt from it, as a scene reload rebuilds them: the techniques own
//! their pipelines with no common way to remake one alone, and a rebuild costs what loading the
//! scene costs. Shaders the edit did not touch keep their build-time words
//! (`SourceTree::reload_of`), so only the edited ones are compiled again.
//!
//! Polling (rather than inotify through a crate) is a few dozen `stat` calls every 15 frames; it
//! sees edits made by renaming a file over another, which editors do, and needs no dependency.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::Result;
use crate::objects::SceneObjects;
use crate::scene::Scene;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use whiteout_spirv::{ShaderError, SourceTree};
/// The source tree's `glsl/`, watched by default.
pub use whiteout_spirv::SOURCE_DIR;

/// What a poll found.
#[derive(Debug)]
pub enum ShaderChange {
    /// Every shader the edit touches compiled: run `tree`. `shaders` are those touched.
    Compiled { tree: SourceTree, shaders: Vec<String> },
    /// Some did not: the diagnostics, one line per message.
    Rejected { errors: Vec<String> },
}

/// What applying a change did.
pub enum ShaderReload {
    /// The scene's GPU objects, rebuilt from the new sources: swap them in. (Shaders are named
    /// by path, as diagnostics name them.)
    Rebuilt { objects: SceneObjects, shaders: Vec<String> },
    /// The touched shaders compile but no pipeline of this run was made from one: the new
    /// sources are in force for pipelines made later, nothing is rebuilt.
    Unused { shaders: Vec<String> },
    /// Errors, one line each; the last good pipelines keep running.
    Rejected { errors: Vec<String> },
}

pub struct ShaderWatcher {
    root: PathBuf,
    /// How diagnostics name the root: its canonical path, so `FILE:LINE` opens in an editor.
    prefix: String,
    stamp: u64,
    /// The sources as last read, good or bad: an edit is what differs from them.
    seen: SourceTree,
    /// The sources last given to the context; `None`: the embedded ones.
    good: Option<SourceTree>,
}

/// A diagnostic as lines: glslang's messages, without its "N errors generated." tally.
pub fn error_lines(e: &ShaderError) -> Vec<String> {
    let text = e.to_string();
    let tally = |l: &str| l.ends_with(" generated.") && l.split(' ').next().is_some_and(|n| n.parse::<u32>().is_ok());
    text.lines().map(str::trim_end).filter(|l| !l.is_empty() && !tally(l)).map(str::to_string).collect()
}

/// (path, size, mtime) of every file under `root`, hashed; a failed walk hashes its error.
fn stamp(root: &Path) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    match whiteout_spirv::walk(root) {
        Ok(paths) => {
            for p in paths {
                p.hash(&mut h);
                if let Ok(m) = std::fs::metadata(&p) {
                    m.len().hash(&mut h);
                    m.modified().ok().hash(&mut h);
                }
            }
        }
        Err(e) => e.to_string().hash(&mut h),
    }
    h.finish()
}

impl ShaderWatcher {
    /// Watches `root`, taking what is there now as what is running.
    pub fn new(root: &Path) -> Result<Self> {
        let root = root.canonicalize().map_err(|e| crate::error::EngineError::Io { path: root.display().to_string(), reason: format!("cannot watch this shader directory: {e}") })?;
        let prefix = root.display().to_string();
        let stamp = stamp(&root);
        let seen = SourceTree::read_dir(&root, &prefix)?;
        Ok(ShaderWatcher { root, prefix, stamp, seen, good: None })
    }

    /// The watched directory (canonical).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Looks once; `None` when nothing changed, or when no shader is touched by what did.
    pub fn poll(&mut self) -> Option<ShaderChange> {
        let now = stamp(&self.root);
        if now == self.stamp {
            return None;
        }
        self.stamp = now;
        let tree = match SourceTree::read_dir(&self.root, &self.prefix) {
            Ok(t) => t,
            Err(e) => return Some(ShaderChange::Rejected { errors: error_lines(&e) }),
        };
        let shaders = tree.dependents(&self.seen.changed_files(&tree));
        self.seen = tree;
        if shaders.is_empty() {
            return None;
        }
        let errors: Vec<String> = shaders.iter().filter_map(|s| self.seen.compile(s, &[]).err()).flat_map(|e| error_lines(&e)).collect();
        if errors.is_empty() {
            Some(ShaderChange::Compiled { tree: self.seen.clone(), shaders })
        } else {
            Some(ShaderChange::Rejected { errors })
        }
    }

    /// Puts a compiled change in force on `ctx` and, when the run uses a touched shader,
    /// rebuilds `scene`'s GPU objects from it. A failed rebuild (a permutation that does not
    /// compile, say) puts the last good sources back.
    pub fn apply(&mut self, change: ShaderChange, ctx: &Context, scene: &Scene) -> ShaderReload {
        let (tree, shaders) = match change {
            ShaderChange::Rejected { errors } => return ShaderReload::Rejected { errors },
            ShaderChange::Compiled { tree, shaders } => (tree, shaders),
        };
        let used = ctx.shader_files();
        let named = |shaders: &[String]| shaders.iter().map(|s| format!("{}/{s}", self.prefix)).collect::<Vec<_>>();
        ctx.set_shader_sources(Some(tree.clone()));
        if !shaders.iter().any(|s| used.contains(s)) {
            self.good = Some(tree);
            return ShaderReload::Unused { shaders: named(&shaders) };
        }
        match SceneObjects::new(ctx, scene) {
            Ok(objects) => {
                let shaders = named(&shaders);
                self.good = Some(tree);
                ShaderReload::Rebuilt { objects, shaders }
            }
            Err(e) => {
                ctx.set_shader_sources(self.good.clone());
                let errors = match &e {
                    crate::error::EngineError::Shader(s) => error_lines(s),
                    other => vec![other.to_string()],
                };
                ShaderReload::Rejected { errors }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, text: &str, age: u64) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
        // An explicit time: coarse file-system clocks must not hide an edit.
        let t = std::time::SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(1_700_000_000 + age);
        std::fs::File::options().write(true).open(path).unwrap().set_modified(t).unwrap();
    }

    const FRAG: &str = "#version 450\n#include \"tint.glsl\"\nlayout(location = 0) out vec4 o;\nvoid main() { o = TINT; }\n";

    #[test]
    fn edits_are_compiled_once_and_a_bad_one_names_file_and_line() {
        let dir = std::env::temp_dir().join(format!("whiteout-shader-watch-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write(&dir.join("x/a.frag"), FRAG, 0);
        write(&dir.join("x/b.frag"), "#version 450\nvoid main() {}\n", 0);
        write(&dir.join("include/tint.glsl"), "#define TINT vec4(1.0)\n", 0);
        let mut w = ShaderWatcher::new(&dir).unwrap();
        assert!(w.poll().is_none(), "nothing changed");
        write(&dir.join("x/a.frag"), &FRAG.replace("o = TINT;", "o = TINT;\n    o += oops;"), 1);
        match w.poll() {
            Some(ShaderChange::Rejected { errors }) => {
                let file = format!("{}/x/a.frag:5: error:", w.root().display());
                assert!(errors[0].starts_with(&file) && errors[0].contains("oops"), "{errors:?}");
                assert!(errors.iter().all(|e| !e.ends_with("generated.")), "{errors:?}");
            }
            other => panic!("expected a rejection, got {other:?}"),
        }
        assert!(w.poll().is_none(), "a rejected edit is reported once");
        write(&dir.join("include/tint.glsl"), "#define TINT vec4(0.5)\n", 2);
        write(&dir.join("x/a.frag"), FRAG, 2);
        match w.poll() {
            Some(ShaderChange::Compiled { shaders, .. }) => assert_eq!(shaders, ["x/a.frag"], "b.frag includes nothing edited"),
            other => panic!("expected a compiled change, got {other:?}"),
        }
        write(&dir.join("notes.txt"), "not a shader", 3);
        assert!(w.poll().is_none(), "a file no shader includes touches nothing");
        std::fs::remove_dir_all(&dir).ok();
    }
}
