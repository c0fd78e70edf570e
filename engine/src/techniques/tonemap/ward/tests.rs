//! Ward's histogram adjustment and its adaptation: the Ferwerda threshold, the degenerate and
//! peaky cases (techniques.md §C), the ceilings, the iteration cap, and the adaptation's reset,
//! NaN and monotonicity rules.
use super::*;

const BINS: usize = 128;
const LOG2_MIN: f64 = -12.0;
const LOG2_MAX: f64 = 20.0;

/// Bins scene luminances into the `tonemap --json` layout (bins = 128,
/// log2 −12..20): ≤ 2^log2_min, NaN and Inf to bin 0, ≥ 2^log2_max to the
/// last bin.
fn histogram(lums: impl IntoIterator<Item = f64>) -> Vec<u64> {
    let w = (LOG2_MAX - LOG2_MIN) / BINS as f64;
    let mut counts = vec![0u64; BINS + 1];
    for l in lums {
        let k = if l.is_finite() && l > LOG2_MIN.exp2() {
            (((l.log2() - LOG2_MIN) / w).floor() as usize + 1).min(BINS)
        } else {
            0
        };
        counts[k] += 1;
    }
    counts
}

fn run(counts: &[u64], ceiling: Ceiling) -> WardResult {
    let s = WardSettings { ceiling, ..WardSettings::default() };
    ward_f64(counts, LOG2_MIN, LOG2_MAX, &s)
}

/// The contract every result must meet.
fn check_contract(r: &WardResult, what: &str) {
    assert_eq!(r.lut.len(), BINS, "{what}: lut length");
    assert_eq!(r.ceilings.len(), BINS, "{what}: ceilings length");
    assert!(r.iterations <= 40, "{what}: {} iterations", r.iterations);
    for (i, &v) in r.lut.iter().enumerate() {
        assert!(v.is_finite() && (0.0..=1.0).contains(&v), "{what}: lut[{i}] = {v}");
        if i > 0 {
            assert!(v >= r.lut[i - 1], "{what}: lut decreases at {i}: {} > {v}", r.lut[i - 1]);
        }
    }
    assert!(r.ceilings.iter().all(|c| c.is_finite() && *c >= 0.0), "{what}: ceilings");
    assert!(r.exposure.is_finite() && r.exposure > 0.0, "{what}: exposure {}", r.exposure);
    assert!(r.log2_average.is_finite(), "{what}: log2_average");
}

/// Deterministic xorshift64* generator.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

fn log_uniform(rng: &mut Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| (lo + (hi - lo) * rng.uniform()).exp2()).collect()
}

#[test]
fn ferwerda_threshold_is_continuous_at_breakpoints() {
    // 10^−1.44 is Ferwerda's rod→mesopic joint, where the published fit
    // itself steps down by 2.72 % (log10 −1.8230 → −1.8350), so 1e-2 cannot
    // hold there; assert the step is that one and no larger.
    let cases = [(1.148e-4, 1e-2), (10f64.powf(-1.44), 3e-2), (10f64.powf(-0.0184), 1e-2), (10f64.powf(1.9), 1e-2)];
    for (la, tol) in cases {
        let (lo, hi) = (ferwerda_threshold(la * (1.0 - 1e-9)), ferwerda_threshold(la * (1.0 + 1e-9)));
        let rel = (hi - lo).abs() / lo;
        assert!(rel < tol, "jump at La = {la:e}: {lo:e} → {hi:e} ({rel:e})");
    }
    assert_eq!(ferwerda_threshold(0.0), ferwerda_threshold(1e-9), "La ≤ 0 reads as dark");
    assert!((ferwerda_threshold(1e-9) - 1.38e-3).abs() < 1e-5, "dark floor {}", ferwerda_threshold(1e-9));
}

#[test]
fn ferwerda_threshold_is_increasing() {
    // Strictly increasing inside every regime on a fine grid...
    let regimes = [(-3.94, -1.44), (-1.44, -0.0184), (-0.0184, 1.9), (1.9, 8.0)];
    for (a, b) in regimes {
        let mut prev = f64::NEG_INFINITY;
        for j in 0..=1000 {
            let l = a + (b - a) * (1e-6 + (1.0 - 2e-6) * j as f64 / 1000.0);
            let v = ferwerda_threshold(10f64.powf(l));
            assert!(v > prev, "not increasing at log10 La = {l}");
            prev = v;
        }
    }
    // ...and on a 0.05-decade grid across the joints (the fit's small
    // down-steps at −1.44 and 1.9 are smaller than 0.05 decades of rise).
    let mut prev = ferwerda_threshold(1.148e-4);
    for j in 1..=240 {
        let v = ferwerda_threshold(10f64.powf(-3.94 + 0.05 * j as f64));
        assert!(v > prev, "not increasing at step {j}");
        prev = v;
    }
    assert_eq!(ferwerda_threshold(1e-6), ferwerda_threshold(1e-5), "flat in the dark");
}

#[test]
fn all_black_is_linear_with_unit_exposure() {
    let counts = histogram(vec![0.0; 1000].into_iter().chain([f64::NAN, 1e-6]));
    let r = run(&counts, Ceiling::Human);
    check_contract(&r, "all black");
    assert_eq!((r.fallback, r.iterations, r.exposure, r.log2_average), (Fallback::Linear, 0, 1.0, 0.0));
    let expect = (LOG2_MIN + 0.125).exp2();
    assert!((r.lut[0] - expect).abs() < 1e-15, "lut[0] = {}", r.lut[0]);
    assert_eq!(r.lut[BINS - 1], 1.0);
}

#[test]
fn one_value_is_linear_without_iterations() {
    let counts = histogram(vec![0.37; 5000]);
    let r = run(&counts, Ceiling::Human);
    check_contract(&r, "one value");
    assert_eq!((r.fallback, r.iterations), (Fallback::Linear, 0));
    // The linear map puts the log-average at the display's mid brightness.
    let mid = r.exposure * r.log2_average.exp2();
    assert!((mid - 32f64.sqrt().recip()).abs() < 1e-12, "mid {mid}");
    assert!(r.ceilings.iter().all(|&c| c == 0.0));
}

#[test]
fn sun_outlier_fails_to_linear() {
    // 200,000 pixels at 1 and one at 1e9 (clamped into the last bin, 2^20):
    // Ward bins 0 (= bin 49) and 79 (= bin 128), HISTRES 80. Human: pass 1
    // clips bin 0 from 200,000 to ≈ 15,302, pass 2 to ≈ 1,171, and pass 3
    // finds mhistot ≈ 1,172 ≤ 5,000 (2.5 % of T) and fails. Linear
    // ceiling: 200,000 → 10,000 → 500, failing on pass 3 too (figures
    // from a Python re-run of the same loop). This matches the
    // reference's "fails after 2–3 iterations": two clipping passes, then
    // the third pass's total test fails.
    let counts = histogram(vec![1.0; 200_000].into_iter().chain([1e9]));
    for ceiling in [Ceiling::Human, Ceiling::Linear] {
        let r = run(&counts, ceiling);
        check_contract(&r, "sun");
        assert_eq!((r.fallback, r.iterations), (Fallback::Linear, 3), "{ceiling:?}");
        assert!(r.ceilings.iter().all(|&c| c == 0.0));
    }
}

#[test]
fn range_that_fits_is_linear() {
    let mut rng = Rng(7);
    let counts = histogram(log_uniform(&mut rng, 50_000, 0.0, 1.9));
    let r = run(&counts, Ceiling::Human);
    check_contract(&r, "fits");
    assert_eq!((r.fallback, r.iterations), (Fallback::Linear, 0));
    let expect = 32f64.sqrt().recip() / r.log2_average.exp2();
    assert!((r.exposure - expect).abs() < 1e-12 * expect, "exposure {} vs {expect}", r.exposure);
}

#[test]
fn wide_random_image_succeeds_and_honours_ceilings() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let counts = histogram(log_uniform(&mut rng, 200_000, -8.0, 16.0));
    let r = run(&counts, Ceiling::Human);
    check_contract(&r, "wide");
    assert_eq!(r.fallback, Fallback::None, "wide random image fell back ({} iterations)", r.iterations);
    // Ward's ceilings and trimmed histogram, from the same private loop.
    let layout = Layout::new(counts.len(), LOG2_MIN, LOG2_MAX).unwrap();
    let (kmin, kmax) = occupied_range(&counts).unwrap();
    let ward = WardHistogram::new(&counts, kmin, kmax, &layout, &WardSettings::default());
    let map = ward.mkbrmap();
    assert!(map.converged && map.iterations == r.iterations);
    for (i, (&m, &c)) in map.modhist.iter().zip(&map.ceilings).enumerate() {
        assert!(m <= c * (1.0 + 1e-12), "bin {i}: {m} over ceiling {c}");
        assert_eq!(r.ceilings[kmin - 1 + i], c);
    }
    // Occupied bins span the display: darkest near ld_min/ld_max, top at 1.
    assert!(r.lut[kmin - 1] < 0.05 && r.lut[kmax - 1] > 0.95, "{} .. {}", r.lut[kmin - 1], r.lut[kmax - 1]);
    assert!((r.lut[0] - 1.0 / 32.0).abs() < 1e-15, "below the range: {}", r.lut[0]);
}

#[test]
fn linear_ceiling_terminates_and_is_monotonic() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let counts = histogram(log_uniform(&mut rng, 200_000, -8.0, 16.0));
    let r = run(&counts, Ceiling::Linear);
    check_contract(&r, "wide, linear ceiling");
}

#[test]
fn degenerate_inputs_stay_finite() {
    let counts = histogram([1.0, 2.0, 1e5]);
    let bad = WardSettings {
        ld_max: f64::NAN,
        ld_min: -1.0,
        luminance_scale: 0.0,
        ceiling: Ceiling::Human,
        tolerance: f64::INFINITY,
        max_iterations: 0,
        ward_loop: WardLoop::Strict,
    };
    check_contract(&ward_f64(&counts, LOG2_MIN, LOG2_MAX, &bad), "bad settings");
    for (lo, hi) in [(f64::NAN, 20.0), (5.0, 5.0), (20.0, -12.0), (-1e308, 1e308)] {
        let r = ward_f64(&counts, lo, hi, &WardSettings::default());
        check_contract(&r, &format!("layout {lo}..{hi}"));
    }
    assert!(ward_f64(&[3], LOG2_MIN, LOG2_MAX, &WardSettings::default()).lut.is_empty());
}

/// A scene of 1–4 log-normal clusters (some straddling the histogram's
/// ends) plus, sometimes, black pixels.
fn random_scene(rng: &mut Rng) -> Vec<f64> {
    let clusters = 1 + (rng.next_u64() % 4) as usize;
    let mut lums = Vec::new();
    for _ in 0..clusters {
        let n = 1000 + (rng.next_u64() % 30_000) as usize;
        let (mu, sigma) = (-14.0 + 36.0 * rng.uniform(), 0.05 + 4.0 * rng.uniform());
        lums.extend((0..n).map(|_| (mu + sigma * rng.normal()).exp2()));
    }
    let black = (rng.next_u64() % 3) as usize * 500;
    lums.resize(lums.len() + black, 0.0);
    lums
}

#[test]
fn random_scenes_stay_within_40_iterations() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let (mut worst, mut succeeded) = ([0u32; 2], [0usize; 2]);
    for scene in 0..300 {
        let counts = histogram(random_scene(&mut rng));
        for (m, ceiling) in [Ceiling::Human, Ceiling::Linear].into_iter().enumerate() {
            let r = run(&counts, ceiling);
            check_contract(&r, &format!("scene {scene} {ceiling:?}"));
            worst[m] = worst[m].max(r.iterations);
            succeeded[m] += (r.fallback == Fallback::None) as usize;
        }
    }
    println!("300 scenes: max iterations human {}, linear {}; succeeded {:?}", worst[0], worst[1], succeeded);
    assert!(worst.iter().all(|&w| w <= 40), "max iterations over 300 scenes (human, linear): {worst:?}");
}

fn frame(lut: Vec<f64>, exposure: f64) -> WardResult {
    WardResult { ceilings: vec![0.0; lut.len()], lut, exposure, log2_average: 0.0, iterations: 1, fallback: Fallback::None, ceiling_excess: Some(1.0) }
}

/// A peaky image: `peak` pixels split between two adjacent bins (`at`, `at + 1`) and a
/// thin log-uniform tail of `tail` pixels over `span` stops around them, so the range
/// does not fit the display and the loop runs.
fn peaky(rng: &mut Rng, at: usize, peak: usize, tail: usize, span: f64) -> Vec<u64> {
    let mut counts = histogram(log_uniform(rng, tail, -0.5 * span, 0.5 * span).into_iter().map(|l| l * LOG2_CENTRE.exp2()));
    let (a, b) = (peak * 3 / 5, peak - peak * 3 / 5);
    counts[at] += a as u64;
    counts[at + 1] += b as u64;
    counts
}

/// log2 luminance of bin 64's lower edge, the tails' centre.
const LOG2_CENTRE: f64 = LOG2_MIN + 63.0 * (LOG2_MAX - LOG2_MIN) / BINS as f64;

fn peaky_cases() -> Vec<(String, Vec<u64>)> {
    let mut rng = Rng(17);
    let mut cases = Vec::new();
    for (at, peak, tail, span) in [(64, 900_000, 100_000, 16.0), (40, 750_000, 250_000, 24.0), (90, 600_000, 400_000, 12.0), (64, 970_000, 30_000, 30.0), (64, 998_000, 2_000, 16.0)] {
        cases.push((format!("peak at bin {at}, {peak} + {tail} px over {span} stops"), peaky(&mut rng, at, peak, tail, span)));
    }
    cases
}

fn with_loop(counts: &[u64], ceiling: Ceiling, ward_loop: WardLoop) -> WardResult {
    let s = WardSettings { ceiling, ward_loop, ..WardSettings::default() };
    ward_f64(counts, LOG2_MIN, LOG2_MAX, &s)
}

/// Hard case (techniques.md §C, Ward): on peaky histograms the strict loop's final map
/// keeps within 1 + tolerance of its ceiling (2.5 % by default), up to the human
/// ceiling's own movement when the CDF is re-synced: no more than 1.05.
#[test]
fn strict_loop_keeps_its_ceiling_on_peaky_histograms() {
    for (what, counts) in peaky_cases() {
        for ceiling in [Ceiling::Human, Ceiling::Linear] {
            let r = with_loop(&counts, ceiling, WardLoop::Strict);
            check_contract(&r, &what);
            assert!(r.iterations <= MAX_ITERATIONS_CAP);
            // A histogram whose peak holds all but 0.2 % of the pixels is trimmed below
            // tolerance·T (Ward's own failure test): linear, no ceiling to keep.
            if counts.iter().sum::<u64>() - counts[64] - counts[65] < 5_000 {
                println!("strict {what} {ceiling:?}: {:?} after {} passes", r.fallback, r.iterations);
                assert!(r.fallback == Fallback::Linear || r.ceiling_excess.is_some_and(|e| e <= 1.05), "{what}: {r:?}");
                continue;
            }
            assert_eq!(r.fallback, Fallback::None, "{what} {ceiling:?}: the strict loop fell back to linear after {} passes", r.iterations);
            let excess = r.ceiling_excess.unwrap();
            println!("strict {what} {ceiling:?}: {} passes, ceiling excess {excess:.4}", r.iterations);
            assert!(excess <= 1.05, "{what} {ceiling:?}: final slope / ceiling {excess}");
        }
    }
}

/// Radiance's loop reproduces the overshoot the strict loop removes: on the same peaky
/// histograms its final map's slope is well above its own ceiling.
#[test]
fn radiance_loop_overshoots_its_ceiling_on_peaky_histograms() {
    let mut worst: f64 = 0.0;
    for (what, counts) in peaky_cases() {
        let r = with_loop(&counts, Ceiling::Human, WardLoop::Radiance);
        check_contract(&r, &what);
        assert!(r.iterations <= MAX_ITERATIONS_CAP);
        if let Some(excess) = r.ceiling_excess {
            println!("radiance {what}: {} passes, ceiling excess {excess:.4}", r.iterations);
            worst = worst.max(excess);
        }
    }
    assert!(worst > 1.5, "Radiance's loop no longer overshoots: worst ceiling excess {worst}");
}

#[test]
fn reset_copies_the_frame() {
    let mut st = AdaptState { lut: vec![0.9, 0.95], exposure: 3.0, valid: true };
    adapt_f64(&mut st, &frame(vec![0.1, 0.2], 0.5), true, 3.0, 1.0, 1.0 / 60.0);
    assert_eq!(st, AdaptState { lut: vec![0.1, 0.2], exposure: 0.5, valid: true });
    let mut fresh = AdaptState::default();
    adapt_f64(&mut fresh, &frame(vec![0.1, 0.2], 0.5), false, 3.0, 1.0, 1.0 / 60.0);
    assert_eq!(fresh, st, "an invalid state copies without reset");
}

#[test]
fn nan_frame_does_not_poison_the_state() {
    let mut st = AdaptState::default();
    adapt_f64(&mut st, &frame(vec![0.1, 0.4, 0.8], 0.5), true, 3.0, 1.0, 1.0 / 60.0);
    let before = st.clone();
    adapt_f64(&mut st, &frame(vec![f64::NAN; 3], f64::NAN), false, 3.0, 1.0, 1.0 / 60.0);
    assert_eq!(st, before, "NaN frame changed the state");
    adapt_f64(&mut st, &frame(vec![f64::INFINITY, -1.0, 1e39], f64::INFINITY), false, 3.0, 1.0, 1.0 / 60.0);
    assert_eq!(st, before, "Inf/negative frame changed the state");
    // The next good frame continues from the old state, not from scratch.
    adapt_f64(&mut st, &frame(vec![0.2, 0.8, 1.0], 1.0), false, 3.0, 1.0, 1.0 / 60.0);
    assert!(st.valid && st.lut[0] > 0.1 && st.lut[0] < 0.2, "{:?}", st.lut);
    assert!(st.exposure > 0.5 && st.exposure < 1.0, "{}", st.exposure);
    // A NaN frame on a reset keeps the state safe and re-copies next time.
    let mut fresh = AdaptState::default();
    adapt_f64(&mut fresh, &frame(vec![f64::NAN; 3], f64::NAN), true, 3.0, 1.0, 1.0 / 60.0);
    assert!(!fresh.valid && fresh.lut == vec![0.0; 3] && fresh.exposure == 1.0, "{fresh:?}");
}

#[test]
fn adaptation_is_monotonic_without_overshoot() {
    let mut st = AdaptState::default();
    adapt_f64(&mut st, &frame(vec![0.01, 0.5, 0.6, 0.9], 0.2), true, 3.0, 1.0, 0.0);
    let target = frame(vec![0.3, 0.31, 0.9, 0.95], 2.0);
    for step in 0..2000 {
        let old = st.clone();
        adapt_f64(&mut st, &target, false, 3.0, 1.0, 1.0 / 60.0);
        let pairs = old.lut.iter().zip(&st.lut).zip(&target.lut).chain([((&old.exposure, &st.exposure), &target.exposure)]);
        for ((&o, &n), &t) in pairs {
            assert!(n >= o.min(t) && n <= o.max(t), "step {step}: {o} → {n} passes target {t}");
            assert!((n - t).abs() <= (o - t).abs(), "step {step}: {o} → {n} moves away from {t}");
        }
        assert!(st.lut.windows(2).all(|w| w[0] <= w[1]), "step {step}: adapted lut not monotone {:?}", st.lut);
    }
    for (&n, &t) in st.lut.iter().zip(&target.lut) {
        assert!((n - t).abs() < 1e-9, "did not converge: {n} vs {t}");
    }
    assert!((st.exposure - 2.0).abs() < 1e-9);
    // Bad speeds or dt move nothing.
    let frozen = st.clone();
    adapt_f64(&mut st, &frame(vec![0.0; 4], 1.0), false, f64::NAN, -5.0, 1.0);
    assert_eq!(st, frozen);
}
