//! Ward histogram adjustment: the f64 CPU twin of `glsl/tonemap/ward_adjust.comp`.
//!
//! Ward, Rushmeier & Piatko, *A Visibility Matching Tone Reproduction Operator
//! for High Dynamic Range Scenes* (1997), as Radiance implements it in
//! `src/px/pcond3.c` (`mkcumf`, `cf`, `BLw`, `htcontrs`, `clampf`, `mkbrmap`)
//! and `pcond.c` (`check2do`, the linear fallback). This follows the trimming
//! revision of `mkbrmap`, not HDR Toolbox, whose `while (trimmings <= tolerance)`
//! inverts Ward's loop test (techniques.md §B).
//!
//! The histogram is the engine's log2 *scene*-luminance histogram (the
//! `whiteout tonemap --json` layout): `counts[0]` is underflow, which Ward
//! ignores, and `counts[k]`, k ≥ 1, covers log2 L in
//! [log2_min + (k−1)·w, log2_min + k·w). Ward works in natural-log *world*
//! brightness b = ln Lw, Lw = L × `luminance_scale` in cd/m², because the
//! human-visibility ceiling needs absolute luminance (conventions.md,
//! "Luminance units"). Ward's own histogram is the occupied sub-range
//! `counts[kmin..=kmax]`, so its HISTRES is kmax − kmin + 1 and its bin width
//! Δb = w·ln 2; bwmin and bwmax are the outer edges of that sub-range.
//!
//! Degenerate inputs (techniques.md §C, "Ward degenerate cases") all end in
//! the linear map of `pcond.c`: no regular counts, a range that already fits
//! the display (`check2do`), and a trimming loop that fails (`mkbrmap` < 0).
//! Every output is finite, every LUT lies in [0, 1] and is non-decreasing.
//!
//! [`adapt_f64`] is the twin of the shader's temporal adaptation: it moves a
//! persistent LUT and exposure towards each frame's, in log2 space, and never
//! lets a non-finite frame into the state.

use std::f64::consts::{LN_10, LN_2};

/// Hard cap on `mkbrmap` passes, shared with the GPU (techniques.md §C: each
/// non-final pass cuts more than `tolerance`·T, so with the default 2.5 % the
/// loop cannot pass its own `mhistot` test on a 40th pass; the cap only
/// matters for smaller tolerances and for rounding).
pub const MAX_ITERATIONS_CAP: u32 = 40;

/// Which ceiling the trimming loop uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ceiling {
    /// Ward's linear ceiling f(bᵢ) ≤ T·Δb/(ln Ldmax − ln Ldmin): no display
    /// contrast exceeds the world contrast.
    Linear,
    /// The human-visibility ceiling (`clampf` with `DO_HSENS`): no display
    /// contrast step exceeds what the Ferwerda threshold makes visible.
    Human,
}

/// Which trimming loop [`ward_f64`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WardLoop {
    /// A loop that keeps the ceiling's promise: after the last trim the CDF is rebuilt from the
    /// trimmed histogram (the map is the trimmed histogram's), and a pass is final when it
    /// trims at most `tolerance` of the histogram's current total (after that trim), not of
    /// the original one. Each bin was clipped to a ceiling in proportion to the pre-trim total
    /// T′, and the map normalises by T″ = T′ − trimmings ≥ T′/(1 + tolerance), so no slope
    /// exceeds its ceiling by more than 1 + tolerance, up to the ceiling's own movement with
    /// the re-synced CDF (human ceiling).
    Strict,
    /// `mkbrmap` as `pcond3.c` has it: final when a pass trims less than `tolerance` of the
    /// *original* total, mapping with the CDF from *before* that trim. On peaky histograms the
    /// final map's slope can far exceed its own ceiling (measured in `ceiling_excess`).
    Radiance,
}

/// Knobs of [`ward_f64`]. Invalid values (non-finite, non-positive, `ld_min`
/// not below `ld_max`) are replaced by their defaults; see [`sanitized`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WardSettings {
    /// Maximum display luminance Ldmax, cd/m². Default 100 (`pcond.c` LDMAX).
    pub ld_max: f64,
    /// Minimum display luminance Ldmin, cd/m². Default `ld_max / 32`
    /// (`pcond.c` LDDYN = 32).
    pub ld_min: f64,
    /// cd/m² per scene unit. Default 100, the `tonemap --luminance-scale`
    /// default.
    pub luminance_scale: f64,
    /// Ceiling of the trimming loop. Default [`Ceiling::Human`].
    pub ceiling: Ceiling,
    /// Fraction of the original total T that counts as "nothing left"
    /// (`CVRATIO`). Default 0.025. Must be finite and ≥ 0.
    pub tolerance: f64,
    /// Pass limit of the trimming loop, clamped to 1..=[`MAX_ITERATIONS_CAP`]
    /// so CPU and GPU run the same loop. Default 40.
    pub max_iterations: u32,
    /// The trimming loop. Default [`WardLoop::Strict`].
    pub ward_loop: WardLoop,
}

impl Default for WardSettings {
    fn default() -> Self {
        Self {
            ld_max: 100.0,
            ld_min: 100.0 / 32.0,
            luminance_scale: 100.0,
            ceiling: Ceiling::Human,
            tolerance: 0.025,
            max_iterations: MAX_ITERATIONS_CAP,
            ward_loop: WardLoop::Strict,
        }
    }
}

/// Which map [`ward_f64`] produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fallback {
    /// Histogram adjustment succeeded.
    None,
    /// The linear map of `pcond.c`: the range already fits the display, the
    /// histogram is empty or degenerate, or `mkbrmap` failed.
    Linear,
}

/// The tone map of one histogram (the `whiteout tonemap --json` fields).
#[derive(Clone, Debug, PartialEq)]
pub struct WardResult {
    /// Display luminance in [0, 1] (= Ld / ld_max) that each regular bin's centre maps to; `bins` entries (lut[k-1] is bin k).
    pub lut: Vec<f64>,
    /// Final ceiling per regular bin (in counts, after the loop; 0 where linear fallback or outside the occupied range), for the overlay.
    pub ceilings: Vec<f64>,
    /// Linear scale, display units ([0, 1]) per scene unit, the map applies at the histogram's log-average luminance.
    pub exposure: f64,
    /// log2 of that log-average scene luminance (bin-centre weighted mean over regular bins); 0 when no regular bin has counts.
    pub log2_average: f64,
    /// `mkbrmap` passes run (0 when the loop was not entered).
    pub iterations: u32,
    /// Which map this is.
    pub fallback: Fallback,
    /// The largest ratio, over occupied bins, of the final map's log-log slope
    /// (d ln Ld / d ln Lw) to the slope its ceiling allows, evaluated on that final map
    /// (human: ΔLt(Ld)/ΔLt(Lw)·Lw/Ld; linear: 1). 1 or less keeps Ward's promise. `None` for
    /// the linear fallback, which has no ceiling.
    pub ceiling_excess: Option<f64>,
}

/// Ferwerda et al. 1996 threshold `htcontrs` (`pcond3.c`): the just-visible
/// luminance difference ΔLt(La) in cd/m² at adaptation luminance `la` cd/m².
///
/// The published fit is piecewise in l = log10 La; it is flat below
/// La = 1.148e-4 (where it returns 10^−2.86 ≈ 1.38e-3, `pcond3.c`'s constant)
/// and is *not* exactly continuous: at l = −1.44 (rods → mesopic) it steps
/// down by 2.7 %, at l = 1.9 by 0.7 %. Those steps are Ferwerda's, kept as is.
/// Non-positive and NaN `la` read as dark.
pub fn ferwerda_threshold(la: f64) -> f64 {
    let l = if la > 0.0 { la.log10() } else { f64::NEG_INFINITY };
    10f64.powf(log10_threshold(l))
}

/// log10 ΔLt as a function of l = log10 La: `htcontrs` in log form, so the
/// human ceiling can be evaluated without exp/log overflow on any layout.
/// NaN `l` reads as dark.
fn log10_threshold(l: f64) -> f64 {
    if l.is_nan() || l < DARK_LOG10_LA {
        -2.86
    } else if l < -1.44 {
        // Rod regime; the base is ≥ 0.0043 > 0 here, so powf is defined.
        (0.405 * l + 1.6).powf(2.18) - 2.86
    } else if l < -0.0184 {
        l - 0.395
    } else if l < 1.9 {
        // Cone regime.
        (0.249 * l + 0.65).powf(2.7) - 0.72
    } else {
        l - 1.255
    }
}

/// log10(1.148e-4): below it `htcontrs` is constant.
const DARK_LOG10_LA: f64 = -3.940_058_111_938_045;

/// Copy of `s` with every invalid field replaced by its default, so the loop
/// never divides by zero or takes the log of a non-positive number.
pub fn sanitized(s: &WardSettings) -> WardSettings {
    let d = WardSettings::default();
    let positive = |v: f64| v > 0.0 && v < f64::INFINITY;
    let ld_max = if positive(s.ld_max) { s.ld_max } else { d.ld_max };
    let ld_min = if positive(s.ld_min) && s.ld_min < ld_max { s.ld_min } else { ld_max / 32.0 };
    WardSettings {
        ld_max,
        ld_min,
        luminance_scale: if positive(s.luminance_scale) { s.luminance_scale } else { d.luminance_scale },
        ceiling: s.ceiling,
        tolerance: if s.tolerance >= 0.0 && s.tolerance < f64::INFINITY { s.tolerance } else { d.tolerance },
        max_iterations: s.max_iterations.clamp(1, MAX_ITERATIONS_CAP),
        ward_loop: s.ward_loop,
    }
}

/// Ward histogram adjustment of one histogram, in f64.
///
/// `counts` has bins+1 entries: `counts[0]` underflow (ignored by Ward), `counts[k]` for k>=1 covers log2 *scene*
/// luminance \[log2_min + (k-1) w, log2_min + k w), w = (log2_max-log2_min)/bins.
///
/// The steps, in `pcond.c` `mapimage` order:
/// 1. No counts in any regular bin (all black, all underflow): the linear
///    map with exposure 1 and log2_average 0. A layout that is not finite or
///    has log2_max ≤ log2_min gives the same result with an all-zero LUT.
/// 2. `check2do`: bwmax − bwmin ≤ ln(ld_max/ld_min) means the occupied
///    range already fits the display (this covers one occupied bin, Δb = 0):
///    linear map, 0 iterations.
/// 3. `mkbrmap`; on failure (nothing left to trim, or the pass cap) the
///    linear map, with the passes run reported in `iterations`.
/// 4. On success the LUT is `BLw` of each bin centre under the final CDF.
pub fn ward_f64(counts: &[u64], log2_min: f64, log2_max: f64, s: &WardSettings) -> WardResult {
    let s = sanitized(s);
    let Some(layout) = Layout::new(counts.len(), log2_min, log2_max) else {
        return degenerate_result(counts.len().saturating_sub(1));
    };
    let Some((kmin, kmax)) = occupied_range(counts) else {
        return linear_result(&layout, 1.0, 0.0, 0);
    };
    let log2_average = log2_average(counts, &layout);
    let linear_exposure = linear_exposure(&s, log2_average);
    let ward = WardHistogram::new(counts, kmin, kmax, &layout, &s);
    if ward.fits_display() {
        return linear_result(&layout, linear_exposure, log2_average, 0);
    }
    let map = ward.mkbrmap();
    if !map.converged {
        return linear_result(&layout, linear_exposure, log2_average, map.iterations);
    }
    ward_result(&ward, &layout, &map, log2_average)
}

/// The regular-bin geometry of a histogram: bin k ≥ 1 starts at
/// log2_min + (k−1)·w.
struct Layout {
    bins: usize,
    log2_min: f64,
    w: f64,
}

impl Layout {
    /// None for no regular bins, non-finite bounds, or log2_max ≤ log2_min.
    fn new(len: usize, log2_min: f64, log2_max: f64) -> Option<Self> {
        let bins = len.checked_sub(1).filter(|&b| b > 0)?;
        let w = (log2_max - log2_min) / bins as f64;
        let ok = log2_min.is_finite() && log2_max.is_finite() && w > 0.0 && w.is_finite();
        ok.then_some(Layout { bins, log2_min, w })
    }

    /// log2 scene luminance at the centre of regular bin k (k ≥ 1).
    fn centre_log2(&self, k: usize) -> f64 {
        self.log2_min + (k as f64 - 0.5) * self.w
    }

    /// log2 scene luminance at the lower edge of regular bin k (k ≥ 1).
    fn lower_log2(&self, k: usize) -> f64 {
        self.log2_min + (k - 1) as f64 * self.w
    }
}

/// First and last regular bins (k ≥ 1) with a count, or None if all are 0.
fn occupied_range(counts: &[u64]) -> Option<(usize, usize)> {
    let kmin = (1..counts.len()).find(|&k| counts[k] > 0)?;
    let kmax = (1..counts.len()).rev().find(|&k| counts[k] > 0)?;
    Some((kmin, kmax))
}

/// Count-weighted mean of the regular bins' centre log2 luminance: log2 of
/// the log-average scene luminance (`pcond.c` bwavg, in scene log2 units).
fn log2_average(counts: &[u64], layout: &Layout) -> f64 {
    let (mut sum, mut total) = (0.0, 0.0);
    for (k, &c) in counts.iter().enumerate().skip(1) {
        sum += c as f64 * layout.centre_log2(k);
        total += c as f64;
    }
    if total > 0.0 {
        sum / total
    } else {
        0.0
    }
}

/// Display units per scene unit of `pcond.c`'s linear map (without
/// `DO_HSENS`): Ld = Lw·Ld_mid/Lw_mean, Ld_mid = √(ld_min·ld_max) (the middle
/// of the display's brightness range), Lw_mean = 2^log2_average·scale, so in
/// display units per scene unit (Ld_mid/Lw_mean)·scale/ld_max.
fn linear_exposure(s: &WardSettings, log2_average: f64) -> f64 {
    let ld_mid = (0.5 * (s.ld_min.ln() + s.ld_max.ln())).exp();
    positive_finite(ld_mid / (s.ld_max * log2_average.exp2()))
}

/// The linear map as a result: lut[k−1] = min(1, L_centre(k)·exposure).
fn linear_result(layout: &Layout, exposure: f64, log2_average: f64, iterations: u32) -> WardResult {
    let mut lut: Vec<f64> =
        (1..=layout.bins).map(|k| layout.centre_log2(k).exp2() * exposure).collect();
    finish_lut(&mut lut);
    WardResult {
        lut,
        ceilings: vec![0.0; layout.bins],
        exposure,
        log2_average,
        iterations,
        fallback: Fallback::Linear,
        ceiling_excess: None,
    }
}

/// The result for a layout that has no sane bins: linear, all-zero LUT.
fn degenerate_result(bins: usize) -> WardResult {
    WardResult {
        lut: vec![0.0; bins],
        ceilings: vec![0.0; bins],
        exposure: 1.0,
        log2_average: 0.0,
        iterations: 0,
        fallback: Fallback::Linear,
        ceiling_excess: None,
    }
}

/// The histogram-adjusted map as a result, from the converged `mkbrmap`.
fn ward_result(ward: &WardHistogram, layout: &Layout, map: &BrMap, log2_average: f64) -> WardResult {
    let mut lut: Vec<f64> = (1..=layout.bins)
        .map(|k| ward.display(&map.cumf, k as f64 - ward.kmin as f64 + 0.5))
        .collect();
    finish_lut(&mut lut);
    let mut ceilings = vec![0.0; layout.bins];
    ceilings[ward.kmin - 1..ward.kmin - 1 + ward.histres()].copy_from_slice(&map.ceilings);
    let x_avg = (log2_average - layout.lower_log2(ward.kmin)) / layout.w;
    let exposure = positive_finite(ward.display(&map.cumf, x_avg) / log2_average.exp2());
    let ceiling_excess = Some(ward.ceiling_excess(&map.cumf));
    WardResult { lut, ceilings, exposure, log2_average, iterations: map.iterations, fallback: Fallback::None, ceiling_excess }
}

/// Safety net on a finished LUT: NaN → 0, clamp to [0, 1], then a running
/// maximum. For sane inputs it only trims the rounding of exp(ln ld_max)/ld_max
/// above 1; it guarantees the [0, 1] and non-decreasing contract regardless.
fn finish_lut(lut: &mut [f64]) {
    let mut floor = 0.0;
    for v in lut.iter_mut() {
        let x = if *v >= 0.0 { v.min(1.0) } else { 0.0 };
        *v = x.max(floor);
        floor = *v;
    }
}

/// `v` if it is a positive finite number, else the nearest one (NaN → the
/// smallest normal), so exposures are always usable as scales.
fn positive_finite(v: f64) -> f64 {
    if v > f64::MAX {
        f64::MAX
    } else if v >= f64::MIN_POSITIVE {
        v
    } else {
        f64::MIN_POSITIVE
    }
}

/// Ward's histogram: the occupied bins in world brightness b = ln Lw, with
/// the display's brightness range Bldmin..Bldmax (`pcond.c` globals).
struct WardHistogram {
    /// counts[kmin..=kmax] (`bwhist`).
    hist: Vec<f64>,
    /// Original total T (`histot`).
    histot: f64,
    /// Regular bin of `hist[0]`.
    kmin: usize,
    /// ln Lw at the lower edge of bin kmin and the upper edge of kmax.
    bwmin: f64,
    bwmax: f64,
    /// ln ld_min, ln ld_max.
    bldmin: f64,
    bldmax: f64,
    human: bool,
    tolerance: f64,
    max_iterations: u32,
    strict: bool,
}

/// What `mkbrmap` left: the trimmed histogram, the CDF the final pass used
/// (the map), that pass's ceilings, and whether it converged.
struct BrMap {
    modhist: Vec<f64>,
    cumf: Vec<f64>,
    ceilings: Vec<f64>,
    iterations: u32,
    converged: bool,
}

impl WardHistogram {
    fn new(counts: &[u64], kmin: usize, kmax: usize, layout: &Layout, s: &WardSettings) -> Self {
        let hist: Vec<f64> = counts[kmin..=kmax].iter().map(|&c| c as f64).collect();
        let ln_scale = s.luminance_scale.ln();
        WardHistogram {
            histot: hist.iter().sum(),
            hist,
            kmin,
            bwmin: ln_scale + LN_2 * layout.lower_log2(kmin),
            bwmax: ln_scale + LN_2 * layout.lower_log2(kmax + 1),
            bldmin: s.ld_min.ln(),
            bldmax: s.ld_max.ln(),
            human: s.ceiling == Ceiling::Human,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            strict: s.ward_loop == WardLoop::Strict,
        }
    }

    /// HISTRES: Ward's bin count.
    fn histres(&self) -> usize {
        self.hist.len()
    }

    /// `check2do`: the world range fits the display range, so compression
    /// would only expand contrast (techniques.md §C, "Narrow range").
    fn fits_display(&self) -> bool {
        self.bwmax - self.bwmin <= self.bldmax - self.bldmin
    }

    /// ln Lw at the centre of Ward bin i.
    fn centre_b(&self, i: usize) -> f64 {
        let s = (self.bwmax - self.bwmin) / self.histres() as f64;
        self.bwmin + (i as f64 + 0.5) * s
    }

    /// `mkbrmap`: trim bins to the ceiling until the trimmings are within
    /// tolerance. Each pass re-runs `mkcumf` on the trimmed histogram, fails
    /// if less than `tolerance`·T is left (the histogram was trimmed away:
    /// `pcond3.c` returns −1), then clips every bin to its ceiling. The loop
    /// also fails if it reaches `max_iterations` with trimmings still above
    /// tolerance — a cap Radiance does not have, which techniques.md §C asks
    /// for on the GPU and which the CPU shares for parity. [`WardLoop`] says
    /// what "within tolerance" means and which CDF the map keeps.
    fn mkbrmap(&self) -> BrMap {
        let n = self.histres();
        let mut map = BrMap {
            modhist: self.hist.clone(),
            cumf: vec![0.0; n + 1],
            ceilings: vec![0.0; n],
            iterations: 0,
            converged: false,
        };
        let limit = self.histot * self.tolerance;
        loop {
            map.iterations += 1;
            let mhistot = mkcumf(&map.modhist, &mut map.cumf);
            if mhistot <= limit {
                return map;
            }
            let trimmings = self.trim(&mut map, mhistot);
            let done = if self.strict { trimmings <= self.tolerance * (mhistot - trimmings) } else { trimmings <= limit };
            if done {
                if self.strict {
                    mkcumf(&map.modhist, &mut map.cumf);
                }
                map.converged = true;
                return map;
            }
            if map.iterations >= self.max_iterations {
                return map;
            }
        }
    }

    /// The largest ratio of the map's slope in an occupied Ward bin (the CDF `cumf`
    /// rises linearly across it) to the slope its ceiling allows on that same map.
    fn ceiling_excess(&self, cumf: &[f64]) -> f64 {
        let n = self.histres();
        let db = (self.bwmax - self.bwmin) / n as f64;
        let range = self.bldmax - self.bldmin;
        let mut worst: f64 = 0.0;
        for i in (0..n).filter(|&i| self.hist[i] > 0.0) {
            let slope = range * (cumf[i + 1] - cumf[i]) / db;
            let allowed = if self.human { range * self.ln_clampf(cumf, self.centre_b(i), i as f64 + 0.5).exp() } else { 1.0 };
            worst = worst.max(slope / allowed);
        }
        worst
    }

    /// One clipping pass of `mkbrmap`: Tr = mhistot·(bwmax−bwmin)/HISTRES,
    /// every bin clipped to its ceiling under the current CDF; returns the
    /// total trimmed. Ceilings above mhistot are stored as mhistot (no bin can
    /// exceed the total, so this trims the same and keeps the overlay finite).
    fn trim(&self, map: &mut BrMap, mhistot: f64) -> f64 {
        let tr = mhistot * (self.bwmax - self.bwmin) / self.histres() as f64;
        let mut trimmings = 0.0;
        for i in 0..self.histres() {
            let ceiling = self.ceiling(&map.cumf, i, tr).min(mhistot);
            map.ceilings[i] = ceiling;
            if map.modhist[i] > ceiling {
                trimmings += map.modhist[i] - ceiling;
                map.modhist[i] = ceiling;
            }
        }
        trimmings
    }

    /// Ceiling of Ward bin i, in counts: Linear Tr/(ln ld_max − ln ld_min);
    /// Human Tr·`clampf`(Lw at the bin centre).
    fn ceiling(&self, cumf: &[f64], i: usize, tr: f64) -> f64 {
        if self.human {
            tr * self.ln_clampf(cumf, self.centre_b(i), i as f64 + 0.5).exp()
        } else {
            tr / (self.bldmax - self.bldmin)
        }
    }

    /// ln `clampf`(Lw), b = ln Lw, x = b's fractional Ward bin index.
    /// `clampf` = [ΔLt(Ld)/ΔLt(Lw)]·Lw/(Ld·(ln ld_max − ln ld_min)) with
    /// Ld = exp(`BLw`(Lw)) under the current CDF: the slope of the map may not
    /// make a world step more visible on the display than in the world.
    /// Evaluated in logs, so no Lw or threshold ever over- or underflows.
    fn ln_clampf(&self, cumf: &[f64], b: f64, x: f64) -> f64 {
        let bld = self.blw_index(cumf, x);
        let ln_ratio = LN_10 * (log10_threshold(bld / LN_10) - log10_threshold(b / LN_10));
        ln_ratio + b - bld - (self.bldmax - self.bldmin).ln()
    }

    /// `BLw` at fractional Ward bin index x = HISTRES·(b − bwmin)/(bwmax − bwmin):
    /// display brightness ln Ld. b ≤ bwmin → ln ld_min (NaN too); b ≥ bwmax →
    /// ln ld_max; else ln ld_min + `cf`(b)·(ln ld_max − ln ld_min).
    fn blw_index(&self, cumf: &[f64], x: f64) -> f64 {
        if x.is_nan() || x <= 0.0 {
            self.bldmin
        } else if x >= self.histres() as f64 {
            self.bldmax
        } else {
            self.bldmin + cf(cumf, x) * (self.bldmax - self.bldmin)
        }
    }

    /// Display luminance in [0, 1] (Ld/ld_max) at fractional Ward bin index x.
    fn display(&self, cumf: &[f64], x: f64) -> f64 {
        (self.blw_index(cumf, x) - self.bldmax).exp()
    }
}

/// `mkcumf`: `cumf[i] = Σ_{j<i} modhist[j] / mhistot`, `cumf[HISTRES] = 1`; returns
/// mhistot. An empty histogram leaves cumf at 0 (never NaN) below the top.
fn mkcumf(modhist: &[f64], cumf: &mut [f64]) -> f64 {
    let mhistot: f64 = modhist.iter().sum();
    let scale = if mhistot > 0.0 { 1.0 / mhistot } else { 0.0 };
    let mut sum = 0.0;
    for (c, &m) in cumf.iter_mut().zip(modhist) {
        *c = sum * scale;
        sum += m;
    }
    cumf[modhist.len()] = 1.0;
    mhistot
}

/// `cf`: the CDF interpolated linearly at fractional bin index x. x is
/// clamped to [0, HISTRES] so it never reads past `cumf[HISTRES]`.
fn cf(cumf: &[f64], x: f64) -> f64 {
    let n = cumf.len() - 1;
    let x = x.clamp(0.0, n as f64);
    let i = (x.floor() as usize).min(n - 1);
    let t = x - i as f64;
    cumf[i] * (1.0 - t) + cumf[i + 1] * t
}

/// Persistent tone-map state of [`adapt_f64`] (the shader's `State` buffer:
/// adapted lut, exposure and `valid`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdaptState {
    /// Adapted display value per regular bin.
    pub lut: Vec<f64>,
    /// Adapted exposure, display units per scene unit.
    pub exposure: f64,
    /// The state holds a sane map (false until the first good frame).
    pub valid: bool,
}

/// Largest value the adaptation treats as sane; the shader's bound, under
/// f32::MAX so the same test works in both.
const SANE_MAX: f64 = 3.0e38;

/// Sane LUT value: v ≥ 0 and ≤ 3e38 (false for NaN and ±Inf). Written with
/// comparisons because a shader's `isnan` may be optimised away
/// (techniques.md §C, "fp16 range").
fn is_sane(v: f64) -> bool {
    (0.0..=SANE_MAX).contains(&v)
}

/// Sane exposure: as [`is_sane`], and strictly positive.
fn is_sane_exposure(v: f64) -> bool {
    v > 0.0 && v <= SANE_MAX
}

/// Temporal adaptation of the tone map (twin of the end of
/// `ward_adjust.comp`).
///
/// If `reset`, or the state is not `valid`, or any stored value is not sane,
/// or the bin count changed (the GPU relies on the host to reset then), the
/// frame is copied into the state. Otherwise each entry moves in log2 space:
/// target = log2(max(F, 1e-30)), cur = log2(max(state, 1e-30)), speed =
/// `speed_up` if target > cur else `speed_down` (per second), a = 1 −
/// exp(−speed·dt) clamped to [0, 1] (NaN → 0), new = exp2(cur + (target −
/// cur)·a), clamped between the old value and F so rounding never overshoots.
/// A non-sane frame value leaves its entry unchanged, so one NaN frame cannot
/// poison the state (Unity "Stop the NaNs in Exposure"). Entries moving the
/// same way share one factor, so a non-decreasing state and frame stay
/// non-decreasing.
///
/// On a copy, a non-sane frame value keeps the old value if that is sane,
/// else 0 (LUT) or 1 (exposure), and `valid` is left false so the next frame
/// copies again; otherwise `valid` becomes true.
pub fn adapt_f64(state: &mut AdaptState, frame: &WardResult, reset: bool, speed_up: f64, speed_down: f64, dt: f64) {
    let stale = !state.valid
        || state.lut.len() != frame.lut.len()
        || !is_sane_exposure(state.exposure)
        || !state.lut.iter().all(|&v| is_sane(v));
    if reset || stale {
        copy_frame(state, frame);
        return;
    }
    let (up, down) = (adapt_factor(speed_up, dt), adapt_factor(speed_down, dt));
    for (s, &f) in state.lut.iter_mut().zip(&frame.lut) {
        if is_sane(f) {
            *s = adapt_value(*s, f, up, down);
        }
    }
    if is_sane_exposure(frame.exposure) {
        state.exposure = adapt_value(state.exposure, frame.exposure, up, down);
    }
    state.valid = true;
}

/// The reset branch of [`adapt_f64`].
fn copy_frame(state: &mut AdaptState, frame: &WardResult) {
    state.lut.resize(frame.lut.len(), 0.0);
    let mut all_sane = true;
    for (s, &f) in state.lut.iter_mut().zip(&frame.lut) {
        if is_sane(f) {
            *s = f;
        } else {
            all_sane = false;
            *s = if is_sane(*s) { *s } else { 0.0 };
        }
    }
    if is_sane_exposure(frame.exposure) {
        state.exposure = frame.exposure;
    } else {
        all_sane = false;
        state.exposure = if is_sane_exposure(state.exposure) { state.exposure } else { 1.0 };
    }
    state.valid = all_sane;
}

/// a = 1 − exp(−speed·dt), the fraction of the log2 distance covered this
/// frame; clamped to [0, 1], NaN (bad speed or dt) → 0 (no movement).
fn adapt_factor(speed: f64, dt: f64) -> f64 {
    let a = 1.0 - (-(speed * dt)).exp();
    if a >= 0.0 {
        a.min(1.0)
    } else {
        0.0
    }
}

/// One entry's step in log2 space towards `target` (both sane); a = 0 keeps
/// `cur` bit-exact rather than round-tripping it through log2/exp2.
fn adapt_value(cur: f64, target: f64, up: f64, down: f64) -> f64 {
    let (t, c) = (target.max(1e-30).log2(), cur.max(1e-30).log2());
    let a = if t > c { up } else { down };
    if a <= 0.0 {
        return cur;
    }
    (c + (t - c) * a).exp2().clamp(cur.min(target), cur.max(target))
}

#[cfg(test)]
mod tests {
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
}

/// A peaky test image's grey luminances (Ward's hard case, techniques.md §C): `peak_fraction`
/// of `n` pixels at two adjacent histogram bin centres (`log2_peak` and `log2_peak + bin`,
/// 3 : 2), the rest log-uniform over `span` stops centred on the peak. Deterministic per
/// `seed`; the tests and `whiteout bench` share it so both measure the same image.
pub fn peaky_image(n: usize, log2_peak: f64, bin: f64, peak_fraction: f64, span: f64, seed: u64) -> Vec<f32> {
    let mut rng = crate::rng::XorShift64(seed.max(1));
    let peak = (n as f64 * peak_fraction.clamp(0.0, 1.0)) as usize;
    (0..n)
        .map(|i| {
            let log2 = if i < peak * 3 / 5 {
                log2_peak
            } else if i < peak {
                log2_peak + bin
            } else {
                log2_peak + span * (rng.next_f64() - 0.5)
            };
            log2.exp2() as f32
        })
        .collect()
}
