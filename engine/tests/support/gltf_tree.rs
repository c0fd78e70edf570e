//! An f64 skinning reference built straight from a glTF file with the `gltf` crate, for the
//! GPU skinning test.
//!
//! Independent of the engine: nothing here calls `whiteout_engine`. The engine's loader,
//! keyframe sampler (`sample_animation`), node-tree walk (`joint_world_matrices_f64`), joint
//! matrices (`joint_matrices_f64`) and CPU skinning (`skin_positions_f64`) are what build the
//! matrices uploaded to the GPU, so a reference sharing any of them would agree with the GPU
//! by construction. This module instead reads the raw accessors (node TRS / matrices,
//! animation samplers, inverse bind matrices, POSITION / JOINTS_0 / WEIGHTS_0), interpolates
//! the keyframes itself, walks the node tree recursively from the scene's roots and blends the
//! joints in f64, following the glTF 2.0 specification (§3.5 nodes, §3.7.3 skins, §3.11 and
//! Appendix C animation). Only `glam`'s f64 matrix products are shared with the engine.
//!
//! Conventions (those of the specification, and of the engine's vertex buffer):
//! - keys are used as stored: rotation keys are not renormalised (the spec requires unit
//!   quaternions), weights are not renormalised (the shader reads them as stored);
//! - times outside the keys clamp to the first / last key (Appendix C);
//! - the transform of the node holding a skinned mesh is not applied (§3.7.3);
//! - a primitive without NORMAL gets flat normals (§3.7.2.1: "client implementations MUST
//!   calculate flat normals"), which makes every triangle corner its own vertex, in index order.
use glam::{DMat4, DVec3, DVec4};
use gltf::animation::{Interpolation, Property};
use std::path::Path;

/// A glTF document with its buffers.
pub struct RawGltf {
    doc: gltf::Document,
    buffers: Vec<gltf::buffer::Data>,
}

/// What a skinning pass reads for one vertex, in f64.
#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    pub position: DVec3,
    /// Indices into the skin's joint list.
    pub joints: [usize; 4],
    pub weights: [f64; 4],
}

/// The vertices of one skinned node (a node with a mesh and a skin), in the order a flat vertex
/// stream of its primitives has them.
pub struct SkinnedNode {
    pub node: usize,
    pub skin: usize,
    pub vertices: Vec<Vertex>,
}

/// The node tree at one time: every reachable node's world matrix, and how many nodes with an
/// interpolated (not key) value lie on its path from the scene root, itself included.
pub struct Pose {
    pub world: Vec<Option<DMat4>>,
    pub interpolated_depth: Vec<usize>,
    /// Every local transform scales x, y and z alike (to 1e-6 relative).
    pub uniform_scales: bool,
}

/// One T/R/S channel of an animation, its keys as the file stores them (widened to f64).
struct Track {
    node: usize,
    property: Property,
    interpolation: Interpolation,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

/// A node's local transform as T, R (x, y, z, w) and S.
#[derive(Clone, Copy)]
struct Trs {
    t: [f64; 3],
    r: [f64; 4],
    s: [f64; 3],
}

impl RawGltf {
    /// Reads `path` (.gltf or .glb) and its buffers (images are not needed, so not decoded).
    pub fn open(path: &Path) -> RawGltf {
        let gltf::Gltf { document, blob } = gltf::Gltf::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let buffers = gltf::import_buffers(&document, path.parent(), blob).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        RawGltf { doc: document, buffers }
    }

    fn data<'s>(&'s self) -> impl Clone + for<'b> Fn(gltf::Buffer<'b>) -> Option<&'s [u8]> {
        |b| self.buffers.get(b.index()).map(|d| &d.0[..])
    }

    /// The last key time over animation 0's samplers (0 without an animation).
    pub fn duration(&self) -> f64 {
        self.tracks().iter().filter_map(|t| t.times.last().copied()).fold(0.0, f64::max)
    }

    /// The joint count of skin `skin`.
    pub fn joint_count(&self, skin: usize) -> usize {
        self.doc.skins().nth(skin).expect("skin").joints().count()
    }

    /// Animation 0's translation, rotation and scale channels (morph weights move no joint).
    fn tracks(&self) -> Vec<Track> {
        let Some(anim) = self.doc.animations().next() else { return Vec::new() };
        anim.channels().filter_map(|ch| self.track(&ch)).collect()
    }

    fn track(&self, ch: &gltf::animation::Channel) -> Option<Track> {
        use gltf::animation::util::ReadOutputs;
        let interpolation = ch.sampler().interpolation();
        assert!(interpolation != Interpolation::CubicSpline, "the reference has no CUBICSPLINE (these assets use none)");
        let reader = ch.reader(self.data());
        let times: Vec<f64> = reader.read_inputs().expect("sampler input").map(f64::from).collect();
        let widen = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>();
        let values: Vec<Vec<f64>> = match reader.read_outputs().expect("sampler output") {
            ReadOutputs::Translations(it) => it.map(|v| widen(&v)).collect(),
            ReadOutputs::Rotations(it) => it.into_f32().map(|v| widen(&v)).collect(),
            ReadOutputs::Scales(it) => it.map(|v| widen(&v)).collect(),
            ReadOutputs::MorphTargetWeights(_) => return None,
        };
        assert_eq!(times.len(), values.len(), "one value per key (LINEAR / STEP)");
        Some(Track { node: ch.target().node().index(), property: ch.target().property(), interpolation, times, values })
    }

    /// Every node's local transform at time `t` (the file's TRS overridden by the animated
    /// channels, or the file's matrix for a node given by one, which must not be animated), and
    /// whether a channel interpolates it at `t`; and whether every scale is uniform (x, y, z
    /// alike to 1e-6 relative; for a matrix node, its first three columns' lengths).
    fn locals(&self, t: f64) -> (Vec<DMat4>, Vec<bool>, bool) {
        let mut trs: Vec<Option<Trs>> = self.doc.nodes().map(|n| rest_trs(&n)).collect();
        let mut interpolated = vec![false; trs.len()];
        for track in self.tracks() {
            let v = sample(&track, t);
            let local = trs[track.node].as_mut().expect("glTF forbids animating a node given by a matrix");
            match track.property {
                Property::Translation => local.t = [v[0], v[1], v[2]],
                Property::Rotation => local.r = [v[0], v[1], v[2], v[3]],
                Property::Scale => local.s = [v[0], v[1], v[2]],
                Property::MorphTargetWeights => unreachable!("dropped by track()"),
            }
            interpolated[track.node] |= track.interpolates(t);
        }
        let matrices: Vec<DMat4> = self.doc.nodes().zip(&trs).map(|(n, trs)| trs.map_or_else(|| file_matrix(&n), |x| trs_matrix(&x))).collect();
        let scales = matrices.iter().zip(&trs).map(|(m, trs)| trs.map_or_else(|| [m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate().length()), |x| x.s.map(f64::abs)));
        let uniform = scales.into_iter().all(|s| (s[0] - s[1]).abs().max((s[0] - s[2]).abs()) <= 1e-6 * s[0]);
        (matrices, interpolated, uniform)
    }

    /// The node tree at time `t`, walked recursively from the default scene's (or scene 0's)
    /// roots: world = parent's world · local.
    pub fn pose(&self, t: f64) -> Pose {
        let (locals, interpolated, uniform_scales) = self.locals(t);
        let mut pose = Pose { world: vec![None; locals.len()], interpolated_depth: vec![0; locals.len()], uniform_scales };
        let scene = self.doc.default_scene().or_else(|| self.doc.scenes().next()).expect("a scene");
        for root in scene.nodes() {
            walk(&root, DMat4::IDENTITY, 0, &locals, &interpolated, &mut pose);
        }
        pose
    }

    /// `world(joint_i) · inverseBindMatrix_i` for every joint of skin `skin` (§3.7.3).
    pub fn joint_matrices(&self, skin: usize, pose: &Pose) -> Vec<DMat4> {
        let skin = self.doc.skins().nth(skin).expect("skin");
        let ibms: Vec<DMat4> = match skin.reader(self.data()).read_inverse_bind_matrices() {
            Some(it) => it.map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))).collect(),
            None => vec![DMat4::IDENTITY; skin.joints().count()],
        };
        skin.joints()
            .zip(ibms)
            .map(|(j, ibm)| pose.world[j.index()].unwrap_or_else(|| panic!("joint node {} is not in the scene", j.index())) * ibm)
            .collect()
    }

    /// The most interpolated nodes on any path from a root to a joint of skin `skin`.
    pub fn chain_depth(&self, skin: usize, pose: &Pose) -> usize {
        self.doc.skins().nth(skin).expect("skin").joints().map(|j| pose.interpolated_depth[j.index()]).max().unwrap_or(0)
    }

    /// The skinned nodes in node order, each with the vertices of its skinned primitives.
    pub fn skinned_nodes(&self) -> Vec<SkinnedNode> {
        let mut out = Vec::new();
        for node in self.doc.nodes() {
            let (Some(mesh), Some(skin)) = (node.mesh(), node.skin()) else { continue };
            let vertices: Vec<Vertex> = mesh.primitives().flat_map(|p| self.primitive_vertices(&p)).collect();
            if !vertices.is_empty() {
                out.push(SkinnedNode { node: node.index(), skin: skin.index(), vertices });
            }
        }
        out
    }

    /// A primitive's vertices as stored, or unwelded into index order when it has no NORMAL.
    /// Empty without JOINTS_0 / WEIGHTS_0 (not skinned).
    fn primitive_vertices(&self, prim: &gltf::Primitive) -> Vec<Vertex> {
        let reader = prim.reader(self.data());
        let (Some(joints), Some(weights)) = (reader.read_joints(0), reader.read_weights(0)) else { return Vec::new() };
        let positions = reader.read_positions().expect("POSITION");
        let stored: Vec<Vertex> = positions
            .zip(joints.into_u16().zip(weights.into_f32()))
            .map(|(p, (j, w))| Vertex { position: DVec3::from_array(p.map(f64::from)), joints: j.map(usize::from), weights: w.map(f64::from) })
            .collect();
        if reader.read_normals().is_some() {
            return stored;
        }
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles, "flat-normal unwelding is only written for TRIANGLES");
        let indices: Vec<u32> = reader.read_indices().map_or_else(|| (0..stored.len() as u32).collect(), |i| i.into_u32().collect());
        indices.iter().map(|&i| stored[i as usize]).collect()
    }
}

/// Linear blend skinning in f64: `Σ_k w_k · J[j_k] · p` (§3.7.3), weights as stored.
pub fn blend(joint_matrices: &[DMat4], v: &Vertex) -> DVec3 {
    (0..4).map(|k| v.weights[k] * joint_matrices[v.joints[k]].transform_point3(v.position)).sum()
}

/// The world transforms below `node`, depth-first.
fn walk(node: &gltf::Node, parent: DMat4, depth: usize, locals: &[DMat4], interpolated: &[bool], pose: &mut Pose) {
    let i = node.index();
    assert!(pose.world[i].is_none(), "node {i} is reached twice (glTF requires a tree)");
    let world = parent * locals[i];
    let depth = depth + usize::from(interpolated[i]);
    pose.world[i] = Some(world);
    pose.interpolated_depth[i] = depth;
    for child in node.children() {
        walk(&child, world, depth, locals, interpolated, pose);
    }
}

impl Track {
    /// Whether the value at `t` is computed from two keys rather than being one of them.
    fn interpolates(&self, t: f64) -> bool {
        let inside = self.times[0] < t && t < self.times[self.times.len() - 1];
        inside && self.interpolation != Interpolation::Step && !self.times.contains(&t)
    }
}

/// The channel's value at `t` (Appendix C): clamped outside the keys, STEP holds the earlier
/// key, LINEAR lerps translations and scales and slerps rotations.
fn sample(track: &Track, t: f64) -> Vec<f64> {
    let (times, values) = (&track.times, &track.values);
    let last = times.len() - 1;
    if t <= times[0] {
        return values[0].clone();
    }
    if t >= times[last] {
        return values[last].clone();
    }
    // times[k] <= t < times[k + 1]
    let k = (0..last).rev().find(|&k| times[k] <= t).expect("t is after the first key");
    if track.interpolation == Interpolation::Step {
        return values[k].clone();
    }
    let s = (t - times[k]) / (times[k + 1] - times[k]);
    let (a, b) = (&values[k], &values[k + 1]);
    if track.property == Property::Rotation {
        return slerp(a, b, s).to_vec();
    }
    a.iter().zip(b).map(|(a, b)| a + s * (b - a)).collect()
}

/// Shoemake's slerp along the shorter arc: `sin((1−s)θ)/sin θ · a + sin(sθ)/sin θ · b` with
/// `cos θ = |a·b|` (b negated when a·b < 0); a plain lerp once θ is too small for the ratio.
fn slerp(a: &[f64], b: &[f64], s: f64) -> [f64; 4] {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let sign = if dot < 0.0 { -1.0 } else { 1.0 };
    let theta = (dot * sign).min(1.0).acos();
    let (wa, wb) = if theta < 1e-9 {
        (1.0 - s, s)
    } else {
        (((1.0 - s) * theta).sin() / theta.sin(), (s * theta).sin() / theta.sin())
    };
    std::array::from_fn(|i| wa * a[i] + sign * wb * b[i])
}

/// The node's file TRS, or `None` for a node given by a matrix.
fn rest_trs(node: &gltf::Node) -> Option<Trs> {
    match node.transform() {
        gltf::scene::Transform::Matrix { .. } => None,
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            Some(Trs { t: translation.map(f64::from), r: rotation.map(f64::from), s: scale.map(f64::from) })
        }
    }
}

fn file_matrix(node: &gltf::Node) -> DMat4 {
    DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)))
}

/// `T · R · S` (§3.5.2), R from the (unit) quaternion x, y, z, w by the usual formula.
fn trs_matrix(trs: &Trs) -> DMat4 {
    let [x, y, z, w] = trs.r;
    let [sx, sy, sz] = trs.s;
    let c0 = DVec4::new(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + z * w), 2.0 * (x * z - y * w), 0.0);
    let c1 = DVec4::new(2.0 * (x * y - z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + x * w), 0.0);
    let c2 = DVec4::new(2.0 * (x * z + y * w), 2.0 * (y * z - x * w), 1.0 - 2.0 * (x * x + y * y), 0.0);
    let [tx, ty, tz] = trs.t;
    DMat4::from_cols(c0 * sx, c1 * sy, c2 * sz, DVec4::new(tx, ty, tz, 1.0))
}
