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
    /// The UV set, after `KHR_texture_transform`'s `texCoord` override.
    pub uv_set: u32,
    /// `normalTexture.scale`, or `occlusionTexture.strength`; 1 elsewhere.
    pub scale: f32,
    /// `KHR_texture_transform` (identity without it).
    pub transform: TexTransform,
    /// The texture's sampler (glTF defaults where it names none).
    pub sampler: SamplerDesc,
}

/// `KHR_texture_transform`: uv' = T(offset) · R(rotation) · S(scale) · uv, with R rotating
/// counter-clockwise in UV space as the extension defines ([cos, sin; −sin, cos]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexTransform {
    pub offset: [f32; 2],
    pub rotation: f32,
    pub scale: [f32; 2],
}

impl Default for TexTransform {
    fn default() -> Self {
        TexTransform { offset: [0.0; 2], rotation: 0.0, scale: [1.0; 2] }
    }
}

impl TexTransform {
    /// The 2×3 matrix (rows) taking uv to uv'.
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        let [sx, sy] = self.scale;
        [[c * sx, s * sy, self.offset[0]], [-s * sx, c * sy, self.offset[1]]]
    }
}

/// Texture filtering as glTF names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Linear,
}

/// Texture addressing as glTF names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// A glTF sampler: magnification and minification filters, the filter between mip levels
/// (`None`: no mipmapping, level 0 only) and the wrap modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerDesc {
    pub mag: Filter,
    pub min: Filter,
    pub mipmap: Option<Filter>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Default for SamplerDesc {
    /// What glTF leaves to the implementation when a texture names no sampler: linear,
    /// trilinear mipmaps, repeat.
    fn default() -> Self {
        SamplerDesc { mag: Filter::Linear, min: Filter::Linear, mipmap: Some(Filter::Linear), wrap_s: Wrap::Repeat, wrap_t: Wrap::Repeat }
    }
}

fn sampler_of(t: &gltf::Texture) -> SamplerDesc {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let s = t.sampler();
    let d = SamplerDesc::default();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        Some(MagFilter::Linear) => Filter::Linear,
        None => d.mag,
    };
    let (min, mipmap) = match s.min_filter() {
        None => (d.min, d.mipmap),
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
    };
    SamplerDesc { mag, min, mipmap, wrap_s: wrap(s.wrap_s()), wrap_t: wrap(s.wrap_t()) }
}

fn reference(texture: gltf::Texture, tex_coord: u32, scale: f32, transform: Option<gltf::texture::TextureTransform>) -> TextureRef {
    let (transform, uv_set) = match transform {
        Some(t) => (TexTransform { offset: t.offset(), rotation: t.rotation(), scale: t.scale() }, t.tex_coord().unwrap_or(tex_coord)),
        None => (TexTransform::default(), tex_coord),
    };
    TextureRef { image: texture.source().index(), uv_set, scale, transform, sampler: sampler_of(&texture) }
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

/// A normal or occlusion texture, whose `KHR_texture_transform` the `gltf` crate leaves as
/// JSON: read here by the extension's schema (offset, rotation, scale, texCoord).
fn reference_json(texture: gltf::Texture, tex_coord: u32, scale: f32, ext: Option<&gltf::json::Value>) -> TextureRef {
    let mut r = reference(texture, tex_coord, scale, None);
    if let Some(e) = ext {
        let pair = |k: &str, d: [f32; 2]| e.get(k).and_then(|v| v.as_array()).filter(|a| a.len() == 2).map_or(d, |a| [a[0].as_f64().unwrap_or(d[0] as f64) as f32, a[1].as_f64().unwrap_or(d[1] as f64) as f32]);
        r.transform = TexTransform { offset: pair("offset", [0.0; 2]), rotation: e.get("rotation").and_then(|v| v.as_f64()).unwrap_or(0.0) as f32, scale: pair("scale", [1.0; 2]) };
        if let Some(t) = e.get("texCoord").and_then(|v| v.as_u64()) {
            r.uv_set = t as u32;
        }
    }
    r
}

fn tex(info: Option<gltf::texture::Info>) -> Option<TextureRef> {
    let info = info?;
    Some(reference(info.texture(), info.tex_coord(), 1.0, info.texture_transform()))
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
                normal_texture: m.normal_texture().map(|n| reference_json(n.texture(), n.tex_coord(), n.scale(), n.extension_value("KHR_texture_transform"))),
                occlusion_texture: m.occlusion_texture().map(|o| reference_json(o.texture(), o.tex_coord(), o.strength(), o.extension_value("KHR_texture_transform"))),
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
