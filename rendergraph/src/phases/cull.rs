//! Culling: keep the passes an output depends on.
//!
//! A pass is live if it writes any version of an exported resource, or if a live pass reads a
//! version it wrote (Frostbite's flood fill, run backwards from the outputs like Granite's).
//! Only reads carry liveness: ordering edges (write-after-read, write-after-write) do not make
//! an earlier pass necessary.

use super::Validated;
use crate::graph::Declarations;
use crate::resource::PassId;

/// `live[pass]` for every declared pass.
pub(crate) fn cull(graph: &Declarations, v: &Validated) -> Vec<bool> {
    let mut live = vec![false; graph.passes.len()];
    let mut stack: Vec<PassId> = Vec::new();
    let mark = |p: PassId, live: &mut Vec<bool>, stack: &mut Vec<PassId>| {
        if !live[p.0 as usize] {
            live[p.0 as usize] = true;
            stack.push(p);
        }
    };
    for (r, decl) in graph.resources.iter().enumerate() {
        if decl.exported {
            for w in v.versions[r].iter().filter_map(|info| info.writer) {
                mark(w, &mut live, &mut stack);
            }
        }
    }
    while let Some(p) = stack.pop() {
        for u in &v.uses[p.0 as usize] {
            let Some(version) = u.reads else { continue };
            if let Some(w) = v.versions[u.resource.0 as usize][version as usize].writer {
                mark(w, &mut live, &mut stack);
            }
        }
    }
    live
}
