//! The shape of `demo/src/bench/` (issue "The seam, finished"): no import circle. The driver
//! (`mod.rs`) may import anything; `common.rs`, the one leaf, imports nothing of the crate;
//! every other file (the groups, `frame`, `plot`) imports of the crate only `common`. So the
//! graph is driver → files → leaf, with no way back.
//!
//! The imports are read from the sources as `engine/tests/module_graph.rs` reads them: the
//! `crate::…` and `super::…` paths anywhere in the code (also inside `{…}` groups, and `*`),
//! with comments left out.
use std::path::{Path, PathBuf};

const DRIVER: &str = "mod";
const LEAF: &str = "common";

fn bench_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src/bench")
}

/// The bench's files by module name (`tone.rs` is `tone`), and their text. A folder inside would hold files this check does not read: it is an error.
fn files() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(bench_dir()).unwrap() {
        let p = e.unwrap().path();
        assert!(!p.is_dir(), "{}: a folder in demo/src/bench/ (each group is one file beside the driver)", p.display());
        if p.extension().is_some_and(|x| x == "rs") {
            let name = p.file_stem().unwrap().to_string_lossy().to_string();
            out.push((name, std::fs::read_to_string(&p).unwrap()));
        }
    }
    out.sort();
    out
}

fn code_of(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths that follow `prefix::` in `code`; `prefix::{a, b::c}` gives `a` and `b::c`, and
/// `prefix::*` gives `*`.
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let needle = format!("{prefix}::");
    let mut at = 0;
    while let Some(i) = code[at..].find(&needle) {
        let start = at + i;
        at = start + needle.len();
        if code[..start].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        let rest = code[at..].trim_start();
        if let Some(group) = rest.strip_prefix('{') {
            let (mut depth, mut item) = (0, String::new());
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(std::mem::take(&mut item));
                        continue;
                    }
                    _ => {}
                }
                item.push(c);
            }
            out.push(item);
        } else {
            out.push(rest.chars().take_while(|c| is_ident(*c) || *c == ':' || *c == '*').collect());
        }
    }
    out.into_iter().map(|p| p.chars().filter(|c| is_ident(*c) || *c == ':' || *c == '*').collect::<String>()).filter(|p| !p.is_empty()).collect()
}

/// What `text` imports of the crate that a file other than the driver may not: any `crate::`
/// path but `crate::bench::common…`, any `super::` path but `super::common…`; for the leaf,
/// every `crate::` and `super::` path.
fn forbidden(text: &str, leaf: bool) -> Vec<String> {
    let code = &code_of(text);
    let is_leaf = |p: &str| p == LEAF || p.starts_with(&format!("{LEAF}::"));
    let mut bad: Vec<String> = paths_after(code, "crate").into_iter().filter(|p| leaf || !p.strip_prefix("bench::").is_some_and(is_leaf)).map(|p| format!("crate::{p}")).collect();
    bad.extend(paths_after(code, "super").into_iter().filter(|p| leaf || !is_leaf(p)).map(|p| format!("super::{p}")));
    bad
}

#[test]
fn the_import_check_sees_grouped_glob_and_inline_paths() {
    assert_eq!(forbidden("use super::common::{Row, Setup};\nuse crate::bench::common::Timing;", false), Vec::<String>::new());
    assert_eq!(forbidden("use super::{common::Row, tone::BINS};", false), ["super::tone::BINS"]);
    assert_eq!(forbidden("use super::*;", false), ["super::*"]);
    assert_eq!(forbidden("let w = crate::bench::wall_ratio(x);", false), ["crate::bench::wall_ratio"]);
    assert_eq!(forbidden("use crate::cli::BenchArgs;", false), ["crate::cli::BenchArgs"]);
    assert_eq!(forbidden("use super::common::Row;", true), ["super::common::Row"]);
    // A comment is not an import; a path inside another identifier is not this crate's.
    assert_eq!(forbidden("// use super::tone::BINS;\nuse my_crate::tone::x;", false), Vec::<String>::new());
}

#[test]
fn bench_files_import_only_the_common_leaf_and_the_leaf_imports_nothing() {
    let files = files();
    assert!(files.iter().any(|(n, _)| n == LEAF) && files.iter().any(|(n, _)| n == DRIVER), "demo/src/bench/ must hold {DRIVER}.rs and {LEAF}.rs: {:?}", files.iter().map(|f| &f.0).collect::<Vec<_>>());
    let mut errors = Vec::new();
    for (name, text) in files.iter().filter(|(n, _)| n != DRIVER) {
        let bad = forbidden(text, name == LEAF);
        if !bad.is_empty() {
            let rule = if name == LEAF { "the leaf imports nothing of the crate" } else { "a bench file imports of the crate only bench::common" };
            errors.push(format!("demo/src/bench/{name}.rs: {} ({rule})", bad.join(", ")));
        }
    }
    assert!(errors.is_empty(), "import circle risk in demo/src/bench/:\n{}", errors.join("\n"));
}

/// A file the driver does not declare is not compiled, so the import check above would be
/// reading code that does not exist for the compiler.
#[test]
fn every_bench_file_is_a_module_of_the_driver() {
    let files = files();
    let driver = code_of(&files.iter().find(|(n, _)| n == DRIVER).expect("demo/src/bench/mod.rs").1);
    for (name, _) in files.iter().filter(|(n, _)| n != DRIVER) {
        assert!(driver.lines().any(|l| l.trim() == format!("mod {name};")), "demo/src/bench/{name}.rs is not declared `mod {name};` in demo/src/bench/mod.rs");
    }
}
