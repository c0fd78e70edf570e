//! The CPU reference for skinning: linear blend skinning in f64, the ground truth a GPU skinning
//! pass is compared with.
//!
//! Per glTF 2.0 §3.7.3, joint matrix `i` is `world(joint_i) · inverseBindMatrix_i`, and a skinned
//! vertex is `Σ_k w_k · J[j_k] · p` in world space; the transform of the node that holds the mesh
//! is not applied. Weights are used as stored (not renormalised), so the reference sees what a
//! shader reading the same vertex buffer sees.

use glam::{DMat4, DVec3};

use super::gltf_mesh::Primitive;
use super::gltf_scene::Skin;

/// `world(joint_i) · inverseBindMatrix_i` for each joint, in f64.
///
/// Panics if `joint_world_matrices` does not have one matrix per joint of `skin` (a caller
/// error, not bad input: the loader has already checked the file).
pub fn joint_matrices_f64(skin: &Skin, joint_world_matrices: &[DMat4]) -> Vec<DMat4> {
    assert_eq!(
        joint_world_matrices.len(),
        skin.joints.len(),
        "one world matrix per skin joint (in skin.joints order)"
    );
    joint_world_matrices
        .iter()
        .zip(&skin.inverse_bind_matrices)
        .map(|(w, ibm)| *w * ibm.as_dmat4())
        .collect()
}

/// Skinned positions of `prim` for the given joint world matrices (in `skin.joints` order, e.g.
/// from [`super::GltfScene::joint_world_matrices_f64`]). A primitive without JOINTS_0/WEIGHTS_0
/// is returned unskinned. Panics if a joint index is outside the skin (the loader rejects such
/// files for the skin the node names, so this means the wrong skin was passed).
pub fn skin_positions_f64(
    prim: &Primitive,
    skin: &Skin,
    joint_world_matrices: &[DMat4],
) -> Vec<[f64; 3]> {
    let (Some(joints), Some(weights)) = (&prim.joints, &prim.weights) else {
        return prim
            .positions
            .iter()
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
    };
    let jm = joint_matrices_f64(skin, joint_world_matrices);
    prim.positions
        .iter()
        .zip(joints.iter().zip(weights))
        .map(|(p, (j, w))| {
            let p = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            let mut out = DVec3::ZERO;
            for k in 0..4 {
                if w[k] != 0.0 {
                    out += (w[k] as f64) * jm[j[k] as usize].transform_point3(p);
                }
            }
            out.to_array()
        })
        .collect()
}
