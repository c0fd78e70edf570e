//! [`adapt_f64`]: the twin of `ward_adjust.comp`'s temporal adaptation of the tone map.
use super::WardResult;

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
