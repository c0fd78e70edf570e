//! The baker's errors. Each `Display` is one line a user can act on; file errors start with
//! the file's path.

use std::path::{Path, PathBuf};

use crate::assets::AssetError;

#[derive(Debug, thiserror::Error)]
pub enum PrtError {
    /// A knob out of range, e.g. "order 5 (expected 2, 3 or 4)".
    #[error("{0}")]
    Settings(String),
    /// The mesh cannot be baked (mismatched counts, an index out of range, NaN positions).
    #[error("{0}")]
    Mesh(String),
    /// The glTF file did not load. Transparent, so that an error chain (anyhow's `{:#}`)
    /// prints the asset's one line once rather than again as a "source".
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// A `.prt` file could not be read, written or trusted.
    #[error("{}: {kind}", path.display())]
    File { path: PathBuf, kind: FileError },
}

impl PrtError {
    pub fn file(path: &Path, kind: FileError) -> Self {
        PrtError::File { path: path.to_path_buf(), kind }
    }

    /// The file problem, for callers that branch on it.
    pub fn file_error(&self) -> Option<&FileError> {
        match self {
            PrtError::File { kind, .. } => Some(kind),
            _ => None,
        }
    }
}

/// What is wrong with a `.prt` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FileError {
    #[error("cannot open: {0}")]
    Open(String),
    #[error("cannot write: {0}")]
    Write(String),
    #[error("not a PRT file (expected the magic bytes \"WPRT\", found {found})")]
    NotPrt { found: String },
    #[error("PRT format version {found} is not supported (this build reads version {supported}); re-run whiteout bake-prt")]
    UnsupportedVersion { found: u32, supported: u32 },
    #[error("truncated: expected {}{expected} bytes, found {found}", if *.at_least { "at least " } else { "" })]
    Truncated { expected: u64, found: u64, at_least: bool },
    #[error("checksum mismatch: the file stores CRC32 {stored:08x} but its contents hash to {computed:08x} (the file is corrupt; re-run whiteout bake-prt)")]
    Checksum { stored: u32, computed: u32 },
    /// Intact (the checksum holds) but inconsistent: a header field out of range, or a size
    /// that disagrees with the header.
    #[error("{0}")]
    Invalid(String),
    #[error("stale: baked for mesh hash {file:016x}, this mesh hashes to {mesh:016x}; re-run whiteout bake-prt")]
    Stale { file: u64, mesh: u64 },
}
