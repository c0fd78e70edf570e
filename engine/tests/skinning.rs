//! The `skinning` compute pass on simple_skin (Debian's assimp-testmodels) against the f64
//! linear-blend-skinning reference, at several animation times, under validation.
mod support;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport, PassKind};
use std::path::Path;
use whiteout_engine::assets::{load_gltf_with, skin_positions_f64, LoadOptions};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::skinning::SKINNED_STRIDE;

const GLTF: &str = "/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf";

fn scene() -> Scene {
    let text = format!(
        "[scene]\nname = \"skin\"\n[[mesh]]\nname = \"skin\"\ngltf = \"{GLTF}\"\n[[instance]]\nmesh = \"skin\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 1.0, 0.0]\n"
    );
    Scene::parse("skin.toml", &text, Path::new(".")).unwrap()
}

/// GPU skinned positions at time `t`.
fn gpu_positions(ctx: &Context, t: f64) -> Vec<[f32; 3]> {
    let mut objects = SceneObjects::new(ctx, &scene()).unwrap();
    assert_eq!(objects.geometry.skinned.len(), 1, "simple_skin has one skinned node");
    let n = objects.geometry.skinned[0].vertices.len() as u64;
    let mut g = FrameGraph::typed();
    let outs = objects.technique::<whiteout_engine::techniques::skinning::Skinning>().unwrap().add_pass(&mut g, &objects.geometry.skinned, 0);
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut rb = g.import_buffer("skinned_out", BufferDesc { size: n * SKINNED_STRIDE, usage: vk::BufferUsageFlags::empty() }, import);
    let (src, dst) = (outs[0].id(), rb.id());
    let mut copy = g.add_pass("copy_skinned", PassKind::Transfer);
    copy.read_buffer(&outs[0], Access::TransferSrc);
    copy.write_buffer(&mut rb, Access::TransferDst);
    copy.record(move |ctx| ctx.copy_buffer(src, dst));
    g.export_buffer(&rb);
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readback = Buffer::new(ctx, "skinned_out", n * SKINNED_STRIDE, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(dst, readback.buffer);
    let params = FrameParams { time: t, width: 16, height: 16, ..Default::default() };
    let slot = ctx.frame_slot("skinning-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    let state = objects.prepare_frame(&params).unwrap();
    exec.record(&gpu, slot.cmd, &state).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let f: Vec<f32> = readback.read_bytes().unwrap().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    readback.destroy(ctx);
    objects.destroy(ctx);
    f.chunks_exact(8).map(|v| [v[0], v[1], v[2]]).collect()
}

#[test]
fn gpu_skinning_matches_the_f64_reference() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let g = load_gltf_with(Path::new(GLTF), &LoadOptions { skip_images: true, ..Default::default() }).unwrap();
    let node = g.nodes.iter().find(|n| n.skin.is_some() && n.mesh.is_some()).unwrap();
    let (skin, mesh) = (node.skin.unwrap(), node.mesh.unwrap());
    let duration = g.animations[0].duration as f64;
    let mut moved = 0.0f64;
    for t in [0.0, 0.3 * duration, 0.77 * duration] {
        let pose = g.sample_animation(0, t as f32);
        let worlds = g.joint_world_matrices_f64(skin, &pose);
        let want: Vec<[f64; 3]> = g.meshes[mesh].primitives.iter().flat_map(|p| skin_positions_f64(p, &g.skins[skin], &worlds)).collect();
        let got = gpu_positions(&ctx, t);
        assert_eq!(got.len(), want.len());
        // The GPU blends four f32 joint matrices (each rounded from f64) and applies the result:
        // about 4 × 4 products and sums per coordinate, each within half an f32 ulp, relative to
        // the magnitudes involved (|M| ≤ ~2, |p| ≤ ~2 here): 64 ε × 4 bounds it.
        let tolerance = 64.0 * f64::from(f32::EPSILON) * 4.0;
        for (k, (a, b)) in got.iter().zip(&want).enumerate() {
            for c in 0..3 {
                assert!((a[c] as f64 - b[c]).abs() <= tolerance, "t={t} vertex {k}: GPU {a:?}, CPU {b:?}");
            }
        }
        let rest: Vec<[f32; 3]> = g.meshes[mesh].primitives.iter().flat_map(|p| p.positions.clone()).collect();
        moved = moved.max(got.iter().zip(&rest).map(|(a, r)| (0..3).map(|c| (a[c] - r[c]).abs() as f64).fold(0.0, f64::max)).fold(0.0, f64::max));
    }
    assert!(moved > 0.1, "the animation must move the vertices (max {moved})");
    support::finish_clean(ctx);
}
