//! Pipeline-statistics queries, one per live pass: the primitives and shader invocations the
//! device counted while the pass ran (where the device has `pipelineStatisticsQuery` and the
//! context turned it on; otherwise none are recorded).
use super::{ExecError, Gpu};
use ash::vk;

/// What the graphics pipelines a pass bound hand the clipper: triangles, points or lines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Drew {
    pub triangles: bool,
    pub points_or_lines: bool,
}

impl Drew {
    pub(super) fn add(&mut self, c: super::Clipped) {
        match c {
            super::Clipped::Triangles => self.triangles = true,
            super::Clipped::PointsOrLines => self.points_or_lines = true,
            super::Clipped::Nothing => {}
        }
    }
}

/// What one pass made the device do in one frame, as its pipeline-statistics query counted it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassStatistics {
    /// What its pipelines' primitives were (from the pipelines it bound, not the query).
    pub drew: Drew,
    /// Primitives the input assembler assembled (triangles, lines or points drawn).
    pub input_primitives: u64,
    pub vertex_invocations: u64,
    /// Primitives that reached the clipper, and those that left it (after clipping and culling
    /// by the view volume; back-face culling comes later and is not counted out).
    pub clipping_invocations: u64,
    pub clipping_primitives: u64,
    pub fragment_invocations: u64,
    pub compute_invocations: u64,
}

/// The counters asked for, in the order the results arrive (ascending bit order).
const FLAGS: vk::QueryPipelineStatisticFlags = vk::QueryPipelineStatisticFlags::from_raw(
    vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_PRIMITIVES.as_raw()
        | vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES.as_raw()
        | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::COMPUTE_SHADER_INVOCATIONS.as_raw(),
);
const VALUES: usize = 6;

/// The pool (null when the device does not count) and the last frame's results.
pub(super) struct Statistics {
    pool: vk::QueryPool,
    raw: Vec<u64>,
    passes: Vec<PassStatistics>,
}

impl Statistics {
    pub(super) fn new(gpu: &Gpu, passes: usize) -> Result<Self, ExecError> {
        let none = Statistics { pool: vk::QueryPool::null(), raw: Vec::new(), passes: Vec::new() };
        if !gpu.pipeline_statistics || passes == 0 {
            return Ok(none);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .query_count(passes as u32)
            .pipeline_statistics(FLAGS);
        // SAFETY: valid create info, the feature is on (`gpu.pipeline_statistics`); destroyed
        // in `release`.
        let pool = unsafe { gpu.device.create_query_pool(&info, None) }.map_err(ExecError::vk("vkCreateQueryPool"))?;
        Ok(Statistics { pool, raw: vec![0; passes * VALUES], passes: vec![PassStatistics::default(); passes] })
    }

    fn on(&self) -> bool {
        self.pool != vk::QueryPool::null()
    }

    /// Resets every query (outside any render pass instance, at the frame's start).
    pub(super) fn reset(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        if self.on() {
            // SAFETY: `cmd` is recording, outside a render pass instance; the pool is ours.
            unsafe { device.cmd_reset_query_pool(cmd, self.pool, 0, self.passes.len() as u32) };
        }
    }

    /// Begins pass `i`'s query (before its rendering begins).
    pub(super) fn begin(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: usize) {
        if self.on() {
            // SAFETY: query i was reset this frame and is not active.
            unsafe { device.cmd_begin_query(cmd, self.pool, i as u32, vk::QueryControlFlags::empty()) };
        }
    }

    /// Ends pass `i`'s query (after its rendering ended).
    pub(super) fn end(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: usize) {
        if self.on() {
            // SAFETY: matches the `begin` above, outside a render pass instance as it was.
            unsafe { device.cmd_end_query(cmd, self.pool, i as u32) };
        }
    }

    /// After the frame's submission completed: each live pass's counts, in execution order;
    /// `None` where the device does not count.
    /// Records what pass `i`'s pipelines drew (while recording).
    pub(super) fn drew(&mut self, i: usize, drew: Drew) {
        if let Some(p) = self.passes.get_mut(i) {
            p.drew = drew;
        }
    }

    pub(super) fn read(&mut self, gpu: &Gpu) -> Result<Option<&[PassStatistics]>, ExecError> {
        if !self.on() {
            return Ok(None);
        }
        let flags = vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT;
        // SAFETY: every query was written by the completed frame; `raw` holds VALUES u64 each
        // (the data size and stride follow from the slice's chunking by ash).
        unsafe { gpu.device.get_query_pool_results(self.pool, 0, as_chunks(&mut self.raw), flags) }
            .map_err(ExecError::vk("vkGetQueryPoolResults"))?;
        for (p, v) in self.passes.iter_mut().zip(self.raw.chunks_exact(VALUES)) {
            *p = PassStatistics {
                drew: p.drew,
                input_primitives: v[0],
                vertex_invocations: v[1],
                clipping_invocations: v[2],
                clipping_primitives: v[3],
                fragment_invocations: v[4],
                compute_invocations: v[5],
            };
        }
        Ok(Some(&self.passes))
    }

    pub(super) fn release(&mut self, device: &ash::Device) {
        if self.on() {
            // SAFETY: the caller waited for the GPU; the pool is forgotten here.
            unsafe { device.destroy_query_pool(self.pool, None) };
            self.pool = vk::QueryPool::null();
        }
    }
}

/// `raw` as one `[u64; VALUES]` per query: ash takes the results as a slice of the per-query
/// type and sets the stride to its size.
fn as_chunks(raw: &mut [u64]) -> &mut [[u64; VALUES]] {
    let (chunks, rest) = raw.as_chunks_mut::<VALUES>();
    debug_assert!(rest.is_empty());
    chunks
}
