//! glTF materials (the metallic-roughness core) and their images, decoded to RGBA8.
//!
//! Images are decoded with the `image` crate. PNG is enabled by this workspace and JPEG by the
//! `gltf` crate's own `image` dependency (same `image` version, so the features unify); other
//! formats (KTX2, WebP) fail with a clear "cannot decode" error naming the image.

use super::gltf_file::{resolve_uri, GltfFile};
use super::error::{AssetError, ErrorKind};

/// A texture slot: which image it samples and with which UV set (0 = `uv0`, 1 = `uv1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`super::GltfScene::images`].
    pub image: usize,
    pub uv_set: u32,
    /// `normalTexture.scale`, or `occlusionTexture.strength`; 1 elsewhere.
    pub scale: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    /// Linear RGBA multiplier.
    pub base_color_factor: [f32; 4],
    pub base_color_texture: Option<TextureRef>,
    pub metallic_factor: f32,
    pub roughness_factor: f32,
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub occlusion_texture: Option<TextureRef>,
    pub emissive_factor: [f32; 3],
    pub emissive_texture: Option<TextureRef>,
    pub double_sided: bool,
    /// `Some(cutoff)` for alphaMode MASK.
    pub alpha_cutoff: Option<f32>,
    /// alphaMode BLEND.
    pub blend: bool,
}

/// A decoded image, RGBA8, row-major, top row first (as stored in PNG/JPEG).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: Option<String>,
    /// The file name or `data:` / `bufferView N`, for messages.
    pub source: String,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

fn tex(info: Option<gltf::texture::Info>) -> Option<TextureRef> {
    let info = info?;
    Some(TextureRef {
        image: info.texture().source().index(),
        uv_set: info.tex_coord(),
        scale: 1.0,
    })
}

pub(crate) fn load_materials(doc: &gltf::Document) -> Vec<Material> {
    doc.materials()
        .map(|m| {
            let pbr = m.pbr_metallic_roughness();
            Material {
                name: m.name().map(str::to_string),
                base_color_factor: pbr.base_color_factor(),
                base_color_texture: tex(pbr.base_color_texture()),
                metallic_factor: pbr.metallic_factor(),
                roughness_factor: pbr.roughness_factor(),
                metallic_roughness_texture: tex(pbr.metallic_roughness_texture()),
                normal_texture: m.normal_texture().map(|n| TextureRef {
                    image: n.texture().source().index(),
                    uv_set: n.tex_coord(),
                    scale: n.scale(),
                }),
                occlusion_texture: m.occlusion_texture().map(|o| TextureRef {
                    image: o.texture().source().index(),
                    uv_set: o.tex_coord(),
                    scale: o.strength(),
                }),
                emissive_factor: m.emissive_factor(),
                emissive_texture: tex(m.emissive_texture()),
                double_sided: m.double_sided(),
                alpha_cutoff: match m.alpha_mode() {
                    gltf::material::AlphaMode::Mask => Some(m.alpha_cutoff().unwrap_or(0.5)),
                    _ => None,
                },
                blend: m.alpha_mode() == gltf::material::AlphaMode::Blend,
            }
        })
        .collect()
}

pub(crate) fn load_images(file: &GltfFile) -> Result<Vec<Image>, AssetError> {
    file.doc
        .images()
        .map(|img| load_image(file, &img).map_err(|e| e.within(format!("image {}", img.index()))))
        .collect()
}

fn load_image(file: &GltfFile, img: &gltf::Image) -> Result<Image, AssetError> {
    let (bytes, source) = match img.source() {
        gltf::image::Source::Uri { uri, .. } => {
            let src = if uri.starts_with("data:") {
                "data: URI".to_string()
            } else {
                uri.to_string()
            };
            (resolve_uri(&file.path, uri)?, src)
        }
        gltf::image::Source::View { view, .. } => {
            let b = view.buffer().index();
            let data = &file.buffers[b];
            let range = view.offset()..view.offset().saturating_add(view.length());
            let bytes = data.get(range.clone()).ok_or_else(|| {
                file.err(
                    ErrorKind::Invalid,
                    format!(
                        "buffer view {} spans bytes {range:?} of buffer {b}, which has {}",
                        view.index(),
                        data.len()
                    ),
                )
            })?;
            (bytes.to_vec(), format!("bufferView {}", view.index()))
        }
    };
    let decoded = super::error::guard(&file.path, "image decoder", || {
        image::load_from_memory(&bytes)
            .map_err(|e| file.err(ErrorKind::Decode, format!("cannot decode {source}: {e}")))
    })?;
    let rgba = decoded.to_rgba8();
    Ok(Image {
        name: img.name().map(str::to_string),
        source,
        width: rgba.width(),
        height: rgba.height(),
        rgba8: rgba.into_raw(),
    })
}
