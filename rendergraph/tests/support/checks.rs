//! Read the pass-graph DOT and the timeline SVG back, and hold what they draw against the plan.

use rendergraph::{Plan, ResourceId};
use std::collections::BTreeMap;

/// One DOT statement line, split into its ids and its `label`.
struct Statement {
    from: String,
    to: Option<String>,
    label: String,
    attrs: String,
}

/// The DOT string literal that starts right after `key="`, unescaped.
fn string_after(line: &str, key: &str) -> Option<String> {
    let start = line.find(key)? + key.len();
    let mut out = String::new();
    let mut chars = line[start..].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(out),
            '\\' => match chars.next()? {
                'n' => out.push('\n'),
                c => out.push(c),
            },
            c => out.push(c),
        }
    }
    None
}

fn statement(line: &str) -> Option<Statement> {
    let line = line.trim();
    let (head, attrs) = line.split_once(" [")?;
    let label = string_after(attrs, "label=\"").unwrap_or_default();
    let (from, to) = match head.split_once(" -> ") {
        Some((a, b)) => (a.to_owned(), Some(b.to_owned())),
        None => (head.to_owned(), None),
    };
    Some(Statement { from, to, label, attrs: attrs.to_owned() })
}

fn pass_index(node: &str) -> Option<u32> {
    node.strip_prefix('p')?.parse().ok()
}

fn resource_index(node: &str, prefix: &str) -> Option<u32> {
    node.strip_prefix(prefix)?.parse().ok()
}

/// The resources named by an edge label, each with its barrier: an indented line is the
/// barrier of every name above it back to the previous barrier line.
fn label_resources(label: &str) -> Vec<(String, Option<String>)> {
    let mut out: Vec<(String, Option<String>)> = Vec::new();
    let mut pending = 0;
    for line in label.split('\n').filter(|l| !l.is_empty()) {
        match line.strip_prefix("  ") {
            Some(barrier) => {
                let n = out.len();
                out[pending..n].iter_mut().for_each(|r| r.1 = Some(barrier.to_owned()));
                pending = n;
            }
            None => out.push((line.to_owned(), None)),
        }
    }
    out
}

fn ids_named(plan: &Plan, name: &str) -> Vec<ResourceId> {
    (0..plan.resources.len() as u32).map(ResourceId).filter(|r| plan.resources[r.0 as usize].name == name).collect()
}

/// The version of `r` a live pass writes or reads, from the plan.
fn written(plan: &Plan, pass: u32, r: ResourceId) -> Option<u32> {
    plan.passes.iter().find(|p| p.id.0 == pass)?.uses.iter().find(|u| u.resource == r)?.writes
}

fn read(plan: &Plan, pass: u32, r: ResourceId) -> Option<u32> {
    plan.passes.iter().find(|p| p.id.0 == pass)?.uses.iter().find(|u| u.resource == r)?.reads
}

fn culled(plan: &Plan, pass: u32) -> bool {
    plan.culled.iter().any(|p| p.0 == pass)
}

/// The pass nodes, in the order the DOT lists them, and each pass's column (from the
/// `rank=same` groups, left to right).
fn passes_and_columns(dot: &str, plan: &Plan) -> Result<(Vec<u32>, BTreeMap<u32, usize>), String> {
    let mut nodes = Vec::new();
    let mut columns = BTreeMap::new();
    for line in dot.lines() {
        if let Some(list) = line.trim().strip_prefix("{ rank=same;") {
            let column = columns.values().max().map_or(0, |&c| c + 1);
            for p in list.trim_end_matches('}').split(';').map(str::trim).filter(|s| !s.is_empty()) {
                let p = pass_index(p).ok_or(format!("rank group holds {p}"))?;
                if columns.insert(p, column).is_some() {
                    return Err(format!("p{p} is in two columns"));
                }
            }
            continue;
        }
        let Some(s) = statement(line).filter(|s| s.to.is_none()) else { continue };
        let Some(p) = pass_index(&s.from) else { continue };
        if let Some(k) = plan.passes.iter().position(|q| q.id.0 == p) {
            let want = format!("#{k} {}\n", plan.passes[k].name);
            if !s.label.starts_with(&want) {
                return Err(format!("p{p} is labelled {:?}, not {want:?}", s.label));
            }
        } else if !(culled(plan, p) && s.attrs.contains("fillcolor=grey")) {
            return Err(format!("p{p} is neither live nor a grey culled pass"));
        }
        nodes.push(p);
    }
    Ok((nodes, columns))
}

/// Every live pass once, in execution order, then the culled ones; each in one column; every
/// edge's resource written by its source and read by its target in the plan, with the
/// target's barrier; every read the plan has drawn; columns increasing along every edge.
pub fn check_pass_dot(plan: &Plan, dot: &str) -> Result<(), String> {
    let (nodes, columns) = passes_and_columns(dot, plan)?;
    let live: Vec<u32> = plan.passes.iter().map(|p| p.id.0).collect();
    let mut expected = live.clone();
    expected.extend(plan.culled.iter().map(|p| p.0));
    if nodes != expected {
        return Err(format!("pass nodes {nodes:?}, want live in execution order then culled: {expected:?}"));
    }
    if let Some(p) = nodes.iter().find(|p| !columns.contains_key(p)) {
        return Err(format!("p{p} has no column"));
    }
    let imports = import_nodes(dot);
    let mut drawn: Vec<(String, u32, ResourceId)> = Vec::new();
    for s in dot.lines().filter_map(statement).filter(|s| !s.attrs.contains("style=invis")) {
        let Some(to) = &s.to else { continue };
        for (name, barrier) in edge_resources(&imports, &s, to)? {
            let ids = ids_named(plan, &name);
            let r = ids.iter().copied().find(|&r| edge_holds(plan, &s.from, to, r).is_ok());
            let r = r.ok_or_else(|| format!("{} -> {to} carries {name:?}: {}", s.from, ids.first().map_or("no such resource".into(), |&r| edge_holds(plan, &s.from, to, r).unwrap_err())))?;
            check_barrier(plan, to, r, barrier.as_deref()).map_err(|e| format!("{} -> {to}, {name}: {e}", s.from))?;
            if let (Some(a), Some(b)) = (pass_index(&s.from), pass_index(to)) {
                if columns[&a] >= columns[&b] {
                    return Err(format!("p{a} -> p{b} does not point right (columns {} and {})", columns[&a], columns[&b]));
                }
            }
            drawn.push((s.from.clone(), pass_index(to).unwrap_or(u32::MAX), r));
        }
    }
    every_read_drawn(plan, &drawn)
}

/// The resources an edge stands for: its label's, or those its import node lists (an
/// import's edge carries only the barrier).
fn edge_resources(imports: &BTreeMap<String, Vec<String>>, s: &Statement, to: &str) -> Result<Vec<(String, Option<String>)>, String> {
    if let Some(names) = imports.get(&s.from) {
        let barrier = (!s.label.is_empty()).then(|| s.label.trim_start().to_owned());
        return Ok(names.iter().map(|n| (n.clone(), barrier.clone())).collect());
    }
    if s.from.starts_with("in") {
        return Err(format!("{} is not a declared import node", s.from));
    }
    let list = label_resources(&s.label);
    if list.is_empty() {
        return Err(format!("{} -> {to} names no resource", s.from));
    }
    Ok(list)
}

/// Import nodes (`inN`, in the `rank=source` group) and the resources each lists.
fn import_nodes(dot: &str) -> BTreeMap<String, Vec<String>> {
    dot.lines()
        .filter_map(statement)
        .filter(|s| s.to.is_none() && s.from.starts_with("in"))
        .map(|s| (s.from, s.label.split('\n').map(str::to_owned).collect()))
        .collect()
}

/// Whether the plan has `from` produce what `to` consumes of `r`.
fn edge_holds(plan: &Plan, from: &str, to: &str, r: ResourceId) -> Result<(), String> {
    let res = &plan.resources[r.0 as usize];
    if let Some(sink) = resource_index(to, "out") {
        if sink != r.0 || !res.imported {
            return Err(format!("{to} is not the import {}", res.name));
        }
        let last = plan.passes.iter().filter_map(|p| p.uses.iter().find(|u| u.resource == r)?.writes).max();
        return match (pass_index(from), last) {
            (Some(a), Some(v)) if written(plan, a, r) == Some(v) => Ok(()),
            (None, None) if from.starts_with("in") => Ok(()),
            _ => Err(format!("{from} does not write the last version")),
        };
    }
    let b = pass_index(to).ok_or(format!("{to} is no pass"))?;
    if from.starts_with("in") {
        let reads_initial = culled(plan, b) || read(plan, b, r) == Some(0);
        return if res.imported && reads_initial { Ok(()) } else { Err(format!("p{b} does not read the import's contents")) };
    }
    let a = pass_index(from).ok_or(format!("{from} is no pass"))?;
    if culled(plan, a) {
        return if culled(plan, b) { Ok(()) } else { Err(format!("live p{b} reads from culled p{a}")) };
    }
    match (written(plan, a, r), culled(plan, b)) {
        (Some(_), true) => Ok(()),
        (Some(v), false) if read(plan, b, r) == Some(v) => Ok(()),
        (Some(v), false) => Err(format!("p{a} writes v{v}, p{b} reads {:?}", read(plan, b, r))),
        (None, _) => Err(format!("p{a} does not write it")),
    }
}

/// The barrier line under a resource says what the target's batch does to it.
fn check_barrier(plan: &Plan, to: &str, r: ResourceId, line: Option<&str>) -> Result<(), String> {
    let batch = match (pass_index(to), resource_index(to, "out")) {
        (Some(b), _) => match plan.passes.iter().find(|p| p.id.0 == b) {
            Some(p) => &p.barriers,
            None => return if line.is_none() { Ok(()) } else { Err("a culled pass has no barriers".into()) },
        },
        _ => &plan.final_barriers,
    };
    match (batch.image(r), batch.buffer(r), line) {
        (None, None, None) => Ok(()),
        (Some(b), _, Some(l)) if b.old_layout != b.new_layout => {
            let new = format!("{:?}", b.new_layout);
            let new = new.strip_suffix("_OPTIMAL").unwrap_or(&new);
            if l.ends_with(&format!("->{new}")) { Ok(()) } else { Err(format!("{l:?} is not the transition to {new}")) }
        }
        (Some(_), _, Some(_)) | (_, Some(_), Some(_)) => Ok(()),
        (None, None, Some(l)) => Err(format!("labelled {l:?} but the batch has no barrier on it")),
        _ => Err("the batch has a barrier on it that the label does not show".into()),
    }
}

/// Every read of a live pass appears on an edge from the pass (or import) that produced it.
fn every_read_drawn(plan: &Plan, drawn: &[(String, u32, ResourceId)]) -> Result<(), String> {
    for pass in &plan.passes {
        for u in &pass.uses {
            let Some(v) = u.reads else { continue };
            let writer = plan.passes.iter().find(|p| p.uses.iter().any(|w| w.resource == u.resource && w.writes == Some(v)));
            let from = writer.map(|w| format!("p{}", w.id.0));
            let source_ok = |f: &String| from.as_ref().map_or(f.starts_with("in"), |w| f == w);
            if !drawn.iter().any(|(f, t, r)| source_ok(f) && *t == pass.id.0 && *r == u.resource) {
                let from = from.unwrap_or_else(|| "an import node".into());
                let name = &plan.resources[u.resource.0 as usize].name;
                return Err(format!("{from} -> p{} ({name}) is not drawn", pass.id.0));
            }
        }
    }
    Ok(())
}

fn number(node: roxmltree::Node, attr: &str) -> Result<f64, String> {
    node.attribute(attr).and_then(|v| v.parse().ok()).ok_or(format!("<{}> has no numeric {attr}", node.tag_name().name()))
}

fn class<'a>(node: roxmltree::Node<'a, '_>) -> Option<&'a str> {
    node.attribute("class")
}

/// The SVG is XML; each placed transient is one bar, in a slot, covering exactly the pass
/// columns from its first to its last use; the bars of a slot follow each other without
/// overlapping in time and share memory; one tick per barrier batch; each heap's bytes shown.
pub fn check_timeline(plan: &Plan, svg: &str) -> Result<(), String> {
    let doc = roxmltree::Document::parse(svg).map_err(|e| format!("not XML: {e}"))?;
    let centres: Vec<f64> =
        doc.descendants().filter(|n| class(*n) == Some("pass")).map(|n| number(n, "x")).collect::<Result<_, _>>()?;
    if centres.len() != plan.passes.len() {
        return Err(format!("{} pass labels for {} passes", centres.len(), plan.passes.len()));
    }
    let mut seen = vec![false; plan.resources.len()];
    for slot in doc.descendants().filter(|n| class(*n) == Some("slot")) {
        let mut bars = Vec::new();
        for bar in slot.descendants().filter(|n| class(*n) == Some("bar")) {
            let r: usize = bar.attribute("data-resource").and_then(|v| v.parse().ok()).ok_or("bar without data-resource")?;
            let (x, w) = (number(bar, "x")?, number(bar, "width")?);
            let covered: Vec<usize> = (0..centres.len()).filter(|&k| x <= centres[k] && centres[k] <= x + w).collect();
            let res = plan.resources.get(r).ok_or(format!("bar for unknown resource {r}"))?;
            let lifetime: Vec<usize> = match (res.first_use, res.last_use) {
                (Some(a), Some(b)) => (a..=b).collect(),
                _ => Vec::new(),
            };
            if covered != lifetime {
                return Err(format!("{}'s bar covers passes {covered:?}, its lifetime is {lifetime:?}", res.name));
            }
            if std::mem::replace(&mut seen[r], true) {
                return Err(format!("{} has two bars", res.name));
            }
            bars.push((x, x + w, r));
        }
        bars.sort_by(|a, b| a.0.total_cmp(&b.0));
        for pair in bars.windows(2) {
            if pair[0].1 > pair[1].0 {
                let name = |r: usize| plan.resources[r].name.clone();
                return Err(format!("{} and {} overlap in time in one slot", name(pair[0].2), name(pair[1].2)));
            }
        }
        let ranges: Vec<(u64, u64)> = bars.iter().filter_map(|b| plan.memory.placements[b.2]).map(|p| (p.offset, p.offset + p.size)).collect();
        let (lo, hi) = (ranges.iter().map(|r| r.0).max(), ranges.iter().map(|r| r.1).min());
        if lo >= hi {
            return Err(format!("a slot's resources share no byte: {ranges:?}"));
        }
    }
    for (r, placed) in plan.memory.placements.iter().enumerate() {
        if placed.is_some() != seen[r] {
            return Err(format!("{}: placed {}, drawn {}", plan.resources[r].name, placed.is_some(), seen[r]));
        }
    }
    let ticks = doc.descendants().filter(|n| class(*n) == Some("tick")).count();
    let batches = plan.passes.iter().map(|p| &p.barriers).chain([&plan.final_barriers]).filter(|b| !b.is_empty()).count();
    if ticks != batches {
        return Err(format!("{ticks} ticks for {batches} barrier batches"));
    }
    for (h, heap) in plan.memory.heaps.iter().enumerate() {
        let group = doc.descendants().find(|n| class(*n) == Some("heap") && n.attribute("data-heap") == Some(&h.to_string()));
        let text: String = group.map(|g| g.descendants().filter_map(|n| n.text()).collect()).unwrap_or_default();
        if !text.contains(&format!("{} bytes", heap.size)) {
            return Err(format!("heap {h}'s {} bytes are not written beside it", heap.size));
        }
    }
    Ok(())
}
