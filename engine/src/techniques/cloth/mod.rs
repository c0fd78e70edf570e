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
/// The garment is cut by the geometry that uploads it.
pub use crate::geometry::garment;
pub mod weight_pass;
pub mod wrinkle;
pub mod wrinkle_map;

use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::frame_state::FrameGraph;
use crate::memory::{Buffer, Image};
use crate::scene::{Cloth as ClothDef, WrinklePath};
use crate::seam::{self, Blackboard, Bound, Shared, Technique};
use ash::vk;
use glam::Vec4;
use rendergraph::executor::Binding;
use rendergraph::{Access, ImageDesc, ImageHandle, ImageImport, PassKind, Stage};

pub use weight_pass::{WrinklePass, ACCUM_FORMAT};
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
    wrinkle: WrinklePass,
    /// The garment among `SceneGeometry::skinned` (its `Blackboard::deformed` index).
    garment: usize,
    instances: Vec<usize>,
    uvs: Buffer,
    map: Image,
    map_sampler: vk::Sampler,
    accum_sampler: vk::Sampler,
    shadow_sampler: vk::Sampler,
    draw: Pipeline,
    knobs: ClothDef,
    /// The wrinkle accumulation between this frame's stages (LightViews → SceneColour): the
    /// technique's own state, not a blackboard slot.
    accumulation: std::cell::Cell<Option<ImageHandle>>,
}

impl ClothPass {
    pub fn new(ctx: &Context, s: &Shared<'_>, def: &ClothDef) -> Result<Self> {
        let part = s.geometry.garment.as_ref().ok_or_else(|| EngineError::Io { path: s.scene.path.clone(), reason: "[cloth] has no garment".into() })?;
        let mesh = &s.geometry.skinned[part.skinned];
        let bind: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| [v.position[0], v.position[1], v.position[2]]).collect();
        let wrinkle = WrinklePass::new(ctx, resolve_path(ctx, def.path)?, &bind, &mesh.indices)?;
        let made = (|| -> Result<(Buffer, Image, Pipeline)> {
            let uvs = Buffer::with_data(ctx, "garment.uvs", vk::BufferUsageFlags::STORAGE_BUFFER, &part.uvs)?;
            let side = wrinkle_map::SIZE as u32;
            let map = Image::upload(ctx, "wrinkle_map", &ImageDesc::new_2d(MAP_FORMAT, side, side), &wrinkle_map::texels(def.wrinkle_depth as f64))?;
            Ok((uvs, map, draw_pipeline(ctx, crate::color::format(s.scene.scene_colour), s.scene.shadow.is_some())?))
        })();
        let (uvs, map, draw) = match made {
            Ok(m) => m,
            Err(e) => {
                wrinkle.destroy(ctx);
                return Err(e);
            }
        };
        let instances = s.scene.instances.iter().enumerate().filter(|(_, i)| i.mesh == def.mesh).map(|(k, _)| k).collect();
        Ok(ClothPass {
            wrinkle,
            garment: part.skinned,
            instances,
            uvs,
            map,
            map_sampler: ctx.tiling_sampler()?,
            accum_sampler: ctx.sampler(false)?,
            shadow_sampler: ctx.shadow_sampler()?,
            draw,
            knobs: def.clone(),
            accumulation: Default::default(),
        })
    }

    /// Which path computes the wrinkle weights (`gs` or `compute`).
    pub fn path(&self) -> WrinklePath {
        self.wrinkle.path()
    }

    /// The `wrinkle_weight` pass (tests and benches run it on its own).
    pub fn wrinkle_pass(&self) -> &WrinklePass {
        &self.wrinkle
    }

    /// The garment's index among the skinned meshes (and `Blackboard::deformed`).
    pub fn garment(&self) -> usize {
        self.garment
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
        let accum = self.accumulation.take().expect("the wrinkle pass ran at Stage::LightViews");
        let garment = bb.deformed.get(self.garment).expect("the garment is a skinned mesh (checked at load)");
        let t = bb.targets.colour_and_depth(g, "cloth");
        let mut pass = g.add_pass("cloth", PassKind::Raster);
        pass.color_attachment(t.colour, t.colour_load);
        pass.depth_attachment(t.depth, t.depth_load);
        pass.read_buffer(garment, Access::VertexBuffer);
        pass.read_image(&accum, Access::SampledRead(Stage::Vertex));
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
        let (index_buffer, count) = self.wrinkle.index_buffer();
        let (pipeline, vertices) = (self.draw, garment.id());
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
    }

    pub fn destroy(self, ctx: &Context) {
        self.wrinkle.destroy(ctx);
        ctx.release_pipeline(&self.draw);
        for s in [self.map_sampler, self.accum_sampler, self.shadow_sampler] {
            ctx.release_sampler(s);
        }
        self.uvs.destroy(ctx);
        self.map.destroy(ctx);
    }
}

/// The garment's draw pipeline (the forward lit state; the shadow map when there is a light).
fn draw_pipeline(ctx: &Context, format: vk::Format, shadowed: bool) -> Result<Pipeline> {
    let vf = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let sampled = |binding, stages| SlotDesc { binding, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages };
    let mut slots = vec![
        SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vf },
        sampled(3, vk::ShaderStageFlags::VERTEX),
        weight_pass::storage_slot(4, vk::ShaderStageFlags::VERTEX),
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
    ctx.graphics_pipeline("cloth", &lit)
}

/// The cloth as a technique: `wrinkle_weight` at [`seam::Stage::LightViews`] (after skinning),
/// the garment's draw at [`seam::Stage::SceneColour`] before `forward`.
impl Technique for ClothPass {
    fn name(&self) -> &'static str {
        "cloth"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::SceneColour, seam::Slot::ShadowMap, seam::Use::ReadIfAny)]
    }

    /// `wrinkle_path`: which wrinkle-weight path ran (`gs` or `compute`).
    fn stats(&self, _slot: usize) -> Result<Vec<(&'static str, serde_json::Value)>> {
        Ok(vec![("wrinkle_path", self.path().name().into())])
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        match stage {
            seam::Stage::LightViews => {
                let garment = bb.deformed.get(self.garment).expect("the garment is a skinned mesh (checked at load)");
                self.accumulation.set(Some(self.wrinkle.add_pass(g, garment)));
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
    Ok(build(ctx, s)?.map(|t| Box::new(t) as Box<dyn Technique>))
}

/// [`make`]'s technique as itself (tests and tools that drive its passes alone).
pub fn build(ctx: &Context, s: &Shared<'_>) -> Result<Option<ClothPass>> {
    let Some(c) = &s.scene.cloth else { return Ok(None) };
    Ok(Some(ClothPass::new(ctx, s, c)?))
}
