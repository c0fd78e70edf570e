//! The placed resources whose lifetimes meet a new one's, without scanning every placed
//! resource (which made placement O(n²) in the resources of a heap).
//!
//! An interval [first, last] meets [a, b] exactly when it contains pass `a`, or starts in
//! (a, b]; the two sets are disjoint, so each overlapping interval is reported once. A segment
//! tree over pass indices answers the first (every interval is stored at the O(log n) nodes
//! that tile it; the nodes on the way from leaf `a` to the root hold exactly the intervals
//! containing `a`), and a map keyed by first use answers the second. A query costs
//! O(log n + k) for k overlaps.
#![deny(unsafe_code)]

use std::collections::BTreeMap;

/// A placed byte range [offset, end).
pub(super) type Range = (u64, u64);

pub(super) struct Overlaps {
    /// Leaves of the tree: a power of two ≥ the number of passes.
    leaves: usize,
    /// Per tree node (root 1, children 2i and 2i+1): ranges of the intervals that cover the
    /// node's whole span and are stored here.
    cover: Vec<Vec<Range>>,
    by_first: BTreeMap<usize, Vec<Range>>,
}

impl Overlaps {
    /// For lifetimes within passes `0..passes`.
    pub(super) fn new(passes: usize) -> Self {
        let leaves = passes.max(1).next_power_of_two();
        Overlaps { leaves, cover: vec![Vec::new(); 2 * leaves], by_first: BTreeMap::new() }
    }

    /// Records a resource alive from pass `first` to `last` (inclusive) at `range`.
    pub(super) fn insert(&mut self, first: usize, last: usize, range: Range) {
        let (mut lo, mut hi) = (first + self.leaves, last + 1 + self.leaves);
        while lo < hi {
            if lo & 1 == 1 {
                self.cover[lo].push(range);
                lo += 1;
            }
            if hi & 1 == 1 {
                hi -= 1;
                self.cover[hi].push(range);
            }
            lo >>= 1;
            hi >>= 1;
        }
        self.by_first.entry(first).or_default().push(range);
    }

    /// Appends the ranges of every recorded resource whose lifetime meets [first, last].
    pub(super) fn overlapping(&self, first: usize, last: usize, out: &mut Vec<Range>) {
        let mut node = first + self.leaves;
        while node >= 1 {
            out.extend_from_slice(&self.cover[node]);
            node >>= 1;
        }
        if last > first {
            for ranges in self.by_first.range(first + 1..=last).map(|(_, r)| r) {
                out.extend_from_slice(ranges);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair of small intervals against a brute-force overlap test.
    #[test]
    fn overlapping_reports_exactly_the_intervals_that_meet_the_query_once_each() {
        let passes = 11;
        let intervals: Vec<(usize, usize)> =
            (0..passes).flat_map(|a| (a..passes).map(move |b| (a, b))).collect();
        let mut index = Overlaps::new(passes);
        for (i, &(a, b)) in intervals.iter().enumerate() {
            index.insert(a, b, (i as u64, i as u64 + 1));
        }
        let mut out = Vec::new();
        for &(a, b) in &intervals {
            out.clear();
            index.overlapping(a, b, &mut out);
            out.sort_unstable();
            let expected: Vec<Range> = intervals
                .iter()
                .enumerate()
                .filter(|(_, &(x, y))| x <= b && a <= y)
                .map(|(i, _)| (i as u64, i as u64 + 1))
                .collect();
            assert_eq!(out, expected, "query [{a}, {b}]");
        }
    }
}
