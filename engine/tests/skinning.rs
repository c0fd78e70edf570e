//! The `skinning` compute pass against an independent f64 reference, at several animation
//! times, under validation, on simple_skin (Debian's assimp-testmodels) and on the 54-joint
//! BCN_Epileptic character (assimp-testmodels' .X file converted to glTF by ci/setup.sh).
//!
//! The reference (`support/gltf_tree.rs`) evaluates the node tree from the raw glTF data with
//! the `gltf` crate and its own keyframe interpolation; it shares no code with the engine's
//! loader, animation sampler or joint matrices, which build what the GPU is given, so an error
//! there shows up here instead of being reproduced on both sides.
mod support;
#[path = "support/gltf_tree.rs"]
mod gltf_tree;

use ash::vk;
use glam::{DMat4, DVec3};
use gltf_tree::{RawGltf, SkinnedNode, Vertex};
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport};
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::frame_state::FrameGraph;
use whiteout_engine::memory::Buffer;
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::skinning::SKINNED_STRIDE;

const SIMPLE_SKIN: &str = "/usr/share/assimp/models/glTF2/simple_skin/simple_skin.gltf";
/// Made by ci/setup.sh (`assimp export` of assimp-testmodels' BCN_Epileptic.X).
const EPILEPTIC: &str = "/root/.cache/whiteout/assets/epileptic.glb";

use support::{gamma, U};

/// A one-mesh scene holding the glTF file at `path`.
fn scene(path: &str) -> Scene {
    let text = format!(
        "[scene]\nname = \"skin\"\n[[mesh]]\nname = \"skin\"\ngltf = \"{path}\"\n[[instance]]\nmesh = \"skin\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 1.0, 4.0]\ntarget = [0.0, 1.0, 0.0]\n"
    );
    Scene::parse("skin.toml", &text, Path::new(".")).unwrap()
}

/// GPU skinned positions of the scene's skinned meshes (in the engine's order) at time `t`.
fn gpu_positions(ctx: &Context, path: &str, t: f64) -> Vec<Vec<[f32; 3]>> {
    let mut objects = SceneObjects::new(ctx, &scene(path)).unwrap();
    let sizes: Vec<u64> = objects.geometry.skinned.iter().map(|m| m.vertices.len() as u64 * SKINNED_STRIDE).collect();
    let mut g = FrameGraph::typed();
    let skinning = whiteout_engine::techniques::skinning::build(ctx, &objects.shared_without_sky()).unwrap().expect("the scene has skinned meshes");
    let outs = skinning.add_pass(&mut g, &objects.geometry.skinned, 0);
    let mut hosts = Vec::new();
    for (k, (out, &size)) in outs.iter().zip(&sizes).enumerate() {
        let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
        let mut host = g.import_buffer(&format!("skinned_out_{k}"), BufferDesc { size, usage: vk::BufferUsageFlags::empty() }, import);
        whiteout_engine::display::add_buffer_readback(&mut g, &format!("copy_skinned_{k}"), out, &mut host);
        g.export_buffer(&host);
        hosts.push(host.id());
    }
    let plan = compile(ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readbacks: Vec<Buffer> = sizes
        .iter()
        .map(|&size| Buffer::new(ctx, "skinned_out", size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap())
        .collect();
    for (&id, rb) in hosts.iter().zip(&readbacks) {
        exec.bind_buffer(id, rb.buffer);
    }
    let params = FrameParams { time: t, width: 16, height: 16, ..Default::default() };
    let slot = ctx.frame_slot("skinning-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    let state = objects.prepare_frame(&params).unwrap();
    exec.record(&gpu, slot.cmd, &state).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let out = readbacks.iter().map(|rb| support::floats(&rb.read_bytes().unwrap()).chunks_exact(8).map(|v| [v[0], v[1], v[2]]).collect()).collect();
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    readbacks.into_iter().for_each(|rb| rb.destroy(ctx));
    skinning.destroy(ctx);
    objects.destroy(ctx);
    out
}

/// `Σ_k |w_k| Σ_j |J_k,ij| |p̃_j|` for coordinate `i`, p̃ = (p, 1): the size of what the f32
/// products and sums producing coordinate `i` add up, which scales their rounding.
fn magnitude(jm: &[DMat4], v: &Vertex, i: usize) -> f64 {
    let p = v.position.extend(1.0).to_array();
    (0..4).map(|k| v.weights[k].abs() * (0..4).map(|j| (jm[v.joints[k]].col(j)[i] * p[j]).abs()).sum::<f64>()).sum()
}

/// The diagonal of the box around the world origin, every node origin and every point a
/// joint matrix of a nonzero weight takes a vertex to: a bound on the world distance between
/// any node on a joint's chain and any point its matrices act on.
fn extent(pose: &gltf_tree::Pose, jm: &[DMat4], vertices: &[Vertex]) -> f64 {
    let origins = pose.world.iter().flatten().map(|w| w.w_axis.truncate());
    let influenced = vertices.iter().flat_map(|v| (0..4).filter(|&k| v.weights[k] != 0.0).map(|k| jm[v.joints[k]].transform_point3(v.position)));
    let (lo, hi) = origins.chain(influenced).fold((DVec3::ZERO, DVec3::ZERO), |(lo, hi), p| (lo.min(p), hi.max(p)));
    (hi - lo).length()
}

/// The reference positions of `node`'s vertices at the pose, each with the largest difference
/// an f32 GPU path may show per coordinate.
///
/// Derivation. The GPU (glsl/skinning/skin.comp) forms `m = Σ_k w_k · J̃_k` and `m · p̃` in
/// f32, where J̃_k is the f32 joint matrix the host uploads; the exact result is
/// `Σ_k w_k · J_k · p̃` with J_k as the reference computes it (f64: its own error, ~1e-16
/// relative, is negligible). p and w are f32 in the file, so the same on both sides. With
/// M_i = `magnitude(i)`, coordinate i can differ by:
/// 1. J̃ is J rounded to f32 entry by entry (relative U): ≤ U · M_i;
/// 2. each entry of m is 4 products and 3 sums: ≤ γ_4 · Σ_k |w_k||J_k,ij|, i.e. ≤ γ_4 · M_i on p̃;
/// 3. m · p̃ is 4 products and 3 sums (p̃_3 = 1): ≤ γ_4 · Σ_j |m_ij||p̃_j| ≤ γ_4 (1 + γ_4)(1 + U) M_i;
/// 4. the pose behind J̃: the host interpolates each animated channel and keeps the value as
///    f32 (a value at a key is the key itself, exact). On a node l with such a value, the
///    local transform `T R S` acting on a point x errs by ≤ U|t| (translation) + U|Sx| (scale)
///    + 8U|Sx| (a unit quaternion rounded to q + e, |e| ≤ 2U, turns by ≤ 2|e| and, through the
///    unit-quaternion matrix formula `(1 − |q|²) I + |q|² R`, stretches by ≤ 4|e|) + 1.6U|Sx|
///    (a normalised lerp standing in for slerp between keys with cos θ > 0.9999 turns by
///    ≤ 9.1e-8 rad less or more). Under the (uniformly scaled) parent, |t| and |Sx| become
///    world distances between node origins and points the matrices act on, each ≤ E =
///    `extent`. Over the d such nodes on a joint's chain (`chain_depth`) and weights summing
///    to W = Σ_k |w_k|: ≤ 11.6 · U · d · E · W.
///
/// Tolerance_i = (U + γ_4 + γ_4 (1 + γ_4)(1 + U)) · M_i + 11.6 · U · d · E · W.
fn reference(raw: &RawGltf, node: &SkinnedNode, pose: &gltf_tree::Pose) -> Vec<([f64; 3], [f64; 3])> {
    let jm = raw.joint_matrices(node.skin, pose);
    let pose_term = 11.6 * U * raw.chain_depth(node.skin, pose) as f64 * extent(pose, &jm, &node.vertices);
    let gpu = U + gamma(4.0) + gamma(4.0) * (1.0 + gamma(4.0)) * (1.0 + U);
    node.vertices
        .iter()
        .map(|v| {
            let w: f64 = v.weights.iter().map(|w| w.abs()).sum();
            let tolerance = std::array::from_fn(|i| gpu * magnitude(&jm, v, i) + pose_term * w);
            (gltf_tree::blend(&jm, v).to_array(), tolerance)
        })
        .collect()
}

/// Whether `path` exists; under CI (`CI` set) a missing asset fails instead of skipping.
fn present(path: &str) -> bool {
    if Path::new(path).exists() {
        return true;
    }
    assert!(std::env::var_os("CI").is_none(), "{path} is missing in CI (ci/setup.sh installs it)");
    eprintln!("skipping: {path} is missing (ci/setup.sh installs it)");
    false
}

/// Compares the GPU with the reference on every skinned vertex of `path` at three times of
/// its animation (f32 values, as the engine samples at f32 times); `joints` and `vertices`
/// pin down which file was read.
fn gpu_matches_reference(path: &str, joints: usize, vertices: usize) {
    if !present(path) {
        return;
    }
    let raw = RawGltf::open(Path::new(path));
    let nodes = raw.skinned_nodes();
    assert_eq!(nodes.iter().map(|n| raw.joint_count(n.skin)).max(), Some(joints), "{path}: joints");
    assert_eq!(nodes.iter().map(|n| n.vertices.len()).sum::<usize>(), vertices, "{path}: skinned vertices");
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let duration = raw.duration();
    assert!(duration > 0.0, "{path} is animated");
    let mut moved = 0.0f64;
    for t in [0.0, 0.3 * duration, 0.77 * duration].map(|t| t as f32 as f64) {
        let pose = raw.pose(t);
        assert!(pose.uniform_scales, "{path}: the tolerance's pose term assumes uniform scales");
        let got = gpu_positions(&ctx, path, t);
        assert_eq!(got.len(), nodes.len(), "{path}: one GPU skinned mesh per skinned node");
        let (mut worst, mut worst_ratio, mut widest, mut failures) = (0.0f64, 0.0f64, 0.0f64, Vec::new());
        for (node, got) in nodes.iter().zip(&got) {
            let want = reference(&raw, node, &pose);
            assert_eq!(got.len(), want.len(), "{path}: node {} vertices", node.node);
            for (k, (a, (b, tol))) in got.iter().zip(&want).enumerate() {
                for c in 0..3 {
                    let e = (a[c] as f64 - b[c]).abs();
                    (worst, worst_ratio, widest) = (worst.max(e), worst_ratio.max(e / tol[c]), widest.max(tol[c]));
                    if !(e <= tol[c]) {
                        failures.push(format!("node {} vertex {k}[{c}]: GPU {a:?}, reference {b:?}, |Δ| {e:.3e} > {:.3e}", node.node, tol[c]));
                    }
                }
                let rest = node.vertices[k].position;
                moved = moved.max((0..3).map(|c| (a[c] as f64 - rest[c]).abs()).fold(0.0, f64::max));
            }
        }
        eprintln!("{path} t={t}: worst |GPU − reference| {worst:.3e}, at most {:.1}% of a tolerance (tolerances ≤ {widest:.3e})", 100.0 * worst_ratio);
        assert!(failures.is_empty(), "{path} t={t}: {} coordinates out of tolerance, first: {}", failures.len(), failures[0]);
    }
    assert!(moved > 0.1, "{path}: the animation must move the vertices (max {moved})");
    support::finish_clean(ctx);
}

#[test]
fn gpu_skinning_matches_the_f64_reference_on_simple_skin() {
    // Two joints; no NORMAL, so the engine's vertices are the 24 unwelded triangle corners.
    gpu_matches_reference(SIMPLE_SKIN, 2, 24);
}

#[test]
fn gpu_skinning_matches_the_f64_reference_on_the_54_joint_character() {
    gpu_matches_reference(EPILEPTIC, 54, 3014);
}
