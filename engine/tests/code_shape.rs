//! The code's shape, as the brief sets it: every source file of the workspace's crates (their
//! `src/`, not their tests) under 600 lines, and every function under 80, with the one listed
//! exception. Functions are found by their `fn` line and closed by the first `}` at the same
//! indentation (the code is written in rustfmt's layout); a one-line function counts one.
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 600;
const MAX_FN_LINES: usize = 80;

/// Functions allowed over the limit, each with why: `rendergraph/src/access.rs`'s `info` is the
/// access table itself (one row of stage, access, layout and usage per `Access`), which split
/// across functions would no longer read as one table.
const LONG_FUNCTIONS: [(&str, &str); 1] = [("rendergraph/src/access.rs", "info")];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// (name, first line, length) of each function in `text`.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let body = l.trim_start();
        let indent = &l[..l.len() - body.len()];
        let Some(at) = body.find("fn ").filter(|&k| body[..k].split_whitespace().all(|w| ["pub", "pub(crate)", "pub(super)", "const", "unsafe", "async"].contains(&w))) else { continue };
        if body.trim_end().ends_with(';') {
            continue; // a trait's declaration
        }
        let name: String = body[at + 3..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        let end = if body.trim_end().ends_with('}') { i } else { (i..lines.len()).find(|&j| lines[j].trim_end() == format!("{indent}}}")).unwrap_or(i) };
        out.push((name, i + 1, end - i + 1));
    }
    out
}

#[test]
fn source_files_and_functions_keep_their_size_limits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut files = Vec::new();
    for krate in std::fs::read_dir(root).unwrap().map(|e| e.unwrap().path()).filter(|p| p.join("Cargo.toml").is_file() && p.join("src").is_dir()) {
        sources(&krate.join("src"), &mut files);
    }
    assert!(files.len() > 100, "only {} source files found under {}", files.len(), root.display());
    let (mut long_files, mut long_fns, mut excepted) = (Vec::new(), Vec::new(), 0);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let rel = f.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            long_files.push(format!("{rel}: {n} lines"));
        }
        for (name, line, len) in functions(&text).into_iter().filter(|f| f.2 > MAX_FN_LINES) {
            if LONG_FUNCTIONS.contains(&(rel.as_str(), name.as_str())) {
                excepted += 1;
            } else {
                long_fns.push(format!("{rel}:{line}: fn {name}, {len} lines"));
            }
        }
    }
    assert!(long_files.is_empty(), "source files over {MAX_FILE_LINES} lines: {long_files:#?}");
    assert!(long_fns.is_empty(), "functions over {MAX_FN_LINES} lines: {long_fns:#?}");
    assert_eq!(excepted, LONG_FUNCTIONS.len(), "an exception that no longer applies: take it off LONG_FUNCTIONS");
}

#[test]
fn the_function_finder_measures_what_it_is_shown() {
    let text = "fn a() {\n    x();\n}\n    pub(crate) fn b(&self) -> u32 { 1 }\nimpl T {\n    pub fn c() {\n        if y {\n        }\n    }\n}\ntrait U {\n    fn d();\n}\n";
    assert_eq!(functions(text), vec![("a".into(), 1, 3), ("b".into(), 4, 1), ("c".into(), 6, 4)]);
}
