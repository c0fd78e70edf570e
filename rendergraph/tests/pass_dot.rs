//! The pass-graph DOT, read back: every live pass once and in execution order, each edge's
//! resource really written by its source and read by its target, with the target's barrier,
//! every read drawn, and every edge pointing right (`support::checks::check_pass_dot`).

mod support;

use rendergraph::*;

fn check(name: &str, g: &Graph) {
    let plan = g.compile(&NullDevice).expect("compiles");
    let dot = g.to_dot_view(&plan, DotView::Passes);
    if let Err(e) = support::checks::check_pass_dot(&plan, &dot) {
        panic!("{name}: {e}\n{dot}");
    }
}

#[test]
fn the_test_frame_s_pass_graph_draws_the_plan() {
    check("frame", &support::frame());
}

#[test]
fn the_synthetic_deferred_frame_s_pass_graph_draws_the_plan() {
    check("deferred", &synthetic::deferred_frame(1920, 1080));
}

/// Culled branches every tenth pass, reads reaching four passes back.
#[test]
fn a_long_chain_s_pass_graph_draws_the_plan() {
    check("chain", &synthetic::chain(60));
}

#[test]
fn the_pass_graph_is_the_same_for_two_builds_of_one_graph() {
    let dot = || {
        let g = synthetic::deferred_frame(640, 360);
        let plan = g.compile(&NullDevice).expect("compiles");
        g.to_dot_view(&plan, DotView::Passes)
    };
    assert_eq!(dot(), dot());
}
