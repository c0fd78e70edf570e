//! The DOT of a representative frame, both views, is byte-for-byte stable and valid Graphviz.
//! Goldens follow the repository's contract (`support::check_golden`): only
//! `WHITEOUT_UPDATE_GOLDENS=1` writes them.

mod support;

use rendergraph::*;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn frame_dot(view: DotView) -> String {
    let g = support::frame();
    let plan = g.compile(&NullDevice).expect("frame compiles");
    g.to_dot_view(&plan, view)
}

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name)
}

#[test]
fn frame_pass_graph_matches_the_golden_file_byte_for_byte() {
    let dot = frame_dot(DotView::Passes);
    assert_eq!(dot, frame_dot(DotView::Passes), "two builds differ");
    // What the golden must show, checked before it is compared.
    assert!(dot.contains("label=\"debug_view\\nCompute, culled\", style=filled, fillcolor=grey"), "culled pass is grey");
    assert!(dot.contains("{ rank=sink;\n    out0 [shape=box"), "the swapchain is a sink on the right");
    assert!(dot.contains("COLOR_ATTACHMENT->SHADER_READ_ONLY"), "edges carry transitions");
    assert!(dot.contains("hdr \\\"lit\\\""), "quotes in names are escaped");
    support::check_golden(&golden_path("frame.dot"), &dot);
}

/// The resource-version view is what `whiteout graph` drew before the pass graph, unchanged.
#[test]
fn frame_resource_view_matches_the_golden_file_byte_for_byte() {
    let dot = frame_dot(DotView::Resources);
    assert_eq!(dot, frame_dot(DotView::Resources), "two builds differ");
    assert!(dot.contains("subgraph cluster_heap0_slot0"), "alias slots are clusters");
    assert!(dot.contains("hdr \\\"lit\\\"@v1"), "quotes in names are escaped");
    support::check_golden(&golden_path("frame.resources.dot"), &dot);
}

#[test]
fn frame_dot_is_accepted_by_graphviz() {
    for view in [DotView::Passes, DotView::Resources] {
        let child = Command::new("dot").arg("-Tsvg").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
        let mut child = match child {
            Ok(c) => c,
            Err(e) if std::env::var_os("CI").is_some() => panic!("graphviz `dot` is required in CI: {e}"),
            Err(e) => {
                eprintln!("skipping: graphviz `dot` not found ({e})");
                return;
            }
        };
        child.stdin.take().unwrap().write_all(frame_dot(view).as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{view:?}: dot failed: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
        assert!(out.stderr.is_empty(), "{view:?}: dot warned: {}", String::from_utf8_lossy(&out.stderr));
    }
}
