//! What each live pass declares it touches, in bytes: every resource it reads or writes, whole
//! (all mips, layers and MSAA samples, tightly packed), once per direction. This is the memory
//! input of a model (`whiteout gpu-model`), not a measurement: a pass that reads a corner of a
//! texture, or whose reads a cache holds, moves less.
use crate::plan::Plan;
use crate::requirements::null_image_size;
use crate::ImageDesc;

/// One pass's declared traffic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassTraffic {
    pub read_bytes: u64,
    pub written_bytes: u64,
    /// Colour attachments of its rendering (resolve targets not counted).
    pub colour_attachments: u32,
}

/// Per live pass, in execution order: each use's resource size, counted once as read when the
/// pass reads it and once as written when it writes it.
pub(super) fn traffic(plan: &Plan, descs: &[Option<ImageDesc>], buffer_sizes: &[u64]) -> Vec<PassTraffic> {
    let size = |r: usize| descs.get(r).and_then(|d| d.as_ref()).map_or_else(|| buffer_sizes.get(r).copied().unwrap_or(0), null_image_size);
    plan.passes
        .iter()
        .map(|p| {
            let mut t = PassTraffic { colour_attachments: p.rendering.as_ref().map_or(0, |r| r.color.len() as u32), ..Default::default() };
            for u in &p.uses {
                let bytes = size(u.resource.0 as usize);
                if u.reads.is_some() {
                    t.read_bytes += bytes;
                }
                if u.writes.is_some() {
                    t.written_bytes += bytes;
                }
            }
            t
        })
        .collect()
}
