//! The PRT hero's own glTF material: its normal texture (band 1 is rotated per pixel to its
//! normals instead of the procedural bump's) and, when the scene leaves the hero's material to
//! the file (no `albedo`/`roughness`), the file's metallic-roughness material — base colour,
//! metallic and roughness factors and textures, occlusion (on the PRT and reflected light, by
//! its strength) and emissive — as a uniform block (`prt_lit.frag`'s `HeroMaterial`) and
//! textures. All are sampled on TEXCOORD_0, which skinned vertices carry in their uv slot; a
//! hero with a static part (its vertices carry the light-map UV set) has none of them.
use crate::assets::{Material, TextureRef};
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::geometry::SceneGeometry;
use crate::memory::{Buffer, Image};
use crate::scene::{MeshSource, Prt, Scene};
use ash::vk;
use glam::Vec4;

/// A texture uploaded with its mips and its glTF sampler.
pub struct HeroTexture {
    pub image: Image,
    pub sampler: vk::Sampler,
}

/// `prt_lit.frag`'s `HeroMaterial` block (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialBlock {
    /// Linear RGB base colour factor (w unused).
    pub base_color: Vec4,
    /// metallic, roughness, (unused), occlusion strength.
    pub factors: Vec4,
    /// RGB emissive factor (w unused).
    pub emissive: Vec4,
}

impl MaterialBlock {
    pub fn of(m: &Material) -> Self {
        let f = m.base_color_factor;
        let strength = m.occlusion_texture.as_ref().map_or(1.0, |t| t.scale);
        MaterialBlock {
            base_color: Vec4::new(f[0], f[1], f[2], 1.0),
            factors: Vec4::new(m.metallic_factor, m.roughness_factor, 0.0, strength),
            emissive: Vec4::new(m.emissive_factor[0], m.emissive_factor[1], m.emissive_factor[2], 0.0),
        }
    }
}

/// The texture slots of the file's material: its define in `prt_lit.frag`, its binding, its
/// format and the name the graph imports it under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    BaseColor,
    MetallicRoughness,
    Occlusion,
    Emissive,
}

impl Slot {
    pub const ALL: [Slot; 4] = [Slot::BaseColor, Slot::MetallicRoughness, Slot::Occlusion, Slot::Emissive];

    pub fn define(self) -> &'static str {
        match self {
            Slot::BaseColor => "BASE_COLOR",
            Slot::MetallicRoughness => "METALLIC_ROUGHNESS",
            Slot::Occlusion => "OCCLUSION",
            Slot::Emissive => "EMISSIVE",
        }
    }

    pub fn binding(self) -> u32 {
        match self {
            Slot::BaseColor => 8,
            Slot::MetallicRoughness => 9,
            Slot::Occlusion => 10,
            Slot::Emissive => 11,
        }
    }

    /// Base colour and emissive are sRGB (decoded by the sampler); the others linear.
    fn format(self) -> vk::Format {
        match self {
            Slot::BaseColor | Slot::Emissive => vk::Format::R8G8B8A8_SRGB,
            Slot::MetallicRoughness | Slot::Occlusion => vk::Format::R8G8B8A8_UNORM,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Slot::BaseColor => "prt_hero_base_color",
            Slot::MetallicRoughness => "prt_hero_metallic_roughness",
            Slot::Occlusion => "prt_hero_occlusion",
            Slot::Emissive => "prt_hero_emissive",
        }
    }

    fn texture(self, m: &Material) -> Option<TextureRef> {
        match self {
            Slot::BaseColor => m.base_color_texture,
            Slot::MetallicRoughness => m.metallic_roughness_texture,
            Slot::Occlusion => m.occlusion_texture,
            Slot::Emissive => m.emissive_texture,
        }
    }
}

/// The binding of `prt_lit.frag`'s `HeroMaterial` block.
pub const MATERIAL_BINDING: u32 = 12;

/// The file's material as the hero draws it.
pub struct FileMaterial {
    pub block: MaterialBlock,
    /// The block, host-visible (bound as an external uniform buffer).
    pub buffer: Buffer,
    pub textures: Vec<(Slot, HeroTexture)>,
}

#[derive(Default)]
pub struct HeroTextures {
    pub normal: Option<HeroTexture>,
    /// The normal texture's `scale` (its tangent-space x and y are multiplied by it).
    pub normal_scale: f32,
    pub file: Option<FileMaterial>,
}

/// The materials of the hero's skinned primitives, in file order (repeats kept).
fn hero_materials<'a>(g: &'a crate::assets::GltfScene) -> Vec<(usize, &'a Material)> {
    g.nodes.iter().filter(|n| n.skin.is_some()).filter_map(|n| n.mesh).flat_map(|m| g.meshes[m].primitives.iter().filter_map(|p| p.material)).map(|m| (m, &g.materials[m])).collect()
}

impl HeroTextures {
    /// Loads the hero's normal texture (the first among its skinned primitives' materials) and,
    /// when the scene leaves the material to the file, that material. The file as the geometry
    /// loaded it says whether there are textures; only then is it read again, with its images.
    /// Nothing on the null device.
    pub fn load(ctx: &Context, scene: &Scene, prt: &Prt, geometry: &SceneGeometry) -> Result<Self> {
        let MeshSource::Gltf(path) = &scene.meshes[prt.hero_mesh].source else { return Ok(Self::default()) };
        let static_part = geometry.hero_static.as_ref().is_some_and(|d| !d.indices.is_empty());
        let Some(&k) = geometry.skinned_of_mesh(prt.hero_mesh).first().filter(|_| !static_part && !ctx.is_null()) else { return Ok(Self::default()) };
        let g = geometry.gltf_of_skinned(k);
        let materials = hero_materials(g);
        let normal = materials.iter().find_map(|(_, m)| m.normal_texture);
        let file = if scene.meshes[prt.hero_mesh].gltf_materials { one_material(path, &materials)? } else { None };
        let slots: Vec<(Slot, TextureRef)> = file.iter().flat_map(|m| Slot::ALL.iter().filter_map(|s| s.texture(m).map(|t| (*s, t)))).collect();
        for t in normal.iter().chain(slots.iter().map(|(_, t)| t)) {
            check_uv(path, t)?;
        }
        let images = if normal.is_some() || !slots.is_empty() { Some(crate::assets::load_gltf_with(path, &crate::assets::LoadOptions { skip_images: false, ..Default::default() })?) } else { None };
        let upload = |name: &str, t: &TextureRef, format: vk::Format| -> Result<HeroTexture> {
            let img = &images.as_ref().expect("images are loaded when a texture is named").images[t.image];
            let image = Image::upload_mipmapped(ctx, name, format, img.width, img.height, &img.rgba8)?;
            let sampler = match crate::geometry::textured::sampler(ctx, &t.sampler, image.desc.mip_levels, scene.texture_filtering) {
                Ok(s) => s,
                Err(e) => {
                    image.destroy(ctx);
                    return Err(e);
                }
            };
            Ok(HeroTexture { image, sampler })
        };
        let mut out = HeroTextures::default();
        // Built up in `out`, so a failure part-way frees what was made.
        let result = (|| -> Result<()> {
            out.normal = normal.map(|t| upload("prt_hero_normal_map", &t, vk::Format::R8G8B8A8_UNORM)).transpose()?;
            out.normal_scale = normal.map_or(1.0, |t| t.scale);
            if let Some(m) = file {
                let block = MaterialBlock::of(m);
                let buffer = Buffer::with_data(ctx, "prt_hero_material", vk::BufferUsageFlags::UNIFORM_BUFFER, &[block])?;
                out.file = Some(FileMaterial { block, buffer, textures: Vec::new() });
                for (slot, t) in &slots {
                    let tex = upload(slot.name(), t, slot.format())?;
                    out.file.as_mut().expect("set above").textures.push((*slot, tex));
                }
            }
            Ok(())
        })();
        match result {
            Ok(()) => Ok(out),
            Err(e) => {
                out.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Whether the file's material has a texture in `slot`.
    pub fn has(&self, slot: Slot) -> bool {
        self.file.as_ref().is_some_and(|f| f.textures.iter().any(|(s, _)| *s == slot))
    }

    pub fn destroy(self, ctx: &Context) {
        let file = self.file.map(|f| {
            f.buffer.destroy(ctx);
            f.textures.into_iter().map(|(_, t)| t)
        });
        for t in self.normal.into_iter().chain(file.into_iter().flatten()) {
            ctx.release_sampler(t.sampler);
            t.image.destroy(ctx);
        }
    }
}

/// The one material the hero draws with: none when its skinned primitives name none (the
/// scene's defaults apply); more than one is an error, since one pipeline and one block draw
/// every part of the hero.
fn one_material<'a>(path: &std::path::Path, materials: &[(usize, &'a Material)]) -> Result<Option<&'a Material>> {
    let mut distinct: Vec<usize> = materials.iter().map(|(i, _)| *i).collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() > 1 {
        let list: Vec<String> = distinct.iter().map(|i| i.to_string()).collect();
        return Err(EngineError::Io {
            path: path.display().to_string(),
            reason: format!("the PRT hero draws one material, and its skinned primitives use materials {}; give the hero mesh an `albedo` to draw the scene's material instead", list.join(", ")),
        });
    }
    Ok(materials.first().map(|(_, m)| *m))
}

/// The hero samples its textures on TEXCOORD_0 as they are: another UV set or a
/// `KHR_texture_transform` is one clear error rather than a wrong picture.
fn check_uv(path: &std::path::Path, t: &TextureRef) -> Result<()> {
    if t.uv_set != 0 || t.transform != crate::assets::TexTransform::default() {
        return Err(EngineError::Io { path: path.display().to_string(), reason: "the PRT hero samples its textures on TEXCOORD_0 without KHR_texture_transform; this texture asks for another UV set or a transform".into() });
    }
    Ok(())
}
