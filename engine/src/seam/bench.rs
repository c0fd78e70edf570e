//! A technique's bench group: rows of what each of its knobs buys in accuracy (against its
//! reference, an f64 twin where there is one) beside what it costs in time, measured on the
//! bench's device. Registered with the technique (`Registration::bench`); `whiteout bench`
//! runs every registered group after its own and writes their rows with the rest.
use crate::context::Context;
use crate::error::Result;

/// A group: the name `--filter` selects it by, its knobs and how its rows are measured.
pub struct BenchGroup {
    pub name: &'static str,
    pub knobs: &'static [BenchKnob],
    pub run: fn(&BenchSetup<'_>) -> Result<Vec<BenchRow>>,
}

/// A knob and what its error is measured against (`f64 twin`, …).
pub struct BenchKnob {
    pub name: &'static str,
    pub reference: &'static str,
}

/// Renders `frames` frames of a scene at a size, as `capture` does: the last frame's linear
/// HDR (RGBA f16) and what was measured. The bench driver hands it in, so that a technique's
/// group needs no frame loop of its own.
pub type Render<'a> = dyn Fn(crate::scene::Scene, (u32, u32), u32) -> Result<(Vec<half::f16>, crate::stats::Stats)> + 'a;

/// What a group measures with: the device, the command line's frame size and runs, and the
/// capture loop.
pub struct BenchSetup<'a> {
    pub ctx: &'a Context,
    pub width: u32,
    pub height: u32,
    pub runs: u32,
    pub render: &'a Render<'a>,
}

/// One row: a knob's value, its error (with the metric's words), and the GPU time of its
/// passes and the wall time of each run, one sample a run.
pub struct BenchRow {
    pub knob: &'static str,
    pub value: String,
    pub error: f64,
    pub metric: String,
    pub gpu_ms: Vec<f64>,
    pub wall_ms: Vec<f64>,
    /// Whether `value` is what a scene gets when it leaves the knob out.
    pub default: bool,
}
