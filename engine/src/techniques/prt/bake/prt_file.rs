//! The `.prt` file: a versioned little-endian binary of one bake, checked by CRC32.
//!
//! ```text
//! offset  size       field
//!      0     4       magic "WPRT"
//!      4     4       format version, u32 (this build: 2)
//!      8     4       order (SH bands, 2..=4), u32
//!     12     4       vertex count V, u32
//!     16     4       bounces, u32
//!     20     4       samples per vertex, u32
//!     24     4       albedo of the bounces, f32
//!     28     8       seed, u64
//!     36     8       mesh hash, u64 (FNV-1a 64, `PrtMesh::hash`)
//!     44     4       baker version, u32 (`bake::BAKER_VERSION` of the build that baked it)
//!     48  4·V·n²     transfer: vertex-major, n² = order² f32 per vertex (index l(l+1)+m)
//!      …  4·V·4      visibility bands 0–1: 4 f32 per vertex
//!      …     4       CRC32 (IEEE, crc32fast) of every byte before it
//! ```
//!
//! Reading checks, in order: magic, version, length against the header, checksum, header
//! ranges, finite payload, and (given the mesh) the mesh hash; each failure is its own
//! [`FileError`]. Nothing in here panics on any input.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::{FileError, PrtError};
use super::mesh::PrtMesh;
use super::{PrtBake, PrtHeader, MAX_ORDER, MIN_ORDER};

pub const MAGIC: [u8; 4] = *b"WPRT";
pub const VERSION: u32 = 2;
/// Bytes before the transfer vectors.
pub const HEADER_BYTES: usize = 48;
const CRC_BYTES: usize = 4;

/// Total file size for `order` and `vertex_count`, or `None` if it does not fit a u64.
pub fn file_len(order: u32, vertex_count: u32) -> Option<u64> {
    let per_vertex = (order as u64).checked_mul(order as u64)?.checked_add(4)?.checked_mul(4)?;
    per_vertex.checked_mul(vertex_count as u64)?.checked_add((HEADER_BYTES + CRC_BYTES) as u64)
}

/// The file's bytes.
pub fn encode(bake: &PrtBake) -> Vec<u8> {
    let h = &bake.header;
    let len = file_len(h.order, h.vertex_count).unwrap_or(0) as usize;
    let mut out = Vec::with_capacity(len);
    out.extend_from_slice(&MAGIC);
    for x in [VERSION, h.order, h.vertex_count, h.bounces, h.samples, h.albedo.to_bits()] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out.extend_from_slice(&h.seed.to_le_bytes());
    out.extend_from_slice(&h.mesh_hash.to_le_bytes());
    out.extend_from_slice(&h.baker.to_le_bytes());
    bake.transfer.iter().chain(bake.visibility.iter().flatten()).for_each(|f| out.extend_from_slice(&f.to_le_bytes()));
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    (u32_at(b, at) as u64) | ((u32_at(b, at + 4) as u64) << 32)
}

/// Whether the last four bytes are the CRC32 of the rest.
fn crc_holds(b: &[u8]) -> Result<(), FileError> {
    let (body, tail) = b.split_at(b.len() - CRC_BYTES);
    let (stored, computed) = (u32_at(tail, 0), crc32fast::hash(body));
    if stored == computed { Ok(()) } else { Err(FileError::Checksum { stored, computed }) }
}

fn hex(b: &[u8]) -> String {
    if b.is_empty() {
        return "an empty file".into();
    }
    b.iter().map(|x| format!("{x:02x}")).collect::<Vec<_>>().join(" ")
}

/// Magic and version, which decide whether the rest can be read at all.
fn check_preamble(b: &[u8]) -> Result<(), FileError> {
    let min = (HEADER_BYTES + CRC_BYTES) as u64;
    let short = |found: usize| FileError::Truncated { expected: min, found: found as u64, at_least: true };
    if b.len() < MAGIC.len() {
        return if MAGIC.starts_with(b) && !b.is_empty() { Err(short(b.len())) } else { Err(FileError::NotPrt { found: hex(b) }) };
    }
    if b[..4] != MAGIC {
        return Err(FileError::NotPrt { found: hex(&b[..4]) });
    }
    if b.len() < 8 {
        return Err(short(b.len()));
    }
    let version = u32_at(b, 4);
    if version != VERSION {
        return Err(FileError::UnsupportedVersion { found: version, supported: VERSION });
    }
    if b.len() < min as usize {
        return Err(short(b.len()));
    }
    Ok(())
}

fn header(b: &[u8]) -> PrtHeader {
    PrtHeader {
        order: u32_at(b, 8),
        vertex_count: u32_at(b, 12),
        bounces: u32_at(b, 16),
        samples: u32_at(b, 20),
        albedo: f32::from_bits(u32_at(b, 24)),
        seed: u64_at(b, 28),
        mesh_hash: u64_at(b, 36),
        baker: u32_at(b, 44),
    }
}

/// Header ranges, checked once the checksum holds (so a failure here is a writer's bug or a
/// foreign tool, not corruption).
fn check_header(h: &PrtHeader) -> Result<(), FileError> {
    if !(MIN_ORDER as u32..=MAX_ORDER as u32).contains(&h.order) {
        return Err(FileError::Invalid(format!("order {} in the header (expected {MIN_ORDER}..={MAX_ORDER})", h.order)));
    }
    if h.samples == 0 || !(0.0..=1.0).contains(&h.albedo) {
        return Err(FileError::Invalid(format!("samples {} and albedo {} in the header (expected ≥ 1 and 0..=1)", h.samples, h.albedo)));
    }
    Ok(())
}

/// The length the header promises against the actual one. A short file is truncated; a
/// longer one whose checksum holds at the promised end has trailing bytes; a longer one
/// without is corrupt (most likely a damaged count). A length mismatch with a checksum that
/// holds means a consistent file with a lying header.
fn check_len(b: &[u8], h: &PrtHeader) -> Result<(), FileError> {
    let found = b.len() as u64;
    let order_ok = (MIN_ORDER as u32..=MAX_ORDER as u32).contains(&h.order);
    let expected = match file_len(h.order, h.vertex_count) {
        Some(e) if order_ok => e,
        _ => {
            // Without a valid order the size is unknown: corruption, or a foreign header.
            crc_holds(b)?;
            check_header(h)?;
            return Err(FileError::Invalid("the header's sizes overflow".into()));
        }
    };
    if found == expected {
        return Ok(());
    }
    if crc_holds(b).is_ok() {
        return Err(FileError::Invalid(format!("the header promises {expected} bytes but the file has {found} (its checksum holds: written by another tool?)")));
    }
    if found < expected {
        return Err(FileError::Truncated { expected, found, at_least: false });
    }
    crc_holds(&b[..expected as usize])?;
    Err(FileError::Invalid(format!("{} bytes after the checksum (expected {expected} bytes)", found - expected)))
}

fn f32s(b: &[u8], start: usize, count: usize) -> Vec<f32> {
    b[start..start + 4 * count].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// Parses a whole file.
pub fn decode(b: &[u8]) -> Result<PrtBake, FileError> {
    check_preamble(b)?;
    let h = header(b);
    check_len(b, &h)?;
    crc_holds(b)?;
    check_header(&h)?;
    let (v, n) = (h.vertex_count as usize, (h.order * h.order) as usize);
    let transfer = f32s(b, HEADER_BYTES, v * n);
    let flat = f32s(b, HEADER_BYTES + 4 * v * n, v * 4);
    if let Some(k) = transfer.iter().chain(&flat).position(|f| !f.is_finite()) {
        return Err(FileError::Invalid(format!("value {k} of the payload is not finite (expected finite transfer)")));
    }
    let visibility = flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    Ok(PrtBake { header: h, transfer, visibility })
}

/// Reads and checks a `.prt` file.
pub fn read_prt(path: &Path) -> Result<PrtBake, PrtError> {
    let bytes = std::fs::read(path).map_err(|e| PrtError::file(path, FileError::Open(crate::assets::io_message(&e))))?;
    decode(&bytes).map_err(|k| PrtError::file(path, k))
}

/// [`read_prt`], then the mesh hash: a file baked for other geometry is [`FileError::Stale`].
pub fn read_prt_for(path: &Path, mesh: &PrtMesh) -> Result<PrtBake, PrtError> {
    let bake = read_prt(path)?;
    let hash = mesh.hash();
    if bake.header.mesh_hash != hash {
        return Err(PrtError::file(path, FileError::Stale { file: bake.header.mesh_hash, mesh: hash }));
    }
    Ok(bake)
}

/// The temporary file beside `path` that [`write_prt`] renames over it.
fn partial(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// Writes atomically: into a temporary file in the same directory (so the rename stays on one
/// file system), flushed to disk, then renamed over `path`. A reader sees the old file or the
/// new one, never half of one; on failure the temporary file is removed.
pub fn write_prt(path: &Path, bake: &PrtBake) -> Result<(), PrtError> {
    let err = |e: std::io::Error| PrtError::file(path, FileError::Write(crate::assets::io_message(&e)));
    if path.file_name().is_none() || path.is_dir() {
        return Err(PrtError::file(path, FileError::Write("is a directory (expected a file name)".into())));
    }
    let tmp = partial(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&encode(bake))?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    Ok(())
}

