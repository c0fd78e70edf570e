//! The tone map's GPU passes against each other and against their f64 CPU twins, under
//! validation (synchronization validation included): the histogram (scatter = compute exactly;
//! both against the twin), Ward's LUT, the per-pixel tone map, temporal adaptation, and the
//! hard cases of reference/techniques.md §C, each end to end on the GPU.
mod support;
use ash::vk;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::scene::ToneOperator;
use whiteout_engine::techniques::tonemap::histogram::{histogram_f64, compare_with_twin, BinLayout, HistogramPath};
use whiteout_engine::techniques::tonemap::run::{upload_rgba, RunnerOptions, ToneRun, ToneRunner};
use whiteout_engine::techniques::tonemap::ward::{adapt_f64, peaky_image, ward_f64, AdaptState, Fallback, WardLoop};
use whiteout_engine::techniques::tonemap::{tonemap_pixel_f64, ShotTone, Tonemap};

const F16: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const F32: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

fn ctx() -> Context {
    // Validation messages are logged as they are counted: RUST_LOG=warn shows them.
    let _ = env_logger::builder().is_test(true).try_init();
    Context::new(&ContextDesc { validation: true, device: None }).unwrap()
}

use whiteout_engine::rng::XorShift64 as Rng;

/// Log-uniform luminance over 2^[lo, hi] with random hues, and a sprinkling of the values a
/// renderer must survive: black, negative, NaN, ±Inf.
fn random_image(seed: u64, n: usize, lo: f64, hi: f64) -> Vec<[f32; 4]> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let pick = r.next_f64();
            if pick < 0.01 {
                return [0.0, 0.0, 0.0, 1.0];
            }
            if pick < 0.015 {
                return [f32::NAN, 1.0, 1.0, 1.0];
            }
            if pick < 0.02 {
                return [1.0, f32::INFINITY, 1.0, 1.0];
            }
            if pick < 0.025 {
                return [-1.0, -2.0, 0.5, 1.0];
            }
            let l = (lo + (hi - lo) * r.next_f64()).exp2();
            let tint = [0.5 + r.next_f64(), 0.5 + r.next_f64(), 0.5 + r.next_f64()];
            [(l * tint[0]) as f32, (l * tint[1]) as f32, (l * tint[2]) as f32, 1.0]
        })
        .collect()
}

/// The pixels as the GPU sees them: through the image format's rounding.
fn as_stored(format: vk::Format, px: &[[f32; 4]]) -> Vec<[f64; 3]> {
    px.iter()
        .map(|p| {
            let q = |v: f32| if format == F16 { half::f16::from_f32(v).to_f64() } else { v as f64 };
            [q(p[0]), q(p[1]), q(p[2])]
        })
        .collect()
}

fn shot(operator: ToneOperator) -> ShotTone {
    ShotTone::for_image(operator, 0.0, 100.0)
}

fn tonemap(ctx: &Context, layout: BinLayout, shots: Vec<ShotTone>) -> Tonemap {
    Tonemap::with_layout(ctx, layout, HistogramPath::Scatter, shots).unwrap()
}

fn first_frame() -> FrameParams {
    FrameParams { width: 0, height: 0, reset: true, ..Default::default() }
}

/// One run of `px` through a fresh tone map.
fn run_once(ctx: &Context, tone: &Tonemap, w: u32, h: u32, format: vk::Format, px: &[[f32; 4]], opts: RunnerOptions) -> ToneRun {
    let image = upload_rgba(ctx, w, h, format, px).unwrap();
    let mut runner = ToneRunner::new(ctx, tone, w, h, format, opts).unwrap();
    let run = runner.run(ctx, &image, &first_frame()).unwrap();
    runner.destroy(ctx);
    image.destroy(ctx);
    run
}

#[test]
fn scatter_and_compute_histograms_are_identical_and_match_the_f64_twin() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let tone = tonemap(&ctx, layout, vec![shot(ToneOperator::Ward)]);
    assert_eq!(tone.histogram.path, HistogramPath::Scatter, "lavapipe blends R32_SFLOAT");
    let (w, h) = (193u32, 67u32);
    for seed in [1u64, 7, 1234567] {
        let px = random_image(seed, (w * h) as usize, -16.0, 24.0);
        let scatter = run_once(&ctx, &tone, w, h, F16, &px, RunnerOptions { path: Some(HistogramPath::Scatter), ..Default::default() });
        let compute = run_once(&ctx, &tone, w, h, F16, &px, RunnerOptions { path: Some(HistogramPath::Compute), ..Default::default() });
        assert_eq!(scatter.counts, compute.counts, "seed {seed}: the two GPU paths differ");
        assert_eq!(scatter.counts.iter().sum::<u64>(), (w * h) as u64);
        let cpu = histogram_f64(&layout, as_stored(F16, &px).into_iter());
        compare_with_twin(&scatter.counts, &cpu).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(scatter.counts[0] > 0, "NaN, Inf, negative and black pixels go to underflow");
    }
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}

/// Bin indices against an f64 `floor` of the log2 luminance, which shares nothing with the
/// uploaded f32 edge table: random grey pixels placed inside their bins, at least 2 % of a bin
/// from either edge (0.005 stops at 128 bins over 32; the f32 luminance and edge roundings
/// move a value by under 1e-6 stops), on both GPU paths.
#[test]
fn histogram_bins_match_an_f64_floor_of_log2_luminance_away_from_edges() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let tone = tonemap(&ctx, layout, vec![shot(ToneOperator::Ward)]);
    let (w, h) = (211u32, 97u32);
    let mut rng = Rng(0xA5A5_1234);
    let (lo, width) = (layout.log2_min as f64, layout.width());
    let log2s: Vec<f64> = (0..w * h)
        .map(|_| {
            let bin = (rng.next_f64() * layout.bins as f64).floor();
            lo + (bin + 0.02 + 0.96 * rng.next_f64()) * width
        })
        .collect();
    let px: Vec<[f32; 4]> = log2s.iter().map(|&l| { let v = l.exp2() as f32; [v, v, v, 1.0] }).collect();
    let mut want = vec![0u64; layout.bins as usize + 1];
    for &l in &log2s {
        // Regular bin k ≥ 1 covers [lo + (k−1)·w, lo + k·w).
        want[((l - lo) / width).floor() as usize + 1] += 1;
    }
    for path in [HistogramPath::Scatter, HistogramPath::Compute] {
        let run = run_once(&ctx, &tone, w, h, F32, &px, RunnerOptions { path: Some(path), ..Default::default() });
        let off: Vec<(usize, u64, u64)> = run.counts.iter().zip(&want).enumerate().filter(|(_, (g, c))| g != c).map(|(k, (g, c))| (k, *g, *c)).collect();
        assert!(off.is_empty(), "{path:?}: bins (k, GPU, f64 floor) differ: {off:?}");
    }
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}

#[test]
fn the_histogram_counts_every_pixel_of_an_8k_frame_in_one_bin() {
    // 7680 × 4320 = 33,177,600 pixels in one bin: twice what an R32F counter holds exactly.
    let ctx = ctx();
    let layout = BinLayout::default();
    let tone = tonemap(&ctx, layout, vec![shot(ToneOperator::Ward)]);
    let (w, h) = (7680u32, 4320u32);
    let px = vec![[1.0f32, 1.0, 1.0, 1.0]; (w * h) as usize];
    // 1.0 lies on an edge (2^0): the twin calls it near, but the f32 weights sum to exactly 1.0
    // in either association, so the GPU's luminance is exactly 1.0 and `≥` puts it in the
    // upper bin, as the twin's f64 luminance (also exactly 1.0) does.
    let expect_bin = layout.bin_of_f64([1.0; 3]);
    for path in [HistogramPath::Scatter, HistogramPath::Compute] {
        let run = run_once(&ctx, &tone, w, h, F16, &px, RunnerOptions { path: Some(path), ..Default::default() });
        assert_eq!(run.counts[expect_bin], (w * h) as u64, "{path:?}");
        assert_eq!(run.counts.iter().sum::<u64>(), (w * h) as u64, "{path:?}");
    }
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}

/// Ward's GPU map in f32 against the f64 twin. Per trimming pass the CDF is an f32 sum of at
/// most `bins` terms (relative error ≤ bins·u) and each ceiling comes from a few f32
/// transcendentals (≤ 16 ulp together); the passes add up, and the map is exp of
/// ln Ldmin + cf·ln(Ldmax/Ldmin), so ln Ld moves by ln(32) times the CDF error.
fn ward_tolerance(bins: u32, iterations: u32) -> f64 {
    let u = f32::EPSILON as f64 / 2.0;
    32f64.ln() * (iterations as f64 + 1.0) * (bins as f64 + 16.0) * u
}

fn check_ward_against_twin(run: &ToneRun, layout: &BinLayout, s: &ShotTone, label: &str) {
    let cpu = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
    assert_eq!(run.state.iterations, cpu.iterations, "{label}: iterations");
    let fallback = if cpu.fallback == Fallback::Linear { 1 } else { 0 };
    assert_eq!(run.state.fallback, fallback, "{label}: fallback");
    let tol = ward_tolerance(layout.bins, cpu.iterations);
    // The derived tolerance alone (an extra 1e-6/c floor it once had was never needed: every
    // bin of every case here passed without it). Printed: the worst error / tolerance.
    let mut worst = 0.0f64;
    for (k, (&g, &c)) in run.state.frame_lut.iter().zip(&cpu.lut).enumerate() {
        let err = (g as f64 - c).abs() / c.max(1e-6);
        worst = worst.max(err / tol);
        assert!(err <= tol, "{label}: bin {}: GPU {g} vs CPU {c} (relative {err:.2e} > {tol:.2e})", k + 1);
    }
    let e = (run.state.frame_exposure as f64 - cpu.exposure).abs() / cpu.exposure;
    eprintln!("{label}: worst relative error / tolerance {worst:.3} (map), {:.3} (exposure)", e / tol);
    assert!(e <= tol, "{label}: exposure GPU {} vs CPU {} ({e:.2e})", run.state.frame_exposure, cpu.exposure);
}

#[test]
fn ward_on_the_gpu_matches_the_f64_twin() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let s = shot(ToneOperator::Ward);
    let tone = tonemap(&ctx, layout, vec![s]);
    let (w, h) = (160u32, 90u32);
    for (seed, lo, hi) in [(3u64, -10.0, 16.0), (99, -4.0, 12.0), (5, -12.0, 19.0)] {
        let px = random_image(seed, (w * h) as usize, lo, hi);
        let run = run_once(&ctx, &tone, w, h, F32, &px, RunnerOptions::default());
        let cpu = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
        assert_eq!(cpu.fallback, Fallback::None, "seed {seed}: a wide image is compressed, not linear");
        check_ward_against_twin(&run, &layout, &s, &format!("seed {seed}"));
    }
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}

fn monotonic(v: &[f32]) -> bool {
    v.windows(2).all(|w| w[1] >= w[0])
}

/// The hard cases, end to end: the loop ends within 40 passes, the image and LUT hold no NaN
/// or Inf, the map is monotonic, and the GPU agrees with the twin.
fn hard_case(ctx: &Context, name: &str, px: Vec<[f32; 4]>, w: u32, h: u32, expect: Fallback) {
    let layout = BinLayout::default();
    let s = shot(ToneOperator::WardCurve);
    let tone = tonemap(ctx, layout, vec![s]);
    let run = run_once(ctx, &tone, w, h, F32, &px, RunnerOptions::default());
    assert!(run.state.iterations <= 40, "{name}: {} iterations", run.state.iterations);
    assert!(run.display.iter().flatten().all(|v| v.is_finite() && (0.0..=1.0).contains(v)), "{name}: display values outside [0, 1]");
    assert!(run.state.lut.iter().chain(&run.state.frame_lut).all(|v| v.is_finite()), "{name}: non-finite LUT");
    assert!(run.state.exposure.is_finite() && run.state.exposure > 0.0, "{name}: exposure {}", run.state.exposure);
    assert!(monotonic(&run.state.frame_lut), "{name}: the map is not monotonic");
    assert_eq!(run.counts.iter().sum::<u64>(), (w * h) as u64, "{name}: counts");
    let cpu = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
    assert_eq!(cpu.fallback, expect, "{name}: the twin's fallback");
    check_ward_against_twin(&run, &layout, &s, name);
    tone.destroy(ctx);
}

#[test]
fn hard_case_all_black() {
    let ctx = ctx();
    hard_case(&ctx, "all black", vec![[0.0, 0.0, 0.0, 1.0]; 64 * 64], 64, 64, Fallback::Linear);
    support::finish_clean(ctx);
}

#[test]
fn hard_case_all_one_value() {
    let ctx = ctx();
    hard_case(&ctx, "one value", vec![[0.7, 0.7, 0.7, 1.0]; 64 * 64], 64, 64, Fallback::Linear);
    support::finish_clean(ctx);
}

#[test]
fn hard_case_one_sun_pixel_over_200000_at_one() {
    let ctx = ctx();
    let (w, h) = (401u32, 499u32); // 200,099 pixels
    let mut px = vec![[1.0f32, 1.0, 1.0, 1.0]; (w * h) as usize];
    px[12345] = [1e9, 1e9, 1e9, 1.0];
    hard_case(&ctx, "sun outlier", px, w, h, Fallback::Linear);
    support::finish_clean(ctx);
}

#[test]
fn hard_case_nan_and_inf_pixels() {
    let ctx = ctx();
    let mut px = random_image(11, 96 * 96, -6.0, 14.0);
    for (i, p) in px.iter_mut().enumerate().filter(|(i, _)| i % 7 == 0) {
        *p = if i % 2 == 0 { [f32::NAN; 4] } else { [f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1.0] };
    }
    hard_case(&ctx, "NaN and Inf", px, 96, 96, Fallback::None);
    support::finish_clean(ctx);
}

#[test]
fn hard_case_values_above_fp16_max() {
    let ctx = ctx();
    let px: Vec<[f32; 4]> = random_image(12, 96 * 96, 14.0, 19.5).into_iter().map(|p| [p[0] * 2.0, p[1] * 2.0, p[2] * 2.0, 1.0]).collect();
    assert!(px.iter().filter(|p| p[0] > 65504.0).count() > 1000);
    // About 7 stops (5.5 of luminance, 1.6 of tint) against the display's 5: compressed.
    hard_case(&ctx, "above 65504", px, 96, 96, Fallback::None);
    support::finish_clean(ctx);
}

#[test]
fn hard_case_range_that_already_fits_the_display() {
    let ctx = ctx();
    hard_case(&ctx, "fits", random_image(13, 96 * 96, 0.0, 3.0), 96, 96, Fallback::Linear);
    support::finish_clean(ctx);
}

/// Ward's hard case: peaky images (most pixels in two adjacent bins, a thin tail), through
/// both trimming loops on the GPU against the twin. The strict loop's final map keeps within
/// 1.05 of its ceiling; Radiance's overshoots it (techniques.md §C).
#[test]
fn hard_case_peaky_histograms_under_both_ward_loops() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let (w, h) = (200u32, 100u32);
    let mut radiance_worst: f64 = 0.0;
    for (k, fraction, span) in [(64usize, 0.9, 16.0), (40, 0.75, 24.0), (70, 0.97, 30.0)] {
        let lum = peaky_image((w * h) as usize, layout.centre_log2(k), layout.width(), fraction, span, 7 + k as u64);
        let px: Vec<[f32; 4]> = lum.iter().map(|&l| [l, l, l, 1.0]).collect();
        for ward_loop in [WardLoop::Strict, WardLoop::Radiance] {
            let mut s = shot(ToneOperator::Ward);
            s.ward.ward_loop = ward_loop;
            let tone = tonemap(&ctx, layout, vec![s]);
            let run = run_once(&ctx, &tone, w, h, F32, &px, RunnerOptions::default());
            let label = format!("{ward_loop:?}, {fraction} in bins {k}-{}, {span} stops", k + 1);
            assert!(run.state.iterations <= 40, "{label}: {} passes", run.state.iterations);
            assert!(monotonic(&run.state.frame_lut) && run.state.frame_lut.iter().all(|v| v.is_finite()), "{label}: map");
            check_ward_against_twin(&run, &layout, &s, &label);
            let cpu = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
            let excess = cpu.ceiling_excess.unwrap_or_else(|| panic!("{label}: fell back to linear"));
            eprintln!("{label}: {} passes, ceiling excess {excess:.4}", cpu.iterations);
            match ward_loop {
                WardLoop::Strict => assert!(excess <= 1.05, "{label}: final slope / ceiling {excess}"),
                WardLoop::Radiance => radiance_worst = radiance_worst.max(excess),
            }
            tone.destroy(&ctx);
        }
    }
    assert!(radiance_worst > 1.5, "Radiance's loop no longer overshoots on peaky images: {radiance_worst}");
    support::finish_clean(ctx);
}

/// The tone map writes float16: a full fp16 ulp at values in [0.5, 1] is 2^−11 (rounding mode
/// is the implementation's); f32 evaluation of the curve root, log2 (2^−21 absolute near 1,
/// times 1/w = 4 bins per stop) and the colour ratio add < 1e-5.
const DISPLAY_TOL: f64 = 1.0 / 2048.0 + 1e-5;

#[test]
fn the_tonemap_pass_matches_its_f64_twin_in_every_mode() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let (w, h) = (64u32, 48u32);
    let px = random_image(21, (w * h) as usize, -8.0, 10.0);
    let stored = as_stored(F16, &px);
    let mut lut_shot = shot(ToneOperator::Curve);
    lut_shot.lut_size = 64;
    let mut graded = shot(ToneOperator::WardCurve);
    graded.saturation = 0.6;
    graded.vignette = 0.5;
    graded.exposure_scale = 1.5;
    for (label, s) in [("curve", shot(ToneOperator::Curve)), ("curve LUT", lut_shot), ("ward", shot(ToneOperator::Ward)), ("ward+curve", graded)] {
        let tone = tonemap(&ctx, layout, vec![s]);
        let run = run_once(&ctx, &tone, w, h, F16, &px, RunnerOptions::default());
        let ward_lut: Vec<f64> = run.state.lut.iter().map(|&v| v as f64).collect();
        let curve_lut = (s.lut_size > 0).then(|| s.curve.bake_lut(s.lut_size as usize));
        let mut worst = 0.0f64;
        for (i, rgb) in stored.iter().enumerate() {
            let (x, y) = (i as u32 % w, i as u32 / w);
            let uv = [(x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64];
            let want = tonemap_pixel_f64(*rgb, &s, &layout, &ward_lut, curve_lut.as_deref(), uv);
            for c in 0..3 {
                worst = worst.max((run.display[i][c] as f64 - want[c]).abs());
            }
        }
        assert!(worst <= DISPLAY_TOL, "{label}: worst difference {worst:.2e} > {DISPLAY_TOL:.2e}");
        tone.destroy(&ctx);
    }
    support::finish_clean(ctx);
}

#[test]
fn adaptation_survives_a_nan_frame_and_resets_on_a_cut() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let s = shot(ToneOperator::Ward);
    let tone = tonemap(&ctx, layout, vec![s]);
    let (w, h) = (64u32, 64u32);
    let dark = upload_rgba(&ctx, w, h, F32, &random_image(31, (w * h) as usize, -10.0, 2.0)).unwrap();
    let bright = upload_rgba(&ctx, w, h, F32, &random_image(32, (w * h) as usize, 2.0, 18.0)).unwrap();
    let poison = upload_rgba(&ctx, w, h, F32, &vec![[f32::NAN, f32::INFINITY, f32::NAN, 1.0]; (w * h) as usize]).unwrap();
    let mut runner = ToneRunner::new(&ctx, &tone, w, h, F32, RunnerOptions::default()).unwrap();
    let step = |reset: bool| FrameParams { reset, dt: 1.0 / 30.0, ..Default::default() };
    let mut cpu = AdaptState::default();
    let twin = |cpu: &mut AdaptState, run: &ToneRun, reset: bool| {
        let frame = ward_f64(&run.counts, layout.log2_min as f64, layout.log2_max as f64, &s.ward);
        adapt_f64(cpu, &frame, reset, s.adapt_up as f64, s.adapt_down as f64, 1.0 / 30.0);
    };
    let a = runner.run(&ctx, &dark, &step(true)).unwrap();
    twin(&mut cpu, &a, true);
    assert_eq!(a.state.lut, a.state.frame_lut, "a reset takes the frame's map");
    let p = runner.run(&ctx, &poison, &step(false)).unwrap();
    twin(&mut cpu, &p, false);
    assert!(p.state.lut.iter().all(|v| v.is_finite()) && p.state.exposure.is_finite(), "the NaN frame reached the state");
    let b = runner.run(&ctx, &bright, &step(false)).unwrap();
    twin(&mut cpu, &b, false);
    assert!(b.state.lut.iter().all(|v| v.is_finite()));
    assert_ne!(b.state.lut, b.state.frame_lut, "without a cut, the map adapts instead of jumping");
    // The adapted LUT is frame a's map (copied on the reset), stepped towards the poison frame's
    // map (its histogram is all underflow: the linear map, exp2 of each bin centre, exact
    // inputs, within the exp2 error below) and then towards frame b's. Ward's maps are within
    // `ward_tolerance` (relative). One step, ŷ = ĉ + (t̂ − ĉ)·a in log2, then exp2, with
    // c, t, y ∈ [−l, 0] (l: the largest |log2| of any LUT value in play): the inputs' relative
    // errors ρ_c, ρ_t enter as (1 − a)ρ_c + aρ_t ≤ max(ρ_c, ρ_t) (which also covers the clamp
    // to [min, max] of the inputs); log2 adds its error e_log to ĉ and t̂ (3 ULP, or 2^-21
    // absolute on [0.5, 2]: Vulkan's table); the factor a = 1 − exp(−speed·dt) is off by Δa
    // (dt rounded to f32 and the product: 2u·x in x = speed·dt; exp: 3 + 2x ULP of e^−x; the
    // difference: u·a), times |t − c| ≤ l; the difference, the product and the sum round
    // (u·l each); exp2 adds 3 + 2|y| ULP. In log2 units an error moves ln(out) by ln 2 times
    // it. Where t̂ − ĉ and t − c differ in sign, the GPU steps by the other factor, which
    // moves y by |up − down|·|t − c| ≤ |up − down|·(|Δt| + |Δc|). One ULP is at most 2u.
    let tol = {
        let (u, ln2) = (f32::EPSILON as f64 / 2.0, std::f64::consts::LN_2);
        let luts = [&a.state.lut, &a.state.frame_lut, &p.state.frame_lut, &p.state.lut, &b.state.frame_lut, &b.state.lut];
        let l = luts.iter().flat_map(|v| v.iter()).map(|&x| (x.max(1e-30) as f64).log2().abs()).fold(0.0, f64::max);
        let e_log = 2f64.powi(-21) + 3.0 * 2.0 * u * l;
        let exp2 = (3.0 + 2.0 * l) * 2.0 * u;
        let factor = |speed: f32| 1.0 - (-(speed as f64 / 30.0)).exp();
        let da = |speed: f32| {
            let x = speed as f64 / 30.0;
            (-x).exp() * (2.0 * u * x + (3.0 + 2.0 * x) * 2.0 * u) + u * factor(speed)
        };
        let (up, down) = (factor(s.adapt_up), factor(s.adapt_down));
        let own = ln2 * (e_log + l * da(s.adapt_up).max(da(s.adapt_down)) + 3.0 * u * l) + exp2;
        let step = |rc: f64, rt: f64| rc.max(rt) + (up - down).abs() * (rc + rt + 2.0 * ln2 * e_log) + own;
        step(step(ward_tolerance(layout.bins, a.state.iterations), exp2), ward_tolerance(layout.bins, b.state.iterations))
    };
    for (k, (&g, &c)) in b.state.lut.iter().zip(&cpu.lut).enumerate() {
        assert!((g as f64 - c).abs() <= tol * c.max(1e-3) + 1e-6, "bin {}: adapted GPU {g} vs twin {c}", k + 1);
    }
    let cut = runner.run(&ctx, &bright, &step(true)).unwrap();
    assert_eq!(cut.state.lut, cut.state.frame_lut, "a shot cut resets adaptation");
    runner.destroy(&ctx);
    for i in [dark, bright, poison] {
        i.destroy(&ctx);
    }
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}

#[test]
fn the_overlay_exists_only_when_on_and_draws_only_in_its_panel() {
    let ctx = ctx();
    let layout = BinLayout::default();
    let tone = tonemap(&ctx, layout, vec![shot(ToneOperator::WardCurve)]);
    let (w, h) = (200u32, 100u32);
    let px = random_image(41, (w * h) as usize, -6.0, 12.0);
    let image = upload_rgba(&ctx, w, h, F16, &px).unwrap();
    let mut plain = ToneRunner::new(&ctx, &tone, w, h, F16, RunnerOptions::default()).unwrap();
    let mut over = ToneRunner::new(&ctx, &tone, w, h, F16, RunnerOptions { overlay: true, ..Default::default() }).unwrap();
    assert!(!plain.pass_names().iter().any(|n| n == "overlay"));
    assert!(over.pass_names().iter().any(|n| n == "overlay"));
    let a = plain.run(&ctx, &image, &first_frame()).unwrap();
    let b = over.run(&ctx, &image, &first_frame()).unwrap();
    let (x0, y0, pw, ph) = whiteout_engine::techniques::tonemap::overlay_panel(w, h);
    let mut changed_inside = 0;
    for (i, (p, q)) in a.display.iter().zip(&b.display).enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        let inside = x >= x0 && x < x0 + pw && y >= y0 && y < y0 + ph;
        if !inside {
            assert_eq!(p, q, "the overlay touched ({x}, {y}) outside its panel");
        } else if p != q {
            changed_inside += 1;
        }
    }
    assert!(changed_inside > (pw * ph / 2) as usize, "the overlay drew only {changed_inside} pixels");
    plain.destroy(&ctx);
    over.destroy(&ctx);
    image.destroy(&ctx);
    tone.destroy(&ctx);
    support::finish_clean(ctx);
}
