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

mod adapt;
#[cfg(test)]
mod tests;

pub use adapt::{adapt_f64, AdaptState};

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
