//! Validation: turns declarations into merged per-pass uses and per-resource version
//! histories, rejecting everything later phases would otherwise have to guess about.
//!
//! Accesses are replayed in declaration order. Because a read must name the current version,
//! every dependency points at an earlier pass; the order phase still checks for cycles.

use super::{PassUse, Validated, VersionInfo};
use crate::access::{Access, Applies, Stage};
use crate::error::GraphError;
use crate::graph::{AccessDecl, Declarations, HandleKind, LoadOp, PassDecl, PassKind, ResourceDecl};
use crate::resource::{ImageDesc, PassId, ResourceId};
use ash::vk;

pub(crate) fn validate(graph: &Declarations) -> Result<Validated, GraphError> {
    validate_resources(graph)?;
    let mut versions = Versions::new(graph);
    let mut uses = Vec::with_capacity(graph.passes.len());
    for (i, pass) in graph.passes.iter().enumerate() {
        let id = PassId(i as u32);
        let mut merged: Vec<PassUse> = Vec::with_capacity(pass.accesses.len());
        for a in &pass.accesses {
            let decl = resource_of(graph, pass, a)?;
            check_access(pass, decl, a)?;
            let (reads, writes) = versions.apply(graph, id, a)?;
            merge(&mut merged, pass, decl, a, reads, writes)?;
        }
        check_attachments(graph, pass)?;
        uses.push(merged);
    }
    if !graph.resources.iter().any(|r| r.exported) {
        return Err(GraphError::NoOutputs);
    }
    Ok(Validated { uses, versions: versions.history })
}

const IMPORT: &str = "(import)";

fn unsupported(pass: &str, decl: &ResourceDecl, access: Access, reason: &str) -> GraphError {
    GraphError::UnsupportedAccess {
        pass: pass.to_owned(),
        resource: decl.name.clone(),
        access,
        reason: reason.to_owned(),
    }
}

/// Exports must be imports; import states must suit the resource kind.
fn validate_resources(graph: &Declarations) -> Result<(), GraphError> {
    for r in &graph.resources {
        let Some(import) = r.import else {
            if r.exported {
                return Err(GraphError::ExportNotImported { resource: r.name.clone() });
            }
            continue;
        };
        for access in import.initial.into_iter().chain([import.final_access]) {
            if let Some(reason) = kind_rule(r.is_image(), access) {
                return Err(unsupported(IMPORT, r, access, reason));
            }
        }
    }
    Ok(())
}

fn resource_of<'g>(graph: &'g Declarations, pass: &PassDecl, a: &AccessDecl) -> Result<&'g ResourceDecl, GraphError> {
    graph.resources.get(a.resource.0 as usize).ok_or_else(|| GraphError::UnknownResource {
        pass: pass.name.clone(),
        resource: a.resource,
    })
}

/// Image-only accesses on buffers and the reverse.
fn kind_rule(is_image: bool, access: Access) -> Option<&'static str> {
    match (access.info().applies, is_image) {
        (Applies::Buffers, true) => Some("a buffer-only access used on an image"),
        (Applies::Images, false) => Some("an image-only access used on a buffer"),
        _ => None,
    }
}

/// Which accesses each pass kind may declare.
fn pass_kind_rule(kind: PassKind, access: Access) -> Option<&'static str> {
    if access.is_color_attachment() || access.is_depth_attachment() {
        return (kind != PassKind::Raster).then_some("attachments need a Raster pass");
    }
    match access {
        Access::VertexBuffer | Access::IndexBuffer if kind != PassKind::Raster => {
            Some("vertex and index buffers need a Raster pass")
        }
        Access::IndirectBuffer if kind == PassKind::Transfer => {
            Some("indirect arguments need a Raster or Compute pass")
        }
        Access::TransferSrc | Access::TransferDst | Access::BlitSrc | Access::BlitDst | Access::ClearDst
            if kind == PassKind::Raster =>
        {
            Some("copies cannot run inside a Raster pass's rendering; use a Transfer or Compute pass")
        }
        _ => match access.shader_stage() {
            Some(Stage::Compute) if kind != PassKind::Compute => {
                Some("a Compute-stage access outside a Compute pass")
            }
            Some(Stage::Vertex | Stage::Fragment) if kind != PassKind::Raster => {
                Some("a Vertex/Fragment-stage access outside a Raster pass")
            }
            _ => None,
        },
    }
}

/// Accesses the image's format cannot support.
fn format_rule(desc: &ImageDesc, access: Access) -> Option<&'static str> {
    let aspect = desc.aspect();
    let depth_stencil = aspect.intersects(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL);
    if access.is_depth_attachment() && !aspect.contains(vk::ImageAspectFlags::DEPTH) {
        return Some("a depth access on a format without a depth aspect");
    }
    if access.is_color_attachment() && depth_stencil {
        return Some("a color attachment access on a depth/stencil format");
    }
    let storage = matches!(
        access,
        Access::StorageRead(_) | Access::StorageWrite(_) | Access::StorageReadWrite(_)
    );
    if storage && depth_stencil {
        return Some("a storage access on a depth/stencil format");
    }
    None
}

fn check_access(pass: &PassDecl, decl: &ResourceDecl, a: &AccessDecl) -> Result<(), GraphError> {
    let info = a.access.info();
    let handle_is_image = a.handle == HandleKind::Image;
    let reason = if handle_is_image != decl.is_image() {
        Some(if handle_is_image { "an image handle that refers to a buffer" } else { "a buffer handle that refers to an image" })
    } else if !info.in_pass {
        Some("only valid as an imported resource's initial or final state")
    } else if a.write && !info.is_write {
        Some("a read access declared through a write method; use read_image/read_buffer")
    } else if !a.write && info.is_write {
        Some("a write access declared through a read method; use a write method, which bumps the version")
    } else {
        kind_rule(decl.is_image(), a.access)
            .or_else(|| pass_kind_rule(pass.kind, a.access))
            .or_else(|| decl.image().and_then(|d| format_rule(d, a.access)))
    };
    if let Some(reason) = reason {
        return Err(unsupported(&pass.name, decl, a.access, reason));
    }
    if a.write && decl.import.is_some_and(|i| i.read_only) {
        return Err(GraphError::WriteToReadOnlyImport {
            pass: pass.name.clone(),
            resource: decl.name.clone(),
        });
    }
    Ok(())
}

/// Replays versions in declaration order.
struct Versions {
    current: Vec<u32>,
    history: Vec<Vec<VersionInfo>>,
}

impl Versions {
    fn new(graph: &Declarations) -> Self {
        Versions {
            current: vec![0; graph.resources.len()],
            history: vec![vec![VersionInfo::default()]; graph.resources.len()],
        }
    }

    /// Records one access; returns (version read, version produced).
    fn apply(&mut self, graph: &Declarations, pass: PassId, a: &AccessDecl) -> Result<(Option<u32>, Option<u32>), GraphError> {
        let r = a.resource.0 as usize;
        let current = self.current[r];
        let pass_name = || graph.passes[pass.0 as usize].name.clone();
        let decl = &graph.resources[r];
        if a.write {
            self.check_write_base(graph, pass, a, current)?;
        } else if a.version != current {
            return Err(GraphError::StaleRead {
                pass: pass_name(),
                resource: decl.name.clone(),
                read_version: a.version,
                current_version: current,
            });
        }
        let reads = (!a.write || a.reads_previous).then_some(current);
        if reads.is_some() {
            self.read(graph, pass, a.resource, current)?;
        }
        let writes = if a.write {
            self.history[r].push(VersionInfo { writer: Some(pass), readers: Vec::new() });
            self.current[r] = current + 1;
            Some(current + 1)
        } else {
            None
        };
        Ok((reads, writes))
    }

    /// A write must build on the current version, and only once per version.
    fn check_write_base(&self, graph: &Declarations, pass: PassId, a: &AccessDecl, current: u32) -> Result<(), GraphError> {
        let r = a.resource.0 as usize;
        let pass_name = &graph.passes[pass.0 as usize].name;
        let decl = &graph.resources[r];
        let produced = a.version.wrapping_add(1) as usize;
        let earlier = self.history[r].get(produced).and_then(|v| v.writer);
        if let Some(other) = earlier.filter(|&w| w != pass) {
            return Err(GraphError::DoubleWrite {
                pass: pass_name.clone(),
                other_pass: graph.passes[other.0 as usize].name.clone(),
                resource: decl.name.clone(),
                version: a.version.wrapping_add(1),
            });
        }
        if earlier == Some(pass) || self.history[r][current as usize].writer == Some(pass) {
            return Err(unsupported(pass_name, decl, a.access, "written twice in one pass"));
        }
        if a.version != current {
            return Err(GraphError::StaleRead {
                pass: pass_name.clone(),
                resource: decl.name.clone(),
                read_version: a.version,
                current_version: current,
            });
        }
        Ok(())
    }

    /// Records a read of `version`, which must have contents and come from another pass.
    fn read(&mut self, graph: &Declarations, pass: PassId, resource: ResourceId, version: u32) -> Result<(), GraphError> {
        let r = resource.0 as usize;
        let decl = &graph.resources[r];
        let pass_name = &graph.passes[pass.0 as usize].name;
        let has_contents = version > 0 || decl.import.is_some_and(|i| i.initial.is_some());
        if !has_contents {
            return Err(GraphError::ReadBeforeWrite {
                pass: pass_name.clone(),
                resource: decl.name.clone(),
            });
        }
        let info = &mut self.history[r][version as usize];
        if info.writer == Some(pass) {
            // Reading what the same pass writes is a feedback loop: a cycle of length one.
            return Err(GraphError::Cycle { passes: vec![pass_name.clone()] });
        }
        if info.readers.last() != Some(&pass) {
            info.readers.push(pass);
        }
        Ok(())
    }
}

/// Two layouts one pass may combine into one: sampling a depth image while it is bound as a
/// read-only depth attachment uses the read-only depth layout for both.
fn combined_layout(a: vk::ImageLayout, b: vk::ImageLayout) -> Option<vk::ImageLayout> {
    use vk::ImageLayout as L;
    let depth_ro = |l| matches!(l, L::DEPTH_READ_ONLY_OPTIMAL | L::DEPTH_STENCIL_READ_ONLY_OPTIMAL);
    match (a, b) {
        _ if a == b => Some(a),
        (d, L::SHADER_READ_ONLY_OPTIMAL) | (L::SHADER_READ_ONLY_OPTIMAL, d) if depth_ro(d) => Some(d),
        _ => None,
    }
}

fn merge(
    merged: &mut Vec<PassUse>,
    pass: &PassDecl,
    decl: &ResourceDecl,
    a: &AccessDecl,
    reads: Option<u32>,
    writes: Option<u32>,
) -> Result<(), GraphError> {
    let info = a.access.info();
    let layout = match decl.image() {
        Some(d) => a.access.image_layout(d.aspect()),
        None => vk::ImageLayout::UNDEFINED,
    };
    let (image_usage, buffer_usage) = if decl.is_image() {
        (info.image_usage, vk::BufferUsageFlags::empty())
    } else {
        (vk::ImageUsageFlags::empty(), info.buffer_usage)
    };
    let Some(u) = merged.iter_mut().find(|u| u.resource == a.resource) else {
        merged.push(PassUse {
            resource: a.resource,
            stage: info.stage,
            access: info.access,
            layout,
            reads,
            writes,
            image_usage,
            buffer_usage,
        });
        return Ok(());
    };
    let Some(layout) = combined_layout(u.layout, layout) else {
        let reason = format!(
            "its layout {:?} conflicts with {:?} from another access in the same pass",
            layout, u.layout
        );
        return Err(unsupported(&pass.name, decl, a.access, &reason));
    };
    u.layout = layout;
    u.stage |= info.stage;
    u.access |= info.access;
    u.reads = u.reads.or(reads);
    u.writes = u.writes.or(writes);
    u.image_usage |= image_usage;
    u.buffer_usage |= buffer_usage;
    Ok(())
}

fn image_of(graph: &Declarations, r: ResourceId) -> Option<(&str, &ImageDesc)> {
    let decl = graph.resources.get(r.0 as usize)?;
    Some((decl.name.as_str(), decl.image()?))
}

/// Load ops, depth count, resolves, extents and sample counts of a raster pass.
fn check_attachments(graph: &Declarations, pass: &PassDecl) -> Result<(), GraphError> {
    let named = |r: ResourceId| &graph.resources[r.0 as usize];
    for c in &pass.colors {
        if matches!(c.load, LoadOp::ClearDepth(_)) {
            let reason = "ClearDepth is a depth load op; use Clear([r, g, b, a])";
            return Err(unsupported(&pass.name, named(c.resource), Access::ColorAttachmentWrite, reason));
        }
    }
    for (i, d) in pass.depth.iter().enumerate() {
        let access = if d.read_only { Access::DepthAttachmentRead } else { Access::DepthAttachmentWrite };
        if i > 0 {
            let reason = "a pass has at most one depth attachment";
            return Err(unsupported(&pass.name, named(d.resource), access, reason));
        }
        if matches!(d.load, LoadOp::Clear(_)) {
            let reason = "Clear is a color load op; use ClearDepth(d)";
            return Err(unsupported(&pass.name, named(d.resource), access, reason));
        }
    }
    check_resolves(graph, pass)?;
    check_extents_and_samples(graph, pass)
}

fn check_resolves(graph: &Declarations, pass: &PassDecl) -> Result<(), GraphError> {
    for (i, r) in pass.resolves.iter().enumerate() {
        let is_attachment = pass.colors.iter().any(|c| c.resource == r.source);
        let source = image_of(graph, r.source).filter(|_| is_attachment);
        let Some((source_name, src)) = source else {
            return Err(GraphError::ResolveNotAttachment {
                pass: pass.name.clone(),
                resource: graph.resource_name(r.source).to_owned(),
            });
        };
        let (target_name, dst) = image_of(graph, r.target).ok_or_else(|| GraphError::UnknownResource {
            pass: pass.name.clone(),
            resource: r.target,
        })?;
        if pass.resolves[..i].iter().any(|p| p.source == r.source) {
            let reason = "the attachment is already resolved in this pass";
            return Err(unsupported(&pass.name, &graph.resources[r.target.0 as usize], Access::ResolveWrite, reason));
        }
        let reason = if src.sample_count() < 2 {
            Some(format!("the source has {} sample; a resolve needs a multisampled source", src.sample_count()))
        } else if dst.sample_count() != 1 {
            Some(format!("the target has {} samples; it must have 1", dst.sample_count()))
        } else if src.format != dst.format {
            Some(format!("formats differ ({:?} vs {:?})", src.format, dst.format))
        } else if src.extent_2d() != dst.extent_2d() {
            Some(format!(
                "extents differ ({}x{} vs {}x{})",
                src.extent.width, src.extent.height, dst.extent.width, dst.extent.height
            ))
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(GraphError::ResolveSampleMismatch {
                pass: pass.name.clone(),
                source_image: source_name.to_owned(),
                target: target_name.to_owned(),
                reason,
            });
        }
    }
    Ok(())
}

fn check_extents_and_samples(graph: &Declarations, pass: &PassDecl) -> Result<(), GraphError> {
    let sampled = pass.colors.iter().map(|c| c.resource).chain(pass.depth.iter().map(|d| d.resource));
    let all = sampled.clone().chain(pass.resolves.iter().map(|r| r.target));
    let mut first: Option<&ImageDesc> = None;
    for r in all {
        let Some((name, desc)) = image_of(graph, r) else { continue };
        let expected = *first.get_or_insert(desc);
        if desc.extent_2d() != expected.extent_2d() {
            return Err(GraphError::AttachmentExtentMismatch {
                pass: pass.name.clone(),
                resource: name.to_owned(),
                width: expected.extent.width,
                height: expected.extent.height,
                found_width: desc.extent.width,
                found_height: desc.extent.height,
            });
        }
    }
    let mut samples: Option<u32> = None;
    for r in sampled {
        let Some((name, desc)) = image_of(graph, r) else { continue };
        let expected = *samples.get_or_insert(desc.sample_count());
        if desc.sample_count() != expected {
            return Err(GraphError::AttachmentSampleMismatch {
                pass: pass.name.clone(),
                resource: name.to_owned(),
                expected,
                found: desc.sample_count(),
            });
        }
    }
    Ok(())
}
