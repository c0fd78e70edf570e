//! Builds one frame's render graph for a scene and a target, and what the passes read per frame.
#![deny(unsafe_code)]
use crate::frame_state::FrameGraph;
pub use crate::display::readback_import;
use crate::display::{add_present_blit, add_readback};
pub use crate::frame_state::FrameParams;
use crate::objects::SceneObjects;
pub use crate::seam::Views;
use crate::seam::{Blackboard, Bound, Stage, STAGES};
use ash::vk;
use rendergraph::{Access, BufferDesc, ImageDesc, ImageImport, ResourceId};
use crate::seam::Technique;

/// Where a frame goes.
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// Read the encoded and the linear HDR image back to the host.
    Capture,
    /// Blit onto a swapchain image of this format; with `screenshot`, also read the encoded
    /// frame back (for `run --screenshot`).
    Window { format: vk::Format, screenshot: bool },
}

/// The imported resources the caller binds: the target's, per frame or once, and what the
/// techniques imported (`binds`), once.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    pub ldr_readback: Option<ResourceId>,
    pub hdr_readback: Option<ResourceId>,
    pub swapchain: Option<ResourceId>,
    /// Capture only: the host buffer the frame's SH coefficients are copied into (scenes with
    /// SH lighting), and its size in bytes.
    pub sh_readback: Option<(ResourceId, u64)>,
    /// Imported resources and the objects they are bound to (sky texture, light maps,
    /// persistent state buffers).
    pub binds: Vec<(ResourceId, Bound)>,
}

/// Bytes per pixel of the two readbacks (HDR: the default float16 scene colour;
/// `techniques::hdr::bytes` gives it for any).
pub const LDR_BYTES: u64 = 4;
pub const HDR_BYTES: u64 = 8;

impl SceneObjects {
    /// The scene's frame graph for `target` (see [`build`]), recording in-flight slot 0.
    pub fn build(&self, target: Target, views: Views, width: u32, height: u32) -> (FrameGraph, Outputs) {
        build(self, target, views, width, height, 0)
    }

    /// Binds the imported resources that do not change per frame (`Outputs::binds`).
    pub fn bind_static(&self, executor: &mut rendergraph::executor::Executor<crate::frame_state::FrameState>, outputs: &Outputs) {
        for &(id, bound) in &outputs.binds {
            match bound {
                Bound::Image { image, view } => executor.bind_image(id, image, view),
                Bound::Buffer(buffer) => executor.bind_buffer(id, buffer),
            }
        }
    }
}

/// A scene's frame graph: every technique's passes, stage by stage (`seam::STAGES`), then the
/// display encode and the target's output passes. Names no technique and none of their fields:
/// they meet on the blackboard.
/// `slot` is the in-flight slot the graph records: its per-frame buffers are that slot's.
pub fn build(objects: &SceneObjects, target: Target, views: Views, width: u32, height: u32, slot: usize) -> (FrameGraph, Outputs) {
    let scene = &objects.scene;
    let mut g = FrameGraph::typed();
    let mut binds = Vec::new();
    let frame_size = std::mem::size_of::<crate::view::FrameUniforms>() as u64;
    let frame_constants = crate::seam::import_uniforms(&mut g, &mut binds, "frame_constants", objects.constants.buffer(slot), frame_size);
    let mut bb = Blackboard::new(scene, &objects.geometry, frame_constants, width, height, views, slot);
    bb.binds = binds;
    bb.lightmaps = objects.geometry.import_lightmaps(&mut g);
    for (handle, img) in bb.lightmaps.iter().zip(objects.geometry.lightmaps()) {
        bb.binds.push((handle.id(), Bound::Image { image: img.image, view: img.view }));
    }
    for stage in STAGES {
        if stage == Stage::SceneColour {
            bb.targets.make_colour(&mut g, crate::color::format(scene.scene_colour));
        }
        for t in objects.techniques_at(stage) {
            add_declared(t, stage, &mut g, &mut bb);
        }
        match stage {
            Stage::Simulate => assemble_deformed(&mut bb),
            Stage::SceneColour => bb.scene_depth = bb.targets.take_depth(),
            _ => {}
        }
    }
    let hdr = bb.hdr.take().expect("the forward technique resolves the scene colour in every scene");
    let display = bb.display.take().expect("the tonemap technique runs in every scene");
    let mut out = Outputs { binds: std::mem::take(&mut bb.binds), ..Default::default() };
    let ldr = objects.display.add_encode(&mut g, &display, width, height);
    let pixels = width as u64 * height as u64;
    match target {
        Target::Capture => {
            out.ldr_readback = Some(add_ldr_readback(&mut g, &ldr, pixels));
            let mut hdr_buf = g.import_buffer(
                "hdr_readback",
                BufferDesc { size: pixels * crate::color::bytes(scene.scene_colour), usage: vk::BufferUsageFlags::TRANSFER_DST },
                readback_import(),
            );
            add_readback(&mut g, CAPTURE_READBACKS[0], &hdr, &mut hdr_buf);
            g.export_buffer(&hdr_buf);
            out.hdr_readback = Some(hdr_buf.id());
            if let Some(sh) = &bb.sh {
                let size = g.buffer_desc(sh.buffer.id()).map_or(0, |d| d.size);
                let mut rb = g.import_buffer("sh_readback", BufferDesc { size, usage: vk::BufferUsageFlags::TRANSFER_DST }, readback_import());
                crate::display::add_buffer_readback(&mut g, CAPTURE_READBACKS[1], &sh.buffer, &mut rb);
                g.export_buffer(&rb);
                out.sh_readback = Some((rb.id(), size));
            }
        }
        Target::Window { format, screenshot } => {
            if screenshot {
                out.ldr_readback = Some(add_ldr_readback(&mut g, &ldr, pixels));
            }
            let desc = ImageDesc::new_2d(format, width, height);
            let import = ImageImport { initial: None, final_access: Access::Present, read_only: false };
            let mut swap = g.import_image("swapchain", desc, import);
            add_present_blit(&mut g, &ldr, &mut swap);
            g.export_image(&swap);
            out.swapchain = Some(swap.id());
        }
    }
    (g, out)
}

/// The passes a capture adds to copy its results to the host (HDR, SH, LDR): a displayed
/// frame has none of them (`gpu-model` leaves them out).
pub const CAPTURE_READBACKS: [&str; 3] = ["readback_hdr", "readback_sh", "readback_ldr"];

fn add_ldr_readback(g: &mut FrameGraph, ldr: &rendergraph::ImageHandle, pixels: u64) -> ResourceId {
    let desc = BufferDesc { size: pixels * LDR_BYTES, usage: vk::BufferUsageFlags::TRANSFER_DST };
    let mut buf = g.import_buffer("ldr_readback", desc, readback_import());
    add_readback(g, CAPTURE_READBACKS[2], ldr, &mut buf);
    g.export_buffer(&buf);
    buf.id()
}

/// Has `t` add its passes of `stage`, and holds it to its declarations: every slot whose
/// fingerprint its passes changed must be one it declared to write or modify at this stage.
/// A technique that breaks its declaration is a bug in it, found by building any scene that
/// has it (every built-in scene is built by the tests).
fn add_declared(t: &dyn Technique, stage: Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
    let before = bb.fingerprints();
    t.add_passes(stage, g, bb);
    if let Some(slot) = crate::seam::flow::undeclared_change(&t.slots(), stage, &before, &bb.fingerprints()) {
        panic!("{} changed the {slot:?} slot at {stage:?} without declaring it (Technique::slots)", t.name());
    }
}

/// The deformed vertices the draws index (`draw::VertexSource::Deformed`): the skinned meshes'
/// outputs in `SceneGeometry::skinned` order, then the unskinned morph outputs. They move out
/// of their slots, which no technique reads after [`Stage::Simulate`].
fn assemble_deformed(bb: &mut Blackboard<'_>) {
    let skinned = bb.skinned.take().unwrap_or_default();
    let morphed = bb.morphed.take().map(|m| m.unskinned).unwrap_or_default();
    bb.deformed = skinned.into_iter().chain(morphed).collect();
}
