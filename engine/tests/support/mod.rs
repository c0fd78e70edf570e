//! What the GPU tests of single compute shaders share: a one-pass graph that dispatches a
//! shader writing a graph buffer, a transfer pass copying it into a host-visible readback (so
//! the graph plans every barrier and validation sees them), and the run.
#![allow(dead_code)]
pub mod skinned_gltf;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::{Binding, Executor};
use rendergraph::{Access, BufferDesc, BufferImport, PassKind, Stage};
use whiteout_engine::context::{Context, Pipeline};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::compile;

/// One dispatch of `pipeline`: host buffers `inputs` bound as storage at their bindings, the
/// output (a graph buffer of `out_bytes`) at `out_binding`, `push` as push constants, `groups`
/// workgroups. Returns the output's bytes.
pub fn run_compute<T: Copy + Send + Sync + 'static>(ctx: &Context, pipeline: Pipeline, inputs: &[(u32, vk::Buffer)], out_binding: u32, out_bytes: u64, push: T, groups: [u32; 3]) -> Vec<u8> {
    let mut g = FrameGraph::typed();
    let mut out = g.create_buffer("compute_output", BufferDesc { size: out_bytes, usage: vk::BufferUsageFlags::empty() });
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut host = g.import_buffer("compute_readback", BufferDesc { size: out_bytes, usage: vk::BufferUsageFlags::empty() }, import);
    let mut bindings: Vec<Binding> = inputs.iter().map(|&(binding, buffer)| Binding::ExternalStorage { binding, buffer }).collect();
    bindings.push(Binding::StorageBuffer { binding: out_binding, buffer: out.id() });
    let mut pass = g.add_pass("compute_under_test", PassKind::Compute);
    pass.write_buffer(&mut out, Access::StorageWrite(Stage::Compute));
    pass.record(move |c| {
        c.bind_pipeline(&pipeline);
        c.push_bindings(&pipeline, &bindings);
        c.push_constants(&pipeline, vk::ShaderStageFlags::COMPUTE, &push);
        c.dispatch(groups[0], groups[1], groups[2]);
    });
    whiteout_engine::display::add_buffer_readback(&mut g, "readback_compute", &out, &mut host);
    g.export_buffer(&host);
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readback = Buffer::new(ctx, "compute_readback", out_bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(host.id(), readback.buffer);
    let slot = ctx.frame_slot("compute-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    exec.record(&gpu, slot.cmd, &FrameParams { width: 1, height: 1, ..Default::default() }.into()).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let bytes = readback.read_bytes().unwrap();
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    readback.destroy(ctx);
    bytes
}

/// f32's unit roundoff: a correctly rounded f32 operation (Vulkan requires it of add and
/// multiply) is exact up to a factor 1 ± U.
pub const U: f64 = f32::EPSILON as f64 / 2.0;

/// Higham's γ_n = nU / (1 − nU): a sum of n f32 products errs by at most γ_n · Σ |products|.
pub fn gamma(n: f64) -> f64 {
    n * U / (1.0 - n * U)
}

/// Little-endian f32s.
pub fn floats(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// A storage buffer holding `data`, for `run_compute`'s inputs.
pub fn storage<T: Copy>(ctx: &Context, name: &str, data: &[T]) -> Buffer {
    Buffer::with_data(ctx, name, vk::BufferUsageFlags::STORAGE_BUFFER, data).unwrap()
}

/// Tears the context down and asserts its final validation report is empty: no error and no
/// warning, those raised while the device was destroyed (objects never freed) included.
pub fn finish_clean(ctx: Context) {
    let report = ctx.finish();
    assert!(report.is_clean(), "validation: {} errors, {} warnings: {:#?}", report.counts.errors, report.counts.warnings, report.messages);
}

/// Keeps this test binary's PRT bakes in its own cache directory (under cargo's target
/// tmpdir), apart from the user's `~/.cache/whiteout`.
pub fn test_cache() {
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("prt-cache");
    assert!(whiteout_engine::techniques::prt::transfer::set_cache_root(root.clone()), "another PRT cache root was set before {}", root.display());
}

/// The built-in scenes (`demo/scenes/<name>.toml`), by name, sorted, with their directory.
/// Their PRT bakes go to the tests' own cache ([`test_cache`]).
pub fn built_in_scenes() -> (std::path::PathBuf, Vec<String>) {
    test_cache();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
        .collect();
    names.sort();
    (dir, names)
}

/// The error setting `scene` up gives; panics with `why` when it sets up.
pub fn setup_error(ctx: &Context, scene: &whiteout_engine::scene::Scene, why: &str) -> String {
    match whiteout_engine::renderer::SceneObjects::new(ctx, scene) {
        Ok(o) => {
            o.destroy(ctx);
            panic!("{why}");
        }
        Err(e) => e.to_string(),
    }
}

/// The ray through framebuffer position (x, y) (pixels, top-left origin) of a `w`×`h` view from a
/// camera at `eye` looking at `target` with vertical field of view `fov_deg`: written from the
/// conventions (right-handed, world +y up, the top row up on screen), in f64, without the
/// engine's view or projection matrices. Unit direction.
pub fn camera_ray(eye: [f32; 3], target: [f32; 3], fov_deg: f32, (w, h): (u32, u32), (x, y): (f64, f64)) -> glam::DVec3 {
    let LookAt { right, up, forward, .. } = look_at(eye, target);
    let tan = (0.5 * f64::from(fov_deg)).to_radians().tan();
    let (sx, sy) = (x / w as f64 * 2.0 - 1.0, 1.0 - y / h as f64 * 2.0);
    (forward + right * (sx * tan * w as f64 / h as f64) + up * (sy * tan)).normalize()
}

/// A right-handed look-at from `eye` to `target` with world +y up, in f64, written from the
/// conventions (not the engine's `camera::look_at_rh`): the eye and the unit right, up and
/// forward axes.
pub struct LookAt {
    pub eye: glam::DVec3,
    pub right: glam::DVec3,
    pub up: glam::DVec3,
    pub forward: glam::DVec3,
}

pub fn look_at(eye: [f32; 3], target: [f32; 3]) -> LookAt {
    use glam::DVec3;
    let (eye, target) = (DVec3::from(eye.map(f64::from)), DVec3::from(target.map(f64::from)));
    let forward = (target - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    LookAt { eye, right, up: right.cross(forward), forward }
}

/// Host-visible readbacks of a capture renderer's outputs (LDR, scene colour and, in PRT
/// scenes, the SH coefficients), bound to its executor: what a test that drives a
/// `Renderer` frame by frame needs before its first frame.
pub struct Readbacks {
    pub ldr: Buffer,
    pub hdr: Buffer,
    pub sh: Option<Buffer>,
}

pub fn bind_readbacks(ctx: &Context, r: &mut whiteout_engine::renderer::Renderer, scene: &whiteout_engine::scene::Scene, (w, h): (u32, u32)) -> Readbacks {
    let (usage, loc) = (vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu);
    let pixels = u64::from(w) * u64::from(h);
    let ldr = Buffer::new(ctx, "ldr", pixels * whiteout_engine::frame::LDR_BYTES, usage, loc).unwrap();
    let hdr = Buffer::new(ctx, "hdr", pixels * whiteout_engine::color::bytes(scene.scene_colour), usage, loc).unwrap();
    let sh = r.outputs.sh_readback.map(|(_, size)| Buffer::new(ctx, "sh", size, usage, loc).unwrap());
    r.executor.bind_buffer(r.outputs.ldr_readback.unwrap(), ldr.buffer);
    r.executor.bind_buffer(r.outputs.hdr_readback.unwrap(), hdr.buffer);
    if let (Some((id, _)), Some(b)) = (r.outputs.sh_readback, &sh) {
        r.executor.bind_buffer(id, b.buffer);
    }
    Readbacks { ldr, hdr, sh }
}
