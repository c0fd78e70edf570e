//! The `smoke` scene: a lit, rotating, depth-tested torus drawn into a float16 4× MSAA target
//! with a D32 depth buffer, resolved through a dynamic-rendering resolve attachment.
use crate::camera::{look_at_rh, perspective_vk};
use crate::context::{Context, GraphicsDesc, Pipeline};
use crate::error::Result;
use crate::frame::FrameParams;
use crate::mesh::{torus, GpuMesh, VERTEX_STRIDE};
use ash::vk;
use glam::{Mat4, Vec3};
use rendergraph::{Graph, ImageDesc, ImageHandle, LoadOp, PassKind};

pub const HDR_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const SAMPLES: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;
/// The clear colour: a dim blue-grey background radiance.
pub const BACKGROUND: [f32; 4] = [0.02, 0.025, 0.035, 1.0];

/// Push constants of `smoke/mesh.vert`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SmokePush {
    pub view_proj: Mat4,
    pub model: Mat4,
}

/// The camera and the torus's rotation at time `t` seconds (simulated time, never the clock).
pub fn push_at(t: f64, width: u32, height: u32) -> SmokePush {
    let t = t as f32;
    let aspect = width as f32 / height.max(1) as f32;
    let proj = perspective_vk(45f32.to_radians(), aspect, 0.1, 50.0);
    let view = look_at_rh(Vec3::new(0.0, 0.8, 3.2), Vec3::ZERO, Vec3::Y);
    let model = Mat4::from_rotation_y(0.7 * t) * Mat4::from_rotation_x(0.35 + 0.3 * t);
    SmokePush { view_proj: proj * view, model }
}

pub struct Smoke {
    pipeline: Pipeline,
    mesh: GpuMesh,
}

impl Smoke {
    pub fn new(ctx: &Context) -> Result<Self> {
        let attributes = [(0, vk::Format::R32G32B32_SFLOAT, 0), (1, vk::Format::R32G32B32_SFLOAT, 12)];
        let desc = GraphicsDesc {
            vert: whiteout_spirv::get("smoke/mesh.vert")?,
            frag: whiteout_spirv::get("smoke/mesh.frag")?,
            color_formats: &[HDR_FORMAT],
            depth_format: Some(DEPTH_FORMAT),
            samples: SAMPLES,
            vertex_stride: VERTEX_STRIDE,
            attributes: &attributes,
            slots: &[],
            push_constant_bytes: std::mem::size_of::<SmokePush>() as u32,
            depth_test: true,
            depth_write: true,
            cull: vk::CullModeFlags::BACK,
            blend: None,
        };
        let pipeline = ctx.graphics_pipeline("smoke.mesh", &desc)?;
        let mesh = GpuMesh::upload(ctx, "smoke.torus", &torus(0.85, 0.32, 96, 48))?;
        Ok(Smoke { pipeline, mesh })
    }

    /// Adds the `forward` pass; returns the resolved single-sample HDR image.
    pub fn add_passes(&self, g: &mut Graph, width: u32, height: u32) -> ImageHandle {
        let mut msaa = g.create_image("hdr_msaa", ImageDesc::new_2d(HDR_FORMAT, width, height).samples(SAMPLES));
        let mut depth = g.create_image("depth", ImageDesc::new_2d(DEPTH_FORMAT, width, height).samples(SAMPLES));
        let mut hdr = g.create_image("hdr", ImageDesc::new_2d(HDR_FORMAT, width, height));
        let (pipeline, vb, ib, count) = (self.pipeline, self.mesh.vertices.buffer, self.mesh.indices.buffer, self.mesh.index_count);
        let mut pass = g.add_pass("forward", PassKind::Raster);
        pass.color_attachment(&mut msaa, LoadOp::Clear(BACKGROUND));
        pass.depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
        pass.resolve_into(&msaa, &mut hdr);
        pass.record(move |ctx| {
            let Some(f) = ctx.frame::<FrameParams>() else { return };
            let push = push_at(f.time, f.width, f.height);
            ctx.bind_pipeline(&pipeline);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.bind_vertex_buffer(vb);
            ctx.bind_index_buffer(ib, vk::IndexType::UINT32);
            ctx.draw_indexed(count, 1);
        });
        hdr
    }

    pub fn destroy(self, ctx: &Context) {
        self.mesh.destroy(ctx);
    }
}
