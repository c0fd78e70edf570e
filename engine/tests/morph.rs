//! The `morph` compute pass against its f64 twin and against glTF, under validation with
//! synchronization validation: 256 targets with random weights (the face rig), zero weights
//! costing no work (chunks visited, counted on the GPU), dense storage giving what sparse
//! gives, broken weights skipped, and AnimatedMorphCube (Debian's assimp-testmodels) at three
//! times of its weight animation, read straight from the file with the `gltf` crate.
mod support;

use ash::vk;
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferHandle, BufferImport};
use glam::DVec3;
use std::path::{Path, PathBuf};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::frame_state::FrameGraph;
use whiteout_engine::geometry::morph::MorphMesh;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::rng::XorShift64;
use whiteout_engine::scene::Scene;
use whiteout_engine::seam::{Bound, Technique};
use whiteout_engine::techniques::morph::face::face_rig;
use whiteout_engine::techniques::morph::twin::{blend_f64, Blended};
use whiteout_engine::techniques::morph::{Morph, Storage, BLOCK};

const CUBE: &str = "/usr/share/assimp/models/glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf";

use support::{gamma, U};

/// A context under the Khronos validation layers with synchronization validation.
fn context() -> Context {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    assert!(ctx.validation, "validation must be on");
    ctx
}

/// One mesh's `morph` outputs: vertices (forward layout: position, normal, uv) and tangents.
struct Output {
    vertices: Vec<[f32; 8]>,
    tangents: Vec<[f32; 4]>,
    /// The buffer as read back.
    raw: Vec<f32>,
}

type Binds = Vec<(rendergraph::ResourceId, Bound)>;

/// Adds readbacks of every output of a graph holding `morph`'s pass (slot 0), runs `prepare`
/// (which writes the weights), submits and reads back.
fn run<P: FnOnce()>(ctx: &Context, mut g: FrameGraph, binds: Binds, outs: Vec<BufferHandle>, prepare: P) -> Vec<Output> {
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut hosts = Vec::new();
    let mut sizes = Vec::new();
    for (k, v) in outs.iter().enumerate() {
        let size = g.buffer_desc(v.id()).unwrap().size;
        let mut host = g.import_buffer(&format!("morphed_{k}"), BufferDesc { size, usage: vk::BufferUsageFlags::empty() }, import);
        whiteout_engine::display::add_buffer_readback(&mut g, &format!("copy_morphed_{k}"), v, &mut host);
        g.export_buffer(&host);
        hosts.push(host.id());
        sizes.push(size);
    }
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readbacks: Vec<Buffer> = sizes.iter().map(|&s| Buffer::new(ctx, "morph_out", s, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap()).collect();
    for (&id, rb) in hosts.iter().zip(&readbacks) {
        exec.bind_buffer(id, rb.buffer);
    }
    for (id, b) in binds {
        match b {
            Bound::Buffer(buffer) => exec.bind_buffer(id, buffer),
            Bound::Image { image, view } => exec.bind_image(id, image, view),
        }
    }
    let slot = ctx.frame_slot("morph-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    prepare();
    exec.record(&gpu, slot.cmd, &FrameParams { width: 1, height: 1, ..Default::default() }.into()).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let floats: Vec<Vec<f32>> = readbacks.iter().map(|rb| support::floats(&rb.read_bytes().unwrap())).collect();
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    readbacks.into_iter().for_each(|rb| rb.destroy(ctx));
    floats
        .iter()
        .map(|f| {
            // n vertices of 8 floats, then n tangents of 4.
            let n = f.len() / 12;
            let (v, t) = f.split_at(8 * n);
            Output { vertices: v.chunks_exact(8).map(|v| v.try_into().unwrap()).collect(), tangents: t.chunks_exact(4).map(|t| t.try_into().unwrap()).collect(), raw: f.clone() }
        })
        .collect()
}

/// Runs a standalone `Morph` over `mesh` with `weights`; returns its output and the chunks the
/// GPU visited.
fn blend_on_gpu(ctx: &Context, mesh: &MorphMesh, weights: &[f32], skip: f32, storage: Storage) -> (Output, u32) {
    let mut morph = Morph::new(ctx, std::slice::from_ref(mesh), skip, storage).unwrap();
    morph.set_weights(0, weights, 0).unwrap();
    let (mut g, mut binds) = (FrameGraph::typed(), Vec::new());
    let outs = morph.add_pass(&mut g, &mut binds, 0);
    let out = run(ctx, g, binds, outs, || {}).pop().unwrap();
    let visited = morph.visited(0).unwrap()[0];
    morph.destroy(ctx);
    (out, visited)
}

fn base_of(mesh: &MorphMesh) -> Vec<([f32; 3], [f32; 3], [f32; 3])> {
    mesh.base.iter().zip(&mesh.tangents).map(|(v, t)| (v.position, v.normal, [t[0], t[1], t[2]])).collect()
}

/// Per vertex, per component: Σ_t |w_t·δ_t| over blended targets (position, normal, tangent)
/// and how many targets touch the vertex.
struct Magnitudes {
    sums: Vec<[[f64; 3]; 3]>,
    terms: Vec<u32>,
}

fn magnitudes(mesh: &MorphMesh, weights: &[f32], skip: f32) -> Magnitudes {
    let mut m = Magnitudes { sums: vec![[[0.0; 3]; 3]; mesh.base.len()], terms: vec![0; mesh.base.len()] };
    for (t, &w) in mesh.targets.iter().zip(weights) {
        if !(w.is_finite() && w.abs() > skip) {
            continue;
        }
        for (k, &v) in t.vertices.iter().enumerate() {
            let v = v as usize;
            m.terms[v] += 1;
            for c in 0..3 {
                m.sums[v][0][c] += (w as f64 * t.positions[k][c] as f64).abs();
                m.sums[v][1][c] += (w as f64 * t.normals[k][c] as f64).abs();
                m.sums[v][2][c] += (w as f64 * t.tangents[k][c] as f64).abs();
            }
        }
    }
    m
}

/// The normalised-vector bound: an unnormalised sum `a` known to within `e` per component
/// (f32 blending, γ_{m+1}·(|base| + Σ|w·δ|)) normalises to within `2|e|/|a|` of a/|a|; the
/// f32 normalisation itself (a 3-term dot product, γ_3 relative, halved by the square root;
/// inversesqrt within 2 ULP, 4U relative, per Vulkan's precision table; one multiply, U)
/// adds at most 8U per component.
fn unit_bound(sum: [f64; 3], e: [f64; 3]) -> f64 {
    let a = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
    let e = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    2.0 * e / a + 8.0 * U
}

/// Checks every vertex of `out` against the twin within the derived fp32 bounds; returns the
/// largest error over the bound seen (≤ 1).
fn check(mesh: &MorphMesh, out: &Output, twin: &[Blended], weights: &[f32], skip: f32) -> f64 {
    let mag = magnitudes(mesh, weights, skip);
    let mut worst: f64 = 0.0;
    for (v, r) in twin.iter().enumerate() {
        let g = gamma(mag.terms[v] as f64 + 1.0);
        let b = &mesh.base[v];
        let t0 = mesh.tangents[v];
        let pe: [f64; 3] = std::array::from_fn(|c| g * (b.position[c].abs() as f64 + mag.sums[v][0][c]));
        let ne: [f64; 3] = std::array::from_fn(|c| g * (b.normal[c].abs() as f64 + mag.sums[v][1][c]));
        let te: [f64; 3] = std::array::from_fn(|c| g * (t0[c].abs() as f64 + mag.sums[v][2][c]));
        let (nb, tb) = (unit_bound(r.normal_sum, ne), unit_bound(r.tangent_sum, te));
        let o = &out.vertices[v];
        for c in 0..3 {
            let checks = [(o[c] as f64, r.position[c], pe[c], "position"), (o[3 + c] as f64, r.normal[c], nb, "normal"), (out.tangents[v][c] as f64, r.tangent[c], tb, "tangent")];
            for (gpu, want, bound, what) in checks {
                let err = (gpu - want).abs();
                assert!(err <= bound, "vertex {v} {what}[{c}]: GPU {gpu} vs twin {want}: error {err:e} over the fp32 bound {bound:e}");
                worst = worst.max(err / bound.max(f64::MIN_POSITIVE));
            }
        }
        assert_eq!(out.tangents[v][3], t0[3], "vertex {v}: the handedness is not morphed");
        assert_eq!([o[6], o[7]], b.uv1, "vertex {v}: the light-map uv is copied");
    }
    worst
}

#[test]
fn random_weights_on_256_targets_match_the_f64_twin_within_fp32_rounding() {
    let ctx = context();
    let face = face_rig("face", 48, 256);
    let mut rng = XorShift64(0x3141_5926);
    let weights: Vec<f32> = (0..256).map(|_| rng.signed_f32()).collect();
    let skip = 1e-3;
    let (out, _) = blend_on_gpu(&ctx, &face, &weights, skip, Storage::Sparse);
    let twin = blend_f64(&base_of(&face), &face.targets, &weights, skip);
    let worst = check(&face, &out, &twin, &weights, skip);
    // The check is not vacuous: the blend moved the face, by more than the bounds.
    let moved = twin.iter().zip(&face.base).map(|(r, b)| (0..3).map(|c| (r.position[c] - b.position[c] as f64).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
    assert!(moved > 0.01, "256 random weights moved the face by only {moved}");
    println!("worst error / bound: {worst:.3}; largest displacement {moved:.4}");
    support::finish_clean(ctx);
}

/// Chunks a set of targets has, counted from their own vertex lists (not the packing): the
/// distinct 64-vertex blocks each touches.
fn blocks_touched(mesh: &MorphMesh, targets: &[usize]) -> u32 {
    targets
        .iter()
        .map(|&t| {
            let mut blocks: Vec<u32> = mesh.targets[t].vertices.iter().map(|&v| v / BLOCK as u32).collect();
            blocks.dedup();
            blocks.len() as u32
        })
        .sum()
}

#[test]
fn zero_weights_visit_nothing_and_active_targets_visit_only_their_blocks() {
    let ctx = context();
    let face = face_rig("face", 48, 256);
    let (out, visited) = blend_on_gpu(&ctx, &face, &[0.0; 256], 1e-3, Storage::Sparse);
    assert_eq!(visited, 0, "all-zero weights visited {visited} chunks");
    for (v, b) in face.base.iter().enumerate() {
        assert_eq!(out.vertices[v][..3], b.position, "vertex {v} moved with every weight 0");
    }
    // Weights at or below the threshold are skipped too; five targets above it visit exactly
    // the blocks they touch.
    let mut weights = vec![0.0005f32; 256];
    let on = [3usize, 17, 64, 130, 255];
    for &t in &on {
        weights[t] = 0.7;
    }
    let (_, visited) = blend_on_gpu(&ctx, &face, &weights, 1e-3, Storage::Sparse);
    let expected = blocks_touched(&face, &on);
    assert_eq!(visited, expected, "5 active targets: visited {visited} chunks, they touch {expected} blocks");
    let all: Vec<usize> = (0..256).collect();
    let (_, visited_all) = blend_on_gpu(&ctx, &face, &[0.5; 256], 1e-3, Storage::Sparse);
    assert_eq!(visited_all, blocks_touched(&face, &all));
    assert!(visited * 20 < visited_all, "5 of 256 targets cost {visited} chunks against {visited_all} for all");
    support::finish_clean(ctx);
}

#[test]
fn dense_storage_blends_what_sparse_blends() {
    let ctx = context();
    let face = face_rig("face", 32, 64);
    let mut rng = XorShift64(0x2718_2818);
    let weights: Vec<f32> = (0..64).map(|_| rng.next_f32()).collect();
    let (sparse, vs) = blend_on_gpu(&ctx, &face, &weights, 1e-3, Storage::Sparse);
    let (dense, vd) = blend_on_gpu(&ctx, &face, &weights, 1e-3, Storage::Dense);
    // Dense adds w·0 terms in the same target order: the same floats.
    assert_eq!(sparse.vertices, dense.vertices);
    assert_eq!(sparse.tangents, dense.tangents);
    let blocks = face.base.len().div_ceil(BLOCK) as u32;
    let active = weights.iter().filter(|w| w.abs() > 1e-3).count() as u32;
    assert_eq!(vd, active * blocks, "dense visits every block of every active target");
    assert!(vs < vd, "sparse visited {vs} chunks, dense {vd}");
    support::finish_clean(ctx);
}

#[test]
fn nan_and_infinite_weights_are_skipped_not_blended() {
    let ctx = context();
    let face = face_rig("face", 32, 32);
    let mut weights = vec![0.4f32; 32];
    weights[0] = f32::NAN;
    weights[5] = f32::INFINITY;
    weights[9] = f32::NEG_INFINITY;
    let (out, _) = blend_on_gpu(&ctx, &face, &weights, 1e-3, Storage::Sparse);
    assert!(out.vertices.iter().flatten().chain(out.tangents.iter().flatten()).all(|x| x.is_finite()), "a non-finite value left the pass");
    let mut clean = weights.clone();
    for k in [0, 5, 9] {
        clean[k] = 0.0;
    }
    let (reference, _) = blend_on_gpu(&ctx, &face, &clean, 1e-3, Storage::Sparse);
    assert_eq!(out.vertices, reference.vertices, "the broken weights count as 0");
    support::finish_clean(ctx);
}

/// The scene's morph technique, made on its own (the test drives its pass and reads its counts).
fn build_morph(ctx: &Context, objects: &SceneObjects) -> Morph {
    whiteout_engine::techniques::morph::build(ctx, &objects.shared_without_sky()).unwrap().expect("the scene has morph targets")
}

/// The frame's state, and `morph`'s weights for it (what `SceneObjects::prepare_frame` does for
/// the scene's own morph technique).
fn prepare(objects: &mut SceneObjects, morph: &mut Morph, params: &FrameParams) {
    let state = objects.prepare_frame(params).unwrap();
    morph.prepare_frame(&objects.scene, &state).unwrap();
}

/// The face scene's frame blends more than 128 targets at once, and the GPU visits exactly the
/// chunks the host listed for them.
#[test]
fn the_face_scene_blends_more_than_128_targets_at_once() {
    let ctx = context();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes");
    let scene = Scene::load(&dir.join("face.toml")).unwrap();
    let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
    let params = FrameParams { time: 1.3, width: 16, height: 16, ..Default::default() };
    let (mut g, mut binds) = (FrameGraph::typed(), Vec::new());
    let mut morph = build_morph(&ctx, &objects);
    let outs = morph.add_pass(&mut g, &mut binds, 0);
    assert_eq!(outs.len(), 2, "the face rig and the cube");
    let out = run(&ctx, g, binds, outs, || prepare(&mut objects, &mut morph, &params));
    let face = &objects.geometry.morphs[0];
    let skip_below = scene.block::<whiteout_engine::techniques::morph::MorphBlock>().expect("the [morph] block has defaults").skip_below;
    let above = morph.weights(0).iter().filter(|w| w.abs() > skip_below).count();
    assert!(above > 128, "the face has {above} of {} targets above the skip threshold at t = 1.3", face.targets.len());
    assert_eq!(morph.counts()[0].active_targets as usize, above);
    let on: Vec<usize> = (0..face.targets.len()).filter(|&t| morph.weights(0)[t].abs() > skip_below).collect();
    assert_eq!(morph.visited(0).unwrap()[0], blocks_touched(face, &on), "the GPU visited the active targets' blocks");
    assert!(out[0].vertices.iter().flatten().all(|x| x.is_finite()));
    morph.destroy(&ctx);
    objects.destroy(&ctx);
    support::finish_clean(ctx);
}

/// AnimatedMorphCube read with the `gltf` crate: its node's world matrix (f64, from the file's
/// TRS), the primitive's positions and its targets' position deltas, and its weight channel.
struct RawCube {
    world: glam::DMat4,
    positions: Vec<glam::DVec3>,
    targets: Vec<Vec<glam::DVec3>>,
    times: Vec<f64>,
    keys: Vec<Vec<f64>>,
}

fn raw_cube() -> RawCube {
    let (doc, buffers, _) = gltf::import(CUBE).unwrap();
    let node = doc.nodes().next().unwrap();
    let (t, r, s) = node.transform().decomposed();
    let world = glam::DMat4::from_scale_rotation_translation(glam::DVec3::from(s.map(f64::from)), glam::DQuat::from_array(r.map(f64::from)), glam::DVec3::from(t.map(f64::from)));
    let prim = node.mesh().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let v3 = |p: [f32; 3]| glam::DVec3::from(p.map(f64::from));
    let positions = reader.read_positions().unwrap().map(v3).collect();
    let targets = reader.read_morph_targets().map(|(p, _, _)| p.unwrap().map(v3).collect()).collect::<Vec<Vec<_>>>();
    let anim = doc.animations().next().unwrap();
    let channel = anim.channels().next().unwrap();
    let cr = channel.reader(|b| Some(&buffers[b.index()]));
    let times: Vec<f64> = cr.read_inputs().unwrap().map(f64::from).collect();
    let flat: Vec<f64> = match cr.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().map(f64::from).collect(),
        _ => panic!("the cube's channel animates weights"),
    };
    let n = targets.len();
    let keys = flat.chunks_exact(n).map(<[f64]>::to_vec).collect();
    RawCube { world, positions, targets, times, keys }
}

impl RawCube {
    /// The weights at `t` (looped over the last key time), linear between keys.
    fn weights(&self, t: f64) -> Vec<f64> {
        let t = t.rem_euclid(*self.times.last().unwrap());
        let k = self.times.iter().rposition(|&x| x <= t).unwrap_or(0).min(self.times.len() - 2);
        let s = ((t - self.times[k]) / (self.times[k + 1] - self.times[k])).clamp(0.0, 1.0);
        self.keys[k].iter().zip(&self.keys[k + 1]).map(|(a, b)| a + s * (b - a)).collect()
    }
}

#[test]
fn animated_morph_cube_follows_its_gltf_animation_at_three_times() {
    if !Path::new(CUBE).exists() {
        assert!(std::env::var_os("CI").is_none(), "{CUBE} is missing in CI (assimp-testmodels)");
        return;
    }
    let ctx = context();
    let raw = raw_cube();
    let text = format!("[scene]\nname = \"cube\"\n[[mesh]]\nname = \"cube\"\ngltf = \"{CUBE}\"\n[[instance]]\nmesh = \"cube\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\n");
    let scene = Scene::parse("cube.toml", &text, Path::new(".")).unwrap();
    let scale = raw.world.x_axis.truncate().length();
    let mut moved: f64 = 0.0;
    for t in [0.6, 1.9, 3.4] {
        let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
        let params = FrameParams { time: t, width: 16, height: 16, ..Default::default() };
        let (mut g, mut binds) = (FrameGraph::typed(), Vec::new());
        let mut morph = build_morph(&ctx, &objects);
        let outs = morph.add_pass(&mut g, &mut binds, 0);
        let out = run(&ctx, g, binds, outs, || prepare(&mut objects, &mut morph, &params));
        let w = raw.weights(t);
        assert!(w.iter().any(|&x| x > 0.05), "t = {t}: the animation is at rest ({w:?})");
        let out = &out[0];
        assert_eq!(out.vertices.len(), raw.positions.len());
        for (v, p) in raw.positions.iter().enumerate() {
            let morphed = *p + raw.targets.iter().zip(&w).map(|(d, &wt)| d[v] * wt).sum::<glam::DVec3>();
            let want = raw.world.transform_point3(morphed);
            moved = moved.max((want - raw.world.transform_point3(*p)).length());
            // Bound: the host's f32 transform of the base and of each delta (a 4-term f32
            // product-sum, γ_4, plus the f32 matrix's own entries, within 5U of |R|·s), the
            // f32 weight from the host's interpolation (U relative), then the GPU blend of
            // m + 1 terms (γ_{m+1}); in scene units with Σ_j |R_cj v_j| ≤ s·Σ_j |v_j|.
            let l1 = |d: glam::DVec3| scale * (d.x.abs() + d.y.abs() + d.z.abs());
            let deltas: f64 = raw.targets.iter().zip(&w).map(|(d, &wt)| wt.abs() * l1(d[v])).sum();
            let bound = (gamma(4.0) + 5.0 * U) * (l1(*p) + deltas) + U * deltas + gamma(raw.targets.len() as f64 + 1.0) * (l1(*p) * (1.0 + gamma(4.0)) + deltas);
            for c in 0..3 {
                let err = (out.vertices[v][c] as f64 - want[c]).abs();
                assert!(err <= bound, "t = {t}, vertex {v}[{c}]: GPU {} vs glTF {}: error {err:e} over {bound:e}", out.vertices[v][c], want[c]);
            }
        }
        morph.destroy(&ctx);
        objects.destroy(&ctx);
    }
    assert!(moved > 0.1, "the animation moved the cube's vertices by only {moved}");
    support::finish_clean(ctx);
}

#[path = "support/gltf_tree.rs"]
#[allow(dead_code)]
mod gltf_tree;

/// simple_skin (assimp-testmodels) with one morph target added to its skinned mesh, at weight
/// 0.8 (`mesh.weights`): each of its 10 vertices displaced by (0.1·k, 0.05, 0.02·k).
fn skinned_with_target() -> (PathBuf, Vec<[f64; 3]>) {
    let src = "/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf";
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    let deltas: Vec<[f32; 3]> = (0..10).map(|k| [0.1 * k as f32, 0.05, 0.02 * k as f32]).collect();
    let bytes: Vec<u8> = deltas.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("morph-skinned");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("deltas.bin"), &bytes).unwrap();
    doc["buffers"].as_array_mut().unwrap().push(serde_json::json!({ "uri": "deltas.bin", "byteLength": bytes.len() }));
    let b = doc["buffers"].as_array().unwrap().len() - 1;
    doc["bufferViews"].as_array_mut().unwrap().push(serde_json::json!({ "buffer": b, "byteOffset": 0, "byteLength": bytes.len() }));
    let v = doc["bufferViews"].as_array().unwrap().len() - 1;
    doc["accessors"].as_array_mut().unwrap().push(serde_json::json!({ "bufferView": v, "componentType": 5126, "count": 10, "type": "VEC3", "min": [0.0, 0.05, 0.0], "max": [0.9, 0.05, 0.18] }));
    let a = doc["accessors"].as_array().unwrap().len() - 1;
    doc["meshes"][0]["primitives"][0]["targets"] = serde_json::json!([{ "POSITION": a }]);
    doc["meshes"][0]["weights"] = serde_json::json!([0.8]);
    let path = dir.join("simple_skin_morph.gltf");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    (path, deltas.iter().map(|d| d.map(|c| c as f64)).collect())
}

/// A skinned mesh's morph targets are blended first (the morph pass, in bind space), and the
/// skinning pass skins the result: the GPU against the f64 reference of skin(p + w·δ), from
/// the raw file, at two key times of the animation.
#[test]
fn skinned_morph_targets_are_blended_before_skinning() {
    let ctx = context();
    let (path, deltas) = skinned_with_target();
    let text = format!("[scene]\nname = \"skin\"\n[[mesh]]\nname = \"skin\"\ngltf = \"{}\"\nalbedo = [0.5, 0.5, 0.5]\n[[instance]]\nmesh = \"skin\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 1.0, 0.0]\n", path.display());
    let scene = Scene::parse("skin.toml", &text, Path::new(".")).unwrap();
    let raw = gltf_tree::RawGltf::open(&path);
    let node = raw.skinned_nodes().pop().unwrap();
    // simple_skin has no normals: its vertices are the triangles' corners, in index order.
    let (doc, buffers, _) = gltf::import(&path).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let indices: Vec<u32> = prim.reader(|b| Some(&buffers[b.index()])).read_indices().unwrap().into_u32().collect();
    assert_eq!(indices.len(), node.vertices.len());
    for t in [1.0, 3.5] {
        let pose = raw.pose(t);
        assert!(pose.interpolated_depth.iter().all(|&d| d == 0), "t = {t} is a key time of every channel");
        let jm = raw.joint_matrices(node.skin, &pose);
        let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
        assert_eq!(objects.geometry.morphs.len(), 1);
        let k = objects.geometry.morphs[0].skinned.expect("the morph mesh is the skinned mesh's");
        let (mut g, mut binds) = (FrameGraph::typed(), Vec::new());
        let mut morph = build_morph(&ctx, &objects);
        let skinning = whiteout_engine::techniques::skinning::build(&ctx, &objects.shared_without_sky()).unwrap().expect("the scene has a skinned mesh");
        let morph_out = morph.add_pass(&mut g, &mut binds, 0).remove(0);
        let mut skinned = skinning.add_pass_morphed(&mut g, &objects.geometry.skinned, 0, &[(k, morph_out)]);
        let params = FrameParams { time: t, width: 16, height: 16, ..Default::default() };
        let out = run(&ctx, g, binds, vec![skinned.remove(k)], || prepare(&mut objects, &mut morph, &params));
        // A skinned buffer holds 8 floats per vertex (no tangents after them).
        let gpu: Vec<&[f32]> = out[0].raw.chunks_exact(8).collect();
        assert_eq!(gpu.len(), node.vertices.len());
        let mut moved: f64 = 0.0;
        for (c, v) in node.vertices.iter().enumerate() {
            let d = DVec3::from(deltas[indices[c] as usize]) * 0.8;
            let morphed = gltf_tree::Vertex { position: v.position + d, ..*v };
            let want = gltf_tree::blend(&jm, &morphed);
            moved = moved.max((want - gltf_tree::blend(&jm, v)).length());
            // Bound: the morph's add (one rounding of p + w·δ, with w·δ one more) carried
            // through the blended joint matrix, and the skinning's f32 blend as the skinning
            // test derives it at a key time (no pose term): (U + γ_4 + γ_4(1 + γ_4)(1 + U))·M_i,
            // M_i = Σ_k |w_k| Σ_j |J_k,ij| |p̃_j|.
            let p = morphed.position.extend(1.0).to_array();
            for i in 0..3 {
                let m: f64 = (0..4).map(|k| v.weights[k].abs() * (0..4).map(|j| (jm[v.joints[k]].col(j)[i] * p[j]).abs()).sum::<f64>()).sum();
                let jl: f64 = (0..4).map(|k| v.weights[k].abs() * (0..3).map(|j| jm[v.joints[k]].col(j)[i].abs() * (v.position[j].abs() + d[j].abs())).sum::<f64>()).sum();
                let bound = (U + gamma(4.0) + gamma(4.0) * (1.0 + gamma(4.0)) * (1.0 + U)) * m + gamma(2.0) * jl;
                let err = (gpu[c][i] as f64 - want[i]).abs();
                assert!(err <= bound, "t = {t}, vertex {c}[{i}]: GPU {} vs reference {}: error {err:e} over {bound:e}", gpu[c][i], want[i]);
            }
        }
        assert!(moved > 0.05, "the target moved the skinned vertices by only {moved}");
        morph.destroy(&ctx);
        skinning.destroy(&ctx);
        objects.destroy(&ctx);
    }
    support::finish_clean(ctx);
}

/// The passes of one `whiteout` frame that read `name` (a graph resource, its first version),
/// from the planned graph's DOT (the null device plans what lavapipe plans, `null_device.rs`).
fn readers_in_whiteout(name: &str) -> Vec<String> {
    let (dir, _) = support::built_in_scenes();
    let scene = Scene::load(&dir.join("whiteout.toml")).unwrap();
    let null = Context::null(whiteout_engine::context::null::LAVAPIPE);
    let objects = SceneObjects::new(&null, &scene).unwrap();
    let (graph, _) = objects.build(whiteout_engine::frame::Target::Capture, Default::default(), 640, 360);
    let dot = graph.to_dot(&graph.compile(null.requirements().as_ref()).unwrap());
    objects.destroy(&null);
    let node = |label: &str| dot.lines().find(|l| l.contains(&format!("label=\"{label}\""))).and_then(|l| l.split_whitespace().next()).map(str::to_string);
    let r = node(&format!("{name}@v1")).unwrap_or_else(|| panic!("no resource {name} in the whiteout graph"));
    let arrow = format!("{r} -> ");
    dot.lines()
        .filter_map(|l| l.trim().strip_prefix(&arrow))
        .map(|p| p.trim_end_matches(';').to_string())
        .filter_map(|p| dot.lines().find(|l| l.trim().starts_with(&format!("{p} [shape=box"))).and_then(|l| l.split('"').nth(1)).map(str::to_string))
        .collect()
}

/// The shadow map, the PRT cube capture and forward of the same frame all read the face's
/// morphed vertices, and the shadow map and forward the skinned ones (the frame graph orders
/// them after `morph` and `skinning`; `barrier_mutation.rs` shows sync validation flags each of
/// those barriers when it is removed, and passes with none removed).
#[test]
fn one_frame_s_shadow_capture_and_forward_read_the_morphed_and_skinned_buffers() {
    let morphed = readers_in_whiteout("morphed_whiteout.face");
    for p in ["shadow_map", "cube_capture", "forward"] {
        assert!(morphed.iter().any(|q| q == p), "{p} does not read the morphed face: readers {morphed:?}");
    }
    let skinned = readers_in_whiteout("skinned_Torso");
    for p in ["shadow_map", "forward"] {
        assert!(skinned.iter().any(|q| q == p), "{p} does not read the skinned torso: readers {skinned:?}");
    }
}
