//! Built-in scenes.
pub mod smoke;

/// The scenes built into the binary, by name.
pub const BUILT_IN: &[&str] = &["smoke"];
