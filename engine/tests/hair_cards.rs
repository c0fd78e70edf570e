//! `hair_cards` on the GPU against its f64 twin (`hair::card_vertices_f64`), under validation:
//! cards rebuilt from skinned root vertices and an instance transform.
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::{Binding, Executor};
use rendergraph::{Access, BufferDesc, BufferImport, Graph, PassKind, Stage};
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::compile;
use whiteout_engine::techniques::particles::hair::{card_vertices_f64, Root, VERTEX_BYTES};

#[repr(C)]
#[derive(Clone, Copy)]
struct Push {
    model_rows: [[f32; 4]; 3],
    width: f32,
    droop: f32,
    count: u32,
}

#[test]
fn hair_cards_match_their_f64_twin() {
    let _ = env_logger::builder().is_test(true).try_init();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    // 64 skinned vertices (8 floats: position, normal, uv) with assorted normals.
    let verts: Vec<[f32; 8]> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.37;
            let n = glam::Vec3::new(a.cos(), 0.5 + (a * 1.3).sin().abs(), a.sin()).normalize();
            [0.1 * a.sin(), 1.5 + 0.01 * i as f32, 0.1 * a.cos(), n.x, n.y, n.z, 0.0, 0.0]
        })
        .collect();
    let roots: Vec<Root> = (0..40).map(|i| Root { vertex: (i * 7 % 64) as u32, angle: i as f32 * 0.9, length: 0.08 + 0.001 * i as f32 }).collect();
    let packed: Vec<[u32; 4]> = roots.iter().map(|r| [r.vertex, r.angle.to_bits(), r.length.to_bits(), 0]).collect();
    let model = glam::Mat4::from_scale_rotation_translation(glam::Vec3::splat(0.7), glam::Quat::from_rotation_y(0.8), glam::Vec3::new(0.2, 0.1, -0.3)).transpose();
    let rows = [model.x_axis.to_array(), model.y_axis.to_array(), model.z_axis.to_array()];
    let push = Push { model_rows: rows, width: 0.03, droop: 0.6, count: roots.len() as u32 };
    let slot = |b| SlotDesc { binding: b, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
    let pipeline = ctx.compute_pipeline("hair_cards_test", whiteout_spirv::get("hair/cards.comp").unwrap(), &[slot(0), slot(1), slot(2)], std::mem::size_of::<Push>() as u32).unwrap();
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let (vb, rb) = (Buffer::with_data(&ctx, "verts", storage, &verts).unwrap(), Buffer::with_data(&ctx, "roots", storage, &packed).unwrap());
    let size = roots.len() as u64 * 6 * VERTEX_BYTES;
    let mut g = Graph::new();
    let mut out = g.create_buffer("cards", BufferDesc { size, usage: vk::BufferUsageFlags::empty() });
    let mut host = g.import_buffer("readback", BufferDesc { size, usage: vk::BufferUsageFlags::empty() }, BufferImport { initial: None, final_access: Access::HostRead, read_only: false });
    let (v, r, o) = (vb.buffer, rb.buffer, out.id());
    let mut pass = g.add_pass("hair_cards", PassKind::Compute);
    pass.write_buffer(&mut out, Access::StorageWrite(Stage::Compute));
    pass.record(move |c| {
        c.bind_pipeline(&pipeline);
        c.push_bindings(&pipeline, &[Binding::ExternalStorage { binding: 0, buffer: v }, Binding::ExternalStorage { binding: 1, buffer: r }, Binding::StorageBuffer { binding: 2, buffer: o }]);
        c.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
        c.dispatch(1, 1, 1);
    });
    whiteout_engine::display::add_buffer_readback(&mut g, "readback_cards", &out, &mut host);
    g.export_buffer(&host);
    let plan = compile(&ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readback = Buffer::new(&ctx, "readback", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(host.id(), readback.buffer);
    let frame = ctx.frame_slot("hair-test").unwrap();
    ctx.begin_frame(&frame).unwrap();
    exec.record(&gpu, frame.cmd, &FrameParams::default()).unwrap();
    ctx.submit_frame(&frame, None, None).unwrap();
    ctx.wait_frame(&frame).unwrap();
    let f: Vec<f32> = readback.read_bytes().unwrap().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let rows64 = rows.map(|r| r.map(|x| x as f64));
    for (c, root) in roots.iter().enumerate() {
        let s = verts[root.vertex as usize].map(|x| x as f64);
        let want = card_vertices_f64(root, [s[0], s[1], s[2]], [s[3], s[4], s[5]], rows64, 0.03, 0.6);
        for (k, (p, t)) in want.iter().enumerate() {
            let o = (6 * c + k) * 8;
            for a in 0..3 {
                // fp32 transforms and normalisations of unit-scale values: a few ulps of ~2 m.
                assert!((f[o + a] as f64 - p[a]).abs() < 2e-6, "card {c} vertex {k}: {:?} vs {p:?}", &f[o..o + 3]);
            }
            assert_eq!(f[o + 3] as f64, *t);
        }
    }
    ctx.destroy_frame_slot(frame);
    exec.destroy(&gpu, &mut ctx.allocator());
    for b in [readback, vb, rb] {
        b.destroy(&ctx);
    }
    ctx.release_pipeline(&pipeline);
    let counts = ctx.validation_counts();
    assert_eq!((counts.errors, counts.warnings), (0, 0), "{:?}", ctx.validation_messages());
}
