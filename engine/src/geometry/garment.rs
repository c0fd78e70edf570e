//! The garment: no package ships clothing for the character, so it is cut from the character
//! itself. The triangles of her skinned mesh whose three corners follow torso and arm joints
//! (dominant joint named Spine, Clavicle, UpperArm or ForeArm: a long-sleeved top) are copied,
//! moved off the body by `thickness` along the bind-pose normals, and skinned with the body's
//! own joints and weights, so the garment bends where she bends. Its UVs are the body's
//! TEXCOORD_0 (the wrinkle map's coordinates).
#![deny(unsafe_code)]
use crate::assets::GltfScene;
use super::{SkinVertex, SkinnedMesh};

/// Dominant-joint names a garment triangle's corners must all have.
pub const GARMENT_JOINTS: [&str; 4] = ["Spine", "Clavicle", "UpperArm", "ForeArm"];

/// A garment: its skinned mesh (bind pose already offset) and per-vertex UVs.
pub struct Garment {
    pub mesh: SkinnedMesh,
    pub uvs: Vec<[f32; 2]>,
}

/// The garment cut from the first skinned node of `scene` that has triangles on the garment
/// joints; when no joint has one of those names (another character), every triangle of the
/// first skinned node with UVs. `None` when the scene has no skinned node with UVs.
pub fn cut(scene: &GltfScene, thickness: f32) -> Option<Garment> {
    let skinned: Vec<(usize, usize)> = scene.nodes.iter().filter_map(|n| Some((n.mesh?, n.skin?))).collect();
    let named = |skin: usize, j: u16| {
        let node = scene.skins[skin].joints.get(j as usize).copied();
        node.and_then(|n| scene.nodes[n].name.as_deref()).is_some_and(|name| GARMENT_JOINTS.iter().any(|g| name.contains(g)))
    };
    for pass in [true, false] {
        for &(mesh, skin) in &skinned {
            let keep = |p: &crate::assets::Primitive, v: usize| !pass || {
                let (j, w) = (p.joints.as_ref().unwrap()[v], p.weights.as_ref().unwrap()[v]);
                let k = (0..4).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap_or(0);
                named(skin, j[k])
            };
            if let Some(g) = build(scene, mesh, skin, thickness, &keep).filter(|g| !g.mesh.indices.is_empty()) {
                return Some(g);
            }
        }
    }
    None
}

/// The triangles of `mesh`'s primitives whose corners all pass `keep`, re-indexed.
fn build(scene: &GltfScene, mesh: usize, skin: usize, thickness: f32, keep: &dyn Fn(&crate::assets::Primitive, usize) -> bool) -> Option<Garment> {
    let mut g = Garment { mesh: SkinnedMesh::new("garment".into(), skin), uvs: Vec::new() };
    for p in &scene.meshes[mesh].primitives {
        let (Some(j), Some(w), Some(uv)) = (&p.joints, &p.weights, &p.uv0) else { continue };
        let mut remap = vec![u32::MAX; p.positions.len()];
        for t in p.indices.chunks_exact(3) {
            if !t.iter().all(|&v| keep(p, v as usize)) {
                continue;
            }
            for &v in t {
                let v = v as usize;
                if remap[v] == u32::MAX {
                    remap[v] = g.mesh.vertices.len() as u32;
                    let ([x, y, z], [nx, ny, nz]) = (p.positions[v], p.normals[v]);
                    let position = [x + thickness * nx, y + thickness * ny, z + thickness * nz, 1.0];
                    let [u, t] = uv[v];
                    g.mesh.vertices.push(SkinVertex { position, normal: [nx, ny, nz, 0.0], joints: j[v].map(u32::from), weights: w[v], uv: [u, t, 0.0, 0.0] });
                    g.uvs.push(uv[v]);
                }
                g.mesh.indices.push(remap[v]);
            }
        }
    }
    (!g.mesh.vertices.is_empty()).then_some(g)
}
