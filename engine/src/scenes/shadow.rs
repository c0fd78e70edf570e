//! The `shadow_map` pass: the shadow light's depth map, drawn from its (keyframed) placement
//! with slope-scaled depth bias, and read by `forward` with PCF. A scene without a shadow
//! light has no shadow pass.
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame::FrameParams;
use crate::mesh::VERTEX_STRIDE;
use crate::scene::{Scene, Shadow};
use crate::scenes::forward::{push_for, Draw};
use ash::vk;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, Graph, ImageDesc, ImageHandle, LoadOp, PassKind, ResourceId};

pub const SHADOW_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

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
            vert: whiteout_spirv::get("shadow/depth.vert")?,
            frag: &[],
            color_formats: &[],
            depth_format: Some(SHADOW_FORMAT),
            samples: vk::SampleCountFlags::TYPE_1,
            vertex_stride: VERTEX_STRIDE,
            attributes: &[(0, vk::Format::R32G32B32_SFLOAT, 0)],
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<crate::scenes::forward::ForwardPush>() as u32,
            depth_test: true,
            depth_write: true,
            // Both faces: closed meshes then shadow themselves without light leaking at
            // silhouettes; the slope-scaled bias removes the acne.
            cull: vk::CullModeFlags::NONE,
            blend: None,
            depth_bias: (shadow.bias != 0.0 || shadow.slope_bias != 0.0).then_some((shadow.bias, shadow.slope_bias)),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
        };
        Ok(ShadowPass { pipeline: ctx.graphics_pipeline("shadow_map", &desc)?, size: shadow.size })
    }

    /// Adds `shadow_map`; returns the depth map, for `forward` to sample.
    pub fn add_pass(&self, g: &mut Graph, frame: vk::Buffer, draws: Vec<Draw>, skinned: &[BufferHandle], scene: &Scene) -> ImageHandle {
        let mut map = g.create_image("shadow_depth", ImageDesc::new_2d(SHADOW_FORMAT, self.size, self.size));
        let (pipeline, scene) = (self.pipeline, scene.clone());
        let mut pass = g.add_pass("shadow_map", PassKind::Raster);
        pass.depth_attachment(&mut map, LoadOp::ClearDepth(1.0));
        for b in skinned {
            pass.read_buffer(b, Access::VertexBuffer);
        }
        let skinned: Vec<ResourceId> = skinned.iter().map(BufferHandle::id).collect();
        pass.record(move |ctx| {
            let Some(f) = ctx.frame::<FrameParams>().copied() else { return };
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::ExternalUniform { binding: 0, buffer: frame }]);
            for d in &draws {
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push_for(&scene, d.instance, f.time));
                d.record(ctx, &skinned);
            }
        });
        map
    }
}
