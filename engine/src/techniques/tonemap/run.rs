//! Runs the tone map's GPU passes on an HDR image outside any scene: the `whiteout tonemap`
//! command, the GPU tests and the bench. The graph is the one frames use (histogram,
//! `ward_adjust`, `tonemap`, optional `overlay`, the sRGB encode) plus readbacks of the counts,
//! the state and both images.
use crate::frame_state::FrameGraph;
use super::histogram::HistogramPath;
use super::{ToneState, Tonemap};
use crate::context::{Context, FrameSlot};
use crate::display::{add_buffer_readback, add_readback, Display};
use crate::error::{EngineError, Result};
use crate::display::readback_import;
use crate::frame_state::FrameParams;
use crate::memory::{Buffer, Image};
use crate::error::exec_err;
use ash::vk;
use gpu_allocator::MemoryLocation;
use half::f16;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, ImageDesc, ImageImport, ResourceId, Stage};

/// What one run read back.
#[derive(Clone, Debug)]
pub struct ToneRun {
    /// `bins + 1` counts (underflow first); empty when the graph built no histogram.
    pub counts: Vec<u64>,
    pub state: ToneState,
    /// Display-linear RGBA, as the `tonemap` pass (and the overlay) wrote it.
    pub display: Vec<[f32; 4]>,
    /// RGBA8, sRGB-encoded.
    pub ldr: Vec<u8>,
    /// GPU milliseconds per live pass, in plan order (`pass_names`).
    pub pass_ms: Vec<f64>,
}

/// Options for a runner.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunnerOptions {
    /// Override the tonemap's histogram path (tests compare both).
    pub path: Option<HistogramPath>,
    pub overlay: bool,
    /// Also copy the input image once (`copy_reference`), the bench's same-run yardstick.
    pub copy_reference: bool,
    /// Build the histogram even for the `curve` operator (the `tonemap` command reports it).
    pub histogram: bool,
}

struct Ids {
    input: ResourceId,
    counts: Option<ResourceId>,
    state: ResourceId,
    state_readback: ResourceId,
    counts_readback: Option<ResourceId>,
    display_readback: ResourceId,
    ldr_readback: ResourceId,
}

/// A compiled tone-map graph over images of one size and format.
pub struct ToneRunner {
    executor: Executor<crate::frame_state::FrameState>,
    slot: FrameSlot,
    display: Display,
    buffers: Vec<Buffer>,
    /// The copy yardstick's target, bound into the executor; kept alive with it.
    _copy_target: Option<Image>,
    ids: Ids,
    width: u32,
    height: u32,
    bins: usize,
    releaser: Option<crate::context::Releaser>,
}

/// The executor and the frame slot free themselves (the buffers and images do on their own).
impl Drop for ToneRunner {
    fn drop(&mut self) {
        if let Some(r) = self.releaser.take() {
            r.free_executor_and_slot(&mut self.executor, &self.slot);
        }
    }
}

/// The host buffers a run reads back, in `ToneRunner::buffers` order: the state, the counts,
/// the display image (RGBA16F) and the encoded image (RGBA8).
const READBACKS: [&str; 4] = ["tone_state_readback", "histogram_readback", "display_readback", "ldr_readback"];

fn host(ctx: &Context, name: &str, size: u64) -> Result<Buffer> {
    Buffer::new(ctx, name, size.max(4), vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)
}

impl ToneRunner {
    /// A runner for `width` × `height` images of `format` (float RGBA).
    pub fn new(ctx: &Context, tone: &Tonemap, width: u32, height: u32, format: vk::Format, opts: RunnerOptions) -> Result<Self> {
        let display = Display::new(ctx)?;
        let mut g = FrameGraph::typed();
        let desc = ImageDesc::new_2d(format, width, height);
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        let input = g.import_image("hdr_input", desc.clone(), import);
        let copy_target = if opts.copy_reference { Some(Image::new(ctx, "copy_reference", &desc, vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED)?) } else { None };
        let mut copy_id = None;
        if let Some(target) = &copy_target {
            let import = ImageImport { initial: None, final_access: Access::TransferDst, read_only: false };
            let mut copy = g.import_image("copy_reference", target.desc.clone(), import);
            copy_id = Some(copy.id());
            crate::display::add_image_copy(&mut g, "copy_reference", &input, &mut copy);
            g.export_image(&copy);
        }
        let choice = super::ToneGraph { overlay: opts.overlay, path: opts.path, histogram: opts.histogram };
        let passes = tone.add_passes_with(&mut g, &input, width, height, choice);
        let pixels = width as u64 * height as u64;
        let bins = tone.histogram.layout.bins as usize;
        // The host buffers first: the graph imports them at their sizes.
        let sizes = [tone.state.size, (bins as u64 + 1) * 4, pixels * 8, pixels * 4];
        let buffers = READBACKS.iter().zip(sizes).map(|(name, size)| host(ctx, name, size)).collect::<Result<Vec<_>>>()?;
        let import = |g: &mut FrameGraph, i: usize| g.import_buffer(READBACKS[i], BufferDesc::new(buffers[i].size), readback_import());
        let mut state_rb = import(&mut g, 0);
        add_buffer_readback(&mut g, "readback_tone_state", &passes.state, &mut state_rb);
        g.export_buffer(&state_rb);
        let counts_rb = passes.counts.as_ref().map(|c| {
            let mut rb = import(&mut g, 1);
            add_buffer_readback(&mut g, "readback_histogram", c, &mut rb);
            g.export_buffer(&rb);
            rb.id()
        });
        let mut display_rb = import(&mut g, 2);
        add_readback(&mut g, "readback_display", &passes.display, &mut display_rb);
        g.export_buffer(&display_rb);
        let ldr = display.add_encode(&mut g, &passes.display, width, height);
        let mut ldr_rb = import(&mut g, 3);
        add_readback(&mut g, "readback_ldr", &ldr, &mut ldr_rb);
        g.export_buffer(&ldr_rb);
        let ids = Ids {
            input: input.id(),
            counts: passes.counts.as_ref().map(|c| c.id()),
            state: passes.state.id(),
            state_readback: state_rb.id(),
            counts_readback: counts_rb,
            display_readback: display_rb.id(),
            ldr_readback: ldr_rb.id(),
        };
        let plan = g.compile(ctx.requirements().as_ref())?;
        let mut executor = Executor::new(&ctx.gpu(), &mut ctx.allocator(), &mut g, plan).map_err(exec_err)?;
        executor.bind_buffer(ids.state, tone.state_buffer());
        executor.bind_buffer(ids.state_readback, buffers[0].buffer);
        if let Some(id) = ids.counts_readback {
            executor.bind_buffer(id, buffers[1].buffer);
        }
        executor.bind_buffer(ids.display_readback, buffers[2].buffer);
        executor.bind_buffer(ids.ldr_readback, buffers[3].buffer);
        if let (Some(id), Some(t)) = (copy_id, &copy_target) {
            executor.bind_image(id, t.image, t.view);
        }
        let slot = match ctx.frame_slot("tonemap") {
            Ok(s) => s,
            Err(e) => {
                executor.destroy(&ctx.gpu(), &mut ctx.allocator());
                return Err(e);
            }
        };
        Ok(ToneRunner { executor, slot, display, buffers, _copy_target: copy_target, ids, width, height, bins, releaser: ctx.releaser() })
    }

    /// The live passes, in the order `ToneRun::pass_ms` lists them.
    pub fn pass_names(&self) -> &[String] {
        self.executor.pass_names()
    }

    /// Whether the graph builds a histogram.
    pub fn has_histogram(&self) -> bool {
        self.ids.counts.is_some()
    }

    /// Tone-maps `input` (an image of the runner's size and format, in SHADER_READ_ONLY).
    pub fn run(&mut self, ctx: &Context, input: &Image, params: &FrameParams) -> Result<ToneRun> {
        if input.desc.extent.width != self.width || input.desc.extent.height != self.height {
            return Err(EngineError::Memory("tone runner: input image of the wrong size".into()));
        }
        self.executor.bind_image(self.ids.input, input.image, input.view);
        ctx.begin_frame(&self.slot)?;
        self.executor.record(&ctx.gpu(), self.slot.cmd, &(*params).into()).map_err(exec_err)?;
        ctx.submit_frame(&self.slot, None, None)?;
        ctx.wait_frame(&self.slot)?;
        let pass_ms = self.executor.read_pass_ms(&ctx.gpu()).map_err(exec_err)?.to_vec();
        let state = ToneState::from_bytes(&self.buffers[0].read_bytes()?, self.bins);
        let counts = if self.ids.counts_readback.is_some() {
            self.buffers[1].read_bytes()?.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().unwrap()) as u64).collect()
        } else {
            Vec::new()
        };
        let half = self.buffers[2].read_bytes()?;
        let display = half
            .chunks_exact(8)
            .map(|p| std::array::from_fn(|i| f16::from_le_bytes([p[2 * i], p[2 * i + 1]]).to_f32()))
            .collect();
        Ok(ToneRun { counts, state, display, ldr: self.buffers[3].read_bytes()?, pass_ms })
    }

    /// Frees it now, and gives the display encode's pipeline back to the context.
    pub fn destroy(self, ctx: &Context) {
        self.display.release(ctx);
        drop(self);
    }
}

/// Uploads float RGBA pixels as an image of `format` (R16G16B16A16_SFLOAT or
/// R32G32B32A32_SFLOAT) for a runner.
pub fn upload_rgba(ctx: &Context, width: u32, height: u32, format: vk::Format, rgba: &[[f32; 4]]) -> Result<Image> {
    // TRANSFER_SRC: the bench copies it (`copy_reference`).
    let desc = ImageDesc::new_2d(format, width, height).usage(vk::ImageUsageFlags::TRANSFER_SRC);
    match format {
        vk::Format::R16G16B16A16_SFLOAT => {
            let texels: Vec<[f16; 4]> = rgba.iter().map(|p| p.map(f16::from_f32)).collect();
            Image::upload(ctx, "hdr_input", &desc, &texels)
        }
        vk::Format::R32G32B32A32_SFLOAT => Image::upload(ctx, "hdr_input", &desc, rgba),
        other => Err(EngineError::Memory(format!("tone input format {other:?} is not float RGBA"))),
    }
}
