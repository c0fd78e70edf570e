//! The shadow light's depth map on the GPU against its f64 CPU twin (`scenes::shadow::depth_f64`,
//! a ray cast through each sampled texel's centre), for a torus over a ground plane, under validation.
mod support;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport, PassKind};
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::mesh::{plane, torus, MeshData};
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::shadow::depth_f64;

const SIZE: u32 = 128;

const SCENE: &str = r#"
[scene]
name = "shadow-test"
[[mesh]]
name = "torus"
torus = { major = 0.8, minor = 0.3, rings = 48, sides = 24 }
[[mesh]]
name = "ground"
plane = { size = 6.0 }
[[instance]]
mesh = "torus"
rotation_deg = [70.0, 20.0, 0.0]
[[instance]]
mesh = "ground"
translation = [0.0, -0.7, 0.0]
[[camera]]
name = "c"
position = [0.0, 1.0, 3.0]
target = [0.0, 0.0, 0.0]
[shadow]
kind = "spot"
position = [1.2, 3.5, 1.8]
target = [0.0, -0.3, 0.0]
color = [1.0, 1.0, 1.0]
fov_deg = 55.0
size = 128
"#;

/// World-space triangles of every instance, in f64.
fn triangles(scene: &Scene) -> Vec<[DVec3; 3]> {
    let mut out = Vec::new();
    for inst in &scene.instances {
        let data: MeshData = match &scene.meshes[inst.mesh].source {
            whiteout_engine::scene::MeshSource::Torus(t) => torus(t.major, t.minor, t.rings, t.sides),
            whiteout_engine::scene::MeshSource::Plane(p) => plane(p.size),
            other => panic!("{other:?}"),
        };
        let m = inst.model(0.0).as_dmat4();
        let world: Vec<DVec3> = data.vertices.iter().map(|v| m.transform_point3(DVec3::from(v.position.map(f64::from)))).collect();
        out.extend(data.indices.chunks_exact(3).map(|t| [world[t[0] as usize], world[t[1] as usize], world[t[2] as usize]]));
    }
    out
}

#[test]
fn shadow_depth_matches_a_cpu_ray_cast_through_texel_centres() {
    let scene = Scene::parse("shadow-test.toml", SCENE, Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
    let mut g = FrameGraph::typed();
    let shadow = objects.technique::<whiteout_engine::techniques::shadow::ShadowPass>().unwrap();
    let mut binds = Vec::new();
    let frame_size = std::mem::size_of::<whiteout_engine::view::FrameUniforms>() as u64;
    let frame = whiteout_engine::seam::import_uniforms(&mut g, &mut binds, "frame_constants", objects.constants.buffer(0), frame_size);
    let map = shadow.add_pass(&mut g, &frame, objects.geometry.draws(), &[]);
    let bytes = (SIZE * SIZE * 4) as u64;
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut out = g.import_buffer("depth_out", BufferDesc { size: bytes, usage: vk::BufferUsageFlags::empty() }, import);
    let (m, o) = (map.id(), out.id());
    let mut copy = g.add_pass("copy_depth", PassKind::Transfer);
    copy.read_image(&map, Access::TransferSrc);
    copy.write_buffer(&mut out, Access::TransferDst);
    copy.record(move |ctx| ctx.copy_image_to_buffer(m, o));
    g.export_buffer(&out);
    let plan = compile(&ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readback = Buffer::new(&ctx, "depth_out", bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(o, readback.buffer);
    exec.bind_buffer(frame.id(), objects.constants.buffer(0));
    let params = FrameParams { time: 0.0, width: 64, height: 64, ..Default::default() };
    let slot = ctx.frame_slot("shadow-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    let state = objects.prepare_frame(&params).unwrap();
    exec.record(&gpu, slot.cmd, &state).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let got: Vec<f32> = readback.read_bytes().unwrap().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let c = ctx.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "{:#?}", ctx.validation_messages());

    let vp = scene.shadow.as_ref().unwrap().view_proj(0.0).as_dmat4();
    let tris = triangles(&scene);
    let (mut compared, mut edges, mut covered) = (0, 0, 0);
    for j in (2..SIZE - 2).step_by(3) {
        for i in (2..SIZE - 2).step_by(3) {
            let want = depth_f64(vp, &tris, SIZE, i, j);
            let around = [(1, 0), (-1, 0), (0, 1), (0, -1)].map(|(di, dj): (i32, i32)| depth_f64(vp, &tris, SIZE, (i as i32 + di) as u32, (j as i32 + dj) as u32));
            let slope = around.iter().map(|d| (d - want).abs()).fold(0.0, f64::max);
            let gpu_d = got[(j * SIZE + i) as usize] as f64;
            // Vertices snap to the rasterizer's sub-pixel grid (at least 1/256 texel) and are
            // transformed in f32: the depth at a texel centre may move by the depth slope per
            // texel over 256, plus f32 rounding of a depth near 1 (a few 2^-24).
            let tolerance = slope / 256.0 + 8.0 * f64::from(f32::EPSILON);
            // A silhouette within a texel of the sample: coverage there depends on rounding.
            if slope > 0.05 {
                edges += 1;
                continue;
            }
            compared += 1;
            covered += (want < 1.0) as usize;
            assert!((gpu_d - want).abs() <= tolerance, "texel ({i},{j}): GPU {gpu_d}, CPU {want}, tolerance {tolerance}");
        }
    }
    assert!(compared > 1000 && covered > 1000, "compared {compared}, covered {covered}, edges {edges}");
    assert!(edges < compared / 10, "too many silhouette texels skipped: {edges} of {compared}");
    readback.destroy(&ctx);
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    objects.destroy(&ctx);
    support::finish_clean(ctx);
}
