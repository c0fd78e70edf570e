//! What a source edit touches, for hot reload: the files a shader includes (read from its
//! `#include` lines), the files that differ between two trees, the shaders an edit affects, and
//! whether a build-time shader's sources still match a tree's.
use crate::compile::{SourceTree, ShaderError};
use std::collections::BTreeSet;

/// The `#include` lines of `text`: (requested name, whether it was `"quoted"`).
fn include_lines(text: &str) -> impl Iterator<Item = (&str, bool)> {
    text.lines().filter_map(|line| {
        let rest = line.trim_start().strip_prefix('#')?.trim_start().strip_prefix("include")?.trim();
        let (open, close, quoted) = match rest.chars().next()? {
            '"' => ('"', '"', true),
            '<' => ('<', '>', false),
            _ => return None,
        };
        let name = rest.strip_prefix(open)?.split(close).next()?;
        Some((name, quoted))
    })
}

impl SourceTree {
    /// The files `name` includes, transitively, as their `#include` lines say, whatever `#if`
    /// they sit under: a superset of what a compile reads, so an edit is never missed. Includes
    /// that resolve to no file are left out (the compile reports them).
    pub fn includes(&self, name: &str) -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut todo = vec![name.to_string()];
        while let Some(file) = todo.pop() {
            let Some(text) = self.text(&file) else { continue };
            for (requested, quoted) in include_lines(text) {
                if let Some(found) = self.resolve(requested, quoted, &file) {
                    if seen.insert(found.clone()) {
                        todo.push(found);
                    }
                }
            }
        }
        seen.remove(name);
        seen
    }

    /// Files whose text differs between `self` and `newer`: edited, added or removed.
    pub fn changed_files(&self, newer: &SourceTree) -> BTreeSet<String> {
        let names: BTreeSet<&str> = self.files().chain(newer.files()).map(|(n, _)| n).collect();
        names.into_iter().filter(|n| self.text(n) != newer.text(n)).map(str::to_string).collect()
    }

    /// The shaders of this tree that are, or include, one of `files`, in sorted order.
    pub fn dependents(&self, files: &BTreeSet<String>) -> Vec<String> {
        self.shaders()
            .filter(|s| files.contains(*s) || self.includes(s).iter().any(|i| files.contains(i)))
            .map(str::to_string)
            .collect()
    }

    /// Whether `name` and everything it includes read the same here as in `other`.
    pub fn same_sources(&self, other: &SourceTree, name: &str) -> bool {
        let mine = self.includes(name);
        self.text(name) == other.text(name) && mine == other.includes(name) && mine.iter().all(|f| self.text(f) == other.text(f))
    }

    /// Hot reload at pipeline creation: when `words` are a shader compiled at build time whose
    /// sources in this tree differ from the embedded ones, that shader compiled from this tree
    /// (no `#define`s, as at build time). `None`: use `words` as they are (a run-time
    /// permutation, already compiled from the tree in force, or an unchanged shader).
    pub fn reload_of(&self, words: &[u32]) -> Option<Result<Vec<u32>, ShaderError>> {
        let name = crate::embedded_name(words)?;
        if self.same_sources(crate::embedded_ref(), name) {
            return None;
        }
        Some(self.compile(name, &[]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(files: &[(&str, &str)]) -> SourceTree {
        SourceTree::from_sources("glsl", files.iter().copied())
    }

    const A: &str = "#version 450\n#include \"a.glsl\"\nvoid main() {}\n";

    #[test]
    fn includes_follow_quoted_and_angled_includes_transitively() {
        let t = tree(&[
            ("x/s.frag", A),
            ("x/a.glsl", "  #  include <b.glsl>\n// #include \"c.glsl\"\n"),
            ("include/b.glsl", "#include \"b.glsl\"\n#include \"nowhere.glsl\"\n"),
            ("include/c.glsl", ""),
        ]);
        let got: Vec<String> = t.includes("x/s.frag").into_iter().collect();
        assert_eq!(got, ["include/b.glsl", "x/a.glsl"]);
    }

    #[test]
    fn an_edited_include_affects_the_shaders_that_include_it_and_no_other() {
        let old = tree(&[("p/s.frag", A), ("p/t.frag", "#version 450\nvoid main() {}\n"), ("p/a.glsl", "")]);
        let new = tree(&[("p/s.frag", A), ("p/t.frag", "#version 450\nvoid main() {}\n"), ("p/a.glsl", "// edit\n")]);
        let changed = old.changed_files(&new);
        assert_eq!(changed.iter().collect::<Vec<_>>(), ["p/a.glsl"]);
        assert_eq!(new.dependents(&changed), ["p/s.frag"]);
        assert!(!new.same_sources(&old, "p/s.frag") && new.same_sources(&old, "p/t.frag"));
    }

    #[test]
    fn added_and_removed_files_are_changes() {
        let old = tree(&[("a.frag", A)]);
        let new = tree(&[("b.frag", A)]);
        assert_eq!(old.changed_files(&new).into_iter().collect::<Vec<_>>(), ["a.frag", "b.frag"]);
    }

    #[test]
    fn reload_of_recompiles_an_edited_embedded_shader_only() {
        let name = "display/encode_srgb.comp";
        let words = crate::get(name).unwrap();
        let embedded = crate::embedded_tree();
        assert!(embedded.reload_of(words).is_none(), "unchanged sources keep the build-time words");
        let edited: Vec<(String, String)> =
            embedded.files().map(|(n, t)| (n.to_string(), if n == name { format!("{t}\n// edited\n") } else { t.to_string() })).collect();
        let edited = SourceTree::from_sources("glsl", edited.iter().map(|(n, t)| (n.as_str(), t.as_str())));
        let fresh = edited.reload_of(words).expect("an edited shader is rebuilt").unwrap();
        assert_eq!(fresh[0], 0x0723_0203, "SPIR-V magic");
        assert!(edited.reload_of(&fresh).is_none(), "words not built at build time are left alone");
    }
}
