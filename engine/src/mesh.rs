//! Procedural meshes (no package ships what the smoke scene needs) and their GPU buffers.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::Result;
use crate::memory::Buffer;
use ash::vk;

/// Interleaved position, normal and the light-map UV set (glTF TEXCOORD_1), 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv1: [f32; 2],
}

pub const VERTEX_STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;

/// The vertex attributes of [`Vertex`] (position, normal, light-map uv), for pipelines that
/// draw meshes.
pub const VERTEX_ATTRIBUTES: [crate::context::Attribute; 3] =
    [(0, ash::vk::Format::R32G32B32_SFLOAT, 0), (1, ash::vk::Format::R32G32B32_SFLOAT, 12), (2, ash::vk::Format::R32G32_SFLOAT, 24)];

#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

/// A torus around the z axis: `major` ring radius, `minor` tube radius, counter-clockwise
/// triangles seen from outside.
pub fn torus(major: f32, minor: f32, rings: u32, sides: u32) -> MeshData {
    let mut m = MeshData::default();
    for i in 0..=rings {
        let u = i as f32 / rings as f32 * std::f32::consts::TAU;
        for j in 0..=sides {
            let v = j as f32 / sides as f32 * std::f32::consts::TAU;
            let n = [u.cos() * v.cos(), u.sin() * v.cos(), v.sin()];
            let c = [u.cos() * major, u.sin() * major, 0.0];
            let position = [c[0] + minor * n[0], c[1] + minor * n[1], c[2] + minor * n[2]];
            m.vertices.push(Vertex { position, normal: n, uv1: [0.0; 2] });
        }
    }
    let row = sides + 1;
    for i in 0..rings {
        for j in 0..sides {
            let a = i * row + j;
            let b = (i + 1) * row + j;
            m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m
}

/// Every primitive of a glTF scene in one static mesh, each vertex moved by its node's world
/// transform (normals by the inverse transpose). Skinned nodes are skipped: the skinning pass draws them.
pub fn from_gltf(scene: &crate::assets::GltfScene) -> MeshData {
    let mut m = MeshData::default();
    // Skinned nodes are left to the skinning pass.
    // So are nodes with morph targets: the morph pass blends them.
    let plain = |n: &&crate::assets::Node| n.mesh.is_some_and(|m| !scene.has_morph_targets(m)) && n.skin.is_none();
    for node in scene.nodes.iter().filter(plain) {
        let Some(mesh) = node.mesh.and_then(|i| scene.meshes.get(i)) else { continue };
        let normal_matrix = node.world.inverse().transpose();
        for p in &mesh.primitives {
            let base = m.vertices.len() as u32;
            for (k, (pos, n)) in p.positions.iter().zip(&p.normals).enumerate() {
                let wp = node.world.transform_point3(glam::Vec3::from(*pos));
                let wn = normal_matrix.transform_vector3(glam::Vec3::from(*n)).normalize_or_zero();
                let uv1 = p.uv1.as_ref().and_then(|u| u.get(k)).copied().unwrap_or_default();
                m.vertices.push(Vertex { position: wp.to_array(), normal: wn.to_array(), uv1 });
            }
            m.indices.extend(p.indices.iter().map(|i| base + i));
        }
    }
    m
}

/// A square of side `size` in the y = 0 plane, facing +y (counter-clockwise seen from above).
pub fn plane(size: f32) -> MeshData {
    let h = 0.5 * size;
    let n = [0.0, 1.0, 0.0];
    let vertices = [[-h, 0.0, -h], [-h, 0.0, h], [h, 0.0, h], [h, 0.0, -h]].map(|position| Vertex { position, normal: n, uv1: [0.0; 2] }).to_vec();
    MeshData { vertices, indices: vec![0, 1, 2, 0, 2, 3] }
}

/// A mesh uploaded into vertex and index buffers.
pub struct GpuMesh {
    pub vertices: Buffer,
    pub indices: Buffer,
    pub index_count: u32,
}

impl GpuMesh {
    pub fn upload(ctx: &Context, name: &str, mesh: &MeshData) -> Result<Self> {
        let vertices = Buffer::with_data(ctx, &format!("{name}.vertices"), vk::BufferUsageFlags::VERTEX_BUFFER, &mesh.vertices)?;
        let indices = Buffer::with_data(ctx, &format!("{name}.indices"), vk::BufferUsageFlags::INDEX_BUFFER, &mesh.indices)?;
        Ok(GpuMesh { vertices, indices, index_count: mesh.indices.len() as u32 })
    }

    pub fn destroy(self, ctx: &Context) {
        self.vertices.destroy(ctx);
        self.indices.destroy(ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torus_normals_are_unit_and_point_outward() {
        let m = torus(1.0, 0.4, 16, 8);
        assert_eq!(m.vertices.len(), 17 * 9);
        assert_eq!(m.indices.len(), 16 * 8 * 6);
        for v in &m.vertices {
            let len = v.normal.iter().map(|x| x * x).sum::<f32>().sqrt();
            assert!((len - 1.0).abs() < 1e-5);
            // The ring centre lies in the z=0 plane at distance `major` from the axis.
            let r = (v.position[0].powi(2) + v.position[1].powi(2)).sqrt();
            let centre = [v.position[0] / r, v.position[1] / r, 0.0];
            let out: f32 = (0..3).map(|k| (v.position[k] - centre[k]) * v.normal[k]).sum();
            assert!(out > 0.0, "normal points into the tube at {:?}", v.position);
        }
        assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
    }
}
