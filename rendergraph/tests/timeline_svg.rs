//! The timeline SVG, parsed back as XML: a bar per transient over exactly its lifetime, the
//! bars of one alias slot never overlapping in time, a tick per barrier batch, each heap's
//! bytes (`support::checks::check_timeline`); and the same bytes for two builds.

mod support;

use rendergraph::*;

fn check(name: &str, g: &Graph) {
    let plan = g.compile(&NullDevice).expect("compiles");
    let svg = plan.timeline_svg();
    if let Err(e) = support::checks::check_timeline(&plan, &svg) {
        panic!("{name}: {e}\n{svg}");
    }
}

#[test]
fn the_test_frame_s_timeline_draws_its_lifetimes_and_slots() {
    check("frame", &support::frame());
}

#[test]
fn the_synthetic_deferred_frame_s_timeline_draws_its_lifetimes_and_slots() {
    check("deferred", &synthetic::deferred_frame(1920, 1080));
}

#[test]
fn a_long_chain_s_timeline_draws_its_lifetimes_and_slots() {
    check("chain", &synthetic::chain(60));
}

/// Aliasing must be visible: some slot of the deferred frame holds more than one bar.
#[test]
fn aliased_resources_share_a_row() {
    let plan = synthetic::deferred_frame(1920, 1080).compile(&NullDevice).expect("compiles");
    let svg = plan.timeline_svg();
    let doc = roxmltree::Document::parse(&svg).expect("XML");
    let most = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("slot"))
        .map(|slot| slot.descendants().filter(|n| n.attribute("class") == Some("bar")).count())
        .max();
    assert!(most.is_some_and(|m| m >= 3), "no slot with three bars: {most:?}");
}

#[test]
fn the_timeline_is_the_same_for_two_builds_of_one_graph() {
    let svg = || synthetic::deferred_frame(640, 360).compile(&NullDevice).expect("compiles").timeline_svg();
    assert_eq!(svg(), svg());
}
