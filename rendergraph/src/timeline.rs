//! An SVG timeline of a plan's memory, byte-for-byte deterministic (integer coordinates,
//! vectors in index order, no hash map).
//!
//! Live passes run along x in execution order, one column each. Every transient resource is a
//! bar from its first to its last use, in the row of its alias slot; the bars of a row share
//! memory, so aliasing shows as bars following each other along a row (they never overlap: a
//! slot's resources overlap in bytes, so their lifetimes must not). Barrier batches are ticks
//! at the pass boundary they run on, with their barrier count; each heap's bytes are written
//! beside its rows, and the design's three memory numbers under the chart.
//!
//! A slot is a set of a heap's resources whose byte ranges share at least one byte: ranges
//! are intervals, so greedily taking, by smallest end, every unassigned range that contains
//! the byte before that end covers the heap with the fewest such sets.
#![deny(unsafe_code)]

use crate::plan::{HeapKind, Plan};
use std::fmt::Write;

const LEFT: i64 = 130;
const COLUMN: i64 = 30;
const ROW: i64 = 18;
const HEAP_GAP: i64 = 12;
const TICK_LANE: i64 = 24;
const RIGHT: i64 = 250;
/// Width of one character at the bars' font size, for truncating names that do not fit.
const CHAR: i64 = 6;

/// One row of the chart: the transients of one heap that share memory.
struct Slot {
    heap: usize,
    /// Resource indices, by first use.
    members: Vec<usize>,
    /// Lowest offset in the slot.
    offset: u64,
}

/// A heap's alias slots, in order of their shared byte.
fn heap_slots(plan: &Plan, heap: usize) -> Vec<Slot> {
    let mut ranges: Vec<(u64, u64, usize)> = plan
        .memory
        .placements
        .iter()
        .enumerate()
        .filter_map(|(r, p)| p.filter(|p| p.heap == heap).map(|p| (p.offset + p.size.max(1), p.offset, r)))
        .collect();
    ranges.sort_unstable();
    let mut taken = vec![false; ranges.len()];
    let mut slots = Vec::new();
    for i in 0..ranges.len() {
        if taken[i] {
            continue;
        }
        let byte = ranges[i].0 - 1;
        let mut members = Vec::new();
        for (j, &(end, offset, r)) in ranges.iter().enumerate().skip(i) {
            if !taken[j] && offset <= byte && byte < end {
                taken[j] = true;
                members.push(r);
            }
        }
        members.sort_by_key(|&r| (plan.resources[r].first_use, r));
        let offset = members.iter().filter_map(|&r| plan.memory.placements[r]).map(|p| p.offset).min().unwrap_or(0);
        slots.push(Slot { heap, members, offset });
    }
    slots
}

/// XML text with the five special characters escaped.
fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

/// Bytes in MiB, or KiB below one MiB (a histogram buffer would read 0.0 MiB).
fn mib(bytes: u64) -> String {
    if bytes > 0 && bytes < 1 << 20 {
        return format!("{:.1} KiB", bytes as f64 / 1024.0);
    }
    format!("{:.1} MiB", bytes as f64 / (1024.0 * 1024.0))
}

fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// At most `width` pixels of `name`, cut with an ellipsis.
fn fit(name: &str, width: i64) -> String {
    let chars = (width / CHAR).max(0) as usize;
    if name.chars().count() <= chars {
        return name.to_owned();
    }
    let kept: String = name.chars().take(chars.saturating_sub(1)).collect();
    if kept.is_empty() {
        String::new()
    } else {
        format!("{kept}…")
    }
}

/// Chart geometry shared by the parts.
struct Frame {
    passes: i64,
    header: i64,
    chart_top: i64,
    chart_bottom: i64,
}

impl Frame {
    fn x(&self, pass: usize) -> i64 {
        LEFT + pass as i64 * COLUMN
    }

    fn right(&self) -> i64 {
        LEFT + self.passes * COLUMN
    }
}

fn write_passes(out: &mut String, plan: &Plan, f: &Frame) {
    out.push_str("<g class=\"passes\">\n");
    for (k, pass) in plan.passes.iter().enumerate() {
        let x = f.x(k);
        if k % 2 == 1 {
            let _ = writeln!(out, "<rect x=\"{x}\" y=\"{}\" width=\"{COLUMN}\" height=\"{}\" fill=\"#f3f3f3\"/>", f.chart_top, f.chart_bottom - f.chart_top);
        }
        let (cx, y) = (x + COLUMN / 2, f.header - 6);
        let label = escape(&format!("#{k} {}", pass.name));
        let _ = writeln!(out, "<text class=\"pass\" x=\"{cx}\" y=\"{y}\" transform=\"rotate(-60 {cx} {y})\">{label}</text>");
    }
    out.push_str("</g>\n");
}

fn write_ticks(out: &mut String, plan: &Plan, f: &Frame) {
    out.push_str("<g class=\"barriers\">\n");
    let lane = f.header;
    let _ = writeln!(out, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">barriers</text>", LEFT - 6, lane + 15);
    let batches = plan.passes.iter().map(|p| &p.barriers).chain([&plan.final_barriers]);
    for (k, batch) in batches.enumerate().filter(|(_, b)| !b.is_empty()) {
        let x = f.x(k);
        let _ = writeln!(
            out,
            "<line class=\"tick\" x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#c0392b\" stroke-width=\"1.5\" stroke-opacity=\"0.6\"/>",
            lane + 4,
            f.chart_bottom
        );
        let _ = writeln!(out, "<text x=\"{}\" y=\"{}\" fill=\"#c0392b\">{}</text>", x + 3, lane + 15, batch.len());
    }
    out.push_str("</g>\n");
}

/// The bars of one slot at row `y`.
fn write_slot(out: &mut String, plan: &Plan, f: &Frame, index: usize, slot: &Slot, y: i64) {
    let _ = writeln!(out, "<g class=\"slot\" data-heap=\"{}\" data-slot=\"{index}\">", slot.heap);
    let _ = writeln!(out, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">@ {}</text>", LEFT - 6, y + 13, mib(slot.offset));
    let fill = match plan.memory.heaps[slot.heap].kind {
        HeapKind::Images => ["#5b8dd6", "#8fb3e8"],
        HeapKind::Buffers => ["#e39b43", "#f0c287"],
    };
    for (i, &r) in slot.members.iter().enumerate() {
        let res = &plan.resources[r];
        let (Some(first), Some(last), Some(p)) = (res.first_use, res.last_use, plan.memory.placements[r]) else { continue };
        let x = f.x(first) + 2;
        let width = (last - first + 1) as i64 * COLUMN - 4;
        let title = format!(
            "{}: #{first} {} to #{last} {}, {} bytes at offset {} of heap {}",
            res.name, plan.passes[first].name, plan.passes[last].name, p.size, p.offset, slot.heap
        );
        let _ = writeln!(
            out,
            "<rect class=\"bar\" data-resource=\"{r}\" x=\"{x}\" y=\"{}\" width=\"{width}\" height=\"{}\" rx=\"3\" fill=\"{}\"><title>{}</title></rect>",
            y + 1,
            ROW - 2,
            fill[i % 2],
            escape(&title)
        );
        let _ = writeln!(out, "<text x=\"{}\" y=\"{}\" font-size=\"9\">{}</text>", x + 3, y + 12, escape(&fit(&res.name, width - 4)));
    }
    out.push_str("</g>\n");
}

/// Heaps with their slots; returns the y below the last row.
fn write_heaps(out: &mut String, plan: &Plan, f: &Frame, heaps: &[Vec<Slot>]) -> i64 {
    let mut y = f.chart_top;
    for (h, slots) in heaps.iter().enumerate() {
        let heap = &plan.memory.heaps[h];
        let _ = writeln!(out, "<g class=\"heap\" data-heap=\"{h}\">");
        let side = f.right() + 12;
        let kind = match heap.kind {
            HeapKind::Images => "images",
            HeapKind::Buffers => "buffers",
        };
        let resources: usize = slots.iter().map(|s| s.members.len()).sum();
        let _ = writeln!(out, "<text class=\"heap-bytes\" x=\"{side}\" y=\"{}\" font-weight=\"bold\">heap {h} ({kind}): {}</text>", y + 13, mib(heap.size));
        let detail = format!("{} bytes, {} in {}", heap.size, count(resources, "resource", "resources"), count(slots.len(), "slot", "slots"));
        let _ = writeln!(out, "<text x=\"{side}\" y=\"{}\">{detail}</text>", y + 27);
        for (i, slot) in slots.iter().enumerate() {
            write_slot(out, plan, f, i, slot, y);
            y += ROW;
        }
        out.push_str("</g>\n");
        y += HEAP_GAP;
    }
    y
}

/// The lines under the chart: the three memory numbers, and the passes that do not run.
fn summary(plan: &Plan) -> Vec<(String, &'static str)> {
    let t = plan.memory.transient_bytes;
    let mut lines = vec![(
        format!(
            "transient memory: {} without aliasing, {} with aliasing, lower bound {} (most alive at one pass)",
            mib(t.unaliased),
            mib(t.aliased),
            mib(t.peak_live)
        ),
        "black",
    )];
    if !plan.culled_names.is_empty() {
        lines.push((format!("culled (not run): {}", plan.culled_names.join(", ")), "#777777"));
    }
    lines
}

fn write_summary(out: &mut String, lines: &[(String, &str)], y: i64) {
    for (i, (text, fill)) in lines.iter().enumerate() {
        let y = y + 14 + 16 * i as i64;
        let _ = writeln!(out, "<text class=\"summary\" x=\"{LEFT}\" y=\"{y}\" fill=\"{fill}\">{}</text>", escape(text));
    }
}

/// The SVG timeline of `plan`.
pub fn to_svg(plan: &Plan) -> String {
    let heaps: Vec<Vec<Slot>> = (0..plan.memory.heaps.len()).map(|h| heap_slots(plan, h)).collect();
    let rows: i64 = heaps.iter().map(|s| s.len() as i64).sum();
    let longest = plan.passes.iter().enumerate().map(|(k, p)| format!("#{k} {}", p.name).chars().count()).max().unwrap_or(0);
    // Rotated by 60°, a label rises by sin 60° of its length.
    let header = 20 + longest as i64 * CHAR * 87 / 100;
    let chart_top = header + TICK_LANE;
    let chart_bottom = chart_top + rows * ROW + heaps.len() as i64 * HEAP_GAP;
    let f = Frame { passes: plan.passes.len() as i64, header, chart_top, chart_bottom };
    let lines = summary(plan);
    let widest = lines.iter().map(|(t, _)| t.chars().count() as i64).max().unwrap_or(0);
    let width = (f.right() + RIGHT).max(LEFT + widest * CHAR + 10);
    let height = chart_bottom + 16 * lines.len() as i64 + 16;

    let mut out = String::new();
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"10\">"
    );
    let _ = writeln!(out, "<rect width=\"{width}\" height=\"{height}\" fill=\"white\"/>");
    write_passes(&mut out, plan, &f);
    write_ticks(&mut out, plan, &f);
    let y = write_heaps(&mut out, plan, &f, &heaps);
    write_summary(&mut out, &lines, y);
    out.push_str("</svg>\n");
    out
}

impl Plan {
    /// The SVG timeline of this plan (see [`crate::timeline`]).
    pub fn timeline_svg(&self) -> String {
        to_svg(self)
    }
}
