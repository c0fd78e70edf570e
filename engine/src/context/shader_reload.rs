//! Shader hot reload at pipeline creation. Techniques build most pipelines from the words
//! compiled at build time (`whiteout_spirv::get`) and the rest from run-time permutations
//! (`Context::compile_shader`, which already reads the sources in force). So that a reloaded
//! tree reaches both without every technique asking the context for its words, each shader
//! module is made from [`Context::shader_words`]: build-time words whose sources the tree in
//! force has edited are compiled again from it. With the embedded sources in force (every run
//! until a first shader reload) the words pass through untouched.
use super::device::Context;
use crate::error::Result;
use std::borrow::Cow;
use std::collections::BTreeSet;

impl Context {
    /// The words a module is made from: `words`, or the same shader compiled from the sources
    /// given to [`Self::set_shader_sources`] when those differ from the build-time ones. Notes
    /// the shader's file (`OpSource`) among those pipelines were made from.
    pub(super) fn shader_words<'w>(&self, words: &'w [u32]) -> Result<Cow<'w, [u32]>> {
        let tree = self.shaders.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(file) = super::spirv_source_file(words) {
            // Run-time permutations of a reloaded tree name their file with its prefix.
            let prefix = tree.as_ref().map(|t| format!("{}/", t.prefix()));
            let rel = prefix.and_then(|p| file.strip_prefix(&p).map(str::to_string)).unwrap_or(file);
            self.owned.lock().unwrap_or_else(|p| p.into_inner()).shader_files.insert(rel);
        }
        match tree.as_ref().and_then(|t| t.reload_of(words)) {
            Some(fresh) => Ok(Cow::Owned(fresh?)),
            None => Ok(Cow::Borrowed(words)),
        }
    }

    /// Every shader file (relative to `glsl/`) a pipeline of this context was made from, so
    /// far: an edit to any other file cannot change what is drawn.
    pub fn shader_files(&self) -> BTreeSet<String> {
        self.owned.lock().unwrap_or_else(|p| p.into_inner()).shader_files.clone()
    }
}
