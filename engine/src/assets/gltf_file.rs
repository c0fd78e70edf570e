//! The glTF container: reads the file, tells JSON from GLB, validates the JSON against the glTF
//! 2.0 schema (through the `gltf` crate's document model) and resolves every buffer to bytes.
//!
//! This is done here rather than with `gltf::import` so that each failure can name the file and
//! the buffer, and so that a short buffer is reported as truncation before any accessor reads it.

use std::path::{Path, PathBuf};

use super::error::{io_message, AssetError, ErrorKind};

/// Extensions that may appear in `extensionsRequired`: their data is read correctly here
/// (quantized attributes go through the same checked accessor reader).
const SUPPORTED_REQUIRED: &[&str] = &["KHR_mesh_quantization"];

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// A parsed, schema-validated document plus the bytes of every buffer (index = buffer index).
pub(crate) struct GltfFile {
    pub path: PathBuf,
    pub doc: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
}

impl GltfFile {
    pub fn err(&self, kind: ErrorKind, msg: impl std::fmt::Display) -> AssetError {
        AssetError::new(&self.path, kind, msg)
    }
}

/// The pre-check a scene file runs on each glTF it names: the container, the JSON, the
/// document's own consistency and its buffers, without decoding meshes or images.
pub fn check(path: &Path) -> Result<(), AssetError> {
    read(path).map(|_| ())
}

/// [`check`] on bytes already read (`path` names them in errors and anchors relative URIs).
pub fn check_bytes(path: &Path, bytes: &[u8]) -> Result<(), AssetError> {
    let (json, bin) = split_container(path, bytes)?;
    let is_glb = bin.is_some() || bytes.starts_with(GLB_MAGIC);
    let doc = parse_json(path, json, is_glb)?;
    load_buffers(path, &doc, bin).map(|_| ())
}

/// Reads `path` and resolves its buffers.
pub(crate) fn read(path: &Path) -> Result<GltfFile, AssetError> {
    let bytes = std::fs::read(path).map_err(|e| AssetError::open(path, &e))?;
    from_bytes(path, &bytes)
}

/// A file's bytes as read from `path` (which names it in errors and resolves its relative
/// buffer and image URIs). (`check_bytes` is this without keeping the document.)
pub(crate) fn from_bytes(path: &Path, bytes: &[u8]) -> Result<GltfFile, AssetError> {
    let (json, bin) = split_container(path, bytes)?;
    let is_glb = bin.is_some() || bytes.starts_with(GLB_MAGIC);
    let doc = parse_json(path, json, is_glb)?;
    let buffers = load_buffers(path, &doc, bin)?;
    Ok(GltfFile {
        path: path.to_path_buf(),
        doc,
        buffers,
    })
}

/// Returns the JSON text and, for GLB, the BIN chunk (if there is one).
fn split_container<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<(&'a [u8], Option<&'a [u8]>), AssetError> {
    if bytes.starts_with(GLB_MAGIC) {
        return split_glb(path, bytes);
    }
    let first = bytes.iter().copied().find(|b| !b.is_ascii_whitespace());
    // A UTF-8 byte-order mark is tolerated in front of the JSON.
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let first_body = body.iter().copied().find(|b| !b.is_ascii_whitespace());
    if first_body == Some(b'{') {
        return Ok((body, None));
    }
    let head: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
    let found = if bytes.is_empty() {
        "the file is empty".to_string()
    } else if first.is_none() {
        "the file is only whitespace".to_string()
    } else {
        format!("first bytes {}", head.join(" "))
    };
    Err(AssetError::new(
        path,
        ErrorKind::NotFormat,
        format!("not a glTF 2.0 file: expected JSON or GLB header ({found})"),
    ))
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>), AssetError> {
    let trunc =
        |msg: String| AssetError::new(path, ErrorKind::Truncated, format!("truncated: {msg}"));
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(trunc(format!(
            "GLB header needs 12 bytes, file has {}",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(AssetError::new(
            path,
            ErrorKind::NotFormat,
            format!("not a glTF 2.0 file: GLB version {version} (expected 2)"),
        ));
    }
    let length = length as usize;
    if bytes.len() < length {
        return Err(trunc(format!(
            "GLB header says {length} bytes, file has {}",
            bytes.len()
        )));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(bytes, at), u32_at(bytes, at + 4)) else {
            return Err(trunc(format!(
                "GLB chunk {chunk} header at byte {at} is cut off"
            )));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                trunc(format!(
                    "GLB chunk {chunk} needs {len} bytes from byte {start}, file has {}",
                    bytes.len()
                ))
            })?;
        match kind {
            CHUNK_JSON if chunk == 0 => json = Some(&bytes[start..end]),
            CHUNK_BIN if chunk == 1 => bin = Some(&bytes[start..end]),
            _ => {} // Unknown chunks are skipped, as the spec requires.
        }
        chunk += 1;
        at = end;
    }
    let json = json.ok_or_else(|| {
        AssetError::new(
            path,
            ErrorKind::Invalid,
            "GLB has no JSON chunk first (expected chunk 0 of type JSON)",
        )
    })?;
    // `Some(&[])` marks "this is GLB" even without a BIN chunk; an empty BIN is as good as none.
    Ok((json, Some(bin.unwrap_or(&[]))))
}

fn parse_json(path: &Path, json: &[u8], is_glb: bool) -> Result<gltf::Document, AssetError> {
    let mut root: gltf::json::Root = gltf::json::deserialize::from_slice(json).map_err(|e| {
        let what = if e.is_syntax() || e.is_eof() {
            "invalid JSON"
        } else {
            "invalid glTF"
        };
        // serde_json appends " at line L column C"; the position goes in front instead.
        let msg = e.to_string();
        let msg = msg
            .rfind(" at line ")
            .map_or(msg.as_str(), |i| &msg[..i])
            .to_string();
        let err = AssetError::new(path, ErrorKind::Json, format!("{what}: {msg}"));
        if is_glb || e.line() == 0 {
            err.within(format!("JSON line {} column {}", e.line(), e.column()))
        } else {
            err.at(e.line(), e.column())
        }
    })?;
    if !root.asset.version.starts_with("2.") {
        return Err(AssetError::new(
            path,
            ErrorKind::NotFormat,
            format!(
                "not a glTF 2.0 file: asset.version is \"{}\" (expected 2.x)",
                root.asset.version
            ),
        ));
    }
    // Before schema validation: a compressed file (Draco, meshopt) fails validation only because
    // its accessors have no buffer views, which would hide the real reason.
    if let Some(ext) = root
        .extensions_required
        .iter()
        .find(|e| !SUPPORTED_REQUIRED.contains(&e.as_str()))
    {
        return Err(AssetError::new(
            path,
            ErrorKind::Unsupported,
            format!(
                "requires extension {ext}, which this loader does not support (supported: {})",
                SUPPORTED_REQUIRED.join(", ")
            ),
        ));
    }
    precheck(path, &mut root)?;
    gltf::Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(list) => {
            let shown: Vec<String> = list
                .iter()
                .take(4)
                .map(|(p, e)| format!("{p}: {e}"))
                .collect();
            let more = if list.len() > 4 {
                format!("; and {} more", list.len() - 4)
            } else {
                String::new()
            };
            AssetError::new(
                path,
                ErrorKind::Json,
                format!("invalid glTF: {}{more}", shown.join("; ")),
            )
        }
        other => AssetError::new(path, ErrorKind::Json, format!("invalid glTF: {other}")),
    })
}

/// Checks that `gltf`'s own validation and accessors assume rather than check: its POSITION
/// hook indexes `accessors` directly, animation channels' targets are not validated at all, and
/// an image's `bufferView` without `mimeType` is unwrapped. Each would panic on a broken file.
/// Also refuses points and lines primitives here, so that a scene's pre-check reports them.
/// Also drops attributes with application-specific names (`_FOO`), which the spec allows but
/// the crate (without its `extras` feature) reports as invalid.
fn precheck(path: &Path, root: &mut gltf::json::Root) -> Result<(), AssetError> {
    precheck_meshes(path, root)?;
    precheck_animations(path, root)?;
    precheck_images(path, root)
}

/// `what` refers to `kind` `i`: an error unless the file has more than `i` of them.
fn in_range(path: &Path, what: String, i: usize, n: usize, kind: &str) -> Result<(), AssetError> {
    if i >= n {
        return Err(AssetError::new(
            path,
            ErrorKind::Invalid,
            format!("{what} refers to {kind} {i}, but the file has {n} (index out of range)"),
        ));
    }
    Ok(())
}

fn precheck_meshes(path: &Path, root: &mut gltf::json::Root) -> Result<(), AssetError> {
    use gltf::json::validation::Checked;
    let accessors = root.accessors.len();
    let materials = root.materials.len();
    let check = |what: String, i: usize, n: usize, kind: &str| in_range(path, what, i, n, kind);
    for (m, mesh) in root.meshes.iter_mut().enumerate() {
        for (p, prim) in mesh.primitives.iter_mut().enumerate() {
            let at = format!("mesh {m} primitive {p}");
            if let Checked::Valid(mode) = prim.mode {
                if let Some(msg) = super::gltf_mesh::unsupported_mode(m, mesh.name.as_deref(), p, mode) {
                    return Err(AssetError::new(path, ErrorKind::Unsupported, msg));
                }
            }
            prim.attributes.remove(&Checked::Invalid);
            if !prim
                .attributes
                .contains_key(&Checked::Valid(gltf::json::mesh::Semantic::Positions))
            {
                return Err(AssetError::new(
                    path,
                    ErrorKind::Invalid,
                    format!("{at}: POSITION attribute missing (every primitive needs one)"),
                ));
            }
            for (sem, acc) in &prim.attributes {
                let name = match sem {
                    Checked::Valid(s) => s.to_string(),
                    Checked::Invalid => "?".into(),
                };
                check(format!("{at}: {name}"), acc.value(), accessors, "accessor")?;
            }
            if let Some(i) = &prim.indices {
                check(format!("{at}: indices"), i.value(), accessors, "accessor")?;
            }
            if let Some(i) = &prim.material {
                check(format!("{at}: material"), i.value(), materials, "material")?;
            }
            for (t, target) in prim.targets.iter().flatten().enumerate() {
                for (name, acc) in [
                    ("POSITION", &target.positions),
                    ("NORMAL", &target.normals),
                    ("TANGENT", &target.tangents),
                ] {
                    if let Some(acc) = acc {
                        check(format!("{at}: morph target {t} {name}"), acc.value(), accessors, "accessor")?;
                    }
                }
            }
        }
    }
    Ok(())
}

fn precheck_animations(path: &Path, root: &gltf::json::Root) -> Result<(), AssetError> {
    let nodes = root.nodes.len();
    for (a, anim) in root.animations.iter().enumerate() {
        for (c, ch) in anim.channels.iter().enumerate() {
            let at = format!("animation {a} channel {c}");
            in_range(path, format!("{at}: target"), ch.target.node.value(), nodes, "node")?;
            in_range(path, format!("{at}: sampler"), ch.sampler.value(), anim.samplers.len(), "sampler")?;
            if ch.target.path == gltf::json::validation::Checked::Invalid {
                return Err(AssetError::new(
                    path,
                    ErrorKind::Invalid,
                    format!("{at}: unknown target path (expected translation, rotation, scale or weights)"),
                ));
            }
        }
    }
    Ok(())
}

fn precheck_images(path: &Path, root: &gltf::json::Root) -> Result<(), AssetError> {
    let invalid = |m: String| AssetError::new(path, ErrorKind::Invalid, m);
    for (i, img) in root.images.iter().enumerate() {
        match (&img.uri, &img.buffer_view, &img.mime_type) {
            (Some(_), None, _) | (None, Some(_), Some(_)) => {}
            (None, Some(_), None) => {
                return Err(invalid(format!(
                    "image {i} has a bufferView but no mimeType (both are required)"
                )))
            }
            (Some(_), Some(_), _) => {
                return Err(invalid(format!(
                    "image {i} has both uri and bufferView (expected one)"
                )))
            }
            (None, None, _) => {
                return Err(invalid(format!(
                    "image {i} has neither uri nor bufferView (expected one)"
                )))
            }
        }
    }
    Ok(())
}

fn load_buffers(
    path: &Path,
    doc: &gltf::Document,
    bin: Option<&[u8]>,
) -> Result<Vec<Vec<u8>>, AssetError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let (data, from) = match buffer.source() {
            gltf::buffer::Source::Bin => match bin {
                Some(b) if !b.is_empty() || buffer.length() == 0 => (b.to_vec(), "the GLB BIN chunk".to_string()),
                _ => {
                    return Err(AssetError::new(
                        path,
                        ErrorKind::Invalid,
                        format!("buffer {i} has no uri, but there is no GLB BIN chunk (expected a uri or a .glb with a BIN chunk)"),
                    ))
                }
            },
            gltf::buffer::Source::Uri(uri) => {
                let data = resolve_uri(path, uri).map_err(|e| e.within(format!("buffer {i}")))?;
                let from = if uri.starts_with("data:") { "its data URI".to_string() } else { uri.to_string() };
                (data, from)
            }
        };
        if data.len() < buffer.length() {
            return Err(AssetError::new(
                path,
                ErrorKind::Truncated,
                format!(
                    "truncated: buffer {i} needs {} bytes, {from} has {}",
                    buffer.length(),
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Bytes of a buffer or image URI: a `data:` URI, or a file relative to the glTF file.
pub(crate) fn resolve_uri(path: &Path, uri: &str) -> Result<Vec<u8>, AssetError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((header, payload)) = rest.split_once(',') else {
            return Err(AssetError::new(
                path,
                ErrorKind::Invalid,
                "malformed data URI: no ',' (expected data:[type][;base64],DATA)",
            ));
        };
        return if header.ends_with(";base64") {
            base64_decode(payload).map_err(|at| {
                AssetError::new(
                    path,
                    ErrorKind::Invalid,
                    format!("malformed data URI: bad base64 at character {at}"),
                )
            })
        } else {
            Ok(percent_decode(payload))
        };
    }
    if uri.contains("://") {
        return Err(AssetError::new(
            path,
            ErrorKind::Unsupported,
            format!("cannot fetch {uri} (expected a data: URI or a relative file path)"),
        ));
    }
    let rel = String::from_utf8_lossy(&percent_decode(uri)).into_owned();
    let file = path.parent().unwrap_or(Path::new("")).join(&rel);
    std::fs::read(&file).map_err(|e| {
        AssetError::new(
            path,
            ErrorKind::Open,
            format!(
                "cannot open {rel}: {} (looked for {})",
                io_message(&e),
                file.display()
            ),
        )
    })
}

/// Decodes standard or URL-safe base64, with or without padding; `Err(position)` on a bad character.
fn base64_decode(s: &str) -> Result<Vec<u8>, usize> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut acc: u32 = 0;
    let mut bits = 0;
    for (pos, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b'\r' | b'\n' | b' ' => continue,
            _ => return Err(pos),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

/// `%XX` escapes to bytes; anything malformed is kept as written.
fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            if let Some(v) = hex {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_known_values() {
        assert_eq!(base64_decode("AACAPw==").unwrap(), 1.0f32.to_le_bytes());
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE").unwrap(), b"Ma");
        assert_eq!(base64_decode("TW*u"), Err(2));
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin"), b"a b.bin");
        assert_eq!(percent_decode("100%"), b"100%");
        assert_eq!(percent_decode("x%zzy"), b"x%zzy");
    }

    #[test]
    fn random_bytes_are_not_gltf() {
        let e = split_container(Path::new("r.gltf"), &[0x13, 0x37, 0x00, 0xff, 0x10]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::NotFormat);
        assert_eq!(
            e.to_string(),
            "r.gltf: not a glTF 2.0 file: expected JSON or GLB header (first bytes 13 37 00 ff)"
        );
    }

    #[test]
    fn glb_header_length_beyond_file_is_truncation() {
        let mut b = b"glTF".to_vec();
        b.extend(2u32.to_le_bytes());
        b.extend(1000u32.to_le_bytes());
        b.extend([0u8; 20]);
        let e = split_container(Path::new("t.glb"), &b).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.glb: truncated: GLB header says 1000 bytes, file has 32"
        );
    }

    #[test]
    fn json_syntax_error_has_line_and_column() {
        let e = parse_json(
            Path::new("s.gltf"),
            b"{\n  \"asset\": {\"version\": \"2.0\"},\n  oops\n}",
            false,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("s.gltf:3:"), "{e}");
        assert!(e.to_string().contains("invalid JSON"), "{e}");
    }
}
