//! Ice (the seed): Ruby's reflection in the ice is ray-traced against her bounding box — N rays
//! (default 12) in a cone around the reflection vector, her colour lerped in by the fraction
//! that hit (`reflection`, over the robust slab test in `slab`); refraction offsets the lookup
//! of a copy of the scene colour by the refracted direction; a multi-layer material shades the
//! rock under the ice at the refracted (u′, v′).
//!
//! The `[ice]` block's sheet is drawn by `ice` (after `forward`, into the resolved scene colour)
//! from `scene_copy`, the scene colour copied before it (a transient only ice scenes have).
//! The ray math is also checked on its own through `glsl/debug/ice_*.comp`.
pub mod block;
pub mod reflection;
pub mod refraction;
pub mod slab;

use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::Result;
use crate::frame_state::FrameGraph;
use crate::memory::Buffer;
use crate::mesh::{MeshData, Vertex, VERTEX_ATTRIBUTES, VERTEX_STRIDE};
use crate::scene::Scene;
pub use block::{Ice, IciclesDef, SCENE_BLOCK};
use crate::seam::{self, Blackboard, Shared, Technique};
use ash::vk;
use glam::{Mat4, Vec3, Vec4};
use rendergraph::executor::Binding;
use rendergraph::{Access, LoadOp, PassKind, Stage};

/// The ice sheet as a closed box: its top at `position.y`, `thickness` deep, counter-clockwise
/// seen from outside, normals out.
pub fn sheet_mesh(ice: &Ice) -> MeshData {
    let [x, y, z] = ice.position;
    let (hx, hz) = (0.5 * ice.size[0], 0.5 * ice.size[1]);
    let (lo, hi) = (Vec3::new(x - hx, y - ice.thickness, z - hz), Vec3::new(x + hx, y, z + hz));
    let mut m = MeshData::default();
    // (normal, two in-face axes whose cross product is the normal)
    for (n, u, v) in [(Vec3::Y, Vec3::Z, Vec3::X), (-Vec3::Y, Vec3::X, Vec3::Z), (Vec3::X, Vec3::Y, Vec3::Z), (-Vec3::X, Vec3::Z, Vec3::Y), (Vec3::Z, Vec3::X, Vec3::Y), (-Vec3::Z, Vec3::Y, Vec3::X)] {
        let centre = (lo + hi) * 0.5 + n * (hi - lo) * 0.5;
        let (eu, ev) = (u * (hi - lo) * 0.5, v * (hi - lo) * 0.5);
        let base = m.vertices.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.vertices.push(Vertex { position: (centre + eu * a + ev * b).to_array(), normal: n.to_array(), uv1: [(a + 1.0) * 0.5, (b + 1.0) * 0.5] });
        }
        m.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }
    m
}

/// Sides of an icicle's cone.
const ICICLE_SIDES: u32 = 8;

/// The icicles of `ice` appended to `m`: cones hanging from points evenly spaced along the
/// line, root up, tip down, their lengths 55–100 % of `length` by a fixed pattern along the line
/// (so the same block gives the same icicles), normals out of the cone's side.
pub fn add_icicles(m: &mut MeshData, ice: &Ice) {
    let Some(i) = ice.icicles else { return };
    let (from, to) = (Vec3::from(i.from), Vec3::from(i.to));
    for k in 0..i.count {
        let t = if i.count == 1 { 0.5 } else { k as f32 / (i.count - 1) as f32 };
        let root = from.lerp(to, t);
        let length = i.length * (0.55 + 0.45 * (0.5 + 0.5 * (k as f32 * 2.39996).sin()));
        let tip = root - Vec3::Y * length;
        // The cone narrows downwards, so its side faces out and down by the half-angle.
        let slope = i.radius / length;
        for s in 0..ICICLE_SIDES {
            let a0 = s as f32 / ICICLE_SIDES as f32 * std::f32::consts::TAU;
            let a1 = (s + 1) as f32 / ICICLE_SIDES as f32 * std::f32::consts::TAU;
            let ring = |a: f32| root + Vec3::new(a.cos(), 0.0, a.sin()) * i.radius;
            let normal = |a: f32| Vec3::new(a.cos(), -slope, a.sin()).normalize();
            let base = m.vertices.len() as u32;
            let am = 0.5 * (a0 + a1);
            for (p, n, uv) in [(ring(a0), normal(a0), [0.0, 0.0]), (ring(a1), normal(a1), [1.0, 0.0]), (tip, normal(am), [0.5, 1.0])] {
                m.vertices.push(Vertex { position: p.to_array(), normal: n.to_array(), uv1: uv });
            }
            // Counter-clockwise seen from outside.
            m.indices.extend([base, base + 1, base + 2]);
        }
    }
}

/// The `ice` pass's push block (`glsl/ice/ice.frag`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct IcePush {
    centre: Vec4,
    axis_x: Vec4,
    axis_y: Vec4,
    axis_z: Vec4,
    half_extent: Vec4,
    hero: Vec4,
    tint: Vec4,
}

pub struct IcePass {
    pipeline: Pipeline,
    vertices: Buffer,
    indices: Buffer,
    count: u32,
    linear: vk::Sampler,
    nearest: vk::Sampler,
    ice: Ice,
    /// The reflected hero's instance, when there is one, and her box in mesh space (centre,
    /// half extents).
    hero: Option<usize>,
    hero_box: (Vec3, Vec3),
    hero_color: Vec3,
}

/// The hero's box in mesh space: the block's, else her skinned bind pose's bounds, else a
/// standing figure's (1.8 m tall, feet at the origin).
fn hero_box(ice: &Ice, geometry: &crate::geometry::SceneGeometry) -> (Vec3, Vec3) {
    if let Some((c, h)) = ice.hero_box {
        return (Vec3::from(c), Vec3::from(h));
    }
    let skinned = ice.hero.map_or(&[][..], |m| geometry.skinned_of_mesh(m));
    let points = skinned.iter().flat_map(|&k| geometry.skinned[k].vertices.iter().map(|v| Vec3::new(v.position[0], v.position[1], v.position[2])));
    let (lo, hi) = points.fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(p), hi.max(p)));
    if lo.x <= hi.x {
        ((lo + hi) * 0.5, ((hi - lo) * 0.5).max(Vec3::splat(1e-3)))
    } else {
        (Vec3::new(0.0, 0.9, 0.0), Vec3::new(0.28, 0.9, 0.18))
    }
}

impl IcePass {
    pub fn new(ctx: &Context, scene: &Scene, geometry: &crate::geometry::SceneGeometry, ice: &Ice) -> Result<Self> {
        let mut mesh = sheet_mesh(ice);
        add_icicles(&mut mesh, ice);
        let vertices = Buffer::with_data(ctx, "ice_vertices", vk::BufferUsageFlags::VERTEX_BUFFER, &mesh.vertices)?;
        let indices = Buffer::with_data(ctx, "ice_indices", vk::BufferUsageFlags::INDEX_BUFFER, &mesh.indices)?;
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 1, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 2, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
        ];
        let formats = [crate::color::format(scene.scene_colour)];
        let desc = GraphicsDesc {
            color_formats: &formats,
            vertex_stride: VERTEX_STRIDE,
            attributes: &VERTEX_ATTRIBUTES,
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<IcePush>() as u32,
            cull: vk::CullModeFlags::BACK,
            ..GraphicsDesc::new(whiteout_spirv::get("ice/ice.vert")?, whiteout_spirv::get("ice/ice.frag")?)
        };
        let pipeline = ctx.graphics_pipeline("ice", &desc)?;
        let hero = ice.hero.and_then(|m| scene.instances.iter().position(|i| i.mesh == m));
        // The flat colour the hero's rays see: her albedo under the scene's ambient (doubled: the
        // sky's hemisphere plus its sun), unless the block names one.
        let albedo = ice.hero.map_or(Vec3::ZERO, |m| Vec3::from(scene.meshes[m].albedo));
        let hero_color = ice.hero_color.map_or(albedo * Vec3::from(scene.ambient) * 2.0, Vec3::from);
        let hero_box = hero_box(ice, geometry);
        Ok(IcePass { pipeline, vertices, indices, count: mesh.indices.len() as u32, linear: ctx.sampler(true)?, nearest: ctx.sampler(false)?, ice: ice.clone(), hero, hero_box, hero_color })
    }

    /// The hero's oriented box in world space at this frame (her model matrix applied to the
    /// block's box), packed with the ray knobs.
    fn push(ice: &Ice, model: Option<Mat4>, (box_centre, box_half): (Vec3, Vec3), hero_color: Vec3) -> IcePush {
        let cos_half = ice.cone_deg.to_radians().cos();
        let m = model.unwrap_or(Mat4::ZERO);
        let centre = m.transform_point3(box_centre);
        let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
        let half = box_half * Vec3::new(cols[0].length(), cols[1].length(), cols[2].length());
        let axis = |c: Vec3| c.normalize_or_zero();
        // No hero: no rays, so the hit fraction is 0 (the shader divides by max(n, 1)).
        let rays = if model.is_some() { ice.rays as f32 } else { 0.0 };
        IcePush {
            centre: centre.extend(rays),
            axis_x: axis(cols[0]).extend(cos_half),
            axis_y: axis(cols[1]).extend(ice.depth),
            axis_z: axis(cols[2]).extend(ice.absorption),
            half_extent: half.extend(0.0),
            hero: hero_color.extend(0.0),
            tint: Vec3::from(ice.tint).extend(0.0),
        }
    }

    /// `scene_copy` (the resolved scene colour before the ice) and `ice` on top of it.
    fn add_passes_to(&self, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        let hdr = bb.hdr.as_mut().expect("declared: Modify(Hdr)");
        let depth = bb.scene_depth.as_ref().expect("forward draws the scene depth");
        let desc = g.image_desc(hdr.id()).cloned().expect("the scene colour is a graph image");
        let mut copy = g.create_image("scene_copy", desc);
        let (src, dst) = (hdr.id(), copy.id());
        let mut pass = g.add_pass("scene_copy", PassKind::Transfer);
        pass.read_image(hdr, Access::TransferSrc);
        pass.write_image(&mut copy, Access::TransferDst);
        pass.record(move |ctx| ctx.copy_image(src, dst));
        let mut pass = g.add_pass("ice", PassKind::Raster);
        pass.color_attachment(hdr, LoadOp::Load);
        pass.read_image(&copy, Access::SampledRead(Stage::Fragment));
        pass.read_image(depth, Access::SampledRead(Stage::Fragment));
        crate::draw::Uniforms::Graph(&bb.frame_constants).declare(&mut pass);
        let bindings = [
            Binding::UniformBuffer { binding: 0, buffer: bb.frame_constants.id() },
            Binding::Sampled { binding: 1, image: copy.id(), sampler: self.linear },
            Binding::Sampled { binding: 2, image: depth.id(), sampler: self.nearest },
        ];
        let (pipeline, vertices, indices, count, ice, hero, hero_box, hero_color) = (self.pipeline, self.vertices.buffer, self.indices.buffer, self.count, self.ice.clone(), self.hero, self.hero_box, self.hero_color);
        pass.record(move |ctx| {
            let push = Self::push(&ice, hero.map(|h| ctx.frame().model(h)), hero_box, hero_color);
            ctx.bind_pipeline(&pipeline);
            ctx.push_bindings(&pipeline, &bindings);
            ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            ctx.bind_vertex_buffer(vertices);
            ctx.bind_index_buffer(indices, vk::IndexType::UINT32);
            ctx.draw_indexed(count, 1);
        });
    }
}

/// The ice as a technique: at [`seam::Stage::AfterScene`], first (before hair and particles).
impl Technique for IcePass {
    fn name(&self) -> &'static str {
        "ice"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::AfterScene, seam::Slot::Hdr, seam::Use::Modify)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::AfterScene {
            self.add_passes_to(g, bb);
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        let t = *self;
        ctx.release_pipeline(&t.pipeline);
        ctx.release_sampler(t.linear);
        ctx.release_sampler(t.nearest);
        t.vertices.destroy(ctx);
        t.indices.destroy(ctx);
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has an `[ice]` sheet.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(ice) = s.scene.block::<Ice>() else { return Ok(None) };
    Ok(Some(Box::new(IcePass::new(ctx, s.scene, s.geometry, ice)?)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ice(icicles: Option<IciclesDef>) -> Ice {
        Ice { position: [0.0, 0.0, 0.0], size: [2.0, 1.0], thickness: 0.1, rays: 12, cone_deg: 6.0, depth: 0.05, tint: [0.8; 3], absorption: 2.0, hero: None, hero_box: None, hero_color: None, icicles }
    }

    /// Every triangle faces out: its geometric normal agrees with its vertices' normals.
    fn faces_out(m: &MeshData) {
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(m.vertices[t[k] as usize].position));
            let n = (b - a).cross(c - a);
            let vn: Vec3 = t.iter().map(|&k| Vec3::from(m.vertices[k as usize].normal)).sum();
            assert!(n.dot(vn) > 0.0, "triangle {t:?} faces in");
        }
    }

    #[test]
    fn the_sheet_and_the_icicles_face_outwards_and_hang_down() {
        let mut m = sheet_mesh(&ice(None));
        faces_out(&m);
        assert_eq!(m.indices.len(), 36);
        let i = IciclesDef { from: [-1.0, 1.0, 0.0], to: [1.0, 1.0, 0.0], count: 5, length: 0.4, radius: 0.03 };
        add_icicles(&mut m, &ice(Some(i)));
        faces_out(&m);
        assert_eq!(m.indices.len(), 36 + 5 * 8 * 3);
        let lowest = m.vertices[24..].iter().map(|v| v.position[1]).fold(f32::INFINITY, f32::min);
        assert!(lowest < 1.0 - 0.4 * 0.55 + 1e-6 && lowest >= 1.0 - 0.4 - 1e-6, "tips hang 55–100 % of the length: {lowest}");
    }
}
