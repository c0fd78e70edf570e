//! A skinned glTF test asset: assimp-testmodels' simple_skin with TEXCOORD_0 and a material of
//! the test's choosing (its texture 0 an image the test gives), for the tests of skinned meshes
//! drawn with their file's material (the PRT hero, forward's skinned parts).
#![allow(dead_code)]

/// simple_skin with TEXCOORD_0 (each vertex's bind-pose (x, y / 2)) and `material`, whose
/// texture 0 is the `n`² RGBA image `texels`, written into directory `dir` (created).
pub fn with_material(dir: &std::path::Path, texels: &[u8], n: usize, material: serde_json::Value) -> std::path::PathBuf {
    let src = "/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf";
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    std::fs::create_dir_all(dir).unwrap();
    image::save_buffer(dir.join("texture.png"), texels, n as u32, n as u32, image::ExtendedColorType::Rgba8).unwrap();
    let (gdoc, buffers, _) = gltf::import(src).unwrap();
    let prim = gdoc.meshes().next().unwrap().primitives().next().unwrap();
    let positions: Vec<[f32; 3]> = prim.reader(|b| Some(&buffers[b.index()])).read_positions().unwrap().collect();
    let uv: Vec<u8> = positions.iter().flat_map(|p| [p[0], p[1] * 0.5]).flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.join("uv.bin"), &uv).unwrap();
    doc["buffers"].as_array_mut().unwrap().push(serde_json::json!({ "uri": "uv.bin", "byteLength": uv.len() }));
    let b = doc["buffers"].as_array().unwrap().len() - 1;
    doc["bufferViews"].as_array_mut().unwrap().push(serde_json::json!({ "buffer": b, "byteOffset": 0, "byteLength": uv.len() }));
    let v = doc["bufferViews"].as_array().unwrap().len() - 1;
    doc["accessors"].as_array_mut().unwrap().push(serde_json::json!({ "bufferView": v, "componentType": 5126, "count": positions.len(), "type": "VEC2" }));
    let a = doc["accessors"].as_array().unwrap().len() - 1;
    doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = serde_json::json!(a);
    doc["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    doc["materials"] = serde_json::json!([material]);
    doc["textures"] = serde_json::json!([{ "source": 0 }]);
    doc["images"] = serde_json::json!([{ "uri": "texture.png" }]);
    let path = dir.join("hero.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    path
}

