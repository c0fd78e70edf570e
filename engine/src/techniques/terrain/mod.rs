//! Procedural mountains (the seed's environments: expansive, seen from far, from a noise-based
//! height map): the height map (`height`), the chunked mesh with distance-based levels of
//! detail and stitched seams (`mesh`), and the slope-based snow/rock blend with the seed's
//! vertex-colour overrides (`blend`, whose f64 twin the terrain shader follows).
//!
//! The `terrain` pass draws the chunks into the scene colour before `forward` (which then
//! loads the colour and depth): near chunks with the main shader, chunks beyond
//! `background_distance` with the cheaper background shader (no detail normal, one shadow
//! tap). Levels of detail are chosen once, from the first shot's camera.
pub mod blend;
pub mod height;
pub mod mesh;

use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::draw::{ForwardPush, DEPTH_FORMAT, SAMPLES};
use crate::error::Result;
use crate::frame_state::FrameGraph;
use crate::memory::{Buffer, Image};
use crate::scene::{Scene, Terrain};
use crate::seam::{self, Blackboard, Bound, Shared, Technique};
use ash::vk;
use glam::Vec4;
use mesh::{Chunking, Extent, TerrainMesh, TerrainVertex};
use rendergraph::executor::Binding;
use rendergraph::{Access, ImageDesc, ImageImport, PassKind, Stage};

/// The generated normal map's format: n·0.5 + 0.5 in RGBA8.
pub const NORMAL_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

const ATTRIBUTES: [crate::context::Attribute; 5] = [
    (0, vk::Format::R32G32B32_SFLOAT, 0),
    (1, vk::Format::R32G32B32_SFLOAT, 12),
    (2, vk::Format::R32G32B32A32_SFLOAT, 24),
    (3, vk::Format::R32G32_SFLOAT, 40),
    (4, vk::Format::R32G32B32A32_SFLOAT, 48),
];

/// The height map a `[terrain]` block asks for, with its valley carved.
pub fn height_map(t: &Terrain) -> Result<height::HeightMap> {
    let mut map = match &t.heightmap {
        Some(path) => height::load(path)?,
        None => height::generate(&height::NoiseParams { seed: t.seed, octaves: t.octaves as usize, frequency: t.frequency as f64, ridged: t.ridged }, t.samples as usize),
    };
    if t.valley > 0.0 {
        height::carve_valley(&mut map, t.size as f64, t.valley as f64);
    }
    Ok(map)
}

pub fn extent(t: &Terrain) -> Extent {
    Extent { size: t.size as f64, height: t.height as f64, base: t.base as f64 }
}

pub fn blend_params(t: &Terrain) -> blend::BlendParams {
    blend::BlendParams { slope_snow: t.slope_snow as f64, slope_rock: t.slope_rock as f64, snow_line: t.snow_line as f64, snow_fade: t.snow_fade as f64 }
}

/// How sharply convex (the height's Laplacian, per metre) a crest must be to be painted R.
const RIDGE_CURVATURE: f64 = 0.15;

/// The terrain's mesh for a camera at `eye` (x, z): levels by distance, colours by the paint
/// rules (ridges R, cliffs G, low flat ground B).
pub fn build_mesh(t: &Terrain, map: &height::HeightMap, eye: [f64; 2]) -> (TerrainMesh, Chunking) {
    let e = extent(t);
    let c = Chunking::new(map.samples, t.chunk as usize).unwrap_or(Chunking { chunks: 1, chunk_cells: map.samples - 1 });
    let lods = mesh::lods_for(c, e, eye, t.lod_distance as f64);
    let p = blend_params(t);
    let cell = e.size / (map.samples - 1) as f64;
    let paint = |n: [f32; 3], h: f32, at: [usize; 2]| {
        let (i, j) = (at[0] as isize, at[1] as isize);
        let hm = |a: isize, b: isize| map.at(a, b) as f64 * e.height;
        let laplacian = (hm(i + 1, j) + hm(i - 1, j) + hm(i, j + 1) + hm(i, j - 1) - 4.0 * hm(i, j)) / (cell * cell);
        blend::paint_rule(n[1] as f64, h as f64, laplacian, RIDGE_CURVATURE, &p)
    };
    (mesh::build(map, e, c, &lods, &paint), c)
}

/// The normal map: the height map's normal at every sample, n·0.5 + 0.5, 8 bits per channel.
fn normal_texels(map: &height::HeightMap, e: Extent) -> Vec<[u8; 4]> {
    let n = map.samples;
    (0..n * n)
        .map(|k| {
            let (normal, _) = mesh::frame(map, e, k % n, k / n);
            let q = |v: f32| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
            [q(normal[0]), q(normal[1]), q(normal[2]), 255]
        })
        .collect()
}

pub struct TerrainPass {
    main: Pipeline,
    background: Pipeline,
    vertices: Buffer,
    /// Near chunks (main shader) and far chunks (background shader); either may be empty.
    near: Option<(Buffer, u32)>,
    far: Option<(Buffer, u32)>,
    normal_map: Image,
    sampler: vk::Sampler,
    shadow_sampler: vk::Sampler,
    push: ForwardPush,
    shadowed: bool,
    /// The rock is `[terrain] rock_material`'s glTF material (`SceneGeometry::terrain_material`).
    material: bool,
    /// Triangles drawn by each shader (near, far), for benches and tests.
    pub triangles: (u32, u32),
}

impl TerrainPass {
    pub fn new(ctx: &Context, scene: &Scene, t: &Terrain) -> Result<Self> {
        let map = height_map(t)?;
        let camera = lod_eye(scene);
        let (mesh, chunking) = build_mesh(t, &map, camera);
        let (near, far) = split_by_distance(&mesh, chunking, extent(t), camera, t.background_distance as f64);
        let vertices = Buffer::with_data(ctx, "terrain_vertices", vk::BufferUsageFlags::VERTEX_BUFFER, &mesh.vertices)?;
        let index = |name: &str, idx: &[u32]| -> Result<Option<(Buffer, u32)>> {
            if idx.is_empty() {
                return Ok(None);
            }
            Ok(Some((Buffer::with_data(ctx, name, vk::BufferUsageFlags::INDEX_BUFFER, idx)?, idx.len() as u32)))
        };
        let (near, far) = (index("terrain_near_indices", &near)?, index("terrain_far_indices", &far)?);
        let triangles = (near.as_ref().map_or(0, |n| n.1 / 3), far.as_ref().map_or(0, |f| f.1 / 3));
        let desc = ImageDesc::new_2d(NORMAL_FORMAT, map.samples as u32, map.samples as u32);
        let normal_map = Image::upload(ctx, "terrain_normals", &desc, &normal_texels(&map, extent(t)))?;
        let shadowed = scene.shadow.is_some();
        let material = t.rock_material.is_some();
        let (main, background) = pipelines(ctx, crate::color::format(scene.scene_colour), shadowed, material)?;
        let push = ForwardPush {
            model_rows: [Vec4::X, Vec4::Y, Vec4::Z],
            lightmap: Vec4::new(t.slope_snow, t.slope_rock, t.snow_line, t.snow_fade),
            material: Vec4::new(t.height, t.base, 0.6, 0.85),
            // w: the rock material's texture repeats per metre.
            emission: Vec4::new(0.0, 0.0, 0.0, 1.0 / t.material_tile),
        };
        let sampler = ctx.sampler(true)?;
        let shadow_sampler = ctx.shadow_sampler()?;
        Ok(TerrainPass { main, background, vertices, near, far, normal_map, sampler, shadow_sampler, push, shadowed, material, triangles })
    }

    fn import(&self, g: &mut FrameGraph, bb: &mut Blackboard<'_>) -> rendergraph::ImageHandle {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        let image = g.import_image("terrain_normals", self.normal_map.desc.clone(), import);
        bb.binds.push((image.id(), Bound::Image { image: self.normal_map.image, view: self.normal_map.view }));
        image
    }

    /// Adds the `terrain` pass into the MSAA scene colour; leaves the depth for `forward`.
    fn add_pass(&self, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        let normals = self.import(g, bb);
        // The rock material's block and textures (bindings 6–11), imported with every
        // material's textures (`seam::MaterialTextures`).
        let material = match bb.geometry.terrain_material.filter(|_| self.material) {
            Some(k) => {
                bb.import_material_textures(g);
                Some(bb.material_textures.bindings(k))
            }
            None => None,
        };
        let t = bb.targets.colour_and_depth(g, "terrain");
        let mut pass = g.add_pass("terrain", PassKind::Raster);
        pass.color_attachment(t.colour, t.colour_load);
        pass.depth_attachment(t.depth, t.depth_load);
        pass.read_image(&normals, Access::SampledRead(Stage::Fragment));
        if material.is_some() {
            for h in &bb.material_textures.handles {
                pass.read_image(h, Access::SampledRead(Stage::Fragment));
            }
        }
        let shadow = bb.shadow_map.as_ref().filter(|_| self.shadowed).map(|m| {
            pass.read_image(m, Access::SampledRead(Stage::Fragment));
            Binding::Sampled { binding: 1, image: m.id(), sampler: self.shadow_sampler }
        });
        crate::draw::Uniforms::Graph(&bb.frame_constants).declare(&mut pass);
        let base = [Binding::UniformBuffer { binding: 0, buffer: bb.frame_constants.id() }, Binding::Sampled { binding: 3, image: normals.id(), sampler: self.sampler }];
        let draws: Vec<(Pipeline, vk::Buffer, u32)> = [(self.main, &self.near), (self.background, &self.far)].into_iter().filter_map(|(p, r)| r.as_ref().map(|(b, n)| (p, b.buffer, *n))).collect();
        let (vertices, push) = (self.vertices.buffer, self.push);
        pass.record(move |ctx| {
            for (pipeline, indices, count) in &draws {
                ctx.bind_pipeline(pipeline);
                let mut b = [base[0]; 9];
                b[..2].copy_from_slice(&base);
                let mut n = 2;
                for extra in shadow.into_iter().chain(material.into_iter().flatten()) {
                    b[n] = extra;
                    n += 1;
                }
                ctx.push_bindings(pipeline, &b[..n]);
                ctx.push_constants(pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
                ctx.bind_vertex_buffer(vertices);
                ctx.bind_index_buffer(*indices, vk::IndexType::UINT32);
                ctx.draw_indexed(*count, 1);
            }
        });
    }
}

/// Triangles the terrain of `t` draws from a camera at `eye` (x, z): (main shader, background).
pub fn triangle_counts(t: &Terrain, map: &height::HeightMap, eye: [f64; 2]) -> (usize, usize) {
    let (mesh, c) = build_mesh(t, map, eye);
    let (near, far) = split_by_distance(&mesh, c, extent(t), eye, t.background_distance as f64);
    (near.len() / 3, far.len() / 3)
}

/// The eye (x, z) the levels of detail are chosen from: the first shot's camera.
pub fn lod_eye(scene: &Scene) -> [f64; 2] {
    scene.shots.first().and_then(|s| scene.cameras.get(s.camera)).map_or([0.0, 0.0], |c| [c.position[0] as f64, c.position[2] as f64])
}

/// The chunks' triangles split into near (main shader) and far (background shader) by the
/// distance from `eye` (x, z) to each chunk's centre.
fn split_by_distance(mesh: &TerrainMesh, c: Chunking, e: Extent, eye: [f64; 2], far: f64) -> (Vec<u32>, Vec<u32>) {
    let step = e.size / c.chunks as f64;
    let (mut near_idx, mut far_idx) = (Vec::new(), Vec::new());
    for (k, tris) in mesh.chunks.iter().enumerate() {
        let centre = [((k % c.chunks) as f64 + 0.5) * step - 0.5 * e.size, ((k / c.chunks) as f64 + 0.5) * step - 0.5 * e.size];
        let d = ((centre[0] - eye[0]).powi(2) + (centre[1] - eye[1]).powi(2)).sqrt();
        if d > far { &mut far_idx } else { &mut near_idx }.extend_from_slice(tris);
    }
    (near_idx, far_idx)
}

/// The main and background pipelines (each with the shadow map when the scene has a light,
/// and the rock's glTF material's block and textures when it has one).
fn pipelines(ctx: &Context, format: vk::Format, shadowed: bool, material: bool) -> Result<(Pipeline, Pipeline)> {
    let sampled = |binding| SlotDesc { binding, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT };
    let mut slots = vec![SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT }, sampled(3)];
    if shadowed {
        slots.push(sampled(1));
    }
    if material {
        slots.extend(crate::seam::material_textures::slots(vk::ShaderStageFlags::FRAGMENT));
    }
    let vert = whiteout_spirv::get("terrain/terrain.vert")?;
    let formats = [format];
    let make = |name: &str, background: bool| -> Result<Pipeline> {
        let mut defines = Vec::new();
        if shadowed {
            defines.push(("SHADOW", "1"));
        }
        if background {
            defines.push(("BACKGROUND", "1"));
        }
        if material {
            defines.push(("MATERIAL", "1"));
        }
        let frag = ctx.compile_shader("terrain/terrain.frag", &defines)?;
        let desc = GraphicsDesc {
            color_formats: &formats,
            depth_format: Some(DEPTH_FORMAT),
            samples: SAMPLES,
            vertex_stride: std::mem::size_of::<TerrainVertex>() as u32,
            attributes: &ATTRIBUTES,
            slots: &slots,
            push_constant_bytes: std::mem::size_of::<ForwardPush>() as u32,
            depth_test: true,
            depth_write: true,
            cull: vk::CullModeFlags::BACK,
            ..GraphicsDesc::new(vert, &frag)
        };
        ctx.graphics_pipeline(name, &desc)
    };
    let main = make("terrain.main", false)?;
    match make("terrain.background", true) {
        Ok(b) => Ok((main, b)),
        Err(e) => {
            ctx.release_pipeline(&main);
            Err(e)
        }
    }
}

/// The terrain as a technique: at [`seam::Stage::SceneColour`], before `forward`.
impl Technique for TerrainPass {
    fn name(&self) -> &'static str {
        "terrain"
    }

    fn slots(&self) -> Vec<seam::SlotUse> {
        vec![seam::SlotUse::new(seam::Stage::SceneColour, seam::Slot::ShadowMap, seam::Use::ReadIfAny)]
    }

    fn add_passes(&self, stage: seam::Stage, g: &mut FrameGraph, bb: &mut Blackboard<'_>) {
        if stage == seam::Stage::SceneColour {
            self.add_pass(g, bb);
        }
    }

    fn destroy(self: Box<Self>, ctx: &Context) {
        let t = *self;
        ctx.release_pipeline(&t.main);
        ctx.release_pipeline(&t.background);
        ctx.release_sampler(t.sampler);
        ctx.release_sampler(t.shadow_sampler);
        t.vertices.destroy(ctx);
        for (b, _) in [t.near, t.far].into_iter().flatten() {
            b.destroy(ctx);
        }
        t.normal_map.destroy(ctx);
    }
}

/// Registered in `techniques::REGISTRY`: when the scene has a `[terrain]`.
pub fn make(ctx: &Context, s: &Shared<'_>) -> Result<Option<Box<dyn Technique>>> {
    let Some(t) = &s.scene.terrain else { return Ok(None) };
    Ok(Some(Box::new(TerrainPass::new(ctx, s.scene, t)?)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in terrain's paint: how much of it each rule paints (printed), and that every
    /// rule paints some of it and none paints most of it (a threshold that paints everything
    /// would hide the slope blend).
    #[test]
    fn the_paint_rules_paint_a_part_of_the_mountains_each() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/terrain.toml");
        let scene = crate::scene::Scene::load(&path).unwrap();
        let t = scene.terrain.as_ref().unwrap();
        let map = height_map(t).unwrap();
        let (mesh, _) = build_mesh(t, &map, [0.0, 0.0]);
        let n = mesh.vertices.len() as f64;
        let share = |c: usize| mesh.vertices.iter().filter(|v| v.color[c] > 0.5).count() as f64 / n;
        let (r, g, b) = (share(0), share(1), share(2));
        println!("painted: R {r:.3}, G {g:.3}, B {b:.3}");
        for (name, s) in [("R", r), ("G", g), ("B", b)] {
            assert!(s > 0.005 && s < 0.5, "{name} paints {s:.3} of the vertices");
        }
    }
}
