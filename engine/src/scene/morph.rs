//! The procedural face rig's mesh source (`face = { targets, resolution }`); the `[morph]`
//! block is the `morph` technique's (`techniques::morph::block`).
use super::error::SceneError;
use super::prt::Err;
use serde::Deserialize;
use toml::Spanned;

/// The largest face rig (targets, vertices per side) a scene may ask for.
pub const MAX_FACE_TARGETS: u32 = 1024;
pub const MAX_FACE_RESOLUTION: u32 = 512;

/// A procedural face with `targets` localised morph targets on a `resolution`² grid.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Face {
    pub targets: u32,
    #[serde(default = "default_resolution")]
    pub resolution: u32,
}

fn default_resolution() -> u32 {
    96
}

/// Checks a face rig's size.
pub(super) fn face(f: &Spanned<Face>, err: &Err) -> Result<Face, SceneError> {
    let v = *f.get_ref();
    if !((1..=MAX_FACE_TARGETS).contains(&v.targets) && (8..=MAX_FACE_RESOLUTION).contains(&v.resolution)) {
        return Err(err(f.span(), format!("face needs 1 to {MAX_FACE_TARGETS} targets and a resolution of 8 to {MAX_FACE_RESOLUTION}")));
    }
    Ok(v)
}
