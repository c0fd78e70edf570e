//! `wrinkle_weight` on both paths (geometry shader, compute) against its f64 twin, under
//! validation with synchronization validation: uniform scaling gives s² on every triangle,
//! degenerate and broken triangles give no NaN, and on the cloth scene's skinned garment the
//! two paths agree bit for bit.
mod support;

use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport};
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::frame_state::FrameGraph;
use whiteout_engine::memory::Buffer;
use whiteout_engine::mesh::Vertex;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::{Scene, WrinklePath};
use whiteout_engine::techniques::cloth::wrinkle::{self, accumulate_f64};
use whiteout_engine::techniques::cloth::WrinklePass;

use support::{gamma, U};

/// A context under the Khronos validation layers with synchronization validation.
fn context() -> Context {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.validation, "validation must be on");
    ctx
}

const PATHS: [WrinklePath; 2] = [WrinklePath::Gs, WrinklePath::Compute];

/// Runs `graph` (with its accumulation image `accum` for `n` vertices) and reads back
/// (Σ r, count) per vertex; `bind` binds the graph's imports first.
fn read_accum(ctx: &Context, mut g: FrameGraph, accum: &rendergraph::ImageHandle, n: usize, bind: impl FnOnce(&mut Executor<whiteout_engine::frame_state::FrameState>), prepare: impl FnOnce()) -> Vec<(f32, f32)> {
    let (w, h) = wrinkle::extent(n);
    let bytes = w as u64 * h as u64 * 16;
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut host = g.import_buffer("accum_readback", BufferDesc { size: bytes, usage: vk::BufferUsageFlags::empty() }, import);
    whiteout_engine::display::add_readback(&mut g, "readback_accum", accum, &mut host);
    g.export_buffer(&host);
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let rb = Buffer::new(ctx, "accum_readback", bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(host.id(), rb.buffer);
    bind(&mut exec);
    let slot = ctx.frame_slot("cloth-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    prepare();
    exec.record(&gpu, slot.cmd, &FrameParams { width: 1, height: 1, ..Default::default() }.into()).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let f = support::floats(&rb.read_bytes().unwrap());
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    rb.destroy(ctx);
    f.chunks_exact(4).take(n).map(|t| (t[0], t[1])).collect()
}

/// `wrinkle_weight` of `path` over a mesh with bind pose `bind`, deformed to `deformed`.
fn run(ctx: &Context, path: WrinklePath, bind: &[[f32; 3]], deformed: &[[f32; 3]], indices: &[u32]) -> Vec<(f32, f32)> {
    let pass = WrinklePass::new(ctx, path, bind, indices).unwrap();
    let vertices: Vec<Vertex> = deformed.iter().map(|&position| Vertex { position, normal: [0.0, 1.0, 0.0], uv1: [0.0; 2] }).collect();
    let buffer = Buffer::with_data(ctx, "deformed", vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER, &vertices).unwrap();
    let mut g = FrameGraph::typed();
    let read = if path == WrinklePath::Gs { Access::VertexBuffer } else { Access::StorageRead(rendergraph::Stage::Compute) };
    let import = BufferImport { initial: Some(read), final_access: read, read_only: true };
    let h = g.import_buffer("deformed", BufferDesc { size: buffer.size, usage: vk::BufferUsageFlags::empty() }, import);
    let accum = pass.add_pass(&mut g, &h);
    let out = read_accum(ctx, g, &accum, bind.len(), |e| e.bind_buffer(h.id(), buffer.buffer), || {});
    buffer.destroy(ctx);
    pass.destroy(ctx);
    out
}

/// A wavy 12 × 10 grid, then a triangle repeating a vertex and a collinear triangle over three
/// vertices of their own (used by nothing else).
fn grid() -> (Vec<[f32; 3]>, Vec<u32>) {
    let (nx, ny) = (12u32, 10u32);
    let mut p = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            let (fx, fy) = (x as f32 * 0.1, y as f32 * 0.13);
            p.push([fx, fy, 0.05 * (fx * 7.0).sin() * (fy * 5.0).cos()]);
        }
    }
    let mut idx = Vec::new();
    for y in 0..ny - 1 {
        for x in 0..nx - 1 {
            let a = y * nx + x;
            idx.extend_from_slice(&[a, a + 1, a + nx + 1, a, a + nx + 1, a + nx]);
        }
    }
    idx.extend_from_slice(&[0, 0, 1]);
    let base = p.len() as u32;
    p.extend_from_slice(&[[2.0, 0.0, 0.0], [2.5, 0.0, 0.0], [3.0, 0.0, 0.0]]);
    idx.extend_from_slice(&[base, base + 1, base + 2]);
    (p, idx)
}

/// Per vertex, the bound on |GPU mean − twin mean| for the same f32 deformed inputs: each
/// triangle's f32 area errs by at most 8U·|e1||e2| (edge differences, the cross product's
/// products and difference, the 3-term sum of squares and the square root; Vulkan's sqrt is
/// within 3 ULP) i.e. 16U·q·A with q = |e1||e2| / (2A) the triangle's 1/sin θ, and the ratio
/// picks up 2U more (1/A_bind rounded to f32, one multiply); summing k ratios adds γ_k·Σ r.
fn bounds(bind: &[[f32; 3]], deformed: &[[f32; 3]], indices: &[u32], twin: &[(f64, u32)]) -> Vec<f64> {
    let eps = wrinkle::degenerate_area(bind);
    let mut per = vec![0.0f64; bind.len()];
    let d = |a: [f32; 3], b: [f32; 3]| [b[0] as f64 - a[0] as f64, b[1] as f64 - a[1] as f64, b[2] as f64 - a[2] as f64];
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let area2 = |e1: [f64; 3], e2: [f64; 3]| len([e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]);
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let ab = 0.5 * area2(d(bind[a], bind[b]), d(bind[a], bind[c]));
        if !(ab >= eps && ab > 0.0) {
            continue;
        }
        let (e1, e2) = (d(deformed[a], deformed[b]), d(deformed[a], deformed[c]));
        let r = 0.5 * area2(e1, e2) / ab;
        if !r.is_finite() {
            continue;
        }
        let err = 8.0 * U * len(e1) * len(e2) / ab + 2.0 * U * r;
        let mut seen: Vec<usize> = Vec::new();
        for v in [a, b, c] {
            if !seen.contains(&v) {
                per[v] += err;
                seen.push(v);
            }
        }
    }
    per.iter().zip(twin).map(|(e, &(sum, k))| if k == 0 { 0.0 } else { (e + gamma(k as f64) * sum) / k as f64 }).collect()
}

/// Checks GPU (Σ r, count) against the twin: counts exact, means within the bound.
fn check(gpu: &[(f32, f32)], twin: &[(f64, u32)], bound: &[f64], what: &str) {
    for (v, ((s, k), (ts, tk))) in gpu.iter().zip(twin).enumerate() {
        assert!(s.is_finite() && k.is_finite(), "{what}: vertex {v} accumulated ({s}, {k})");
        assert_eq!(*k as u32, *tk, "{what}: vertex {v} counts {k} triangles, the twin {tk}");
        if *tk > 0 {
            let (mean, want) = (*s as f64 / *k as f64, ts / *tk as f64);
            assert!((mean - want).abs() <= bound[v], "{what}: vertex {v} mean ratio {mean} vs twin {want}: error {:e} over {:e}", (mean - want).abs(), bound[v]);
        }
    }
}

#[test]
fn uniform_scaling_by_s_gives_s_squared_on_every_triangle() {
    let ctx = context();
    let (bind, idx) = grid();
    for path in PATHS {
        for s in [0.5f32, 1.0, 1.7] {
            let deformed: Vec<[f32; 3]> = bind.iter().map(|p| p.map(|c| c * s)).collect();
            let gpu = run(&ctx, path, &bind, &deformed, &idx);
            let twin = accumulate_f64(&bind, &deformed, &idx);
            check(&gpu, &twin, &bounds(&bind, &deformed, &idx, &twin), &format!("{path:?} s = {s}"));
            // Every non-degenerate triangle's ratio is s²: the per-vertex mean is too, up to
            // the f32 rounding of the scaled inputs (each coordinate within U, so each edge
            // within 2U·|e| and the area within 8U·q·A per triangle, q ≤ 3 on this grid).
            let s2 = (s as f64) * (s as f64);
            let counted = twin.iter().filter(|t| t.1 > 0).count();
            assert_eq!(counted, bind.len() - 3, "every grid vertex but the collinear triangle's own three");
            for (v, &(sum, k)) in twin.iter().enumerate().filter(|(_, t)| t.1 > 0) {
                let mean = sum / k as f64;
                assert!((mean - s2).abs() <= 24.0 * U * s2, "{path:?} s = {s}: vertex {v} mean ratio {mean}, expected {s2}");
                let gpu_mean = gpu[v].0 as f64 / gpu[v].1 as f64;
                assert!((gpu_mean - s2).abs() <= 24.0 * U * s2 + bounds(&bind, &deformed, &idx, &twin)[v], "{path:?} s = {s}: vertex {v} GPU mean ratio {gpu_mean}");
            }
        }
    }
    support::finish_clean(ctx);
}

#[test]
fn degenerate_and_broken_triangles_give_no_nan() {
    let ctx = context();
    let (bind, idx) = grid();
    let n = bind.len();
    let mut deformed: Vec<[f32; 3]> = bind.iter().map(|p| [p[0] * 0.8, p[1] * 1.1, p[2]]).collect();
    // A vertex gone to NaN (a broken skin) and one collapsing a triangle to zero area.
    deformed[30] = [f32::NAN, 0.0, 0.0];
    deformed[50] = deformed[51];
    for path in PATHS {
        let gpu = run(&ctx, path, &bind, &deformed, &idx);
        let twin = accumulate_f64(&bind, &deformed, &idx);
        for v in [n - 3, n - 2, n - 1] {
            assert_eq!(gpu[v], (0.0, 0.0), "{path:?}: vertex {v} lies only on a degenerate bind triangle");
        }
        assert_eq!(gpu[30].1, 0.0, "{path:?}: the NaN vertex's triangles are all skipped");
        assert!(gpu[31].1 > 0.0 && (gpu[31].1 as u32) < 6, "{path:?}: its neighbour keeps only its other triangles");
        check(&gpu, &twin, &bounds(&bind, &deformed, &idx, &twin), &format!("{path:?}"));
        for (v, &(s, k)) in gpu.iter().enumerate() {
            let w = wrinkle::weight(s as f64, k as u32, 3.0);
            assert!(w.is_finite() && (0.0..=1.0).contains(&w), "{path:?}: vertex {v} weight {w}");
        }
    }
    support::finish_clean(ctx);
}

/// The cloth scene's garment skinned at `t`, then `wrinkle_weight` on `path`: (Σ r, count) per
/// garment vertex and the skinned positions it read.
fn garment_frame(ctx: &Context, path: WrinklePath, t: f64) -> (Vec<(f32, f32)>, Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    let mut scene = Scene::load(&dir.join("cloth.toml")).unwrap();
    scene.cloth.as_mut().unwrap().path = path;
    let mut objects = SceneObjects::new(ctx, &scene).unwrap();
    let cloth = whiteout_engine::techniques::cloth::build(ctx, &objects.shared_without_sky()).unwrap().expect("the scene has [cloth]");
    assert_eq!(cloth.path(), path);
    let k = cloth.garment();
    let garment = &objects.geometry.skinned[k];
    let bind: Vec<[f32; 3]> = garment.vertices.iter().map(|v| [v.position[0], v.position[1], v.position[2]]).collect();
    let indices = garment.indices.clone();
    let mut g = FrameGraph::typed();
    let skinning = whiteout_engine::techniques::skinning::build(ctx, &objects.shared_without_sky()).unwrap().expect("the garment is skinned");
    let skinned = skinning.add_pass(&mut g, &objects.geometry.skinned, 0);
    let accum = cloth.wrinkle_pass().add_pass(&mut g, &skinned[k]);
    let size = bind.len() as u64 * 32;
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut host = g.import_buffer("garment_readback", BufferDesc { size, usage: vk::BufferUsageFlags::empty() }, import);
    whiteout_engine::display::add_buffer_readback(&mut g, "readback_garment", &skinned[k], &mut host);
    g.export_buffer(&host);
    let rb = Buffer::new(ctx, "garment_readback", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    let params = FrameParams { time: t, width: 16, height: 16, ..Default::default() };
    let n = bind.len();
    let acc = read_accum(ctx, g, &accum, n, |e| e.bind_buffer(host.id(), rb.buffer), || {
        objects.prepare_frame(&params).unwrap();
    });
    let deformed = support::floats(&rb.read_bytes().unwrap()).chunks_exact(8).map(|v| [v[0], v[1], v[2]]).collect();
    rb.destroy(ctx);
    cloth.destroy(ctx);
    skinning.destroy(ctx);
    objects.destroy(ctx);
    (acc, bind, deformed, indices)
}

#[test]
fn the_two_paths_agree_bit_for_bit_on_the_skinned_garment() {
    let ctx = context();
    for t in [0.6, 1.4] {
        let (gs, bind, deformed, idx) = garment_frame(&ctx, WrinklePath::Gs, t);
        let (cs, _, deformed_cs, _) = garment_frame(&ctx, WrinklePath::Compute, t);
        assert_eq!(deformed, deformed_cs, "the same skinning on both");
        let differing = gs.iter().zip(&cs).filter(|(a, b)| a.0.to_bits() != b.0.to_bits() || a.1.to_bits() != b.1.to_bits()).count();
        assert_eq!(differing, 0, "t = {t}: {differing} of {} vertices differ between the geometry-shader and compute paths", gs.len());
        let twin = accumulate_f64(&bind, &deformed, &idx);
        check(&gs, &twin, &bounds(&bind, &deformed, &idx, &twin), &format!("garment t = {t}"));
        // The pose compresses the cloth somewhere (the wrinkle map shows) and stretches it
        // elsewhere.
        let means: Vec<f64> = twin.iter().filter(|t| t.1 > 0).map(|t| t.0 / t.1 as f64).collect();
        let (lo, hi) = means.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &m| (lo.min(m), hi.max(m)));
        assert!(lo < 0.9 && hi > 1.05, "t = {t}: mean area ratios span only [{lo}, {hi}]");
        println!("t = {t}: {} garment vertices, mean ratio in [{lo:.3}, {hi:.3}]", gs.len());
    }
    support::finish_clean(ctx);
}
