//! The PRT hero's own glTF textures: its normal texture (band 1 is rotated per pixel to its
//! normals instead of the procedural bump's) and, when the scene leaves the hero's material to
//! the file (no `albedo`/`roughness`), its base colour texture and factor. Both are sampled on
//! TEXCOORD_0, which skinned vertices carry in their uv slot; a hero with a static part (its
//! vertices carry the light-map UV set) has neither.
use crate::assets::TextureRef;
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::geometry::SceneGeometry;
use crate::memory::Image;
use crate::scene::{MeshSource, Prt, Scene};
use ash::vk;

/// A texture uploaded with its mips and its glTF sampler.
pub struct HeroTexture {
    pub image: Image,
    pub sampler: vk::Sampler,
}

#[derive(Default)]
pub struct HeroTextures {
    pub normal: Option<HeroTexture>,
    /// The base colour texture (sRGB) and the material's linear base colour factor.
    pub base_color: Option<(HeroTexture, [f32; 3])>,
}

impl HeroTextures {
    /// Loads the first normal and base colour textures among the materials of the hero's skinned
    /// primitives. The file as the geometry loaded it says whether there are any; only then is
    /// it read again, with its images. Nothing on the null device.
    pub fn load(ctx: &Context, scene: &Scene, prt: &Prt, geometry: &SceneGeometry) -> Result<Self> {
        let MeshSource::Gltf(path) = &scene.meshes[prt.hero_mesh].source else { return Ok(Self::default()) };
        let static_part = geometry.hero_static.as_ref().is_some_and(|d| !d.indices.is_empty());
        let Some(&k) = geometry.skinned_of_mesh(prt.hero_mesh).first().filter(|_| !static_part && !ctx.is_null()) else { return Ok(Self::default()) };
        let g = geometry.gltf_of_skinned(k);
        let materials: Vec<&crate::assets::Material> = g.nodes.iter().filter(|n| n.skin.is_some()).filter_map(|n| n.mesh).flat_map(|m| g.meshes[m].primitives.iter().filter_map(|p| p.material)).map(|m| &g.materials[m]).collect();
        let normal = materials.iter().find_map(|m| m.normal_texture);
        let file_material = scene.meshes[prt.hero_mesh].gltf_materials;
        let base = materials.iter().find(|m| m.base_color_texture.is_some()).filter(|_| file_material).map(|m| (m.base_color_texture.unwrap(), m.base_color_factor));
        if normal.is_none() && base.is_none() {
            return Ok(Self::default());
        }
        for t in normal.iter().chain(base.as_ref().map(|(t, _)| t)) {
            check_uv(path, t)?;
        }
        let images = crate::assets::load_gltf_with(path, &crate::assets::LoadOptions { skip_images: false, ..Default::default() })?;
        let upload = |name: &str, t: &TextureRef, format: vk::Format| -> Result<HeroTexture> {
            let img = &images.images[t.image];
            let image = Image::upload_mipmapped(ctx, name, format, img.width, img.height, &img.rgba8)?;
            let sampler = crate::geometry::textured::sampler(ctx, &t.sampler, image.desc.mip_levels, scene.texture_filtering)?;
            Ok(HeroTexture { image, sampler })
        };
        let normal = normal.map(|t| upload("prt_hero_normal_map", &t, vk::Format::R8G8B8A8_UNORM)).transpose()?;
        let base_color = base.map(|(t, f)| upload("prt_hero_base_color", &t, vk::Format::R8G8B8A8_SRGB).map(|h| (h, [f[0], f[1], f[2]]))).transpose()?;
        Ok(HeroTextures { normal, base_color })
    }

    pub fn destroy(self, ctx: &Context) {
        for t in self.normal.into_iter().chain(self.base_color.map(|(t, _)| t)) {
            ctx.release_sampler(t.sampler);
            t.image.destroy(ctx);
        }
    }
}

/// The hero samples its textures on TEXCOORD_0 as they are: another UV set or a
/// `KHR_texture_transform` is one clear error rather than a wrong picture.
fn check_uv(path: &std::path::Path, t: &TextureRef) -> Result<()> {
    if t.uv_set != 0 || t.transform != crate::assets::TexTransform::default() {
        return Err(EngineError::Io { path: path.display().to_string(), reason: "the PRT hero samples its textures on TEXCOORD_0 without KHR_texture_transform; this texture asks for another UV set or a transform".into() });
    }
    Ok(())
}
