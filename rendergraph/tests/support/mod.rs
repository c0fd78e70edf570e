//! Shared by the DOT, timeline and property tests: a representative frame, the golden-file
//! contract, and checkers that read the pass-graph DOT and the timeline SVG back and hold
//! them against the plan (never against the code that drew them).
#![allow(dead_code)]

pub mod checks;

use rendergraph::vk;
use rendergraph::*;
use std::path::{Path, PathBuf};

const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Deferred-ish frame: shadow depth, 4× MSAA RGBA16F gbuffer ×4 with resolves, lighting,
/// a compute histogram into a buffer, tonemap into an imported swapchain, and a debug view
/// nobody reads (culled).
pub fn frame() -> Graph {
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

/// Where a golden that is missing or differs is written for review: the cargo target
/// directory's `golden-report/` (what `ci/update-goldens.sh` and CI's logs point at).
pub fn report_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_TARGET_TMPDIR")).parent().expect("target/tmp has a parent").to_path_buf());
    target.join("golden-report")
}

/// The golden contract: `actual` must equal the file at `golden`. Only with
/// `WHITEOUT_UPDATE_GOLDENS=1` is the golden (re)written; otherwise a missing or different
/// golden puts `actual` under [`report_dir`] and fails, so a test never blesses its own output.
pub fn check_golden(golden: &Path, actual: &str) {
    let expected = std::fs::read_to_string(golden).ok();
    if expected.as_deref() == Some(actual) {
        return;
    }
    if std::env::var("WHITEOUT_UPDATE_GOLDENS").as_deref() == Ok("1") {
        std::fs::create_dir_all(golden.parent().expect("golden has a folder")).expect("create golden folder");
        std::fs::write(golden, actual).expect("write golden");
        eprintln!("WHITEOUT_UPDATE_GOLDENS=1: wrote {}", golden.display());
        return;
    }
    let dir = report_dir();
    std::fs::create_dir_all(&dir).expect("create golden-report");
    let report = dir.join(golden.file_name().expect("golden has a name"));
    std::fs::write(&report, actual).expect("write golden report");
    let what = if expected.is_some() { "differs from" } else { "is missing:" };
    panic!(
        "output {what} {}; the actual output is in {} (diff them; rerun with WHITEOUT_UPDATE_GOLDENS=1 to accept it)",
        golden.display(),
        report.display()
    );
}
