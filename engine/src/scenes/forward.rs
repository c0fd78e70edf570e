//! The `forward` pass: every instance of a scene, lit by its directional lights, drawn into a
//! float16 4× MSAA target with a D32 depth buffer and resolved through a dynamic-rendering
//! resolve attachment.
use crate::camera::{look_at_rh, perspective_vk};
use crate::context::{Context, GraphicsDesc, Pipeline, SlotDesc};
use crate::error::{EngineError, Result};
use crate::frame::FrameParams;
use crate::memory::Buffer;
use crate::mesh::{torus, GpuMesh, VERTEX_STRIDE};
use crate::scene::{Camera, Light, LightKind, MeshSource, Scene, Shadow, ShadowKind, ShotOverrides, ShotScript};
use ash::vk;
use glam::{Mat4, Vec3, Vec4};
use rendergraph::executor::Binding;
use crate::assets::GltfScene;
use crate::scenes::skinning::{joint_matrices, skinned_meshes, SkinnedMesh};
use crate::assets::load_exr_rgb;
use crate::memory::Image;
use rendergraph::{Access, BufferHandle, Graph, ImageDesc, ImageHandle, ImageImport, LoadOp, PassKind, ResourceId, Stage};

pub const HDR_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const SAMPLES: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;
/// Light maps are float16 (filterable on every device); the room's procedural map is this size.
pub const LIGHTMAP_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const LIGHTMAP_SIZE: (usize, usize) = (192, 128);
/// Lights the forward shader takes (`glsl/include/forward.glsl`).
pub const MAX_LIGHTS: usize = 8;

/// Push constants of `forward/lit.*`: the model matrix's three affine rows.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ForwardPush {
    pub model_rows: [Vec4; 3],
    /// x: 1 when the draw samples its light map (binding 2).
    pub lightmap: Vec4,
    /// rgb: albedo; a: roughness.
    pub material: Vec4,
    /// rgb: emitted radiance (scene units), added before fog.
    pub emission: Vec4,
}

/// One light in the `Frame` block (`glsl/include/forward.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct GpuLight {
    position: Vec4,
    radiance: Vec4,
    axis: Vec4,
    cone: Vec4,
}

/// The `Frame` uniform block, written by the host before each frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameUniforms {
    view_proj: Mat4,
    eye: Vec4,
    ambient: Vec4,
    fog_color: Vec4,
    fog: Vec4,
    shadow_view_proj: Mat4,
    shadow: Vec4,
    lights: [GpuLight; MAX_LIGHTS],
}

/// The f64 CPU twin of `brdf_cos` in `forward/lit.frag`: Lambert diffuse plus GGX specular with
/// Smith-Schlick visibility and Schlick's Fresnel (F0 = 0.04), times cos θ_l, for unit vectors
/// `n`, `l`, `v`. Radiance out = this × the light's irradiance at normal incidence.
pub fn brdf_cos_f64(n: glam::DVec3, l: glam::DVec3, v: glam::DVec3, albedo: [f64; 3], roughness: f64) -> [f64; 3] {
    let ndl = n.dot(l).max(0.0);
    let ndv = n.dot(v).max(1e-4);
    if ndl <= 0.0 {
        return [0.0; 3];
    }
    let lv = l + v;
    let h = if lv.length_squared() > 1e-12 { lv.normalize() } else { n };
    let a = (roughness * roughness).max(1e-3);
    let a2 = a * a;
    let ndh = n.dot(h).max(0.0);
    let denom = ndh * ndh * (a2 - 1.0) + 1.0;
    let d = a2 / (std::f64::consts::PI * denom * denom);
    let k = 0.5 * a;
    let g = (ndl / (ndl * (1.0 - k) + k)) * (ndv / (ndv * (1.0 - k) + k));
    let fresnel = 0.04 + 0.96 * (1.0 - v.dot(h).max(0.0)).powi(5);
    let specular = d * g * fresnel / (4.0 * ndl * ndv);
    albedo.map(|c| (c / std::f64::consts::PI * (1.0 - fresnel) + specular) * ndl)
}

/// What the `forward` pass draws on and reads.
pub struct ForwardInputs<'a> {
    /// The MSAA colour target, cleared to the background unless `load` (a sky was drawn first).
    pub msaa: ImageHandle,
    pub load: bool,
    /// The shadow light's depth map, when the scene has one.
    pub shadow: Option<&'a ImageHandle>,
    /// The skinning pass's vertex buffers.
    pub skinned: &'a [BufferHandle],
    /// The light maps, imported by [`Forward::import_lightmaps`].
    pub lightmaps: &'a [ImageHandle],
    /// The PRT hero's draws, when the scene has one.
    pub prt: Option<PrtDraws<'a>>,
    pub width: u32,
    pub height: u32,
}

/// What the PRT hero's draws read: the frame's SH coefficients (`sh_project`), each part's
/// world transfer (`prt_transfer`) and the capture atlas (reflections).
pub struct PrtDraws<'a> {
    pub hero: &'a crate::techniques::prt::transfer::PrtHero,
    pub coeffs: &'a BufferHandle,
    pub world: &'a [BufferHandle],
    pub atlas: &'a ImageHandle,
}

/// Where a draw's vertices come from.
#[derive(Clone, Copy, Debug)]
pub enum VertexSource {
    /// A static vertex buffer.
    Buffer(vk::Buffer),
    /// Output `k` of the `skinning` pass (a graph buffer).
    Skinned(usize),
}

/// One draw of the forward pass (part of an instance's mesh), shared with the shadow pass.
#[derive(Clone, Copy, Debug)]
pub struct Draw {
    pub vertices: VertexSource,
    pub indices: vk::Buffer,
    pub count: u32,
    /// The scene instance whose model matrix it uses.
    pub instance: usize,
    /// Index into the forward pass's light maps (0: none; a black texture is bound).
    pub lightmap: usize,
}

impl Draw {
    /// Binds the draw's buffers (`skinned`: the skinning pass's outputs) and draws it.
    pub fn record(&self, ctx: &mut rendergraph::executor::PassContext<'_>, skinned: &[rendergraph::ResourceId]) {
        match self.vertices {
            VertexSource::Buffer(b) => ctx.bind_vertex_buffer(b),
            VertexSource::Skinned(k) => ctx.bind_graph_vertex_buffer(skinned[k]),
        }
        ctx.bind_index_buffer(self.indices, vk::IndexType::UINT32);
        ctx.draw_indexed(self.count, 1);
    }
}

/// A scene mesh on the GPU: its static part and the skinned meshes it holds.
struct MeshParts {
    static_mesh: Option<GpuMesh>,
    /// Index into `Forward::lightmaps` (0: none).
    lightmap: usize,
    /// Indices into `Forward::skinned`.
    skinned: Vec<usize>,
}

/// World → clip for `camera` at `aspect`.
pub fn view_proj(camera: &Camera, aspect: f32) -> Mat4 {
    view_proj_from(camera, camera.position, camera.target, aspect)
}

/// As [`view_proj`], with the camera moved (by a shot script) to `position`, looking at `target`.
fn view_proj_from(camera: &Camera, position: [f32; 3], target: [f32; 3], aspect: f32) -> Mat4 {
    let proj = perspective_vk(camera.fov_deg.to_radians(), aspect, camera.near, camera.far);
    proj * look_at_rh(Vec3::from(position), Vec3::from(target), Vec3::Y)
}

/// The push constants for drawing instance `i` of `scene` at time `t`.
pub fn push_for(scene: &Scene, instance: usize, t: f64) -> ForwardPush {
    let inst = &scene.instances[instance];
    let m = inst.model(t).transpose();
    let mat = &scene.meshes[inst.mesh];
    ForwardPush { model_rows: [m.x_axis, m.y_axis, m.z_axis], lightmap: Vec4::ZERO, material: Vec3::from(mat.albedo).extend(mat.roughness), emission: Vec3::from(mat.emission).extend(0.0) }
}

fn gpu_light(l: &Light) -> GpuLight {
    let kind = match l.kind {
        LightKind::Directional => 0.0,
        LightKind::Point => 1.0,
        LightKind::Spot => 2.0,
    };
    let towards = Vec3::from(l.direction.unwrap_or([0.0, 1.0, 0.0]));
    let position = if l.kind == LightKind::Directional { towards } else { Vec3::from(l.position.unwrap_or_default()) };
    let (inner, outer) = (l.spot_inner_deg.to_radians().cos(), l.spot_outer_deg.to_radians().cos());
    GpuLight {
        position: position.extend(kind),
        radiance: (Vec3::from(l.color) * l.intensity).extend(0.0),
        axis: (-towards).extend(outer),
        cone: Vec4::new(inner, 0.0, 0.0, 0.0),
    }
}

/// The shadow light at time `t` as a light of the `Frame` block.
fn shadow_light(s: &Shadow, t: f64) -> Light {
    let (eye, target) = s.placement(t);
    let towards = (eye - target).normalize();
    let (kind, position) = match s.kind {
        ShadowKind::Spot => (LightKind::Spot, Some(eye.to_array())),
        ShadowKind::Directional => (LightKind::Directional, None),
    };
    let half = 0.5 * s.fov_deg;
    Light { kind, color: s.color, intensity: s.intensity, direction: Some(towards.to_array()), position, spot_inner_deg: 0.8 * half, spot_outer_deg: half }
}

/// The camera a frame is seen from: the shot's, moved by its script where the script's values
/// are usable.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraState {
    pub view_proj: Mat4,
    pub eye: Vec3,
    pub target: Vec3,
    pub near: f32,
    pub far: f32,
}

/// The shot's camera at time `t`, with the script's overrides applied when they are usable:
/// finite, and a camera that looks somewhere; otherwise the scene file's stand.
pub fn camera_state(scene: &Scene, script: &ShotOverrides, t: f64, width: u32, height: u32) -> CameraState {
    let (shot, _) = scene.shot_at(t);
    let camera = &scene.cameras[scene.shots[shot].camera];
    let finite = |p: &[f32; 3]| p.iter().all(|x| x.is_finite());
    let mut position = script.camera_position.filter(finite).unwrap_or(camera.position);
    let mut target = script.camera_target.filter(finite).unwrap_or(camera.target);
    if position == target {
        (position, target) = (camera.position, camera.target);
    }
    let view_proj = view_proj_from(camera, position, target, width as f32 / height.max(1) as f32);
    CameraState { view_proj, eye: Vec3::from(position), target: Vec3::from(target), near: camera.near, far: camera.far }
}

/// The `Frame` block for simulated time `t`: the shot's camera and fog, every light, and the
/// shadow light (last) with its depth-map transform.
pub fn frame_uniforms(scene: &Scene, lights: &[Light], script: &ShotOverrides, t: f64, width: u32, height: u32) -> FrameUniforms {
    let (shot, _) = scene.shot_at(t);
    let shot = &scene.shots[shot];
    let c = camera_state(scene, script, t, width, height);
    let position = c.eye.to_array();
    let mut u = FrameUniforms {
        view_proj: c.view_proj,
        eye: Vec3::from(position).extend(1.0),
        ambient: Vec3::from(scene.ambient).extend(lights.len().min(MAX_LIGHTS) as f32),
        ..Default::default()
    };
    if let Some(f) = shot.fog {
        let density = script.fog_density.filter(|d| d.is_finite() && *d >= 0.0).unwrap_or(f.density);
        u.fog_color = Vec3::from(f.color).extend(density);
        u.fog = Vec4::new(f.start, 0.0, 0.0, 0.0);
    }
    let gain = script.light_intensity.filter(|g| g.is_finite() && *g >= 0.0).unwrap_or(1.0);
    for (slot, l) in u.lights.iter_mut().zip(lights) {
        *slot = gpu_light(&Light { intensity: l.intensity * gain, ..*l });
    }
    u.shadow.z = -1.0;
    if let (Some(s), true) = (&scene.shadow, lights.len() < MAX_LIGHTS) {
        let n = lights.len();
        let light = shadow_light(s, t);
        u.lights[n] = gpu_light(&Light { intensity: light.intensity * gain, ..light });
        u.ambient.w = (n + 1) as f32;
        u.shadow_view_proj = s.view_proj(t);
        u.shadow = Vec4::new(1.0 / s.size as f32, s.pcf as f32, n as f32, 0.0);
    }
    u
}

/// The forward pass's pipeline state for lit meshes (4× MSAA into the scene colour, depth
/// tested and written, back faces culled, the forward push block); the PRT hero's pipeline
/// differs only in its shaders and descriptors.
pub fn lit_desc<'a>(vert: &'a [u32], frag: &'a [u32], hdr_format: &'a [vk::Format; 1], slots: &'a [SlotDesc]) -> GraphicsDesc<'a> {
    GraphicsDesc {
        color_formats: hdr_format,
        depth_format: Some(DEPTH_FORMAT),
        samples: SAMPLES,
        vertex_stride: VERTEX_STRIDE,
        attributes: &crate::mesh::VERTEX_ATTRIBUTES,
        slots,
        push_constant_bytes: std::mem::size_of::<ForwardPush>() as u32,
        depth_test: true,
        depth_write: true,
        cull: vk::CullModeFlags::BACK,
        ..GraphicsDesc::new(vert, frag)
    }
}

pub struct Forward {
    pipeline: Pipeline,
    /// The scene colour's format (`techniques::hdr::format`).
    pub hdr_format: vk::Format,
    meshes: Vec<MeshParts>,
    /// Skinned meshes and the glTF scene (index into `gltf`) whose animation moves each.
    pub skinned: Vec<SkinnedMesh>,
    skinned_scene: Vec<usize>,
    gltf: Vec<GltfScene>,
    /// The `Frame` block; one frame is in flight, so one buffer suffices.
    frame: Buffer,
    lights: Vec<Light>,
    scene: Scene,
    shadow_sampler: vk::Sampler,
    lightmap_sampler: vk::Sampler,
    /// Index 0: a black texture for draws without a light map; then the scene's, in mesh order.
    lightmaps: Vec<Image>,
    /// Per shot, its Lua script if it has one, and the last error reported from it.
    scripts: Vec<Option<ShotScript>>,
    last_script_error: Option<String>,
    /// The PRT hero mesh's static vertices as uploaded (for its bake), when the scene has one.
    pub hero_static: Option<crate::mesh::MeshData>,
    /// The camera of the frame last prepared (particles face it).
    pub camera: CameraState,
}

impl Forward {
    /// `extra_lights`: lights the scene implies, such as the sun extracted from its sky.
    pub fn new(ctx: &Context, scene: &Scene, extra_lights: &[Light]) -> Result<Self> {
        let hdr_format = crate::techniques::hdr::format(scene.scene_colour);
        let shadowed = scene.shadow.is_some();
        let slots = [
            SlotDesc { binding: 0, ty: vk::DescriptorType::UNIFORM_BUFFER, stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 2, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
            SlotDesc { binding: 1, ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, stages: vk::ShaderStageFlags::FRAGMENT },
        ];
        // The shadowed permutation samples the shadow map; the other has no binding 1.
        let frag = if shadowed { whiteout_spirv::compile("forward/lit.frag", &[("SHADOW", "1")])? } else { whiteout_spirv::get("forward/lit.frag")?.to_vec() };
        let formats = [hdr_format];
        let desc = lit_desc(whiteout_spirv::get("forward/lit.vert")?, &frag, &formats, &slots[..if shadowed { 3 } else { 2 }]);
        let lights: Vec<Light> = scene.lights.iter().chain(extra_lights).copied().collect();
        let shadow_slots = scene.shadow.is_some() as usize;
        if lights.len() + shadow_slots > MAX_LIGHTS {
            return Err(EngineError::Io {
                path: scene.path.clone(),
                reason: format!("{} lights (counting the sky's sun and the shadow light); the forward pass takes {MAX_LIGHTS}", lights.len() + shadow_slots),
            });
        }
        // Scripts load before anything is uploaded, so a bad one leaks nothing.
        let scripts = scene.shots.iter().map(|s| s.script.as_deref().map(ShotScript::load).transpose()).collect::<std::result::Result<Vec<_>, _>>().map_err(EngineError::Script)?;
        // Every file is read before anything is uploaded, so a bad asset leaks nothing.
        let lightmap_data = scene.meshes.iter().filter_map(|m| m.lightmap.as_ref()).map(|p| load_exr_rgb(p)).collect::<std::result::Result<Vec<_>, _>>()?;
        let mut gltf = Vec::new();
        let mut cpu = Vec::new();
        for m in &scene.meshes {
            cpu.push(match &m.source {
                MeshSource::Torus(t) => (torus(t.major, t.minor, t.rings, t.sides), None),
                MeshSource::Plane(p) => (crate::mesh::plane(p.size), None),
                MeshSource::Room(r) => (crate::lighting::lightmap::room(r.size, LIGHTMAP_SIZE.0, LIGHTMAP_SIZE.1), None),
                MeshSource::Gltf(p) => {
                    let options = crate::assets::LoadOptions { skip_images: true, ..Default::default() };
                    let g = crate::assets::load_gltf_with(p, &options)?;
                    let data = crate::mesh::from_gltf(&g);
                    gltf.push(g);
                    (data, Some(gltf.len() - 1))
                }
            });
        }
        let hero_static = scene.prt.as_ref().map(|p| cpu[p.hero_mesh].0.clone());
        let pipeline = ctx.graphics_pipeline("forward.lit", &desc)?;
        let frame = Buffer::with_data(ctx, "forward.frame", vk::BufferUsageFlags::UNIFORM_BUFFER, &[FrameUniforms::default()])?;
        let shadow_sampler = ctx.shadow_sampler()?;
        let lightmap_sampler = ctx.sampler(true)?;
        let mut f = Forward {
            pipeline,
            hdr_format,
            meshes: Vec::new(),
            skinned: Vec::new(),
            skinned_scene: Vec::new(),
            gltf,
            frame,
            lights,
            scene: scene.clone(),
            shadow_sampler,
            lightmap_sampler,
            lightmaps: Vec::new(),
            scripts,
            last_script_error: None,
            hero_static,
            camera: CameraState::default(),
        };
        // On an upload error, free what was made so far.
        match f.upload_lightmaps(ctx, lightmap_data).and_then(|_| f.upload(ctx, cpu)) {
            Ok(()) => Ok(f),
            Err(e) => {
                f.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Uploads a black 1×1 texture (index 0, bound for draws without a light map) and the
    /// scene's light maps, in mesh order.
    fn upload_lightmaps(&mut self, ctx: &Context, maps: Vec<crate::assets::RgbImage>) -> Result<()> {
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

    /// The light maps, for binding as imported images (index 0 is the black one).
    pub fn lightmaps(&self) -> &[Image] {
        &self.lightmaps
    }

    fn upload(&mut self, ctx: &Context, cpu: Vec<(crate::mesh::MeshData, Option<usize>)>) -> Result<()> {
        let mut next_lightmap = 1;
        for ((data, g), m) in cpu.into_iter().zip(&self.scene.meshes) {
            let lightmap = if m.lightmap.is_some() { next_lightmap += 1; next_lightmap - 1 } else { 0 };
            let mut parts = MeshParts { static_mesh: None, lightmap, skinned: Vec::new() };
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
            if !data.indices.is_empty() {
                parts.static_mesh = Some(GpuMesh::upload(ctx, &format!("{}.{}", self.scene.name, m.name), &data)?);
            }
            self.meshes.push(parts);
        }
        Ok(())
    }

    /// Writes this frame's `Frame` block. Call after the previous frame's fence was waited on.
    /// Runs the shot's script, if any: an error is reported once and its last good values stay.
    pub fn prepare_frame(&mut self, params: &FrameParams) -> Result<()> {
        let (shot, local) = self.scene.shot_at(params.time);
        let overrides = match self.scripts.get_mut(shot).and_then(Option::as_mut) {
            None => ShotOverrides::default(),
            Some(script) => {
                let (o, err) = script.update(local);
                if err.is_some() && err != self.last_script_error {
                    eprintln!("shot script error, keeping its last good values: {}", err.as_deref().unwrap_or_default());
                }
                self.last_script_error = err;
                o
            }
        };
        let u = frame_uniforms(&self.scene, &self.lights, &overrides, params.time, params.width, params.height);
        self.camera = camera_state(&self.scene, &overrides, params.time, params.width, params.height);
        for (m, &g) in self.skinned.iter_mut().zip(&self.skinned_scene) {
            m.write_joints(&joint_matrices(&self.gltf[g], m.skin, params.time))?;
        }
        self.frame.write(&[u])
    }

    /// Creates the 4× MSAA scene-colour target the sky (if any) and `forward` draw into.
    pub fn create_target(&self, g: &mut Graph, width: u32, height: u32) -> ImageHandle {
        g.create_image("hdr_msaa", ImageDesc::new_2d(self.hdr_format, width, height).samples(SAMPLES))
    }

    /// What the pass draws: each instance's static part and skinned meshes.
    pub fn draws(&self) -> Vec<Draw> {
        let mut out = Vec::new();
        for (instance, i) in self.scene.instances.iter().enumerate() {
            let parts = &self.meshes[i.mesh];
            if let Some(m) = &parts.static_mesh {
                out.push(Draw { vertices: VertexSource::Buffer(m.vertices.buffer), indices: m.indices.buffer, count: m.index_count, instance, lightmap: parts.lightmap });
            }
            for &k in &parts.skinned {
                let s = &self.skinned[k];
                out.push(Draw { vertices: VertexSource::Skinned(k), indices: s.index_buffer(), count: s.indices.len() as u32, instance, lightmap: 0 });
            }
        }
        out
    }

    /// Skinned mesh `k`'s joint matrices at time `t` (its animation, as the skinning pass uses).
    pub fn joint_matrices(&self, k: usize, t: f64) -> Vec<Mat4> {
        joint_matrices(&self.gltf[self.skinned_scene[k]], self.skinned[k].skin, t)
    }

    /// The skinned meshes (indices into `skinned`) of scene mesh `mesh`.
    pub fn skinned_of_mesh(&self, mesh: usize) -> &[usize] {
        &self.meshes[mesh].skinned
    }

    /// The lights of the `Frame` block, in order (the scene's, then the sky's sun).
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The `Frame` uniform buffer (the shadow pass reads it too).
    pub fn frame_buffer(&self) -> vk::Buffer {
        self.frame.buffer
    }

    /// Imports the light maps (read-only; index 0 is the black one), to bind once in
    /// `lightmaps()` order.
    pub fn import_lightmaps(&self, g: &mut Graph) -> Vec<ImageHandle> {
        let import = ImageImport { initial: Some(Access::SampledRead(Stage::Fragment)), final_access: Access::SampledRead(Stage::Fragment), read_only: true };
        self.lightmaps.iter().enumerate().map(|(k, img)| g.import_image(&format!("lightmap_{k}"), img.desc.clone(), import)).collect()
    }

    /// Adds the `forward` pass (see [`ForwardInputs`]); returns the resolved single-sample HDR
    /// image, the light maps' ids and the MSAA depth (soft particles read it).
    pub fn add_passes(&self, g: &mut Graph, inputs: ForwardInputs<'_>) -> (ImageHandle, Vec<ResourceId>, ImageHandle) {
        let ForwardInputs { mut msaa, load, shadow, skinned, lightmaps, prt, width, height } = inputs;
        let mut depth = g.create_image("depth", ImageDesc::new_2d(DEPTH_FORMAT, width, height).samples(SAMPLES));
        let mut hdr = g.create_image("hdr", ImageDesc::new_2d(self.hdr_format, width, height));
        let pipeline = self.pipeline;
        let frame = self.frame.buffer;
        let draws = self.draws();
        let shadow_binding = shadow.map(|h| Binding::Sampled { binding: 1, image: h.id(), sampler: self.shadow_sampler });
        let lightmap_sampler = self.lightmap_sampler;
        let scene = self.scene.clone();
        let [r, gr, b] = scene.background;
        let mut pass = g.add_pass("forward", PassKind::Raster);
        pass.color_attachment(&mut msaa, if load { LoadOp::Load } else { LoadOp::Clear([r, gr, b, 1.0]) });
        pass.depth_attachment(&mut depth, LoadOp::ClearDepth(1.0));
        pass.resolve_into(&msaa, &mut hdr);
        if let Some(h) = shadow {
            pass.read_image(h, Access::SampledRead(Stage::Fragment));
        }
        for b in skinned {
            pass.read_buffer(b, Access::VertexBuffer);
        }
        for l in lightmaps {
            pass.read_image(l, Access::SampledRead(Stage::Fragment));
        }
        let hero = prt.as_ref().map(|p| hero_draws(&mut pass, p, &draws));
        let draws: Vec<Draw> = draws.into_iter().filter(|d| hero.as_ref().is_none_or(|h| d.instance != h.instance)).collect();
        let skinned: Vec<ResourceId> = skinned.iter().map(BufferHandle::id).collect();
        let lightmap_ids: Vec<ResourceId> = lightmaps.iter().map(ImageHandle::id).collect();
        let imported = lightmap_ids.clone();
        pass.record(move |ctx| {
            let Some(f) = ctx.frame::<FrameParams>().copied() else { return };
            ctx.bind_pipeline(&pipeline);
            let uniforms = Binding::ExternalUniform { binding: 0, buffer: frame };
            if let Some(h) = &hero {
                h.record(ctx, &scene, f.time, [uniforms, Binding::Sampled { binding: 2, image: lightmap_ids[0], sampler: lightmap_sampler }], shadow_binding, &skinned);
                ctx.bind_pipeline(&pipeline);
            }
            for d in &draws {
                let lightmap = Binding::Sampled { binding: 2, image: lightmap_ids[d.lightmap], sampler: lightmap_sampler };
                match shadow_binding {
                    Some(s) => ctx.push_bindings(&pipeline, &[uniforms, lightmap, s]),
                    None => ctx.push_bindings(&pipeline, &[uniforms, lightmap]),
                }
                let mut push = push_for(&scene, d.instance, f.time);
                push.lightmap.x = (d.lightmap > 0) as u32 as f32;
                ctx.push_constants(&pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
                d.record(ctx, &skinned);
            }
        });
        (hdr, imported, depth)
    }

    pub fn destroy(self, ctx: &Context) {
        for m in self.meshes {
            if let Some(s) = m.static_mesh {
                s.destroy(ctx);
            }
        }
        for mut s in self.skinned {
            s.destroy(ctx);
        }
        self.frame.destroy(ctx);
        for l in self.lightmaps {
            l.destroy(ctx);
        }
        ctx.release_pipeline(&self.pipeline);
        ctx.release_sampler(self.shadow_sampler);
        ctx.release_sampler(self.lightmap_sampler);
    }
}

/// The hero's draws through the PRT pipeline, with what each reads.
struct HeroDraws {
    instance: usize,
    pipeline: Pipeline,
    /// Per draw: the draw and its part's world-transfer buffer.
    draws: Vec<(Draw, ResourceId)>,
    coeffs: ResourceId,
    atlas: ResourceId,
    atlas_sampler: vk::Sampler,
    /// pc.lightmap: y band 1 per pixel, z the light to skip, w the bump; pc.emission.a the face.
    knobs: Vec4,
    face: f32,
}

/// Declares the hero's reads on the forward pass and picks its draws.
fn hero_draws(pass: &mut rendergraph::PassBuilder<'_>, p: &PrtDraws<'_>, draws: &[Draw]) -> HeroDraws {
    let h = p.hero;
    pass.read_buffer(p.coeffs, Access::StorageRead(Stage::Vertex));
    for w in p.world {
        pass.read_buffer(w, Access::StorageRead(Stage::Vertex));
    }
    pass.read_image(p.atlas, Access::SampledRead(Stage::Fragment));
    let mine = draws
        .iter()
        .filter(|d| d.instance == h.prt.hero_instance)
        .filter_map(|d| {
            let skinned = match d.vertices {
                VertexSource::Skinned(k) => Some(k),
                VertexSource::Buffer(_) => None,
            };
            h.part_of(skinned).map(|part| (*d, p.world[part].id()))
        })
        .collect();
    let skip = h.sun_light.map_or(-1.0, |i| i as f32);
    HeroDraws {
        instance: h.prt.hero_instance,
        pipeline: h.lit,
        draws: mine,
        coeffs: p.coeffs.id(),
        atlas: p.atlas.id(),
        atlas_sampler: h.atlas_sampler,
        knobs: Vec4::new(0.0, h.prt.l1_per_pixel as u32 as f32, skip, h.prt.bump),
        face: h.prt.face_size as f32,
    }
}

impl HeroDraws {
    fn record(&self, ctx: &mut rendergraph::executor::PassContext<'_>, scene: &Scene, t: f64, base: [Binding; 2], shadow: Option<Binding>, skinned: &[ResourceId]) {
        ctx.bind_pipeline(&self.pipeline);
        for (d, world) in &self.draws {
            // The shadow map goes last when the scene has one; no allocation per draw.
            let b = [
                base[0],
                base[1],
                Binding::StorageBuffer { binding: 4, buffer: self.coeffs },
                Binding::StorageBuffer { binding: 5, buffer: *world },
                Binding::Sampled { binding: 6, image: self.atlas, sampler: self.atlas_sampler },
                shadow.unwrap_or(base[0]),
            ];
            ctx.push_bindings(&self.pipeline, &b[..if shadow.is_some() { 6 } else { 5 }]);
            let mut push = push_for(scene, d.instance, t);
            push.lightmap = self.knobs;
            push.emission.w = self.face;
            ctx.push_constants(&self.pipeline, vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT, &push);
            d.record(ctx, skinned);
        }
    }
}
