//! `hair_cards` on the GPU against its f64 twin (`hair::card_vertices_f64`), under validation:
//! cards rebuilt from skinned root vertices and an instance transform.
use ash::vk;
mod support;
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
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
    let (vb, rb) = (support::storage(&ctx, "verts", &verts), support::storage(&ctx, "roots", &packed));
    let size = roots.len() as u64 * 6 * VERTEX_BYTES;
    let f = support::floats(&support::run_compute(&ctx, pipeline, &[(0, vb.buffer), (1, rb.buffer)], 2, size, push, [1, 1, 1]));
    let rows64 = rows.map(|r| r.map(|x| x as f64));
    let mut worst = 0.0f64;
    for (c, root) in roots.iter().enumerate() {
        let s = verts[root.vertex as usize].map(|x| x as f64);
        let want = card_vertices_f64(root, [s[0], s[1], s[2]], [s[3], s[4], s[5]], rows64, 0.03, 0.6);
        for (k, (p, t)) in want.iter().enumerate() {
            let o = (6 * c + k) * 8;
            for a in 0..3 {
                // fp32 transforms and normalisations of unit-scale values: a few ulps of ~2 m.
                worst = worst.max((f[o + a] as f64 - p[a]).abs());
                assert!((f[o + a] as f64 - p[a]).abs() < 2e-6, "card {c} vertex {k}: {:?} vs {p:?}", &f[o..o + 3]);
            }
            assert_eq!(f[o + 3] as f64, *t);
        }
    }
    eprintln!("worst position error {worst:.2e} (tolerance 2e-6)");
    for b in [vb, rb] {
        b.destroy(&ctx);
    }
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}
