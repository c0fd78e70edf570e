//! `prt_transfer.comp` on the GPU against its f64 twin (`transfer::world_transfer_f64`), under
//! validation: skinned vertices blending two to four bones (two 90° apart among them, whose
//! linear blend is not a rotation), a scaled and rotated instance, every ringing window, and
//! static vertices. Tolerance 1e-5 on coefficients of magnitude ≤ 1, the bound for
//! fp32 SH rotation.
use ash::vk;
mod support;
use glam::{Mat4, Quat, Vec3, Vec4};
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::techniques::skinning::SkinVertex;
use whiteout_engine::sh::rotate::Mat3;
use whiteout_engine::sh::window::RingingWindow;
use whiteout_engine::techniques::prt::transfer::{window_push, world_transfer_f64, WORLD_FLOATS};

#[repr(C)]
#[derive(Clone, Copy)]
struct Push {
    instance_rows: [Vec4; 3],
    window: Vec4,
    count: u32,
    order: u32,
    skinned: u32,
}

use whiteout_engine::rng::XorShift64 as Rng;

fn joints() -> Vec<Mat4> {
    let r = |axis: Vec3, deg: f32| Quat::from_axis_angle(axis.normalize(), deg.to_radians());
    vec![
        Mat4::from_rotation_translation(r(Vec3::Y, 0.0), Vec3::new(0.1, 0.0, 0.0)),
        Mat4::from_rotation_translation(r(Vec3::Y, 90.0), Vec3::new(0.0, 0.2, 0.0)),
        Mat4::from_scale_rotation_translation(Vec3::splat(1.3), r(Vec3::new(1.0, 2.0, 0.5), 40.0), Vec3::ZERO),
        Mat4::from_rotation_translation(r(Vec3::new(-0.3, 0.2, 1.0), 170.0), Vec3::new(0.0, 0.0, 0.3)),
    ]
}

fn vertices(rng: &mut Rng, n: usize) -> Vec<SkinVertex> {
    (0..n)
        .map(|i| {
            let mut w = [rng.next_f32() + 0.01, rng.next_f32(), rng.next_f32(), rng.next_f32()];
            if i % 3 == 0 {
                // Exactly the two bones 90° apart, half and half.
                w = [0.5, 0.5, 0.0, 0.0];
            }
            let s: f32 = w.iter().sum();
            SkinVertex { position: [0.0, 0.0, 0.0, 1.0], normal: [0.0, 1.0, 0.0, 0.0], joints: [0, 1, 2, 3], weights: w.map(|x| x / s) }
        })
        .collect()
}

fn blend_f64(v: &SkinVertex, joints: &[Mat4]) -> Mat3 {
    let mut m = [[0.0f64; 3]; 3];
    for (k, &j) in v.joints.iter().enumerate() {
        let cols = glam::Mat3::from_mat4(joints[j as usize]).to_cols_array_2d();
        for c in 0..3 {
            for r in 0..3 {
                m[c][r] += v.weights[k] as f64 * cols[c][r] as f64;
            }
        }
    }
    m
}

/// Runs the pass over `verts` with baked data `baked` (order² + 4 floats per vertex).
fn run(ctx: &Context, verts: &[SkinVertex], joints: &[Mat4], baked: &[f32], push: Push) -> Vec<f32> {
    let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
    let words = whiteout_spirv::get("prt/prt_transfer.comp").unwrap();
    let pipeline = ctx.compute_pipeline("prt_transfer_test", words, &[slot(0), slot(1), slot(2), slot(3)], std::mem::size_of::<Push>() as u32).unwrap();
    let (src, jnt, bkd) = (support::storage(ctx, "src", verts), support::storage(ctx, "joints", joints), support::storage(ctx, "baked", baked));
    let size = (verts.len() * WORLD_FLOATS * 4) as u64;
    let inputs = [(0, src.buffer), (1, jnt.buffer), (2, bkd.buffer)];
    let floats = support::floats(&support::run_compute(ctx, pipeline, &inputs, 3, size, push, [push.count.div_ceil(64), 1, 1]));
    for buf in [src, jnt, bkd] {
        buf.destroy(ctx);
    }
    ctx.release_pipeline(&pipeline);
    floats
}

#[test]
fn prt_transfer_matches_its_f64_twin() {
    let _ = env_logger::builder().is_test(true).try_init();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let joints = joints();
    let instance = Quat::from_axis_angle(Vec3::new(0.3, 1.0, -0.2).normalize(), 1.1);
    let inst3 = glam::Mat3::from_quat(instance);
    let inst_f64: Mat3 = inst3.to_cols_array_2d().map(|c| c.map(|v| v as f64));
    let rows = [0, 1, 2].map(|i| inst3.row(i).extend(0.0));
    let mut worst = 0.0f64;
    for (order, window, skinned) in [(4, RingingWindow::None, true), (3, RingingWindow::Hann, true), (2, RingingWindow::Lanczos, true), (4, RingingWindow::Hann, false)] {
        let k = order * order;
        let n = 150;
        let verts = vertices(&mut rng, n);
        let baked: Vec<f32> = (0..n * (k + 4)).map(|_| rng.signed_f32()).collect();
        let wv = window_push(window, order);
        let push = Push { instance_rows: rows, window: wv, count: n as u32, order: order as u32, skinned: skinned as u32 };
        let gpu = run(&ctx, &verts, &joints, &baked, push);
        for (i, v) in verts.iter().enumerate() {
            let t = &baked[i * (k + 4)..i * (k + 4) + k];
            let vis: [f32; 4] = baked[i * (k + 4) + k..(i + 1) * (k + 4)].try_into().unwrap();
            let blend = skinned.then(|| blend_f64(v, &joints));
            let (wt, wvis) = world_transfer_f64(order, t, vis, blend, inst_f64, window);
            let g = &gpu[i * WORLD_FLOATS..(i + 1) * WORLD_FLOATS];
            for c in 0..16 {
                let want = if c < k { wt[c] } else { 0.0 };
                let e = (g[c] as f64 - want).abs();
                worst = worst.max(e);
                assert!(e < 1e-5, "order {order} {window:?} vertex {i} c{c}: gpu {} twin {want}", g[c]);
            }
            for c in 0..4 {
                let e = (g[16 + c] as f64 - wvis[c]).abs();
                assert!(e < 1e-5, "visibility {c}: gpu {} twin {}", g[16 + c], wvis[c]);
            }
        }
    }
    eprintln!("prt_transfer: worst |Δ| = {worst:e}");
    support::finish_clean(ctx);
}
