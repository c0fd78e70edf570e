//! The tone-map settings of a scene file, and their validation: the histogram's bin layout
//! and path, and the artist's S-curve controls. The `tonemap` technique
//! (`techniques::tonemap`) evaluates them; the scene loader checks them here, so a bad value is
//! reported at its line and column.
use super::Curve;

/// The most regular bins the GPU passes support (shared memory of `histogram_compute`).
pub const MAX_BINS: u32 = 2048;

/// Where the bins lie: `bins` regular bins over log2 scene luminance [log2_min, log2_max),
/// plus the underflow bin 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinLayout {
    pub bins: u32,
    pub log2_min: f32,
    pub log2_max: f32,
}

impl Default for BinLayout {
    /// 128 bins over 32 stops (2^−12 … 2^20): a quarter stop per bin, from deep shadow to a
    /// painted-down sun.
    fn default() -> Self {
        BinLayout { bins: 128, log2_min: -12.0, log2_max: 20.0 }
    }
}

impl BinLayout {
    pub fn validate(&self) -> std::result::Result<(), String> {
        if !(1..=MAX_BINS).contains(&self.bins) {
            return Err(format!("bins must be in 1..={MAX_BINS}, got {}", self.bins));
        }
        if !(self.log2_min.is_finite() && self.log2_max.is_finite() && self.log2_min < self.log2_max) {
            return Err(format!("the histogram range needs finite log2_min < log2_max, got [{}, {})", self.log2_min, self.log2_max));
        }
        if self.log2_min < -120.0 || self.log2_max > 120.0 {
            return Err("the histogram range must lie within 2^±120 (f32 luminance)".into());
        }
        Ok(())
    }

}

/// Which GPU pass builds the histogram.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HistogramPath {
    /// The seed's point scatter with additive blending.
    #[default]
    Scatter,
    /// Shared-memory and R32_UINT atomics.
    Compute,
}

impl HistogramPath {
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        match s {
            "scatter" => Ok(HistogramPath::Scatter),
            "compute" => Ok(HistogramPath::Compute),
            other => Err(format!("unknown histogram path {other:?}; expected scatter or compute")),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            HistogramPath::Scatter => "scatter",
            HistogramPath::Compute => "compute",
        }
    }
}

/// The artist's controls. See the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveControls {
    pub p0: [f64; 2],
    pub p1: [f64; 2],
    pub p4: [f64; 2],
    pub p5: [f64; 2],
    /// Where P2 lies on P1P4, in [0, 1].
    pub s2: f64,
    /// Where P3 lies on P1P4, in [s2, 1].
    pub s3: f64,
}

impl Default for CurveControls {
    /// A gentle film-like S: toe and shoulder slopes 0.5, mid-tone slope 4/3.
    fn default() -> Self {
        CurveControls { p0: [0.0, 0.0], p1: [0.2, 0.1], p4: [0.8, 0.9], p5: [1.0, 1.0], s2: 0.25, s3: 0.75 }
    }
}

impl CurveControls {
    /// Checks what makes the curve a monotonic function on [0, 1]; the message names the
    /// broken rule.
    pub fn validate(&self) -> Result<(), String> {
        let all = [self.p0, self.p1, self.p4, self.p5];
        if all.iter().flatten().chain([&self.s2, &self.s3]).any(|v| !v.is_finite()) {
            return Err("curve control values must be finite".into());
        }
        if all.iter().flatten().any(|v| !(0.0..=1.0).contains(v)) {
            return Err("curve points must lie in [0, 1] × [0, 1]".into());
        }
        if !(0.0 <= self.s2 && self.s2 <= self.s3 && self.s3 <= 1.0) {
            return Err(format!("curve needs 0 ≤ s2 ≤ s3 ≤ 1, got s2 = {}, s3 = {}", self.s2, self.s3));
        }
        for axis in 0..2 {
            let v: Vec<f64> = all.iter().map(|p| p[axis]).collect();
            if v.windows(2).any(|w| w[1] < w[0]) {
                let name = if axis == 0 { "x" } else { "y" };
                return Err(format!("curve points p0, p1, p4, p5 must have non-decreasing {name}"));
            }
        }
        if self.p0[0] >= self.p5[0] {
            return Err("curve needs p0.x < p5.x".into());
        }
        Ok(())
    }

}

/// The largest curve LUT (`lut_size`).
pub const MAX_CURVE_LUT: u32 = 4096;
/// The scene file's curve as the technique's controls.
pub fn curve_controls(c: &Curve) -> CurveControls {
    let d = |p: [f32; 2]| [p[0] as f64, p[1] as f64];
    CurveControls { p0: d(c.p0), p1: d(c.p1), p4: d(c.p4), p5: d(c.p5), s2: c.s2 as f64, s3: c.s3 as f64 }
}

