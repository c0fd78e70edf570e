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
    /// Per live pass, the debug names of the pipelines it bound in the last frame.
    pub pass_pipelines: BTreeMap<String, Vec<String>>,
    /// Per live pass, the bytes it declares it reads and writes ([`PassBytes`]).
    pub pass_bytes: BTreeMap<String, PassBytes>,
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
    /// Triangles a frame, from the passes' pipeline-statistics queries (absent where the device
    /// does not count): see [`Triangles`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub triangles: Option<Triangles>,
    /// Per live pass, what it made the device do a frame (means over the captured frames).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub invocations: Option<BTreeMap<String, Invocations>>,
    /// What the scene's techniques measured (`seam::Technique::stats`), at the top level of
    /// stats.json: `morph_targets_active`, `morph_chunks_visited` (morph), `wrinkle_path`
    /// (cloth), …
    #[serde(flatten)]
    pub techniques: BTreeMap<String, serde_json::Value>,
}

/// What a pass declares it touches: each resource it reads, and each it writes, whole (all
/// mips, layers and MSAA samples), once per direction; and its colour attachments. A model's
/// input (`whiteout gpu-model`), not a measurement of memory traffic.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct PassBytes {
    pub read: u64,
    pub written: u64,
    pub colour_attachments: u32,
}

/// A count's mean and peak over the captured frames.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct AveragePeak {
    pub average: f64,
    pub peak: u64,
}

impl AveragePeak {
    pub fn of(per_frame: impl IntoIterator<Item = u64>) -> Self {
        let (mut sum, mut n, mut peak) = (0.0, 0usize, 0u64);
        for x in per_frame {
            sum += x as f64;
            n += 1;
            peak = peak.max(x);
        }
        AveragePeak { average: if n == 0 { 0.0 } else { sum / n as f64 }, peak }
    }
}

/// Triangles a frame: the primitives that reached the clipper (`CLIPPING_INVOCATIONS`: after
/// any geometry shader, before clipping and culling) in the passes whose pipelines all hand it
/// triangles, summed, as the seed counts "triangles a frame" (its 1,069,503 average, 2,150,521
/// peak). The points and lines (the histogram's one point a pixel, debug views' lines, the
/// wrinkle geometry shader's points), and every primitive of a pass that draws both kinds,
/// are `points_and_lines`.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Triangles {
    pub average: f64,
    pub peak: u64,
    pub per_pass: BTreeMap<String, AveragePeak>,
    pub points_and_lines: AveragePeak,
}

/// One pass's work a frame, mean over the captured frames: primitives assembled and clipped,
/// and shader invocations by stage.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Invocations {
    pub input_primitives: f64,
    pub clipping_primitives: f64,
    pub vertex: f64,
    pub fragment: f64,
    pub compute: f64,
}

/// `triangles` and `invocations` from each frame's pass statistics (`names[i]` is pass `i`).
pub fn work(names: &[String], frames: &[Vec<rendergraph::executor::PassStatistics>]) -> (Triangles, BTreeMap<String, Invocations>) {
    let mean = |f: &dyn Fn(&rendergraph::executor::PassStatistics) -> u64, i: usize| AveragePeak::of(frames.iter().map(|s| f(&s[i]))).average;
    let only_triangles = |s: &rendergraph::executor::PassStatistics| s.drew.triangles && !s.drew.points_or_lines;
    let mut per_pass = BTreeMap::new();
    let mut invocations = BTreeMap::new();
    for (i, name) in names.iter().enumerate() {
        if frames.first().is_some_and(|f| only_triangles(&f[i])) {
            per_pass.insert(name.clone(), AveragePeak::of(frames.iter().map(|s| s[i].clipping_invocations)));
        }
        let inv = Invocations {
            input_primitives: mean(&|s| s.input_primitives, i),
            clipping_primitives: mean(&|s| s.clipping_primitives, i),
            vertex: mean(&|s| s.vertex_invocations, i),
            fragment: mean(&|s| s.fragment_invocations, i),
            compute: mean(&|s| s.compute_invocations, i),
        };
        invocations.insert(name.clone(), inv);
    }
    let sum = |f: &[rendergraph::executor::PassStatistics], triangles: bool| f.iter().filter(|p| only_triangles(p) == triangles).map(|p| p.clipping_invocations).sum::<u64>();
    let total = AveragePeak::of(frames.iter().map(|f| sum(f, true)));
    let points_and_lines = AveragePeak::of(frames.iter().map(|f| sum(f, false)));
    (Triangles { average: total.average, peak: total.peak, per_pass, points_and_lines }, invocations)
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
