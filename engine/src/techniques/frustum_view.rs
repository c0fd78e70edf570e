//! The `shadow_frustum` debug view: the shadow light's frustum drawn as lines over the resolved
//! HDR image, so an artist placing the shadow light sees what its depth map covers. It is in the
//! graph only while it is on (key F in `run`, `--view shadow_frustum` in `capture`).
use crate::frame_state::FrameGraph;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use ash::vk;
use crate::seam::{self, Blackboard, Shared, Technique};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageHandle, LoadOp, PassKind, Stage};

/// The view (key F in `run`, `--view shadow_frustum`).
pub const VIEW: seam::ViewDecl = seam::ViewDecl { name: "shadow_frustum", key: 'f', shows: "the shadow light's frustum as lines", needs: "a scene with a [shadow] light" };

pub struct FrustumView {
    pipeline: Pipeline,
}

impl FrustumView {
    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
    }

    /// A pipeline drawing into the resolved scene colour of `hdr_format`.
    pub fn new(ctx: &Context, hdr_format: vk::Format) -> Result<Self> {
        let slots = [SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX }];
        let desc = GraphicsDesc {
            color_formats: &[hdr_format],
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<crate::draw::ForwardPush>() as u32,
            topology: vk::PrimitiveTopology::LINE_LIST,
            ..GraphicsDesc::new(whiteout_spirv::get("debug/frustum.vert")?, whiteout_spirv::get("debug/frustum.frag")?)
        };
        Ok(FrustumView { pipeline: ctx.graphics_pipeline("shadow_frustum", &desc)? })
    }

    /// Adds `shadow_frustum`, drawing onto `hdr` (loaded, so the frame stays underneath).
    pub fn add_pass(&self, g: &mut FrameGraph, hdr: &mut ImageHandle, frame: &BufferHandle) {
        let pipeline = self.pipeline;
        let mut pass = g.add_pass("shadow_frustum", PassKind::Raster);
        pass.color_attachment(hdr, LoadOp::Load);
        pass.read_buffer(frame, Access::UniformRead(Stage::Vertex));
        let frame_id = frame.id();
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::UniformBuffer { binding: 0, buffer: frame_id }]);
            ctx.draw(24, 1);
        });
    }
}

/// The frustum view as a technique: at [`seam::Stage::AfterScene`], while the view is on.
impl Technique for FrustumView {
    fn name(&self) -> &'static str {
        "shadow_frustum"
    }

    /// Draws onto the scene colour while the view is on.
    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::AfterScene, seam::Slot::Hdr, seam::Use::Modify)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if let (seam::Stage::AfterScene, true, Some(hdr)) = (stage, bb.views.on(VIEW.name), bb.hdr.as_mut()) {
            self.add_pass(g, hdr, &bb.frame_constants);
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        FrustumView::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a shadow light to show.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    if s.scene.shadow.is_none() {
        return Ok(None);
    }
    Ok(Some(Box::new(FrustumView::new(ctx, s.hdr_format)?)))
}
