//! Runs `sh_project` on an uploaded cube atlas outside any scene: `whiteout sh`, the GPU tests
//! and the bench. The graph is the frame's levels plus a readback of the coefficients, and
//! optionally a same-run copy of the atlas's bytes (`copy_reference`), the bench's yardstick.
use crate::frame_state::FrameGraph;
use super::sh_project::{atlas_desc, ShProject, SunCone};
use crate::context::{Context, FrameSlot};
use crate::display::add_buffer_readback;
use crate::error::{EngineError, Result};
use crate::display::readback_import;
use crate::frame_state::FrameParams;
use crate::memory::{Buffer, Image};
use crate::error::exec_err;
use ash::vk;
use gpu_allocator::MemoryLocation;
use half::f16;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, ImageImport, ResourceId, Stage};

/// What one run read back.
#[derive(Clone, Debug)]
pub struct ShRun {
    /// `order²` RGB coefficients, as the GPU summed them.
    pub coeffs: Vec<[f32; 3]>,
    /// GPU milliseconds per live pass, in `ShRunner::pass_names` order.
    pub pass_ms: Vec<f64>,
}

/// A compiled `sh_project` graph for one (order, face size).
pub struct ShRunner {
    project: ShProject,
    executor: Executor<crate::frame_state::FrameState>,
    slot: FrameSlot,
    readback: Buffer,
    /// The copy yardstick's target, bound into the executor; kept alive with it.
    _copy_target: Option<Image>,
    atlas_id: ResourceId,
    releaser: Option<crate::context::Releaser>,
}

/// The executor and the frame slot free themselves (the buffers and images do on their own).
impl Drop for ShRunner {
    fn drop(&mut self) {
        if let Some(r) = self.releaser.take() {
            r.free_executor_and_slot(&mut self.executor, &self.slot);
        }
    }
}

impl ShRunner {
    pub fn new(ctx: &Context, order: usize, face: u32, sun: Option<SunCone>, copy_reference: bool) -> Result<Self> {
        Self::with_weights(ctx, order, face, crate::scene::ShWeights::Table, sun, copy_reference)
    }

    /// As [`Self::new`], with `sh_project` weighing texels by `weights`.
    pub fn with_weights(ctx: &Context, order: usize, face: u32, weights: crate::scene::ShWeights, sun: Option<SunCone>, copy_reference: bool) -> Result<Self> {
        let project = ShProject::with_weights(ctx, order, face, weights)?;
        let mut g = FrameGraph::typed();
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Compute)), final_access: Access::SampledRead(Stage::Compute), read_only: true };
        let atlas = g.import_image("cube_atlas", atlas_desc(face), import);
        let copy_target = if copy_reference {
            Some(Image::new(ctx, "copy_reference", &atlas_desc(face), vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED)?)
        } else {
            None
        };
        let mut copy_id = None;
        if let Some(target) = &copy_target {
            let import = ImageImport { initial: None, final_access: Access::TransferDst, read_only: false };
            let mut copy = g.import_image("copy_reference", target.desc.clone(), import);
            copy_id = Some(copy.id());
            crate::display::add_image_copy(&mut g, "copy_reference", &atlas, &mut copy);
            g.export_image(&copy);
        }
        let coeffs = project.add_passes(&mut g, &atlas, sun);
        let size = project.coeffs_desc().size;
        let readback = Buffer::new(ctx, "sh_readback", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        let mut rb = g.import_buffer("sh_readback", BufferDesc::new(size), readback_import());
        add_buffer_readback(&mut g, "readback_sh", &coeffs, &mut rb);
        g.export_buffer(&rb);
        let plan = g.compile(ctx.requirements().as_ref())?;
        let mut executor = Executor::new(&ctx.gpu(), &mut ctx.allocator(), &mut g, plan).map_err(exec_err)?;
        executor.bind_buffer(rb.id(), readback.buffer);
        if let (Some(id), Some(t)) = (copy_id, &copy_target) {
            executor.bind_image(id, t.image, t.view);
        }
        let slot = match ctx.frame_slot("sh_project") {
            Ok(s) => s,
            Err(e) => {
                executor.destroy(&ctx.gpu(), &mut ctx.allocator());
                return Err(e);
            }
        };
        Ok(ShRunner { project, executor, slot, readback, _copy_target: copy_target, atlas_id: atlas.id(), releaser: ctx.releaser() })
    }

    /// The live passes, in the order `ShRun::pass_ms` lists them.
    pub fn pass_names(&self) -> &[String] {
        self.executor.pass_names()
    }

    /// Projects `atlas` (an image made by [`upload_atlas`] for this face size).
    pub fn run(&mut self, ctx: &Context, atlas: &Image) -> Result<ShRun> {
        if atlas.desc.extent != atlas_desc(self.project.face).extent {
            return Err(EngineError::Memory("sh runner: atlas of the wrong size".into()));
        }
        self.executor.bind_image(self.atlas_id, atlas.image, atlas.view);
        let params = FrameParams { reset: true, ..Default::default() };
        ctx.begin_frame(&self.slot)?;
        self.executor.record(&ctx.gpu(), self.slot.cmd, &params.into()).map_err(exec_err)?;
        ctx.submit_frame(&self.slot, None, None)?;
        ctx.wait_frame(&self.slot)?;
        let pass_ms = self.executor.read_pass_ms(&ctx.gpu()).map_err(exec_err)?.to_vec();
        let bytes = self.readback.read_bytes()?;
        let f = |b: &[u8]| f32::from_le_bytes(b.try_into().unwrap());
        let coeffs = bytes.chunks_exact(16).map(|c| [f(&c[0..4]), f(&c[4..8]), f(&c[8..12])]).collect();
        Ok(ShRun { coeffs, pass_ms })
    }

    /// Frees it now, and gives `sh_project`'s pipelines back to the context.
    pub fn destroy(self, ctx: &Context) {
        self.project.release(ctx);
        drop(self);
    }
}

/// The atlas as float16 stores it: what the GPU reads, and what its twin must project.
pub fn stored_atlas(texels: &[[f64; 3]]) -> Vec<[f64; 3]> {
    texels.iter().map(|p| p.map(|v| f16::from_f64(v).to_f64())).collect()
}

/// Uploads a 6N × N atlas (row-major RGB, already HDR-clamped) as float16.
pub fn upload_atlas(ctx: &Context, face: u32, texels: &[[f64; 3]]) -> Result<Image> {
    if texels.len() != (6 * face * face) as usize {
        return Err(EngineError::Memory(format!("atlas of {} texels for face size {face}", texels.len())));
    }
    let desc = atlas_desc(face).usage(vk::ImageUsageFlags::TRANSFER_SRC);
    let data: Vec<[f16; 4]> = texels.iter().map(|p| [f16::from_f64(p[0]), f16::from_f64(p[1]), f16::from_f64(p[2]), f16::ONE]).collect();
    Image::upload(ctx, "cube_atlas", &desc, &data)
}
