//! Each compiler phase run on its own, on the saved results of the phases before it, so that
//! `benches/compile.rs` can time one phase at a time (the phases are crate-private; this is
//! their only door, and it is hidden from the docs).
#![deny(unsafe_code)]

use super::{alias, barriers, cull, lifetimes, order, rendering, validate, Validated};
use crate::error::GraphError;
use crate::graph::Declarations;
use crate::plan::{MemoryPlan, PlannedResource};
use crate::requirements::MemoryRequirements;
use crate::resource::PassId;

/// The phases in the order `compile` runs them.
pub const PHASES: [&str; 7] = ["validate", "cull", "order", "lifetimes", "rendering", "alias", "barriers"];

/// Every phase's result for one graph, computed once; [`Stages::run`] reruns one phase.
pub struct Stages<'g> {
    graph: &'g Declarations,
    reqs: &'g dyn MemoryRequirements,
    validated: Validated,
    live: Vec<bool>,
    order: Vec<PassId>,
    resources: Vec<PlannedResource>,
    memory: MemoryPlan,
}

impl<'g> Stages<'g> {
    pub fn new(graph: &'g Declarations, reqs: &'g dyn MemoryRequirements) -> Result<Self, GraphError> {
        let validated = validate::validate(graph)?;
        let live = cull::cull(graph, &validated);
        let order = order::order(graph, &validated, &live)?;
        let resources = lifetimes::lifetimes(graph, &validated, &order);
        let memory = alias::alias(graph, &resources, reqs);
        Ok(Stages { graph, reqs, validated, live, order, resources, memory })
    }

    /// Runs phase `PHASES[phase]` again and returns the length of what it produced (so the
    /// work cannot be optimized away).
    pub fn run(&self, phase: usize) -> usize {
        let g = self.graph;
        match PHASES[phase] {
            "validate" => validate::validate(g).map_or(0, |v| v.uses.len()),
            "cull" => cull::cull(g, &self.validated).len(),
            "order" => order::order(g, &self.validated, &self.live).map_or(0, |o| o.len()),
            "lifetimes" => lifetimes::lifetimes(g, &self.validated, &self.order).len(),
            "rendering" => rendering::rendering(g, &self.validated, &self.order, &self.live).len(),
            "alias" => alias::alias(g, &self.resources, self.reqs).placements.len(),
            _ => barriers::barriers(g, &self.validated, &self.order, &self.memory).per_pass.len(),
        }
    }
}
