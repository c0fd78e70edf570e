//! What the passes that draw scene meshes share: the scene-colour and depth formats, the lit
//! mesh pipeline state and push block, and one draw of an instance's mesh. Forward, shadow,
//! cube capture, hair and the PRT hero all draw through these; none owns them.
#![deny(unsafe_code)]
use crate::context::{GraphicsDesc, SlotDesc};
use crate::mesh::VERTEX_STRIDE;
use crate::scene::Scene;
use ash::vk;
use glam::{Vec3, Vec4};

pub const HDR_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const SAMPLES: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;

/// Push constants of `forward/lit.*`: the model matrix's three affine rows.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ForwardPush {
    pub model_rows: [Vec4; 3],
    /// x: 1 when the draw samples its light map (binding 2).
    pub lightmap: Vec4,
    /// rgb: albedo; a: roughness.
    pub material: Vec4,
    /// rgb: emitted radiance (scene units), added before fog.
    pub emission: Vec4,
}

/// The push constants for drawing instance `i` of `scene` at time `t`.
pub fn push_for(scene: &Scene, instance: usize, t: f64) -> ForwardPush {
    let inst = &scene.instances[instance];
    let m = inst.model(t).transpose();
    let mat = &scene.meshes[inst.mesh];
    ForwardPush { model_rows: [m.x_axis, m.y_axis, m.z_axis], lightmap: Vec4::ZERO, material: Vec3::from(mat.albedo).extend(mat.roughness), emission: Vec3::from(mat.emission).extend(0.0) }
}

/// Where a draw's vertices come from.
#[derive(Clone, Copy, Debug)]
pub enum VertexSource {
    /// A static vertex buffer.
    Buffer(vk::Buffer),
    /// Graph buffer `k` of `Blackboard::deformed`: a `skinning` output, or after those a
    /// `morph` output of a mesh that is not skinned.
    Deformed(usize),
}

/// One draw of the forward pass (part of an instance's mesh), shared with the shadow pass.
#[derive(Clone, Copy, Debug)]
pub struct Draw {
    pub vertices: VertexSource,
    pub indices: vk::Buffer,
    pub count: u32,
    /// The scene instance whose model matrix it uses.
    pub instance: usize,
    /// Index into the forward pass's light maps (0: none; a black texture is bound).
    pub lightmap: usize,
    /// Drawn by its technique's own pass (the garment: `cloth`) rather than by `forward`; the
    /// shadow light still sees it.
    pub own_pass: bool,
    /// A part of a glTF mesh drawn with the file's material: `forward` draws these textured
    /// vertices through its textured pipeline, as does the cube capture; the shadow map draws
    /// `vertices`.
    pub textured: Option<TexturedDraw>,
}

/// The textured side of a [`Draw`].
#[derive(Clone, Copy, Debug)]
pub struct TexturedDraw {
    /// Vertices in `geometry::textured::TexturedVertex` layout; `None`: the draw's own
    /// deformed vertices (a skinned part, plain layout, TEXCOORD_0 in the uv slot), which
    /// `forward` draws through its deformed textured pipeline.
    pub vertices: Option<vk::Buffer>,
    /// Index into `SceneGeometry::textured.materials`.
    pub material: usize,
}

impl Draw {
    /// Binds the draw's buffers (`deformed`: the skinning and morph passes' outputs) and
    /// draws it.
    pub fn record<F>(&self, ctx: &mut rendergraph::executor::PassContext<'_, F>, deformed: &[rendergraph::ResourceId]) {
        match self.vertices {
            VertexSource::Buffer(b) => ctx.bind_vertex_buffer(b),
            VertexSource::Deformed(k) => ctx.bind_graph_vertex_buffer(deformed[k]),
        }
        ctx.bind_index_buffer(self.indices, vk::IndexType::UINT32);
        ctx.draw_indexed(self.count, 1);
    }

    /// Draws a glTF part's textured vertices (`textured`, this draw's textured side), or its
    /// deformed ones where the part has no static textured vertices.
    pub fn record_textured<F>(&self, ctx: &mut rendergraph::executor::PassContext<'_, F>, textured: &TexturedDraw, deformed: &[rendergraph::ResourceId]) {
        match textured.vertices {
            Some(b) => ctx.bind_vertex_buffer(b),
            None => return self.record(ctx, deformed),
        }
        ctx.bind_index_buffer(self.indices, vk::IndexType::UINT32);
        ctx.draw_indexed(self.count, 1);
    }

    /// Whether the draw is a glTF part with static textured vertices (the textured pipelines'
    /// layout).
    pub fn has_textured_vertices(&self) -> bool {
        self.textured.is_some_and(|t| t.vertices.is_some())
    }

    /// Whether the draw is a skinned glTF part drawn with its material from its deformed
    /// vertices.
    pub fn is_deformed_textured(&self) -> bool {
        self.textured.is_some_and(|t| t.vertices.is_none())
    }
}

/// The forward pass's pipeline state for lit meshes (4× MSAA into the scene colour, depth
/// tested and written, back faces culled, the forward push block); the PRT hero's pipeline
/// differs only in its shaders and descriptors.
pub fn lit_desc<'a>(vert: &'a [u32], frag: &'a [u32], hdr_format: &'a [vk::Format; 1], slots: &'a [SlotDesc]) -> GraphicsDesc<'a> {
    GraphicsDesc {
        color_formats: hdr_format,
        depth_format: Some(DEPTH_FORMAT),
        samples: SAMPLES,
        vertex_stride: VERTEX_STRIDE,
        attributes: &crate::mesh::VERTEX_ATTRIBUTES,
        slots,
        push_constant_bytes: std::mem::size_of::<ForwardPush>() as u32,
        depth_test: true,
        depth_write: true,
        cull: vk::CullModeFlags::BACK,
        ..GraphicsDesc::new(vert, frag)
    }
}

/// The binding of the hero's capture atlas in `prt_lit.frag` (bindings 6–11 are its material's).
pub const HERO_ATLAS_BINDING: u32 = 13;

/// A hero that `forward` draws through its own pipeline (the PRT hero): plain data its
/// technique hands over on the blackboard, so `forward` knows nothing of PRT. It reads the
/// frame's SH coefficients (`Blackboard::sh`) besides these.
pub struct HeroDraw {
    pub instance: usize,
    pub pipeline: crate::context::Pipeline,
    /// Per part: the skinned mesh it draws (`None`: the static part) and the graph buffer of
    /// its per-vertex data (PRT: the world transfer).
    pub parts: Vec<(Option<usize>, rendergraph::BufferHandle)>,
    /// The capture atlas (reflections).
    pub atlas: rendergraph::ImageHandle,
    pub atlas_sampler: vk::Sampler,
    /// pc.lightmap: y band 1 per pixel, z the light to skip, w the bump.
    pub knobs: Vec4,
    /// pc.emission.a: the capture's face size.
    pub face: f32,
    /// The hero's material, an index into `TexturedMeshes::materials` (its block and five
    /// textures, bindings 6–11), when it takes one from its file.
    pub material: Option<usize>,
}

/// Where a pass's uniform block comes from: a graph import (frames: declared, bound by id) or
/// a host buffer (standalone tests and benches that build one-pass graphs).
#[derive(Clone, Copy)]
pub enum Uniforms<'a> {
    Graph(&'a rendergraph::BufferHandle),
    Host(vk::Buffer),
}

impl Uniforms<'_> {
    /// Declares the read (vertex and fragment stages) when it is a graph resource.
    pub fn declare<F>(&self, pass: &mut rendergraph::PassBuilder<'_, F>) {
        if let Uniforms::Graph(h) = self {
            pass.read_buffer(h, rendergraph::Access::UniformRead(rendergraph::Stage::Vertex));
            pass.read_buffer(h, rendergraph::Access::UniformRead(rendergraph::Stage::Fragment));
        }
    }

    /// The push-descriptor binding at `binding`.
    pub fn binding(&self, binding: u32) -> rendergraph::executor::Binding {
        match *self {
            Uniforms::Graph(h) => rendergraph::executor::Binding::UniformBuffer { binding, buffer: h.id() },
            Uniforms::Host(buffer) => rendergraph::executor::Binding::ExternalUniform { binding, buffer },
        }
    }
}
