//! A scene's meshes on the GPU, shared by every technique that draws them: static parts,
//! skinned meshes (with the glTF scene whose animation moves each) and light maps. Forward,
//! shadow, cube capture, the PRT hero and hair read this; none of them owns it.
#![deny(unsafe_code)]
pub mod face;
pub mod garment;
pub mod hero_material;
pub mod morph;
pub mod textured;
mod skinned;

pub use skinned::{joint_matrices, skinned_meshes, JointPoser, SkinVertex, SkinnedMesh};

use crate::frame_state::FrameGraph;
use crate::assets::{load_exr_rgb, GltfScene, RgbImage};
use crate::context::Context;
use crate::draw::{Draw, VertexSource};
use crate::error::Result;
use crate::memory::Image;
use crate::mesh::{torus, GpuMesh, MeshData};
use crate::scene::{MeshSource, Scene};
use ash::vk;
use glam::Mat4;
use rendergraph::{Access, ImageDesc, ImageHandle, ImageImport, Stage};

/// Light maps are float16 (filterable on every device); the room's procedural map is this size.
pub const LIGHTMAP_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const LIGHTMAP_SIZE: (usize, usize) = (192, 128);

/// An error from a file's materials, placed in that file.
fn in_file(e: crate::error::EngineError, path: &std::path::Path) -> crate::error::EngineError {
    match e {
        crate::error::EngineError::Io { path: at, reason } => crate::error::EngineError::Io { path: path.display().to_string(), reason: format!("{at}: {reason}") },
        other => other,
    }
}

/// The garment among the skinned meshes: which one, the scene mesh it is worn on, its UVs.
pub struct GarmentPart {
    pub skinned: usize,
    pub mesh: usize,
    pub uvs: Vec<[f32; 2]>,
}

/// A scene mesh on the GPU: its static part and the skinned meshes it holds.
struct MeshParts {
    static_mesh: Option<GpuMesh>,
    /// Index into `SceneGeometry::lightmaps` (0: none).
    lightmap: usize,
    /// Indices into `SceneGeometry::skinned`.
    skinned: Vec<usize>,
    /// Indices into `SceneGeometry::morphs`.
    morphs: Vec<usize>,
    /// The glTF file it comes from (index into `SceneGeometry::gltf`).
    gltf: Option<usize>,
}

pub struct SceneGeometry {
    meshes: Vec<MeshParts>,
    /// Skinned meshes, and the glTF scene (index into `gltf`) whose animation moves each.
    pub skinned: Vec<SkinnedMesh>,
    skinned_scene: Vec<usize>,
    /// Meshes with morph targets (unskinned glTF nodes, the face rig), which the `morph` pass
    /// blends; their draws read its outputs.
    pub morphs: Vec<morph::MorphMesh>,
    /// Static glTF meshes drawn with their files' materials, per scene mesh.
    pub textured: textured::TexturedMeshes,
    /// The terrain's rock material (`[terrain] rock_material`), an index into
    /// `textured.materials`.
    pub terrain_material: Option<usize>,
    /// The PRT hero's own material (`hero_material`), when it takes one from its file.
    pub hero_material: Option<hero_material::HeroMaterial>,
    /// The garment cut from the `[cloth]` character (a skinned mesh of its own, not one of the
    /// character's parts: PRT, hair and ice see the body only).
    pub garment: Option<GarmentPart>,
    gltf: Vec<GltfScene>,
    /// Index 0: a black texture for draws without a light map; then the scene's, in mesh order.
    lightmaps: Vec<Image>,
    /// The instances, as (mesh index) per instance, for `draws`.
    instance_meshes: Vec<usize>,
    /// The PRT hero mesh's static vertices as uploaded (for its bake), when the scene has one.
    pub hero_static: Option<MeshData>,
    /// Keeps the per-frame joint sampling free of allocations.
    poser: JointPoser,
}

/// The terrain's rock material file, read with its images before anything is uploaded: its
/// path (as the textures' names give it) and contents. A file without a material is an error.
fn terrain_material_file(scene: &Scene) -> Result<Option<(String, GltfScene)>> {
    let Some(path) = scene.terrain.as_ref().and_then(|t| t.rock_material.as_ref()) else { return Ok(None) };
    let g = crate::assets::load_gltf_with(path, &crate::assets::LoadOptions { skip_images: false, ..Default::default() })?;
    if g.materials.is_empty() {
        return Err(crate::error::EngineError::Io { path: path.display().to_string(), reason: "[terrain] rock_material names a glTF file with no material (expected at least one; its first is drawn)".into() });
    }
    Ok(Some((path.display().to_string(), g)))
}

/// The draws of `Blackboard::deformed` buffer `deformed` for `instance`: one per material part
/// where the mesh is drawn with its file's materials (`parts`), else one of all its `indices`.
fn push_deformed(out: &mut Vec<Draw>, parts: &[textured::DeformedPartGpu], (deformed, instance): (usize, usize), indices: vk::Buffer, count: u32) {
    let mut split = parts.iter().filter(|p| p.deformed == deformed).peekable();
    if split.peek().is_none() {
        out.push(Draw { vertices: VertexSource::Deformed(deformed), indices, count, instance, lightmap: 0, own_pass: false, textured: None });
    }
    for p in split {
        let textured = Some(crate::draw::TexturedDraw { vertices: None, material: p.material });
        out.push(Draw { vertices: VertexSource::Deformed(deformed), indices: p.indices.buffer, count: p.index_count, instance, lightmap: 0, own_pass: false, textured });
    }
}

impl SceneGeometry {
    /// Loads every mesh and light map of `scene` and uploads them. Every file is read before
    /// anything is uploaded, so a bad asset leaks nothing; an upload error frees what was made.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let lightmap_data = scene.meshes.iter().filter_map(|m| m.lightmap.as_ref()).map(|p| load_exr_rgb(p)).collect::<std::result::Result<Vec<_>, _>>()?;
        let mut gltf = Vec::new();
        let mut cpu = Vec::new();
        let mut morph_cpu = Vec::new();
        let mut garment = None;
        let mut textured_cpu = Vec::new();
        for (mesh_index, m) in scene.meshes.iter().enumerate() {
            cpu.push(match &m.source {
                MeshSource::Torus(t) => (torus(t.major, t.minor, t.rings, t.sides), None),
                MeshSource::Plane(p) => (crate::mesh::plane(p.size), None),
                MeshSource::Room(r) => (crate::lighting::lightmap::room(r.size, LIGHTMAP_SIZE.0, LIGHTMAP_SIZE.1), None),
                MeshSource::Gltf(p) => {
                    // Images are decoded only for a mesh drawn with the file's materials, and
                    // for the PRT hero with the scene's material if its file has a normal
                    // texture (which is drawn either way).
                    let hero = scene.prt.as_ref().is_some_and(|p| p.hero_mesh == mesh_index);
                    let options = crate::assets::LoadOptions {
                        skip_images: !m.gltf_materials && !hero,
                        images_only_for_normal_textures: hero && !m.gltf_materials,
                        ..Default::default()
                    };
                    let g = crate::assets::load_gltf_with(p, &options)?;
                    let data = if m.gltf_materials {
                        textured_cpu.push((mesh_index, p.display().to_string(), gltf.len(), textured::textured_parts(&g).map_err(|e| in_file(e, p))?));
                        MeshData::default()
                    } else {
                        crate::mesh::from_gltf(&g)
                    };
                    gltf.push(g);
                    (data, Some(gltf.len() - 1))
                }
                MeshSource::Face(_) => (MeshData::default(), None),
            });
            morph_cpu.push(match &m.source {
                MeshSource::Face(f) => vec![face::face_rig(&format!("{}.{}", scene.name, m.name), f.resolution, f.targets)],
                MeshSource::Gltf(_) => {
                    let (g, file) = (gltf.last().expect("just loaded"), format!("{}.{}", scene.name, m.name));
                    let mut all = morph::gltf_morph_meshes(g, &file);
                    all.extend(morph::skinned_morph_meshes(g, &file));
                    all
                }
                _ => Vec::new(),
            });
            if let Some(c) = scene.cloth.as_ref().filter(|c| scene.meshes[c.mesh].name == m.name) {
                let g = garment::cut(gltf.last().expect("the cloth character is glTF"), c.thickness).ok_or_else(|| {
                    crate::error::EngineError::Io { path: scene.path.clone(), reason: format!("[cloth] character {:?} has no skinned mesh with TEXCOORD_0 to cut a garment from", m.name) }
                })?;
                garment = Some((c.mesh, gltf.len() - 1, g));
            }
        }
        let terrain_material = terrain_material_file(scene)?;
        let hero_static = scene.prt.as_ref().map(|p| cpu[p.hero_mesh].0.clone());
        let instance_meshes = scene.instances.iter().map(|i| i.mesh).collect();
        let mut geo = SceneGeometry { meshes: Vec::new(), skinned: Vec::new(), skinned_scene: Vec::new(), morphs: Vec::new(), textured: Default::default(), terrain_material: None, hero_material: None, garment: None, gltf, lightmaps: Vec::new(), instance_meshes, hero_static, poser: JointPoser::default() };
        let uploaded = geo
            .upload_lightmaps(ctx, lightmap_data)
            .and_then(|_| geo.upload(ctx, scene, cpu, morph_cpu))
            .and_then(|_| garment.map_or(Ok(()), |(mesh, g, cut)| geo.upload_garment(ctx, mesh, g, cut)))
            .and_then(|_| textured_cpu.into_iter().try_for_each(|(mesh, file, g, parts)| geo.textured.add(ctx, mesh, &file, &geo.gltf[g], parts, scene.texture_filtering)))
            .and_then(|_| geo.add_skinned_materials(ctx, scene))
            .and_then(|_| geo.add_hero_material(ctx, scene))
            .and_then(|_| {
                if let Some((file, g)) = &terrain_material {
                    geo.terrain_material = Some(geo.textured.add_material(ctx, file, g, 0, scene.texture_filtering)?);
                }
                Ok(())
            });
        match uploaded {
            Ok(()) => Ok(geo),
            Err(e) => {
                geo.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Uploads a black 1×1 texture (index 0, bound for draws without a light map) and the
    /// scene's light maps, in mesh order.
    fn upload_lightmaps(&mut self, ctx: &Context, maps: Vec<RgbImage>) -> Result<()> {
        let texel = |p: [f32; 3]| p.map(|c| half::f16::from_f32(if c.is_finite() { c.clamp(0.0, 65504.0) } else { 0.0 }));
        let black = ImageDesc::new_2d(LIGHTMAP_FORMAT, 1, 1);
        // Named as the graph imports them (`lightmap_<index>`), so captures show one name.
        self.lightmaps.push(Image::upload(ctx, "lightmap_0", &black, &[[half::f16::ZERO; 4]])?);
        for map in &maps {
            let texels: Vec<[half::f16; 4]> = map.data.iter().map(|p| { let [r, g, b] = texel(*p); [r, g, b, half::f16::ONE] }).collect();
            let desc = ImageDesc::new_2d(LIGHTMAP_FORMAT, map.width as u32, map.height as u32);
            let name = format!("lightmap_{}", self.lightmaps.len());
            self.lightmaps.push(Image::upload(ctx, &name, &desc, &texels)?);
        }
        Ok(())
    }

    fn upload(&mut self, ctx: &Context, scene: &Scene, cpu: Vec<(MeshData, Option<usize>)>, morphs: Vec<Vec<morph::MorphMesh>>) -> Result<()> {
        let mut next_lightmap = 1;
        for (((data, g), m), morphs) in cpu.into_iter().zip(&scene.meshes).zip(morphs) {
            let lightmap = if m.lightmap.is_some() { next_lightmap += 1; next_lightmap - 1 } else { 0 };
            let mut parts = MeshParts { static_mesh: None, lightmap, skinned: Vec::new(), morphs: Vec::new(), gltf: g };
            for mut mm in morphs {
                let uploaded = mm.upload(ctx);
                parts.morphs.push(self.morphs.len());
                self.morphs.push(mm);
                if let Err(e) = uploaded {
                    self.meshes.push(parts);
                    return Err(e);
                }
            }
            if let Some(g) = g {
                for mut sk in skinned_meshes(&self.gltf[g]) {
                    let joints = self.gltf[g].skins[sk.skin].joints.len();
                    let uploaded = sk.upload(ctx, joints);
                    parts.skinned.push(self.skinned.len());
                    self.skinned.push(sk);
                    self.skinned_scene.push(g);
                    uploaded?;
                }
            }
            // A skinned mesh's morph targets blend into what its skinned mesh (the same node)
            // skins.
            for &i in &parts.morphs {
                if let Some(node) = self.morphs[i].skin_node {
                    self.morphs[i].skinned = parts.skinned.iter().copied().find(|&k| self.skinned[k].node == Some(node));
                }
            }
            if !data.indices.is_empty() {
                match GpuMesh::upload(ctx, &format!("{}.{}", scene.name, m.name), &data) {
                    Ok(mesh) => parts.static_mesh = Some(mesh),
                    Err(e) => {
                        self.meshes.push(parts);
                        return Err(e);
                    }
                }
            }
            self.meshes.push(parts);
        }
        Ok(())
    }

    /// Splits the skinned and morph-only meshes of each mesh drawn with its file's materials
    /// by material (`textured::DeformedPartGpu`); the PRT hero's stay whole (its own pipeline
    /// draws its file's material), as does the garment.
    fn add_skinned_materials(&mut self, ctx: &Context, scene: &Scene) -> Result<()> {
        let hero = scene.prt.as_ref().map(|p| p.hero_mesh);
        for (mesh, m) in scene.meshes.iter().enumerate().filter(|(i, m)| m.gltf_materials && Some(*i) != hero) {
            let MeshSource::Gltf(path) = &m.source else { continue };
            let file = path.display().to_string();
            for &k in &self.meshes[mesh].skinned {
                let (g, sk) = (&self.gltf[self.skinned_scene[k]], &self.skinned[k]);
                self.textured.add_deformed(ctx, (mesh, k), &file, g, &sk.name, &sk.indices, &sk.materials, scene.texture_filtering)?;
            }
            let Some(g) = self.meshes[mesh].gltf else { continue };
            for &k in self.meshes[mesh].morphs.iter().filter(|&&k| self.morphs[k].skinned.is_none()) {
                let mm = &self.morphs[k];
                let deformed = self.skinned.len() + self.morphs[..k].iter().filter(|m| m.skinned.is_none()).count();
                self.textured.add_deformed(ctx, (mesh, deformed), &file, &self.gltf[g], &mm.name, &mm.indices, &mm.materials, scene.texture_filtering)?;
            }
        }
        Ok(())
    }

    /// Uploads the garment as one more skinned mesh, moved by the glTF scene `g`.
    fn upload_garment(&mut self, ctx: &Context, mesh: usize, g: usize, cut: garment::Garment) -> Result<()> {
        let mut sk = cut.mesh;
        let joints = self.gltf[g].skins[sk.skin].joints.len();
        let uploaded = sk.upload(ctx, joints);
        self.garment = Some(GarmentPart { skinned: self.skinned.len(), mesh, uvs: cut.uvs });
        self.skinned.push(sk);
        self.skinned_scene.push(g);
        uploaded
    }

    /// Writes every skinned mesh's joint matrices at time `t` into in-flight slot `slot`.
    /// Call after that slot's previous frame finished.
    pub fn write_joints(&mut self, slot: usize, t: f64) -> Result<()> {
        for (m, &g) in self.skinned.iter_mut().zip(&self.skinned_scene) {
            m.write_joints(slot, self.poser.pose(&self.gltf[g], m.skin, t))?;
        }
        Ok(())
    }

    /// The light maps, for binding as imported images (index 0 is the black one).
    pub fn lightmaps(&self) -> &[Image] {
        &self.lightmaps
    }

    /// Imports the light maps (read-only; index 0 is the black one), to bind once in
    /// `lightmaps()` order.
    pub fn import_lightmaps(&self, g: &mut FrameGraph) -> Vec<ImageHandle> {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        self.lightmaps.iter().enumerate().map(|(k, img)| g.import_image(&format!("lightmap_{k}"), img.desc.clone(), import)).collect()
    }

    /// What the scene draws: each instance's static part, skinned meshes and morph meshes
    /// (their vertices: `Blackboard::deformed`, skinning's outputs then the morph-only meshes').
    pub fn draws(&self) -> Vec<Draw> {
        let mut out = Vec::new();
        for (instance, &mesh) in self.instance_meshes.iter().enumerate() {
            let parts = &self.meshes[mesh];
            if let Some(m) = &parts.static_mesh {
                out.push(Draw { vertices: VertexSource::Buffer(m.vertices.buffer), indices: m.indices.buffer, count: m.index_count, instance, lightmap: parts.lightmap, own_pass: false, textured: None });
            }
            let deformed_parts = self.textured.deformed_parts.get(mesh).map_or(&[][..], Vec::as_slice);
            for &k in &parts.skinned {
                let s = &self.skinned[k];
                push_deformed(&mut out, deformed_parts, (k, instance), s.index_buffer(), s.indices.len() as u32);
            }
            for &k in parts.morphs.iter().filter(|&&k| self.morphs[k].skinned.is_none()) {
                let m = &self.morphs[k];
                // Morph-only meshes follow the skinned ones in `Blackboard::deformed`, in order.
                let rank = self.morphs[..k].iter().filter(|m| m.skinned.is_none()).count();
                push_deformed(&mut out, deformed_parts, (self.skinned.len() + rank, instance), m.index_buffer(), m.indices.len() as u32);
            }
            for p in self.textured.parts.get(mesh).into_iter().flatten() {
                let textured = Some(crate::draw::TexturedDraw { vertices: Some(p.textured.buffer), material: p.material });
                out.push(Draw { vertices: VertexSource::Buffer(p.plain.buffer), indices: p.indices.buffer, count: p.index_count, instance, lightmap: 0, own_pass: false, textured });
            }
            if let Some(g) = self.garment.as_ref().filter(|g| g.mesh == mesh) {
                let s = &self.skinned[g.skinned];
                out.push(Draw { vertices: VertexSource::Deformed(g.skinned), indices: s.index_buffer(), count: s.indices.len() as u32, instance, lightmap: 0, own_pass: true, textured: None });
            }
        }
        out
    }

    /// Skinned mesh `k`'s joint matrices at time `t` (its animation, as the skinning pass uses).
    pub fn joint_matrices(&self, k: usize, t: f64) -> Vec<Mat4> {
        joint_matrices(&self.gltf[self.skinned_scene[k]], self.skinned[k].skin, t)
    }

    /// The glTF file skinned mesh `k` comes from (as loaded: images not decoded).
    pub fn gltf_of_skinned(&self, k: usize) -> &GltfScene {
        &self.gltf[self.skinned_scene[k]]
    }

    /// The skinned meshes (indices into `skinned`) of scene mesh `mesh`.
    pub fn skinned_of_mesh(&self, mesh: usize) -> &[usize] {
        &self.meshes[mesh].skinned
    }

    /// Frees the meshes and light maps. The GPU must be done with them.
    pub fn destroy(&mut self, ctx: &Context) {
        for m in self.meshes.drain(..) {
            if let Some(s) = m.static_mesh {
                s.destroy(ctx);
            }
        }
        for mut s in self.skinned.drain(..) {
            s.destroy(ctx);
        }
        for mut m in self.morphs.drain(..) {
            m.destroy(ctx);
        }
        self.textured.destroy(ctx);
        for l in self.lightmaps.drain(..) {
            l.destroy(ctx);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{joint_matrices, JointPoser};

    /// The allocation-free poser gives exactly what the allocating reference path gives, on
    /// the skinned glTF files the scenes use, over loops of their animations.
    #[test]
    fn the_joint_poser_matches_joint_matrices_bit_for_bit() {
        let files = ["/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf", "/root/.cache/whiteout/assets/epileptic.glb"];
        let mut checked = 0;
        for f in files {
            let path = std::path::Path::new(f);
            if !path.exists() {
                assert!(std::env::var_os("CI").is_none(), "{f} is missing in CI (ci/setup.sh installs it)");
                continue;
            }
            let opts = crate::assets::LoadOptions { skip_images: true, ..Default::default() };
            let scene = crate::assets::load_gltf_with(path, &opts).unwrap();
            let mut poser = JointPoser::default();
            for skin in 0..scene.skins.len() {
                for k in 0..97 {
                    let t = k as f64 * 0.071 - 0.5;
                    assert_eq!(poser.pose(&scene, skin, t), &joint_matrices(&scene, skin, t)[..], "{f} skin {skin} at t = {t}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 0, "no skinned file to check");
    }
}
