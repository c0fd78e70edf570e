//! Skinned meshes of a glTF scene as the GPU skins them: their source vertices (bind pose,
//! joints, weights), indices and per-frame joint matrices. The `skinning` technique moves them;
//! forward, shadow, PRT and hair read them.
use crate::assets::{joint_matrices_f64, GltfScene};
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::memory::{Buffer, Ring};
use ash::vk;
use glam::Mat4;

/// One vertex of the skinning source (std430 `SkinVertex`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SkinVertex {
    pub position: [f32; 4],
    pub normal: [f32; 4],
    pub joints: [u32; 4],
    pub weights: [f32; 4],
    /// TEXCOORD_0 in xy (0 without one): the skinned output carries it in its uv slot
    /// (skinned meshes have no light map), for the PRT hero's normal map.
    pub uv: [f32; 4],
}

/// The vertices of every primitive of one skinned node, with their skin.
pub struct SkinnedMesh {
    pub name: String,
    /// The glTF node it is (`None`: a mesh made here, the garment).
    pub node: Option<usize>,
    pub vertices: Vec<SkinVertex>,
    pub indices: Vec<u32>,
    /// Each primitive's material and its run of `indices` (first, count), in file order
    /// (empty for a mesh made here).
    pub materials: Vec<(Option<usize>, u32, u32)>,
    pub skin: usize,
    source: Option<Buffer>,
    /// One copy per frame in flight.
    joints: Option<Ring>,
    index_buffer: Option<Buffer>,
}

/// The skinned nodes of a glTF scene (a node with both a mesh and a skin).
pub fn skinned_meshes(scene: &GltfScene) -> Vec<SkinnedMesh> {
    let mut out = Vec::new();
    for (n, node) in scene.nodes.iter().enumerate() {
        let (Some(mesh), Some(skin)) = (node.mesh, node.skin) else { continue };
        let mut m = SkinnedMesh { name: node.name.clone().unwrap_or(format!("node{n}")), node: Some(n), vertices: Vec::new(), indices: Vec::new(), materials: Vec::new(), skin, source: None, joints: None, index_buffer: None };
        for p in &scene.meshes[mesh].primitives {
            let (Some(j), Some(w)) = (&p.joints, &p.weights) else { continue };
            let base = m.vertices.len() as u32;
            for k in 0..p.positions.len() {
                let [x, y, z] = p.positions[k];
                let [nx, ny, nz] = p.normals[k];
                let [u, v] = p.uv0.as_ref().map_or([0.0; 2], |t| t[k]);
                m.vertices.push(SkinVertex { position: [x, y, z, 1.0], normal: [nx, ny, nz, 0.0], joints: j[k].map(u32::from), weights: w[k], uv: [u, v, 0.0, 0.0] });
            }
            let first = m.indices.len() as u32;
            m.indices.extend(p.indices.iter().map(|i| base + i));
            m.materials.push((p.material, first, p.indices.len() as u32));
        }
        if !m.vertices.is_empty() {
            out.push(m);
        }
    }
    out
}

/// The joint matrices of `skin` at time `t` of animation 0 (looped), in f32 for the GPU; the
/// rest pose when the file has no animation.
pub fn joint_matrices(scene: &GltfScene, skin: usize, t: f64) -> Vec<Mat4> {
    let pose = match scene.animations.first() {
        Some(a) if a.duration > 0.0 => scene.sample_animation(0, (t.rem_euclid(a.duration as f64)) as f32),
        _ => scene.rest_pose(),
    };
    let worlds = scene.joint_world_matrices_f64(skin, &pose);
    joint_matrices_f64(&scene.skins[skin], &worlds).iter().map(|m| m.as_mat4()).collect()
}

/// [`joint_matrices`] without allocating once warm: the per-frame skinning path keeps the
/// pose, world and joint arrays between frames.
#[derive(Default)]
pub struct JointPoser {
    trs: Vec<crate::assets::Trs>,
    world: Vec<glam::DMat4>,
    joints: Vec<Mat4>,
}

impl JointPoser {
    /// The joint matrices of `skin` at time `t` (as [`joint_matrices`] computes them).
    pub fn pose(&mut self, scene: &GltfScene, skin: usize, t: f64) -> &[Mat4] {
        self.trs.clear();
        self.trs.extend(scene.nodes.iter().map(|n| n.local));
        if let Some(a) = scene.animations.first().filter(|a| a.duration > 0.0) {
            let t = t.rem_euclid(a.duration as f64) as f32;
            for ch in &a.channels {
                let v = ch.sample_trs(t);
                let trs = &mut self.trs[ch.node];
                match ch.property {
                    crate::assets::Property::Translation => trs.translation = glam::Vec3::new(v[0], v[1], v[2]),
                    crate::assets::Property::Rotation => trs.rotation = glam::Quat::from_xyzw(v[0], v[1], v[2], v[3]),
                    crate::assets::Property::Scale => trs.scale = glam::Vec3::new(v[0], v[1], v[2]),
                    // Morph weights do not move joints.
                    crate::assets::Property::Weights => {}
                }
            }
        }
        self.world.resize(scene.nodes.len(), glam::DMat4::IDENTITY);
        scene.world_matrices_f64_into(&self.trs, &mut self.world);
        let s = &scene.skins[skin];
        self.joints.clear();
        self.joints.extend(s.joints.iter().zip(&s.inverse_bind_matrices).map(|(&j, ibm)| (self.world[j] * ibm.as_dmat4()).as_mat4()));
        &self.joints
    }
}

impl SkinnedMesh {
    /// An empty mesh on `skin`, to be filled (a garment cut from a character).
    pub fn new(name: String, skin: usize) -> SkinnedMesh {
        SkinnedMesh { name, node: None, vertices: Vec::new(), indices: Vec::new(), materials: Vec::new(), skin, source: None, joints: None, index_buffer: None }
    }

    /// Uploads the source vertices and indices, and makes the per-frame joint buffer.
    pub fn upload(&mut self, ctx: &Context, joints: usize) -> Result<()> {
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        self.source = Some(Buffer::with_data(ctx, &format!("{}.skin_source", self.name), storage, &self.vertices)?);
        self.joints = Some(Ring::with_data(ctx, &format!("{}.joints", self.name), storage, &vec![Mat4::IDENTITY; joints.max(1)])?);
        self.index_buffer = Some(Buffer::with_data(ctx, &format!("{}.indices", self.name), vk::BufferUsageFlags::INDEX_BUFFER, &self.indices)?);
        Ok(())
    }

    /// Writes in-flight slot `slot`'s joint matrices. Call after that slot's previous frame
    /// finished.
    pub fn write_joints(&mut self, slot: usize, matrices: &[Mat4]) -> Result<()> {
        self.joints.as_mut().ok_or_else(|| EngineError::Memory("skinned mesh not uploaded".into()))?.write(slot, matrices)
    }

    /// The source vertices (positions, normals, joints, weights) and this frame's joint
    /// matrices, for passes that blend the bones themselves (PRT's transfer rotation).
    pub fn source_buffer(&self) -> vk::Buffer {
        self.source.as_ref().map_or(vk::Buffer::null(), |b| b.buffer)
    }

    /// The joint matrices in-flight slot `slot` reads.
    pub fn joints_buffer(&self, slot: usize) -> vk::Buffer {
        self.joints.as_ref().map_or(vk::Buffer::null(), |b| b.buffer(slot))
    }

    pub fn index_buffer(&self) -> vk::Buffer {
        self.index_buffer.as_ref().map_or(vk::Buffer::null(), |b| b.buffer)
    }

    pub fn destroy(&mut self, ctx: &Context) {
        for b in [self.source.take(), self.index_buffer.take()].into_iter().flatten() {
            b.destroy(ctx);
        }
        if let Some(r) = self.joints.take() {
            r.destroy(ctx);
        }
    }
}

