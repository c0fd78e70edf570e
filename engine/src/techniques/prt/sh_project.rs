//! `sh_project`: the cube capture's atlas (6N × N, float16) → `order²` RGB SH coefficients,
//! in compute. Level 0 (`sh_project`) multiplies each texel by its solid angle × basis weights
//! and tree-sums each workgroup's 256 products; levels ≥ 1 (`sh_reduce_k`) tree-sum the
//! partial sums 256 at a time until one is left, and the last adds the sun as a zonal cone.
//!
//! The f64 twin is [`sh_project_f64`] (`sh_twin`): the same atlas projected with a solid angle,
//! texel directions and harmonics of its own, not this table, plus the same cone in f64.
//! [`tree_error_bound`] is what the GPU's fp32 may differ by.
use crate::frame_state::FrameGraph;
use crate::context::{Context, SlotDesc};
use crate::error::{EngineError, Result};
use crate::memory::Buffer;
use crate::sh::basis::coefficient_count;
use crate::scene::ShWeights;
use crate::sh::cube::{projection_lut, texel_solid_angle};
use crate::sh::MAX_ORDER;
use ash::vk;
use rendergraph::executor::{Binding, Pipeline};
use rendergraph::{Access, BufferDesc, BufferHandle, ImageDesc, ImageHandle, PassKind, Stage};

/// The capture's pixel format: float16, as every HDR target (conventions.md).
pub const ATLAS_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Items a workgroup sums (64 invocations × 4, sh_tree.glsl): the fan-in of every tree level.
pub const GROUP: u32 = 256;

/// The sun, added analytically: a disk of uniform radiance about a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunCone {
    /// Unit direction toward the sun.
    pub direction: [f64; 3],
    /// The disk's half-angle, radians.
    pub half_angle: f64,
    /// Radiance of the disk (see `sh::light::disk_radiance` to get it from an irradiance).
    pub radiance: [f64; 3],
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ProjectPush {
    face: u32,
    coeffs: u32,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ReducePush {
    sun_dir: [f32; 4],
    sun_radiance: [f32; 4],
    count: u32,
    coeffs: u32,
}

/// The pipelines and the lookup table of one (order, face size, weights).
pub struct ShProject {
    pub order: usize,
    pub face: u32,
    lut: Buffer,
    project: Pipeline,
    reduce: Pipeline,
    sampler: vk::Sampler,
}

/// The 6N × N atlas a capture renders and `sh_project` reads.
pub fn atlas_desc(face: u32) -> ImageDesc {
    ImageDesc::new_2d(ATLAS_FORMAT, 6 * face, face)
}

/// Partial sums per coefficient after each level: level 0 leaves ⌈6N²/256⌉, each further level
/// divides by 256, and there is always at least one reduce level (it adds the sun).
pub fn level_counts(face: u32) -> Vec<u32> {
    let mut counts = vec![(6 * face * face).div_ceil(GROUP)];
    loop {
        let last = *counts.last().unwrap();
        counts.push(last.div_ceil(GROUP));
        if last <= GROUP {
            return counts;
        }
    }
}

/// Checks the knobs: order 1–4 bands, faces 1…4096 texels.
pub fn validate(order: usize, face: u32) -> std::result::Result<(), String> {
    if !(1..=MAX_ORDER).contains(&order) {
        return Err(format!("SH order {order} is not supported (expected 1 to {MAX_ORDER} bands)"));
    }
    if !(1..=4096).contains(&face) {
        return Err(format!("cube face size {face} is not supported (expected 1 to 4096 texels)"));
    }
    Ok(())
}

impl ShProject {
    /// The seed's weights: a lookup table of Ω·Y per texel.
    pub fn new(ctx: &Context, order: usize, face: u32) -> Result<Self> {
        Self::with_weights(ctx, order, face, ShWeights::Table)
    }

    pub fn with_weights(ctx: &Context, order: usize, face: u32, weights: ShWeights) -> Result<Self> {
        validate(order, face).map_err(|reason| EngineError::Io { path: "sh_project".into(), reason })?;
        let lut: Vec<f32> = match weights {
            ShWeights::Table => projection_lut(face as usize, order).iter().map(|&w| w as f32).collect(),
            // Face texel (i, j) at j·N + i: the solid angle depends on neither face nor order.
            ShWeights::Analytic => {
                let n = face as usize;
                (0..n * n).map(|k| texel_solid_angle(k % n, k / n, n) as f32).collect()
            }
        };
        let lut = Buffer::with_data(ctx, "sh_project_lut", vk::BufferUsageFlags::STORAGE_BUFFER, &lut)?;
        let words = match weights {
            ShWeights::Table => whiteout_spirv::get("prt/sh_project.comp")?.to_vec(),
            ShWeights::Analytic => ctx.compile_shader("prt/sh_project.comp", &[("ANALYTIC_WEIGHTS", "1")])?,
        };
        let c = vk::ShaderStageFlags::COMPUTE;
        let slot = |binding, ty| SlotDesc { binding, ty, stages: c };
        let (sampled, storage) = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_BUFFER);
        let project = ctx.compute_pipeline(
            "prt.sh_project",
            &words,
            &[slot(0, sampled), slot(1, storage), slot(2, storage)],
            std::mem::size_of::<ProjectPush>() as u32,
        )?;
        let reduce = ctx.compute_pipeline(
            "prt.sh_reduce",
            whiteout_spirv::get("prt/sh_reduce.comp")?,
            &[slot(0, storage), slot(1, storage)],
            std::mem::size_of::<ReducePush>() as u32,
        )?;
        Ok(ShProject { order, face, lut, project, reduce, sampler: ctx.sampler(false)? })
    }

    pub fn destroy(self, ctx: &Context) {
        self.release(ctx);
    }

    /// Gives the pipelines and sampler back to the context (the LUT frees itself on `Drop`).
    pub fn release(&self, ctx: &Context) {
        ctx.release_pipeline(&self.project);
        ctx.release_pipeline(&self.reduce);
        ctx.release_sampler(self.sampler);
    }

    pub fn coefficient_count(&self) -> usize {
        coefficient_count(self.order)
    }

    /// The coefficients buffer: `order²` vec4 (rgb, 0), what vertex shaders read.
    pub fn coeffs_desc(&self) -> BufferDesc {
        BufferDesc { size: self.coefficient_count() as u64 * 16, usage: vk::BufferUsageFlags::empty() }
    }

    /// Adds the levels over `atlas` (an [`atlas_desc`] image) and returns the coefficients.
    pub fn add_passes(&self, g: &mut FrameGraph, atlas: &ImageHandle, sun: Option<SunCone>) -> BufferHandle {
        let k = self.coefficient_count() as u32;
        let counts = level_counts(self.face);
        let mut current = g.create_buffer("sh_partials_0", BufferDesc { size: counts[0] as u64 * k as u64 * 16, usage: vk::BufferUsageFlags::empty() });
        let (pipeline, lut, sampler, atlas_id, out_id) = (self.project, self.lut.buffer, self.sampler, atlas.id(), current.id());
        let push = ProjectPush { face: self.face, coeffs: k };
        let groups = counts[0];
        let mut pass = g.add_pass("sh_project", PassKind::Compute);
        pass.read_image(atlas, Access::SampledRead(Stage::Compute));
        pass.write_buffer(&mut current, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            let bindings = [Binding::Sampled { binding: 0, image: atlas_id, sampler }, Binding::ExternalStorage { binding: 1, buffer: lut }, Binding::StorageBuffer { binding: 2, buffer: out_id }];
            ctx.push_bindings(&pipeline, &bindings);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
            ctx.dispatch(groups, 1, 1);
        });
        for level in 1..counts.len() {
            let last = level + 1 == counts.len();
            let name = if last { "sh_coeffs".to_string() } else { format!("sh_partials_{level}") };
            let desc = BufferDesc { size: counts[level] as u64 * k as u64 * 16, usage: vk::BufferUsageFlags::empty() };
            let mut next = g.create_buffer(&name, desc);
            let push = reduce_push(if last { sun } else { None }, counts[level - 1], k);
            let (pipeline, src, dst, groups) = (self.reduce, current.id(), next.id(), counts[level]);
            let mut pass = g.add_pass(&format!("sh_reduce_{level}"), PassKind::Compute);
            pass.read_buffer(&current, Access::StorageRead(Stage::Compute));
            pass.write_buffer(&mut next, Access::StorageWrite(Stage::Compute));
            pass.record(move |ctx| {
                ctx.bind_pipeline(&pipeline);
                ctx.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer: src }, Binding::StorageBuffer { binding: 1, buffer: dst }]);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
                ctx.dispatch(groups, 1, 1);
            });
            current = next;
        }
        current
    }
}

fn reduce_push(sun: Option<SunCone>, count: u32, coeffs: u32) -> ReducePush {
    let (dir, radiance) = match sun {
        Some(s) => {
            let d = s.direction.map(|v| v as f32);
            ([d[0], d[1], d[2], (2.0 * (0.5 * s.half_angle).sin().powi(2)) as f32], [s.radiance[0] as f32, s.radiance[1] as f32, s.radiance[2] as f32, 1.0])
        }
        None => ([0.0, 1.0, 0.0, 0.0], [0.0; 4]),
    };
    ReducePush { sun_dir: dir, sun_radiance: radiance, count, coeffs }
}

pub use super::sh_twin::{sh_project_f64, tree_error_bound, tree_error_bound_with};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_levels_end_in_one_partial_sum() {
        for face in [1, 4, 16, 64, 128, 256, 1024] {
            let c = level_counts(face);
            assert_eq!(*c.last().unwrap(), 1, "face {face}: {c:?}");
            assert!(c.len() >= 2);
            assert!(c.windows(2).all(|w| w[1] == w[0].div_ceil(GROUP)));
        }
        assert_eq!(level_counts(64), vec![96, 1]);
        assert_eq!(level_counts(256), vec![1536, 6, 1]);
    }

    #[test]
    fn knobs_out_of_range_are_refused() {
        assert!(validate(5, 64).is_err());
        assert!(validate(0, 64).is_err());
        assert!(validate(4, 0).is_err());
        assert!(validate(2, 16).is_ok());
    }
}
