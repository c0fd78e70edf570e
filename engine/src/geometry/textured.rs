//! glTF metallic-roughness materials as the lit passes draw them: a glTF file's static meshes
//! split by material into parts with UVs and tangents (the file's TANGENT, or MikkTSpace
//! tangents from the `mikktspace` crate where it has none), each material's uniform block,
//! and its textures uploaded with GPU-generated mip chains and the samplers the file names.
//! Base colour and emissive textures are sRGB (the hardware decodes them), the others linear.
#![deny(unsafe_code)]
use crate::assets::{Filter, GltfScene, Material, SamplerDesc, TextureRef, Wrap};
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::memory::{Buffer, Image};
use crate::mesh::Vertex;
use crate::scene::TextureFiltering;
use ash::vk;
use glam::{Mat3, Vec3};

/// A textured mesh vertex (56 bytes): position, normal, tangent (w: handedness), the base UV
/// set and the light-map UV set.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TexturedVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub tangent: [f32; 4],
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
}

pub const TEXTURED_STRIDE: u32 = std::mem::size_of::<TexturedVertex>() as u32;

/// Locations 0 (position), 1 (normal), 2 (light-map uv: as the plain layout), 3 (tangent),
/// 4 (base uv).
pub const TEXTURED_ATTRIBUTES: [crate::context::Attribute; 5] = [
    (0, vk::Format::R32G32B32_SFLOAT, 0),
    (1, vk::Format::R32G32B32_SFLOAT, 12),
    (2, vk::Format::R32G32_SFLOAT, 48),
    (3, vk::Format::R32G32B32A32_SFLOAT, 24),
    (4, vk::Format::R32G32_SFLOAT, 40),
];

/// The texture slots of a material, in binding order (bindings 7 to 11).
pub const SLOTS: [&str; 5] = ["base_color", "metallic_roughness", "normal", "occlusion", "emissive"];

/// A material's uniform block (std140, `glsl/include/material.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialBlock {
    pub base_color: [f32; 4],
    /// metallic, roughness, normal scale, occlusion strength.
    pub factors: [f32; 4],
    /// rgb: emissive factor; w: alpha cutoff (0: opaque).
    pub emissive: [f32; 4],
    /// The UV set of each slot (base, metallic-roughness, normal, occlusion; emissive).
    pub uv_set: [[f32; 4]; 2],
    /// Each slot's `KHR_texture_transform` as two rows (a b tx _), (c d ty _).
    pub transform: [[f32; 4]; 10],
}

/// One part of a textured mesh: the triangles of one material.
pub struct TexturedPart {
    /// Index into the file's materials (`None`: glTF's default material).
    pub material: Option<usize>,
    pub vertices: Vec<TexturedVertex>,
    pub indices: Vec<u32>,
}

/// The static nodes of `scene` (no skin, no morph targets) split by material, each vertex in
/// world space (normals by the inverse transpose, tangents by the matrix).
pub fn textured_parts(scene: &GltfScene) -> Result<Vec<TexturedPart>> {
    let mut parts: Vec<TexturedPart> = Vec::new();
    for node in scene.nodes.iter().filter(|n| n.skin.is_none()) {
        let Some(mesh) = node.mesh.filter(|&m| !super::morph::has_morph_targets(scene, m)) else { continue };
        let world = node.world;
        let linear = Mat3::from_mat4(world);
        let normal_matrix = linear.inverse().transpose();
        let flip = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
        for p in &scene.meshes[mesh].primitives {
            let normal_uv = p.material.and_then(|m| scene.materials[m].normal_texture).map(|t| t.uv_set);
            let (vertices, indices) = object_space(p, normal_uv).map_err(|set| EngineError::Io {
                path: format!("mesh {mesh}"),
                reason: format!("material {} has a normal texture on TEXCOORD_{set}, which a primitive of this mesh does not have", p.material.map_or("default".to_string(), |m| m.to_string())),
            })?;
            let part = match parts.iter_mut().position(|q| q.material == p.material) {
                Some(k) => &mut parts[k],
                None => {
                    parts.push(TexturedPart { material: p.material, vertices: Vec::new(), indices: Vec::new() });
                    parts.last_mut().expect("just pushed")
                }
            };
            let base = part.vertices.len() as u32;
            part.vertices.extend(vertices.iter().map(|v| TexturedVertex {
                position: world.transform_point3(Vec3::from(v.position)).to_array(),
                normal: (normal_matrix * Vec3::from(v.normal)).normalize_or_zero().to_array(),
                tangent: (linear * Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2])).normalize_or_zero().extend(v.tangent[3] * flip).to_array(),
                ..*v
            }));
            part.indices.extend(indices.iter().map(|i| base + i));
        }
    }
    for p in &parts {
        if let Some(m) = p.material {
            check_uv_sets(&scene.materials[m], m)?;
        }
    }
    Ok(parts)
}

/// A material's texture references in slot order ([`SLOTS`], bindings 7 to 11).
pub(crate) fn texture_refs(m: &Material) -> [Option<TextureRef>; 5] {
    [m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.occlusion_texture, m.emissive_texture]
}

/// The first texture slot of `m` sampled on a UV set other than TEXCOORD_0 (all that skinned
/// and morphed vertices carry), with its set.
pub(crate) fn slot_off_uv0(m: &Material) -> Option<(&'static str, u32)> {
    texture_refs(m).iter().zip(SLOTS).find_map(|(t, slot)| t.filter(|t| t.uv_set != 0).map(|t| (slot, t.uv_set)))
}

fn check_uv_sets(m: &Material, k: usize) -> Result<()> {
    let refs = texture_refs(m);
    match refs.iter().zip(SLOTS).find(|(t, _)| t.is_some_and(|t| t.uv_set > 1)) {
        Some((t, slot)) => Err(EngineError::Io { path: format!("material {k}"), reason: format!("{slot} texture uses TEXCOORD_{} (expected TEXCOORD_0 or TEXCOORD_1)", t.map_or(0, |t| t.uv_set)) }),
        None => Ok(()),
    }
}

/// A primitive's vertices in object space with tangents: the file's, or MikkTSpace's on the UV
/// set of the normal texture (`normal_uv`; glTF 2.0 §3.7.2.1: tangents come from the texture
/// coordinates "associated with the normal texture"), the triangles then unwelded, one vertex
/// per corner, as the algorithm's output is per corner. Without a normal texture no tangent is
/// read (the normal scale is 0), so the vertices stay welded. A normal texture on a UV set the
/// primitive lacks (or above TEXCOORD_1) is `Err(set)`: there is nothing to build a frame from.
fn object_space(p: &crate::assets::Primitive, normal_uv: Option<u32>) -> std::result::Result<(Vec<TexturedVertex>, Vec<u32>), u32> {
    let uv = |k: usize| p.uv0.as_ref().map_or([0.0; 2], |u| u[k]);
    let uv1 = |k: usize| p.uv1.as_ref().map_or([0.0; 2], |u| u[k]);
    let vertex = |k: usize, tangent: [f32; 4]| TexturedVertex { position: p.positions[k], normal: p.normals[k], tangent, uv0: uv(k), uv1: uv1(k) };
    if let Some(t) = &p.tangents {
        return Ok(((0..p.positions.len()).map(|k| vertex(k, t[k])).collect(), p.indices.clone()));
    }
    let Some(set) = normal_uv else {
        return Ok(((0..p.positions.len()).map(|k| vertex(k, UNUSED_TANGENT)).collect(), p.indices.clone()));
    };
    let uvs = match set {
        0 => p.uv0.as_deref(),
        1 => p.uv1.as_deref(),
        _ => None,
    };
    let uvs = uvs.ok_or(set)?;
    let mut corners = Corners { p, uvs, tangents: vec![UNUSED_TANGENT; p.indices.len()] };
    mikktspace::generate_tangents(&mut corners);
    let vertices = p.indices.iter().enumerate().map(|(c, &i)| vertex(i as usize, corners.tangents[c])).collect();
    Ok((vertices, (0..p.indices.len() as u32).collect()))
}

/// The tangent of vertices whose material has no normal texture (never read: scale 0).
const UNUSED_TANGENT: [f32; 4] = [1.0, 0.0, 0.0, 1.0];

/// A primitive's triangles as `mikktspace` reads them, on UV set `uvs`, collecting per-corner
/// tangents.
struct Corners<'a> {
    p: &'a crate::assets::Primitive,
    uvs: &'a [[f32; 2]],
    tangents: Vec<[f32; 4]>,
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.p.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.positions[self.p.indices[3 * face + vert] as usize]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.normals[self.p.indices[3 * face + vert] as usize]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.p.indices[3 * face + vert] as usize]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.tangents[3 * face + vert] = tangent;
    }
}

/// The uniform block of material `m` (glTF's default material for `None`).
pub fn block(m: Option<&Material>) -> MaterialBlock {
    let Some(m) = m else {
        // glTF 2.0 §3.9.6: the default material is white, fully metallic and fully rough.
        return MaterialBlock { base_color: [1.0; 4], factors: [1.0, 1.0, 0.0, 1.0], transform: identity_transforms(), ..Default::default() };
    };
    let refs = texture_refs(m);
    let mut b = MaterialBlock {
        base_color: m.base_color_factor,
        // Without a normal texture the normal scale is 0: the default texel (128, 128, 255)
        // is not exactly flat (128/255 ≠ ½), so it must not tilt the normal.
        factors: [m.metallic_factor, m.roughness_factor, m.normal_texture.map_or(0.0, |t| t.scale), m.occlusion_texture.map_or(1.0, |t| t.scale)],
        emissive: [m.emissive_factor[0], m.emissive_factor[1], m.emissive_factor[2], m.alpha_cutoff.unwrap_or(0.0)],
        transform: identity_transforms(),
        ..Default::default()
    };
    for (k, t) in refs.iter().enumerate() {
        let Some(t) = t else { continue };
        b.uv_set[k / 4][k % 4] = t.uv_set as f32;
        let [r0, r1] = t.transform.rows();
        b.transform[2 * k] = [r0[0], r0[1], r0[2], 0.0];
        b.transform[2 * k + 1] = [r1[0], r1[1], r1[2], 0.0];
    }
    b
}

fn identity_transforms() -> [[f32; 4]; 10] {
    let mut t = [[0.0; 4]; 10];
    for k in 0..5 {
        t[2 * k] = [1.0, 0.0, 0.0, 0.0];
        t[2 * k + 1] = [0.0, 1.0, 0.0, 0.0];
    }
    t
}

/// What makes two texture slots one texture: the glTF file, its image, the colour space and
/// the sampler (`None` for the defaults, by slot).
#[derive(Clone, Debug, PartialEq)]
enum TextureKey {
    File { file: String, image: usize, srgb: bool, sampler: SamplerDesc },
    Default(usize),
}

/// A texture on the GPU: its image (with mips) and the sampler its glTF sampler asks for.
pub struct Texture {
    key: TextureKey,
    /// Its debug name, as the graph imports it: `texture <glTF file>/<image> (sRGB|linear)`.
    pub name: String,
    pub image: Image,
    pub sampler: vk::Sampler,
}

/// A material on the GPU: its block and, per slot, the index of its texture in
/// `TexturedMeshes::textures` (the defaults where it has none).
pub struct MaterialGpu {
    pub block: Buffer,
    pub textures: [usize; 5],
}

/// One textured part on the GPU: its textured vertices (forward, cube capture) and plain
/// vertices (shadow map), its indices and material.
pub struct PartGpu {
    pub textured: Buffer,
    pub plain: Buffer,
    pub indices: Buffer,
    pub index_count: u32,
    pub material: usize,
}

/// One material's triangles of a skinned or morph-only mesh, drawn from the skinning or morph
/// pass's output (the plain vertex layout, TEXCOORD_0 in its uv slot): its own indices into it.
pub struct DeformedPartGpu {
    /// Its `Blackboard::deformed` buffer (skinned meshes first, then morph-only meshes).
    pub deformed: usize,
    pub indices: Buffer,
    pub index_count: u32,
    pub material: usize,
}

/// Every textured mesh of a scene on the GPU.
#[derive(Default)]
pub struct TexturedMeshes {
    pub textures: Vec<Texture>,
    pub materials: Vec<MaterialGpu>,
    /// Per scene mesh, its parts (empty for meshes drawn with the scene's flat material).
    pub parts: Vec<Vec<PartGpu>>,
    /// Per scene mesh, its skinned meshes' parts by material (see [`DeformedPartGpu`]).
    pub deformed_parts: Vec<Vec<DeformedPartGpu>>,
    /// (file, glTF material) of each of `materials`, so a file's material is made once.
    material_keys: Vec<(String, Option<usize>)>,
    /// The scene's `[materials]` filtering, applied to every sampler.
    filtering: TextureFiltering,
}

/// Texture slots whose colour is sRGB-encoded (base colour, emissive).
const SRGB_SLOT: [bool; 5] = [true, false, false, false, true];
/// The value of a slot with no texture (white; a flat normal).
const DEFAULT_TEXEL: [[u8; 4]; 5] = [[255; 4], [255; 4], [128, 128, 255, 255], [255; 4], [255; 4]];

impl TexturedMeshes {
    /// Uploads the parts of scene mesh `mesh` (file `file`, loaded with its images).
    pub fn add(&mut self, ctx: &Context, mesh: usize, file: &str, scene: &GltfScene, parts: Vec<TexturedPart>, filtering: TextureFiltering) -> Result<()> {
        self.filtering = filtering;
        self.parts.resize_with(self.parts.len().max(mesh + 1), Vec::new);
        for part in parts {
            let material = self.material(ctx, file, scene, part.material)?;
            let name = format!("{file}.material{}", part.material.map_or("_default".into(), |m| m.to_string()));
            let plain: Vec<Vertex> = part.vertices.iter().map(|v| Vertex { position: v.position, normal: v.normal, uv1: v.uv1 }).collect();
            let textured = Buffer::with_data(ctx, &format!("{name}.textured_vertices"), vk::BufferUsageFlags::VERTEX_BUFFER, &part.vertices)?;
            let plain = Buffer::with_data(ctx, &format!("{name}.vertices"), vk::BufferUsageFlags::VERTEX_BUFFER, &plain)?;
            let indices = Buffer::with_data(ctx, &format!("{name}.indices"), vk::BufferUsageFlags::INDEX_BUFFER, &part.indices)?;
            self.parts[mesh].push(PartGpu { textured, plain, indices, index_count: part.indices.len() as u32, material });
        }
        Ok(())
    }

    /// A deformed mesh (`Blackboard::deformed` buffer `deformed`, named `name`, of scene mesh
    /// `mesh`, file `file` loaded with its images; `indices` with each primitive's material
    /// run) split by material. Its vertices carry TEXCOORD_0 only: a texture on another UV set
    /// is an error naming the file.
    #[allow(clippy::too_many_arguments)]
    pub fn add_deformed(&mut self, ctx: &Context, (mesh, deformed): (usize, usize), file: &str, scene: &GltfScene, name: &str, indices: &[u32], runs: &[(Option<usize>, u32, u32)], filtering: TextureFiltering) -> Result<()> {
        self.filtering = filtering;
        self.deformed_parts.resize_with(self.deformed_parts.len().max(mesh + 1), Vec::new);
        for &(m, first, count) in runs {
            if let Some(m) = m {
                if let Some((slot, _)) = slot_off_uv0(&scene.materials[m]) {
                    return Err(EngineError::Io { path: file.into(), reason: format!("mesh {name:?}: material {m}'s {slot} texture uses a UV set other than TEXCOORD_0, which is all skinned and morphed vertices carry") });
                }
            }
            let material = self.material(ctx, file, scene, m)?;
            let run = &indices[first as usize..(first + count) as usize];
            let label = format!("{file}.{name}.material{}", m.map_or("_default".into(), |m| m.to_string()));
            let buffer = Buffer::with_data(ctx, &format!("{label}.indices"), vk::BufferUsageFlags::INDEX_BUFFER, run)?;
            self.deformed_parts[mesh].push(DeformedPartGpu { deformed, indices: buffer, index_count: count, material });
        }
        Ok(())
    }

    /// `file`'s material `m` on its own (the terrain's rock): its index in `materials`.
    pub fn add_material(&mut self, ctx: &Context, file: &str, scene: &GltfScene, m: usize, filtering: TextureFiltering) -> Result<usize> {
        self.filtering = filtering;
        self.material(ctx, file, scene, Some(m))
    }

    /// The index in `materials` of `file`'s material `m`, made on first use.
    fn material(&mut self, ctx: &Context, file: &str, scene: &GltfScene, m: Option<usize>) -> Result<usize> {
        if let Some(k) = self.material_keys.iter().position(|(f, x)| f == file && *x == m) {
            return Ok(k);
        }
        let k = self.make_material(ctx, file, scene, m)?;
        self.material_keys.push((file.to_string(), m));
        Ok(k)
    }

    fn make_material(&mut self, ctx: &Context, file: &str, scene: &GltfScene, m: Option<usize>) -> Result<usize> {
        let mat = m.map(|m| &scene.materials[m]);
        let refs = mat.map_or([None; 5], texture_refs);
        let mut textures = [0usize; 5];
        for (slot, r) in refs.iter().enumerate() {
            textures[slot] = match r {
                Some(t) => self.texture(ctx, file, scene, t, SRGB_SLOT[slot])?,
                None => self.default_texture(ctx, slot)?,
            };
        }
        let b = block(mat);
        let name = format!("{file}.material{}", m.map_or("_default".into(), |m| m.to_string()));
        let block = Buffer::with_data(ctx, &format!("{name}.block"), vk::BufferUsageFlags::UNIFORM_BUFFER, &[b])?;
        self.materials.push(MaterialGpu { block, textures });
        Ok(self.materials.len() - 1)
    }

    fn texture(&mut self, ctx: &Context, file: &str, scene: &GltfScene, t: &TextureRef, srgb: bool) -> Result<usize> {
        let img = scene.images.get(t.image).ok_or_else(|| EngineError::Io { path: file.into(), reason: format!("image {} was not loaded", t.image) })?;
        let key = TextureKey::File { file: file.to_string(), image: t.image, srgb, sampler: t.sampler };
        if let Some(k) = self.textures.iter().position(|x| x.key == key) {
            return Ok(k);
        }
        let stem = std::path::Path::new(file).file_name().map_or(file.into(), |f| f.to_string_lossy().into_owned());
        // Two keys may share a name (one image under two samplers): the graph's names need not
        // be unique, the key is.
        let name = format!("texture {stem}/{} ({})", img.source, if srgb { "sRGB" } else { "linear" });
        let format = if srgb { vk::Format::R8G8B8A8_SRGB } else { vk::Format::R8G8B8A8_UNORM };
        let image = Image::upload_mipmapped(ctx, &name, format, img.width, img.height, &img.rgba8)?;
        let sampler = sampler(ctx, &t.sampler, image.desc.mip_levels, self.filtering)?;
        self.textures.push(Texture { key, name, image, sampler });
        Ok(self.textures.len() - 1)
    }

    fn default_texture(&mut self, ctx: &Context, slot: usize) -> Result<usize> {
        let (key, name) = (TextureKey::Default(slot), format!("texture default {}", SLOTS[slot]));
        if let Some(k) = self.textures.iter().position(|x| x.key == key) {
            return Ok(k);
        }
        let format = if SRGB_SLOT[slot] { vk::Format::R8G8B8A8_SRGB } else { vk::Format::R8G8B8A8_UNORM };
        let image = Image::upload_mipmapped(ctx, &name, format, 1, 1, &DEFAULT_TEXEL[slot])?;
        let sampler = sampler(ctx, &SamplerDesc::default(), 1, self.filtering)?;
        self.textures.push(Texture { key, name, image, sampler });
        Ok(self.textures.len() - 1)
    }

    pub fn destroy(&mut self, ctx: &Context) {
        for t in self.textures.drain(..) {
            ctx.release_sampler(t.sampler);
            t.image.destroy(ctx);
        }
        for m in self.materials.drain(..) {
            m.block.destroy(ctx);
        }
        for p in self.parts.drain(..).flatten() {
            for b in [p.textured, p.plain, p.indices] {
                b.destroy(ctx);
            }
        }
        for p in self.deformed_parts.drain(..).flatten() {
            p.indices.destroy(ctx);
        }
        self.material_keys.clear();
    }
}

/// The sampler a glTF sampler asks for, over `levels` mip levels, with the scene's filtering.
pub fn sampler(ctx: &Context, s: &SamplerDesc, levels: u32, f: TextureFiltering) -> Result<vk::Sampler> {
    let filter = |f: Filter| if f == Filter::Linear { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let mip = if f.mipmaps { s.mipmap } else { None };
    let (mipmap, max_lod) = match mip {
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, levels as f32),
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, levels as f32),
        // No mipmapping: level 0 only (maxLod 0.25, the spec's idiom for GL's non-mipmapped filters).
        None => (vk::SamplerMipmapMode::NEAREST, 0.25),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag))
        .min_filter(filter(s.min))
        .mipmap_mode(mipmap)
        .address_mode_u(wrap(s.wrap_s))
        .address_mode_v(wrap(s.wrap_t))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .mip_lod_bias(f.lod_bias.clamp(-ctx.properties.limits.max_sampler_lod_bias, ctx.properties.limits.max_sampler_lod_bias))
        .max_lod(max_lod);
    ctx.sampler_from(&info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::{NormalSource, Primitive};

    /// A unit quad in z = 0 facing +z whose TEXCOORD_0 runs along y and TEXCOORD_1 along x.
    fn quad() -> Primitive {
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        Primitive {
            uv0: Some(positions.iter().map(|p| [p[1], p[0]]).collect()),
            uv1: Some(positions.iter().map(|p| [p[0], p[1]]).collect()),
            normals: vec![[0.0, 0.0, 1.0]; 4],
            normal_source: NormalSource::File,
            tangents: None,
            joints: None,
            weights: None,
            indices: vec![0, 1, 2, 0, 2, 3],
            indices_generated: false,
            material: None,
            morph_targets: Vec::new(),
            bounds: ([0.0; 3], [1.0, 1.0, 0.0]),
            positions,
        }
    }

    fn tangents_along(normal_uv: u32, axis: [f32; 3]) {
        let (vertices, indices) = object_space(&quad(), Some(normal_uv)).unwrap();
        assert_eq!((vertices.len(), indices.len()), (6, 6), "MikkTSpace's output is per corner");
        for v in &vertices {
            let t = v.tangent;
            let along = t[0] * axis[0] + t[1] * axis[1] + t[2] * axis[2];
            assert!((along - 1.0).abs() < 1e-5, "TEXCOORD_{normal_uv}: tangent {t:?}, expected {axis:?}");
        }
    }

    #[test]
    fn tangents_follow_the_normal_texture_s_uv_set() {
        tangents_along(0, [0.0, 1.0, 0.0]);
        tangents_along(1, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn without_a_normal_texture_the_vertices_stay_welded() {
        let (vertices, indices) = object_space(&quad(), None).unwrap();
        assert_eq!((vertices.len(), indices), (4, quad().indices));
    }

    #[test]
    fn a_normal_texture_on_a_missing_uv_set_is_refused() {
        assert_eq!(object_space(&Primitive { uv1: None, ..quad() }, Some(1)).err(), Some(1));
        assert_eq!(object_space(&quad(), Some(2)).err(), Some(2));
    }
}
