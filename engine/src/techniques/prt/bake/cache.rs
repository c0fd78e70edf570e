//! `load_or_bake`: the engine's way in. A `.prt` beside the mesh is a cache: used when it is
//! intact, for this mesh and for these settings; otherwise re-baked and rewritten, with the
//! reason logged.

use std::path::Path;

use super::error::{FileError, PrtError};
use super::mesh::PrtMesh;
use super::prt_file::{read_prt_for, write_prt};
use super::{bake, BakeSettings, PrtBake, PrtHeader, BAKER_VERSION};

/// Where [`load_or_bake`]'s result came from.
#[derive(Clone, Debug, PartialEq)]
pub enum PrtSource {
    /// The file was read and matched.
    Loaded,
    /// Baked (and written) because of `reason`: missing, unreadable, stale or other settings.
    Baked { reason: String },
}

/// Why a good file's bake differs from what `settings` ask for, if it does: another baker
/// (`BAKER_VERSION`), or other settings.
fn settings_differ(h: &PrtHeader, s: &BakeSettings) -> Option<String> {
    if h.baker != BAKER_VERSION {
        return Some(format!("baked by baker version {}; this build's baker is version {BAKER_VERSION}", h.baker));
    }
    let file = (h.order, h.bounces, h.samples, h.seed, h.albedo.to_bits());
    let asked = (s.order as u32, s.bounces, s.samples, s.seed, s.albedo.to_bits());
    (file != asked).then(|| {
        format!(
            "baked with order {}, {} bounces, {} samples, seed {}, albedo {}; asked for order {}, {} bounces, {} samples, seed {}, albedo {}",
            h.order, h.bounces, h.samples, h.seed, h.albedo, s.order, s.bounces, s.samples, s.seed, s.albedo
        )
    })
}

/// Reads `path` if it holds this mesh's bake with these settings; otherwise bakes, writes
/// `path` atomically and logs why (info for a missing file, warn for anything else). An error
/// means the settings or mesh are bad, or the new file could not be written.
pub fn load_or_bake(path: &Path, mesh: &PrtMesh, settings: &BakeSettings) -> Result<(PrtBake, PrtSource), PrtError> {
    settings.validate()?;
    let reason = match read_prt_for(path, mesh) {
        Ok(b) => match settings_differ(&b.header, settings) {
            None => return Ok((b, PrtSource::Loaded)),
            Some(why) => {
                log::info!("{}: {why}; re-baking it", path.display());
                why
            }
        },
        Err(e) => {
            let missing = matches!(e.file_error(), Some(FileError::Open(_))) && !path.exists();
            let why = e.to_string();
            if missing {
                log::info!("{why}; baking it");
            } else {
                log::warn!("{why}; re-baking it");
            }
            why
        }
    };
    let baked = bake(mesh, settings)?;
    write_prt(path, &baked)?;
    Ok((baked, PrtSource::Baked { reason }))
}
