//! `load_gltf`: the whole document as a [`GltfScene`], plus the node tree (local TRS, parents,
//! world transforms) and skins.

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, Mat4, Quat, Vec3};

use super::gltf_anim::{self, Animation, Pose};
use super::gltf_file::{self, GltfFile};
use super::gltf_material::{self, Image, Material};
use super::gltf_mesh::{self, Mesh, MissingNormals};
use super::accessor;
use super::error::{guard, AssetError, ErrorKind};

/// Options for [`load_gltf_with`].
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadOptions {
    pub missing_normals: MissingNormals,
    /// Skip decoding images (materials still name them by index; `images` is then empty).
    pub skip_images: bool,
    /// Decode images only if some material has a normal texture (for a mesh that draws its
    /// normal texture alone, the PRT hero with the scene's material).
    pub images_only_for_normal_textures: bool,
}

/// A local transform: translation, rotation (unit quaternion), scale; M = T · R · S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl Trs {
    pub const IDENTITY: Trs = Trs {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// The same matrix built in f64 from the f32 components (for references).
    pub fn matrix_f64(&self) -> DMat4 {
        DMat4::from_scale_rotation_translation(
            self.scale.as_dvec3(),
            DQuat::from_xyzw(
                self.rotation.x as f64,
                self.rotation.y as f64,
                self.rotation.z as f64,
                self.rotation.w as f64,
            ),
            self.translation.as_dvec3(),
        )
    }
}

impl Default for Trs {
    fn default() -> Self {
        Trs::IDENTITY
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub name: Option<String>,
    /// Rest (file) transform. A node given by `matrix` is decomposed into TRS here.
    pub local: Trs,
    /// The node's `matrix` as written, if it had one; used for the world transform while the
    /// node is at rest, so no decomposition error creeps in.
    pub matrix: Option<Mat4>,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    pub mesh: Option<usize>,
    pub skin: Option<usize>,
    /// `node.weights` (overrides the mesh's default morph weights).
    pub weights: Option<Vec<f32>>,
    /// World transform at rest: product of the ancestors' local matrices and this one's.
    pub world: Mat4,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    pub name: Option<String>,
    /// Node index of each joint; `JOINTS_0` values index this list.
    pub joints: Vec<usize>,
    /// One per joint (identity when the file has none).
    pub inverse_bind_matrices: Vec<Mat4>,
    pub skeleton: Option<usize>,
}

/// Everything `load_gltf` read, as plain CPU data.
#[derive(Clone, Debug)]
pub struct GltfScene {
    pub path: PathBuf,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub images: Vec<Image>,
    pub nodes: Vec<Node>,
    /// Root nodes of the default scene (or scene 0; or every parentless node if none).
    pub roots: Vec<usize>,
    /// Node indices with parents before children.
    pub order: Vec<usize>,
    pub skins: Vec<Skin>,
    pub animations: Vec<Animation>,
}

impl GltfScene {
    /// Triangles over all meshes, each counted once (not per instancing node).
    pub fn triangle_count(&self) -> usize {
        self.meshes
            .iter()
            .flat_map(|m| &m.primitives)
            .map(|p| p.triangle_count())
            .sum()
    }

    /// Whether mesh `mesh` has morph targets (on any primitive).
    pub fn has_morph_targets(&self, mesh: usize) -> bool {
        self.meshes[mesh].primitives.iter().any(|p| !p.morph_targets.is_empty())
    }

    /// The rest pose: each node's file transform and default morph weights.
    pub fn rest_pose(&self) -> Pose {
        Pose {
            trs: self.nodes.iter().map(|n| n.local).collect(),
            weights: self
                .nodes
                .iter()
                .map(|n| match (&n.weights, n.mesh) {
                    (Some(w), _) => w.clone(),
                    (None, Some(m)) => self.meshes[m].weights.clone(),
                    (None, None) => Vec::new(),
                })
                .collect(),
        }
    }

    /// Animation `index` sampled at time `t` (seconds) over the rest pose. Panics if there is
    /// no animation `index`.
    pub fn sample_animation(&self, index: usize, t: f32) -> Pose {
        gltf_anim::sample(&self.animations[index], &self.rest_pose(), t)
    }

    /// World matrices of every node for a pose, in f64. A node whose TRS equals its rest TRS
    /// uses its file `matrix` when it had one.
    pub fn world_matrices_f64(&self, pose: &Pose) -> Vec<DMat4> {
        let mut world = vec![DMat4::IDENTITY; self.nodes.len()];
        self.world_matrices_f64_into(&pose.trs, &mut world);
        world
    }

    /// [`Self::world_matrices_f64`] for per-node TRS values, into `world` (one per node; no
    /// allocation).
    pub fn world_matrices_f64_into(&self, pose_trs: &[Trs], world: &mut [DMat4]) {
        for &i in &self.order {
            let n = &self.nodes[i];
            let trs = pose_trs[i];
            let local = match n.matrix {
                Some(m) if trs == n.local => m.as_dmat4(),
                _ => trs.matrix_f64(),
            };
            world[i] = match n.parent {
                Some(p) => world[p] * local,
                None => local,
            };
        }
    }

    /// World matrices of a skin's joints (in `skin.joints` order) for a pose.
    pub fn joint_world_matrices_f64(&self, skin: usize, pose: &Pose) -> Vec<DMat4> {
        let world = self.world_matrices_f64(pose);
        self.skins[skin].joints.iter().map(|&j| world[j]).collect()
    }
}

/// Loads a `.gltf` or `.glb` with default options (spec flat normals where normals are missing,
/// images decoded).
pub fn load_gltf(path: &Path) -> Result<GltfScene, AssetError> {
    load_gltf_with(path, &LoadOptions::default())
}

pub fn load_gltf_with(path: &Path, opts: &LoadOptions) -> Result<GltfScene, AssetError> {
    guard(path, "glTF loader", || load(path, opts))
}

/// Loads a glTF file from its bytes with default options, as [`load_gltf`] loads it from
/// disk; `path` names it in errors and resolves its relative URIs (fuzzing feeds it mutations).
pub fn load_gltf_bytes(path: &Path, bytes: &[u8]) -> Result<GltfScene, AssetError> {
    guard(path, "glTF loader", || load_file(gltf_file::from_bytes(path, bytes)?, path, &LoadOptions::default()))
}

fn load(path: &Path, opts: &LoadOptions) -> Result<GltfScene, AssetError> {
    load_file(gltf_file::read(path)?, path, opts)
}

fn load_file(file: gltf_file::GltfFile, path: &Path, opts: &LoadOptions) -> Result<GltfScene, AssetError> {
    let meshes = file
        .doc
        .meshes()
        .map(|m| gltf_mesh::load_mesh(&file, &m, opts.missing_normals))
        .collect::<Result<Vec<_>, _>>()?;
    let materials = gltf_material::load_materials(&file.doc);
    let unused = opts.images_only_for_normal_textures && materials.iter().all(|m| m.normal_texture.is_none());
    let images = if opts.skip_images || unused {
        Vec::new()
    } else {
        gltf_material::load_images(&file)?
    };
    let (nodes, order) = load_nodes(&file)?;
    let skins = load_skins(&file)?;
    check_skinned_nodes(&file, &nodes, &meshes, &skins)?;
    let roots = match file
        .doc
        .default_scene()
        .or_else(|| file.doc.scenes().next())
    {
        Some(s) => s.nodes().map(|n| n.index()).collect(),
        None => (0..nodes.len())
            .filter(|&i| nodes[i].parent.is_none())
            .collect(),
    };
    let morph_counts: Vec<Option<usize>> = nodes
        .iter()
        .map(|n| {
            n.mesh.map(|m| {
                meshes[m]
                    .primitives
                    .iter()
                    .map(|p| p.morph_targets.len())
                    .max()
                    .unwrap_or(0)
            })
        })
        .collect();
    let animations = gltf_anim::load_animations(&file, &morph_counts)?;
    Ok(GltfScene {
        path: path.to_path_buf(),
        meshes,
        materials,
        images,
        nodes,
        roots,
        order,
        skins,
        animations,
    })
}

fn load_nodes(file: &GltfFile) -> Result<(Vec<Node>, Vec<usize>), AssetError> {
    let count = file.doc.nodes().count();
    let mut nodes = Vec::with_capacity(count);
    let mut parent: Vec<Option<usize>> = vec![None; count];
    for n in file.doc.nodes() {
        let (matrix, local) = node_transform(&n);
        let children: Vec<usize> = n.children().map(|c| c.index()).collect();
        for &c in &children {
            if c == n.index() {
                return Err(file.err(
                    ErrorKind::Invalid,
                    format!("node {c} lists itself as a child (expected a tree)"),
                ));
            }
            if let Some(p) = parent[c] {
                return Err(file.err(
                    ErrorKind::Invalid,
                    format!(
                        "node {c} is a child of both node {p} and node {} (expected a tree)",
                        n.index()
                    ),
                ));
            }
            parent[c] = Some(n.index());
        }
        nodes.push(Node {
            name: n.name().map(str::to_string),
            local,
            matrix,
            parent: None,
            children,
            mesh: n.mesh().map(|m| m.index()),
            skin: n.skin().map(|s| s.index()),
            weights: n.weights().map(<[f32]>::to_vec),
            world: Mat4::IDENTITY,
        });
    }
    // Parents before children; nodes left over sit on a cycle.
    let mut order: Vec<usize> = (0..count).filter(|&i| parent[i].is_none()).collect();
    let mut k = 0;
    while k < order.len() {
        let i = order[k];
        order.extend(nodes[i].children.iter().copied());
        k += 1;
    }
    if order.len() < count {
        let mut seen = vec![false; count];
        order.iter().for_each(|&i| seen[i] = true);
        let stuck = (0..count).find(|&i| !seen[i]).unwrap_or(0);
        return Err(file.err(
            ErrorKind::Invalid,
            format!("node {stuck} is its own ancestor (cycle in node children; expected a tree)"),
        ));
    }
    for &i in &order {
        nodes[i].parent = parent[i];
        let local = nodes[i].matrix.unwrap_or_else(|| nodes[i].local.matrix());
        nodes[i].world = match parent[i] {
            Some(p) => nodes[p].world * local,
            None => local,
        };
    }
    Ok((nodes, order))
}

/// A node's transform: its matrix when it gives one (with the TRS it decomposes into), else
/// its TRS.
fn node_transform(n: &gltf::Node) -> (Option<Mat4>, Trs) {
    match n.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            let m = Mat4::from_cols_array_2d(&matrix);
            let (t, r, s) = n.transform().decomposed();
            (
                Some(m),
                Trs {
                    translation: Vec3::from(t),
                    rotation: Quat::from_array(r),
                    scale: Vec3::from(s),
                },
            )
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => (
            None,
            Trs {
                translation: Vec3::from(translation),
                rotation: Quat::from_array(rotation),
                scale: Vec3::from(scale),
            },
        ),
    }
}

fn load_skins(file: &GltfFile) -> Result<Vec<Skin>, AssetError> {
    file.doc
        .skins()
        .map(|s| {
            let at = format!("skin {}", s.index());
            let joints: Vec<usize> = s.joints().map(|j| j.index()).collect();
            let inverse_bind_matrices = match s.inverse_bind_matrices() {
                Some(acc) => {
                    let m = accessor::read_vec::<16>(file, &acc)
                        .map_err(|e| e.within(format!("{at} inverseBindMatrices")))?;
                    if m.len() < joints.len() {
                        return Err(file.err(
                            ErrorKind::Invalid,
                            format!("{at}: {} inverse bind matrices for {} joints (expected one per joint)", m.len(), joints.len()),
                        ));
                    }
                    m.iter().take(joints.len()).map(Mat4::from_cols_array).collect()
                }
                None => vec![Mat4::IDENTITY; joints.len()],
            };
            Ok(Skin { name: s.name().map(str::to_string), joints, inverse_bind_matrices, skeleton: s.skeleton().map(|n| n.index()) })
        })
        .collect()
}

/// Every JOINTS_0 value of a skinned node's mesh must index its skin's joint list.
fn check_skinned_nodes(
    file: &GltfFile,
    nodes: &[Node],
    meshes: &[Mesh],
    skins: &[Skin],
) -> Result<(), AssetError> {
    for (i, n) in nodes.iter().enumerate() {
        let (Some(m), Some(s)) = (n.mesh, n.skin) else {
            continue;
        };
        let nj = skins[s].joints.len();
        for (p, prim) in meshes[m].primitives.iter().enumerate() {
            let Some(joints) = &prim.joints else { continue };
            if let Some((v, j)) = joints
                .iter()
                .enumerate()
                .find_map(|(v, j)| j.iter().find(|&&x| x as usize >= nj).map(|&x| (v, x)))
            {
                return Err(file.err(
                    ErrorKind::Invalid,
                    format!("mesh {m} primitive {p}: JOINTS_0 of vertex {v} is {j}, but node {i}'s skin {s} has {nj} joints"),
                ));
            }
        }
    }
    Ok(())
}
