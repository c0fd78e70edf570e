//! The one error type of the asset loaders, and the guard that turns a decoder's panic into it.
use std::fmt;
use std::path::{Path, PathBuf};

/// What kind of problem an [`AssetError`] reports, for callers (and tests) that branch on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The file (or a buffer or image file it refers to) could not be opened or read.
    Open,
    /// The bytes are not the expected format at all (wrong magic, not JSON or GLB).
    NotFormat,
    /// The file ends before the data its header or JSON promises.
    Truncated,
    /// The glTF JSON does not parse or does not satisfy the glTF 2.0 schema.
    Json,
    /// The file parses but its contents are inconsistent (an index or range out of bounds,
    /// mismatched counts, a missing required attribute).
    Invalid,
    /// A decoder (image, EXR) rejected the data.
    Decode,
    /// Valid, but uses something this loader does not support.
    Unsupported,
}

/// An asset failed to load. `Display` is one line: `PATH: what is wrong (what was expected)`.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{position}: {message}", path.display())]
pub struct AssetError {
    /// The file that was asked for (for a missing buffer, still the `.gltf` that refers to it).
    pub path: PathBuf,
    /// The category of the problem.
    pub kind: ErrorKind,
    /// `":LINE:COL"` for a JSON syntax or schema error in a `.gltf`, else empty, so the line
    /// reads `PATH:LINE:COL: message` as the command-line tools print positions.
    position: String,
    message: String,
}

impl AssetError {
    /// Builds an error; newlines in `message` are folded so that `Display` stays one line.
    pub fn new(path: &Path, kind: ErrorKind, message: impl fmt::Display) -> Self {
        let message = one_line(&message.to_string());
        AssetError {
            path: path.to_path_buf(),
            kind,
            position: String::new(),
            message,
        }
    }

    /// Adds a 1-based line and column inside the file.
    pub(crate) fn at(mut self, line: usize, column: usize) -> Self {
        self.position = format!(":{line}:{column}");
        self
    }

    /// The message without the leading path.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The file could not be opened: `PATH: cannot open: No such file or directory`.
    pub(crate) fn open(path: &Path, err: &std::io::Error) -> Self {
        AssetError::new(
            path,
            ErrorKind::Open,
            format!("cannot open: {}", io_message(err)),
        )
    }

    /// Prefixes the message with a location inside the file, such as `mesh 0 primitive 1`.
    pub(crate) fn within(mut self, location: impl fmt::Display) -> Self {
        self.message = format!("{location}: {}", self.message);
        self
    }
}

/// The OS message of an I/O error without the " (os error N)" suffix std appends.
pub(crate) fn io_message(err: &std::io::Error) -> String {
    let s = err.to_string();
    match s.rfind(" (os error ") {
        Some(i) if s.ends_with(')') => s[..i].to_string(),
        _ => s,
    }
}

/// Folds any line breaks (decoders' messages sometimes have them) into "; ".
fn one_line(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for (i, line) in s
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .enumerate()
    {
        if i > 0 {
            out.push_str("; ");
        }
        out.push_str(line);
    }
    out
}

/// Runs a decoder that might panic on hostile input, turning a panic into an error.
pub(crate) fn guard<T>(
    path: &Path,
    what: &str,
    f: impl FnOnce() -> Result<T, AssetError>,
) -> Result<T, AssetError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(AssetError::new(
                path,
                ErrorKind::Decode,
                format!("cannot decode: {what} failed internally ({why})"),
            ))
        }
    }
}

impl From<AssetError> for crate::error::EngineError {
    fn from(e: AssetError) -> Self {
        crate::error::EngineError::Asset(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_is_one_line_and_starts_with_path() {
        let e = AssetError::new(Path::new("x.gltf"), ErrorKind::Json, "bad\nthing\n\n here");
        assert_eq!(e.to_string(), "x.gltf: bad; thing; here");
    }

    #[test]
    fn open_error_drops_os_error_code() {
        let err = std::fs::File::open("/nonexistent/whiteout/x.glb").unwrap_err();
        let e = AssetError::open(Path::new("x.glb"), &err);
        assert_eq!(
            e.to_string(),
            "x.glb: cannot open: No such file or directory"
        );
    }

    #[test]
    fn within_prefixes_location() {
        let e = AssetError::new(
            Path::new("a.gltf"),
            ErrorKind::Invalid,
            "POSITION attribute missing",
        )
        .within("mesh 0 primitive 0");
        assert_eq!(
            e.to_string(),
            "a.gltf: mesh 0 primitive 0: POSITION attribute missing"
        );
    }

    #[test]
    fn guard_turns_panic_into_error() {
        let r: Result<(), _> = guard(Path::new("p.exr"), "exr", || panic!("boom"));
        let e = r.unwrap_err();
        assert_eq!(e.kind, ErrorKind::Decode);
        assert!(e.to_string().starts_with("p.exr: cannot decode:"), "{e}");
        assert!(e.to_string().contains("boom"));
    }
}
