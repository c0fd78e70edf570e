//! glTF meshes → CPU triangle lists: attributes, generated normals and indices, morph targets.

use gltf::mesh::Mode;
use gltf::Semantic;

use super::accessor;
use super::gltf_file::GltfFile;
use super::error::{AssetError, ErrorKind};

/// What to do when a primitive has no NORMAL attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MissingNormals {
    /// Face normals, as the glTF 2.0 spec requires ("client implementations MUST calculate flat
    /// normals"). Vertices are unwelded: every corner becomes its own vertex, all attributes and
    /// morph targets are duplicated with it, and the indices become 0..n.
    #[default]
    Flat,
    /// Area-weighted vertex normals over the existing indices; vertices stay shared.
    Smooth,
}

/// Where a primitive's normals came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSource {
    File,
    GeneratedFlat,
    GeneratedSmooth,
}

/// One morph target: per-vertex deltas (positions always, zeros when the target has none).
#[derive(Clone, Debug, PartialEq)]
pub struct MorphTarget {
    pub positions: Vec<[f32; 3]>,
    pub normals: Option<Vec<[f32; 3]>>,
    /// TANGENT deltas (xyz; the handedness w is not morphed, glTF 2.0 §3.7.2.2).
    pub tangents: Option<Vec<[f32; 3]>>,
}

/// A triangle-list primitive. Every per-vertex vector has `positions.len()` entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub normal_source: NormalSource,
    /// TANGENT (xyz, w = ±1 handedness), when the file has them.
    pub tangents: Option<Vec<[f32; 4]>>,
    /// TEXCOORD_0.
    pub uv0: Option<Vec<[f32; 2]>>,
    /// TEXCOORD_1, the second UV set (light maps).
    pub uv1: Option<Vec<[f32; 2]>>,
    /// JOINTS_0, indices into the skin's joint list (not node indices).
    pub joints: Option<Vec<[u16; 4]>>,
    /// WEIGHTS_0, as stored (not renormalised).
    pub weights: Option<Vec<[f32; 4]>>,
    /// Triangle list; `0..n` when the file had no indices (see `indices_generated`).
    pub indices: Vec<u32>,
    pub indices_generated: bool,
    /// Index into [`super::GltfScene::materials`]; `None` is the glTF default material.
    pub material: Option<usize>,
    pub morph_targets: Vec<MorphTarget>,
    /// Axis-aligned bounds of `positions` (min, max); zeros for an empty primitive.
    pub bounds: ([f32; 3], [f32; 3]),
}

impl Primitive {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A glTF mesh: its triangle primitives and default morph weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub name: Option<String>,
    pub primitives: Vec<Primitive>,
    /// `mesh.weights`, or zeros (one per morph target) when absent.
    pub weights: Vec<f32>,
}

/// The error for a primitive whose mode is points or lines, or `None` for the three triangle
/// modes (strips and fans become lists in [`triangle_list`]). Nothing draws points or lines,
/// so such a primitive is refused rather than dropped: a file that loads but draws nothing
/// is harder to diagnose than one that says why it did not load. The pre-check
/// (`gltf_file::precheck`) calls this, so both `check_gltf` and every load refuse the file.
pub(crate) fn unsupported_mode(
    mesh: usize,
    name: Option<&str>,
    prim: usize,
    mode: Mode,
) -> Option<String> {
    let what = match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => return None,
    };
    let name = name.map(|n| format!(" ({n:?})")).unwrap_or_default();
    Some(format!(
        "mesh {mesh}{name} primitive {prim}: mode {what} ({}) is not supported: points and lines are not drawn (expected TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN)",
        mode.as_gl_enum()
    ))
}

pub(crate) fn load_mesh(
    file: &GltfFile,
    mesh: &gltf::Mesh,
    normals: MissingNormals,
) -> Result<Mesh, AssetError> {
    let mut primitives = Vec::new();
    let mut targets = 0;
    for prim in mesh.primitives() {
        let at = format!("mesh {} primitive {}", mesh.index(), prim.index());
        let p = load_primitive(file, &prim, normals).map_err(|e| e.within(&at))?;
        targets = targets.max(p.morph_targets.len());
        primitives.push(p);
    }
    let weights = match mesh.weights() {
        Some(w) => w.to_vec(),
        None => vec![0.0; targets],
    };
    Ok(Mesh {
        name: mesh.name().map(str::to_string),
        primitives,
        weights,
    })
}

fn attribute<T>(
    file: &GltfFile,
    prim: &gltf::Primitive,
    sem: Semantic,
    name: &str,
    count: usize,
    read: impl Fn(&GltfFile, &gltf::Accessor) -> Result<Vec<T>, AssetError>,
) -> Result<Option<Vec<T>>, AssetError> {
    let Some(acc) = prim.get(&sem) else {
        return Ok(None);
    };
    let v = read(file, &acc).map_err(|e| e.within(name))?;
    if v.len() != count {
        return Err(file.err(
            ErrorKind::Invalid,
            format!(
                "{name} has {} elements (expected {count}, the POSITION count)",
                v.len()
            ),
        ));
    }
    Ok(Some(v))
}

fn load_primitive(
    file: &GltfFile,
    prim: &gltf::Primitive,
    missing: MissingNormals,
) -> Result<Primitive, AssetError> {
    let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| {
        file.err(
            ErrorKind::Invalid,
            "POSITION attribute missing (every primitive needs one)",
        )
    })?;
    let positions = accessor::read_vec::<3>(file, &pos_acc).map_err(|e| e.within("POSITION"))?;
    let n = positions.len();
    let read3 = accessor::read_vec::<3>;
    let read2 = accessor::read_vec::<2>;
    let normals = attribute(file, prim, Semantic::Normals, "NORMAL", n, read3)?;
    let tangents = attribute(file, prim, Semantic::Tangents, "TANGENT", n, accessor::read_vec::<4>)?;
    let uv0 = attribute(file, prim, Semantic::TexCoords(0), "TEXCOORD_0", n, read2)?;
    let uv1 = attribute(file, prim, Semantic::TexCoords(1), "TEXCOORD_1", n, read2)?;
    let (joints, weights) = read_skin(file, prim, n)?;
    let (indices, indices_generated) = read_triangles(file, prim, n)?;
    let mut p = Primitive {
        bounds: bounds(&positions),
        positions,
        normals: Vec::new(),
        normal_source: NormalSource::File,
        tangents,
        uv0,
        uv1,
        joints,
        weights,
        indices,
        indices_generated,
        material: prim.material().index(),
        morph_targets: read_morph_targets(file, prim, n)?,
    };
    match (normals, missing) {
        (Some(nrm), _) => p.normals = nrm,
        (None, MissingNormals::Flat) => flat_normals(&mut p),
        (None, MissingNormals::Smooth) => smooth_normals(&mut p),
    }
    Ok(p)
}

/// JOINTS_0 and WEIGHTS_0 of a primitive.
type SkinAttributes = (Option<Vec<[u16; 4]>>, Option<Vec<[f32; 4]>>);

/// JOINTS_0 and WEIGHTS_0, both or neither.
fn read_skin(file: &GltfFile, prim: &gltf::Primitive, n: usize) -> Result<SkinAttributes, AssetError> {
    let joints = attribute(file, prim, Semantic::Joints(0), "JOINTS_0", n, accessor::read_joints)?;
    let weights = attribute(file, prim, Semantic::Weights(0), "WEIGHTS_0", n, accessor::read_weights)?;
    if prim.get(&Semantic::Joints(1)).is_some() || prim.get(&Semantic::Weights(1)).is_some() {
        // Dropping the second set would silently skin wrongly, so refuse instead.
        return Err(file.err(
            ErrorKind::Unsupported,
            "JOINTS_1/WEIGHTS_1 (more than 4 influences per vertex) are not supported (expected at most 4)",
        ));
    }
    if joints.is_some() != weights.is_some() {
        return Err(file.err(
            ErrorKind::Invalid,
            "JOINTS_0 and WEIGHTS_0 must come together (found only one)",
        ));
    }
    Ok((joints, weights))
}

/// The primitive's triangle list over `n` vertices (`0..n` when it has no indices, flagged by
/// the `bool`), every index checked against `n`.
fn read_triangles(
    file: &GltfFile,
    prim: &gltf::Primitive,
    n: usize,
) -> Result<(Vec<u32>, bool), AssetError> {
    let (raw, generated) = match prim.indices() {
        Some(acc) => (
            accessor::read_indices(file, &acc).map_err(|e| e.within("indices"))?,
            false,
        ),
        None => ((0..n as u32).collect(), true),
    };
    if let Some((at, &i)) = raw.iter().enumerate().find(|(_, &i)| i as usize >= n) {
        return Err(file.err(
            ErrorKind::Invalid,
            format!("index {i} at position {at} is out of range (the primitive has {n} vertices)"),
        ));
    }
    let indices = triangle_list(&raw, prim.mode()).map_err(|m| file.err(ErrorKind::Invalid, m))?;
    Ok((indices, generated))
}

fn read_morph_targets(
    file: &GltfFile,
    prim: &gltf::Primitive,
    n: usize,
) -> Result<Vec<MorphTarget>, AssetError> {
    let mut morph_targets = Vec::new();
    for (t, target) in prim.morph_targets().enumerate() {
        let name = |s: &str| format!("morph target {t} {s}");
        let read3 =
            |acc: Option<gltf::Accessor>, s: &str| -> Result<Option<Vec<[f32; 3]>>, AssetError> {
                let Some(acc) = acc else { return Ok(None) };
                let v = accessor::read_vec::<3>(file, &acc).map_err(|e| e.within(name(s)))?;
                if v.len() != n {
                    return Err(file.err(
                        ErrorKind::Invalid,
                        format!(
                            "{} has {} elements (expected {n}, the POSITION count)",
                            name(s),
                            v.len()
                        ),
                    ));
                }
                Ok(Some(v))
            };
        let positions = read3(target.positions(), "POSITION")?.unwrap_or_else(|| vec![[0.0; 3]; n]);
        let normals = read3(target.normals(), "NORMAL")?;
        let tangents = read3(target.tangents(), "TANGENT")?;
        morph_targets.push(MorphTarget { positions, normals, tangents });
    }
    Ok(morph_targets)
}

/// Triangle lists from the three triangle modes, with the spec's winding for strips and fans.
fn triangle_list(idx: &[u32], mode: Mode) -> Result<Vec<u32>, String> {
    match mode {
        Mode::Triangles => {
            if !idx.len().is_multiple_of(3) {
                return Err(format!(
                    "{} indices do not make whole triangles (expected a multiple of 3)",
                    idx.len()
                ));
            }
            Ok(idx.to_vec())
        }
        Mode::TriangleStrip => Ok((0..idx.len().saturating_sub(2))
            .flat_map(|i| {
                let odd = i % 2;
                [idx[i], idx[i + 1 + odd], idx[i + 2 - odd]]
            })
            .collect()),
        Mode::TriangleFan => Ok((0..idx.len().saturating_sub(2))
            .flat_map(|i| [idx[i + 1], idx[i + 2], idx[0]])
            .collect()),
        _ => Err("not a triangle mode".to_string()),
    }
}

pub(crate) fn bounds(p: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    if p.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in p {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

fn face_normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f64; 3] {
    let u = [
        b[0] as f64 - a[0] as f64,
        b[1] as f64 - a[1] as f64,
        b[2] as f64 - a[2] as f64,
    ];
    let v = [
        c[0] as f64 - a[0] as f64,
        c[1] as f64 - a[1] as f64,
        c[2] as f64 - a[2] as f64,
    ];
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// Unit vector, or +Z for a degenerate (zero-area) case so shaders never normalise zero.
fn unit(n: [f64; 3]) -> [f32; 3] {
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if l > 0.0 && l.is_finite() {
        [(n[0] / l) as f32, (n[1] / l) as f32, (n[2] / l) as f32]
    } else {
        [0.0, 0.0, 1.0]
    }
}

fn unweld<T: Copy>(v: &[T], idx: &[u32]) -> Vec<T> {
    idx.iter().map(|&i| v[i as usize]).collect()
}

fn flat_normals(p: &mut Primitive) {
    let idx = std::mem::take(&mut p.indices);
    p.positions = unweld(&p.positions, &idx);
    p.uv0 = p.uv0.as_deref().map(|v| unweld(v, &idx));
    p.uv1 = p.uv1.as_deref().map(|v| unweld(v, &idx));
    p.joints = p.joints.as_deref().map(|v| unweld(v, &idx));
    p.weights = p.weights.as_deref().map(|v| unweld(v, &idx));
    p.tangents = p.tangents.as_deref().map(|v| unweld(v, &idx));
    for t in &mut p.morph_targets {
        t.positions = unweld(&t.positions, &idx);
        t.normals = t.normals.as_deref().map(|v| unweld(v, &idx));
        t.tangents = t.tangents.as_deref().map(|v| unweld(v, &idx));
    }
    p.normals = p
        .positions
        .chunks_exact(3)
        .flat_map(|t| {
            let n = unit(face_normal(t[0], t[1], t[2]));
            [n, n, n]
        })
        .collect();
    p.indices = (0..p.positions.len() as u32).collect();
    p.normal_source = NormalSource::GeneratedFlat;
}

fn smooth_normals(p: &mut Primitive) {
    let mut acc = vec![[0.0f64; 3]; p.positions.len()];
    for t in p.indices.chunks_exact(3) {
        let n = face_normal(
            p.positions[t[0] as usize],
            p.positions[t[1] as usize],
            p.positions[t[2] as usize],
        );
        for &i in t {
            for k in 0..3 {
                acc[i as usize][k] += n[k];
            }
        }
    }
    p.normals = acc.into_iter().map(unit).collect();
    p.normal_source = NormalSource::GeneratedSmooth;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strip_and_fan_winding_follow_the_spec() {
        assert_eq!(
            triangle_list(&[0, 1, 2, 3], Mode::TriangleStrip).unwrap(),
            vec![0, 1, 2, 1, 3, 2]
        );
        assert_eq!(
            triangle_list(&[0, 1, 2, 3], Mode::TriangleFan).unwrap(),
            vec![1, 2, 0, 2, 3, 0]
        );
        assert!(triangle_list(&[0, 1, 2, 3], Mode::Triangles).is_err());
    }

    fn quad() -> Primitive {
        Primitive {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 1.0],
            ],
            normals: vec![],
            normal_source: NormalSource::File,
            tangents: None,
            uv0: Some(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
            uv1: None,
            joints: None,
            weights: None,
            indices: vec![0, 1, 2, 0, 2, 3],
            indices_generated: false,
            material: None,
            morph_targets: vec![],
            bounds: ([0.0; 3], [1.0; 3]),
        }
    }

    #[test]
    fn flat_normals_unweld_and_face_the_winding() {
        let mut p = quad();
        flat_normals(&mut p);
        assert_eq!(p.positions.len(), 6);
        assert_eq!(p.uv0.as_ref().unwrap()[5], [0.0, 1.0]);
        assert_eq!(p.indices, vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(p.normals[0], [0.0, 0.0, 1.0]);
        // Second triangle (0,0,0) (1,1,0) (0,1,1): normal ∝ (1,-1,1).
        let s = 1.0 / 3f32.sqrt();
        for k in 0..3 {
            assert!((p.normals[4][k] - [s, -s, s][k]).abs() < 1e-6);
        }
    }

    #[test]
    fn smooth_normals_keep_vertices_shared() {
        let mut p = quad();
        smooth_normals(&mut p);
        assert_eq!(p.positions.len(), 4);
        assert_eq!(p.normals[1], [0.0, 0.0, 1.0]);
        let n = p.normals[0];
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0).abs() < 1e-6);
        assert!(n[2] > n[0]);
    }
}
