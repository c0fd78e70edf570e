//! `prt_transfer.comp` on the GPU against its f64 twin (`transfer::world_transfer_f64`), under
//! validation: skinned vertices blending two to four bones (two 90° apart among them, whose
//! linear blend is not a rotation), a scaled and rotated instance, every ringing window, and
//! static vertices. Each output is held to a tolerance derived for it from the shader's f32
//! arithmetic (`transfer_bounds`).
use ash::vk;
mod support;
use glam::{Mat4, Quat, Vec3, Vec4};
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::techniques::skinning::SkinVertex;
use whiteout_engine::sh::rotate::{det, orthonormalize, Mat3, DEGENERATE_DET};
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

#[path = "support/running_error.rs"]
mod running_error;
use running_error::*;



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
            SkinVertex { position: [0.0, 0.0, 0.0, 1.0], normal: [0.0, 1.0, 0.0, 0.0], joints: [0, 1, 2, 3], weights: w.map(|x| x / s), uv: [0.0; 4] }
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

/// The rotation the shader builds for a skinned vertex, r = instance·orthonormalize(M) with
/// M = Σ wᵢ·boneᵢ, as the twin has it, and the sources of the error of the shader's f32 r̂:
/// - the blend: M̂ is four f32 products summed, each entry within γ₄·Σ|wᵢ||boneᵢ| (Higham
///   (3.4)), which moves the polar factor along its derivative at M;
/// - the polar iteration's own rounding (`polar_sources`);
/// both carried through the instance (r = instance·Q), and
/// - instance·skin: each entry's 3-term sum of products, γ₃·(|instance|·|skin|).
fn skinned_rotation(v: &SkinVertex, joints: &[Mat4], blend: &Mat3, instance: &Mat3) -> (Mat3, Vec<Source>) {
    let mut dm = [[0.0f64; 3]; 3];
    for (k, &j) in v.joints.iter().enumerate() {
        let cols = glam::Mat3::from_mat4(joints[j as usize]).to_cols_array_2d();
        for c in 0..3 {
            for r in 0..3 {
                dm[c][r] += gamma(4) * (v.weights[k] as f64 * cols[c][r] as f64).abs();
            }
        }
    }
    assert!(takes_polar(blend), "a degenerate blend: {blend:?}");
    let ratio = det(blend) / (frobenius2(blend) / 3.0).sqrt().powi(3);
    assert!(ratio > 2.0 * DEGENERATE_DET, "det ratio {ratio:e} near the guard: the f32 branch may differ");
    let skin = orthonormalize(*blend);
    let mut sources: Vec<Source> = (0..9).map(|k| Source { dir: polar_derivative(&skin, blend, &unit(k / 3, k % 3)), bound: dm[k / 3][k % 3] }).collect();
    sources.extend(polar_sources(blend));
    for s in &mut sources {
        s.dir = mat_mul(instance, &s.dir);
    }
    let abs = |m: &Mat3| m.map(|c| c.map(f64::abs));
    let product = mat_mul(&abs(instance), &abs(&skin));
    sources.extend((0..9).map(|k| Source { dir: unit(k / 3, k % 3), bound: gamma(3) * product[k / 3][k % 3] }));
    (mat_mul(instance, &skin), sources)
}

/// Per output of one vertex (16 transfer, 4 visibility): the derived bound on |GPU − twin|.
/// Coefficient i of D(r)·t: the running bound of the f32 recursion and products at r, plus the
/// worst case of r̂'s error sources through the coefficient's gradient (first order: with
/// ‖r̂ − r‖ ≲ 1e-5 the second-order term, of order l²·‖t‖·‖r̂ − r‖² ≈ 2e-9, is a small fraction
/// of the bounds it would add to). The window then multiplies by
/// its factor rounded to f32 (the push constant; the twin uses the f64 factor):
/// |w|·(that) + |c′ᵢ|·|w_f32 − w| + u·|c′ᵢ·w|, the last only where w_f32 is not a power of two.
/// Coefficients past order² are written as exact zeros.
fn transfer_bounds(order: usize, r: &Mat3, sources: &[Source], t: &[f64], vis: &[f64; 4], window: &[f64], window_f32: Vec4) -> [f64; 20] {
    let rot = rotation_bounds(order, r, t);
    let vis_rot = rotation_bounds(2, r, vis);
    let mut out = [0.0; 20];
    for (i, c) in rot.iter().enumerate() {
        let l = whiteout_engine::sh::basis::band_of(i);
        let (w, w32) = (window[l], window_f32[l] as f64);
        let product = if Track::exact(w32).exact_power_of_two() { 0.0 } else { U * (c.v * w32).abs() };
        out[i] = w32.abs() * (c.e + worst_case(sources, &c.gradient())) + c.v.abs() * (w32 - w).abs() + product;
    }
    for (i, c) in vis_rot.iter().enumerate() {
        out[16 + i] = c.e + worst_case(sources, &c.gradient());
    }
    out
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
    let (mut worst, mut worst_ratio, mut largest_bound) = (0.0f64, 0.0f64, 0.0f64);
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
            // A static vertex's r is the instance itself: inst·mat3(1) multiplies by 1 and 0
            // and adds zeros, exactly.
            let (r, sources) = blend.map_or((inst_f64, Vec::new()), |b| skinned_rotation(v, &joints, &b, &inst_f64));
            let t64: Vec<f64> = t.iter().map(|&x| x as f64).collect();
            let bounds = transfer_bounds(order, &r, &sources, &t64, &vis.map(|x| x as f64), &window.factors(order), wv);
            let g = &gpu[i * WORLD_FLOATS..(i + 1) * WORLD_FLOATS];
            for c in 0..20 {
                let want = if c < k { wt[c] } else if c >= 16 { wvis[c - 16] } else { 0.0 };
                let e = (g[c] as f64 - want).abs();
                worst = worst.max(e);
                worst_ratio = worst_ratio.max(e / bounds[c].max(f64::MIN_POSITIVE));
                largest_bound = largest_bound.max(bounds[c]);
                assert!(e <= bounds[c], "order {order} {window:?} vertex {i} output {c}: gpu {} twin {want} (bound {:e})", g[c], bounds[c]);
            }
        }
    }
    eprintln!("prt_transfer: worst |Δ| = {worst:e}; derived bounds up to {largest_bound:e}; worst |Δ| / bound {worst_ratio:.3}");
    support::finish_clean(ctx);
}
