//! Every relative link in `README.md` and `docs/*.md` must lead to a file or folder that
//! exists, so moving or renaming a doc cannot leave a reader at a dead end. Links to the web
//! (`scheme:`) and to a heading of the same page (`#…`) are not checked; a link's own `#heading`
//! part is dropped before the file is looked up. Code (fenced blocks and `inline spans`) holds no
//! links.
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").canonicalize().unwrap()
}

/// The markdown files the check covers: the README and every `docs/*.md`.
fn docs() -> Vec<PathBuf> {
    let mut files = vec![repo().join("README.md")];
    let mut in_docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    in_docs.sort();
    files.extend(in_docs);
    files
}

/// The text outside fenced code blocks and inline code spans, line by line (1-based numbers).
fn prose(text: &str) -> Vec<(usize, String)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Drop `code spans`: the text between pairs of backticks.
        let kept: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
        out.push((i + 1, kept));
    }
    out
}

/// The targets of inline links `[text](target)` and images `![alt](target)` on a line.
fn link_targets(line: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut rest = line;
    while let Some(at) = rest.find("](") {
        let after = &rest[at + 2..];
        let Some(end) = after.find(')') else { break };
        // A title after the target (`(file.md "title")`) is not part of the path.
        let target = after[..end].split_whitespace().next().unwrap_or("").trim_matches(|c| c == '<' || c == '>');
        targets.push(target.to_string());
        rest = &after[end..];
    }
    targets
}

/// Whether a link target is one this check resolves: relative, and not only a heading.
fn is_relative_file(target: &str) -> bool {
    let scheme = target.split_once(':').is_some_and(|(s, _)| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)));
    !(target.is_empty() || target.starts_with('#') || scheme || target.starts_with('/'))
}

/// Every relative link of `file` whose target does not exist: "FILE:LINE: target".
fn broken_links(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let dir = file.parent().unwrap();
    let mut broken = Vec::new();
    for (n, line) in prose(&text) {
        for target in link_targets(&line).into_iter().filter(|t| is_relative_file(t)) {
            let path = target.split('#').next().unwrap();
            if !dir.join(path).exists() {
                let shown = file.strip_prefix(repo()).unwrap_or(file);
                broken.push(format!("{}:{n}: {target}", shown.display()));
            }
        }
    }
    broken
}

#[test]
fn every_relative_link_in_the_readme_and_docs_resolves_to_a_file() {
    let files = docs();
    assert!(files.len() > 1, "no docs found: {files:?}");
    let broken: Vec<String> = files.iter().flat_map(|f| broken_links(f)).collect();
    assert!(broken.is_empty(), "links to files that do not exist:\n{}", broken.join("\n"));
}

#[test]
fn the_link_finder_sees_links_and_skips_code_urls_and_headings() {
    let text = "See [a](a.md) and ![p](img/p.png \"title\").\n`[not](code.md)` [web](https://x.org) [here](#top)\n```\n[fenced](f.md)\n```\n[b](b.md#part)\n";
    let found: Vec<String> = prose(text).iter().flat_map(|(_, l)| link_targets(l)).filter(|t| is_relative_file(t)).collect();
    assert_eq!(found, ["a.md", "img/p.png", "b.md#part"]);
}
