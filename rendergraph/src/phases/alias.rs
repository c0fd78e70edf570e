//! Aliasing: place live transient resources at offsets inside a few heaps by lifetime.
//!
//! Greedy by size with best fit (the "greedy by size" offset planner): resources are sorted
//! by size, largest first; each goes into the smallest gap, between resources whose lifetimes
//! overlap its own, that holds it at its alignment, or on top of them if no gap does. Large
//! render targets are placed first, so the small ones fill what the large ones leave.
//!
//! Images and buffers use separate heaps (so `bufferImageGranularity` never applies), and
//! resources with different memory-type masks use separate heaps (so each heap can be
//! allocated from one memory type every resource in it accepts).

mod overlaps;

use crate::graph::{Declarations, ResourceDesc};
use crate::plan::{HeapKind, HeapPlan, MemoryPlan, Placement, PlannedResource, TransientBytes};
use crate::requirements::MemoryRequirements;

/// A live transient resource waiting for a place.
#[derive(Clone, Copy, Debug)]
struct Item {
    resource: usize,
    first: usize,
    last: usize,
    size: u64,
    alignment: u64,
}

pub(crate) fn alias(graph: &Declarations, resources: &[PlannedResource], reqs: &dyn MemoryRequirements) -> MemoryPlan {
    let mut groups: Vec<((HeapKind, u32), Vec<Item>)> = Vec::new();
    for (i, r) in resources.iter().enumerate() {
        let (Some(first), Some(last)) = (r.first_use, r.last_use) else { continue };
        if r.imported {
            continue;
        }
        let (kind, req) = match &graph.resources[i].desc {
            ResourceDesc::Image(d) => (HeapKind::Images, reqs.image(d, r.image_usage)),
            ResourceDesc::Buffer(d) => (HeapKind::Buffers, reqs.buffer(d, r.buffer_usage)),
        };
        let item = Item { resource: i, first, last, size: req.size, alignment: req.alignment.max(1) };
        let key = (kind, req.memory_type_bits);
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, items)) => items.push(item),
            None => groups.push((key, vec![item])),
        }
    }
    // Heaps in a fixed order: images before buffers, then by memory-type mask.
    groups.sort_by_key(|(key, _)| *key);

    let mut plan = MemoryPlan { placements: vec![None; resources.len()], ..MemoryPlan::default() };
    for ((kind, memory_type_bits), mut items) in groups {
        let heap = plan.heaps.len();
        let (size, alignment) = place_group(&mut items, heap, &mut plan.placements);
        plan.heaps.push(HeapPlan { size, alignment, memory_type_bits, kind });
    }
    plan.transient_bytes = transient_bytes(resources, &plan);
    plan
}

/// Places one heap's items; returns the heap's (size, alignment).
fn place_group(items: &mut [Item], heap: usize, placements: &mut [Option<crate::plan::Placement>]) -> (u64, u64) {
    items.sort_by(|a, b| b.size.cmp(&a.size).then(a.first.cmp(&b.first)).then(a.resource.cmp(&b.resource)));
    let lifetimes: Vec<(usize, usize)> = items.iter().map(|i| (i.first, i.last)).collect();
    let mut placed = overlaps::Overlaps::new(&lifetimes);
    let mut conflicts: Vec<(u64, u64)> = Vec::new();
    let (mut size, mut alignment) = (0u64, 1u64);
    for (i, item) in items.iter().enumerate() {
        conflicts.clear();
        placed.overlapping(item.first, item.last, &mut conflicts);
        conflicts.sort_unstable();
        let offset = best_fit(&conflicts, item.size, item.alignment);
        let end = offset + item.size;
        placed.place(i, (offset, end));
        placements[item.resource] = Some(Placement { heap, offset, size: item.size });
        size = size.max(end);
        alignment = alignment.max(item.alignment);
    }
    (size, alignment)
}

fn align_up(x: u64, a: u64) -> u64 {
    x.div_ceil(a) * a
}

/// Lowest offset of the smallest gap between `taken` ranges (sorted by start) that fits
/// `size` at `alignment`; the top of the stack if none does.
fn best_fit(taken: &[(u64, u64)], size: u64, alignment: u64) -> u64 {
    let mut cursor = 0u64;
    let mut best: Option<(u64, u64)> = None; // (gap size, offset)
    for &(start, end) in taken {
        let offset = align_up(cursor, alignment);
        if start >= offset + size {
            let gap = start - cursor;
            match best {
                Some((g, _)) if g <= gap => {}
                _ => best = Some((gap, offset)),
            }
        }
        cursor = cursor.max(end);
    }
    best.map_or_else(|| align_up(cursor, alignment), |(_, offset)| offset)
}

/// Bytes without aliasing, with aliasing, and the peak alive at one pass.
fn transient_bytes(resources: &[PlannedResource], plan: &MemoryPlan) -> TransientBytes {
    let passes = resources.iter().filter_map(|r| r.last_use).max().map_or(0, |l| l + 1);
    let mut delta = vec![0i128; passes + 1];
    let mut unaliased = 0u64;
    for (r, p) in resources.iter().zip(&plan.placements) {
        let (Some(p), Some(first), Some(last)) = (p, r.first_use, r.last_use) else { continue };
        unaliased += p.size;
        delta[first] += i128::from(p.size);
        delta[last + 1] -= i128::from(p.size);
    }
    let mut alive = 0i128;
    let mut peak = 0i128;
    for d in &delta {
        alive += d;
        peak = peak.max(alive);
    }
    TransientBytes {
        unaliased,
        aliased: plan.heaps.iter().map(|h| h.size).sum(),
        peak_live: peak as u64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_fit_prefers_the_smallest_gap_that_fits() {
        // Gaps: [100, 200) is 100 bytes, [300, 1000) is 700 bytes.
        let taken = [(0, 100), (200, 300), (1000, 1100)];
        assert_eq!(best_fit(&taken, 80, 1), 100);
        assert_eq!(best_fit(&taken, 150, 1), 300);
        assert_eq!(best_fit(&taken, 800, 1), 1100);
    }

    #[test]
    fn best_fit_respects_alignment_inside_a_gap() {
        let taken = [(0, 10), (300, 400)];
        assert_eq!(best_fit(&taken, 100, 256), 512);
        assert_eq!(best_fit(&taken, 40, 256), 256);
    }
}
