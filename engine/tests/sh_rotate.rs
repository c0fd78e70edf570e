//! `glsl/include/sh_rotate.glsl` and `sh_aperture.glsl` on the GPU (through the test-only
//! compute shader `glsl/prt/sh_rotate_check.comp`) against their f64 twins
//! (`engine::sh::rotate`, `engine::sh::aperture`), under validation with synchronization
//! validation: blended skinning matrices orthonormalised (ordinary and degenerate blends), 16
//! coefficients rotated by them (one channel and RGB, orders 1–4), and the visibility cone with
//! its specular occlusion and cap–cap overlap, degenerate inputs included.
use ash::vk;
mod support;
use std::f64::consts::PI;
use whiteout_engine::context::{Context, ContextDesc, Pipeline, SlotDesc};
use whiteout_engine::sh::aperture::{cap_intersection_half, cap_solid_angle, specular_occlusion, visibility_cone, HalfAngle, VisibilityCone, MIN_LOBE};
use whiteout_engine::sh::rotate::{axis_angle, det, gram_schmidt, orthonormalize, sh_rotation, Mat3, DEGENERATE_DET};

/// Floats per record, in and out: both structs are 400 bytes in std430 (every member is a
/// vec4, a vec4 array or a float array with stride 4; see the shader).
const RECORD_FLOATS: usize = 100;

/// The input record, laid out as `Record` in sh_rotate_check.comp.
#[derive(Clone, Debug)]
struct Record {
    blend: [[f32; 3]; 3],
    rgb: [[f32; 3]; 16],
    vis: [f32; 4],
    normal: [f32; 3],
    reflection: [f32; 3],
    lobe_cos: f32,
    half_a: [f32; 2],
    half_b: [f32; 2],
    half_g: [f32; 2],
    order: u32,
}

impl Record {
    fn pack(&self) -> [f32; RECORD_FLOATS] {
        let mut f = [0.0f32; RECORD_FLOATS];
        for c in 0..3 {
            f[4 * c..4 * c + 3].copy_from_slice(&self.blend[c]);
        }
        for k in 0..16 {
            f[12 + 4 * k..12 + 4 * k + 3].copy_from_slice(&self.rgb[k]);
        }
        f[76..80].copy_from_slice(&self.vis);
        f[80..83].copy_from_slice(&self.normal);
        f[84..87].copy_from_slice(&self.reflection);
        f[87] = self.lobe_cos;
        f[88..90].copy_from_slice(&self.half_a);
        f[90..92].copy_from_slice(&self.half_b);
        f[92..94].copy_from_slice(&self.half_g);
        f[96] = f32::from_bits(self.order);
        f
    }
}

/// What the shader wrote for one record (`Result` in the shader).
#[derive(Clone, Debug)]
struct Output {
    rotation: [[f32; 3]; 3],
    rgb: [[f32; 3]; 16],
    c: [f32; 16],
    cone: [f32; 4],
    specular_occlusion: f32,
    overlap: f32,
}

impl Output {
    fn unpack(f: &[f32]) -> Self {
        Output {
            rotation: std::array::from_fn(|c| [f[4 * c], f[4 * c + 1], f[4 * c + 2]]),
            rgb: std::array::from_fn(|k| [f[12 + 4 * k], f[13 + 4 * k], f[14 + 4 * k]]),
            c: std::array::from_fn(|k| f[76 + k]),
            cone: [f[92], f[93], f[94], f[95]],
            specular_occlusion: f[96],
            overlap: f[97],
        }
    }
}

/// The check shader's pipeline, and one graph per run: the compute pass writes a graph
/// buffer that a transfer pass copies into a host-visible readback, so the graph plans every
/// barrier (validation sees them).
struct CheckRunner {
    pipeline: Pipeline,
}

impl CheckRunner {
    fn new(ctx: &Context) -> Self {
        let slot = |binding| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE };
        let words = whiteout_spirv::get("prt/sh_rotate_check.comp").unwrap();
        CheckRunner { pipeline: ctx.compute_pipeline("sh_rotate_check", words, &[slot(0), slot(1)], 4).unwrap() }
    }

    fn run(&self, ctx: &Context, records: &[Record]) -> Vec<Output> {
        let packed: Vec<f32> = records.iter().flat_map(|r| r.pack()).collect();
        let input = support::storage(ctx, "sh_rotate_records", &packed);
        let count = records.len() as u32;
        let bytes = support::run_compute(ctx, self.pipeline, &[(0, input.buffer)], 1, (records.len() * RECORD_FLOATS * 4) as u64, count, [count.div_ceil(64), 1, 1]);
        input.destroy(ctx);
        support::floats(&bytes).chunks_exact(RECORD_FLOATS).map(Output::unpack).collect()
    }

    fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        ctx.release_pipeline(&self.pipeline);
    }
}

use whiteout_engine::rng::XorShift64 as Rng;

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}

fn f64s<const N: usize>(v: [f32; N]) -> [f64; N] {
    v.map(|x| x as f64)
}

fn mat_f32(m: &Mat3) -> [[f32; 3]; 3] {
    m.map(f32s)
}

/// Σ wᵢ·sᵢ·Rᵢ: a linear-blend-skinning 3×3 (bones with uniform scales sᵢ).
fn blend(bones: &[(f64, f64, Mat3)]) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (w, s, r) in bones {
        for c in 0..3 {
            for k in 0..3 {
                m[c][k] += w * s * r[c][k];
            }
        }
    }
    m
}

/// The exact bands 0–1 of a visibility cap (axis, α): v0 = √π(1 − cosα), band 1 =
/// (√(3π)/2) sin²α·(−a_y, a_z, −a_x) (reference/techniques.md §A; checked against quadrature
/// in engine::sh::aperture's tests).
fn cap_visibility(axis: [f64; 3], alpha: f64) -> [f64; 4] {
    let k = (3.0 * PI).sqrt() / 2.0 * alpha.sin().powi(2);
    [PI.sqrt() * (1.0 - alpha.cos()), -k * axis[1], k * axis[2], -k * axis[0]]
}

/// `axis` tilted by `angle` toward some perpendicular.
fn tilt(axis: [f64; 3], angle: f64, rng: &mut Rng) -> [f64; 3] {
    let p = cross(axis, rng.unit());
    let p = p.map(|x| x / dot(p, p).sqrt());
    std::array::from_fn(|k| angle.cos() * axis[k] + angle.sin() * p[k])
}

/// A record with everything but the blend and order filled at random (coefficients in
/// [−1, 1], an arbitrary aperture configuration).
fn record(rng: &mut Rng, blend: &Mat3, order: u32) -> Record {
    let axis = rng.unit();
    let alpha = 0.2 + 2.7 * rng.next_f64();
    Record {
        blend: mat_f32(blend),
        rgb: std::array::from_fn(|_| f32s([rng.signed(), rng.signed(), rng.signed()])),
        vis: f32s(cap_visibility(axis, alpha)),
        normal: f32s(rng.unit()),
        reflection: f32s(rng.unit()),
        lobe_cos: (0.3 + 0.69 * rng.next_f64()) as f32,
        half_a: [0.0, 1.0],
        half_b: [0.0, 1.0],
        half_g: [0.0, 1.0],
        order,
    }
}

/// The blends: bone pairs up to 150° apart and triples with random weights and scales, the
/// 90° 50/50 case of reference §C, and degenerate blends that take the Gram–Schmidt fallback
/// (exactly representable in f32, so the GPU and the twin see the same matrix and branch).
fn blends(rng: &mut Rng) -> Vec<(&'static str, Mat3)> {
    let z = [0.0, 0.0, 1.0];
    let mut out = vec![
        ("90° 50/50", blend(&[(0.5, 1.0, axis_angle(z, 0.0)), (0.5, 1.0, axis_angle(z, PI / 2.0))])),
        ("identity", axis_angle(z, 0.0)),
        ("half turn 50/50 (rank 1)", [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        ("reflection", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]),
        ("rank 2", [[2.0, 0.0, 0.0], [0.0, 0.5, 0.5], [0.0, 0.5, 0.5]]),
        ("zero", [[0.0; 3]; 3]),
    ];
    for _ in 0..80 {
        let a = axis_angle(rng.unit(), PI * rng.signed());
        let spread = axis_angle(rng.unit(), 150f64.to_radians() * rng.next_f64());
        let b: Mat3 = std::array::from_fn(|c| whiteout_engine::sh::rotate::mul_vec(&a, spread[c]));
        let w = rng.next_f64();
        let s = 0.5 + 1.5 * rng.next_f64();
        out.push(("pair", blend(&[(w, s, a), (1.0 - w, s, b)])));
    }
    for _ in 0..40 {
        // Three bones around one: rotations of at most 60° from a common base.
        let base = axis_angle(rng.unit(), PI * rng.signed());
        let bones: Vec<(f64, f64, Mat3)> = (0..3)
            .map(|_| {
                let d = axis_angle(rng.unit(), PI / 3.0 * rng.next_f64());
                let r: Mat3 = std::array::from_fn(|c| whiteout_engine::sh::rotate::mul_vec(&base, d[c]));
                (rng.next_f64() + 0.1, 1.0, r)
            })
            .collect();
        let total: f64 = bones.iter().map(|b| b.0).sum();
        out.push(("triple", blend(&bones.iter().map(|&(w, s, r)| (w / total, s, r)).collect::<Vec<_>>())));
    }
    out
}

/// Aperture configurations (α, β, γ) at least `MARGIN` from every case boundary of the
/// cap–cap formula (γ = α + β, γ = |α − β|, α + β + γ = 2π), so that rounding cannot send
/// the GPU and the twin down different branches.
const MARGIN: f64 = 0.05;

fn away_from_case_boundaries(alpha: f64, beta: f64, gamma: f64) -> bool {
    (gamma - (alpha + beta)).abs() > MARGIN && (gamma - (alpha - beta).abs()).abs() > MARGIN && (alpha + beta + gamma - 2.0 * PI).abs() > MARGIN
}

/// A bound on the error of a degenerate record's specular occlusion, none of which reaches an
/// atan: each ends in an exact 0 or 1 (a zero reflection vector, a ray lobe, caps apart) or in
/// one of `sh_cap_intersection`'s closed forms over the lobe's Ω_b: min(Ω_a, Ω_b) (one cap
/// inside the other) or Ω_a + Ω_b − 4π (the caps cover the sphere between them). There
/// Ω = 4π·h·h, h = sqrt(max(½(1 − c), 0)) of the cone's and the lobe's cosines (the twin's own
/// inputs): 1 − c rounds (u), the sqrt adds SQRT and halves that u, and the f32 constant 4π and
/// the two products add u each, so Ω's relative error is at most ω = 3u + 2(SQRT + u/2). The
/// first form is a ratio of two Ω's (at most 1): 2ω plus the division's DIV. The second's
/// numerator adds ω·(Ω_a + Ω_b), the two additions' rounding (u·(Ω_a + Ω_b) and u·4π) and the
/// constant's own u·4π, over Ω_b, plus ω and DIV for the denominator and the division. min and
/// clamp are 1-Lipschitz. The records sit `MARGIN` from every case boundary (asserted), so the
/// GPU takes the twin's branch.
fn degenerate_occlusion_bound(cone: &VisibilityCone, reflection: [f64; 3], lobe_cos: f64) -> f64 {
    let len2 = dot(reflection, reflection);
    let b = HalfAngle::of_cos(lobe_cos);
    if !(len2 > 0.0) || !(2.0 * b.sin * b.sin > MIN_LOBE) {
        return 0.0;
    }
    let a = HalfAngle::of_cos(cone.cos_alpha);
    let g = HalfAngle::between(cone.bent_normal, reflection.map(|x| x / len2.sqrt()));
    let (alpha, beta, gamma) = (a.angle(), b.angle(), g.angle());
    assert!(away_from_case_boundaries(alpha, beta, gamma), "degenerate record near a case boundary: α {alpha}, β {beta}, γ {gamma}");
    let omega = 3.0 * U + 2.0 * (SQRT + 0.5 * U);
    let (oa, ob, four_pi) = (cap_solid_angle(a), cap_solid_angle(b), 4.0 * PI);
    if gamma >= alpha + beta {
        0.0
    } else if gamma <= (alpha - beta).abs() {
        2.0 * omega + DIV
    } else if alpha + beta + gamma >= 2.0 * PI {
        (omega * (oa + ob) + U * (oa + ob) + 2.0 * U * four_pi) / ob + omega + DIV
    } else {
        panic!("a degenerate record reaches the general cap–cap formula: α {alpha}, β {beta}, γ {gamma}")
    }
}

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

/// ulp of an f32 in [2^e, 2^(e+1)).
fn ulp_f32(x: f64) -> f64 {
    2f64.powi(x.abs().log2().floor() as i32 - 23)
}

#[path = "support/running_error.rs"]
mod running_error;
use running_error::*;


#[test]
fn gpu_sh_rotation_and_orthonormalization_match_the_f64_twin() {
    let ctx = ctx();
    let runner = CheckRunner::new(&ctx);
    let mut rng = Rng(0x0b5e_55ed_2024);
    let blends = blends(&mut rng);
    let records: Vec<Record> = blends.iter().enumerate().map(|(k, (_, m))| record(&mut rng, m, [4, 4, 4, 3, 2, 1][k % 6])).collect();
    let got = runner.run(&ctx, &records);
    // The linearisation the rotation's bounds rest on (`polar_derivative`), against a central
    // difference of the twin's `orthonormalize`: to 1e-6, far above the difference's own
    // truncation (h² ≈ 1e-12) and rounding (1e-16/h ≈ 1e-10).
    for (name, m) in blends.iter().filter(|(_, m)| takes_polar(m)).take(20) {
        let u = orthonormalize(*m);
        for k in 0..9 {
            let (e, h) = (unit(k / 3, k % 3), 1e-6);
            let moved = |s: f64| orthonormalize(std::array::from_fn(|c| std::array::from_fn(|r| m[c][r] + s * h * e[c][r])));
            let (plus, minus, d) = (moved(1.0), moved(-1.0), polar_derivative(&u, m, &e));
            let err = (0..9).map(|j| ((plus[j / 3][j % 3] - minus[j / 3][j % 3]) / (2.0 * h) - d[j / 3][j % 3]).abs()).fold(0.0, f64::max);
            assert!(err < 1e-6, "{name}: the polar factor's derivative along entry {k} is off by {err:e}");
        }
    }

    // Tolerances derived per record, from the shader's f32 arithmetic (`Track`, `Source`):
    // - each entry of the rotation Q̂ against the twin's Q: the worst case of the polar
    //   iteration's rounding (`polar_sources`), or for the Gram–Schmidt fallback the running
    //   bound of its f32 evaluation;
    // - each rotated coefficient against D(Q̂)·c in f64, Q̂ the GPU's own rotation (what the
    //   shader rotates by): the running bound of the f32 recursion and products;
    // - and end to end against the twin's D(Q)·c: that plus the worst case of Q̂'s error
    //   through the coefficient's gradient.
    let (mut worst_q, mut worst_c) = (0.0f64, 0.0f64);
    let (mut ratio_q, mut ratio_own, mut ratio_c) = (0.0f64, 0.0f64, 0.0f64);
    let (mut largest_q, mut largest_bound) = (0.0f64, 0.0f64);
    for ((name, _), (rec, out)) in blends.iter().zip(records.iter().zip(&got)) {
        // The twin works on exactly what the GPU read.
        let m: Mat3 = rec.blend.map(f64s);
        let q = orthonormalize(m);
        let sources = if takes_polar(&m) {
            // Well clear of the guard, so that the f32 test takes the same branch (the
            // degenerate blends sit at det ≤ 0, exactly).
            let ratio = det(&m) / (frobenius2(&m) / 3.0).sqrt().powi(3);
            assert!(ratio > 2.0 * DEGENERATE_DET, "{name}: det ratio {ratio:e} near the guard");
            polar_sources(&m)
        } else {
            assert!(det(&m) <= 0.0, "{name}: a degenerate blend that is not exactly degenerate");
            let gs = gram_schmidt(m.map(|c| c.map(Track::exact)));
            (0..9).map(|k| Source { dir: unit(k / 3, k % 3), bound: gs[k / 3][k % 3].e }).collect()
        };
        let q_gpu: Mat3 = out.rotation.map(f64s);
        for c in 0..3 {
            for r in 0..3 {
                let bound: f64 = sources.iter().map(|s| s.dir[c][r].abs() * s.bound).sum();
                let e = (q_gpu[c][r] - q[c][r]).abs();
                worst_q = worst_q.max(e);
                largest_q = largest_q.max(bound);
                ratio_q = ratio_q.max(e / bound.max(f64::MIN_POSITIVE));
                assert!(e <= bound, "{name}: GPU rotation {:?}, twin {q:?}: entry ({c}, {r}) off by {e:e} > {bound:e}", out.rotation);
            }
        }
        let order = rec.order as usize;
        let n = order * order;
        let rot = sh_rotation(order, q);
        let input: Vec<[f64; 3]> = rec.rgb.iter().map(|v| f64s(*v)).collect();
        let want_rgb = rot.apply_rgb(&input[..n]);
        let own: Vec<Vec<Track>> = (0..3).map(|ch| rotation_bounds(order, &q_gpu, &input[..n].iter().map(|v| v[ch]).collect::<Vec<_>>())).collect();
        let end_to_end = |t: &Track| t.e + worst_case(&sources, &t.gradient());
        for k in 0..16 {
            for ch in 0..3 {
                let (g, w) = (out.rgb[k][ch] as f64, if k < n { want_rgb[k][ch] } else { input[k][ch] });
                if k >= n {
                    // Coefficients beyond the order are passed through untouched.
                    assert_eq!(g, w, "{name}, order {order}: coefficient {k} changed");
                    continue;
                }
                let t = &own[ch][k];
                let (e_own, e, bound) = ((g - t.v).abs(), (g - w).abs(), end_to_end(t));
                worst_c = worst_c.max(e);
                largest_bound = largest_bound.max(bound);
                ratio_own = ratio_own.max(e_own / t.e.max(f64::MIN_POSITIVE));
                ratio_c = ratio_c.max(e / bound.max(f64::MIN_POSITIVE));
                assert!(e_own <= t.e, "{name}, order {order}: rgb[{k}][{ch}] GPU {g}, D(Q̂)·c {} (bound {:e})", t.v, t.e);
                assert!(e <= bound, "{name}, order {order}: rgb[{k}][{ch}] GPU {g}, twin {w} (bound {bound:e})");
            }
            // The single-channel path rotates channel 0 alike, with the same arithmetic.
            let w = if k < n { want_rgb[k][0] } else { input[k][0] };
            let bound = if k < n { end_to_end(&own[0][k]) } else { 0.0 };
            assert!((out.c[k] as f64 - w).abs() <= bound, "{name}, order {order}: c[{k}] GPU {}, twin {w} (bound {bound:e})", out.c[k]);
        }
    }
    eprintln!("sh_rotate: worst |ΔQ| {worst_q:e}, worst |Δc| {worst_c:e} over {} records; derived bounds up to {largest_q:e} (Q), {largest_bound:e} (c); worst error / bound: Q {ratio_q:.3}, c against D(Q̂)·c {ratio_own:.3}, c against the twin {ratio_c:.3}", records.len());
    runner.destroy(&ctx);
    support::finish_clean(ctx);
}

#[test]
fn gpu_visibility_cone_and_specular_occlusion_match_the_f64_twin() {
    let ctx = ctx();
    let runner = CheckRunner::new(&ctx);
    let mut rng = Rng(0xa9e7_0c0e);
    let identity = axis_angle([0.0, 0.0, 1.0], 0.0);
    let mut records = Vec::new();
    // Ordinary apertures and lobes, away from the formula's case boundaries; the lobe at least
    // 0.3 rad wide (so its solid angle, the divisor, is ≥ 0.28 sr).
    while records.len() < 200 {
        let (alpha, beta, gamma) = (0.1 + 2.9 * rng.next_f64(), 0.3 + 1.2 * rng.next_f64(), PI * rng.next_f64());
        if !away_from_case_boundaries(alpha, beta, gamma) {
            continue;
        }
        let axis = rng.unit();
        let mut r = record(&mut rng, &identity, 4);
        r.vis = f32s(cap_visibility(axis, alpha));
        r.reflection = f32s(tilt(axis, gamma, &mut rng));
        r.lobe_cos = beta.cos() as f32;
        // An unrelated cap pair for the direct overlap check.
        let (a2, b2, g2) = (PI * rng.next_f64(), PI * rng.next_f64(), PI * rng.next_f64());
        if away_from_case_boundaries(a2, b2, g2) {
            let h = |x: f64| f32s([(0.5 * x).sin(), (0.5 * x).cos()]);
            (r.half_a, r.half_b, r.half_g) = (h(a2), h(b2), h(g2));
        }
        records.push(r);
    }
    let ordinary = records.len();
    // Degenerate visibility and lobes: every output must be finite and equal the twin's.
    let normal = [0.0f32, 0.6, 0.8];
    let degenerate: [([f32; 4], [f32; 3], f32); 9] = [
        ([0.0; 4], [0.0, 1.0, 0.0], 0.9),               // nothing visible
        ([1e-9, 1e-10, -1e-10, 1e-10], [1.0, 0.0, 0.0], 0.5), // v0 → 0
        ([-0.1, 0.05, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5),  // negative v0 (ringing)
        ([3.5449077, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.7), // unoccluded sphere: |v1| = 0
        ([1.0, 1e-9, 0.0, -1e-9], [0.0, 0.0, -1.0], -1.0), // |v1| → 0, a whole-sphere lobe
        ([1.7724539, 0.0, 1.5349900, 0.0], [0.0, 0.0, 1.0], 1.0), // hemisphere about z, ray inside
        ([1.7724539, 0.0, 1.5349900, 0.0], [0.0, 0.0, -1.0], 1.0), // … ray outside
        ([1.7724539, 0.0, 1.5349900, 0.0], [0.0, 0.0, 0.0], 0.5), // zero reflection vector
        ([1.7724539, 0.0, 1.5349900, 0.0], [0.3, 0.1, 0.9], -1.0), // a whole-sphere lobe
    ];
    for (vis, reflection, lobe_cos) in degenerate {
        let mut r = record(&mut rng, &identity, 4);
        (r.vis, r.normal, r.reflection, r.lobe_cos) = (vis, normal, reflection, lobe_cos);
        records.push(r);
    }
    let got = runner.run(&ctx, &records);

    // Tolerances from the Vulkan precision table ("Precision of SPIR-V instructions"), in f32
    // ulps: the cone uses only +, ×, ÷ (2.5 ulp), sqrt (inherited from 1/inversesqrt: 4.5 ulp)
    // and clamp: |v1| ≈ 6 ulp, the ratio 2|v1|/(√3 v0) ≈ 14 ulp of a value ≤ 2; the bent
    // normal ≈ 9 ulp of 1. atan is allowed 4096 ulp: each of ψ, φ_A, φ_B = 2·atan(…) ≤ π may be
    // off by 2·4096·ulp(π/2), and Ω = 2(π − ψ − φ_A cosα − φ_B cosβ) by 2(1 + |cosα| + |cosβ|)
    // times that. The four sines feeding them carry ~4 ulp of 1 over a value ≥ sin(MARGIN/2),
    // which moves each angle by at most ½ of that relative error per sine (four per angle).
    // Observed on lavapipe: 1.4e-5 sr on the overlap; the same fp32 algorithm on the CPU with
    // a correctly rounded atan2 stays within 1.7e-6 sr, so the rest is the device's atan
    // (a polynomial approximation, well inside the 4096 ulp the specification allows).
    let cos_tolerance = 24.0 * ulp_f32(2.0);
    let normal_tolerance = 16.0 * ulp_f32(1.0);
    let angle_error = 2.0 * 4096.0 * ulp_f32(1.5) + 4.0 * 0.5 * 4.0 * ulp_f32(1.0) / (MARGIN / 2.0).sin();
    let omega_tolerance = |cos_a: f64, cos_b: f64| 2.0 * (1.0 + cos_a.abs() + cos_b.abs()) * angle_error + 64.0 * ulp_f32(4.0 * PI);
    let (mut worst_cone, mut worst_so, mut worst_overlap) = (0.0f64, 0.0f64, 0.0f64);
    for (k, (rec, out)) in records.iter().zip(&got).enumerate() {
        let vis = f64s(rec.vis);
        let cone = visibility_cone(&vis, f64s(rec.normal));
        for v in out.cone.iter().chain([&out.specular_occlusion, &out.overlap]) {
            assert!(v.is_finite(), "record {k}: non-finite output {out:?}");
        }
        let got_normal = [out.cone[0] as f64, out.cone[1] as f64, out.cone[2] as f64];
        for i in 0..3 {
            let e = (got_normal[i] - cone.bent_normal[i]).abs();
            worst_cone = worst_cone.max(e);
            assert!(e <= normal_tolerance, "record {k}: bent normal GPU {got_normal:?}, twin {:?}", cone.bent_normal);
        }
        assert!((out.cone[3] as f64 - cone.cos_alpha).abs() <= cos_tolerance, "record {k}: cosα GPU {}, twin {}", out.cone[3], cone.cos_alpha);
        // The twin on the GPU's own cone (as f64), so that only the occlusion's error counts.
        let gpu_cone = VisibilityCone { bent_normal: got_normal, cos_alpha: out.cone[3] as f64 };
        let want = specular_occlusion(&gpu_cone, f64s(rec.reflection), rec.lobe_cos as f64);
        let so = out.specular_occlusion as f64;
        assert!((0.0..=1.0).contains(&so), "record {k}: specular occlusion {so} outside [0, 1]");
        let lobe = 2.0 * PI * (1.0 - rec.lobe_cos as f64);
        let so_tolerance = if k < ordinary { omega_tolerance(cone.cos_alpha, rec.lobe_cos as f64) / lobe } else { degenerate_occlusion_bound(&gpu_cone, f64s(rec.reflection), rec.lobe_cos as f64) };
        worst_so = worst_so.max((so - want).abs());
        assert!((so - want).abs() <= so_tolerance, "record {k}: specular occlusion GPU {so}, twin {want} (tolerance {so_tolerance:e})");

        let h = |v: [f32; 2]| HalfAngle { sin: v[0] as f64, cos: v[1] as f64 };
        let (a, b, g) = (h(rec.half_a), h(rec.half_b), h(rec.half_g));
        let overlap = cap_intersection_half(a, b, g);
        let tol = omega_tolerance(a.cos * a.cos - a.sin * a.sin, b.cos * b.cos - b.sin * b.sin);
        worst_overlap = worst_overlap.max((out.overlap as f64 - overlap).abs());
        assert!((out.overlap as f64 - overlap).abs() <= tol, "record {k}: cap overlap GPU {}, twin {overlap}", out.overlap);
    }
    // The degenerate records' exact outcomes.
    let deg = &got[ordinary..];
    assert_eq!(deg[0].cone, [0.0, 0.6, 0.8, 1.0], "nothing visible: the normal, an empty aperture");
    assert_eq!(deg[0].specular_occlusion, 0.0);
    assert_eq!(deg[3].cone, [0.0, 0.6, 0.8, -1.0], "unoccluded: the normal, the whole sphere");
    assert_eq!(deg[3].specular_occlusion, 1.0);
    assert_eq!((deg[5].specular_occlusion, deg[6].specular_occlusion), (1.0, 0.0), "ray lobe inside / outside the hemisphere");
    assert_eq!(deg[7].specular_occlusion, 1.0, "zero reflection vector");
    eprintln!("sh_aperture: worst |Δcone| {worst_cone:e}, |Δocclusion| {worst_so:e}, |Δoverlap| {worst_overlap:e} sr");
    runner.destroy(&ctx);
    support::finish_clean(ctx);
}
