//! `cloth`: the seed's clothing wrinkles from the DX10 geometry shader. The garment (cut from
//! the `[cloth]` character, [`garment`]) is skinned with her; every frame `wrinkle_weight`
//! compares each deformed triangle's area with its bind-pose area and averages the change per
//! vertex ([`wrinkle`]): on the geometry-shader path each triangle emits one point per corner
//! onto that vertex's texel of an RGBA32F image, where additive blending sums them; on the
//! compute path (devices without geometry shaders) each vertex sums its bind-pose adjacency in
//! the same order. The `cloth` pass then draws the garment into the scene colour before
//! `forward`, blending the generated wrinkle normal map ([`wrinkle_map`]) in by the
//! interpolated per-vertex weight where the cloth compressed.
#![deny(unsafe_code)]
pub mod garment;
pub mod wrinkle;
pub mod wrinkle_map;

use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::draw::{DEPTH_FORMAT, SAMPLES};
use crate::error::{EngineError, Result};
use crate::frame_state::FrameGraph;
use crate::memory::{Buffer, Image};
use crate::scene::{Cloth as ClothDef, WrinklePath};
use crate::seam::{self, Blackboard, Bound, Shared, Technique};
use ash::vk;
use glam::Vec4;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, ImageImport, LoadOp, PassKind, Stage};

/// The accumulation image's format: (Σ r, count) in x, y. Float32 so that the sums of a few
/// dozen ratios stay exact to f32 rounding; it must blend for the geometry-shader path.
pub const ACCUM_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const MAP_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The path a context and a scene's choice resolve to: the geometry shader where asked for
/// (or by default) and the device has it and can blend the accumulation format.
pub fn resolve_path(ctx: &Context, asked: WrinklePath) -> Result<WrinklePath> {
    let gs = ctx.has_geometry_shader() && ctx.can_blend(ACCUM_FORMAT);
    match asked {
        WrinklePath::Auto => Ok(if gs { WrinklePath::Gs } else { WrinklePath::Compute }),
        WrinklePath::Gs if !gs => Err(EngineError::Io { path: "--wrinkle-path".into(), reason: "gs needs geometry shaders and blending on R32G32B32A32_SFLOAT, which this device lacks (use compute)".into() }),
        p => Ok(p),
    }
}

pub struct ClothPass {
    path: WrinklePath,
    /// The garment among `SceneGeometry::skinned` (its `Blackboard::deformed` index).
    garment: usize,
    instances: Vec<usize>,
    vertex_count: u32,
    index_count: u32,
    index_buffer: vk::Buffer,
    inv_area: Buffer,
    indices: Buffer,
    offsets: Buffer,
    triangles: Buffer,
    uvs: Buffer,
    map: Image,
    map_sampler: vk::Sampler,
    accum_sampler: vk::Sampler,
    shadow_sampler: vk::Sampler,
    wrinkle: Pipeline,
    draw: Pipeline,
    knobs: ClothDef,
    background: [f32; 3],
}

impl ClothPass {
    pub fn new(ctx: &Context, s: &Shared<'_>, def: &ClothDef) -> Result<Self> {
        let part = s.geometry.garment.as_ref().ok_or_else(|| EngineError::Io { path: s.scene.path.clone(), reason: "[cloth] has no garment".into() })?;
        let mesh = &s.geometry.skinned[part.skinned];
        let bind: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| [v.position[0], v.position[1], v.position[2]]).collect();
        let path = resolve_path(ctx, def.path)?;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let (offsets, triangles) = wrinkle::adjacency(bind.len(), &mesh.indices);
        let inv_area = Buffer::with_data(ctx, "garment.inv_bind_area", storage, &wrinkle::inverse_bind_areas(&bind, &mesh.indices))?;
        let indices = Buffer::with_data(ctx, "garment.triangles", storage, &mesh.indices)?;
        let offsets = Buffer::with_data(ctx, "garment.adjacency_offsets", storage, &offsets)?;
        let triangles = Buffer::with_data(ctx, "garment.adjacency", storage, &triangles)?;
        let uvs = Buffer::with_data(ctx, "garment.uvs", storage, &part.uvs)?;
        let side = wrinkle_map::SIZE as u32;
        let map = Image::upload(ctx, "wrinkle_map", &ImageDesc::new_2d(MAP_FORMAT, side, side), &wrinkle_map::texels(def.wrinkle_depth as f64))?;
        let (wrinkle, draw) = pipelines(ctx, path, crate::color::format(s.scene.scene_colour), s.scene.shadow.is_some())?;
        let instances = s.scene.instances.iter().enumerate().filter(|(_, i)| i.mesh == def.mesh).map(|(k, _)| k).collect();
        Ok(ClothPass {
            path,
            garment: part.skinned,
            instances,
            vertex_count: bind.len() as u32,
            index_count: mesh.indices.len() as u32,
            index_buffer: mesh.index_buffer(),
            inv_area,
            indices,
            offsets,
            triangles,
            uvs,
            map,
            map_sampler: ctx.tiling_sampler()?,
            accum_sampler: ctx.sampler(false)?,
            shadow_sampler: ctx.shadow_sampler()?,
            wrinkle,
            draw,
            knobs: def.clone(),
            background: s.scene.background,
        })
    }

    /// Which path computes the wrinkle weights (`gs` or `compute`).
    pub fn path(&self) -> WrinklePath {
        self.path
    }

    /// Adds `wrinkle_weight` reading the skinned garment `garment`; returns the accumulation.
    pub fn add_wrinkle_pass(&self, g: &mut FrameGraph, garment: &BufferHandle) -> ImageHandle {
        let (w, h) = wrinkle::extent(self.vertex_count as usize);
        let mut accum = g.create_image("wrinkle_accum", ImageDesc::new_2d(ACCUM_FORMAT, w, h));
        let (pipeline, vertices, inv) = (self.wrinkle, garment.id(), self.inv_area.buffer);
        let mut pass = g.add_pass("wrinkle_weight", if self.path == WrinklePath::Gs { PassKind::Raster } else { PassKind::Compute });
        if self.path == WrinklePath::Gs {
            pass.color_attachment(&mut accum, LoadOp::Clear([0.0; 4]));
            pass.read_buffer(garment, Access::VertexBuffer);
            let (index_buffer, count) = (self.index_buffer, self.index_count);
            pass.record(move |ctx| {
                ctx.bind_pipeline(&pipeline);
                ctx.push_bindings(&pipeline, &[Binding::ExternalStorage { binding: 0, buffer: inv }]);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::GEOMETRY | vk::ShaderStageFlags::FRAGMENT, &[w, h]);
                ctx.bind_graph_vertex_buffer(vertices);
                ctx.bind_index_buffer(index_buffer, vk::IndexType::UINT32);
                ctx.draw_indexed(count, 1);
            });
        } else {
            pass.write_image(&mut accum, Access::StorageWrite(Stage::Compute));
            pass.read_buffer(garment, Access::StorageRead(Stage::Compute));
            let (indices, offsets, triangles, count, image) = (self.indices.buffer, self.offsets.buffer, self.triangles.buffer, self.vertex_count, accum.id());
            pass.record(move |ctx| {
                ctx.bind_pipeline(&pipeline);
                let e = |binding, buffer| Binding::ExternalStorage { binding, buffer };
                ctx.push_bindings(&pipeline, &[e(0, inv), Binding::StorageBuffer { binding: 1, buffer: vertices }, e(2, indices), e(3, offsets), e(4, triangles), Binding::StorageImage { binding: 5, image }]);
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &count);
                ctx.dispatch(count.div_ceil(64), 1, 1);
            });
        }
        accum
    }

    fn import_map(&self, g: &mut FrameGraph, binds: &mut Vec<(rendergraph::ResourceId, Bound)>) -> ImageHandle {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        let image = g.import_image("wrinkle_map", self.map.desc.clone(), import);
        binds.push((image.id(), Bound::Image { image: self.map.image, view: self.map.view }));
        image
    }

    /// Adds the `cloth` pass: the garment into the MSAA scene colour and depth, before forward.
    fn add_draw_pass(&self, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        let map = self.import_map(g, &mut bb.binds);
        let (Some(accum), Some(garment)) = (bb.wrinkle.as_ref(), bb.deformed.get(self.garment)) else { return };
        let Some(msaa) = bb.scene_colour_msaa.as_mut() else { return };
        let depth_load = if bb.scene_depth.is_some() { LoadOp::Load } else { LoadOp::ClearDepth(1.0) };
        let mut depth = bb.scene_depth.take().unwrap_or_else(|| g.create_image("depth", ImageDesc::new_2d(DEPTH_FORMAT, bb.width, bb.height).samples(SAMPLES)));
        let [r, gr, b] = self.background;
        let mut pass = g.add_pass("cloth", PassKind::Raster);
        pass.color_attachment(msaa, if bb.scene_colour_drawn { LoadOp::Load } else { LoadOp::Clear([r, gr, b, 1.0]) });
        pass.depth_attachment(&mut depth, depth_load);
        pass.read_buffer(garment, Access::VertexBuffer);
        pass.read_image(accum, Access::SampledRead(Stage::Vertex));
        pass.read_image(&map, Access::SampledRead(Stage::Fragment));
        let shadow = bb.shadow_map.as_ref().map(|m| {
            pass.read_image(m, Access::SampledRead(Stage::Fragment));
            Binding::Sampled { binding: 1, image: m.id(), sampler: self.shadow_sampler }
        });
        crate::draw::Uniforms::Graph(&bb.frame_constants).declare(&mut pass);
        let bindings = [
            Binding::UniformBuffer { binding: 0, buffer: bb.frame_constants.id() },
            Binding::Sampled { binding: 3, image: accum.id(), sampler: self.accum_sampler },
            Binding::ExternalStorage { binding: 4, buffer: self.uvs.buffer },
            Binding::Sampled { binding: 5, image: map.id(), sampler: self.map_sampler },
            shadow.unwrap_or(Binding::Sampled { binding: 1, image: map.id(), sampler: self.map_sampler }),
        ];
        let n = if shadow.is_some() { 5 } else { 4 };
        let (pipeline, vertices, index_buffer, count) = (self.draw, garment.id(), self.index_buffer, self.index_count);
        let instances = self.instances.clone();
        let k = &self.knobs;
        let (lightmap, material) = (Vec4::new(0.0, k.gain, k.wrinkle_repeat, 0.0), glam::Vec3::from(k.albedo).extend(k.roughness));
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &bindings[..n]);
            for &i in &instances {
                let mut push = ctx.frame().push(i);
                push.lightmap = lightmap;
                push.material = material;
                push.emission = Vec4::ZERO;
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
                ctx.bind_graph_vertex_buffer(vertices);
                ctx.bind_index_buffer(index_buffer, vk::IndexType::UINT32);
                ctx.draw_indexed(count, 1);
            }
        });
        bb.scene_colour_drawn = true;
        bb.scene_depth = Some(depth);
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.wrinkle);
        ctx.release_pipeline(&self.draw);
        for s in [self.map_sampler, self.accum_sampler, self.shadow_sampler] {
            ctx.release_sampler(s);
        }
        for b in [self.inv_area, self.indices, self.offsets, self.triangles, self.uvs] {
            b.destroy(ctx);
        }
        self.map.destroy(ctx);
    }
}

/// The wrinkle pipeline of `path` and the garment's draw pipeline.
fn pipelines(ctx: &Context, path: WrinklePath, format: vk::Format, shadowed: bool) -> Result<(Pipeline, Pipeline)> {
    let storage = |binding, stages| SlotDesc { binding, ty: vk::DescriptorType::STORAGE_BUFFER, stages };
    let wrinkle = if path == WrinklePath::Gs {
        let formats = [ACCUM_FORMAT];
        let add = vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::ONE)
            .dst_color_blend_factor(vk::BlendFactor::ONE)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE)
            .alpha_blend_op(vk::BlendOp::ADD)
            .color_write_mask(vk::ColorComponentFlags::RGBA);
        let attributes = [(0, vk::Format::R32G32B32_SFLOAT, 0)];
        let slots = [storage(0, vk::ShaderStageFlags::GEOMETRY)];
        let geom = whiteout_spirv::get("cloth/wrinkle.geom")?;
        let desc = GraphicsDesc {
            geom,
            color_formats: &formats,
            vertex_stride: crate::mesh::VERTEX_STRIDE,
            attributes: &attributes,
            slots: &slots,
            push_constant_bytes: 8,
            blend: Some(add),
            ..GraphicsDesc::new(whiteout_spirv::get("cloth/wrinkle.vert")?, whiteout_spirv::get("cloth/wrinkle.frag")?)
        };
        ctx.graphics_pipeline("wrinkle_weight.gs", &desc)?
    } else {
        let c = vk::ShaderStageFlags::COMPUTE;
        let mut slots: Vec<SlotDesc> = (0..5).map(|b| storage(b, c)).collect();
        slots.push(SlotDesc { binding: 5, ty: vk::DescriptorType::STORAGE_IMAGE, stages: c });
        ctx.compute_pipeline("wrinkle_weight.compute", whiteout_spirv::get("cloth/wrinkle.comp")?, &slots, 4)?
    };
    let vf = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let sampled = |binding, stages| SlotDesc { binding, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages };
    let mut slots = vec![
        SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vf },
        sampled(3, vk::ShaderStageFlags::VERTEX),
        storage(4, vk::ShaderStageFlags::VERTEX),
        sampled(5, vk::ShaderStageFlags::FRAGMENT),
    ];
    let mut defines = Vec::new();
    if shadowed {
        defines.push(("SHADOW", "1"));
        slots.push(sampled(1, vk::ShaderStageFlags::FRAGMENT));
    }
    let frag = ctx.compile_shader("cloth/cloth.frag", &defines)?;
    let formats = [format];
    // The garment's UVs come from their own buffer: the vertex's light-map uv is not read.
    let lit = GraphicsDesc { attributes: &crate::mesh::VERTEX_ATTRIBUTES[..2], ..crate::draw::lit_desc(whiteout_spirv::get("cloth/cloth.vert")?, &frag, &formats, &slots) };
    match ctx.graphics_pipeline("cloth", &lit) {
        Ok(draw) => Ok((wrinkle, draw)),
        Err(e) => {
            ctx.release_pipeline(&wrinkle);
            Err(e)
        }
    }
}

/// The cloth as a technique: `wrinkle_weight` at [`seam::Stage::LightViews`] (after skinning),
/// the garment's draw at [`seam::Stage::SceneColour`] before `forward`.
impl Technique for ClothPass {
    fn name(&self) -> &'static str {
        "cloth"
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        match stage {
            seam::Stage::LightViews => {
                if let Some(garment) = bb.deformed.get(self.garment) {
                    let accum = self.add_wrinkle_pass(g, garment);
                    bb.wrinkle = Some(accum);
                }
            }
            seam::Stage::SceneColour => self.add_draw_pass(g, bb),
            _ => {}
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        ClothPass::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a `[cloth]`.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(c) = &s.scene.cloth else { return Ok(None) };
    Ok(Some(Box::new(ClothPass::new(ctx, s, c)?)))
}
