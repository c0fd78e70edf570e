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
//! Both bin through `glsl/include/histogram.glsl` against the same f32 edge table, so they
//! agree exactly; the f64 twin agrees except for pixels within a few f32 ulps of an edge.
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
/// 3 leaves room for a fused multiply-add ordering.
pub const EDGE_ULPS: f64 = 3.0;

impl BinLayout {
    /// Stops per bin.
    pub fn width(&self) -> f64 {
        (self.log2_max as f64 - self.log2_min as f64) / self.bins as f64
    }

    /// `bins + 1` thresholds: edge j = 2^(log2_min + j·w), computed in f64 and rounded to f32.
    pub fn edges(&self) -> Vec<f32> {
        let w = self.width();
        (0..=self.bins).map(|j| (self.log2_min as f64 + j as f64 * w).exp2() as f32).collect()
    }

    /// log2 luminance at the centre of regular bin k (1-based).
    pub fn centre_log2(&self, k: usize) -> f64 {
        self.log2_min as f64 + (k as f64 - 0.5) * self.width()
    }

    /// The bin of an RGB pixel, computing luminance in f64 and comparing against `edges`.
    pub fn bin_of_f64(&self, rgb: [f64; 3], edges: &[f32]) -> usize {
        if rgb.iter().any(|c| !c.is_finite() || c.abs() >= 3.0e38) {
            return 0;
        }
        let lum = luminance_f64(rgb);
        if lum <= edges[0] as f64 {
            return 0;
        }
        // First edge above lum: bins k has edge[k-1] ≤ lum < edge[k].
        let k = edges.partition_point(|&e| e as f64 <= lum);
        k.min(self.bins as usize)
    }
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
    /// `near_edge[k]`: pixels counted in bin k that the GPU may count in bin k ± 1.
    pub near_edge: Vec<u64>,
}

/// The f64 CPU twin of both GPU passes, over RGB pixels.
pub fn histogram_f64(layout: &BinLayout, pixels: impl Iterator<Item = [f64; 3]>) -> CpuHistogram {
    let edges = layout.edges();
    let n = layout.bins as usize + 1;
    let mut h = CpuHistogram { counts: vec![0; n], near_edge: vec![0; n] };
    for rgb in pixels {
        let k = layout.bin_of_f64(rgb, &edges);
        h.counts[k] += 1;
        if k > 0 || rgb.iter().all(|c| c.is_finite()) {
            let lum = luminance_f64(rgb);
            let near = |e: f32| (lum - e as f64).abs() <= EDGE_ULPS * f32::EPSILON as f64 * (e as f64);
            let lo = k.saturating_sub(1).min(edges.len() - 1);
            let hi = k.min(edges.len() - 1);
            if near(edges[lo]) || near(edges[hi]) {
                h.near_edge[k] += 1;
            }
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
        let (sampled, storage, image) =
            (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_BUFFER, vk::DescriptorType::STORAGE_IMAGE);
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
            &[slot(0, image, c), slot(1, storage, c)],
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
        let (reduce, target_id, counts_id) = (self.reduce, target.id(), counts.id());
        let push = ReducePush { bins: l.bins, rows };
        let mut pass = g.add_pass("histogram_reduce", PassKind::Compute);
        pass.read_image(&target, Access::StorageRead(Stage::Compute));
        pass.write_buffer(&mut counts, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&reduce);
            ctx.push_bindings(&reduce, &[Binding::StorageImage { binding: 0, image: target_id }, Binding::StorageBuffer { binding: 1, buffer: counts_id }]);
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
        let e = l.edges();
        assert_eq!(e, vec![1.0, 2.0, 4.0, 8.0, 16.0]);
        assert_eq!(l.bin_of_f64([0.0; 3], &e), 0, "black is underflow");
        assert_eq!(l.bin_of_f64([1.0; 3], &e), 0, "2^log2_min itself is underflow");
        assert_eq!(l.bin_of_f64([1.5; 3], &e), 1);
        assert_eq!(l.bin_of_f64([2.0; 3], &e), 2, "a lower edge belongs to its bin");
        assert_eq!(l.bin_of_f64([16.0; 3], &e), 4, "log2_max goes to the last bin");
        assert_eq!(l.bin_of_f64([1e30; 3], &e), 4);
        assert_eq!(l.bin_of_f64([f64::NAN, 1.0, 1.0], &e), 0);
        assert_eq!(l.bin_of_f64([f64::INFINITY, 1.0, 1.0], &e), 0);
        assert_eq!(l.bin_of_f64([-5.0, 1.0, 1.0], &e), 0, "negative luminance");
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
