//! Plan cache keyed by `Graph::shape_hash`.
//!
//! Engine code rebuilds the graph every frame (closures capture per-frame data), but its
//! shape rarely changes, so compiling is skipped whenever the shape hash matches. A hit
//! costs one allocation-free walk of the declaration and a linear search of a few entries.
//! The cache belongs to one device: memory requirements are not part of the key.
#![deny(unsafe_code)]

use crate::error::GraphError;
use crate::graph::Graph;
use crate::plan::Plan;
use crate::requirements::MemoryRequirements;

/// Most distinct shapes kept (e.g. window resizes, effects toggled); the oldest goes first.
pub const PLAN_CACHE_CAPACITY: usize = 8;

#[derive(Debug, Default)]
pub struct PlanCache {
    entries: Vec<(u64, Plan)>,
    compiles: usize,
}

impl PlanCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// The cached plan for this graph's shape, compiling it on a miss.
    pub fn get_or_compile<F>(&mut self, graph: &Graph<F>, reqs: &dyn MemoryRequirements) -> Result<&Plan, GraphError> {
        let hash = graph.shape_hash();
        if let Some(i) = self.entries.iter().position(|(h, _)| *h == hash) {
            return Ok(&self.entries[i].1);
        }
        let plan = graph.compile(reqs)?;
        self.compiles += 1;
        if self.entries.len() == PLAN_CACHE_CAPACITY {
            self.entries.remove(0);
        }
        self.entries.push((hash, plan));
        Ok(&self.entries.last().expect("just pushed").1)
    }

    /// How many times a graph was actually compiled.
    pub fn compiles(&self) -> usize {
        self.compiles
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn clear(&mut self) {
        self.entries.clear();
    }
}
