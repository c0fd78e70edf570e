//! Small checks and defaults the scene blocks share.

/// Whether every component is finite (TOML accepts `nan` and `inf`).
pub fn finite(vs: &[&[f32; 3]]) -> bool {
    vs.iter().all(|v| v.iter().all(|x| x.is_finite()))
}

/// The serde default 1.0.
pub fn one() -> f32 {
    1.0
}

/// `true`, for serde defaults.
pub fn yes() -> bool {
    true
}
