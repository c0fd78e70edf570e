//! The shape of `engine/src` (issue "one seam"): no import cycle between top-level modules, no
//! cycle among files larger than 3 files, technique modules that do not import each other, and
//! `#![deny(unsafe_code)]` on every module but the context and the memory.
//!
//! The imports are read from the sources: `crate::…` paths (also inside `use crate::{…}`
//! groups), `super::…`, `self::…` and `use child::…` of a module's own children. Comments and
//! the trailing `#[cfg(test)]` module of a file are left out (a test module's `super` is the
//! file itself).
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type ModPath = Vec<String>;

/// Every `.rs` file under `root`, by module path (`a/b.rs` and `a/b/mod.rs` are `[a, b]`).
fn modules(root: &Path) -> BTreeMap<ModPath, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            let rel = p.strip_prefix(root).unwrap();
            let mut parts: ModPath = rel.iter().map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
            if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
                parts.pop();
            }
            out.insert(parts, p);
        }
    }
    out
}

/// The source without comments and without its `#[cfg(test)] mod … { … }` blocks.
fn code_of(text: &str) -> String {
    let mut code: String = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    while let Some(i) = code.find("#[cfg(test)]\nmod ") {
        let Some(open) = code[i..].find(['{', ';']).map(|o| i + o) else { break };
        if code.as_bytes()[open] == b';' {
            code.replace_range(i..=open, "");
            continue;
        }
        let mut depth = 0;
        let mut end = code.len();
        for (k, c) in code[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        code.replace_range(i..end, "");
    }
    code
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths that follow `prefix::` in `code`; `prefix::{a, b::c}` gives `a` and `b::c`.
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let needle = format!("{prefix}::");
    let mut at = 0;
    while let Some(i) = code[at..].find(&needle) {
        let start = at + i;
        at = start + needle.len();
        if start > 0 && code[..start].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        let rest = &code[at..];
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 0;
            let mut item = String::new();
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
            out.push(rest.chars().take_while(|c| is_ident(*c) || *c == ':').collect());
        }
    }
    out.into_iter().map(|p| p.chars().filter(|c| is_ident(*c) || *c == ':').collect::<String>().trim_matches(':').to_string()).filter(|p| !p.is_empty()).collect()
}

/// The file module a path names: the longest prefix of it that is a module with a file.
fn resolve(mods: &BTreeMap<ModPath, PathBuf>, path: &[String]) -> Option<ModPath> {
    (1..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| mods.contains_key(p))
}

/// Edges from each file module to the file modules it imports.
fn imports(mods: &BTreeMap<ModPath, PathBuf>) -> BTreeMap<ModPath, BTreeSet<ModPath>> {
    let mut graph = BTreeMap::new();
    for (m, file) in mods {
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let is_dir_module = file.file_name().is_some_and(|f| f == "mod.rs" || f == "lib.rs");
        // `super` of a.rs is its parent; of a/mod.rs, a's parent too.
        let parent: ModPath = m[..m.len().saturating_sub(1)].to_vec();
        let mut targets = BTreeSet::new();
        let split = |p: &str| p.split("::").map(str::to_string).collect::<Vec<_>>();
        for p in paths_after(&code, "crate") {
            targets.extend(resolve(mods, &split(&p)));
        }
        for p in paths_after(&code, "super") {
            let path: ModPath = parent.iter().cloned().chain(split(&p)).collect();
            targets.extend(resolve(mods, &path));
        }
        let children: Vec<&ModPath> = if is_dir_module { mods.keys().filter(|k| k.len() == m.len() + 1 && k.starts_with(m)).collect() } else { Vec::new() };
        for c in children {
            let name = c.last().unwrap();
            let by_name = code.contains(&format!("use {name}::")) || code.contains(&format!("pub use {name}::")) || paths_after(&code, "self").iter().any(|p| p.split("::").next() == Some(name));
            if by_name {
                targets.insert(c.clone());
            }
        }
        targets.remove(m);
        graph.insert(m.clone(), targets);
    }
    graph
}

/// Strongly connected components (Tarjan), each sorted, in a deterministic order.
fn components<N: Ord + Clone>(graph: &BTreeMap<N, BTreeSet<N>>) -> Vec<Vec<N>> {
    struct T<'g, N> {
        g: &'g BTreeMap<N, BTreeSet<N>>,
        index: BTreeMap<N, usize>,
        low: BTreeMap<N, usize>,
        stack: Vec<N>,
        on: BTreeSet<N>,
        out: Vec<Vec<N>>,
    }
    fn visit<N: Ord + Clone>(t: &mut T<'_, N>, v: &N) {
        let i = t.index.len();
        t.index.insert(v.clone(), i);
        t.low.insert(v.clone(), i);
        t.stack.push(v.clone());
        t.on.insert(v.clone());
        for w in t.g.get(v).into_iter().flatten() {
            if !t.g.contains_key(w) {
                continue;
            }
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut c = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(&w);
                let done = &w == v;
                c.push(w);
                if done {
                    break;
                }
            }
            c.sort();
            t.out.push(c);
        }
    }
    let mut t = T { g: graph, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), on: BTreeSet::new(), out: Vec::new() };
    for v in graph.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

fn top_level(graph: &BTreeMap<ModPath, BTreeSet<ModPath>>) -> BTreeMap<String, BTreeSet<String>> {
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let name = |m: &ModPath| m.first().cloned().unwrap_or_else(|| "lib".into());
    for (m, ts) in graph {
        let e = top.entry(name(m)).or_default();
        for t in ts {
            if name(t) != name(m) {
                e.insert(name(t));
            }
        }
    }
    top
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn show(c: &[ModPath]) -> String {
    c.iter().map(|m| m.join("::")).collect::<Vec<_>>().join(", ")
}

#[test]
fn the_cycle_finder_finds_a_cycle_it_is_shown() {
    let g: BTreeMap<u32, BTreeSet<u32>> = [(1, [2].into()), (2, [3].into()), (3, [1].into()), (4, [1].into())].into();
    let big: Vec<Vec<u32>> = components(&g).into_iter().filter(|c| c.len() > 1).collect();
    assert_eq!(big, vec![vec![1, 2, 3]]);
    let code = "use crate::{a::b, c};\nfn f() { super::d::e(); }\n// crate::commented::out\n#[cfg(test)]\nmod tests {\n    use super::*;\n    fn g() { crate::in_test(); }\n}\nuse crate::after_tests;\n";
    assert_eq!(paths_after(&code_of(code), "crate"), vec!["a::b".to_string(), "c".to_string(), "after_tests".to_string()]);
    assert_eq!(paths_after(&code_of(code), "super"), vec!["d::e".to_string()]);
}

#[test]
fn top_level_modules_import_each_other_without_a_cycle() {
    let mods = modules(&src());
    let top = top_level(&imports(&mods));
    let cycles: Vec<Vec<String>> = components(&top).into_iter().filter(|c| c.len() > 1).collect();
    assert!(cycles.is_empty(), "import cycles between top-level modules of engine/src: {cycles:?}");
}

#[test]
fn no_import_cycle_among_files_is_larger_than_three_files() {
    let mods = modules(&src());
    let big: Vec<String> = components(&imports(&mods)).into_iter().filter(|c| c.len() > 3).map(|c| show(&c)).collect();
    assert!(big.is_empty(), "file import cycles of more than 3 files: {big:#?}");
}

#[test]
fn techniques_do_not_import_each_other() {
    let mods = modules(&src());
    let mut bad = Vec::new();
    for (m, ts) in imports(&mods) {
        let Some(own) = (m.len() >= 2 && m[0] == "techniques").then(|| m[1].clone()) else { continue };
        for t in ts {
            if t.len() >= 2 && t[0] == "techniques" && t[1] != own {
                bad.push(format!("{} imports {}", m.join("::"), t.join("::")));
            }
        }
    }
    assert!(bad.is_empty(), "technique modules import each other (share through the seam instead): {bad:#?}");
}

#[test]
fn only_the_context_and_the_memory_may_use_unsafe() {
    let mods = modules(&src());
    let allowed = |m: &ModPath| m.first().is_some_and(|f| f == "context" || f == "memory");
    let mut missing = Vec::new();
    for (m, file) in &mods {
        let text = std::fs::read_to_string(file).unwrap();
        // A top-level module's file carries the attribute for everything under it.
        if m.len() == 1 && !allowed(m) && !text.contains("#![deny(unsafe_code)]") {
            missing.push(m.join("::"));
        }
    }
    assert!(missing.is_empty(), "top-level modules without #![deny(unsafe_code)]: {missing:?}");
}

#[test]
fn no_technique_module_is_imported_outside_the_techniques_but_by_their_registry() {
    let mods = modules(&src());
    let mut bad = Vec::new();
    for (m, ts) in imports(&mods) {
        if m.first().is_some_and(|f| f == "techniques") {
            continue;
        }
        for t in ts.iter().filter(|t| t.len() >= 2 && t[0] == "techniques") {
            bad.push(format!("{} imports {}", m.join("::"), t.join("::")));
        }
    }
    assert!(bad.is_empty(), "non-technique modules import technique modules (go through techniques/mod.rs's registry or the seam): {bad:#?}");
}

/// The top-level keys of a scene file the core (`scene/`) still reads although a technique
/// owns them: each is to move into its technique's module (`scene::blocks`). The list only
/// shrinks; a block added to the core fails this test.
const NOT_YET_MOVED: &[&str] = &["cloth", "emitter", "light_card", "particles", "prt", "shadow", "sky", "snow", "terrain"];

#[test]
fn scene_holds_no_technique_s_block_but_those_not_yet_moved() {
    let core = ["scene", "mesh", "instance", "camera", "light", "shot", "materials"];
    let mut keys: Vec<&str> = whiteout_engine::scene::Scene::core_keys().to_vec();
    keys.retain(|k| !core.contains(k));
    keys.sort_unstable();
    assert_eq!(keys, NOT_YET_MOVED, "scene/ reads technique blocks beyond those not yet moved");
    let registered: Vec<&str> = whiteout_engine::techniques::blocks().iter().map(|b| b.key).collect();
    for k in &registered {
        assert!(!whiteout_engine::scene::Scene::core_keys().contains(k), "[{k}] is both a core key and a technique's block");
    }
    for k in ["morph", "height_fog", "ice", "hair", "histogram"] {
        assert!(registered.contains(&k), "[{k}] is not registered with its technique");
    }
}
