//! `cube_capture`: the lighting around the hero, rendered every frame into a 6N × N float16
//! atlas of cube faces (the talk: "Lighting is captured as a cube map every frame (64×64 per
//! face)"). It draws the sky (its sun painted down; `sh_project` adds the sun back as a cone),
//! the environment geometry — static, light-mapped, glTF parts with their textured materials,
//! and the skinned and morphed meshes of other instances (it reads `skinning`'s and `morph`'s
//! outputs) — and the light cards. The hero is what the capture lights, not what lights it.
//!
//! One raster pass: each face is a viewport of the atlas with its own world → clip matrix
//! ([`face_view_proj`]), whose rows are Vulkan's cube face selection (sc, tc, ma), so texel
//! (i, j) of face f looks along `sh::cube::texel_direction(f, i, j, N)`.
use crate::frame_state::FrameGraph;
use super::sh_project::{atlas_desc, ATLAS_FORMAT};
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::FrameParams;
use crate::memory::Ring;
use crate::mesh::VERTEX_STRIDE;
use crate::scene::{LightCard, Prt, Scene};
use crate::draw::{Draw, VertexSource, DEPTH_FORMAT};
use ash::vk;
use glam::{Mat4, Vec3, Vec4};
use rendergraph::executor::Binding;
use rendergraph::{Access, ImageDesc, ImageHandle, LoadOp, PassKind, ResourceId, Stage};

/// The `Capture` block (`glsl/include/capture.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct CaptureUniforms {
    face_view_proj: [Mat4; 6],
    eye: Vec4,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct SkyPush {
    scale: Vec4,
    face: u32,
    size: u32,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct CardPush {
    centre: Vec4,
    radiance: Vec4,
    face: u32,
}

/// The rows (sc, tc, ma) of face `f` as linear functions of the direction (Vulkan spec, cube
/// map face selection; `sh::cube::direction_to_face`).
fn face_rows(face: usize) -> [Vec3; 3] {
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    match face {
        0 => [-z, -y, x],
        1 => [z, -y, -x],
        2 => [x, z, y],
        3 => [x, -z, -y],
        4 => [x, -y, z],
        _ => [-x, -y, -z],
    }
}

/// World → clip of face `face` seen from `eye`: clip = (sc, tc, a·ma + b, ma) of r = p − eye,
/// with depth a + b/ma running 0 → 1 over ma ∈ [near, far].
pub fn face_view_proj(face: usize, eye: Vec3, near: f32, far: f32) -> Mat4 {
    let [sc, tc, ma] = face_rows(face);
    let (a, b) = (far / (far - near), -far * near / (far - near));
    let row = |v: Vec3, w: f32| v.extend(w - v.dot(eye));
    let rows = [row(sc, 0.0), row(tc, 0.0), row(ma * a, b), row(ma, 0.0)];
    // glam is column-major: build from rows by transposing.
    Mat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose()
}

/// The capture point at time `t`: the hero instance's origin plus the offset, in world space.
pub fn capture_point(scene: &Scene, prt: &Prt, t: f64) -> Vec3 {
    scene.instances[prt.hero_instance].model(t).transform_point3(Vec3::ZERO) + Vec3::from(prt.capture_offset)
}

pub struct CubeCapture {
    pub face: u32,
    prt: Prt,
    cards: Vec<LightCard>,
    sky_pipeline: Pipeline,
    mesh_pipeline: Pipeline,
    card_pipeline: Pipeline,
    /// glTF parts with their materials (`capture_mesh` with `TEXTURED`), when the scene has any:
    /// the static parts' pipeline and the skinned parts' (`DEFORMED`, the plain layout).
    textured_pipeline: Option<(Pipeline, Pipeline)>,
    uniforms: Ring,
    sky_sampler: vk::Sampler,
    lightmap_sampler: vk::Sampler,
}

/// What the capture pass reads.
pub struct CaptureInputs<'a> {
    /// The sky texture and its intensity, when the scene has a sky.
    pub sky: Option<(&'a ImageHandle, f32)>,
    /// The forward pass's light maps (index 0: black) and its `Frame` block (lights, ambient).
    pub lightmaps: &'a [ImageHandle],
    /// The frame constants (an imported uniform block).
    pub frame: &'a rendergraph::BufferHandle,
    /// Where the capture's own uniforms are imported and bound.
    pub binds: &'a mut Vec<(rendergraph::ResourceId, crate::seam::Bound)>,
    /// Every draw of the scene; the capture keeps those not of the hero.
    pub draws: Vec<Draw>,
    /// The deformed vertices the draws' `VertexSource::Deformed` index (`Blackboard::deformed`).
    pub deformed: &'a [rendergraph::BufferHandle],
    /// The glTF materials' textures, imported (`seam::MaterialTextures`).
    pub textures: &'a crate::seam::MaterialTextures,
    /// The in-flight slot (which copy of the capture's uniforms it reads).
    pub slot: usize,
}

fn slot(binding: u32, ty: vk::DescriptorType) -> SlotDesc {
    SlotDesc { binding, ty, stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT }
}

impl CubeCapture {
    pub fn new(ctx: &Context, scene: &Scene, prt: &Prt) -> Result<Self> {
        let (uniform, sampled) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::COMBINED_IMAGE_SAMPLER);
        let sky_slots = [slot(0, sampled)];
        let sky = GraphicsDesc {
            color_formats: &[ATLAS_FORMAT],
            depth_format: Some(DEPTH_FORMAT),
            slots: &sky_slots,
            push_constant_bytes: std::mem::size_of::<SkyPush>() as u32,
            ..GraphicsDesc::new(whiteout_spirv::get("prt/capture_sky.vert")?, whiteout_spirv::get("prt/capture_sky.frag")?)
        };
        let mesh_slots = [slot(0, uniform), slot(2, sampled), slot(3, uniform)];
        let textured = if scene.meshes.iter().any(|m| m.gltf_materials) {
            let s = textured_pipeline(ctx, false)?;
            match textured_pipeline(ctx, true) {
                Ok(d) => Some((s, d)),
                Err(e) => {
                    ctx.release_pipeline(&s);
                    return Err(e);
                }
            }
        } else {
            None
        };
        // Cull none: half the faces' matrices mirror, which flips the winding.
        let mesh = GraphicsDesc {
            color_formats: &[ATLAS_FORMAT],
            depth_format: Some(DEPTH_FORMAT),
            vertex_stride: VERTEX_STRIDE,
            attributes: &crate::mesh::VERTEX_ATTRIBUTES,
            slots: &mesh_slots,
            push_constant_bytes: std::mem::size_of::<crate::draw::ForwardPush>() as u32,
            depth_test: true,
            depth_write: true,
            cull: vk::CullModeFlags::NONE,
            ..GraphicsDesc::new(whiteout_spirv::get("prt/capture_mesh.vert")?, whiteout_spirv::get("prt/capture_mesh.frag")?)
        };
        let card_slots = [slot(3, uniform)];
        let card = GraphicsDesc {
            color_formats: &[ATLAS_FORMAT],
            depth_format: Some(DEPTH_FORMAT),
            slots: &card_slots,
            push_constant_bytes: std::mem::size_of::<CardPush>() as u32,
            depth_test: true,
            depth_write: true,
            cull: vk::CullModeFlags::NONE,
            ..GraphicsDesc::new(whiteout_spirv::get("prt/light_card.vert")?, whiteout_spirv::get("prt/light_card.frag")?)
        };
        Ok(CubeCapture {
            face: prt.face_size,
            prt: prt.clone(),
            cards: scene.light_cards.clone(),
            sky_pipeline: ctx.graphics_pipeline("prt.capture_sky", &sky)?,
            mesh_pipeline: ctx.graphics_pipeline("prt.capture_mesh", &mesh)?,
            card_pipeline: ctx.graphics_pipeline("prt.light_card", &card)?,
            textured_pipeline: textured,
            uniforms: Ring::with_data(ctx, "capture_uniforms", vk::BufferUsageFlags::UNIFORM_BUFFER, &[CaptureUniforms::default()])?,
            sky_sampler: ctx.equirect_sampler()?,
            lightmap_sampler: ctx.sampler(true)?,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        let textured = self.textured_pipeline.iter().flat_map(|(s, d)| [s, d]);
        for p in [&self.sky_pipeline, &self.mesh_pipeline, &self.card_pipeline].into_iter().chain(textured) {
            ctx.release_pipeline(p);
        }
        self.uniforms.destroy(ctx);
        ctx.release_sampler(self.sky_sampler);
        ctx.release_sampler(self.lightmap_sampler);
    }

    /// Writes this frame's face matrices. Call after the previous frame's fence was waited on.
    pub fn prepare_frame(&mut self, scene: &Scene, params: &FrameParams, slot: usize) -> Result<()> {
        let eye = capture_point(scene, &self.prt, params.time);
        let u = CaptureUniforms { face_view_proj: std::array::from_fn(|f| face_view_proj(f, eye, self.prt.near, self.prt.far)), eye: eye.extend(1.0) };
        self.uniforms.write(slot, &[u])
    }

    /// Adds the `cube_capture` pass and returns the atlas it fills.
    pub fn add_pass(&self, g: &mut FrameGraph, inputs: CaptureInputs<'_>) -> ImageHandle {
        let n = self.face;
        let mut atlas = g.create_image("cube_atlas", atlas_desc(n));
        let mut depth = g.create_image("cube_depth", ImageDesc::new_2d(DEPTH_FORMAT, 6 * n, n));
        let hero = self.prt.hero_instance;
        let size = std::mem::size_of::<CaptureUniforms>() as u64;
        let capture = crate::seam::import_uniforms(g, inputs.binds, "capture_uniforms", self.uniforms.buffer(inputs.slot), size);
        let draws: Vec<Draw> = inputs.draws.into_iter().filter(|d| d.instance != hero).collect();
        let mut pass = g.add_pass("cube_capture", PassKind::Raster);
        pass.color_attachment(&mut atlas, LoadOp::Clear([0.0, 0.0, 0.0, 1.0]));
        pass.depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
        crate::draw::Uniforms::Graph(inputs.frame).declare(&mut pass);
        crate::draw::Uniforms::Graph(&capture).declare(&mut pass);
        let (frame, capture) = (inputs.frame.id(), capture.id());
        let sky = inputs.sky.map(|(t, intensity)| {
            pass.read_image(t, Access::SampledRead(Stage::Fragment));
            (t.id(), intensity)
        });
        for l in inputs.lightmaps {
            pass.read_image(l, Access::SampledRead(Stage::Fragment));
        }
        let lightmaps: Vec<ResourceId> = inputs.lightmaps.iter().map(ImageHandle::id).collect();
        let deformed = declare_deformed(&mut pass, &draws, inputs.deformed);
        let textured = self.textured_pipeline.filter(|_| draws.iter().any(|d| d.textured.is_some()));
        if textured.is_some() {
            for t in &inputs.textures.handles {
                pass.read_image(t, Access::SampledRead(Stage::Fragment));
            }
        }
        let materials = inputs.textures.recorded();
        let (sky_p, mesh_p, card_p) = (self.sky_pipeline, self.mesh_pipeline, self.card_pipeline);
        let (sky_sampler, lm_sampler) = (self.sky_sampler, self.lightmap_sampler);
        let cards = self.cards.clone();
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        pass.record(move |ctx| {
            let f = ctx.frame().params;
            for face in 0..6u32 {
                ctx.set_viewport(face * n, 0, n, n);
                if let Some((tex, intensity)) = sky {
                    ctx.bind_pipeline(&sky_p);
                    ctx.push_bindings(&sky_p, &[Binding::Sampled { binding: 0, image: tex, sampler: sky_sampler }]);
                    ctx.push_constants(&sky_p, stages, &SkyPush { scale: Vec4::splat(intensity), face, size: n });
                    ctx.draw(3, 1);
                }
                ctx.bind_pipeline(&mesh_p);
                for d in draws.iter().filter(|d| d.textured.is_none()) {
                    let lightmap = Binding::Sampled { binding: 2, image: lightmaps[d.lightmap], sampler: lm_sampler };
                    ctx.push_bindings(&mesh_p, &[Binding::UniformBuffer { binding: 0, buffer: frame }, lightmap, Binding::UniformBuffer { binding: 3, buffer: capture }]);
                    let mut push = ctx.frame().push(d.instance);
                    push.lightmap.x = (d.lightmap > 0) as u32 as f32;
                    push.lightmap.y = face as f32;
                    ctx.push_constants(&mesh_p, stages, &push);
                    d.record(ctx, &deformed);
                }
                // Static glTF parts (textured layout), then skinned ones (their deformed vertices).
                for (tp, skinned) in textured.iter().flat_map(|(s, d)| [(s, false), (d, true)]) {
                    ctx.bind_pipeline(tp);
                    for d in draws.iter().filter(|d| if skinned { d.is_deformed_textured() } else { d.has_textured_vertices() }) {
                        let Some(t) = &d.textured else { continue };
                        let m = materials.bindings(t.material);
                        let lightmap = Binding::Sampled { binding: 2, image: lightmaps[0], sampler: lm_sampler };
                        ctx.push_bindings(tp, &[Binding::UniformBuffer { binding: 0, buffer: frame }, lightmap, Binding::UniformBuffer { binding: 3, buffer: capture }, m[0], m[1], m[2], m[3], m[4], m[5]]);
                        let mut push = ctx.frame().push(d.instance);
                        push.lightmap = Vec4::new(0.0, face as f32, 0.0, 0.0);
                        ctx.push_constants(tp, stages, &push);
                        d.record_textured(ctx, t, &deformed);
                    }
                }
                record_cards(ctx, &card_p, capture, &cards, f.time, face);
            }
        });
        atlas
    }
}

/// Declares the deformed buffers the capture's draws read as vertex input; returns every
/// deformed buffer's id (by `VertexSource::Deformed` index).
fn declare_deformed(pass: &mut rendergraph::PassBuilder<'_, crate::frame_state::FrameState>, draws: &[Draw], deformed: &[rendergraph::BufferHandle]) -> Vec<ResourceId> {
    for (k, b) in deformed.iter().enumerate() {
        if draws.iter().any(|d| matches!(d.vertices, VertexSource::Deformed(j) if j == k)) {
            pass.read_buffer(b, Access::VertexBuffer);
        }
    }
    deformed.iter().map(rendergraph::BufferHandle::id).collect()
}

/// `capture_mesh` with `TEXTURED`: the glTF parts' vertex layout and the material's block and
/// textures (bindings 6–11) besides the mesh pipeline's; `deformed`: the skinned parts' plain
/// layout (`DEFORMED`).
fn textured_pipeline(ctx: &Context, deformed: bool) -> Result<Pipeline> {
    let (uniform, sampled) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::COMBINED_IMAGE_SAMPLER);
    let mut slots = vec![slot(0, uniform), slot(2, sampled), slot(3, uniform)];
    slots.extend(crate::seam::material_textures::slots(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT));
    let defines: &[(&str, &str)] = if deformed { &[("TEXTURED", "1"), ("DEFORMED", "1")] } else { &[("TEXTURED", "1")] };
    let (vert, frag) = (ctx.compile_shader("prt/capture_mesh.vert", defines)?, ctx.compile_shader("prt/capture_mesh.frag", defines)?);
    // Every attribute but the tangent (location 3): the capture maps no normals.
    let a = crate::geometry::textured::TEXTURED_ATTRIBUTES;
    let textured_attributes = [a[0], a[1], a[2], a[4]];
    let (stride, attributes): (u32, &[crate::context::Attribute]) = if deformed { (VERTEX_STRIDE, &crate::mesh::VERTEX_ATTRIBUTES) } else { (crate::geometry::textured::TEXTURED_STRIDE, &textured_attributes) };
    let desc = GraphicsDesc {
        color_formats: &[ATLAS_FORMAT],
        depth_format: Some(DEPTH_FORMAT),
        vertex_stride: stride,
        attributes,
        slots: &slots,
        push_constant_bytes: std::mem::size_of::<crate::draw::ForwardPush>() as u32,
        depth_test: true,
        depth_write: true,
        cull: vk::CullModeFlags::NONE,
        ..GraphicsDesc::new(&vert, &frag)
    };
    ctx.graphics_pipeline(if deformed { "prt.capture_textured_deformed" } else { "prt.capture_textured" }, &desc)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sh::cube::texel_direction;

    #[test]
    fn face_matrices_map_texel_centres_to_their_directions() {
        // A point along texel (i, j)'s direction lands at that texel's centre in the face's
        // viewport, with depth in [0, 1].
        let (n, eye) = (8usize, Vec3::new(0.3, -1.0, 2.0));
        for face in 0..6 {
            let m = face_view_proj(face, eye, 0.1, 50.0);
            for (i, j) in [(0, 0), (3, 5), (7, 7), (6, 1)] {
                let d = texel_direction(face, i, j, n);
                let p = eye + 4.0 * Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32);
                let c = m * p.extend(1.0);
                let (x, y, z) = (c.x / c.w, c.y / c.w, c.z / c.w);
                let px = (x + 1.0) * 0.5 * n as f32;
                let py = (y + 1.0) * 0.5 * n as f32;
                assert!((px - (i as f32 + 0.5)).abs() < 1e-3 && (py - (j as f32 + 0.5)).abs() < 1e-3, "face {face} ({i},{j}): ({px},{py})");
                assert!(c.w > 0.0 && (0.0..=1.0).contains(&z), "depth {z}");
            }
        }
    }
}

/// The light cards into one face of the capture (nothing when there are none).
fn record_cards(ctx: &mut rendergraph::executor::PassContext<'_, crate::frame_state::FrameState>, card_p: &Pipeline, capture: ResourceId, cards: &[LightCard], time: f64, face: u32) {
    if cards.is_empty() {
        return;
    }
    let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    ctx.bind_pipeline(card_p);
    ctx.push_bindings(card_p, &[Binding::UniformBuffer { binding: 3, buffer: capture }]);
    for c in cards {
        let centre = Vec3::from(c.centre(time)).extend(0.5 * c.size);
        ctx.push_constants(card_p, stages, &CardPush { centre, radiance: Vec3::from(c.radiance).extend(0.0), face });
        ctx.draw(6, 1);
    }
}
