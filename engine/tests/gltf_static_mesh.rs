//! A glTF scene flattened into one static mesh for the forward pass.
use std::path::Path;
use whiteout_engine::assets::{load_gltf_with, LoadOptions};
use whiteout_engine::mesh::from_gltf;

#[test]
fn two_cylinder_engine_flattens_with_all_triangles_and_unit_normals() {
    let path = Path::new("/usr/share/assimp/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
    let scene = load_gltf_with(path, &LoadOptions { skip_images: true, ..Default::default() }).unwrap();
    let mesh = from_gltf(&scene);
    // Every primitive of every mesh-bearing node; the model is drawn once per node.
    let per_node: usize = scene.nodes.iter().filter_map(|n| n.mesh).map(|m| scene.meshes[m].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum();
    assert_eq!(mesh.indices.len() / 3, per_node);
    // 75,730 distinct triangles (toolchain notes); several nodes share meshes, so more are drawn.
    assert_eq!(scene.triangle_count(), 75_730);
    assert!(per_node > 75_730, "{per_node}");
    assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.vertices.len()));
    let bad = mesh.vertices.iter().filter(|v| ((v.normal[0].powi(2) + v.normal[1].powi(2) + v.normal[2].powi(2)).sqrt() - 1.0).abs() > 1e-3).count();
    assert_eq!(bad, 0, "{bad} vertices without a unit normal");
}

/// The forward pass's light-map UVs come from glTF TEXCOORD_1 (BoxTexcoords has one).
#[test]
fn second_uv_set_reaches_the_vertex_format() {
    let path = Path::new("/usr/share/assimp/models/glTF2/BoxTexcoords-glTF/boxTexcoords.gltf");
    let scene = load_gltf_with(path, &LoadOptions { skip_images: true, ..Default::default() }).unwrap();
    let want: Vec<[f32; 2]> = scene.nodes.iter().filter_map(|n| n.mesh).flat_map(|m| scene.meshes[m].primitives.iter()).flat_map(|p| p.uv1.clone().expect("TEXCOORD_1")).collect();
    let mesh = from_gltf(&scene);
    let got: Vec<[f32; 2]> = mesh.vertices.iter().map(|v| v.uv1).collect();
    assert_eq!(got, want);
    assert!(got.iter().any(|uv| uv != &[0.0, 0.0]), "the second UV set is not all zero");
}
