//! The model: per pass, three times from its measured work and its declared bytes, and the
//! largest of them as the pass's lower bound; the frame's bound is their sum (no overlap
//! between passes). Caches are ignored, a pass's three parts overlap perfectly, and raster and
//! geometry throughput are not modelled (`docs/gpu-model.md`).
use super::gpus::Gpu;
use anyhow::{bail, Result};
use std::collections::BTreeMap;

/// What one pass did on the measuring device, and what its plan declares.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassInput {
    pub name: String,
    /// Shader invocations a frame by stage: vertex, fragment, compute.
    pub invocations: [f64; 3],
    pub read_bytes: u64,
    pub written_bytes: u64,
    pub colour_attachments: u32,
    /// The debug names of the pipelines it bound.
    pub pipelines: Vec<String>,
}

pub const STAGES: [&str; 3] = ["vert", "frag", "comp"];

/// ACO's cost of one invocation of a pipeline's stage on the modelled family: its "Inverse
/// Throughput" (the cycles a SIMD spends on a wave when it holds as many waves as the shader's
/// occupancy allows) over the wave's size. Keyed by (pipeline debug name, stage); where one
/// name is compiled several ways (permutations), the cheapest, so the bound stays a lower one.
#[derive(Clone, Debug, Default)]
pub struct Costs(pub BTreeMap<(String, &'static str), f64>);

impl Costs {
    pub fn add(&mut self, pipeline: &str, stage: &'static str, inverse_throughput: f64, wave_size: u32) {
        let per_invocation = inverse_throughput / f64::from(wave_size.max(1));
        let e = self.0.entry((pipeline.to_string(), stage)).or_insert(per_invocation);
        *e = e.min(per_invocation);
    }

    /// The cheapest cost among `pipelines` for `stage`.
    fn cheapest(&self, pipelines: &[String], stage: &'static str) -> Option<f64> {
        pipelines.iter().filter_map(|p| self.0.get(&(p.clone(), stage)).copied()).min_by(f64::total_cmp)
    }
}

/// Which of the three limits a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Limit {
    Alu,
    Memory,
    Rop,
}

/// One pass's lower bound, seconds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassBound {
    pub pass: String,
    /// ALU cycles a frame, summed over its stages (before dividing by SIMDs and clock).
    pub alu_cycles: f64,
    pub alu_s: f64,
    pub memory_s: f64,
    pub rop_s: f64,
    pub bound_s: f64,
    pub limit: Limit,
}

/// The three times of a pass, and the largest. A stage with invocations whose pipelines have
/// no compiled executable for it is an error: a bound that dropped work would not be one.
pub fn pass_bound(gpu: &Gpu, p: &PassInput, costs: &Costs) -> Result<PassBound> {
    let mut alu_cycles = 0.0;
    for (stage, &n) in STAGES.iter().zip(&p.invocations) {
        if n <= 0.0 {
            continue;
        }
        let Some(c) = costs.cheapest(&p.pipelines, stage) else {
            bail!("pass {}: {n} {stage} invocations, but none of its pipelines ({}) has a {stage} executable in the {} build", p.name, p.pipelines.join(", "), gpu.family);
        };
        alu_cycles += n * c;
    }
    let alu_s = alu_cycles / (gpu.simds() * gpu.clock_hz());
    let memory_s = (p.read_bytes + p.written_bytes) as f64 / (gpu.bandwidth_gb_s * 1e9);
    // Each fragment invocation writes at least one sample of each colour attachment.
    let samples = p.invocations[1] * f64::from(p.colour_attachments);
    let rop_s = samples / (f64::from(gpu.rops) * gpu.clock_hz());
    let (bound_s, limit) = [(alu_s, Limit::Alu), (memory_s, Limit::Memory), (rop_s, Limit::Rop)].into_iter().fold((0.0, Limit::Alu), |best, x| if x.0 > best.0 { x } else { best });
    Ok(PassBound { pass: p.name.clone(), alu_cycles, alu_s, memory_s, rop_s, bound_s, limit })
}

/// A frame's bound: every pass's, summed in order.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FrameBound {
    pub passes: Vec<PassBound>,
    pub frame_s: f64,
}

pub fn frame_bound(gpu: &Gpu, passes: &[PassInput], costs: &Costs) -> Result<FrameBound> {
    let passes = passes.iter().map(|p| pass_bound(gpu, p, costs)).collect::<Result<Vec<_>>>()?;
    let frame_s = passes.iter().map(|p| p.bound_s).sum();
    Ok(FrameBound { passes, frame_s })
}

impl FrameBound {
    /// The passes with the largest bounds, largest first.
    pub fn dominant(&self, n: usize) -> Vec<&PassBound> {
        let mut v: Vec<&PassBound> = self.passes.iter().collect();
        v.sort_by(|a, b| b.bound_s.total_cmp(&a.bound_s));
        v.truncate(n);
        v
    }

    /// Seconds of the frame's bound that each limit accounts for.
    pub fn by_limit(&self, limit: Limit) -> f64 {
        self.passes.iter().filter(|p| p.limit == limit).map(|p| p.bound_s).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GPU: Gpu = crate::gpu_model::gpus::GPUS[0];

    fn pass(invocations: [f64; 3], bytes: u64, attachments: u32) -> PassInput {
        PassInput { name: "p".into(), invocations, read_bytes: bytes, written_bytes: 0, colour_attachments: attachments, pipelines: vec!["a".into(), "b".into()] }
    }

    #[test]
    fn a_stage_with_work_but_no_compiled_executable_is_an_error() {
        let mut c = Costs::default();
        c.add("a", "vert", 10.0, 32);
        let e = pass_bound(&GPU, &pass([100.0, 5.0, 0.0], 0, 1), &c).unwrap_err().to_string();
        assert!(e.contains("5 frag invocations") && e.contains("a, b"), "{e}");
    }

    #[test]
    fn a_pass_costs_its_cheapest_permutation_per_invocation() {
        // 100 cycles a wave64 (1.5625 a lane) against 48 a wave32 (1.5) and 80 a wave32 (2.5).
        let mut c = Costs::default();
        c.add("a", "frag", 100.0, 64);
        c.add("a", "frag", 80.0, 32);
        c.add("b", "frag", 48.0, 32);
        let b = pass_bound(&GPU, &pass([0.0, 6400.0, 0.0], 0, 0), &c).unwrap();
        assert_eq!(b.alu_cycles, 6400.0 * 1.5);
    }

    #[test]
    fn the_bound_is_the_largest_of_the_three_limits() {
        let mut c = Costs::default();
        c.add("a", "frag", 1.0, 64);
        // Bytes and no shading: memory. Fragments on eight attachments at 1/64 cycle each: ROP
        // (eight samples a fragment over 128 ROPs outweighs 1/64 cycle over 144 SIMDs).
        assert_eq!(pass_bound(&GPU, &pass([0.0; 3], 1 << 20, 0), &c).unwrap().limit, Limit::Memory);
        let rop = pass_bound(&GPU, &pass([0.0, 1e6, 0.0], 0, 8), &c).unwrap();
        assert_eq!(rop.limit, Limit::Rop);
        assert!(rop.rop_s > rop.alu_s && rop.bound_s == rop.rop_s);
    }
}
