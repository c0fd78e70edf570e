//! `glsl/include/particle_shading.glsl` on the GPU (through the test-only compute shader
//! `glsl/particles/phase_check.comp`) against its f64 twins
//! (`engine::techniques::particles::phase`), under validation with synchronization
//! validation: Henyey–Greenstein (normalisation, the g = 0.99 peak, the clamp), the SH
//! ambient, the min/max-depth attenuation (empty, single-sprite and adversarial texels) and the
//! soft-particle fade (sky pixels, degenerate scales and planes).
//!
//! Tolerances come from the Vulkan precision table ("Precision and Operation of SPIR-V
//! Instructions"): +, −, × correctly rounded (½ ulp), x/y 2.5 ulp, inversesqrt 2 ulp, exp
//! 3 + 2|x| ulp. An ulp of a result is at most ε = 2^-23 of it, so each is written in ε.
use ash::vk;
mod support;
use std::f64::consts::PI;
use whiteout_engine::context::{Context, ContextDesc, Pipeline, SlotDesc};
use whiteout_engine::sh::basis::{band_of, eval_basis, gauss_legendre, legendre};
use whiteout_engine::techniques::particles::phase::{
    attenuation_f64, clamp_g, hg_ambient_f64, hg_f16_emulated, hg_f64, hg_textbook_f16_emulated, linear_depth_f64,
    receiver_attenuation_f64, round_f16, soft_fade_f64, transmittance_f64, ATTENUATION_FLUSH, G_MAX, THICKNESS_EPSILON,
};

/// f32 machine epsilon 2^-23: one ulp of a value in [1, 2), at most one ulp relative.
const EPS: f64 = f32::EPSILON as f64;

/// Floats per input record: six vec4 and sixteen vec4 coefficients (std430, see the shader).
const RECORD_FLOATS: usize = 88;
/// Floats per result: three vec4.
const RESULT_FLOATS: usize = 12;

/// The input record, laid out as `Record` in phase_check.comp.
#[derive(Clone, Debug)]
struct Record {
    g: f32,
    cos_theta: f32,
    texel: [f32; 4],
    particle_z: f32,
    scene_d: f32,
    particle_view_z: f32,
    scale: f32,
    near: f32,
    far: f32,
    viewer: [f32; 3],
    coeffs: i32,
    sh: [[f32; 3]; 16],
}

impl Default for Record {
    fn default() -> Self {
        Record {
            g: 0.0,
            cos_theta: 0.0,
            texel: [1.0, 1.0, 0.0, 0.0],
            particle_z: 0.5,
            scene_d: 0.5,
            particle_view_z: 1.0,
            scale: 1.0,
            near: 0.1,
            far: 100.0,
            viewer: [0.0, 0.0, 1.0],
            coeffs: 0,
            sh: [[0.0; 3]; 16],
        }
    }
}

impl Record {
    fn pack(&self) -> [f32; RECORD_FLOATS] {
        let mut f = [0.0f32; RECORD_FLOATS];
        f[0] = self.g;
        f[1] = self.cos_theta;
        f[4..8].copy_from_slice(&self.texel);
        f[8..12].copy_from_slice(&[self.particle_z, self.scene_d, self.particle_view_z, self.scale]);
        f[12] = self.near;
        f[13] = self.far;
        f[16..19].copy_from_slice(&self.viewer);
        f[20] = f32::from_bits(self.coeffs as u32);
        for k in 0..16 {
            f[24 + 4 * k..24 + 4 * k + 3].copy_from_slice(&self.sh[k]);
        }
        f
    }

    fn texel_f64(&self) -> [f64; 4] {
        self.texel.map(|x| x as f64)
    }

    fn sh_f64(&self) -> Vec<[f64; 3]> {
        self.sh[..self.coeffs.clamp(0, 16) as usize].iter().map(|c| c.map(|x| x as f64)).collect()
    }
}

/// What the shader wrote for one record (`Result` in the shader).
#[derive(Clone, Debug)]
struct Output {
    hg: f32,
    attenuation: f32,
    receiver: f32,
    fade: f32,
    linear_depth: f32,
    ambient: [f32; 3],
}

impl Output {
    fn unpack(f: &[f32]) -> Self {
        Output { hg: f[0], attenuation: f[1], receiver: f[2], fade: f[3], linear_depth: f[4], ambient: [f[8], f[9], f[10]] }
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
        let words = whiteout_spirv::get("particles/phase_check.comp").unwrap();
        CheckRunner { pipeline: ctx.compute_pipeline("phase_check", words, &[slot(0), slot(1)], 4).unwrap() }
    }

    fn run(&self, ctx: &Context, records: &[Record]) -> Vec<Output> {
        let packed: Vec<f32> = records.iter().flat_map(|r| r.pack()).collect();
        let input = support::storage(ctx, "phase_records", &packed);
        let count = records.len() as u32;
        let bytes = support::run_compute(ctx, self.pipeline, &[(0, input.buffer)], 1, (records.len() * RESULT_FLOATS * 4) as u64, count, [count.div_ceil(64), 1, 1]);
        input.destroy(ctx);
        support::floats(&bytes).chunks_exact(RESULT_FLOATS).map(Output::unpack).collect()
    }

    fn destroy(self, ctx: &Context) {
        let _ = ctx.wait_idle();
        ctx.release_pipeline(&self.pipeline);
    }
}

fn ctx() -> Context {
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

/// Runs the records, tears down, and asserts that validation stayed silent.
fn run_checked(records: &[Record]) -> Vec<Output> {
    let ctx = ctx();
    let runner = CheckRunner::new(&ctx);
    let got = runner.run(&ctx, records);
    runner.destroy(&ctx);
    support::finish_clean(ctx);
    assert_eq!(got.len(), records.len());
    got
}

use whiteout_engine::rng::XorShift64 as Rng;

/// The ulp of an f32 of magnitude |x| (0 for 0).
fn ulp_f32(x: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        2f64.powi(x.abs().log2().floor() as i32 - 23)
    }
}

// ---------------------------------------------------------------------------------------------
// Henyey–Greenstein

/// hg_phase's error against the f64 twin at the same f32 inputs, relative, first order:
/// k = (1 − g)(1 + g)·(1/4π): four roundings and the constant's, 2.5ε; d = (1 − |g|)² +
/// 2|g|(1 − s): (1 − |g|)² 1.5ε, the other term 1ε (2|g| is exact), their sum (both ≥ 0) ½ε,
/// 2ε; k / d 2.5 + 2 + 2.5 = 7ε; inversesqrt(d) 2ε + half of d's 2ε = 3ε; the product 7 + 3 +
/// ½ = 10.5ε. Rounded up to 11ε for the second-order terms. A fused multiply-add only removes
/// roundings.
const HG_TOLERANCE: f64 = 11.0 * EPS;

/// Composite Gauss–Legendre in cosθ, graded toward both ends where HG peaks for g = ±0.99
/// (width (1 − |g|)²/(2|g|) ≈ 5e-5): panels [1 − 2^{1−k}, 1 − 2^{−k}], k = 1 … 14, and
/// [1 − 2^-14, 1], mirrored, 16 nodes each. The GPU is handed f32 nodes: near cosθ = 1 the f32
/// spacing 6e-8 is 1e-3 of the last panel's width, and HG's sensitivity there (3e4 per unit
/// cosθ at g = 0.99) would turn that rounding into 1e-3 of p. So each panel's nodes are
/// rounded to f32 first and its weights solved again for them (the interpolatory rule:
/// Σ wᵢ P_k(xᵢ) = 2δ_k0, k < 16), and the f64 side uses the same (node, weight) pairs. Panel
/// ends 1 − 2^{−k} are exact in f32.
fn graded_rule_f32() -> Vec<(f32, f64)> {
    const LEVELS: i32 = 14;
    const NODES: usize = 16;
    let gl = gauss_legendre(NODES);
    let mut edges: Vec<f64> = (0..=LEVELS).map(|k| 1.0 - 2f64.powi(-k)).collect();
    edges.push(1.0);
    let mut rule = Vec::new();
    for side in [1.0, -1.0] {
        for w in edges.windows(2) {
            let (a, b) = if side > 0.0 { (w[0], w[1]) } else { (-w[1], -w[0]) };
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            let nodes: Vec<f32> = gl.iter().map(|&(x, _)| (mid + half * x) as f32).collect();
            let xs: Vec<f64> = nodes.iter().map(|&t| (t as f64 - mid) / half).collect();
            let matrix: Vec<Vec<f64>> = (0..NODES).map(|k| xs.iter().map(|&x| legendre(k, x)).collect()).collect();
            let mut moments = vec![0.0; NODES];
            moments[0] = 2.0;
            let weights = solve(matrix, moments);
            rule.extend(nodes.into_iter().zip(weights.into_iter().map(|w| w * half)));
        }
    }
    rule
}

/// Gaussian elimination with partial pivoting (the 16 × 16 moment systems above).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs())).unwrap();
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

#[test]
fn henyey_greenstein_integrates_to_one() {
    let rule = graded_rule_f32();
    assert!(rule.iter().all(|&(_, w)| w > 0.0), "the re-solved weights stay positive");
    let gs = [-0.99f32, -0.5, 0.0, 0.5, 0.9, 0.99];
    let records: Vec<Record> = gs.iter().flat_map(|&g| rule.iter().map(move |&(c, _)| Record { g, cos_theta: c, ..Default::default() })).collect();
    let got = run_checked(&records);
    for (k, &g) in gs.iter().enumerate() {
        let outs = &got[k * rule.len()..(k + 1) * rule.len()];
        let (mut gpu, mut twin, mut magnitude) = (0.0, 0.0, 0.0);
        for (&(c, w), out) in rule.iter().zip(outs) {
            let p = hg_f64(g as f64, c as f64);
            gpu += 2.0 * PI * w * out.hg as f64;
            twin += 2.0 * PI * w * p;
            magnitude += 2.0 * PI * w.abs() * p;
        }
        eprintln!("g = {g}: 2π Σ w p = {gpu:.9} (GPU), {twin:.15} (f64 twin)");
        // f64: the rule converges like 2.4^-32 on the last panel (phase.rs's tests); measured
        // 1e-13, asserted 1e-10.
        assert!((twin - 1.0).abs() < 1e-10, "g = {g}: f64 twin ∫p = {twin}");
        // The GPU: the brief's 1e-4, and its own per-node bound summed over the rule.
        assert!((gpu - 1.0).abs() < 1e-4, "g = {g}: GPU ∫p = {gpu}");
        assert!((gpu - twin).abs() <= HG_TOLERANCE * magnitude, "g = {g}: GPU {gpu} vs twin {twin}");
    }
}

#[test]
fn henyey_greenstein_is_finite_at_g_099_in_fp16_and_fp32() {
    // fp32 on the GPU: cosθ over [−1, 1] (uniform, and every f32 within 512 ulps of ±1 where
    // the peaks are), slightly outside (normalisation overshoot), and NaN.
    let mut cosines: Vec<f32> = (0..=2000).map(|i| -1.0 + i as f32 / 1000.0).collect();
    for k in 0..512u32 {
        cosines.push(f32::from_bits(1.0f32.to_bits() - k));
        cosines.push(-f32::from_bits(1.0f32.to_bits() - k));
    }
    cosines.extend([1.000_000_1, -1.000_000_1, 2.0, -2.0, f32::NAN]);
    let gs = [0.99f32, -0.99, 1.5, -1.5, 7.0, f32::INFINITY, f32::NAN];
    let records: Vec<Record> = gs.iter().flat_map(|&g| cosines.iter().map(move |&c| Record { g, cos_theta: c, ..Default::default() })).collect();
    let got = run_checked(&records);
    let n = cosines.len();
    let mut worst = 0.0f64;
    for (k, &g) in gs.iter().enumerate() {
        for (i, &c) in cosines.iter().enumerate() {
            let p = got[k * n + i].hg;
            assert!(p.is_finite() && p > 0.0, "g = {g}, cosθ = {c}: GPU p = {p}");
            let twin = hg_f64(g as f64, c as f64);
            let rel = (p as f64 / twin - 1.0).abs();
            worst = worst.max(rel);
            assert!(rel <= HG_TOLERANCE, "g = {g}, cosθ = {c}: GPU {p}, twin {twin} ({:.1} ε)", rel / EPS);
        }
    }
    eprintln!("hg_phase near the g = ±0.99 peaks: worst {:.2} ε (bound {:.1} ε)", worst / EPS, HG_TOLERANCE / EPS);
    // The clamp: g = 1.5, 7 and Inf give g = 0.99's lobe bit for bit; −1.5 gives −0.99's.
    for i in 0..n {
        let at = |k: usize| got[k * n + i].hg.to_bits();
        assert_eq!(at(2), at(0), "g = 1.5 vs 0.99 at cosθ = {}", cosines[i]);
        assert_eq!(at(4), at(0));
        assert_eq!(at(5), at(0));
        assert_eq!(at(3), at(1), "g = −1.5 vs −0.99");
    }
    // The tolerance rejects the textbook form: in f32, 1 + g² − 2g·cosθ carries g²'s rounding
    // (3e-8) into a denominator of 1e-4 at the g = 0.99 peak.
    let textbook_f32 = |g: f32, c: f32| -> f32 {
        let d = (1.0 + g * g) - (2.0 * g) * c;
        ((1.0 - g * g) * (1.0 / (4.0 * std::f32::consts::PI))) / d * (1.0 / d.sqrt())
    };
    let textbook_worst = cosines[2001..2001 + 64]
        .iter()
        .map(|&c| (textbook_f32(G_MAX as f32, c) as f64 / hg_f64(G_MAX, c as f64) - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("textbook form in f32 near the g = 0.99 peak: {:.0} ε", textbook_worst / EPS);
    assert!(textbook_worst > HG_TOLERANCE, "the textbook f32 form would pass ({:.1} ε)", textbook_worst / EPS);
    // fp16 (emulated, every operation rounded to half): the stable form is finite over every
    // half in [−1, 1] at g = ±0.99, the textbook form is Inf at the peak (techniques.md §C).
    for bits in 0..=u16::MAX {
        let c = half::f16::from_bits(bits).to_f64();
        if (-1.0..=1.0).contains(&c) {
            for g in [0.99, -0.99] {
                let p = hg_f16_emulated(g, c);
                assert!(p.is_finite() && p > 0.0, "fp16 stable g = {g}, cosθ = {c}: {p}");
            }
        }
    }
    assert!(hg_textbook_f16_emulated(0.99, 1.0).is_infinite());
    assert!(hg_textbook_f16_emulated(-0.99, -1.0).is_infinite());
    // And the stable fp16 peak stays within 14 half roundings (phase.rs derives it).
    let g16 = round_f16(clamp_g(0.99));
    let peak = (1.0 + g16) / (4.0 * PI * (1.0 - g16).powi(2));
    assert!((hg_f16_emulated(0.99, 1.0) / peak - 1.0).abs() <= 14.0 / 2048.0);
}

// ---------------------------------------------------------------------------------------------
// Attenuation

/// The largest f32 rounding error of 1 − G: 0 where Sterbenz makes it exact (G in [0.5, 2]),
/// else half an ulp of the difference.
fn one_minus_error(g: f64) -> f64 {
    if (0.5..=2.0).contains(&g) {
        0.0
    } else {
        0.5 * ulp_f32(1.0 - g)
    }
}

/// particle_attenuation's (or, with `particle_z` = None, receiver_attenuation's) error
/// against the twin, relative to the twin's unflushed exp(−τ), first order. thickness =
/// (1 − G) − R: 1 − G's rounding plus the subtraction's ½ulp, relative δ_T; density = A / T:
/// δ_T + 2.5ε; d = min(z − R, T): the larger of ½ε and δ_T; τ = d·ρ: their sum + ½ε; exp(−τ):
/// τ·δ_τ from its argument plus its own 3 + 2τ ulp.
fn attenuation_tolerance(texel: [f64; 4], particle_z: Option<f64>) -> (f64, f64) {
    let (r, g, a) = (texel[0], texel[1], texel[3]);
    let thickness = (1.0 - g) - r;
    let delta_t = (one_minus_error(g) + 0.5 * ulp_f32(thickness)) / thickness;
    let delta_rho = delta_t + 2.5 * EPS;
    let (d, delta_d) = match particle_z {
        Some(z) => ((z - r).clamp(0.0, thickness), delta_t.max(0.5 * EPS)),
        None => (thickness, delta_t),
    };
    let tau = d * (a / thickness);
    let rel = tau * (delta_d + delta_rho + 0.5 * EPS) + (3.0 + 2.0 * tau) * EPS;
    ((-tau).exp(), rel)
}

/// Asserts a GPU attenuation against the twin, accepting either side of the flush threshold
/// where the tolerance straddles it.
fn assert_attenuation(gpu: f32, twin: f64, unflushed: f64, rel: f64, what: &str) -> f64 {
    let gpu = gpu as f64;
    let straddles = (unflushed - ATTENUATION_FLUSH).abs() <= rel * unflushed;
    if straddles && (gpu == 0.0 || twin == 0.0) {
        assert!(gpu == 0.0 || (gpu - unflushed).abs() <= rel * unflushed, "{what}: GPU {gpu} at the flush threshold");
        return 0.0;
    }
    let e = (gpu - twin).abs();
    assert!(e <= rel * twin, "{what}: GPU {gpu}, twin {twin}, |Δ| {e:e} > {:e}", rel * twin);
    if twin > 0.0 {
        e / twin / EPS
    } else {
        0.0
    }
}

/// A texel holding one volume from `min_z` to `max_z` with accumulated density `a`.
fn texel(min_z: f32, max_z: f32, a: f32) -> [f32; 4] {
    [min_z, 1.0 - max_z, 0.0, a]
}

const EMPTY: [f32; 4] = [1.0, 1.0, 0.0, 0.0];

#[test]
fn empty_min_max_texel_gives_attenuation_one() {
    let zs = [0.0f32, 0.25, 0.5, 0.999, 1.0, 2.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let records: Vec<Record> = zs.iter().map(|&z| Record { texel: EMPTY, particle_z: z, ..Default::default() }).collect();
    let got = run_checked(&records);
    for (z, out) in zs.iter().zip(&got) {
        assert_eq!(out.attenuation, 1.0, "GPU, z = {z}");
        assert_eq!(out.receiver, 1.0, "GPU receiver");
        assert_eq!(attenuation_f64(EMPTY.map(|x| x as f64), *z as f64), 1.0, "twin, z = {z}");
    }
    assert_eq!(receiver_attenuation_f64(EMPTY.map(|x| x as f64)), 1.0);
}

#[test]
fn single_sprite_thickness_and_attenuation() {
    // One sprite from light depth 0.25 to 0.5 with density 2 (A = 0.5): thickness 0.25.
    let tx = texel(0.25, 0.5, 0.5);
    let zs = [0.1f32, 0.25, 0.3125, 0.375, 0.5, 0.9];
    let expected_tau = [0.0, 0.0, 0.125, 0.25, 0.5, 0.5];
    let records: Vec<Record> = zs.iter().map(|&z| Record { texel: tx, particle_z: z, ..Default::default() }).collect();
    let got = run_checked(&records);
    let t64 = tx.map(|x| x as f64);
    for ((&z, &tau), out) in zs.iter().zip(&expected_tau).zip(&got) {
        let want = (-tau as f64).exp();
        // The twin is exact here (every step representable) …
        assert_eq!(attenuation_f64(t64, z as f64), want, "twin at z = {z}");
        // … and the GPU within the attenuation bound; in front of the volume exactly 1.
        let (unflushed, rel) = attenuation_tolerance(t64, Some(z as f64));
        assert_eq!(unflushed, want);
        if tau == 0.0 {
            assert_eq!(out.attenuation, 1.0, "GPU in front, z = {z}");
        } else {
            assert_attenuation(out.attenuation, want, want, rel, &format!("GPU at z = {z}"));
        }
        let (unflushed, rel) = attenuation_tolerance(t64, None);
        assert_eq!(receiver_attenuation_f64(t64), (-0.5f64).exp());
        assert_attenuation(out.receiver, unflushed, unflushed, rel, "GPU receiver");
    }
}

/// Texels a blend could produce, and ones it should not but shading must survive.
fn adversarial_texels() -> Vec<[f32; 4]> {
    vec![
        [0.5, 0.5, 0.0, 2.0],                  // A > 0, thickness 0
        [0.8, 0.5, 0.0, 2.0],                  // negative thickness (max 0.5 < min 0.8)
        [1.0, 1.0, 0.0, 5.0],                  // A > 0 in a cleared texel
        [0.5, 0.499_999_9, 0.0, 1.0],          // thickness 1e-7 ≤ ε
        [0.5, 0.5 - 2.0 * THICKNESS_EPSILON as f32, 0.0, 1e-30], // tiny density
        [0.1, 0.1, 0.0, 1e30],                 // huge density
        [0.1, 0.1, 0.0, f32::MAX],
        [0.1, 0.1, 0.0, f32::INFINITY],
        [0.1, 0.1, 0.0, -3.0],                 // negative accumulation
        [0.1, 0.1, 0.0, f32::NAN],
        [f32::NAN, 0.1, 0.0, 1.0],
        [0.1, f32::NAN, 0.0, 1.0],
        [f32::NEG_INFINITY, 0.1, 0.0, 1.0],    // infinite thickness
        [0.0, 0.0, 0.0, 9.70],                 // around the flush threshold 14 ln 2 ≈ 9.704
        [0.0, 0.0, 0.0, 9.71],
        [0.0, 0.0, 0.0, 87.5],                 // fp32 exp is subnormal
        [0.0, 0.0, 0.0, 110.0],                // … and 0
    ]
}

#[test]
fn attenuation_never_brightens_or_goes_subnormal() {
    let mut rng = Rng(0xa77e_2024);
    let mut texels = adversarial_texels();
    for _ in 0..500 {
        let (z0, z1) = (rng.next_f64() as f32, rng.next_f64() as f32);
        texels.push(texel(z0.min(z1), z0.max(z1), (40.0 * rng.next_f64()) as f32));
    }
    let zs = [-1.0f32, 0.0, 0.05, 0.3, 0.5, 0.7, 0.95, 1.0, 3.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
    let records: Vec<Record> = texels.iter().flat_map(|&t| zs.iter().map(move |&z| Record { texel: t, particle_z: z, ..Default::default() })).collect();
    let got = run_checked(&records);
    let flush = ATTENUATION_FLUSH as f32;
    let check = |a: f32, what: &str| {
        assert!((0.0..=1.0).contains(&a), "{what}: {a} outside [0, 1]");
        assert!(a == 0.0 || a >= flush, "{what}: {a} below the fp16 normal range, not flushed");
    };
    // The device's exp is only specified to 3 + 2|x| ulp, not to be monotonic: two optical
    // depths closer than that may come back in either order. Up to the flush (τ ≤ 9.71) that
    // is (3 + 2·9.71)ε each, so orderings are checked up to twice it.
    let order_slack = 1.0 + 2.0 * (3.0 + 2.0 * 9.71) * EPS;
    for (k, tx) in texels.iter().enumerate() {
        let t64 = tx.map(|x| x as f64);
        let outs = &got[k * zs.len()..(k + 1) * zs.len()];
        let receiver = outs[0].receiver;
        let mut previous = 1.0f32;
        for (&z, out) in zs.iter().zip(outs) {
            let what = format!("texel {tx:?} at z = {z}");
            check(out.attenuation, &what);
            check(out.receiver, &what);
            check(attenuation_f64(t64, z as f64) as f32, &format!("twin {what}"));
            assert_eq!(out.receiver.to_bits(), receiver.to_bits(), "{what}: receiver depends on z");
            let a = out.attenuation as f64;
            assert!(a * order_slack >= receiver as f64, "{what}: {a} < receiver {receiver}");
            if z.is_finite() && z >= 0.0 {
                assert!(a <= previous as f64 * order_slack, "{what}: brighter deeper");
                previous = out.attenuation;
            }
        }
        check(receiver_attenuation_f64(t64) as f32, &format!("twin receiver {tx:?}"));
    }
    // The flush boundary on the GPU, both sides.
    let at = |tx: [f32; 4]| got[texels.iter().position(|t| t.map(f32::to_bits) == tx.map(f32::to_bits)).unwrap() * zs.len()].receiver;
    assert!(at([0.0, 0.0, 0.0, 9.70]) >= flush);
    assert_eq!(at([0.0, 0.0, 0.0, 9.71]), 0.0);
    assert_eq!(at([0.0, 0.0, 0.0, 87.5]), 0.0);
    assert_eq!(at([0.1, 0.1, 0.0, f32::INFINITY]), 0.0);
    assert_eq!(at([0.5, 0.5, 0.0, 2.0]), 1.0, "no extent, no density");
    assert_eq!(at([0.8, 0.5, 0.0, 2.0]), 1.0);
    assert_eq!(transmittance_f64(9.71), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Soft particles

/// soft_fade's error against the twin, absolute. linear_depth = n/((1 − d) + d·(n/f)): n/f
/// 2.5ε, × d ½ε, 1 − d ½ε, their sum (both ≥ 0) ½ε, 3.5ε in the denominator, and the division
/// 2.5ε: 6ε of z. x = s·(z − z_p): s·(6ε·z + ½ε·|z − z_p|) from z and the subtraction, and ½ε
/// of x from the product; the saturate is 1-Lipschitz. Returns (depth relative, fade absolute).
fn soft_fade_tolerance(z: f64, particle_view_z: f64, scale: f64) -> (f64, f64) {
    let x = scale * (z - particle_view_z);
    (6.0 * EPS, scale * (6.0 * EPS * z + 0.5 * EPS * (z - particle_view_z).abs()) + 0.5 * EPS * x.abs())
}

#[test]
fn soft_particles_have_no_nan_at_sky_pixels_or_zero_scale() {
    let below_one = f32::from_bits(1.0f32.to_bits() - 1); // 1 − 2^-24
    let r = |scene_d: f32, particle_view_z: f32, near: f32, far: f32, scale: f32| Record { scene_d, particle_view_z, near, far, scale, ..Default::default() };
    let cases = vec![
        // Sky and far plane: nothing behind the particle.
        (r(1.0, 0.5, 0.1, 100.0, 2.0), Some(1.0)),
        (r(1.0, 1e9, 0.1, 100.0, 2.0), Some(1.0)),
        (r(1.0, f32::INFINITY, 0.1, 100.0, 2.0), Some(1.0)),
        (r(1.5, 0.5, 0.1, 100.0, 2.0), Some(1.0)),
        (r(f32::NAN, 0.5, 0.1, 100.0, 2.0), Some(1.0)),
        // Just below the far plane: finite, linearised, and fading.
        (r(below_one, 99.7, 0.1, 100.0, 2.0), None),
        (r(below_one, 99.99, 0.1, 100.0, 100.0), None),
        // Soft fading off.
        (r(0.5, 0.2, 0.1, 100.0, 0.0), Some(1.0)),
        (r(0.5, 0.2, 0.1, 100.0, -0.0), Some(1.0)),
        (r(0.5, 0.2, 0.1, 100.0, -1.0), Some(1.0)),
        (r(0.5, 0.2, 0.1, 100.0, f32::NAN), Some(1.0)),
        (r(0.5, 0.2, 0.1, 100.0, f32::INFINITY), Some(1.0)),
        // The largest finite scale: 0.1 units of depth overflow the product to +Inf → 1 …
        (r(0.5, 0.1, 0.1, 100.0, f32::MAX), Some(1.0)),
        // … and a particle behind the scene (z ≈ 0.1998) to −Inf → 0.
        (r(0.5, 0.2, 0.1, 100.0, f32::MAX), Some(0.0)),
        // near = far, and planes that cannot be linearised.
        (r(0.3, 4.5, 5.0, 5.0, 1.0), None),
        (r(0.5, 0.2, 0.0, 0.0, 1.0), Some(1.0)),
        (r(0.5, 0.2, 0.0, 10.0, 1.0), Some(1.0)),
        (r(0.5, 0.2, -1.0, 10.0, 1.0), Some(1.0)),
        (r(0.5, 0.2, 10.0, 1.0, 1.0), Some(1.0)),
        (r(0.5, 0.2, 0.1, f32::INFINITY, 1.0), Some(1.0)),
        (r(0.5, 0.2, f32::NAN, 10.0, 1.0), Some(1.0)),
        // Odd particle depths and scene depths.
        (r(0.5, f32::NAN, 0.1, 100.0, 1.0), Some(1.0)),
        (r(0.5, f32::INFINITY, 0.1, 100.0, 1.0), Some(0.0)),
        (r(0.5, f32::NEG_INFINITY, 0.1, 100.0, 1.0), Some(1.0)),
        (r(0.0, 0.1, 0.1, 100.0, 1.0), Some(0.0)),
        (r(-0.5, 0.05, 0.1, 100.0, 10.0), None),
        (r(f32::NEG_INFINITY, 0.05, 0.1, 100.0, 10.0), None),
    ];
    let records: Vec<Record> = cases.iter().map(|(rec, _)| rec.clone()).collect();
    let got = run_checked(&records);
    for ((rec, exact), out) in cases.iter().zip(&got) {
        let (d, pz, n, f, s) = (rec.scene_d as f64, rec.particle_view_z as f64, rec.near as f64, rec.far as f64, rec.scale as f64);
        let twin = soft_fade_f64(d, pz, n, f, s);
        let what = format!("d {d}, z_p {pz}, planes {n}..{f}, scale {s}");
        assert!((0.0..=1.0).contains(&out.fade), "{what}: GPU fade {}", out.fade);
        assert!((0.0..=1.0).contains(&twin), "{what}: twin fade {twin}");
        assert!(!out.linear_depth.is_nan() && !linear_depth_f64(d, n, f).is_nan(), "{what}: NaN depth");
        match exact {
            Some(v) => {
                assert_eq!(out.fade as f64, *v, "{what}: GPU");
                assert_eq!(twin, *v, "{what}: twin");
            }
            None => {
                let z = linear_depth_f64(d, n, f);
                assert!(z.is_finite() && z > 0.0, "{what}: depth {z}");
                let (depth_rel, fade_abs) = soft_fade_tolerance(z, pz, s);
                assert!((out.linear_depth as f64 - z).abs() <= depth_rel * z, "{what}: GPU depth {}, twin {z}", out.linear_depth);
                assert!((out.fade as f64 - twin).abs() <= fade_abs, "{what}: GPU fade {}, twin {twin}", out.fade);
            }
        }
    }
    // The just-below-far case really fades (its twin is neither 0 nor 1).
    for (pz, scale) in [(99.7f32, 2.0f32), (99.99, 100.0)] {
        let twin = soft_fade_f64(below_one as f64, pz as f64, 0.1f32 as f64, 100.0, scale as f64);
        assert!(twin > 0.0 && twin < 1.0, "z_p {pz}: {twin}");
    }
}

// ---------------------------------------------------------------------------------------------
// Twin agreement over random inputs

/// The largest |polynomial coefficient| sum (times its constant) of a basis function in each
/// band, over the unit sphere: Y00; K1; K2_Z·(3 + 1); K3_0·(5 + 3).
const BAND_SCALE: [f64; 4] = [0.282_094_79, 0.488_602_51, 4.0 * 0.315_391_57, 8.0 * 0.373_176_33];

/// hg_ambient's error against the twin per channel, absolute. Each Y_i: at most l + 3
/// roundings of partial values bounded by the band's coefficient sum S_l, and the GPU's own
/// normalisation of toward_viewer (dot ½·3ε, inversesqrt 2ε, the product ½ε: 3.5ε per
/// component), which moves a degree-l monomial by l·3.5ε of S_l: (4.5l + 3)ε·S_l per
/// |c_i|·|g|^l. Then g^l (one rounding per power beyond the first), × Y, × c (½ε each), and
/// the running sum of n terms (½ε of Σ|terms| per addition).
fn ambient_tolerance(g: f64, coeffs: &[[f64; 3]], toward_viewer: [f64; 3]) -> [f64; 3] {
    let g = clamp_g(g);
    let len = toward_viewer.iter().map(|v| v * v).sum::<f64>().sqrt();
    let d = toward_viewer.map(|v| -v / len);
    let order = (coeffs.len() as f64).sqrt().ceil() as usize;
    let y = eval_basis(order, d);
    std::array::from_fn(|k| {
        let (mut basis, mut terms) = (0.0, 0.0);
        for (i, c) in coeffs.iter().enumerate() {
            let l = band_of(i);
            let gl = g.abs().powi(l as i32);
            basis += c[k].abs() * gl * (4.5 * l as f64 + 3.0) * EPS * BAND_SCALE[l];
            let t = (c[k] * gl * y[i]).abs();
            terms += t * (0.5 * l.saturating_sub(1) as f64 + 1.0) * EPS;
            terms += t * 0.5 * coeffs.len() as f64 * EPS;
        }
        basis + terms
    })
}

#[test]
fn gpu_phase_attenuation_soft_fade_and_ambient_match_the_f64_twins() {
    let mut rng = Rng(0x7a1c_0de5);
    let mut records = Vec::new();
    for k in 0..4000 {
        let mut rec = Record { g: (1.2 * rng.signed()) as f32, cos_theta: rng.signed() as f32, ..Default::default() };
        // A texel with thickness ≥ 2ε (so that f32 rounding cannot cross ε), or an empty one.
        if k % 10 != 0 {
            let (z0, t) = (0.9 * rng.next_f64(), 2.0 * THICKNESS_EPSILON + 0.5 * rng.next_f64());
            let z1 = (z0 + t).min(1.0);
            let tx = texel(z0 as f32, z1 as f32, (12.0 * rng.next_f64()) as f32);
            if (1.0 - tx[1] as f64) - tx[0] as f64 >= 2.0 * THICKNESS_EPSILON {
                rec.texel = tx;
            }
        }
        rec.particle_z = (1.1 * rng.next_f64() - 0.05) as f32;
        let near = 0.01 + rng.next_f64();
        let far = near * (1.0 + 1e4 * rng.next_f64() * rng.next_f64());
        rec.near = near as f32;
        rec.far = far as f32;
        rec.scene_d = rng.next_f64() as f32;
        let z = linear_depth_f64(rec.scene_d as f64, rec.near as f64, rec.far as f64);
        rec.particle_view_z = (z * (0.5 + 0.6 * rng.next_f64())) as f32;
        rec.scale = (0.01 + 10.0 * rng.next_f64() * rng.next_f64()) as f32;
        rec.viewer = rng.unit().map(|x| x as f32);
        rec.coeffs = (rng.next_f64() * 17.0) as i32;
        rec.sh = std::array::from_fn(|_| [rng.signed() as f32, rng.signed() as f32, rng.signed() as f32]);
        records.push(rec);
    }
    let got = run_checked(&records);
    let (mut worst_hg, mut worst_att, mut worst_fade, mut worst_ambient) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (k, (rec, out)) in records.iter().zip(&got).enumerate() {
        let what = format!("record {k}: {rec:?}");
        // hg_phase, relative.
        let hg = hg_f64(rec.g as f64, rec.cos_theta as f64);
        let rel = (out.hg as f64 / hg - 1.0).abs();
        worst_hg = worst_hg.max(rel / EPS);
        assert!(rel <= HG_TOLERANCE, "{what}: hg GPU {}, twin {hg} ({:.1} ε)", out.hg, rel / EPS);
        // Attenuation, relative to the unflushed value.
        let t64 = rec.texel_f64();
        let empty = rec.texel == EMPTY;
        if empty {
            assert_eq!((out.attenuation, out.receiver), (1.0, 1.0), "{what}");
        } else {
            let (unflushed, rel) = attenuation_tolerance(t64, Some(rec.particle_z as f64));
            let twin = attenuation_f64(t64, rec.particle_z as f64);
            worst_att = worst_att.max(assert_attenuation(out.attenuation, twin, unflushed, rel, &what));
            let (unflushed, rel) = attenuation_tolerance(t64, None);
            let twin = receiver_attenuation_f64(t64);
            worst_att = worst_att.max(assert_attenuation(out.receiver, twin, unflushed, rel, &format!("{what} (receiver)")));
        }
        // Soft fade, absolute; linear depth, relative.
        let (d, pz, n, f, s) = (rec.scene_d as f64, rec.particle_view_z as f64, rec.near as f64, rec.far as f64, rec.scale as f64);
        let z = linear_depth_f64(d, n, f);
        let (depth_rel, fade_abs) = soft_fade_tolerance(z, pz, s);
        assert!((out.linear_depth as f64 - z).abs() <= depth_rel * z, "{what}: depth GPU {}, twin {z}", out.linear_depth);
        let fade = soft_fade_f64(d, pz, n, f, s);
        let e = (out.fade as f64 - fade).abs();
        worst_fade = worst_fade.max(e / fade_abs);
        assert!(e <= fade_abs, "{what}: fade GPU {}, twin {fade}", out.fade);
        // Ambient, absolute per channel.
        let coeffs = rec.sh_f64();
        let viewer = rec.viewer.map(|x| x as f64);
        let want = hg_ambient_f64(rec.g as f64, &coeffs, viewer);
        let tol = ambient_tolerance(rec.g as f64, &coeffs, viewer);
        for ch in 0..3 {
            let e = (out.ambient[ch] as f64 - want[ch]).abs();
            if tol[ch] > 0.0 {
                worst_ambient = worst_ambient.max(e / tol[ch]);
            }
            assert!(e <= tol[ch], "{what}: ambient[{ch}] GPU {}, twin {}, tolerance {:e}", out.ambient[ch], want[ch], tol[ch]);
        }
    }
    eprintln!(
        "twins: hg worst {worst_hg:.2} ε (bound {:.0}); attenuation worst {worst_att:.2} ε relative; fade and ambient worst {worst_fade:.3} and {worst_ambient:.3} of their bounds",
        HG_TOLERANCE / EPS
    );
    // G_MAX is the f32 the shader clamps to.
    assert_eq!(G_MAX as f32, 0.99f32);
}
