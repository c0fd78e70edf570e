//! Rendering: dynamic-rendering attachments, load/store ops and resolves of raster passes.
//!
//! Store ops come from the version graph: a written attachment version that no later live
//! pass reads, on a transient image, is stored DONT_CARE. That is what lets a 4× MSAA target
//! whose resolve is its only consumer stay on-chip on tilers and skip the write-back elsewhere.

use super::Validated;
use crate::graph::{Declarations, LoadOp, PassKind};
use crate::plan::{ColorAttachment, DepthAttachment, RenderingInfo};
use crate::resource::{PassId, ResourceId};
use ash::vk;

/// `RenderingInfo` per ordered pass; None for non-raster passes and raster passes without
/// attachments (the render area would be unknown).
pub(crate) fn rendering(graph: &Declarations, v: &Validated, order: &[PassId], live: &[bool]) -> Vec<Option<RenderingInfo>> {
    order.iter().map(|&p| pass_rendering(graph, v, p, live)).collect()
}

fn pass_rendering(graph: &Declarations, v: &Validated, p: PassId, live: &[bool]) -> Option<RenderingInfo> {
    let pass = &graph.passes[p.0 as usize];
    if pass.kind != PassKind::Raster {
        return None;
    }
    let store = |r: ResourceId| store_op(graph, v, p, r, live);
    let color: Vec<ColorAttachment> = pass
        .colors
        .iter()
        .map(|c| ColorAttachment {
            image: c.resource,
            load: c.load,
            store: store(c.resource),
            resolve: pass.resolves.iter().find(|r| r.source == c.resource).map(|r| r.target),
        })
        .collect();
    let depth = pass.depth.first().map(|d| DepthAttachment {
        image: d.resource,
        load: if d.read_only { LoadOp::Load } else { d.load },
        store: if d.read_only { vk::AttachmentStoreOp::NONE } else { store(d.resource) },
        read_only: d.read_only,
    });
    let first = color.first().map(|c| c.image).or(depth.as_ref().map(|d| d.image))?;
    let extent = graph.image_desc(first)?.extent_2d();
    Some(RenderingInfo { extent, color, depth })
}

/// STORE if the resource is imported or a later live pass reads the version `p` writes.
fn store_op(graph: &Declarations, v: &Validated, p: PassId, r: ResourceId, live: &[bool]) -> vk::AttachmentStoreOp {
    if graph.is_imported(r) {
        return vk::AttachmentStoreOp::STORE;
    }
    let written = v.uses[p.0 as usize].iter().find(|u| u.resource == r).and_then(|u| u.writes);
    let read_later = written.is_some_and(|version| {
        v.versions[r.0 as usize][version as usize].readers.iter().any(|q| live[q.0 as usize])
    });
    if read_later {
        vk::AttachmentStoreOp::STORE
    } else {
        vk::AttachmentStoreOp::DONT_CARE
    }
}
