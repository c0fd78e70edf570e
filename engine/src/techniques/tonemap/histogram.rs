//! The log-luminance histogram: its bin layout (conventions.md), the f64 CPU twin, and the two
//! GPU passes that build it.
//!
//! - `histogram_scatter` is the seed's algorithm: one point per pixel, the vertex shader bins
//!   the pixel and turns the bin into a position, additive blending counts. Counters are
//!   R32_SFLOAT, exact only up to 2^24, so pixel i goes to sub-histogram row `i % rows`, with
//!   `rows` chosen so that no row can pass 2^24 even when every pixel lands in one bin, and
//!   `histogram_reduce` sums the rows exactly into u32.
//! - `histogram_compute` builds the same counts with shared-memory and R32_UINT atomics (the
//!   portable path: R32_SFLOAT blending is not mandatory in Vulkan). It is also the fallback
//!   where the device cannot blend R32_SFLOAT.
//!
//! Both bin through `glsl/include/histogram.glsl` against the same f32 edge table
//! (`BinLayout::edges`), so they agree exactly. The f64 twin (`histogram_f64`,
//! `BinLayout::bin_of_f64`) never sees that table: it bins from the layout's parameters alone,
//! log2 of the f64 luminance against log2_min + k·w, and agrees with the GPU except for pixels
//! within `near_edge_bound` of an f64 edge 2^(log2_min + k·w) (the GPU's f32 luminance error
//! plus the f32 rounding of the uploaded edge), which it counts in `CpuHistogram::near_edge`.
use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::memory::Buffer;
pub use crate::scene::tone::{BinLayout, HistogramPath, MAX_BINS};
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, ImageDesc, ImageHandle, LoadOp, PassKind, Stage};

/// Largest integer an f32 counter holds exactly.
pub const F32_EXACT: u64 = 1 << 24;
/// The scatter target's format.
pub const COUNTER_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

/// How many f32 ulps the GPU's luminance may differ from the f64 one: the three products
/// round (½ ulp each, at most ½ ulp of the result since all terms are ≥ 0), the two sums round
/// (½ ulp each), and the f32 weights differ from the decimal ones by < ½ ulp: under 2 ulps;
/// 3 leaves room for a fused multiply-add ordering. With signed channels the same sum holds
/// with ulps of Σ w_i·|c_i| (the scale every rounding is bounded by) instead of the result.
pub const EDGE_ULPS: f64 = 3.0;

/// `histogram_bad`'s threshold in histogram.glsl: a channel is bad unless |c| < it. The
/// shader's literal `3.0e38` is an f32, so the twin compares against that f32 value.
const BAD_CHANNEL: f64 = 3.0e38_f32 as f64;

/// A bound on the twin's own f64 error, relative to the luminance scale and to the edge:
/// the edge's exponent log2_min + (log2_max − log2_min)·j/bins takes three relative roundings
/// of a value ≤ 240 and one sum ≤ 120 in magnitude (< 9e-14 stops), which exp2 turns into
/// < 7e-14 relative, plus an ulp of its own; the luminance rounds six times (< 7e-16 of
/// Σ w_i·|c_i|). 1e-13 covers both. `bin_of_f64`'s floor of log2 (an ulp of |log2| ≤ 128 on
/// top) can only disagree with these edges within < 2e-13 stops of one, far inside the bound.
const TWIN_F64_REL: f64 = 1e-13;

/// How far (absolute) a pixel's f64 luminance must lie from the f64 edge `edge` for the GPU
/// to be sure to bin it on the same side; `scale` is Σ w_i·|c_i| (the luminance itself when no
/// channel is negative). With ε = `f32::EPSILON` (an f32 ulp of x is at most ε·|x|):
///
/// - the GPU's f32 luminance is within `EDGE_ULPS`·ε·scale of the exact one (`EDGE_ULPS`);
/// - the edge it compares against is 2^(log2_min + j·w) rounded to f32 on upload: within
///   ½ ulp, ≤ ½·ε·edge, of the exact edge;
/// - Vulkan lets the GPU flush denormals: each of the three products and two sums then loses
///   less than `f32::MIN_POSITIVE` (absolute; only matters for layouts near 2^−120);
/// - the twin's own f64 rounding, `TWIN_F64_REL`·(scale + edge).
///
/// (GPU luminance − GPU edge) and (exact luminance − exact edge) differ by at most the sum, so
/// when |lum − edge| exceeds it both compare the same way, and the GPU's `≥` / `<` (and the
/// underflow `>`) decide as the twin's do.
pub fn near_edge_bound(scale: f64, edge: f64) -> f64 {
    let eps = f32::EPSILON as f64;
    EDGE_ULPS * eps * scale + 0.5 * eps * edge + 5.0 * f32::MIN_POSITIVE as f64 + TWIN_F64_REL * (scale + edge)
}

impl BinLayout {
    /// Stops per bin.
    pub fn width(&self) -> f64 {
        (self.log2_max as f64 - self.log2_min as f64) / self.bins as f64
    }

    /// The GPU's edge table, uploaded as it is: `bins + 1` thresholds, edge j =
    /// 2^(log2_min + j·w), computed in f64 and rounded to f32. The f64 twin does not use it.
    pub fn edges(&self) -> Vec<f32> {
        let w = self.width();
        (0..=self.bins).map(|j| (self.log2_min as f64 + j as f64 * w).exp2() as f32).collect()
    }

    /// log2 luminance at the centre of regular bin k (1-based).
    pub fn centre_log2(&self, k: usize) -> f64 {
        self.log2_min as f64 + (k as f64 - 0.5) * self.width()
    }

    /// The twin's edge j in f64 from the layout's parameters, never rounded to f32:
    /// 2^(log2_min + j·(log2_max − log2_min)/bins).
    pub fn edge_f64(&self, j: u32) -> f64 {
        let (lo, hi) = (self.log2_min as f64, self.log2_max as f64);
        (lo + (hi - lo) * j as f64 / self.bins as f64).exp2()
    }

    /// The bin of an RGB pixel, in f64 from the layout alone (the f64 twin of
    /// `histogram_bin` in histogram.glsl): bin 0 if a channel is non-finite or |c| ≥ 3e38
    /// (the shader's f32 literal) or the luminance is ≤ 2^log2_min; else regular bin
    /// k = ⌊(log2 lum − log2_min)·bins/(log2_max − log2_min)⌋ + 1, so that bin k covers
    /// [edge k−1, edge k), clamped to 1..=bins (everything above 2^log2_max goes to the last).
    pub fn bin_of_f64(&self, rgb: [f64; 3]) -> usize {
        if bad_f64(rgb) {
            return 0;
        }
        let lum = luminance_f64(rgb);
        if !(lum > self.edge_f64(0)) {
            return 0;
        }
        let (lo, hi) = (self.log2_min as f64, self.log2_max as f64);
        let t = (lum.log2() - lo) * self.bins as f64 / (hi - lo);
        (t.floor() as i64 + 1).clamp(1, self.bins as i64) as usize
    }

    /// Whether the GPU may put `rgb` (twin bin `k`, from `bin_of_f64`) in bin k ± 1: its f64
    /// luminance lies within `near_edge_bound` of an edge the GPU compares it against. Those
    /// are edge 0 for underflow that is not bad (the GPU's `lum > edge 0`), edges k − 1 and k
    /// for a regular bin, and only edge bins − 1 for the last bin (the GPU never compares
    /// against edge `bins`: the overflow clamp). Bad pixels are underflow on both sides.
    pub fn near_edge_f64(&self, rgb: [f64; 3], k: usize) -> bool {
        if bad_f64(rgb) {
            return false;
        }
        let lum = luminance_f64(rgb);
        let scale = luminance_f64(rgb.map(f64::abs));
        let near = |j: usize| {
            let e = self.edge_f64(j as u32);
            (lum - e).abs() <= near_edge_bound(scale, e)
        };
        match k {
            0 => near(0),
            k if k == self.bins as usize => near(k - 1),
            k => near(k - 1) || near(k),
        }
    }
}

/// A channel `histogram_bad` sends to underflow: non-finite or |c| ≥ the shader's 3e38.
fn bad_f64(rgb: [f64; 3]) -> bool {
    rgb.iter().any(|c| !(c.abs() < BAD_CHANNEL))
}

/// Rec. 709 luminance (conventions.md), in f64.
pub fn luminance_f64(c: [f64; 3]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The f64 twin's result: counts per bin, and how many pixels lie so close to an edge that the
/// GPU may put them in the neighbouring bin.
#[derive(Clone, Debug, PartialEq)]
pub struct CpuHistogram {
    pub counts: Vec<u64>,
    /// `near_edge[k]`: pixels counted in bin k that the GPU may count in bin k ± 1
    /// (`BinLayout::near_edge_f64`).
    pub near_edge: Vec<u64>,
}

/// The f64 CPU twin of both GPU passes, over RGB pixels: bins from the layout alone
/// (`BinLayout::bin_of_f64`), never from the GPU's f32 edge table.
pub fn histogram_f64(layout: &BinLayout, pixels: impl Iterator<Item = [f64; 3]>) -> CpuHistogram {
    let n = layout.bins as usize + 1;
    let mut h = CpuHistogram { counts: vec![0; n], near_edge: vec![0; n] };
    for rgb in pixels {
        let k = layout.bin_of_f64(rgb);
        h.counts[k] += 1;
        if layout.near_edge_f64(rgb, k) {
            h.near_edge[k] += 1;
        }
    }
    h
}

/// Checks GPU counts against the CPU twin: equal totals, and each bin off by no more than the
/// near-edge pixels of it and its neighbours. Returns the first violation.
pub fn compare_with_twin(gpu: &[u64], cpu: &CpuHistogram) -> std::result::Result<(), String> {
    if gpu.len() != cpu.counts.len() {
        return Err(format!("{} GPU bins against {} CPU bins", gpu.len(), cpu.counts.len()));
    }
    let (sg, sc): (u64, u64) = (gpu.iter().sum(), cpu.counts.iter().sum());
    if sg != sc {
        return Err(format!("GPU counts sum to {sg}, the CPU's to {sc}"));
    }
    for k in 0..gpu.len() {
        let slack: u64 = cpu.near_edge[k.saturating_sub(1)..(k + 2).min(gpu.len())].iter().sum();
        if gpu[k].abs_diff(cpu.counts[k]) > slack {
            return Err(format!("bin {k}: GPU {} vs CPU {} (only {slack} pixels lie near its edges)", gpu[k], cpu.counts[k]));
        }
    }
    Ok(())
}

/// Sub-histogram rows for the scatter pass: the fewest that keep every row ≤ 2^24 counts.
pub fn scatter_rows(pixels: u64) -> u32 {
    pixels.div_ceil(F32_EXACT).max(1) as u32
}

/// The histogram's GPU objects.
pub struct Histogram {
    pub layout: BinLayout,
    /// The path in use: `Scatter` falls back to `Compute` where R32_SFLOAT cannot blend.
    pub path: HistogramPath,
    scatter: Option<Pipeline>,
    reduce: Pipeline,
    compute: Pipeline,
    edges: Buffer,
    sampler: vk::Sampler,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ScatterPush {
    width: u32,
    bins: u32,
    rows: u32,
    log2_min: f32,
    inv_width: f32,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ReducePush {
    bins: u32,
    rows: u32,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ComputePush {
    width: u32,
    height: u32,
    bins: u32,
    log2_min: f32,
    inv_width: f32,
}

fn slot(binding: u32, ty: vk::DescriptorType, stages: vk::ShaderStageFlags) -> SlotDesc {
    SlotDesc { binding, ty, stages }
}

impl Histogram {
    /// Makes the pipelines and the edge table. `path` is what the caller asks for; a scatter
    /// request on a device that cannot blend R32_SFLOAT gets the compute path (logged).
    pub fn new(ctx: &Context, layout: BinLayout, path: HistogramPath) -> Result<Self> {
        layout.validate().map_err(|e| EngineError::Io { path: "histogram".into(), reason: e })?;
        let path = if path == HistogramPath::Scatter && !ctx.can_blend(COUNTER_FORMAT) {
            log::warn!("this device cannot blend R32_SFLOAT: the histogram uses the compute path");
            HistogramPath::Compute
        } else {
            path
        };
        let (c, v) = (vk::ShaderStageFlags::COMPUTE, vk::ShaderStageFlags::VERTEX);
        let (sampled, storage) = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_BUFFER);
        let scatter = if path == HistogramPath::Scatter {
            let additive = crate::context::additive_blend(vk::ColorComponentFlags::R);
            let slots = [slot(0, sampled, v), slot(1, storage, v)];
            let desc = crate::context::GraphicsDesc {
                color_formats: &[COUNTER_FORMAT],
                slots: &slots,
                push_constant_bytes: std::mem::size_of::<ScatterPush>() as u32,
                blend: Some(additive),
                topology: vk::PrimitiveTopology::POINT_LIST,
                ..crate::context::GraphicsDesc::new(
                    whiteout_spirv::get("tonemap/histogram_scatter.vert")?,
                    whiteout_spirv::get("tonemap/histogram_scatter.frag")?,
                )
            };
            Some(ctx.graphics_pipeline("tonemap.histogram_scatter", &desc)?)
        } else {
            None
        };
        let reduce = ctx.compute_pipeline(
            "tonemap.histogram_reduce",
            whiteout_spirv::get("tonemap/histogram_reduce.comp")?,
            &[slot(0, sampled, c), slot(1, storage, c)],
            std::mem::size_of::<ReducePush>() as u32,
        )?;
        let compute = ctx.compute_pipeline(
            "tonemap.histogram_compute",
            whiteout_spirv::get("tonemap/histogram_compute.comp")?,
            &[slot(0, sampled, c), slot(1, storage, c), slot(2, storage, c)],
            std::mem::size_of::<ComputePush>() as u32,
        )?;
        let edges = Buffer::with_data(ctx, "histogram_edges", vk::BufferUsageFlags::STORAGE_BUFFER, &layout.edges())?;
        Ok(Histogram { layout, path, scatter, reduce, compute, edges, sampler: ctx.sampler(false)? })
    }

    pub fn destroy(self, ctx: &Context) {
        if let Some(p) = &self.scatter {
            ctx.release_pipeline(p);
        }
        ctx.release_pipeline(&self.reduce);
        ctx.release_pipeline(&self.compute);
        self.edges.destroy(ctx);
        ctx.release_sampler(self.sampler);
    }

    /// The counts buffer: `bins + 1` u32.
    pub fn counts_desc(&self) -> BufferDesc {
        BufferDesc { size: (self.layout.bins as u64 + 1) * 4, usage: vk::BufferUsageFlags::empty() }
    }

    /// Adds the histogram passes of the path in use over `hdr` (a single-sample float image of
    /// `width` × `height`) and returns the counts buffer.
    pub fn add_passes(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32) -> BufferHandle {
        self.add_path(g, self.path, hdr, width, height)
    }

    /// As `add_passes`, with the path chosen by the caller (tests, bench). A scatter request
    /// on a device without R32_SFLOAT blending gets the compute path.
    pub fn add_path(&self, g: &mut FrameGraph, path: HistogramPath, hdr: &ImageHandle, width: u32, height: u32) -> BufferHandle {
        match (path, &self.scatter) {
            (HistogramPath::Scatter, Some(p)) => self.add_scatter(g, *p, hdr, width, height, scatter_rows(width as u64 * height as u64)),
            _ => self.add_compute(g, hdr, width, height),
        }
    }

    /// The scatter pass with an explicit row count (a test forces one row to show what 2^24 does).
    pub fn add_scatter_rows(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32, rows: u32) -> Option<BufferHandle> {
        self.scatter.map(|p| self.add_scatter(g, p, hdr, width, height, rows))
    }

    fn add_scatter(&self, g: &mut FrameGraph, pipeline: Pipeline, hdr: &ImageHandle, width: u32, height: u32, rows: u32) -> BufferHandle {
        let l = self.layout;
        let mut target = g.create_image("histogram_rows", ImageDesc::new_2d(COUNTER_FORMAT, l.bins + 1, rows));
        let (hdr_id, edges, sampler) = (hdr.id(), self.edges.buffer, self.sampler);
        let push = ScatterPush { width, bins: l.bins, rows, log2_min: l.log2_min, inv_width: (1.0 / l.width()) as f32 };
        let mut pass = g.add_pass("histogram_scatter", PassKind::Raster);
        pass.read_image(hdr, Access::SampledRead(Stage::Vertex));
        pass.color_attachment(&mut target, LoadOp::Clear([0.0; 4]));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::Sampled { binding: 0, image: hdr_id, sampler }, Binding::ExternalStorage { binding: 1, buffer: edges }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.draw(width * height, 1);
        });
        let mut counts = g.create_buffer("histogram_counts", self.counts_desc());
        let (reduce, target_id, counts_id, sampler) = (self.reduce, target.id(), counts.id(), self.sampler);
        let push = ReducePush { bins: l.bins, rows };
        let mut pass = g.add_pass("histogram_reduce", PassKind::Compute);
        // Sampled, not a storage image: a render target with storage usage is slow on AMD
        // (best practices' DontUseStorageRenderTargets), and texelFetch reads it exactly.
        pass.read_image(&target, Access::SampledRead(Stage::Compute));
        pass.write_buffer(&mut counts, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&reduce);
            ctx.push_bindings(&reduce, &[Binding::Sampled { binding: 0, image: target_id, sampler }, Binding::StorageBuffer { binding: 1, buffer: counts_id }]);
            ctx.push_constants(&reduce, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch((l.bins + 1).div_ceil(64), 1, 1);
        });
        counts
    }

    fn add_compute(&self, g: &mut FrameGraph, hdr: &ImageHandle, width: u32, height: u32) -> BufferHandle {
        let l = self.layout;
        let mut counts = g.create_buffer("histogram_counts", self.counts_desc());
        let counts_id = counts.id();
        let mut pass = g.add_pass("histogram_clear", PassKind::Transfer);
        pass.write_buffer(&mut counts, Access::ClearDst);
        pass.record(move |ctx| ctx.fill_buffer(counts_id, 0));
        let (pipeline, hdr_id, edges, sampler) = (self.compute, hdr.id(), self.edges.buffer, self.sampler);
        let push = ComputePush { width, height, bins: l.bins, log2_min: l.log2_min, inv_width: (1.0 / l.width()) as f32 };
        let mut pass = g.add_pass("histogram_compute", PassKind::Compute);
        pass.read_image(hdr, Access::SampledRead(Stage::Compute));
        pass.write_buffer(&mut counts, Access::StorageReadWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(
                &pipeline,
                &[
                    Binding::Sampled { binding: 0, image: hdr_id, sampler },
                    Binding::ExternalStorage { binding: 1, buffer: edges },
                    Binding::StorageBuffer { binding: 2, buffer: counts_id },
                ],
            );
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(width.div_ceil(16), height.div_ceil(16), 1);
        });
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_follows_conventions() {
        let l = BinLayout { bins: 4, log2_min: 0.0, log2_max: 4.0 };
        assert_eq!(l.edges(), vec![1.0, 2.0, 4.0, 8.0, 16.0], "the GPU's table");
        assert_eq!((0..=4).map(|j| l.edge_f64(j)).collect::<Vec<_>>(), vec![1.0, 2.0, 4.0, 8.0, 16.0], "the twin's edges");
        assert_eq!(l.bin_of_f64([0.0; 3]), 0, "black is underflow");
        assert_eq!(l.bin_of_f64([1.0; 3]), 0, "2^log2_min itself is underflow");
        assert_eq!(l.bin_of_f64([1.5; 3]), 1);
        assert_eq!(l.bin_of_f64([2.0; 3]), 2, "a lower edge belongs to its bin");
        assert_eq!(l.bin_of_f64([16.0; 3]), 4, "log2_max goes to the last bin");
        assert_eq!(l.bin_of_f64([1e30; 3]), 4);
        assert_eq!(l.bin_of_f64([f64::NAN, 1.0, 1.0]), 0);
        assert_eq!(l.bin_of_f64([f64::INFINITY, 1.0, 1.0]), 0);
        assert_eq!(l.bin_of_f64([-5.0, 1.0, 1.0]), 0, "negative luminance");
        // The shader's `abs(c) < 3.0e38` is against an f32 literal.
        let bad = 3.0e38_f32;
        assert_eq!(l.bin_of_f64([bad as f64, 0.0, 0.0]), 0, "|c| at the f32 3e38 is underflow");
        assert_eq!(l.bin_of_f64([0.0, -(bad as f64), 1e30]), 0);
        assert_eq!(l.bin_of_f64([f32::from_bits(bad.to_bits() - 1) as f64, 0.0, 0.0]), 4, "just below it is overflow");
    }

    /// A model of `histogram_bin` (histogram.glsl) in f32, to check the twin's bound: the
    /// luminance as the shader's dot product (sums in order, or fused multiply-adds), then the
    /// comparisons against the table the shader reads (the model is the GPU side, so it takes
    /// `edges()`; the twin never does).
    fn gpu_model_bin(c: [f32; 3], edges: &[f32], bins: usize, fused: bool) -> usize {
        let w = [0.2126f32, 0.7152, 0.0722];
        let lum = if fused { c[2].mul_add(w[2], c[1].mul_add(w[1], c[0] * w[0])) } else { c[0] * w[0] + c[1] * w[1] + c[2] * w[2] };
        if c.iter().any(|x| !(x.abs() < 3.0e38f32)) || !(lum > edges[0]) {
            return 0;
        }
        edges.partition_point(|&e| e <= lum).min(bins)
    }

    fn model_counts(l: &BinLayout, px: &[[f32; 3]], fused: bool) -> Vec<u64> {
        let edges = l.edges();
        let mut counts = vec![0u64; l.bins as usize + 1];
        for &c in px {
            counts[gpu_model_bin(c, &edges, l.bins as usize, fused)] += 1;
        }
        counts
    }

    fn widen(px: &[[f32; 3]]) -> impl Iterator<Item = [f64; 3]> + '_ {
        px.iter().map(|c| c.map(|v| v as f64))
    }

    /// Grey, tinted and signed (a negative red) colours; divided by their luminance where used.
    const TINTS: [[f64; 3]; 4] = [[1.0, 1.0, 1.0], [0.6, 1.1, 1.4], [-0.5, 1.4, 0.3], [3.0, 0.2, 0.1]];

    /// Pixels of each tint whose luminance is `v` moved by up to `ulps` f32 ulps either way.
    fn around(v: f32, ulps: i32) -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        for d in -ulps..=ulps {
            let x = f32::from_bits((v.to_bits() as i32 + d) as u32) as f64;
            for t in TINTS {
                let lt = luminance_f64(t);
                out.push(t.map(|c| (x * c / lt) as f32));
            }
        }
        out
    }

    #[test]
    fn the_near_edge_bound_covers_an_f32_model_of_the_gpu() {
        for l in [BinLayout::default(), BinLayout { bins: 2048, ..BinLayout::default() }, BinLayout { bins: 7, log2_min: -119.5, log2_max: -100.25 }, BinLayout { bins: 1, log2_min: 0.3, log2_max: 1.7 }] {
            // Pixels on and within 6 f32 ulps of every uploaded edge.
            let px: Vec<[f32; 3]> = l.edges().iter().flat_map(|&e| around(e, 6)).collect();
            let twin = histogram_f64(&l, widen(&px));
            let mut moved = 0;
            for fused in [false, true] {
                let gpu = model_counts(&l, &px, fused);
                compare_with_twin(&gpu, &twin).unwrap_or_else(|e| panic!("{l:?}, fused {fused}: {e}"));
                moved += gpu.iter().zip(&twin.counts).filter(|(g, c)| g != c).count();
            }
            assert!(moved > 0, "{l:?}: the model never bins unlike the twin, so the check shows nothing");
            // Twice the bound from every f64 edge (the signed tint's Σ w·|c| is 1.23 times its
            // luminance; the f32 channels move it by another 2^−24): nothing is near, and the
            // model agrees pixel for pixel. Away from the denormals the bound for a grey pixel
            // is (EDGE_ULPS + ½)·2^−23 ≈ 4.2e-7 relative: a few f32 ulps.
            let off = |e: f64| 2.0 * near_edge_bound(1.25 * e, e) / e;
            if l.log2_min > -100.0 {
                let e = l.edge_f64(0);
                assert!(near_edge_bound(e, e) / e < 4.2e-7, "{l:?}: the bound is {} relative", near_edge_bound(e, e) / e);
            }
            let far: Vec<[f32; 3]> = (0..=l.bins)
                .map(|j| l.edge_f64(j))
                .flat_map(|e| [1.0 - off(e), 1.0 + off(e)].map(|f| e * f))
                .flat_map(|x| TINTS.map(|t| t.map(|c| (x * c / luminance_f64(t)) as f32)))
                .collect();
            let twin = histogram_f64(&l, widen(&far));
            assert!(twin.near_edge.iter().all(|&n| n == 0), "{l:?}: twice the bound from an edge counted as near: {:?}", twin.near_edge);
            for fused in [false, true] {
                assert_eq!(model_counts(&l, &far, fused), twin.counts, "{l:?}, fused {fused}");
            }
        }
    }

    #[test]
    fn the_twin_bins_against_its_own_f64_edges_not_the_uploaded_table() {
        let l = BinLayout::default();
        let table = l.edges();
        let mut checked = 0;
        for j in 1..l.bins {
            let (exact, uploaded) = (l.edge_f64(j), table[j as usize] as f64);
            if exact == uploaded {
                continue;
            }
            // Between the exact edge and its f32 rounding the two disagree; the twin follows
            // the exact edge and calls the pixel near.
            let x = 0.5 * (exact + uploaded);
            let want = if x >= exact { j as usize + 1 } else { j as usize };
            let table_says = table.partition_point(|&e| e as f64 <= x);
            assert_ne!(want, table_says);
            assert_eq!(l.bin_of_f64([x; 3]), want, "edge {j}: {exact} vs uploaded {uploaded}");
            assert!(l.near_edge_f64([x; 3], want), "edge {j}");
            checked += 1;
        }
        assert!(checked > l.bins / 2, "only {checked} edges round in f32");
    }

    #[test]
    fn scatter_rows_keep_every_row_exact() {
        let px_8k = 7680u64 * 4320;
        let rows = scatter_rows(px_8k);
        assert!(px_8k.div_ceil(rows as u64) <= F32_EXACT);
        assert_eq!(scatter_rows(1), 1);
        assert_eq!(scatter_rows(F32_EXACT), 1);
        assert_eq!(scatter_rows(F32_EXACT + 1), 2);
        // f32 +1 really does stall at 2^24: why one row is not enough.
        let stalled = F32_EXACT as f32 + 1.0;
        assert_eq!(stalled, F32_EXACT as f32);
    }

    #[test]
    fn the_twin_comparison_catches_a_moved_pixel() {
        let l = BinLayout { bins: 8, log2_min: -4.0, log2_max: 4.0 };
        let px = (0..1000).map(|i| [i as f64 / 100.0; 3]);
        let cpu = histogram_f64(&l, px);
        assert!(compare_with_twin(&cpu.counts, &cpu).is_ok());
        let mut moved = cpu.counts.clone();
        let k = moved.iter().position(|&c| c > 10).unwrap();
        moved[k] -= 1;
        moved[k + 1] += 1;
        let far = CpuHistogram { counts: cpu.counts.clone(), near_edge: vec![0; cpu.counts.len()] };
        assert!(compare_with_twin(&moved, &far).is_err());
    }
}
