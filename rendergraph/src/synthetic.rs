//! Synthetic graphs for benches, tests and `whiteout graph` smoke runs. They declare passes
//! only (no recording closures) and compile with [`crate::NullDevice`].
#![deny(unsafe_code)]

use crate::access::{Access, Stage};
use crate::graph::{Graph, LoadOp, PassKind};
use crate::resource::{BufferDesc, BufferHandle, ImageDesc, ImageHandle, ImageImport};
use ash::vk;

const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;
const MSAA: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;

fn swapchain(g: &mut Graph, width: u32, height: u32) -> ImageHandle {
    let out = g.import_image(
        "swapchain",
        ImageDesc::new_2d(vk::Format::B8G8R8A8_UNORM, width, height),
        ImageImport { initial: None, final_access: Access::Present, read_only: false },
    );
    g.export_image(&out);
    out
}

/// One forward MSAA pass (transparents) that depth-tests against the scene's MSAA depth and
/// resolves into a single-sample HDR target, which it returns.
fn forward_msaa(g: &mut Graph, name: &str, width: u32, height: u32, depth: &ImageHandle, lit: &ImageHandle) -> ImageHandle {
    let mut msaa = g.create_image(&format!("{name}_msaa"), ImageDesc::new_2d(HDR, width, height).samples(MSAA));
    let mut resolved = g.create_image(&format!("{name}_resolved"), ImageDesc::new_2d(HDR, width, height));
    let mut p = g.add_pass(name, PassKind::Raster);
    p.color_attachment(&mut msaa, LoadOp::Clear([0.0; 4]));
    p.resolve_into(&msaa, &mut resolved);
    p.depth_read_only(depth);
    p.read_image(lit, Access::SampledRead(Stage::Fragment));
    resolved
}

/// The gbuffer pass: four float16 4× MSAA targets resolved, and an MSAA depth.
fn gbuffer(g: &mut Graph, width: u32, height: u32) -> (Vec<ImageHandle>, ImageHandle) {
    let names = ["albedo", "normal", "material", "emissive"];
    let mut msaa: Vec<ImageHandle> = names
        .iter()
        .map(|n| g.create_image(&format!("gbuffer_{n}_msaa"), ImageDesc::new_2d(HDR, width, height).samples(MSAA)))
        .collect();
    let mut resolved: Vec<ImageHandle> =
        names.iter().map(|n| g.create_image(&format!("gbuffer_{n}"), ImageDesc::new_2d(HDR, width, height))).collect();
    let mut depth = g.create_image("depth_msaa", ImageDesc::new_2d(DEPTH, width, height).samples(MSAA));
    {
        let mut p = g.add_pass("gbuffer", PassKind::Raster);
        for (m, r) in msaa.iter_mut().zip(resolved.iter_mut()) {
            p.color_attachment(m, LoadOp::Clear([0.0; 4]));
            p.resolve_into(m, r);
        }
        p.depth_attachment(&mut depth, LoadOp::ClearDepth(0.0));
    }
    (resolved, depth)
}

/// Bloom (down, up) from the composite, and the histogram (cleared, then accumulated).
fn bloom_and_histogram(g: &mut Graph, composite: &ImageHandle, width: u32, height: u32) -> (ImageHandle, BufferHandle) {
    let (hw, hh) = ((width / 2).max(1), (height / 2).max(1));
    let mut bloom_down = g.create_image("bloom_down", ImageDesc::new_2d(HDR, hw, hh));
    let mut bloom_up = g.create_image("bloom_up", ImageDesc::new_2d(HDR, hw, hh));
    {
        let mut p = g.add_pass("bloom_down", PassKind::Compute);
        p.read_image(composite, Access::SampledRead(Stage::Compute));
        p.write_image(&mut bloom_down, Access::StorageWrite(Stage::Compute));
    }
    {
        let mut p = g.add_pass("bloom_up", PassKind::Compute);
        p.read_image(&bloom_down, Access::SampledRead(Stage::Compute));
        p.write_image(&mut bloom_up, Access::StorageWrite(Stage::Compute));
    }

    let mut histogram = g.create_buffer("histogram", BufferDesc::new(4 * 257));
    g.add_pass("histogram_clear", PassKind::Compute)
        .write_buffer(&mut histogram, Access::StorageWrite(Stage::Compute));
    {
        let mut p = g.add_pass("histogram", PassKind::Compute);
        p.read_image(composite, Access::SampledRead(Stage::Compute));
        p.write_buffer(&mut histogram, Access::StorageReadWrite(Stage::Compute));
    }
    (bloom_up, histogram)
}

/// A deferred-style frame at `width`×`height` with float16 4× MSAA targets:
/// shadow (2048² D32) → gbuffer (4× RGBA16F MSAA + MSAA D32, resolved) → ssao → lighting →
/// three forward MSAA passes (ice, particles, cloth) that depth-test against the gbuffer
/// depth → composite → bloom → histogram (cleared, then accumulated into a buffer) → tonemap into the swapchain, plus a debug
/// view that nothing reads (culled).
pub fn deferred_frame(width: u32, height: u32) -> Graph {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g, width, height);

    let mut shadow = g.create_image("shadow_map", ImageDesc::new_2d(DEPTH, 2048, 2048));
    g.add_pass("shadow", PassKind::Raster).depth_attachment(&mut shadow, LoadOp::ClearDepth(1.0));

    let (resolved, depth) = gbuffer(&mut g, width, height);

    let mut ao = g.create_image("ao", ImageDesc::new_2d(vk::Format::R16_SFLOAT, width, height));
    {
        let mut p = g.add_pass("ssao", PassKind::Compute);
        p.read_image(&resolved[1], Access::SampledRead(Stage::Compute));
        p.write_image(&mut ao, Access::StorageWrite(Stage::Compute));
    }

    let mut hdr = g.create_image("hdr", ImageDesc::new_2d(HDR, width, height));
    {
        let mut p = g.add_pass("lighting", PassKind::Compute);
        for r in &resolved {
            p.read_image(r, Access::SampledRead(Stage::Compute));
        }
        p.read_image(&shadow, Access::SampledRead(Stage::Compute));
        p.read_image(&ao, Access::SampledRead(Stage::Compute));
        p.write_image(&mut hdr, Access::StorageWrite(Stage::Compute));
    }

    let layers: Vec<ImageHandle> = ["ice", "particles", "cloth"]
        .iter()
        .map(|n| forward_msaa(&mut g, n, width, height, &depth, &hdr))
        .collect();

    let mut composite = g.create_image("composite", ImageDesc::new_2d(HDR, width, height));
    {
        let mut p = g.add_pass("composite", PassKind::Compute);
        p.read_image(&hdr, Access::SampledRead(Stage::Compute));
        for l in &layers {
            p.read_image(l, Access::SampledRead(Stage::Compute));
        }
        p.write_image(&mut composite, Access::StorageWrite(Stage::Compute));
    }

    let (bloom_up, histogram) = bloom_and_histogram(&mut g, &composite, width, height);
    {
        let mut p = g.add_pass("tonemap", PassKind::Raster);
        p.read_image(&composite, Access::SampledRead(Stage::Fragment));
        p.read_image(&bloom_up, Access::SampledRead(Stage::Fragment));
        p.read_buffer(&histogram, Access::UniformRead(Stage::Fragment));
        p.color_attachment(&mut out, LoadOp::DontCare);
    }

    let mut debug = g.create_image("debug_view", ImageDesc::new_2d(vk::Format::R8G8B8A8_UNORM, width, height));
    {
        let mut p = g.add_pass("debug_view", PassKind::Compute);
        p.read_image(&resolved[1], Access::SampledRead(Stage::Compute));
        p.write_image(&mut debug, Access::StorageWrite(Stage::Compute));
    }
    g
}

/// A synthetic graph of `passes` passes with three transients declared per pass, for compile
/// benchmarks. Pass i writes an image, an auxiliary image and a buffer, and reads pass i−1's
/// image and buffer and pass i−4's auxiliary image (so lifetimes overlap and alias); every
/// tenth pass is a dead branch that gets culled. The last pass writes the swapchain.
pub fn chain(passes: usize) -> Graph {
    let mut g = Graph::new();
    let mut out = swapchain(&mut g, 256, 256);
    let mut images: Vec<ImageHandle> = Vec::with_capacity(passes);
    let mut aux: Vec<ImageHandle> = Vec::with_capacity(passes);
    let mut buffers = Vec::with_capacity(passes);
    for i in 0..passes.saturating_sub(1) {
        let mut img = g.create_image(&format!("img{i}"), ImageDesc::new_2d(HDR, 256, 256));
        let mut a = g.create_image(&format!("aux{i}"), ImageDesc::new_2d(vk::Format::R32_SFLOAT, 256, 256));
        let mut b = g.create_buffer(&format!("buf{i}"), BufferDesc::new(64 * 1024));
        let dead = i % 10 == 9;
        let name = if dead { format!("dead{i}") } else { format!("pass{i}") };
        {
            let mut p = g.add_pass(&name, PassKind::Compute);
            if !dead {
                if let Some(prev) = images.last() {
                    p.read_image(prev, Access::SampledRead(Stage::Compute));
                }
                if let Some(prev) = buffers.last() {
                    p.read_buffer(prev, Access::StorageRead(Stage::Compute));
                }
                if i >= 4 {
                    if let Some(old) = aux.get(aux.len().saturating_sub(4)) {
                        p.read_image(old, Access::SampledRead(Stage::Compute));
                    }
                }
            }
            p.write_image(&mut img, Access::StorageWrite(Stage::Compute));
            p.write_image(&mut a, Access::StorageWrite(Stage::Compute));
            p.write_buffer(&mut b, Access::StorageWrite(Stage::Compute));
        }
        if !dead {
            images.push(img);
            aux.push(a);
            buffers.push(b);
        }
    }
    let mut p = g.add_pass("present", PassKind::Raster);
    if let Some(last) = images.last() {
        p.read_image(last, Access::SampledRead(Stage::Fragment));
    }
    p.color_attachment(&mut out, LoadOp::DontCare);
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NullDevice;

    #[test]
    fn deferred_frame_aliases_to_within_targets_of_unaliased_and_peak_live() {
        let plan = deferred_frame(1920, 1080).compile(&NullDevice).expect("compiles");
        let t = plan.memory.transient_bytes;
        assert!(t.aliased as f64 <= 0.6 * t.unaliased as f64, "{t:?}");
        assert!(t.aliased as f64 <= 1.05 * t.peak_live as f64, "{t:?}");
        assert_eq!(plan.culled_names, ["debug_view"]);
    }

    #[test]
    fn chain_compiles_with_every_tenth_pass_culled() {
        let plan = chain(100).compile(&NullDevice).expect("compiles");
        assert_eq!(plan.culled.len(), 9);
        assert_eq!(plan.passes.len(), 91);
    }
}
