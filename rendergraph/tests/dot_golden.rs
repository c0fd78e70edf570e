//! The DOT of a representative frame is byte-for-byte stable and valid Graphviz.

use rendergraph::vk;
use rendergraph::*;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Deferred-ish frame: shadow depth, 4× MSAA RGBA16F gbuffer ×4 with resolves, lighting,
/// a compute histogram into a buffer, tonemap into an imported swapchain, and a debug view
/// nobody reads (culled).
fn frame() -> Graph {
    let (w, h) = (320, 180);
    let mut g = Graph::new();
    let mut swapchain = g.import_image(
        "swapchain",
        ImageDesc::new_2d(vk::Format::B8G8R8A8_UNORM, w, h),
        ImageImport { initial: None, final_access: Access::Present, read_only: false },
    );
    g.export_image(&swapchain);

    let mut shadow = g.create_image("shadow_map", ImageDesc::new_2d(vk::Format::D32_SFLOAT, 512, 512));
    g.add_pass("shadow", PassKind::Raster).depth_attachment(&mut shadow, LoadOp::ClearDepth(1.0));

    let names = ["albedo", "normal", "material", "emissive"];
    let msaa4 = vk::SampleCountFlags::TYPE_4;
    let mut msaa: Vec<ImageHandle> =
        names.iter().map(|n| g.create_image(&format!("gbuffer_{n}_msaa"), ImageDesc::new_2d(HDR, w, h).samples(msaa4))).collect();
    let mut resolved: Vec<ImageHandle> =
        names.iter().map(|n| g.create_image(&format!("gbuffer_{n}"), ImageDesc::new_2d(HDR, w, h))).collect();
    let mut depth = g.create_image("depth_msaa", ImageDesc::new_2d(vk::Format::D32_SFLOAT, w, h).samples(msaa4));
    {
        let mut p = g.add_pass("gbuffer", PassKind::Raster);
        for (m, r) in msaa.iter_mut().zip(resolved.iter_mut()) {
            p.color_attachment(m, LoadOp::Clear([0.0; 4]));
            p.resolve_into(m, r);
        }
        p.depth_attachment(&mut depth, LoadOp::ClearDepth(0.0));
    }

    let mut lit = g.create_image("hdr \"lit\"", ImageDesc::new_2d(HDR, w, h));
    {
        let mut p = g.add_pass("lighting", PassKind::Compute);
        for r in &resolved {
            p.read_image(r, Access::SampledRead(Stage::Compute));
        }
        p.read_image(&shadow, Access::SampledRead(Stage::Compute));
        p.write_image(&mut lit, Access::StorageWrite(Stage::Compute));
    }

    let mut histogram = g.create_buffer("histogram", BufferDesc::new(4 * 257));
    g.add_pass("histogram_clear", PassKind::Compute)
        .write_buffer(&mut histogram, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("histogram", PassKind::Compute);
        p.read_image(&lit, Access::SampledRead(Stage::Compute));
        p.write_buffer(&mut histogram, Access::StorageReadWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("tonemap", PassKind::Raster);
        p.read_image(&lit, Access::SampledRead(Stage::Fragment));
        p.read_buffer(&histogram, Access::UniformRead(Stage::Fragment));
        p.color_attachment(&mut swapchain, LoadOp::DontCare);
    }

    let mut debug = g.create_image("debug_normals", ImageDesc::new_2d(vk::Format::R8G8B8A8_UNORM, w, h));
    {
        let mut p = g.add_pass("debug_view", PassKind::Compute);
        p.read_image(&resolved[1], Access::SampledRead(Stage::Compute));
        p.write_image(&mut debug, Access::StorageWrite(Stage::Compute));
    }
    g
}

fn frame_dot() -> String {
    let g = frame();
    let plan = g.compile(&NullDevice).expect("frame compiles");
    g.to_dot(&plan)
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/frame.dot")
}

#[test]
fn frame_dot_matches_the_golden_file_byte_for_byte() {
    let dot = frame_dot();
    assert_eq!(dot, frame_dot(), "two runs differ");
    // What the golden must show, checked even when it is first written.
    assert!(dot.contains("label=\"debug_view\", style=filled, fillcolor=grey"), "culled pass is grey");
    assert!(dot.contains("subgraph cluster_heap0_slot0"), "alias slots are clusters");
    assert!(dot.contains("COLOR_ATTACHMENT_OPTIMAL->SHADER_READ_ONLY_OPTIMAL"), "edges carry transitions");
    assert!(dot.contains("hdr \\\"lit\\\"@v1"), "quotes in names are escaped");
    let path = golden_path();
    match std::fs::read_to_string(&path) {
        Ok(golden) => assert!(golden == dot, "DOT differs from {}; delete it to regenerate\n{dot}", path.display()),
        Err(_) => {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &dot).unwrap();
            panic!("golden file was missing; wrote {} — review it and rerun", path.display());
        }
    }
}

#[test]
fn frame_dot_is_accepted_by_graphviz() {
    let child = Command::new("dot").arg("-Tsvg").stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) if std::env::var_os("CI").is_some() => panic!("graphviz `dot` is required in CI: {e}"),
        Err(e) => {
            eprintln!("skipping: graphviz `dot` not found ({e})");
            return;
        }
    };
    child.stdin.take().unwrap().write_all(frame_dot().as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "dot failed: {}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
    assert!(out.stderr.is_empty(), "dot warned: {}", String::from_utf8_lossy(&out.stderr));
}
