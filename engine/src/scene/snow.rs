//! The `[snow]` block: snow that accumulates over time (the `snow` technique): how much lies at
//! the start, how fast it deposits (or, with a `[particles]` snow emitter, how many falling
//! flakes make one unit), and the most that can lie.
use super::error::SceneError;
use super::prt::Err;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SnowDef {
    /// Snow amount at time 0, in [0, 1].
    #[serde(default)]
    pub start: f32,
    /// Amount deposited per second. Without it the deposit follows the scene's snow emitters
    /// (their flakes per second over `flakes_per_unit`), or is 0.05 when there are none.
    pub rate: Option<f32>,
    /// Flakes emitted (count / lifetime, per second, over every snow emitter) per unit of
    /// deposit rate; default 20 000.
    pub flakes_per_unit: Option<f32>,
    /// The most snow that lies, in [0, 1].
    #[serde(default = "super::check::one")]
    pub max: f32,
}

/// The deposit rate of a scene with neither a rate nor a snow emitter.
const DEFAULT_RATE: f32 = 0.05;
/// Flakes per second per unit of deposit rate, by default: 4 000 flakes living 10 s deposit
/// 0.02 per second.
const DEFAULT_FLAKES_PER_UNIT: f32 = 20_000.0;

/// Snow accumulation (see [`SnowDef`]); `rate` is per second, already derived from the snow
/// emitters when the block asks for that.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snow {
    pub start: f32,
    pub rate: f32,
    pub max: f32,
    /// Whether `rate` follows the scene's snow emitters.
    pub from_emitters: bool,
}

impl Snow {
    /// The snow amount at simulated time `t` (seconds): start + rate·t, held in [0, max]; a
    /// script's `snow` replaces it where it is finite (clamped to [0, 1]). A closed form of the
    /// time, so frame k is the same from any start (`techniques::snow`).
    pub fn amount_at(&self, t: f64, script: Option<f32>) -> f32 {
        if let Some(a) = script.filter(|a| a.is_finite()) {
            return a.clamp(0.0, 1.0);
        }
        let t = if t.is_finite() { t.max(0.0) } else { 0.0 };
        ((self.start as f64 + self.rate as f64 * t).clamp(0.0, self.max as f64)) as f32
    }
}

// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(s: &Spanned<SnowDef>, snow_emission: Option<f32>, err: &Err) -> Result<Snow, SceneError> {
    let d = s.get_ref();
    let fail = |m: &str| Err(err(s.span(), m.to_string()));
    if !((0.0..=1.0).contains(&d.start) && (0.0..=1.0).contains(&d.max) && d.start <= d.max) {
        return fail("[snow] needs 0 <= start <= max <= 1");
    }
    if d.rate.is_some_and(|r| !(r >= 0.0 && r.is_finite())) {
        return fail("[snow] rate must be finite and >= 0 (amount per second)");
    }
    if d.flakes_per_unit.is_some_and(|f| !(f > 0.0 && f.is_finite())) {
        return fail("[snow] flakes_per_unit must be finite and > 0");
    }
    match (d.rate, d.flakes_per_unit, snow_emission) {
        (Some(_), Some(_), _) => fail("[snow] takes a rate or flakes_per_unit, not both"),
        (None, Some(_), None) => fail("[snow] flakes_per_unit needs a [particles] snow emitter"),
        (Some(rate), None, _) => Ok(Snow { start: d.start, rate, max: d.max, from_emitters: false }),
        (None, f, Some(flakes)) => Ok(Snow { start: d.start, rate: flakes / f.unwrap_or(DEFAULT_FLAKES_PER_UNIT), max: d.max, from_emitters: true }),
        (None, None, None) => Ok(Snow { start: d.start, rate: DEFAULT_RATE, max: d.max, from_emitters: false }),
    }
}
