//! The placed resources whose lifetimes meet a new one's, without scanning every placed
//! resource (which made placement O(n²) in the resources of a heap).
//!
//! An interval [first, last] meets [a, b] exactly when it contains pass `a`, or starts in
//! (a, b]; the two sets are disjoint, so each overlapping interval is reported once. A segment
//! tree over pass indices answers the first (each interval is listed at the O(log n) nodes that
//! tile it; the nodes from leaf `a` up to the root list exactly the intervals containing `a`),
//! and the intervals sorted by first use answer the second (a binary search, then a run).
//!
//! Every lifetime is known before placement starts; only which ones are placed yet changes.
//! So both structures are built once, flat, and a query skips what is not placed yet: the
//! whole placement costs O(n log n) plus the number of overlapping pairs, with no allocation
//! per resource.
#![deny(unsafe_code)]

/// A placed byte range [offset, end).
pub(super) type Range = (u64, u64);

pub(super) struct Overlaps {
    /// Leaves of the tree: a power of two ≥ the number of passes.
    leaves: usize,
    /// Per tree node (root 1, children 2i and 2i+1), the intervals listed there:
    /// `listed[start[node]..start[node + 1]]`.
    start: Vec<u32>,
    listed: Vec<u32>,
    /// Interval indices by first use, and those first uses.
    by_first: Vec<u32>,
    firsts: Vec<usize>,
    placed: Vec<Option<Range>>,
}

/// The tree nodes that tile [first, last] (the standard bottom-up decomposition).
fn tiles(leaves: usize, first: usize, last: usize, mut visit: impl FnMut(usize)) {
    let (mut lo, mut hi) = (first + leaves, last + 1 + leaves);
    while lo < hi {
        if lo & 1 == 1 {
            visit(lo);
            lo += 1;
        }
        if hi & 1 == 1 {
            hi -= 1;
            visit(hi);
        }
        lo >>= 1;
        hi >>= 1;
    }
}

impl Overlaps {
    /// For the lifetimes `[first, last]` (inclusive pass indices) of every resource to place.
    pub(super) fn new(lifetimes: &[(usize, usize)]) -> Self {
        let passes = lifetimes.iter().map(|&(_, last)| last + 1).max().unwrap_or(1);
        let leaves = passes.next_power_of_two();
        let mut start = vec![0u32; 2 * leaves + 1];
        for &(first, last) in lifetimes {
            tiles(leaves, first, last, |node| start[node + 1] += 1);
        }
        for node in 1..start.len() {
            start[node] += start[node - 1];
        }
        let mut fill = start.clone();
        let mut listed = vec![0u32; start[2 * leaves] as usize];
        for (i, &(first, last)) in lifetimes.iter().enumerate() {
            tiles(leaves, first, last, |node| {
                listed[fill[node] as usize] = i as u32;
                fill[node] += 1;
            });
        }
        let mut by_first: Vec<u32> = (0..lifetimes.len() as u32).collect();
        by_first.sort_by_key(|&i| lifetimes[i as usize].0);
        let firsts = by_first.iter().map(|&i| lifetimes[i as usize].0).collect();
        Overlaps { leaves, start, listed, by_first, firsts, placed: vec![None; lifetimes.len()] }
    }

    /// Records that resource `i` now occupies `range`.
    pub(super) fn place(&mut self, i: usize, range: Range) {
        self.placed[i] = Some(range);
    }

    /// Appends the ranges of every placed resource whose lifetime meets [first, last].
    pub(super) fn overlapping(&self, first: usize, last: usize, out: &mut Vec<Range>) {
        let mut node = first + self.leaves;
        while node >= 1 {
            let listed = &self.listed[self.start[node] as usize..self.start[node + 1] as usize];
            out.extend(listed.iter().filter_map(|&i| self.placed[i as usize]));
            node >>= 1;
        }
        let from = self.firsts.partition_point(|&f| f <= first);
        let to = self.firsts.partition_point(|&f| f <= last);
        out.extend(self.by_first[from..to].iter().filter_map(|&i| self.placed[i as usize]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every interval within 11 passes, half of them placed, against a brute-force overlap test.
    #[test]
    fn overlapping_reports_exactly_the_placed_intervals_that_meet_the_query_once_each() {
        let passes = 11;
        let intervals: Vec<(usize, usize)> = (0..passes).flat_map(|a| (a..passes).map(move |b| (a, b))).collect();
        let mut index = Overlaps::new(&intervals);
        let range = |i: usize| (i as u64, i as u64 + 1);
        let placed = |i: usize| i % 2 == 0;
        for i in (0..intervals.len()).filter(|&i| placed(i)) {
            index.place(i, range(i));
        }
        let mut out = Vec::new();
        for &(a, b) in &intervals {
            out.clear();
            index.overlapping(a, b, &mut out);
            out.sort_unstable();
            let expected: Vec<Range> = (0..intervals.len())
                .filter(|&i| placed(i) && intervals[i].0 <= b && a <= intervals[i].1)
                .map(range)
                .collect();
            assert_eq!(out, expected, "query [{a}, {b}]");
        }
    }
}
