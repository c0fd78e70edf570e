//! The PRT hero's own glTF material, made one of the scene's materials
//! (`textured::TexturedMeshes`) so the hero's pipeline binds it as every textured draw does
//! (`glsl/include/material.glsl`): its normal texture (band 1 rotated per pixel to its normals
//! instead of the procedural bump's) and, when the scene leaves the hero's material to the
//! file (no `albedo`/`roughness`), the whole metallic-roughness material. A hero with a static
//! part (its vertices carry the light-map UV set) takes none of it.
#![deny(unsafe_code)]
use super::SceneGeometry;
use crate::assets::{GltfScene, Material};
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::scene::{MeshSource, Scene};

/// The hero's material among `TexturedMeshes::materials`, and what its pipeline draws of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeroMaterial {
    /// Index into `SceneGeometry::textured.materials`.
    pub material: usize,
    /// It has a normal texture (`prt_lit.frag`'s NORMAL_MAP).
    pub normal_map: bool,
    /// The scene draws the file's whole material (`FILE_MATERIAL`), not only its normals.
    pub file_material: bool,
}

/// The materials of the hero's skinned primitives, in file order (repeats kept).
fn hero_materials(g: &GltfScene) -> Vec<usize> {
    g.nodes.iter().filter(|n| n.skin.is_some()).filter_map(|n| n.mesh).flat_map(|m| g.meshes[m].primitives.iter().filter_map(|p| p.material)).collect()
}

impl SceneGeometry {
    /// Makes the hero's material one of `textured`'s: with the file's material drawn, the one
    /// its skinned primitives use; else the first of theirs with a normal texture. Nothing on
    /// the null device.
    pub(super) fn add_hero_material(&mut self, ctx: &Context, scene: &Scene) -> Result<()> {
        let Some(prt) = scene.prt.as_ref() else { return Ok(()) };
        let MeshSource::Gltf(path) = &scene.meshes[prt.hero_mesh].source else { return Ok(()) };
        let static_part = self.hero_static.as_ref().is_some_and(|d| !d.indices.is_empty());
        let Some(&k) = self.skinned_of_mesh(prt.hero_mesh).first().filter(|_| !static_part && !ctx.is_null()) else { return Ok(()) };
        let g = &self.gltf[self.skinned_scene[k]];
        let materials = hero_materials(g);
        let file_material = scene.meshes[prt.hero_mesh].gltf_materials;
        let chosen = if file_material { one_material(path, &materials)? } else { materials.iter().copied().find(|&m| g.materials[m].normal_texture.is_some()) };
        let Some(m) = chosen else { return Ok(()) };
        check_uv(path, &g.materials[m])?;
        let file = path.display().to_string();
        let material = self.textured.add_material(ctx, &file, g, m, scene.texture_filtering)?;
        let normal_map = g.materials[m].normal_texture.is_some();
        self.hero_material = Some(HeroMaterial { material, normal_map, file_material });
        Ok(())
    }
}

/// The one material the hero draws with: none when its skinned primitives name none (the
/// scene's defaults apply); more than one is an error, since one pipeline and one block draw
/// every part of the hero.
fn one_material(path: &std::path::Path, materials: &[usize]) -> Result<Option<usize>> {
    let mut distinct = materials.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() > 1 {
        let list: Vec<String> = distinct.iter().map(|i| i.to_string()).collect();
        return Err(EngineError::Io {
            path: path.display().to_string(),
            reason: format!("the PRT hero draws one material, and its skinned primitives use materials {}; give the hero mesh an `albedo` to draw the scene's material instead", list.join(", ")),
        });
    }
    Ok(materials.first().copied())
}

/// Skinned vertices carry TEXCOORD_0 only: a hero texture on another UV set is one clear error
/// rather than a wrong picture (`KHR_texture_transform` applies, as on every material).
fn check_uv(path: &std::path::Path, m: &Material) -> Result<()> {
    if let Some((slot, set)) = super::textured::slot_off_uv0(m) {
        return Err(EngineError::Io { path: path.display().to_string(), reason: format!("the PRT hero samples its textures on TEXCOORD_0, which is all its skinned vertices carry; its material's {slot} texture asks for TEXCOORD_{set}") });
    }
    Ok(())
}
