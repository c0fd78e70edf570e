//! Ordering: a stable topological sort of the live passes.
//!
//! Edges are read-after-write (a reader follows the writer of its version), write-after-read
//! (the writer of version v+1 follows every reader of v) and write-after-write (it follows the
//! writer of v). Kahn's algorithm with a min-heap keyed by declaration index keeps ties in
//! declaration order, so a graph declared in a sensible order runs in that order.

use super::Validated;
use crate::error::GraphError;
use crate::graph::Declarations;
use crate::resource::PassId;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Live passes in execution order.
pub(crate) fn order(graph: &Declarations, v: &Validated, live: &[bool]) -> Result<Vec<PassId>, GraphError> {
    let n = graph.passes.len();
    let mut successors: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut indegree = vec![0u32; n];
    let mut preds = Vec::new();
    for p in (0..n).filter(|&p| live[p]) {
        predecessors(v, PassId(p as u32), &mut preds);
        preds.retain(|&q| q as usize != p && live[q as usize]);
        preds.sort_unstable();
        preds.dedup();
        for &q in &preds {
            successors[q as usize].push(p as u32);
        }
        indegree[p] = preds.len() as u32;
    }
    let mut ready: BinaryHeap<Reverse<u32>> =
        (0..n).filter(|&p| live[p] && indegree[p] == 0).map(|p| Reverse(p as u32)).collect();
    let mut out = Vec::with_capacity(n);
    while let Some(Reverse(p)) = ready.pop() {
        out.push(PassId(p));
        for &s in &successors[p as usize] {
            indegree[s as usize] -= 1;
            if indegree[s as usize] == 0 {
                ready.push(Reverse(s));
            }
        }
    }
    let live_count = live.iter().filter(|&&l| l).count();
    if out.len() != live_count {
        let passes = (0..n)
            .filter(|&p| live[p] && indegree[p] > 0)
            .map(|p| graph.passes[p].name.clone())
            .collect();
        return Err(GraphError::Cycle { passes });
    }
    Ok(out)
}

/// Every pass `p` must follow (may contain `p`, culled passes and duplicates).
pub(crate) fn predecessors(v: &Validated, p: PassId, out: &mut Vec<u32>) {
    out.clear();
    for u in &v.uses[p.0 as usize] {
        let history = &v.versions[u.resource.0 as usize];
        if let Some(w) = u.reads.and_then(|r| history[r as usize].writer) {
            out.push(w.0);
        }
        if let Some(produced) = u.writes {
            let previous = &history[produced as usize - 1];
            out.extend(previous.writer.map(|w| w.0));
            out.extend(previous.readers.iter().map(|r| r.0));
        }
    }
}
