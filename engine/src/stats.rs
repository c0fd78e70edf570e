//! `stats.json`: what a capture measured. Keys follow conventions.md.
#![deny(unsafe_code)]
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct TransientBytesJson {
    pub unaliased: u64,
    pub aliased: u64,
    pub peak_live: u64,
}

/// What a pass's GPU time means on `device`: on llvmpipe, draws are binned and rasterized after
/// their closing timestamp, and timestamps around dispatches read ~0 however long the dispatch
/// (`timestamp_check` measured both), so its pass times do not measure passes (the frame's
/// wall time does).
pub fn pass_time_note(device: &str) -> &'static str {
    if device.contains("llvmpipe") {
        "llvmpipe: its timestamps do not measure passes (draws are rasterized after their timestamps; dispatches read ~0 however long they run: see timestamp_check) — the frame's wall time holds"
    } else {
        "GPU timestamps"
    }
}

/// A median and a 90th percentile, ms.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct FrameMs {
    pub median: f64,
    pub p90: f64,
}

impl FrameMs {
    pub fn of(samples: &[f64]) -> Self {
        FrameMs { median: median(samples), p90: quantile(samples, 0.9) }
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct Stats {
    pub scene: String,
    pub validation_errors: u32,
    pub validation_warnings: u32,
    pub nonfinite_pixels: u64,
    pub passes: Vec<String>,
    pub culled_passes: Vec<String>,
    /// Median GPU time per live pass over the captured frames, from timestamp queries.
    pub pass_gpu_ms: BTreeMap<String, f64>,
    /// Each live pass's GPU time per captured frame (ms), in frame order: what `pass_gpu_ms`
    /// is the median of (for quantiles and per-frame sums; not in stats.json).
    #[serde(skip)]
    pub pass_gpu_samples: BTreeMap<String, Vec<f64>>,
    pub transient_bytes: TransientBytesJson,
    /// Wall time per frame (host: begin → GPU done) over the captured frames. On llvmpipe the
    /// figure that holds for a whole frame (its draw timestamps do not measure the draws).
    pub frame_wall_ms: FrameMs,
    /// Each captured frame's wall time (ms), in frame order (not in stats.json).
    #[serde(skip)]
    pub frame_wall_samples: Vec<f64>,
    /// Barrier batches of the plan (`vkCmdPipelineBarrier2` calls per frame), as `whiteout
    /// graph --json` reports them.
    pub barriers: usize,
    pub frames: u32,
    pub width: u32,
    pub height: u32,
    pub device: String,
    /// The driver's `driverInfo` (Mesa's version and its LLVM on lavapipe).
    pub driver: String,
    /// Whether the Khronos validation layers (with synchronization validation) were on.
    pub validation: bool,
    /// The last frame's SH lighting from `sh_project` (order² RGB rows, conventions.md's
    /// basis), when the scene has a `[prt]` hero.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sh_coefficients: Option<Vec<[f32; 3]>>,
    /// What the scene's techniques measured (`seam::Technique::stats`), at the top level of
    /// stats.json: `morph_targets_active`, `morph_chunks_visited` (morph), `wrinkle_path`
    /// (cloth), …
    #[serde(flatten)]
    pub techniques: BTreeMap<String, serde_json::Value>,
}

/// The `q`-quantile (0 ≤ q ≤ 1) of the finite samples, nearest rank; 0 for none.
pub fn quantile(samples: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    let rank = (q.clamp(0.0, 1.0) * s.len() as f64).ceil() as usize;
    s[rank.clamp(1, s.len()) - 1]
}

/// The median of a non-empty sample (the mean of the two middle values for even counts).
pub fn median(samples: &[f64]) -> f64 {
    let mut s: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) }
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_are_nearest_rank() {
        let s: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(quantile(&s, 0.9), 9.0);
        assert_eq!(quantile(&s, 0.5), 5.0);
        assert_eq!(quantile(&s, 1.0), 10.0);
        assert_eq!(quantile(&[f64::NAN, 3.0], 0.9), 3.0);
        assert_eq!(quantile(&[], 0.9), 0.0);
    }

    #[test]
    fn median_of_odd_and_even_samples() {
        assert_eq!(super::median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(super::median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(super::median(&[]), 0.0);
    }
}
