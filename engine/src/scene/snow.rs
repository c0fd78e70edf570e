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
    /// Amount deposited per second while it snows (without a snow emitter).
    #[serde(default = "default_rate")]
    pub rate: f32,
    /// With a `[particles]` snow emitter: flakes emitted (count / lifetime, per second) per
    /// unit of deposit rate; the emitters' rate then sets the deposit rate.
    pub flakes_per_unit: Option<f32>,
    /// The most snow that lies, in [0, 1].
    #[serde(default = "super::check::one")]
    pub max: f32,
}

fn default_rate() -> f32 {
    0.05
}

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
    if !(d.rate >= 0.0 && d.rate.is_finite()) {
        return fail("[snow] rate must be finite and >= 0 (amount per second)");
    }
    match (d.flakes_per_unit, snow_emission) {
        (Some(f), _) if !(f > 0.0 && f.is_finite()) => fail("[snow] flakes_per_unit must be finite and > 0"),
        (Some(_), None) => fail("[snow] flakes_per_unit needs a [particles] snow emitter"),
        (Some(f), Some(flakes)) => Ok(Snow { start: d.start, rate: flakes / f, max: d.max, from_emitters: true }),
        (None, _) => Ok(Snow { start: d.start, rate: d.rate, max: d.max, from_emitters: false }),
    }
}
