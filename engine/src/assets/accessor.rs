//! Reading glTF accessors, with every byte range checked against the buffer it points into.
//!
//! The `gltf` crate's readers trust the document's ranges, strides and component types (some
//! only behind `debug_assert`), so broken files could panic or read garbage through them. This
//! reader checks type, dimensions, stride and bounds first and reports a one-line error.

use gltf::accessor::{DataType, Dimensions};

use super::gltf_file::GltfFile;
use super::error::{AssetError, ErrorKind};

/// Most elements an accessor without a buffer view (all zeros, possibly sparse) may declare;
/// guards against a tiny file asking for gigabytes.
const MAX_VIEWLESS_ELEMENTS: usize = 1 << 26;

/// An accessor's components, decoded to f64 (which holds every glTF component type exactly).
pub(crate) struct Data {
    pub values: Vec<f64>,
    pub dtype: DataType,
    pub normalized: bool,
}

fn comp_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn ncomp(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 | Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

pub(crate) fn dims_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

fn type_name(t: DataType) -> &'static str {
    match t {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    }
}

fn component(t: DataType, b: &[u8]) -> f64 {
    match t {
        DataType::I8 => f64::from(b[0] as i8),
        DataType::U8 => f64::from(b[0]),
        DataType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
        DataType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
        DataType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        DataType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    }
}

/// `count` elements of `elem` bytes, `stride` apart, from `offset` inside buffer view `view`.
/// Returns the checked byte slice covering them and the stride.
fn view_range<'f>(
    file: &'f GltfFile,
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    elem: usize,
    stride: Option<usize>,
    what: &str,
) -> Result<(&'f [u8], usize), AssetError> {
    let invalid = |m: String| file.err(ErrorKind::Invalid, m);
    let b = view.buffer().index();
    let declared = view.buffer().length();
    let data = file
        .buffers
        .get(b)
        .ok_or_else(|| invalid(format!("{what}: buffer {b} does not exist")))?;
    let vstart = view.offset();
    let vend = vstart.checked_add(view.length()).filter(|&e| e <= declared && e <= data.len()).ok_or_else(|| {
        invalid(format!(
            "buffer view {} spans bytes {vstart}..{} of buffer {b}, which has {declared} (expected the view inside its buffer)",
            view.index(),
            vstart as u128 + view.length() as u128
        ))
    })?;
    let stride = stride.unwrap_or(elem);
    if stride < elem {
        return Err(invalid(format!(
            "{what}: buffer view {} has byteStride {stride}, less than the {elem}-byte element",
            view.index()
        )));
    }
    if count == 0 {
        return Ok((&data[vstart..vstart], stride));
    }
    let need = stride
        .checked_mul(count - 1)
        .and_then(|n| n.checked_add(elem))
        .and_then(|n| n.checked_add(offset))
        .filter(|&n| n <= vend - vstart)
        .ok_or_else(|| {
            invalid(format!(
                "{what}: {count} elements of {elem} bytes (stride {stride}) from byte {offset} overrun buffer view {}, which has {} bytes",
                view.index(),
                view.length()
            ))
        })?;
    Ok((&data[vstart + offset..vstart + need], stride))
}

fn push_elems(
    out: &mut Vec<f64>,
    bytes: &[u8],
    count: usize,
    stride: usize,
    t: DataType,
    n: usize,
) {
    let cs = comp_size(t);
    for e in 0..count {
        let base = e * stride;
        for c in 0..n {
            out.push(component(t, &bytes[base + c * cs..]));
        }
    }
}

/// Decodes accessor `acc` (including sparse substitution).
pub(crate) fn read(file: &GltfFile, acc: &gltf::Accessor) -> Result<Data, AssetError> {
    let what = format!("accessor {}", acc.index());
    let t = acc.data_type();
    let d = acc.dimensions();
    let n = ncomp(d);
    let cs = comp_size(t);
    if matches!(
        (d, cs),
        (Dimensions::Mat2, 1) | (Dimensions::Mat3, 1) | (Dimensions::Mat3, 2)
    ) {
        return Err(file.err(
            ErrorKind::Unsupported,
            format!(
                "{what}: {} of {} needs column padding, which is not supported",
                dims_name(d),
                type_name(t)
            ),
        ));
    }
    let count = acc.count();
    let elem = n * cs;
    let mut values = Vec::new();
    match acc.view() {
        Some(view) => {
            let (bytes, stride) =
                view_range(file, &view, acc.offset(), count, elem, view.stride(), &what)?;
            values.reserve(count * n);
            push_elems(&mut values, bytes, count, stride, t, n);
        }
        None => {
            if count > MAX_VIEWLESS_ELEMENTS {
                return Err(file.err(
                    ErrorKind::Invalid,
                    format!("{what}: {count} elements without a buffer view (at most {MAX_VIEWLESS_ELEMENTS})"),
                ));
            }
            values.resize(count * n, 0.0);
        }
    }
    if let Some(sparse) = acc.sparse() {
        let k = sparse.count();
        let swhat = format!("{what} sparse");
        let idx = sparse.indices();
        let it = match idx.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let (ib, _) = view_range(
            file,
            &idx.view(),
            idx.offset(),
            k,
            comp_size(it),
            None,
            &swhat,
        )?;
        let mut indices = Vec::with_capacity(k);
        push_elems(&mut indices, ib, k, comp_size(it), it, 1);
        let vals = sparse.values();
        let (vb, _) = view_range(file, &vals.view(), vals.offset(), k, elem, None, &swhat)?;
        let mut sv = Vec::with_capacity(k * n);
        push_elems(&mut sv, vb, k, elem, t, n);
        for (j, &i) in indices.iter().enumerate() {
            let i = i as usize;
            if i >= count {
                return Err(file.err(
                    ErrorKind::Invalid,
                    format!("{swhat}: index {i} is out of range (accessor has {count} elements)"),
                ));
            }
            values[i * n..(i + 1) * n].copy_from_slice(&sv[j * n..(j + 1) * n]);
        }
    }
    Ok(Data {
        values,
        dtype: t,
        normalized: acc.normalized(),
    })
}

impl Data {
    /// Components as f32, applying the glTF normalisation rules for normalised integers.
    pub fn floats(&self) -> Vec<f32> {
        let scale = |v: f64| -> f32 {
            if !self.normalized {
                return v as f32;
            }
            match self.dtype {
                DataType::I8 => (v / 127.0).max(-1.0) as f32,
                DataType::U8 => (v / 255.0) as f32,
                DataType::I16 => (v / 32767.0).max(-1.0) as f32,
                DataType::U16 => (v / 65535.0) as f32,
                DataType::U32 => (v / 4_294_967_295.0) as f32,
                DataType::F32 => v as f32,
            }
        };
        self.values.iter().map(|&v| scale(v)).collect()
    }
}

fn expect_dims(file: &GltfFile, acc: &gltf::Accessor, want: Dimensions) -> Result<(), AssetError> {
    if acc.dimensions() != want {
        return Err(file.err(
            ErrorKind::Invalid,
            format!(
                "accessor {} has type {} (expected {})",
                acc.index(),
                dims_name(acc.dimensions()),
                dims_name(want)
            ),
        ));
    }
    Ok(())
}

fn expect_types(
    file: &GltfFile,
    acc: &gltf::Accessor,
    allowed: &[DataType],
    expected: &str,
) -> Result<(), AssetError> {
    if !allowed.contains(&acc.data_type()) {
        return Err(file.err(
            ErrorKind::Invalid,
            format!(
                "accessor {} has componentType {} (expected {expected})",
                acc.index(),
                type_name(acc.data_type())
            ),
        ));
    }
    Ok(())
}

fn chunk<const N: usize>(v: Vec<f32>) -> Vec<[f32; N]> {
    v.chunks_exact(N)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect()
}

/// A float vector attribute (`N` = 2, 3 or 4); integer types are accepted and normalised when
/// the accessor says so (KHR_mesh_quantization style data reads as its integer values).
pub(crate) fn read_vec<const N: usize>(
    file: &GltfFile,
    acc: &gltf::Accessor,
) -> Result<Vec<[f32; N]>, AssetError> {
    let want = match N {
        1 => Dimensions::Scalar,
        2 => Dimensions::Vec2,
        3 => Dimensions::Vec3,
        4 => Dimensions::Vec4,
        16 => Dimensions::Mat4,
        _ => unreachable!("read_vec is only used with 1, 2, 3, 4 or 16 components"),
    };
    expect_dims(file, acc, want)?;
    Ok(chunk(read(file, acc)?.floats()))
}

/// Scalars as f32 (keyframe times, weights).
pub(crate) fn read_scalars(file: &GltfFile, acc: &gltf::Accessor) -> Result<Vec<f32>, AssetError> {
    Ok(read_vec::<1>(file, acc)?.into_iter().map(|[v]| v).collect())
}

/// All components as f32 whatever the element type (animation outputs, whose width depends on
/// the target path).
pub(crate) fn read_flat(file: &GltfFile, acc: &gltf::Accessor) -> Result<Vec<f32>, AssetError> {
    Ok(read(file, acc)?.floats())
}

/// Vertex indices: SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT.
pub(crate) fn read_indices(file: &GltfFile, acc: &gltf::Accessor) -> Result<Vec<u32>, AssetError> {
    expect_dims(file, acc, Dimensions::Scalar)?;
    expect_types(
        file,
        acc,
        &[DataType::U8, DataType::U16, DataType::U32],
        "UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
    )?;
    Ok(read(file, acc)?
        .values
        .into_iter()
        .map(|v| v as u32)
        .collect())
}

/// JOINTS_n: VEC4 of UNSIGNED_BYTE or UNSIGNED_SHORT.
pub(crate) fn read_joints(
    file: &GltfFile,
    acc: &gltf::Accessor,
) -> Result<Vec<[u16; 4]>, AssetError> {
    expect_dims(file, acc, Dimensions::Vec4)?;
    expect_types(
        file,
        acc,
        &[DataType::U8, DataType::U16],
        "UNSIGNED_BYTE or UNSIGNED_SHORT",
    )?;
    let v = read(file, acc)?.values;
    Ok(v.chunks_exact(4)
        .map(|c| [c[0] as u16, c[1] as u16, c[2] as u16, c[3] as u16])
        .collect())
}

/// WEIGHTS_n: VEC4 of FLOAT, or normalised UNSIGNED_BYTE / UNSIGNED_SHORT.
pub(crate) fn read_weights(
    file: &GltfFile,
    acc: &gltf::Accessor,
) -> Result<Vec<[f32; 4]>, AssetError> {
    expect_types(
        file,
        acc,
        &[DataType::F32, DataType::U8, DataType::U16],
        "FLOAT or normalised UNSIGNED_BYTE/UNSIGNED_SHORT",
    )?;
    read_vec::<4>(file, acc)
}
