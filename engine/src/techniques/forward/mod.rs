//! The `forward` pass: every instance of a scene, lit by its directional lights, drawn into a
//! float16 4× MSAA target with a D32 depth buffer and resolved through a dynamic-rendering
//! resolve attachment.
pub mod materials;

use crate::frame_state::FrameGraph;
use crate::context::{Context, Pipeline, SlotDesc};
use crate::draw::{lit_desc, Draw, HeroDraw, VertexSource};
pub use crate::draw::{DEPTH_FORMAT, HDR_FORMAT};
use crate::error::Result;
pub use crate::geometry::{LIGHTMAP_FORMAT, LIGHTMAP_SIZE};
pub use crate::view::{view_proj, MAX_LIGHTS};
use crate::scene::Scene;
use ash::vk;
use glam::Vec4;
use crate::seam::{self, Blackboard, Shared, Technique};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferHandle, ImageDesc, ImageHandle, PassKind, ResourceId, Stage};

/// The f64 CPU twin of `brdf_cos` in `forward/lit.frag`: Lambert diffuse plus GGX specular with
/// Smith-Schlick visibility and Schlick's Fresnel (F0 = 0.04), times cos θ_l, for unit vectors
/// `n`, `l`, `v`. Radiance out = this × the light's irradiance at normal incidence.
pub fn brdf_cos_f64(n: glam::DVec3, l: glam::DVec3, v: glam::DVec3, albedo: [f64; 3], roughness: f64) -> [f64; 3] {
    let ndl = n.dot(l).max(0.0);
    let ndv = n.dot(v).max(1e-4);
    if ndl <= 0.0 {
        return [0.0; 3];
    }
    let lv = l + v;
    let h = if lv.length_squared() > 1e-12 { lv.normalize() } else { n };
    let a = (roughness * roughness).max(1e-3);
    let a2 = a * a;
    let ndh = n.dot(h).max(0.0);
    let denom = ndh * ndh * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f64::consts::PI * denom * denom);
    let k = 0.5 * a;
    let g = (ndl / (ndl * (1.0 - k) + k)) * (ndv / (ndv * (1.0 - k) + k));
    let fresnel = 0.04 + 0.96 * (1.0 - v.dot(h).max(0.0)).powi(5);
    let specular = d * g * fresnel / (4.0 * ndl * ndv);
    albedo.map(|c| (c / std::f64::consts::PI * (1.0 - fresnel) + specular) * ndl)
}

/// What the `forward` pass draws on and reads.
pub struct ForwardInputs<'a> {
    /// The MSAA colour and depth targets, each with how the pass begins on it (the frame's:
    /// `seam::SceneTargets`).
    pub targets: seam::targets::Attachments<'a>,
    /// The shadow light's depth map, when the scene has one.
    pub shadow: Option<&'a ImageHandle>,
    /// The skinning pass's vertex buffers.
    pub skinned: &'a [BufferHandle],
    /// The light maps, imported by `SceneGeometry::import_lightmaps`.
    pub lightmaps: &'a [ImageHandle],
    /// The scene's draws (`SceneGeometry::draws`).
    pub draws: Vec<Draw>,
    /// The materials' textures, imported (`seam::MaterialTextures`), and the frame's
    /// view of them.
    pub textures: &'a seam::MaterialTextures,
    /// The frame constants (an imported uniform block).
    pub frame: &'a BufferHandle,
    /// A hero drawn through its own pipeline (the PRT hero), with the frame's SH coefficients
    /// it reads, when the scene has one.
    pub hero: Option<(&'a HeroDraw, &'a BufferHandle)>,
    pub width: u32,
    pub height: u32,
}

pub struct Forward {
    pipeline: Pipeline,
    /// glTF meshes with their materials (`forward::materials`), when the scene has any: the
    /// static parts' pipeline and the skinned parts'.
    textured: Option<(Pipeline, Pipeline)>,
    /// The scene colour's format (`techniques::hdr::format`).
    pub hdr_format: vk::Format,
    shadow_sampler: vk::Sampler,
    lightmap_sampler: vk::Sampler,
}

impl Forward {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let hdr_format = crate::color::format(scene.scene_colour);
        let shadowed = scene.shadow.is_some();
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 2, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 1, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
        ];
        // The shadowed permutation samples the shadow map; the other has no binding 1.
        let frag = if shadowed { ctx.compile_shader("forward/lit.frag", &[("SHADOW", "1")])? } else { whiteout_spirv::get("forward/lit.frag")?.to_vec() };
        let formats = [hdr_format];
        let desc = lit_desc(whiteout_spirv::get("forward/lit.vert")?, &frag, &formats, &slots[..if shadowed { 3 } else { 2 }]);
        let pipeline = ctx.graphics_pipeline("forward.lit", &desc)?;
        let samplers = ctx.shadow_sampler().and_then(|s| match ctx.sampler(true) {
            Ok(l) => Ok((s, l)),
            Err(e) => {
                ctx.release_sampler(s);
                Err(e)
            }
        });
        let textured = if scene.meshes.iter().any(|m| m.gltf_materials) {
            materials::pipeline(ctx, hdr_format, shadowed, false).and_then(|s| match materials::pipeline(ctx, hdr_format, shadowed, true) {
                Ok(d) => Ok(Some((s, d))),
                Err(e) => {
                    ctx.release_pipeline(&s);
                    Err(e)
                }
            })
        } else {
            Ok(None)
        };
        let samplers = samplers.and_then(|s| match textured {
            Ok(t) => Ok((s, t)),
            Err(e) => {
                ctx.release_sampler(s.0);
                ctx.release_sampler(s.1);
                Err(e)
            }
        });
        match samplers {
            Ok(((shadow_sampler, lightmap_sampler), textured)) => Ok(Forward { pipeline, textured, hdr_format, shadow_sampler, lightmap_sampler }),
            Err(e) => {
                ctx.release_pipeline(&pipeline);
                Err(e)
            }
        }
    }

    /// Adds the `forward` pass (see [`ForwardInputs`]); returns the resolved single-sample HDR
    /// image and the light maps' ids.
    pub fn add_passes(&self, g: &mut FrameGraph, inputs: ForwardInputs<'_>) -> (ImageHandle, Vec<ResourceId>) {
        let ForwardInputs { targets, shadow, skinned, lightmaps, draws, textures, frame, hero, width, height } = inputs;
        let seam::targets::Attachments { colour: msaa, colour_load, depth, depth_load } = targets;
        let mut hdr = g.create_image("hdr", ImageDesc::new_2d(self.hdr_format, width, height));
        let (pipeline, textured) = (self.pipeline, self.textured);
        let shadow_binding = shadow.map(|h| Binding::Sampled { binding: 1, image: h.id(), sampler: self.shadow_sampler });
        let lightmap_sampler = self.lightmap_sampler;
        let mut pass = g.add_pass("forward", PassKind::Raster);
        pass.color_attachment(msaa, colour_load);
        pass.depth_attachment(depth, depth_load);
        pass.resolve_into(msaa, &mut hdr);
        if let Some(h) = shadow {
            pass.read_image(h, Access::SampledRead(Stage::Fragment));
        }
        crate::draw::Uniforms::Graph(frame).declare(&mut pass);
        let frame = frame.id();
        for b in skinned {
            pass.read_buffer(b, Access::VertexBuffer);
        }
        for l in lightmaps.iter().chain(&textures.handles) {
            pass.read_image(l, Access::SampledRead(Stage::Fragment));
        }
        let materials = textures.recorded();
        let hero = hero.map(|(h, coeffs)| hero_draws(&mut pass, h, coeffs, &draws, textures));
        let draws: Vec<Draw> = draws.into_iter().filter(|d| !d.own_pass && hero.as_ref().is_none_or(|h| d.instance != h.instance)).collect();
        let skinned: Vec<ResourceId> = skinned.iter().map(BufferHandle::id).collect();
        let lightmap_ids: Vec<ResourceId> = lightmaps.iter().map(ImageHandle::id).collect();
        let imported = lightmap_ids.clone();
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            let uniforms = Binding::UniformBuffer { binding: 0, buffer: frame };
            if let Some(h) = &hero {
                h.record(ctx, [uniforms, Binding::Sampled { binding: 2, image: lightmap_ids[0], sampler: lightmap_sampler }], shadow_binding, &skinned);
                ctx.bind_pipeline(&pipeline);
            }
            for d in draws.iter().filter(|d| d.textured.is_none()) {
                let lightmap = Binding::Sampled { binding: 2, image: lightmap_ids[d.lightmap], sampler: lightmap_sampler };
                match shadow_binding {
                    Some(s) => ctx.push_bindings(&pipeline, &[uniforms, lightmap, s]),
                    None => ctx.push_bindings(&pipeline, &[uniforms, lightmap]),
                }
                let mut push = ctx.frame().push(d.instance);
                push.lightmap.x = (d.lightmap > 0) as u32 as f32;
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
                d.record(ctx, &skinned);
            }
            // Static glTF parts (textured layout), then skinned ones (their deformed vertices).
            for (tp, deformed) in textured.iter().flat_map(|(s, d)| [(s, false), (d, true)]) {
                ctx.bind_pipeline(tp);
                for d in draws.iter().filter(|d| if deformed { d.is_deformed_textured() } else { d.has_textured_vertices() }) {
                    let Some(t) = &d.textured else { continue };
                    let lightmap = Binding::Sampled { binding: 2, image: lightmap_ids[0], sampler: lightmap_sampler };
                    let m = materials.bindings(t.material);
                    let b = [uniforms, lightmap, m[0], m[1], m[2], m[3], m[4], m[5], shadow_binding.unwrap_or(uniforms)];
                    ctx.push_bindings(tp, &b[..if shadow_binding.is_some() { 9 } else { 8 }]);
                    let push = ctx.frame().push(d.instance);
                    ctx.push_constants(tp, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
                    d.record_textured(ctx, t, &skinned);
                }
            }
        });
        (hdr, imported)
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.pipeline);
        if let Some((s, d)) = &self.textured {
            ctx.release_pipeline(s);
            ctx.release_pipeline(d);
        }
        ctx.release_sampler(self.shadow_sampler);
        ctx.release_sampler(self.lightmap_sampler);
    }
}

/// The hero's draws through the PRT pipeline, with what each reads.
struct HeroDraws {
    instance: usize,
    pipeline: Pipeline,
    /// Per draw: the draw and its part's world-transfer buffer.
    draws: Vec<(Draw, ResourceId)>,
    coeffs: ResourceId,
    atlas: ResourceId,
    atlas_sampler: vk::Sampler,
    /// pc.lightmap: y band 1 per pixel, z the light to skip, w the bump; pc.emission.a the face.
    knobs: Vec4,
    face: f32,
    /// The hero's material (bindings 6–11: block and textures), when it has one.
    material: Option<[Binding; 6]>,
}

/// Declares the hero's reads on the forward pass and picks its draws.
fn hero_draws(pass: &mut rendergraph::PassBuilder<'_, crate::frame_state::FrameState>, h: &HeroDraw, coeffs: &BufferHandle, draws: &[Draw], materials: &crate::seam::MaterialTextures) -> HeroDraws {
    pass.read_buffer(coeffs, Access::StorageRead(Stage::Vertex));
    for (_, w) in &h.parts {
        pass.read_buffer(w, Access::StorageRead(Stage::Vertex));
    }
    // The material's textures are among the scene's, which the pass declares.
    pass.read_image(&h.atlas, Access::SampledRead(Stage::Fragment));
    let mine = draws
        .iter()
        .filter(|d| d.instance == h.instance)
        .filter_map(|d| {
            let skinned = match d.vertices {
                VertexSource::Deformed(k) => Some(k),
                VertexSource::Buffer(_) => None,
            };
            h.parts.iter().find(|(s, _)| *s == skinned).map(|(_, w)| (*d, w.id()))
        })
        .collect();
    HeroDraws { instance: h.instance, pipeline: h.pipeline, draws: mine, coeffs: coeffs.id(), atlas: h.atlas.id(), atlas_sampler: h.atlas_sampler, knobs: h.knobs, face: h.face, material: h.material.map(|m| materials.bindings(m)) }
}

impl HeroDraws {
    fn record(&self, ctx: &mut rendergraph::executor::PassContext<'_, crate::frame_state::FrameState>, base: [Binding; 2], shadow: Option<Binding>, skinned: &[ResourceId]) {
        ctx.bind_pipeline(&self.pipeline);
        for (d, world) in &self.draws {
            // The shadow map and the hero's material go last when it has them; no allocation
            // per draw.
            let mut b = [base[0]; 12];
            b[..5].copy_from_slice(&[
                base[0],
                base[1],
                Binding::StorageBuffer { binding: 4, buffer: self.coeffs },
                Binding::StorageBuffer { binding: 5, buffer: *world },
                Binding::Sampled { binding: crate::draw::HERO_ATLAS_BINDING, image: self.atlas, sampler: self.atlas_sampler },
            ]);
            let mut n = 5;
            for extra in shadow.into_iter().chain(self.material.iter().flatten().copied()) {
                b[n] = extra;
                n += 1;
            }
            ctx.push_bindings(&self.pipeline, &b[..n]);
            let mut push = ctx.frame().push(d.instance);
            push.lightmap = self.knobs;
            push.emission.w = self.face;
            ctx.push_constants(&self.pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            d.record(ctx, skinned);
        }
    }
}

/// Forward as a technique: at [`seam::Stage::SceneColour`] it draws every instance into
/// `scene_colour_msaa` (onto what an earlier pass drew there, or cleared) and resolves it into
/// `hdr`; it leaves `hdr` and `scene_depth`.
impl Technique for Forward {
    fn name(&self) -> &'static str {
        "forward"
    }

    /// It resolves the scene colour (so it comes after every technique that draws into it at
    /// `Stage::SceneColour`: registration order) into `hdr`.
    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        let read = |slot| SlotUse::new(Stage::SceneColour, slot, Use::ReadIfAny);
        vec![read(Slot::ShadowMap), read(Slot::Sh), read(Slot::Hero), SlotUse::new(Stage::SceneColour, Slot::Hdr, Use::Write)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage != seam::Stage::SceneColour {
            return;
        }
        bb.import_material_textures(g);
        let hero = bb.hero.as_ref().zip(bb.sh.as_ref().map(|s| &s.buffer));
        let (width, height) = (bb.width, bb.height);
        let inputs = ForwardInputs {
            targets: bb.targets.colour_and_depth(g, "forward"),
            shadow: bb.shadow_map.as_ref(),
            skinned: &bb.deformed,
            lightmaps: &bb.lightmaps,
            draws: bb.geometry.draws(),
            textures: &bb.material_textures,
            frame: &bb.frame_constants,
            hero,
            width,
            height,
        };
        let (hdr, _) = Forward::add_passes(self, g, inputs);
        bb.targets.mark_resolved("forward");
        bb.hdr = Some(hdr);
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        Forward::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: every scene is drawn.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    Ok(Some(Box::new(Forward::new(ctx, s.scene)?)))
}
