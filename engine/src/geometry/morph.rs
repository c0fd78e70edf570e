//! Meshes with morph targets as the `morph` pass blends them: the base vertices (position,
//! normal, light-map uv; tangents beside), the targets stored sparsely (only the vertices each
//! moves), the indices, and where the weights come from (a glTF weight channel, or a
//! procedural rig's performance). The `morph` technique uploads and blends them; forward,
//! shadow and the cube capture draw its output.
#![deny(unsafe_code)]
use crate::assets::{Channel, GltfScene, Property};
use crate::context::Context;
use crate::error::Result;
use crate::memory::Buffer;
use crate::mesh::Vertex;
use ash::vk;
use glam::{Mat3, Vec3};

/// One morph target, sparse: the vertices it moves and its deltas at each (glTF 2.0 §3.7.2.2:
/// positions and normals and tangents are displaced by weighted sums of these).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Target {
    pub name: String,
    /// Indices into the mesh's vertices, ascending.
    pub vertices: Vec<u32>,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub tangents: Vec<[f32; 3]>,
}

impl Target {
    /// A sparse target from dense per-vertex deltas: a vertex is kept when any delta is not 0.
    pub fn from_dense(name: String, positions: &[[f32; 3]], normals: Option<&[[f32; 3]]>, tangents: Option<&[[f32; 3]]>) -> Target {
        let mut t = Target { name, ..Default::default() };
        let zero = [0.0f32; 3];
        for (v, p) in positions.iter().enumerate() {
            let n = normals.map_or(zero, |n| n[v]);
            let tg = tangents.map_or(zero, |t| t[v]);
            if [*p, n, tg].iter().flatten().any(|&x| x != 0.0) {
                t.vertices.push(v as u32);
                t.positions.push(*p);
                t.normals.push(n);
                t.tangents.push(tg);
            }
        }
        t
    }

    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }
}

/// Where a morph mesh's weights come from each frame.
#[derive(Clone, Debug)]
pub enum WeightSource {
    /// glTF: the node's weight channel in animation 0 (looped over `duration`), else `rest`
    /// (the node's or mesh's default weights).
    Gltf { channel: Option<Channel>, duration: f32, rest: Vec<f32> },
    /// A procedural rig's performance: target k's weight is
    /// `amplitude_k · (½ + ½ sin(2π t / period_k + phase_k))`.
    Rig { amplitude: Vec<f32>, period: Vec<f32>, phase: Vec<f32> },
}

impl WeightSource {
    /// The weights at simulated time `t` into `out` (one per target) without allocating once
    /// `out` and `scratch` have grown.
    pub fn weights_into(&self, t: f64, out: &mut Vec<f32>, scratch: &mut Vec<f64>) {
        match self {
            WeightSource::Gltf { channel: Some(ch), duration, rest } => {
                out.resize(rest.len(), 0.0);
                scratch.resize(3 * rest.len(), 0.0);
                let local = if *duration > 0.0 { t.rem_euclid(*duration as f64) as f32 } else { 0.0 };
                ch.sample_into(local, out, scratch);
            }
            WeightSource::Gltf { channel: None, rest, .. } => {
                out.clear();
                out.extend_from_slice(rest);
            }
            WeightSource::Rig { amplitude, period, phase } => {
                out.clear();
                out.extend(amplitude.iter().zip(period).zip(phase).map(|((&a, &p), &f)| {
                    let s = (std::f64::consts::TAU * t / p as f64 + f as f64).sin();
                    (a as f64 * (0.5 + 0.5 * s)) as f32
                }));
            }
        }
    }
}

/// A mesh the `morph` pass blends. Its base vertices are in the space the draws use (a glTF
/// node's world transform is applied to them and to the deltas at load).
pub struct MorphMesh {
    pub name: String,
    pub base: Vec<Vertex>,
    /// Per-vertex tangents (xyz, w = handedness); (1, 0, 0, 1) where the source has none.
    pub tangents: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
    /// Each primitive's glTF material and its run of `indices` (first, count), in file order
    /// (empty for the face rig and for skinned meshes' targets, which skinning draws).
    pub materials: Vec<(Option<usize>, u32, u32)>,
    pub targets: Vec<Target>,
    pub weights: WeightSource,
    /// The glTF node of a skinned mesh with morph targets: blended in its bind space, and the
    /// skinning pass reads the result (`None`: drawn straight from the morph pass's output).
    pub skin_node: Option<usize>,
    /// That skinned mesh's index in `SceneGeometry::skinned`, once uploaded.
    pub skinned: Option<usize>,
    index_buffer: Option<Buffer>,
}

impl MorphMesh {
    pub fn new(name: String, base: Vec<Vertex>, tangents: Vec<[f32; 4]>, indices: Vec<u32>, targets: Vec<Target>, weights: WeightSource) -> MorphMesh {
        MorphMesh { name, base, tangents, indices, materials: Vec::new(), targets, weights, skin_node: None, skinned: None, index_buffer: None }
    }

    pub fn upload(&mut self, ctx: &Context) -> Result<()> {
        if self.skin_node.is_some() {
            // Drawn through the skinned mesh's own indices.
            return Ok(());
        }
        self.index_buffer = Some(Buffer::with_data(ctx, &format!("{}.indices", self.name), vk::BufferUsageFlags::INDEX_BUFFER, &self.indices)?);
        Ok(())
    }

    pub fn index_buffer(&self) -> vk::Buffer {
        self.index_buffer.as_ref().map_or(vk::Buffer::null(), |b| b.buffer)
    }

    pub fn destroy(&mut self, ctx: &Context) {
        if let Some(b) = self.index_buffer.take() {
            b.destroy(ctx);
        }
    }
}

/// Whether a glTF node's mesh has morph targets (then it is a [`MorphMesh`], not static).
pub fn has_morph_targets(scene: &GltfScene, mesh: usize) -> bool {
    scene.has_morph_targets(mesh)
}

/// The unskinned nodes of `scene` whose meshes have morph targets, with their node's world
/// transform applied (positions and tangents by the matrix, normals by its inverse transpose).
pub fn gltf_morph_meshes(scene: &GltfScene, file: &str) -> Vec<MorphMesh> {
    let mut out = Vec::new();
    for (n, node) in scene.nodes.iter().enumerate() {
        let Some(mesh) = node.mesh.filter(|&m| node.skin.is_none() && has_morph_targets(scene, m)) else { continue };
        let world = node.world;
        let linear = Mat3::from_mat4(world);
        let normal_matrix = linear.inverse().transpose();
        let m = &scene.meshes[mesh];
        let count = m.primitives.iter().map(|p| p.morph_targets.len()).max().unwrap_or(0);
        let (mut base, mut tangents, mut indices, mut materials) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut dense: Vec<[Vec<[f32; 3]>; 3]> = vec![Default::default(); count];
        for p in &m.primitives {
            let first = base.len() as u32;
            for k in 0..p.positions.len() {
                let position = world.transform_point3(Vec3::from(p.positions[k])).to_array();
                let normal = (normal_matrix * Vec3::from(p.normals[k])).normalize_or_zero().to_array();
                // The uv slot carries TEXCOORD_0, as skinned vertices' does: a morph mesh has no
                // light map, and its file's material (`geometry::textured`) samples this set.
                let uv1 = p.uv0.as_ref().map_or([0.0; 2], |u| u[k]);
                base.push(Vertex { position, normal, uv1 });
                tangents.push(p.tangents.as_ref().map_or([1.0, 0.0, 0.0, 1.0], |t| {
                    let [x, y, z, w] = t[k];
                    (linear * Vec3::new(x, y, z)).normalize_or_zero().extend(w).to_array()
                }));
            }
            materials.push((p.material, indices.len() as u32, p.indices.len() as u32));
            indices.extend(p.indices.iter().map(|i| first + i));
            // The base normal and tangent are normalised after the transform, so their deltas
            // are scaled by the same 1/|M·n|: normalize(M·n/|M·n| + Σ w·M·δ/|M·n|) is
            // normalize(M·(n + Σ w·δ)), the blend of the file's vectors, transformed.
            let inv_len = |m: Mat3, v: Vec3| {
                let l = (m * v).length();
                if l > 0.0 { 1.0 / l } else { 0.0 }
            };
            for (t, d) in dense.iter_mut().enumerate() {
                let target = p.morph_targets.get(t);
                for k in 0..p.positions.len() {
                    let get = |v: Option<&Vec<[f32; 3]>>| v.map_or(Vec3::ZERO, |v| Vec3::from(v[k]));
                    let sn = inv_len(normal_matrix, Vec3::from(p.normals[k]));
                    let st = p.tangents.as_ref().map_or(0.0, |tg| inv_len(linear, Vec3::from_slice(&tg[k][..3])));
                    d[0].push((linear * get(target.map(|t| &t.positions))).to_array());
                    d[1].push((normal_matrix * get(target.and_then(|t| t.normals.as_ref())) * sn).to_array());
                    d[2].push((linear * get(target.and_then(|t| t.tangents.as_ref())) * st).to_array());
                }
            }
        }
        let (name, weights) = (node_name(scene, n, file), gltf_weights(scene, n, mesh));
        let mut mm = MorphMesh::new(name, base, tangents, indices, sparse_targets(&dense), weights);
        mm.materials = materials;
        out.push(mm);
    }
    out
}

/// The skinned nodes of `scene` whose meshes have morph targets, in their bind space (the
/// skinning pass applies no node transform either), vertex for vertex as `skinned_meshes`
/// lays them out (primitives with JOINTS_0 and WEIGHTS_0, in order).
pub fn skinned_morph_meshes(scene: &GltfScene, file: &str) -> Vec<MorphMesh> {
    let mut out = Vec::new();
    for (n, node) in scene.nodes.iter().enumerate() {
        let (Some(mesh), Some(_)) = (node.mesh, node.skin) else { continue };
        if !has_morph_targets(scene, mesh) {
            continue;
        }
        let m = &scene.meshes[mesh];
        let count = m.primitives.iter().map(|p| p.morph_targets.len()).max().unwrap_or(0);
        let (mut base, mut tangents) = (Vec::new(), Vec::new());
        let mut dense: Vec<[Vec<[f32; 3]>; 3]> = vec![Default::default(); count];
        for p in m.primitives.iter().filter(|p| p.joints.is_some() && p.weights.is_some()) {
            for k in 0..p.positions.len() {
                base.push(Vertex { position: p.positions[k], normal: p.normals[k], uv1: [0.0; 2] });
                tangents.push(p.tangents.as_ref().map_or([1.0, 0.0, 0.0, 1.0], |t| t[k]));
            }
            for (t, d) in dense.iter_mut().enumerate() {
                let target = p.morph_targets.get(t);
                let zeros = vec![[0.0f32; 3]; p.positions.len()];
                d[0].extend_from_slice(target.map_or(&zeros, |t| &t.positions));
                d[1].extend_from_slice(target.and_then(|t| t.normals.as_ref()).unwrap_or(&zeros));
                d[2].extend_from_slice(target.and_then(|t| t.tangents.as_ref()).unwrap_or(&zeros));
            }
        }
        let (name, weights) = (node_name(scene, n, file), gltf_weights(scene, n, mesh));
        let mut mm = MorphMesh::new(name, base, tangents, Vec::new(), sparse_targets(&dense), weights);
        mm.skin_node = Some(n);
        out.push(mm);
    }
    out
}

/// Dense per-target (positions, normals, tangents) deltas as sparse targets.
fn sparse_targets(dense: &[[Vec<[f32; 3]>; 3]]) -> Vec<Target> {
    dense.iter().enumerate().map(|(t, [p, nr, tg])| Target::from_dense(format!("target{t}"), p, Some(nr), Some(tg))).collect()
}

/// Node `n`'s weights: its channel in animation 0, over its (or its mesh's) default weights.
fn gltf_weights(scene: &GltfScene, n: usize, mesh: usize) -> WeightSource {
    let rest = scene.nodes[n].weights.clone().unwrap_or_else(|| scene.meshes[mesh].weights.clone());
    let anim = scene.animations.first();
    let channel = anim.and_then(|a| a.channels.iter().find(|c| c.node == n && c.property == Property::Weights)).cloned();
    WeightSource::Gltf { channel, duration: anim.map_or(0.0, |a| a.duration), rest }
}

fn node_name(scene: &GltfScene, n: usize, file: &str) -> String {
    format!("{file}.{}", scene.nodes[n].name.clone().unwrap_or(format!("node{n}")))
}
