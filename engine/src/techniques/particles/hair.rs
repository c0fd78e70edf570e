//! Hair cards (`[hair]`): procedural cards rooted on the character's scalp, rebuilt every frame
//! from the skinned vertices (`hair_cards`, so they move with the head), self-shadowed through
//! `min_max_depth` like the particles — in the particles' own pass when the scene has them —
//! and drawn after `forward` (`hair`). The roots are chosen on the CPU, deterministically from
//! the seed ([`choose_roots`], which tests compare).
use crate::frame_state::FrameGraph;
use super::gpu::{particle_frame, ParticleFrame};
use super::min_max::{min_max_blend, MinMaxDepth, MIN_MAX_FORMAT};
use crate::frame_state::FrameState;
use crate::seam::{self, Blackboard, Cards, Shared, Technique};
use super::sim::{hash_unit, pcg_hash};
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::memory::{Buffer, Ring};
use crate::scene::{Particles, Scene, ShadowLookup};
pub use super::hair_block::{Hair, SCENE_BLOCK};
use crate::geometry::SceneGeometry;
use crate::view::CameraState;
use crate::geometry::SkinVertex;
use ash::vk;
use glam::Vec4;
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, ImageHandle, LoadOp, PassKind, Stage};

/// Bytes of one card vertex (`HairVertex`: two vec4), six per card.
pub const VERTEX_BYTES: u64 = 32;

#[repr(C)]
#[derive(Clone, Copy)]
struct CardsPush {
    model_rows: [Vec4; 3],
    width: f32,
    droop: f32,
    count: u32,
}

/// One card's root: the skinned vertex it grows from, its turn about the normal, its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    pub vertex: u32,
    pub angle: f32,
    pub length: f32,
}

/// Vertices moved by their blended joint matrices (linear-blend skinning, as `skin.comp`).
pub fn pose(vertices: &[SkinVertex], joints: &[glam::Mat4]) -> Vec<SkinVertex> {
    vertices
        .iter()
        .map(|v| {
            let m = (0..4).fold(glam::Mat4::ZERO, |acc, k| acc + joints.get(v.joints[k] as usize).copied().unwrap_or(glam::Mat4::IDENTITY) * v.weights[k]);
            let p = m.transform_point3(glam::Vec3::from_slice(&v.position[..3]));
            let n = glam::Mat3::from_mat4(m).inverse().transpose() * glam::Vec3::from_slice(&v.normal[..3]);
            let n = n.normalize_or(glam::Vec3::Y);
            SkinVertex { position: [p.x, p.y, p.z, 1.0], normal: [n.x, n.y, n.z, 0.0], ..*v }
        })
        .collect()
}

/// The scalp — vertices in the top `scalp` fraction of the mesh's height whose normal points
/// up (y > 0.2) — and `cards` roots drawn from it by the seeded hash, with angles and lengths
/// (0.7…1.0 of `length`). Deterministic: the same mesh and settings give the same roots.
pub fn choose_roots(vertices: &[SkinVertex], hair: &Hair) -> Vec<Root> {
    let (lo, hi) = vertices.iter().fold((f32::MAX, f32::MIN), |(l, h), v| (l.min(v.position[1]), h.max(v.position[1])));
    let cut = hi - hair.scalp * (hi - lo);
    let scalp: Vec<u32> = (0..vertices.len() as u32).filter(|&i| vertices[i as usize].position[1] >= cut && vertices[i as usize].normal[1] > 0.2).collect();
    if scalp.is_empty() {
        return Vec::new();
    }
    let mut h = pcg_hash(hair.seed as u32 ^ pcg_hash((hair.seed >> 32) as u32));
    let mut next = || {
        h = pcg_hash(h);
        hash_unit(h)
    };
    (0..hair.cards)
        .map(|_| {
            let vertex = scalp[((next() * scalp.len() as f64) as usize).min(scalp.len() - 1)];
            let angle = (next() * std::f64::consts::TAU) as f32;
            let length = hair.length * (0.7 + 0.3 * next() as f32);
            Root { vertex, angle, length }
        })
        .collect()
}

pub struct HairCards {
    pub hair: Hair,
    /// The skinned mesh (index into `Forward::skinned`) the hair grows on.
    pub part: usize,
    pub roots: Vec<Root>,
    root_buffer: Buffer,
    cards: Pipeline,
    pub min_max_pipeline: Pipeline,
    draw: Pipeline,
    /// The frame block (light and camera) when the scene has no particles to share theirs.
    pub frame: Ring,
    /// Its own min/max target when the scene has no particles.
    pub min_max: Option<MinMaxDepth>,
    /// The scene's ambient as one SH coefficient, for scenes without PRT.
    pub ambient: Buffer,
    shadow_sampler: vk::Sampler,
    sampler: vk::Sampler,
    nearest: vk::Sampler,
}

/// The settings of a hair-only scene's min/max target, and what `particle_frame` needs.
fn hair_only_particles() -> Particles {
    Particles { seed: 0, wind: [0.0; 3], ground: 0.0, min_max_size: 512, blur_radius: 1, soft_scale: 0.0, shadow_lookup: ShadowLookup::Pixel, emitters: Vec::new() }
}

impl HairCards {
    pub fn new(ctx: &Context, scene: &Scene, hair: &Hair, geometry: &SceneGeometry, hdr_format: vk::Format, own_min_max: bool) -> Result<Self> {
        // The scalp is found on the mesh as the skinning pass poses it at t = 0 (a glTF mesh's
        // own bind space need not have +y up), on the skinned part that reaches highest (the
        // head, when the character is split into parts).
        let parts = geometry.skinned_of_mesh(hair.mesh);
        let posed: Vec<(usize, Vec<SkinVertex>)> = parts.iter().map(|&k| (k, pose(&geometry.skinned[k].vertices, &geometry.joint_matrices(k, 0.0)))).collect();
        let top = |v: &[SkinVertex]| v.iter().map(|x| x.position[1]).fold(f32::MIN, f32::max);
        let (part, posed) = posed
            .into_iter()
            .max_by(|a, b| top(&a.1).total_cmp(&top(&b.1)))
            .ok_or_else(|| EngineError::Io { path: scene.path.clone(), reason: format!("[hair] character {:?} has no skinned mesh", scene.meshes[hair.mesh].name) })?;
        let roots = choose_roots(&posed, hair);
        if roots.is_empty() {
            return Err(EngineError::Io { path: scene.path.clone(), reason: "[hair]: no scalp vertices (none face up in the top of the mesh); raise scalp".into() });
        }
        let packed: Vec<[u32; 4]> = roots.iter().map(|r| [r.vertex, r.angle.to_bits(), r.length.to_bits(), 0]).collect();
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let (c, v, f) = (vk::ShaderStageFlags::COMPUTE, vk::ShaderStageFlags::VERTEX, vk::ShaderStageFlags::FRAGMENT);
        let s = |binding, ty, stages| SlotDesc { binding, ty, stages };
        let cards = ctx.compute_pipeline("hair.cards", whiteout_spirv::get("hair/cards.comp")?, &[s(0, storage, c), s(1, storage, c), s(2, storage, c)], std::mem::size_of::<CardsPush>() as u32)?;
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let mm_slots = [s(0, uniform, v), s(1, storage, v)];
        let mm = GraphicsDesc {
            color_formats: &[MIN_MAX_FORMAT],
            slots: &mm_slots,
            push_constant_bytes: 4,
            blend: Some(min_max_blend()),
            ..GraphicsDesc::new(whiteout_spirv::get("hair/min_max.vert")?, whiteout_spirv::get("hair/min_max.frag")?)
        };
        let min_max_pipeline = ctx.graphics_pipeline("hair.min_max_depth", &mm)?;
        let draw_slots = [s(0, uniform, v | f), s(1, storage, v), s(4, storage, f), s(5, sampled, f), s(6, sampled, f), s(7, sampled, f)];
        let dd = GraphicsDesc {
            color_formats: &[hdr_format],
            slots: &draw_slots,
            push_constant_bytes: 16,
            ..GraphicsDesc::new(whiteout_spirv::get("hair/draw.vert")?, whiteout_spirv::get("hair/draw.frag")?)
        };
        let draw = ctx.graphics_pipeline("hair.draw", &dd)?;
        let defaults = hair_only_particles();
        Ok(HairCards {
            hair: hair.clone(),
            part,
            root_buffer: Buffer::with_data(ctx, "hair.roots", vk::BufferUsageFlags::STORAGE_BUFFER, &packed)?,
            roots,
            cards,
            min_max_pipeline,
            draw,
            frame: Ring::with_data(ctx, "hair_frame", vk::BufferUsageFlags::UNIFORM_BUFFER, &[ParticleFrame::default()])?,
            ambient: super::gpu::ambient_sh(ctx, scene, "hair.ambient_sh")?,
            min_max: if own_min_max { Some(MinMaxDepth::new(ctx, defaults.min_max_size, defaults.blur_radius)?) } else { None },
            shadow_sampler: ctx.shadow_sampler()?,
            sampler: ctx.sampler(true)?,
            nearest: ctx.sampler(false)?,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for p in [&self.cards, &self.min_max_pipeline, &self.draw] {
            ctx.release_pipeline(p);
        }
        self.root_buffer.destroy(ctx);
        self.frame.destroy(ctx);
        self.ambient.destroy(ctx);
        if let Some(m) = self.min_max {
            m.destroy(ctx);
        }
        for s in [self.shadow_sampler, self.sampler, self.nearest] {
            ctx.release_sampler(s);
        }
    }

    pub fn vertex_count(&self) -> u32 {
        self.roots.len() as u32 * 6
    }

    /// Writes this frame's block: the shadow light's and the camera's view, with the scene's
    /// particle settings when it has particles (their min/max target is the one the cards are
    /// drawn into, so both blocks must agree), else the hair-only defaults.
    pub fn prepare_frame(&mut self, scene: &Scene, camera: &CameraState, t: f64, slot: usize) -> Result<()> {
        let Some(shadow) = &scene.shadow else { return Ok(()) };
        let defaults;
        let settings = match &scene.particles {
            Some(p) => p,
            None => {
                defaults = hair_only_particles();
                &defaults
            }
        };
        self.frame.write(slot, &[particle_frame(shadow, camera, settings, super::passes::sh_count(scene), t)])
    }

    /// Adds `hair_cards` over the skinning pass's output for the character.
    pub fn add_cards_pass(&self, g: &mut FrameGraph, skinned: &[BufferHandle]) -> BufferHandle {
        let mut out = g.create_buffer("hair_vertices", BufferDesc { size: self.vertex_count() as u64 * VERTEX_BYTES, usage: vk::BufferUsageFlags::empty() });
        let src = &skinned[self.part];
        let (pipeline, src_id, roots, dst, count, instance) = (self.cards, src.id(), self.root_buffer.buffer, out.id(), self.roots.len() as u32, self.hair.instance);
        let width = self.hair.width;
        let mut pass = g.add_pass("hair_cards", PassKind::Compute);
        pass.read_buffer(src, Access::StorageRead(Stage::Compute));
        pass.write_buffer(&mut out, Access::StorageWrite(Stage::Compute));
        pass.record(move |ctx| {
            let model = ctx.frame().push(instance).model_rows;
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &[Binding::StorageBuffer { binding: 0, buffer: src_id }, Binding::ExternalStorage { binding: 1, buffer: roots }, Binding::StorageBuffer { binding: 2, buffer: dst }]);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &CardsPush { model_rows: model, width, droop: 0.6, count });
            ctx.dispatch(count.div_ceil(64), 1, 1);
        });
        out
    }

    /// The cards as `min_max_depth` draws them, seen through the hair's frame block.
    pub fn cards(&self, vertices: BufferHandle, frame: BufferHandle) -> Cards {
        Cards { vertices, vertex_count: self.vertex_count(), frame, pipeline: self.min_max_pipeline, optical_depth: self.hair.density * self.hair.card_thickness }
    }

    /// Adds `hair` onto `hdr` (after `forward`).
    #[allow(clippy::too_many_arguments)]
    pub fn add_draw_pass(&self, g: &mut FrameGraph, frame: &BufferHandle, vertices: &BufferHandle, min_max: &ImageHandle, shadow_map: &ImageHandle, scene_depth: &ImageHandle, sh: Binding, sh_graph: Option<&BufferHandle>, shadow_view: bool, hdr: &mut ImageHandle) {
        let mut pass = g.add_pass("hair", PassKind::Raster);
        pass.color_attachment(hdr, LoadOp::Load);
        pass.read_buffer(vertices, Access::StorageRead(Stage::Vertex));
        pass.read_image(min_max, Access::SampledRead(Stage::Fragment));
        pass.read_image(shadow_map, Access::SampledRead(Stage::Fragment));
        pass.read_image(scene_depth, Access::SampledRead(Stage::Fragment));
        crate::draw::Uniforms::Graph(frame).declare(&mut pass);
        if let Some(b) = sh_graph {
            pass.read_buffer(b, Access::StorageRead(Stage::Fragment));
        }
        let bindings = [
            Binding::UniformBuffer { binding: 0, buffer: frame.id() },
            Binding::StorageBuffer { binding: 1, buffer: vertices.id() },
            sh,
            Binding::Sampled { binding: 5, image: shadow_map.id(), sampler: self.shadow_sampler },
            Binding::Sampled { binding: 6, image: min_max.id(), sampler: self.sampler },
            Binding::Sampled { binding: 7, image: scene_depth.id(), sampler: self.nearest },
        ];
        let (pipeline, n) = (self.draw, self.vertex_count());
        let push = glam::Vec3::from(self.hair.albedo).extend(shadow_view as u32 as f32);
        pass.record(move |ctx| {
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &bindings);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.draw(n, 1);
        });
    }
}

/// Hair as a technique: at [`seam::Stage::LightViews`] the cards (left in `cards` for the
/// particles' min/max pass, or drawn into its own min/max target when the scene has no
/// particles); at [`seam::Stage::AfterScene`] the cards onto `hdr`.
impl Technique for HairCards {
    fn name(&self) -> &'static str {
        "hair"
    }

    /// With particles in the scene, the cards go into their min/max target; without, hair
    /// makes its own.
    fn slots(&self) -> Vec<seam::SlotUse> {
        use seam::{Slot, SlotUse, Stage, Use};
        let mut uses = vec![
            SlotUse::new(Stage::LightViews, Slot::Cards, Use::Write),
            SlotUse::new(Stage::AfterScene, Slot::Cards, Use::Read),
            SlotUse::new(Stage::AfterScene, Slot::MinMax, Use::Read),
            SlotUse::new(Stage::AfterScene, Slot::ShadowMap, Use::Read),
            SlotUse::new(Stage::AfterScene, Slot::Sh, Use::ReadIfAny),
            SlotUse::new(Stage::AfterScene, Slot::Hdr, Use::Modify),
        ];
        if self.min_max.is_some() {
            uses.push(SlotUse::new(Stage::LightViews, Slot::MinMax, Use::Write));
        }
        uses
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        match stage {
            seam::Stage::LightViews => {
                let vertices = self.add_cards_pass(g, &bb.deformed);
                let size = std::mem::size_of::<ParticleFrame>() as u64;
                let frame = seam::import_uniforms(g, &mut bb.binds, "hair_frame", self.frame.buffer(bb.slot), size);
                let cards = bb.cards.insert(self.cards(vertices, frame));
                if let Some(own) = &self.min_max {
                    bb.min_max = Some(own.add_passes_with(g, None, Some(cards)));
                }
            }
            seam::Stage::AfterScene => {
                let (Some(cards), Some(min_max), Some(shadow_map), Some(depth), Some(hdr)) = (&bb.cards, &bb.min_max, &bb.shadow_map, &bb.scene_depth, bb.hdr.as_mut()) else {
                    unreachable!("declared: Read(Cards, MinMax, ShadowMap), Modify(Hdr); forward draws the depth")
                };
                let coeffs = bb.sh.as_ref().map(|s| &s.buffer);
                let sh = match coeffs {
                    Some(c) => Binding::StorageBuffer { binding: 4, buffer: c.id() },
                    None => Binding::ExternalStorage { binding: 4, buffer: self.ambient.buffer },
                };
                self.add_draw_pass(g, &cards.frame, &cards.vertices, min_max, shadow_map, depth, sh, coeffs, bb.views.on(super::SHADOW_TERM_VIEW.name), hdr);
            }
            _ => {}
        }
    }

    fn prepare_frame(&mut self, scene: &Scene, state: &FrameState) -> Result<()> {
        HairCards::prepare_frame(self, scene, &state.camera, state.params.time, state.slot)
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        HairCards::destroy(*self, ctx)
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has `[hair]`; with its own min/max
/// target when the scene has no particles to share theirs.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(h) = s.scene.block::<Hair>() else { return Ok(None) };
    Ok(Some(Box::new(HairCards::new(ctx, s.scene, h, s.geometry, s.hdr_format, s.scene.particles.is_none())?)))
}

/// The f64 twin of one `hair_cards` invocation: the card's six vertices (position, v) from its
/// root's skinned position and normal, the instance's model rows, the width and the droop.
pub fn card_vertices_f64(root: &Root, position: [f64; 3], normal: [f64; 3], model_rows: [[f64; 4]; 3], width: f64, droop: f64) -> [([f64; 3], f64); 6] {
    use glam::DVec3;
    let rows = model_rows.map(glam::DVec4::from_array);
    let p = DVec3::new(rows[0].dot(DVec3::from(position).extend(1.0)), rows[1].dot(DVec3::from(position).extend(1.0)), rows[2].dot(DVec3::from(position).extend(1.0)));
    let linear = glam::DMat3::from_cols(rows[0].truncate(), rows[1].truncate(), rows[2].truncate()).transpose();
    let n = linear * DVec3::from(normal);
    let n = if n.length_squared() > 0.0 { n.normalize() } else { DVec3::Y };
    let d = (n.lerp(DVec3::NEG_Y, droop) + 1e-4 * n).normalize();
    let side = if d.dot(n).abs() < 0.999 { d.cross(n).normalize() } else { d.cross(DVec3::X).normalize() };
    let (s, c) = (root.angle as f64).sin_cos();
    let w = c * side + s * d.cross(side);
    let tip = p + d * root.length as f64;
    let (a, b) = (p - 0.5 * width * w, p + 0.5 * width * w);
    let (e, f) = (tip - 0.15 * width * w, tip + 0.15 * width * w);
    [(a, 0.0), (b, 0.0), (f, 1.0), (a, 0.0), (f, 1.0), (e, 1.0)].map(|(v, t)| (v.to_array(), t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hair(cards: u32, seed: u64) -> Hair {
        Hair { mesh: 0, instance: 0, seed, cards, length: 0.1, width: 0.02, scalp: 0.2, albedo: [0.3; 3], density: 50.0, card_thickness: 0.004 }
    }

    /// A column of vertices from y = 0 to 1, normals up on the top fifth, sideways below.
    fn column() -> Vec<SkinVertex> {
        (0..200)
            .map(|i| {
                let y = i as f32 / 199.0;
                let n = if y > 0.85 { [0.0, 1.0, 0.0, 0.0] } else { [1.0, 0.0, 0.0, 0.0] };
                SkinVertex { position: [0.0, y, 0.0, 1.0], normal: n, joints: [0; 4], weights: [1.0, 0.0, 0.0, 0.0], uv: [0.0; 4] }
            })
            .collect()
    }

    #[test]
    fn hair_roots_are_on_the_scalp_and_deterministic() {
        let v = column();
        let roots = choose_roots(&v, &hair(300, 9));
        assert_eq!(roots.len(), 300);
        for r in &roots {
            let p = v[r.vertex as usize];
            assert!(p.position[1] >= 0.8 - 1e-6 && p.normal[1] > 0.2, "root off the scalp: {p:?}");
            assert!((0.07..=0.1).contains(&r.length) && (0.0..std::f32::consts::TAU).contains(&r.angle));
        }
        assert_eq!(roots, choose_roots(&v, &hair(300, 9)), "same seed, same roots");
        assert_ne!(roots, choose_roots(&v, &hair(300, 10)), "another seed, other roots");
    }
}
