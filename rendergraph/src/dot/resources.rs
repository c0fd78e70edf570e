//! The resource-version view: every version of every resource, and its alias slot.
//!
//! Passes are boxes in declaration order (culled ones grey), resource versions are ellipses
//! (`name@vN`), writes are pass → version and reads version → pass edges, and an edge whose
//! pass transitions the image's layout is labelled `OLD->NEW`. Transient resources that share
//! memory in one heap are drawn inside `cluster_heapN_slotM`. Everything is emitted from
//! vectors in index order; no hash map is iterated and no pointer is printed.
//!
//! This was the only view until the pass graph; `ci/golden/<scene>.resources.dot` holds it
//! byte for byte, since tests compare plans through it (it shows every placement).

use super::quote;
use crate::graph::{AccessDecl, Declarations};
use crate::plan::Plan;
use crate::resource::{PassId, ResourceId};
use std::fmt::Write;

/// DOT text of the resource-version view of `graph` compiled into `plan`.
pub fn to_resource_dot(graph: &Declarations, plan: &Plan) -> String {
    let mut out = String::new();
    let versions = used_versions(graph);
    out.push_str("digraph rendergraph {\n");
    out.push_str("  graph [rankdir=LR, fontname=\"Helvetica\"];\n");
    out.push_str("  node [fontname=\"Helvetica\", fontsize=10];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=9];\n");
    write_passes(&mut out, graph, plan);
    write_versions(&mut out, graph, plan, &versions);
    write_edges(&mut out, graph, plan);
    write_frame_end(&mut out, graph, plan, &versions);
    out.push_str("}\n");
    out
}

fn version_node(r: ResourceId, v: u32) -> String {
    format!("r{}v{}", r.0, v)
}

/// (version read, version written) of one declared access.
fn read_write(a: &AccessDecl) -> (Option<u32>, Option<u32>) {
    if a.write {
        (a.reads_previous.then_some(a.version), Some(a.version.wrapping_add(1)))
    } else {
        (Some(a.version), None)
    }
}

/// Per resource: which versions appear in the graph (plus the final version of exports).
fn used_versions(graph: &Declarations) -> Vec<Vec<bool>> {
    fn mark(used: &mut [Vec<bool>], r: ResourceId, v: u32) {
        let list = &mut used[r.0 as usize];
        if list.len() <= v as usize {
            list.resize(v as usize + 1, false);
        }
        list[v as usize] = true;
    }
    let mut used: Vec<Vec<bool>> = vec![Vec::new(); graph.resources.len()];
    for pass in &graph.passes {
        for a in &pass.accesses {
            let (read, written) = read_write(a);
            read.into_iter().chain(written).for_each(|v| mark(&mut used, a.resource, v));
        }
    }
    for (r, decl) in graph.resources.iter().enumerate() {
        if decl.import.is_some() && decl.exported {
            let last = last_version(&used[r]);
            mark(&mut used, ResourceId(r as u32), last);
        }
    }
    used
}

fn last_version(used: &[bool]) -> u32 {
    used.iter().rposition(|&u| u).unwrap_or(0) as u32
}

fn write_passes(out: &mut String, graph: &Declarations, plan: &Plan) {
    out.push_str("\n  // passes, declaration order\n");
    for (i, pass) in graph.passes.iter().enumerate() {
        let id = PassId(i as u32);
        let culled = if plan.culled.contains(&id) { ", style=filled, fillcolor=grey" } else { "" };
        let _ = writeln!(out, "  p{} [shape=box, label={}{}];", i, quote(&pass.name), culled);
    }
}

/// Groups of transient resources that share memory: per heap, the connected runs of
/// overlapping [offset, offset + size) ranges with at least two members.
fn alias_slots(plan: &Plan) -> Vec<(usize, usize, Vec<ResourceId>)> {
    let mut slots = Vec::new();
    for heap in 0..plan.memory.heaps.len() {
        let mut placed: Vec<(u64, u64, ResourceId)> = plan
            .memory
            .placements
            .iter()
            .enumerate()
            .filter_map(|(r, p)| p.filter(|p| p.heap == heap).map(|p| (p.offset, p.offset + p.size, ResourceId(r as u32))))
            .collect();
        placed.sort_unstable();
        let mut index = 0;
        let mut current: Vec<ResourceId> = Vec::new();
        let mut end = 0u64;
        for (start, e, r) in placed {
            if !current.is_empty() && start >= end {
                if current.len() > 1 {
                    slots.push((heap, index, std::mem::take(&mut current)));
                    index += 1;
                }
                current.clear();
            }
            end = if current.is_empty() { e } else { end.max(e) };
            current.push(r);
        }
        if current.len() > 1 {
            slots.push((heap, index, current));
        }
    }
    slots
}

fn write_version_nodes(out: &mut String, indent: &str, graph: &Declarations, plan: &Plan, r: ResourceId, used: &[bool]) {
    let decl = &graph.resources[r.0 as usize];
    for (v, _) in used.iter().enumerate().filter(|(_, &u)| u) {
        let mut style = String::new();
        if decl.import.is_some() {
            style.push_str(", style=dashed");
        }
        if decl.exported {
            style.push_str(", peripheries=2");
        }
        let writer = graph.passes.iter().position(|p| {
            p.accesses.iter().any(|a| a.resource == r && a.write && a.version.wrapping_add(1) as usize == v)
        });
        let writer_culled = writer.is_some_and(|w| plan.culled.contains(&PassId(w as u32)));
        if writer_culled {
            style.push_str(", color=grey, fontcolor=grey");
        }
        let label = format!("{}@v{}", decl.name, v);
        let _ = writeln!(out, "{}{} [shape=ellipse, label={}{}];", indent, version_node(r, v as u32), quote(&label), style);
    }
}

fn write_versions(out: &mut String, graph: &Declarations, plan: &Plan, versions: &[Vec<bool>]) {
    out.push_str("\n  // resource versions; transients sharing memory are clustered by alias slot\n");
    let slots = alias_slots(plan);
    let mut clustered = vec![false; graph.resources.len()];
    for (heap, slot, members) in &slots {
        let kind = plan.memory.heaps[*heap].kind;
        let _ = writeln!(out, "  subgraph cluster_heap{}_slot{} {{", heap, slot);
        let _ = writeln!(out, "    label={};", quote(&format!("heap{} slot{} ({:?})", heap, slot, kind)));
        out.push_str("    style=rounded;\n");
        for &r in members {
            clustered[r.0 as usize] = true;
            write_version_nodes(out, "    ", graph, plan, r, &versions[r.0 as usize]);
        }
        out.push_str("  }\n");
    }
    for (r, used) in versions.iter().enumerate() {
        if !clustered[r] {
            write_version_nodes(out, "  ", graph, plan, ResourceId(r as u32), used);
        }
    }
}

/// `OLD->NEW` if the pass's barrier batch transitions this image's layout.
fn transition_label(plan: &Plan, pass: PassId, r: ResourceId) -> String {
    let barrier = plan.pass(pass).and_then(|p| p.barriers.image(r));
    match barrier {
        Some(b) if b.old_layout != b.new_layout => {
            format!(" [label={}]", quote(&format!("{:?}->{:?}", b.old_layout, b.new_layout)))
        }
        _ => String::new(),
    }
}

fn write_edges(out: &mut String, graph: &Declarations, plan: &Plan) {
    out.push_str("\n  // reads (version -> pass) and writes (pass -> version)\n");
    let mut seen: Vec<(bool, ResourceId, u32)> = Vec::new();
    for (i, pass) in graph.passes.iter().enumerate() {
        let id = PassId(i as u32);
        seen.clear();
        for a in &pass.accesses {
            let (read, written) = read_write(a);
            let edges = read.map(|v| (false, v)).into_iter().chain(written.map(|v| (true, v)));
            for (is_write, v) in edges {
                if seen.contains(&(is_write, a.resource, v)) {
                    continue;
                }
                seen.push((is_write, a.resource, v));
                let label = transition_label(plan, id, a.resource);
                let node = version_node(a.resource, v);
                if is_write {
                    let _ = writeln!(out, "  p{} -> {}{};", i, node, label);
                } else {
                    let _ = writeln!(out, "  {} -> p{}{};", node, i, label);
                }
            }
        }
    }
}

/// Imported resources leave the frame in their final state.
fn write_frame_end(out: &mut String, graph: &Declarations, plan: &Plan, versions: &[Vec<bool>]) {
    out.push_str("\n  // final states of imported resources\n");
    out.push_str("  frame_end [shape=doubleoctagon, label=\"end of frame\"];\n");
    for (r, decl) in graph.resources.iter().enumerate() {
        let id = ResourceId(r as u32);
        if decl.import.is_none() || !versions[r].iter().any(|&u| u) {
            continue;
        }
        let label = match plan.final_barriers.image(id) {
            Some(b) if b.old_layout != b.new_layout => {
                format!(" [label={}]", quote(&format!("{:?}->{:?}", b.old_layout, b.new_layout)))
            }
            _ => String::new(),
        };
        let _ = writeln!(out, "  {} -> frame_end{};", version_node(id, last_version(&versions[r])), label);
    }
}
