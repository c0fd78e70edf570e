//! The mesh a bake is for: world-space positions, normals and a triangle list, gathered from a
//! glTF file or a procedural [`MeshData`], and its stable 64-bit hash.

use std::path::Path;

use glam::Vec3;

use super::error::PrtError;
use crate::assets::{load_gltf_with, GltfScene, LoadOptions};
use crate::mesh::MeshData;

/// Positions, normals (as given; the baker normalises them) and triangles. Vertex `v` of the
/// mesh is vertex `v` of the `.prt` file.
#[derive(Clone, Debug, PartialEq)]
pub struct PrtMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl PrtMesh {
    /// Checks what the baker relies on: one normal per position, whole triangles, indices in
    /// range, finite positions and at most u32::MAX vertices. Normals may be anything: a zero
    /// or non-finite one is replaced by the face normals around the vertex at bake time.
    pub fn new(positions: Vec<[f32; 3]>, normals: Vec<[f32; 3]>, indices: Vec<u32>) -> Result<Self, PrtError> {
        let n = positions.len();
        let bad = |m: String| Err(PrtError::Mesh(m));
        if normals.len() != n {
            return bad(format!("{} normals for {n} positions (expected one per vertex)", normals.len()));
        }
        if u32::try_from(n).is_err() {
            return bad(format!("{n} vertices (expected at most {})", u32::MAX));
        }
        if indices.len() % 3 != 0 {
            return bad(format!("{} indices (expected a triangle list, a multiple of 3)", indices.len()));
        }
        if let Some((at, i)) = indices.iter().enumerate().find(|(_, &i)| i as usize >= n) {
            return bad(format!("index {i} at position {at} is out of range (expected < {n}, the vertex count)"));
        }
        if let Some(v) = positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return bad(format!("vertex {v} has a non-finite position {:?} (expected finite coordinates)", positions[v]));
        }
        Ok(PrtMesh { positions, normals, indices })
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// A procedural mesh (`crate::mesh`), as is.
    pub fn from_mesh_data(m: &MeshData) -> Result<Self, PrtError> {
        let positions = m.vertices.iter().map(|v| v.position).collect();
        let normals = m.vertices.iter().map(|v| v.normal).collect();
        PrtMesh::new(positions, normals, m.indices.clone())
    }

    /// Every triangle primitive of every node that holds a mesh, in world space, in node order
    /// and then primitive order (the order `crate::mesh::from_gltf` lays static meshes out in,
    /// so that per-vertex data lines up with what the renderer draws).
    ///
    /// * A static node's vertices go through its world transform at rest, normals through the
    ///   inverse transpose.
    /// * A skinned node is taken in its **bind pose**: there every joint's world matrix is the
    ///   inverse of its inverse-bind matrix, so each joint matrix world·IBM is the identity and
    ///   (with weights summing to 1) the skinned vertex is the stored one (glTF 2.0 §3.7.3; the
    ///   node's own transform is ignored for skinned meshes). Positions and normals are used as
    ///   stored.
    /// * Morph targets are not applied (the base shape), and a mesh instanced by several nodes
    ///   is baked once per node, since each copy occludes the others differently.
    pub fn from_gltf(scene: &GltfScene) -> Result<Self, PrtError> {
        let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
        for node in scene.nodes.iter() {
            let Some(mesh) = node.mesh.and_then(|i| scene.meshes.get(i)) else { continue };
            let skinned = node.skin.is_some();
            let normal_matrix = node.world.inverse().transpose();
            for p in &mesh.primitives {
                let base = positions.len() as u64;
                for (pos, n) in p.positions.iter().zip(&p.normals) {
                    if skinned {
                        positions.push(*pos);
                        normals.push(*n);
                    } else {
                        positions.push(node.world.transform_point3(Vec3::from(*pos)).to_array());
                        normals.push(normal_matrix.transform_vector3(Vec3::from(*n)).to_array());
                    }
                }
                for &i in &p.indices {
                    let i = u32::try_from(base + i as u64).map_err(|_| PrtError::Mesh(format!("{}: more than {} vertices", scene.path.display(), u32::MAX)))?;
                    indices.push(i);
                }
            }
        }
        PrtMesh::new(positions, normals, indices).map_err(|e| match e {
            PrtError::Mesh(m) => PrtError::Mesh(format!("{}: {m}", scene.path.display())),
            other => other,
        })
    }

    /// Loads a `.glb`/`.gltf` (images are not decoded) and gathers it with [`PrtMesh::from_gltf`].
    pub fn load(path: &Path) -> Result<Self, PrtError> {
        let opts = LoadOptions { skip_images: true, ..Default::default() };
        let scene = load_gltf_with(path, &opts)?;
        PrtMesh::from_gltf(&scene)
    }

    /// FNV-1a 64 (Fowler, Noll & Vo; offset basis 0xcbf29ce484222325, prime 0x100000001b3) over
    /// the little-endian bytes of: the vertex count (u64), every position then every normal
    /// (3 × f32 bit patterns each), the index count (u64) and every index (u32). Stable across
    /// Rust releases and platforms, unlike `std`'s `DefaultHasher`; it detects edits, not
    /// adversaries.
    pub fn hash(&self) -> u64 {
        let mut h = Fnv1a64::new();
        h.write(&(self.positions.len() as u64).to_le_bytes());
        for v in self.positions.iter().chain(&self.normals) {
            v.iter().for_each(|c| h.write(&c.to_bits().to_le_bytes()));
        }
        h.write(&(self.indices.len() as u64).to_le_bytes());
        self.indices.iter().for_each(|i| h.write(&i.to_le_bytes()));
        h.finish()
    }
}

/// The FNV-1a 64-bit hash.
pub struct Fnv1a64(u64);

impl Fnv1a64 {
    pub fn new() -> Self {
        Fnv1a64(0xcbf2_9ce4_8422_2325)
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a64 {
    fn default() -> Self {
        Fnv1a64::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_64_matches_the_published_test_vectors() {
        // From the FNV reference test suite (isthe.com/chongo/tech/comp/fnv).
        for (input, want) in [("", 0xcbf29ce484222325u64), ("a", 0xaf63dc4c8601ec8c), ("foobar", 0x85944171f73967e8)] {
            let mut h = Fnv1a64::new();
            h.write(input.as_bytes());
            assert_eq!(h.finish(), want, "{input:?}");
        }
    }

    #[test]
    fn mesh_hash_changes_with_any_position_normal_or_index() {
        let m = PrtMesh::from_mesh_data(&crate::mesh::plane(1.0)).unwrap();
        let h = m.hash();
        let mut a = m.clone();
        a.positions[2][1] = 1e-6;
        let mut b = m.clone();
        b.normals[0][0] = 0.5;
        let mut c = m.clone();
        c.indices.swap(0, 1);
        for (what, other) in [("position", a), ("normal", b), ("index", c)] {
            assert_ne!(other.hash(), h, "{what} edit not seen");
        }
        assert_eq!(m.clone().hash(), h);
    }

    #[test]
    fn invalid_meshes_are_errors_not_panics() {
        let p = vec![[0.0f32; 3]; 3];
        let cases = [
            PrtMesh::new(p.clone(), vec![[0.0; 3]; 2], vec![0, 1, 2]),
            PrtMesh::new(p.clone(), p.clone(), vec![0, 1]),
            PrtMesh::new(p.clone(), p.clone(), vec![0, 1, 3]),
            PrtMesh::new(vec![[f32::NAN, 0.0, 0.0]; 3], p.clone(), vec![0, 1, 2]),
        ];
        for (k, c) in cases.into_iter().enumerate() {
            let e = c.unwrap_err().to_string();
            assert!(e.contains("expected"), "case {k}: {e}");
        }
    }
}
