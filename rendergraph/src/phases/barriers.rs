//! Barriers: minimal synchronization2 barriers, one batch per pass boundary.
//!
//! Each resource carries its last write (stage, access), the stages that read it since, the
//! (stage, access) pairs that write was made visible to, and its layout. Before each pass,
//! for each resource it uses:
//! - a layout change always emits an image barrier that waits on the last write and reads;
//! - read-after-write emits write → read unless an earlier barrier already made the write
//!   visible to that stage and access (so a second sampled read emits nothing);
//! - write-after-read is an execution dependency on the readers' stages (no access mask);
//! - write-after-write makes the previous write available.
//!
//! The first use of a transient starts from UNDEFINED and waits on whatever last used the
//! memory it is placed in (the alias predecessors), so that aliasing cannot race.
//! Everything before one pass goes into one [`BarrierBatch`].

use super::Validated;
use crate::access::{read_part, write_part};
use crate::graph::Declarations;
use crate::plan::{BarrierBatch, BufferBarrier, ImageBarrier, MemoryBarrier, MemoryPlan, Placement};
use crate::resource::{PassId, ResourceId};
use ash::vk;

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

pub(crate) struct Barriers {
    pub per_pass: Vec<BarrierBatch>,
    pub final_batch: BarrierBatch,
}

/// Synchronization state of one resource.
#[derive(Clone, Debug)]
struct Track {
    layout: vk::ImageLayout,
    /// Stage of the last write, or of the last layout transition (which counts as a write
    /// that later accesses must chain after).
    write_stage: S,
    write_access: A,
    read_stages: S,
    /// (stage, read access) pairs the last write has been made visible to.
    visible: Vec<(S, A)>,
    /// A transient whose first use has been emitted.
    started: bool,
    /// An imported resource not used yet this frame.
    import_pending: bool,
}

/// One access to synchronize: a pass's merged use, or an import's final state.
#[derive(Clone, Copy, Debug)]
struct Want {
    stage: S,
    access: A,
    layout: vk::ImageLayout,
    writes: bool,
}

pub(crate) fn barriers(graph: &Declarations, v: &Validated, order: &[PassId], memory: &MemoryPlan) -> Barriers {
    let mut tracks: Vec<Track> = (0..graph.resources.len()).map(|r| initial_track(graph, r)).collect();
    let mut aliases = AliasTracker { heaps: vec![Vec::new(); memory.heaps.len()] };
    let per_pass = order
        .iter()
        .map(|p| {
            let mut batch = BarrierBatch::default();
            for u in &v.uses[p.0 as usize] {
                let want = Want { stage: u.stage, access: u.access, layout: u.layout, writes: u.writes.is_some() };
                let r = u.resource.0 as usize;
                if !tracks[r].started {
                    let placement = memory.placements[r];
                    first_use(graph, &mut tracks, &mut aliases, u.resource, placement, want, &mut batch);
                } else {
                    transition(graph, &mut tracks[r], u.resource, want, &mut batch);
                }
                apply(&mut tracks[r], want);
            }
            batch
        })
        .collect();
    let mut final_batch = BarrierBatch::default();
    for (r, decl) in graph.resources.iter().enumerate() {
        let Some(import) = decl.import else { continue };
        let info = import.final_access.info();
        let layout = decl.image().map_or(vk::ImageLayout::UNDEFINED, |d| import.final_access.image_layout(d.aspect()));
        let want = Want { stage: info.stage, access: info.access, layout, writes: info.is_write };
        transition(graph, &mut tracks[r], ResourceId(r as u32), want, &mut final_batch);
        apply(&mut tracks[r], want);
    }
    Barriers { per_pass, final_batch }
}

fn initial_track(graph: &Declarations, r: usize) -> Track {
    let decl = &graph.resources[r];
    let mut t = Track {
        layout: vk::ImageLayout::UNDEFINED,
        write_stage: S::NONE,
        write_access: A::NONE,
        read_stages: S::NONE,
        visible: Vec::new(),
        started: decl.import.is_some(),
        import_pending: decl.import.is_some(),
    };
    if let Some(access) = decl.import.and_then(|i| i.initial) {
        let info = access.info();
        if let Some(d) = decl.image() {
            t.layout = access.image_layout(d.aspect());
        }
        if info.is_write {
            t.write_stage = info.stage;
            t.write_access = write_part(info.access);
        } else {
            t.read_stages = info.stage;
        }
    }
    t
}

fn aspect(graph: &Declarations, r: ResourceId) -> vk::ImageAspectFlags {
    graph.image_desc(r).map_or(vk::ImageAspectFlags::COLOR, |d| d.aspect())
}

fn is_image(graph: &Declarations, r: ResourceId) -> bool {
    graph.image_desc(r).is_some()
}

/// Barrier before an access to a resource already in use (or imported).
fn transition(graph: &Declarations, t: &mut Track, r: ResourceId, want: Want, batch: &mut BarrierBatch) {
    let image = is_image(graph, r);
    if image && t.layout != want.layout {
        let mut src_stage = t.write_stage | t.read_stages;
        if src_stage.is_empty() && t.import_pending {
            // Nothing this frame to wait on: chain with a semaphore wait at the first
            // access's stage instead (swapchain acquire), or the transition could run
            // before the image is available.
            src_stage = want.stage;
        }
        batch.images.push(ImageBarrier {
            image: r,
            src_stage,
            src_access: t.write_access,
            dst_stage: want.stage,
            dst_access: want.access,
            old_layout: t.layout,
            new_layout: want.layout,
            aspect: aspect(graph, r),
        });
        after_transition(t, want);
        return;
    }
    let read_bits = read_part(want.access);
    let need_raw = !read_bits.is_empty() && !t.write_stage.is_empty() && !covered(&t.visible, want.stage, read_bits);
    let need_war = want.writes && !t.read_stages.is_empty();
    let need_waw = want.writes && t.read_stages.is_empty() && !t.write_stage.is_empty();
    if !(need_raw || need_war || need_waw) {
        return;
    }
    let after_write = need_raw || need_waw;
    let mut src_stage = if need_war { t.read_stages } else { S::NONE };
    if after_write {
        src_stage |= t.write_stage;
    }
    let src_access = if after_write { t.write_access } else { A::NONE };
    if image {
        batch.images.push(ImageBarrier {
            image: r,
            src_stage,
            src_access,
            dst_stage: want.stage,
            dst_access: want.access,
            old_layout: t.layout,
            new_layout: t.layout,
            aspect: aspect(graph, r),
        });
    } else {
        batch.buffers.push(BufferBarrier {
            buffer: r,
            src_stage,
            src_access,
            dst_stage: want.stage,
            dst_access: want.access,
        });
    }
    if need_raw {
        t.visible.push((want.stage, read_bits));
    }
}

/// Whether an earlier barrier already made the last write visible to this stage and access.
fn covered(visible: &[(S, A)], stage: S, access: A) -> bool {
    visible.iter().any(|&(s, a)| s.contains(stage) && a.contains(access))
}

/// After a layout transition, later accesses must chain after the barrier's destination.
fn after_transition(t: &mut Track, want: Want) {
    t.layout = want.layout;
    t.write_stage = want.stage;
    t.write_access = A::NONE;
    t.read_stages = S::NONE;
    t.visible.clear();
    t.visible.push((want.stage, read_part(want.access)));
}

/// Records the access itself.
fn apply(t: &mut Track, want: Want) {
    if want.writes {
        t.write_stage = want.stage;
        t.write_access = write_part(want.access);
        t.read_stages = S::NONE;
        t.visible.clear();
    } else {
        t.read_stages |= want.stage;
    }
    t.import_pending = false;
}

/// First use of a transient: UNDEFINED for images, and a wait on the memory's previous
/// occupants for both images and buffers.
fn first_use(
    graph: &Declarations,
    tracks: &mut [Track],
    aliases: &mut AliasTracker,
    r: ResourceId,
    placement: Option<Placement>,
    want: Want,
    batch: &mut BarrierBatch,
) {
    let (src_stage, src_access) = placement.map_or((S::NONE, A::NONE), |p| aliases.previous(p, tracks));
    if let Some(p) = placement {
        aliases.claim(p, r, (src_stage, src_access));
    }
    let t = &mut tracks[r.0 as usize];
    t.started = true;
    if is_image(graph, r) {
        batch.images.push(ImageBarrier {
            image: r,
            src_stage,
            src_access,
            dst_stage: want.stage,
            dst_access: want.access,
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: want.layout,
            aspect: aspect(graph, r),
        });
        after_transition(t, want);
    } else if !src_stage.is_empty() {
        batch.memory.push(MemoryBarrier { resource: r, src_stage, src_access, dst_stage: want.stage, dst_access: want.access });
    }
}

/// Which resource last occupied each byte range of each heap, in execution order, and what
/// every earlier occupant of that range did.
struct AliasTracker {
    /// Per heap: disjoint segments sorted by start.
    heaps: Vec<Vec<Segment>>,
}

#[derive(Clone, Copy, Debug)]
struct Segment {
    start: u64,
    end: u64,
    owner: u32,
    /// Stages and writes of the occupants before `owner`. A transient's first-use barrier
    /// waits on them too, not only on the last occupant: the chain through that occupant's own
    /// first-use barrier is enough for Vulkan, but synchronization validation (1.3.239) does
    /// not follow it through a multisampled occupant, and waiting on what already finished
    /// costs nothing.
    earlier: (S, A),
}

impl AliasTracker {
    /// Stages and writes of the resources that used this memory before; their lifetimes have
    /// ended (overlapping lifetimes never share memory), so their tracks are final.
    fn previous(&self, p: Placement, tracks: &[Track]) -> (S, A) {
        let end = p.offset + p.size;
        let mut stage = S::NONE;
        let mut access = A::NONE;
        for seg in &self.heaps[p.heap] {
            if seg.start < end && p.offset < seg.end {
                let t = &tracks[seg.owner as usize];
                stage |= t.write_stage | t.read_stages | seg.earlier.0;
                access |= t.write_access | seg.earlier.1;
            }
        }
        (stage, access)
    }

    /// `r` now owns [offset, offset + size); what the memory saw before is remembered.
    fn claim(&mut self, p: Placement, r: ResourceId, before: (S, A)) {
        let (start, end) = (p.offset, p.offset + p.size);
        let segments = &mut self.heaps[p.heap];
        let mut kept = Vec::with_capacity(segments.len() + 2);
        for &seg in segments.iter() {
            if seg.end <= start || seg.start >= end {
                kept.push(seg);
                continue;
            }
            if seg.start < start {
                kept.push(Segment { end: start, ..seg });
            }
            if seg.end > end {
                kept.push(Segment { start: end, ..seg });
            }
        }
        kept.push(Segment { start, end, owner: r.0, earlier: before });
        kept.sort_unstable_by_key(|s| s.start);
        *segments = kept;
    }
}
