//! Shared helpers for the assets_* tests (included with `#[path]`, so cargo does not build it
//! as a test of its own).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use whiteout_engine::assets::AssetError;

pub const GLTF2: &str = "/usr/share/assimp/models/glTF2";
pub const SKIES: &str = "/usr/share/blender/datafiles/studiolights/world";

pub fn model(rel: &str) -> PathBuf {
    Path::new(GLTF2).join(rel)
}

/// A fresh, empty directory for one test's generated files.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whiteout-assets-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `f`, failing the test (rather than unwinding through it) if the loader panicked.
pub fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(_) => panic!("{what}: the loader panicked instead of returning an error"),
    }
}

/// The error is one line, starts with `path` and contains every `needle`.
pub fn assert_error_line(err: &AssetError, path: &Path, needles: &[&str]) {
    let s = err.to_string();
    assert!(!s.contains('\n'), "error is not one line: {s:?}");
    assert!(
        s.starts_with(&path.display().to_string()),
        "error does not start with the path {}: {s}",
        path.display()
    );
    for n in needles {
        assert!(s.contains(n), "error {s:?} does not mention {n:?}");
    }
}

/// Standard base64 with padding (for data: URIs in generated fixtures).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
