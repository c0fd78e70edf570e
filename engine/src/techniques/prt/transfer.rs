//! PRT shading of the hero: its baked transfer vectors (`bake`, cached as a `.prt` file and
//! re-baked when stale), rotated every frame into world space by `prt_transfer` (skinned
//! vertices by their orthonormalised bone blend, then the instance's rotation), and dotted with
//! the frame's SH lighting by the hero's vertex shader (`prt/prt_lit.*`).
//!
//! f64 twins: [`world_transfer_f64`] (the compute pass) and [`exit_radiance_f64`] (the dot
//! product and clamp of the shaders).
use crate::frame_state::FrameGraph;
use super::bake::{load_or_bake, BakeSettings, PrtBake, PrtMesh, PrtSource};
use crate::context::{Context, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::memory::Buffer;
use crate::scene::{Prt, Scene};
use crate::geometry::SceneGeometry;
use crate::sh::rotate::{orthonormalize, sh_rotation, Mat3};
use crate::sh::window::RingingWindow;
use ash::vk;
use glam::{Mat3 as GMat3, Vec4};
use rendergraph::executor::Binding;
use rendergraph::{Access, BufferDesc, BufferHandle, PassKind, Stage};
use std::path::PathBuf;

/// Floats per vertex of the world-transfer buffer: 16 transfer (zero-padded) + 4 visibility.
pub const WORLD_FLOATS: usize = 20;

#[repr(C)]
#[derive(Clone, Copy)]
struct TransferPush {
    instance_rows: [Vec4; 3],
    window: Vec4,
    count: u32,
    order: u32,
    skinned: u32,
}

/// One drawn part of the hero: a skinned mesh (index into `Forward::skinned`) or its static
/// mesh, with its slice of the bake.
pub struct HeroPart {
    pub skinned: Option<usize>,
    pub vertex_count: u32,
    baked: Buffer,
}

pub struct PrtHero {
    pub prt: Prt,
    pub parts: Vec<HeroPart>,
    transfer: Pipeline,
    /// The hero's forward pipeline (`prt/prt_lit.*`).
    pub lit: Pipeline,
    pub atlas_sampler: vk::Sampler,
    /// The index of the sky's sun among the forward pass's lights (it is in the SH instead).
    pub sun_light: Option<usize>,
    /// Why the bake was (re)made, or `None` when the cached file was used.
    pub baked_because: Option<String>,
    /// The hero's own glTF material (`geometry::hero_material`), when it takes one.
    pub material: Option<crate::geometry::hero_material::HeroMaterial>,
}

/// The process's own cache root, set once by [`set_cache_root`].
static CACHE_ROOT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Puts this process's PRT cache under `root` instead of `$WHITEOUT_CACHE` (tests keep their
/// bakes apart from a user's cache this way, without touching the environment of threads
/// that may be reading it). The first call wins; returns whether `root` is the one in use.
pub fn set_cache_root(root: PathBuf) -> bool {
    CACHE_ROOT.get_or_init(|| root.clone()) == &root
}

/// Where a scene's bake is cached: `$WHITEOUT_CACHE/prt/` (default `~/.cache/whiteout/prt/`),
/// or under [`set_cache_root`]'s root. The file's header names the baker version, so a cache
/// from another baker is re-baked (`bake::load_or_bake`).
pub fn cache_path(scene: &Scene, prt: &Prt) -> PathBuf {
    let root = CACHE_ROOT.get().cloned().or_else(|| std::env::var_os("WHITEOUT_CACHE").map(PathBuf::from)).unwrap_or_else(|| {
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."));
        home.join(".cache").join("whiteout")
    });
    let mesh = &scene.meshes[prt.hero_mesh].name;
    root.join("prt").join(format!("{}-{mesh}-o{}.prt", scene.name, prt.order))
}

/// The hero's vertices as drawn: its skinned meshes in bind pose, or else its static mesh.
fn hero_mesh(geometry: &SceneGeometry, prt: &Prt) -> Result<(PrtMesh, Vec<(Option<usize>, u32)>)> {
    let (mut positions, mut normals, mut indices, mut parts) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let skinned = geometry.skinned_of_mesh(prt.hero_mesh);
    if skinned.is_empty() {
        let data = geometry.hero_static.as_ref().ok_or_else(|| EngineError::Memory("the PRT hero has no vertices".into()))?;
        positions.extend(data.vertices.iter().map(|v| v.position));
        normals.extend(data.vertices.iter().map(|v| v.normal));
        indices.extend_from_slice(&data.indices);
        parts.push((None, data.vertices.len() as u32));
    }
    for &k in skinned {
        let m = &geometry.skinned[k];
        let base = positions.len() as u32;
        positions.extend(m.vertices.iter().map(|v| [v.position[0], v.position[1], v.position[2]]));
        normals.extend(m.vertices.iter().map(|v| [v.normal[0], v.normal[1], v.normal[2]]));
        indices.extend(m.indices.iter().map(|i| base + i));
        parts.push((Some(k), m.vertices.len() as u32));
    }
    let mesh = PrtMesh::new(positions, normals, indices).map_err(|e| EngineError::Memory(format!("PRT hero: {e}")))?;
    Ok((mesh, parts))
}

/// Per vertex: its transfer then its 4 visibility floats, as `prt_transfer.comp` reads them.
fn packed(bake: &PrtBake, first: usize, count: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(count * (bake.coefficient_count() + 4));
    for v in first..first + count {
        out.extend_from_slice(bake.transfer_of(v));
        out.extend_from_slice(&bake.visibility[v]);
    }
    out
}

impl PrtHero {
    pub fn new(ctx: &Context, scene: &Scene, prt: &Prt, geometry: &SceneGeometry, hdr_format: vk::Format, sun_light: Option<usize>) -> Result<Self> {
        let (mesh, part_sizes) = hero_mesh(geometry, prt)?;
        // The null device plans the frame only: the graph needs the parts' sizes, not the bake.
        let (bake, baked_because) = if ctx.is_null() { (None, None) } else { Self::bake(scene, prt, &mesh).map(|(b, r)| (Some(b), r))? };
        let c = vk::ShaderStageFlags::COMPUTE;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let slots: Vec<SlotDesc> = (0..4).map(|b| SlotDesc { binding: b, ty: storage, stages: c }).collect();
        let transfer = ctx.compute_pipeline("prt.prt_transfer", whiteout_spirv::get("prt/prt_transfer.comp")?, &slots, std::mem::size_of::<TransferPush>() as u32)?;
        let material = geometry.hero_material;
        let lit = lit_pipeline(ctx, scene, prt, hdr_format, material)?;
        let mut parts = Vec::new();
        let mut first = 0usize;
        for (skinned, count) in part_sizes {
            let data = bake.as_ref().map_or_else(Vec::new, |b| packed(b, first, count as usize));
            first += count as usize;
            let baked = Buffer::with_data(ctx, "prt.baked", vk::BufferUsageFlags::STORAGE_BUFFER, &data)?;
            parts.push(HeroPart { skinned, vertex_count: count, baked });
        }
        Ok(PrtHero { prt: prt.clone(), parts, transfer, lit, atlas_sampler: ctx.sampler(true)?, sun_light, baked_because, material })
    }

    /// The hero's bake, from the cache or made now; with why it was (re)made.
    fn bake(scene: &Scene, prt: &Prt, mesh: &PrtMesh) -> Result<(PrtBake, Option<String>)> {
        let path = cache_path(scene, prt);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| EngineError::Io { path: dir.display().to_string(), reason: format!("cannot create the PRT cache: {e}") })?;
        }
        let settings = BakeSettings { order: prt.order, bounces: prt.bounces, samples: prt.samples, seed: prt.seed, quiet: true, ..Default::default() };
        let (bake, source) = load_or_bake(&path, mesh, &settings).map_err(|e| EngineError::Io { path: path.display().to_string(), reason: e.to_string() })?;
        let because = match source {
            PrtSource::Loaded => None,
            PrtSource::Baked { reason } => Some(reason),
        };
        Ok((bake, because))
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.release_pipeline(&self.transfer);
        ctx.release_pipeline(&self.lit);
        ctx.release_sampler(self.atlas_sampler);
        for p in self.parts {
            p.baked.destroy(ctx);
        }
    }

    /// Adds `prt_transfer` for in-flight slot `slot` (the joint matrices it reads) and returns
    /// each part's world-transfer buffer, in `parts` order.
    pub fn add_transfer_pass(&self, g: &mut FrameGraph, geometry: &SceneGeometry, slot: usize) -> Vec<BufferHandle> {
        let mut outs: Vec<BufferHandle> = self
            .parts
            .iter()
            .enumerate()
            .map(|(k, p)| g.create_buffer(&format!("prt_world_{k}"), BufferDesc { size: p.vertex_count as u64 * WORLD_FLOATS as u64 * 4, usage: vk::BufferUsageFlags::empty() }))
            .collect();
        // A static part has no bones: its source and joints slots take the bake (unread).
        let bones = |p: &HeroPart| p.skinned.map(|k| (geometry.skinned[k].source_buffer(), geometry.skinned[k].joints_buffer(slot))).unwrap_or((p.baked.buffer, p.baked.buffer));
        let jobs: Vec<_> = self.parts.iter().zip(&outs).map(|(p, o)| (bones(p).0, bones(p).1, p.baked.buffer, o.id(), p.vertex_count, p.skinned.is_some() as u32)).collect();
        let (pipeline, order, instance) = (self.transfer, self.prt.order as u32, self.prt.hero_instance);
        // The window's factors do not change per frame: computed once, here.
        let window = window_push(self.prt.window, order as usize);
        let mut pass = g.add_pass("prt_transfer", PassKind::Compute);
        for o in &mut outs {
            pass.write_buffer(o, Access::StorageWrite(Stage::Compute));
        }
        pass.record(move |ctx| {
            let r = rotation_of(ctx.frame().model(instance));
            let rows = [0, 1, 2].map(|i| glam::Vec3::from(r.row(i)).extend(0.0));
            ctx.bind_pipeline(&pipeline);
            for &(source, joints, baked, out, count, skinned) in &jobs {
                let b = [
                    Binding::ExternalStorage { binding: 0, buffer: source },
                    Binding::ExternalStorage { binding: 1, buffer: joints },
                    Binding::ExternalStorage { binding: 2, buffer: baked },
                    Binding::StorageBuffer { binding: 3, buffer: out },
                ];
                ctx.push_bindings(&pipeline, &b);
                let push = TransferPush { instance_rows: rows, window, count, order, skinned };
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
                ctx.dispatch(count.div_ceil(64), 1, 1);
            }
        });
        outs
    }

    /// The part a forward draw of the hero uses: skinned mesh `k`, or the static part.
    pub fn part_of(&self, skinned: Option<usize>) -> Option<usize> {
        self.parts.iter().position(|p| p.skinned == skinned)
    }

    /// What `forward` needs to draw the hero through the PRT pipeline: each part's world
    /// transfer (`world`, in `parts` order) and the capture atlas.
    pub fn hero_draw(&self, world: Vec<BufferHandle>, atlas: rendergraph::ImageHandle) -> crate::draw::HeroDraw {
        let skip = self.sun_light.map_or(-1.0, |i| i as f32);
        crate::draw::HeroDraw {
            instance: self.prt.hero_instance,
            pipeline: self.lit,
            parts: self.parts.iter().zip(world).map(|(p, w)| (p.skinned, w)).collect(),
            atlas,
            atlas_sampler: self.atlas_sampler,
            knobs: Vec4::new(0.0, self.prt.l1_per_pixel as u32 as f32, skip, self.prt.bump),
            face: self.prt.face_size as f32,
            material: self.material.map(|m| m.material),
        }
    }
}

/// The ringing window's per-band factors as `prt_transfer` takes them (bands 0–3; unused
/// bands 0).
pub fn window_push(window: RingingWindow, order: usize) -> Vec4 {
    let w = window.factors(order);
    Vec4::from_array(std::array::from_fn(|l| w.get(l).copied().unwrap_or(0.0) as f32))
}

/// The instance's rotation at time `t`: its model matrix's linear part without its (uniform)
/// scale, orthonormalised.
pub fn instance_rotation(scene: &Scene, instance: usize, t: f64) -> GMat3 {
    rotation_of(scene.instances[instance].model(t))
}

/// The rotation of a model matrix: its linear part without its (uniform) scale, orthonormalised.
pub fn rotation_of(model: glam::Mat4) -> GMat3 {
    let m = GMat3::from_mat4(model);
    let cols: Mat3 = m.to_cols_array_2d().map(|c| c.map(|v| v as f64));
    GMat3::from_cols_array_2d(&orthonormalize(cols).map(|c| c.map(|v| v as f32)))
}

fn lit_pipeline(ctx: &Context, scene: &Scene, prt: &Prt, hdr_format: vk::Format, material: Option<crate::geometry::hero_material::HeroMaterial>) -> Result<Pipeline> {
    let shadowed = scene.shadow.is_some();
    let order = prt.order.to_string();
    let vert = ctx.compile_shader("prt/prt_lit.vert", &[("SH_ORDER", &order)])?;
    let mut defines = Vec::new();
    if shadowed {
        defines.push(("SHADOW", "1"));
    }
    if material.is_some_and(|m| m.normal_map) {
        defines.push(("NORMAL_MAP", "1"));
    }
    if material.is_some_and(|m| m.file_material) {
        defines.push(("FILE_MATERIAL", "1"));
    }
    let frag = if defines.is_empty() { whiteout_spirv::get("prt/prt_lit.frag")?.to_vec() } else { ctx.compile_shader("prt/prt_lit.frag", &defines)? };
    let (vf, f, v) = (vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, vk::ShaderStageFlags::FRAGMENT, vk::ShaderStageFlags::VERTEX);
    let (uniform, sampled, storage) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::DescriptorType::STORAGE_BUFFER);
    let mut slots = vec![
        SlotDesc { binding: 0, ty: uniform, stages: vf },
        SlotDesc { binding: 2, ty: sampled, stages: f },
        SlotDesc { binding: 4, ty: storage, stages: v },
        SlotDesc { binding: 5, ty: storage, stages: v },
        SlotDesc { binding: crate::draw::HERO_ATLAS_BINDING, ty: sampled, stages: f },
    ];
    if shadowed {
        slots.push(SlotDesc { binding: 1, ty: sampled, stages: f });
    }
    if material.is_some() {
        slots.extend(crate::seam::material_textures::slots(f));
    }
    let formats = [hdr_format];
    let desc = crate::draw::lit_desc(&vert, &frag, &formats, &slots);
    ctx.graphics_pipeline("prt.prt_lit", &desc)
}

/// The f64 twin of `prt_transfer.comp` for one vertex: the baked transfer (order²) and
/// visibility (4), rotated by orthonormalize(Σ w_j·bone_j) then the instance rotation, and the
/// transfer windowed per band. Matrices are column-major `[[f64; 3]; 3]`.
pub fn world_transfer_f64(order: usize, baked: &[f32], visibility: [f32; 4], blend: Option<Mat3>, instance: Mat3, window: RingingWindow) -> (Vec<f64>, [f64; 4]) {
    let skin = blend.map(orthonormalize).unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let r = mul(&instance, &skin);
    let t: Vec<f64> = baked.iter().map(|&v| v as f64).collect();
    let rot = sh_rotation(order, r);
    let t = rot.apply(&t).iter().enumerate().map(|(i, v)| v * window_f64(window, (i as f64).sqrt() as usize, order)).collect();
    let v = sh_rotation(2, r).apply(&visibility.map(|x| x as f64));
    (t, [v[0], v[1], v[2], v[3]])
}

/// The twin's ringing window for band l of `order` bands, from the published forms rather than
/// `RingingWindow::factors` (what the GPU's push constant holds): Hann as cos²(πl/2w) (=
/// ½(1 + cos(πl/w)), Sloan, "Stupid SH Tricks"), Lanczos σ as the normalised sinc of l/w.
fn window_f64(window: RingingWindow, l: usize, order: usize) -> f64 {
    let x = l as f64 / order as f64;
    match window {
        RingingWindow::None => 1.0,
        RingingWindow::Hann => (std::f64::consts::FRAC_PI_2 * x).cos().powi(2),
        RingingWindow::Lanczos if l == 0 => 1.0,
        RingingWindow::Lanczos => (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x),
    }
}

/// The f64 twin of the shaders' dot product: exit radiance for albedo 1, clamped at 0.
pub fn exit_radiance_f64(world_transfer: &[f64], coeffs: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (t, c) in world_transfer.iter().zip(coeffs) {
        for ch in 0..3 {
            out[ch] += t * c[ch];
        }
    }
    out.map(|v| v.max(0.0))
}

fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    // Column-major: (a·b)[col][row] = Σ_k a[k][row]·b[col][k].
    std::array::from_fn(|col| std::array::from_fn(|row| (0..3).map(|k| a[k][row] * b[col][k]).sum()))
}
