//! The pass graph: what a person reads first.
//!
//! Passes are boxes labelled `#k name` (k: position in the plan), placed left to right by
//! stage: a pass's column is the length of its longest chain of ordering dependencies
//! (read-after-write, write-after-read, write-after-write), so every edge points right and
//! passes that could run side by side share a column, top to bottom in execution order.
//! An edge from pass A to pass B lists the resources B reads from A, each with the barrier
//! B's batch places on it (`OLD->NEW` for a layout change, `SRC->DST` access otherwise).
//! Contents the frame starts with are on the left (`rank=source`), what it leaves behind on
//! the right (`rank=sink`, with the final barrier). Culled passes are grey, their edges
//! dashed. Alias slots are not drawn here: the resource view and the timeline show memory.

use super::quote;
use crate::graph::{AccessDecl, Declarations};
use crate::plan::{BarrierBatch, Plan};
use crate::resource::{PassId, ResourceId};
use ash::vk;
use std::collections::BTreeMap;
use std::fmt::Write;

/// Where an edge starts: a pass, or a resource's contents at the start of the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    Pass(u32),
    Import(u32),
}

/// One edge being assembled: its ends and what it carries.
struct Edge {
    from: Source,
    to: String,
    items: Vec<Item>,
    culled: bool,
}

/// One resource on an edge (unnamed on an import's edge: its node names it) and the barrier
/// the target's batch places on it.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Item {
    name: Option<String>,
    barrier: Option<String>,
}

impl Edge {
    /// Resources sharing a barrier are listed one a line with the barrier once under them,
    /// indented; resources without a barrier come last. So a barrier line applies to the
    /// names above it, back to the previous barrier line.
    fn label(&self) -> String {
        let mut barriers: Vec<&str> = Vec::new();
        for b in self.items.iter().filter_map(|i| i.barrier.as_deref()) {
            if !barriers.contains(&b) {
                barriers.push(b);
            }
        }
        if self.items.iter().all(|i| i.name.is_none()) {
            return barriers.join("\n");
        }
        let mut lines: Vec<String> = Vec::new();
        let names = |barrier: Option<&str>, lines: &mut Vec<String>| {
            lines.extend(self.items.iter().filter(|i| i.barrier.as_deref() == barrier).filter_map(|i| i.name.clone()));
        };
        for b in barriers {
            names(Some(b), &mut lines);
            lines.push(format!("  {b}"));
        }
        names(None, &mut lines);
        lines.join("\n")
    }
}

/// The declaration's version history: `writer[r][v]` wrote version v of resource r.
struct History {
    writer: Vec<Vec<Option<u32>>>,
    readers: Vec<Vec<Vec<u32>>>,
}

fn read_write(a: &AccessDecl) -> (Option<u32>, Option<u32>) {
    if a.write {
        (a.reads_previous.then_some(a.version), Some(a.version.wrapping_add(1)))
    } else {
        (Some(a.version), None)
    }
}

fn history(graph: &Declarations) -> History {
    let n = graph.resources.len();
    let mut h = History { writer: vec![vec![None]; n], readers: vec![vec![Vec::new()]; n] };
    for (p, pass) in graph.passes.iter().enumerate() {
        for a in &pass.accesses {
            let (read, written) = read_write(a);
            let r = a.resource.0 as usize;
            let Some(readers) = h.readers.get_mut(r) else { continue };
            if let Some(v) = read {
                if readers.len() <= v as usize {
                    readers.resize(v as usize + 1, Vec::new());
                }
                readers[v as usize].push(p as u32);
            }
            if let Some(v) = written {
                let writers = &mut h.writer[r];
                if writers.len() <= v as usize {
                    writers.resize(v as usize + 1, None);
                }
                writers[v as usize] = Some(p as u32);
            }
        }
    }
    h
}

impl History {
    fn writer(&self, r: ResourceId, v: u32) -> Option<u32> {
        self.writer.get(r.0 as usize)?.get(v as usize).copied().flatten()
    }

    /// The live pass that wrote the resource's last version this frame.
    fn last_live_writer(&self, r: ResourceId, live: &[bool]) -> Option<u32> {
        self.writer[r.0 as usize].iter().rev().find_map(|w| w.filter(|&p| live[p as usize]))
    }
}

/// Column of every declared pass. Live passes follow all their ordering dependencies on live
/// passes; a culled pass follows the passes it reads from. Declaration order is a valid
/// order (a read names the current version), so one forward sweep suffices.
fn stages(graph: &Declarations, live: &[bool], h: &History) -> Vec<u32> {
    let mut stage = vec![0u32; graph.passes.len()];
    for (p, pass) in graph.passes.iter().enumerate() {
        let mut s = 0;
        let mut after = |q: u32| {
            let q = q as usize;
            if q != p && (live[q] || !live[p]) {
                s = s.max(stage[q] + 1);
            }
        };
        for a in &pass.accesses {
            let (read, written) = read_write(a);
            if let Some(w) = read.and_then(|v| h.writer(a.resource, v)) {
                after(w);
            }
            let previous = written.filter(|_| live[p]).map(|v| v - 1);
            if let Some(v) = previous {
                h.writer(a.resource, v).into_iter().for_each(&mut after);
                h.readers[a.resource.0 as usize].get(v as usize).into_iter().flatten().for_each(|&q| after(q));
            }
        }
        stage[p] = s;
    }
    stage
}

fn flags(access: vk::AccessFlags2) -> String {
    if access.is_empty() {
        return "NONE".to_owned();
    }
    format!("{access:?}").replace(" | ", "|")
}

/// A layout without the `_OPTIMAL` every optimal layout ends in (half of most labels).
fn layout(l: vk::ImageLayout) -> String {
    let text = format!("{l:?}");
    text.strip_suffix("_OPTIMAL").map_or_else(|| text.clone(), str::to_owned)
}

/// The barrier `batch` places on `r`, as an edge-label line.
fn barrier_text(batch: &BarrierBatch, r: ResourceId) -> Option<String> {
    if let Some(b) = batch.image(r) {
        return Some(if b.old_layout != b.new_layout {
            format!("{}->{}", layout(b.old_layout), layout(b.new_layout))
        } else {
            format!("{}->{}", flags(b.src_access), flags(b.dst_access))
        });
    }
    batch.buffer(r).map(|b| format!("{}->{}", flags(b.src_access), flags(b.dst_access)))
}

/// Adds `item` to the edge from → to, creating it on first use (edges keep first-use order).
fn add_item(edges: &mut Vec<Edge>, from: Source, to: &str, item: Item, culled: bool) {
    let index = match edges.iter().position(|e| e.from == from && e.to == to) {
        Some(i) => i,
        None => {
            edges.push(Edge { from, to: to.to_owned(), items: Vec::new(), culled });
            edges.len() - 1
        }
    };
    let items = &mut edges[index].items;
    if !items.contains(&item) {
        items.push(item);
    }
}

/// The item for `r` on an edge from `from`.
fn item(graph: &Declarations, from: Source, r: ResourceId, barrier: Option<String>) -> Item {
    // An import's node already names it: its edges carry only a barrier, if any, so that
    // the many reads of frame constants and textures stay thin unlabelled lines.
    let name = match from {
        Source::Pass(_) => Some(graph.resources[r.0 as usize].name.clone()),
        Source::Import(_) => None,
    };
    Item { name, barrier }
}

/// Incoming edges of pass `p`: one per source, a line per resource read.
fn pass_inputs(graph: &Declarations, plan: &Plan, h: &History, p: PassId, edges: &mut Vec<Edge>) {
    let batch = plan.pass(p).map(|planned| &planned.barriers);
    let culled = batch.is_none();
    let to = format!("p{}", p.0);
    for a in &graph.passes[p.0 as usize].accesses {
        let Some(v) = read_write(a).0 else { continue };
        let from = match h.writer(a.resource, v) {
            Some(w) => Source::Pass(w),
            None => Source::Import(a.resource.0),
        };
        let barrier = batch.and_then(|b| barrier_text(b, a.resource));
        add_item(edges, from, &to, item(graph, from, a.resource, barrier), culled);
    }
}

/// What leaves the frame: exports, and imports whose final barrier changes something.
fn sinks(graph: &Declarations, plan: &Plan) -> Vec<ResourceId> {
    let final_barrier =
        |r: ResourceId| plan.final_barriers.image(r).is_some() || plan.final_barriers.buffer(r).is_some();
    (0..graph.resources.len() as u32)
        .map(ResourceId)
        .filter(|&r| {
            let decl = &graph.resources[r.0 as usize];
            decl.import.is_some() && (decl.exported || final_barrier(r))
        })
        .collect()
}

/// An edge into each sink from whatever left the resource in the state its final barrier
/// starts from: the last live pass that wrote it, or its contents at the start of the frame.
fn sink_edges(graph: &Declarations, plan: &Plan, h: &History, live: &[bool], edges: &mut Vec<Edge>) {
    for r in sinks(graph, plan) {
        let from = h.last_live_writer(r, live).map_or(Source::Import(r.0), Source::Pass);
        let barrier = barrier_text(&plan.final_barriers, r).map(|b| format!("final {b}"));
        add_item(edges, from, &format!("out{}", r.0), item(graph, from, r, barrier), false);
    }
}

fn node(from: Source) -> String {
    match from {
        Source::Pass(p) => format!("p{p}"),
        Source::Import(r) => format!("in{r}"),
    }
}

fn pass_label(plan: &Plan, graph: &Declarations, p: PassId) -> String {
    let decl = &graph.passes[p.0 as usize];
    match plan.position(p) {
        Some(k) => {
            let n = plan.passes[k].barriers.len();
            let batch = match n {
                0 => String::new(),
                1 => ", 1 barrier".to_owned(),
                n => format!(", {n} barriers"),
            };
            format!("#{k} {}\n{:?}{batch}", decl.name, decl.kind)
        }
        None => format!("{}\n{:?}, culled", decl.name, decl.kind),
    }
}

/// Imports whose edges are the same (same readers, same barriers) share one node, listing
/// them all: five textures read by two passes draw two edges, not ten. Returns each node's
/// members, keyed by its first; edges of the others are dropped.
fn group_imports(edges: &mut Vec<Edge>) -> Vec<(u32, Vec<u32>)> {
    let mut signatures: BTreeMap<Vec<(&str, &[Item])>, Vec<u32>> = BTreeMap::new();
    let mut imports: Vec<u32> = edges.iter().filter_map(|e| e.from.import()).collect();
    imports.sort_unstable();
    imports.dedup();
    for &r in &imports {
        let signature = edges.iter().filter(|e| e.from == Source::Import(r)).map(|e| (e.to.as_str(), e.items.as_slice())).collect();
        signatures.entry(signature).or_default().push(r);
    }
    let mut groups: Vec<(u32, Vec<u32>)> = signatures.into_values().map(|members| (members[0], members)).collect();
    groups.sort_unstable();
    let dropped: Vec<u32> = groups.iter().flat_map(|(_, m)| m[1..].iter().copied()).collect();
    edges.retain(|e| e.from.import().is_none_or(|r| !dropped.contains(&r)));
    groups
}

impl Source {
    fn import(self) -> Option<u32> {
        match self {
            Source::Import(r) => Some(r),
            Source::Pass(_) => None,
        }
    }
}

fn write_imports(out: &mut String, graph: &Declarations, groups: &[(u32, Vec<u32>)]) {
    if groups.is_empty() {
        return;
    }
    out.push_str("\n  // contents the frame starts with\n  { rank=source;\n");
    for (first, members) in groups {
        let names: Vec<&str> = members.iter().map(|&r| graph.resources[r as usize].name.as_str()).collect();
        let _ = writeln!(out, "    in{first} [shape=box, style=\"filled,rounded\", fillcolor=\"#dde8f8\", label={}];", quote(&names.join("\n")));
    }
    out.push_str("  }\n");
}

fn write_passes(out: &mut String, graph: &Declarations, plan: &Plan, stage: &[u32]) {
    out.push_str("\n  // live passes in execution order, then culled passes\n");
    let all: Vec<PassId> = plan.passes.iter().map(|p| p.id).chain(plan.culled.iter().copied()).collect();
    for &p in &all {
        let grey = if plan.position(p).is_none() { ", style=filled, fillcolor=grey, color=\"#777777\"" } else { "" };
        let _ = writeln!(out, "  p{} [shape=box, label={}{}];", p.0, quote(&pass_label(plan, graph, p)), grey);
    }
    out.push_str("\n  // stages: one column each, left to right\n");
    let columns = stage.iter().max().map_or(0, |&m| m + 1);
    let mut heads = Vec::new();
    for column in 0..columns {
        let members: Vec<u32> = all.iter().map(|p| p.0).filter(|&p| stage[p as usize] == column).collect();
        let Some(&head) = members.first() else { continue };
        heads.push(head);
        let list: String = members.iter().map(|p| format!(" p{p};")).collect();
        let _ = writeln!(out, "  {{ rank=same;{list} }}");
    }
    // An invisible spine keeps the columns in order where no drawn edge does (an ordering
    // dependency without data, write-after-read, is not drawn).
    for pair in heads.windows(2) {
        let _ = writeln!(out, "  p{} -> p{} [style=invis];", pair[0], pair[1]);
    }
}

fn write_sinks(out: &mut String, graph: &Declarations, plan: &Plan) {
    let sinks = sinks(graph, plan);
    if sinks.is_empty() {
        return;
    }
    out.push_str("\n  // what the frame leaves behind, in its final state\n  { rank=sink;\n");
    for r in sinks {
        let decl = &graph.resources[r.0 as usize];
        let style = if decl.exported { ", peripheries=2" } else { "" };
        let _ = writeln!(out, "    out{} [shape=box, style=\"filled,rounded\", fillcolor=\"#ddf3dd\", label={}{}];", r.0, quote(&decl.name), style);
    }
    out.push_str("  }\n");
}

/// DOT text of the pass graph of `graph` compiled into `plan`.
pub fn to_pass_dot(graph: &Declarations, plan: &Plan) -> String {
    let h = history(graph);
    let live: Vec<bool> = (0..graph.passes.len() as u32).map(|p| plan.position(PassId(p)).is_some()).collect();
    let stage = stages(graph, &live, &h);
    let mut edges = Vec::new();
    for p in plan.passes.iter().map(|p| p.id).chain(plan.culled.iter().copied()) {
        pass_inputs(graph, plan, &h, p, &mut edges);
    }
    sink_edges(graph, plan, &h, &live, &mut edges);
    let imports = group_imports(&mut edges);

    let mut out = String::new();
    out.push_str("digraph passes {\n");
    out.push_str("  graph [rankdir=LR, fontname=\"Helvetica\", nodesep=0.2, ranksep=0.5];\n");
    out.push_str("  node [fontname=\"Helvetica\", fontsize=10];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=8, color=\"#444444\"];\n");
    write_imports(&mut out, graph, &imports);
    write_passes(&mut out, graph, plan, &stage);
    write_sinks(&mut out, graph, plan);
    out.push_str("\n  // data: the resources the target reads from the source, with its barrier\n");
    for e in &edges {
        let mut style = String::new();
        if e.culled {
            style.push_str(", style=dashed, color=grey, fontcolor=\"#777777\"");
        }
        if e.from.import().is_some() {
            style.push_str(", color=\"#8fa8cc\", weight=0");
        }
        let _ = writeln!(out, "  {} -> {} [label={}{}];", node(e.from), e.to, quote(&e.label()), style);
    }
    out.push_str("}\n");
    out
}
