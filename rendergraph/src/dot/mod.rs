//! Graphviz DOT of a compiled graph, byte-for-byte deterministic: everything is emitted from
//! vectors in index order; no hash map is iterated and no pointer is printed.
//!
//! Two views: [`DotView::Passes`], the pass graph a person reads (passes left to right by
//! stage, edges carrying resources and barriers), and [`DotView::Resources`], every resource
//! version with its alias slot (what tests compare plans through).
#![deny(unsafe_code)]

mod passes;
mod resources;

use crate::graph::Declarations;
use crate::plan::Plan;

pub use passes::to_pass_dot;
pub use resources::to_resource_dot;

/// Which DOT to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DotView {
    /// Passes as nodes, resources on the edges (`whiteout graph`'s default).
    #[default]
    Passes,
    /// Resource versions as nodes, clustered by alias slot.
    Resources,
}

/// DOT text of `view` for `graph` compiled into `plan`.
pub fn to_dot_view(graph: &Declarations, plan: &Plan, view: DotView) -> String {
    match view {
        DotView::Passes => to_pass_dot(graph, plan),
        DotView::Resources => to_resource_dot(graph, plan),
    }
}

/// A DOT string literal.
fn quote(text: &str) -> String {
    let mut s = String::with_capacity(text.len() + 2);
    s.push('"');
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\r' => {}
            c => s.push(c),
        }
    }
    s.push('"');
    s
}
