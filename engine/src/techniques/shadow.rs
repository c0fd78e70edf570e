//! The `shadow_map` pass: the shadow light's depth map, drawn from its (keyframed) placement
//! with slope-scaled depth bias, and read by `forward` with PCF. A scene without a shadow
//! light has no shadow pass.
use crate::frame_state::FrameGraph;
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::mesh::VERTEX_STRIDE;
use crate::scene::Shadow;
use crate::draw::Draw;
use ash::vk;
use glam::{DMat4, DVec3, DVec4};
use crate::seam::{self, Blackboard, Shared, Technique};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, LoadOp, PassKind, ResourceId};

pub const SHADOW_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Möller–Trumbore ray/triangle intersection in f64: the ray parameter of the hit, both faces
/// (the pass culls none).
fn hit_f64(o: DVec3, d: DVec3, t: &[DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-14 {
        return None;
    }
    let s = o - t[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let tt = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && tt > 0.0).then_some(tt)
}

/// The f64 CPU twin of `shadow_map`: the depth texel (i, j) of a `size`² map with world →
/// clip transform `view_proj` should hold for these world-space triangles, by a ray cast
/// through the texel's centre; 1.0 (the clear value) where nothing is hit.
pub fn depth_f64(view_proj: DMat4, triangles: &[[DVec3; 3]], size: u32, i: u32, j: u32) -> f64 {
    let inv = view_proj.inverse();
    let at_depth = |z: f64| {
        let x = (i as f64 + 0.5) / size as f64 * 2.0 - 1.0;
        let y = (j as f64 + 0.5) / size as f64 * 2.0 - 1.0;
        let p = inv * DVec4::new(x, y, z, 1.0);
        p.truncate() / p.w
    };
    let (near, far) = (at_depth(0.0), at_depth(1.0));
    let d = far - near;
    let t = triangles.iter().filter_map(|t| hit_f64(near, d, t)).fold(f64::INFINITY, f64::min);
    if !t.is_finite() || t > 1.0 {
        return 1.0;
    }
    let c = view_proj * (near + d * t).extend(1.0);
    c.z / c.w
}

pub struct ShadowPass {
    pipeline: Pipeline,
    size: u32,
}

impl ShadowPass {
    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
    }

    pub fn new(ctx: &Context, shadow: &Shadow) -> Result<Self> {
        let slots = [SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX }];
        let desc = GraphicsDesc {
            depth_format: Some(SHADOW_FORMAT),
            vertex_stride: VERTEX_STRIDE,
            attributes: &[(0, vk::Format::R32G32B32_SFLOAT, 0)],
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<crate::draw::ForwardPush>() as u32,
            depth_test: true,
            depth_write: true,
            // Both faces: closed meshes then shadow themselves without light leaking at
            // silhouettes; the slope-scaled bias removes the acne.
            cull: vk::CullModeFlags::NONE,
            depth_bias: (shadow.bias != 0.0 || shadow.slope_bias != 0.0).then_some((shadow.bias, shadow.slope_bias)),
            ..GraphicsDesc::new(whiteout_spirv::get("shadow/depth.vert")?, &[])
        };
        Ok(ShadowPass { pipeline: ctx.graphics_pipeline("shadow_map", &desc)?, size: shadow.size })
    }

    /// Adds `shadow_map`; returns the depth map, for `forward` to sample.
    pub fn add_pass(&self, g: &mut FrameGraph, frame: &BufferHandle, draws: Vec<Draw>, skinned: &[BufferHandle]) -> ImageHandle {
        let mut map = g.create_image("shadow_depth", ImageDesc::new_2d(SHADOW_FORMAT, self.size, self.size));
        let pipeline = self.pipeline;
        let mut pass = g.add_pass("shadow_map", PassKind::Raster);
        pass.depth_attachment(&mut map, LoadOp::ClearDepth(1.0));
        pass.read_buffer(frame, Access::UniformRead(rendergraph::Stage::Vertex));
        let frame_id = frame.id();
        for b in skinned {
            pass.read_buffer(b, Access::VertexBuffer);
        }
        let skinned: Vec<ResourceId> = skinned.iter().map(BufferHandle::id).collect();
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::UniformBuffer { binding: 0, buffer: frame_id }]);
            for d in &draws {
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &ctx.frame().push(d.instance));
                d.record(ctx, &skinned);
            }
        });
        map
    }
}

/// The shadow light as a technique: at [`seam::Stage::LightViews`] it leaves `shadow_map`.
impl Technique for ShadowPass {
    fn name(&self) -> &'static str {
        "shadow"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::LightViews, seam::Slot::ShadowMap, seam::Use::Write)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::LightViews {
            bb.shadow_map = Some(self.add_pass(g, &bb.frame_constants, bb.geometry.draws(), &bb.deformed));
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        ShadowPass::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a `[shadow]` light.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    Ok(build(ctx, s)?.map(|t| Box::new(t) as Box<dyn Technique>))
}

/// [`make`]'s technique as itself (tests and tools that drive its passes alone).
pub fn build(ctx: &Context, s: &Shared<'_>) -> Result<Option<ShadowPass>> {
    let Some(shadow) = &s.scene.shadow else { return Ok(None) };
    Ok(Some(ShadowPass::new(ctx, shadow)?))
}
