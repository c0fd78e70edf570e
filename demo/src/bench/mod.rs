//! `whiteout bench`: what each knob costs in time beside what it buys in accuracy against its
//! reference (an f64 twin where one exists). Each row: technique, knob, value, error (with its
//! metric and reference), GPU ms (median and p90 of `--runs`, from timestamp queries), the
//! median wall time of the runs, and the device. Writes DIR/bench.csv, DIR/bench.md (defaults
//! starred) and DIR/bench.png (`plot`: a panel per technique).
//!
//! The timestamp check (`timestamp_check`) runs first: where this device's timestamps do not
//! measure passes (llvmpipe), bench.md says so, the pass-time targets read "not measurable
//! here", and the plot's x axis is wall time.
//!
//! This file is the driver. `common` is the one leaf every other bench file imports (and all
//! they import of the crate); each group file declares its `Group`s, and [`GROUPS`] lists them
//! once. A new group is a new file here holding a `pub(super) const GROUP: Group`, its `mod`
//! line below and its line in [`GROUPS`].
mod common;
mod frame;
mod ice;
mod materials;
mod morph;
mod particles;
mod plot;
mod sh;
mod terrain;
mod tone;
mod ward;

use crate::cli::BenchArgs;
use anyhow::{Context as _, Result};
use common::{stamps_line, Group, Knob, Output, Row, Setup, Timing};
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::seam::bench::{BenchGroup, BenchSetup};
use std::fmt::Write as _;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::timestamp_check::TimestampCheck;

/// The knob groups, in the order they run (and their rows appear).
const GROUPS: &[Group] = &[
    tone::BINS,
    tone::HISTOGRAM,
    tone::CURVE,
    tone::TONE_INPUT,
    ward::GROUP,
    ice::GROUP,
    morph::MORPH,
    materials::GROUP,
    morph::CLOTH,
    terrain::GROUP,
    tone::SCENE_COLOUR,
    sh::SH_PROJECT,
    sh::PRT,
    particles::GROUP,
];

/// A group to run: one of [`GROUPS`], or one a technique registered with itself
/// (`seam::bench::BenchGroup`, after these: `techniques::bench_groups`).
#[derive(Clone, Copy)]
enum Entry {
    Demo(&'static Group),
    Technique(&'static str, &'static BenchGroup),
}

impl Entry {
    fn name(&self) -> &'static str {
        match self {
            Entry::Demo(g) => g.name,
            Entry::Technique(_, g) => g.name,
        }
    }

    /// The words `--filter` matches: a technique's group answers to its name and its knobs'.
    fn words(&self) -> Vec<&'static str> {
        match self {
            Entry::Demo(g) => g.words.to_vec(),
            Entry::Technique(_, g) => std::iter::once(g.name).chain(g.knobs.iter().map(|k| k.name)).collect(),
        }
    }

    fn knobs(&self) -> Vec<Knob> {
        match self {
            Entry::Demo(g) => g.knobs.iter().map(|k| Knob { ..*k }).collect(),
            Entry::Technique(t, g) => g.knobs.iter().map(|k| Knob { name: k.name, technique: t, reference: k.reference }).collect(),
        }
    }

    fn run(&self, setup: &Setup) -> Result<Output> {
        match self {
            Entry::Demo(g) => (g.run)(setup),
            Entry::Technique(_, g) => {
                let render = |scene, (w, h), frames| {
                    let req = CaptureRequest { frames, ..CaptureRequest::new(scene, w, h) };
                    render_frames(setup.ctx, &req).map(|(f, stats)| (f.hdr, stats))
                };
                let s = BenchSetup { ctx: setup.ctx, width: setup.width, height: setup.height, runs: setup.runs, render: &render };
                let rows = (g.run)(&s)?.into_iter().map(|r| Row { knob: r.knob, value: r.value, error: r.error, metric: r.metric, time: Timing::of(&r.gpu_ms, &r.wall_ms), default: r.default });
                Ok(Output { rows: rows.collect(), notes: Vec::new() })
            }
        }
    }
}

/// Every group, in the order they run (and their rows appear).
fn entries() -> Vec<Entry> {
    let techniques = whiteout_engine::techniques::bench_groups().into_iter().map(|(t, g)| Entry::Technique(t, g));
    GROUPS.iter().map(Entry::Demo).chain(techniques).collect()
}

/// The groups `filter` selects (all without one); none: an error naming the words.
fn selected(filter: Option<&str>) -> Result<Vec<Entry>> {
    let all = entries();
    let picked: Vec<Entry> = all.iter().copied().filter(|g| filter.is_none_or(|f| g.words().iter().any(|w| w.contains(f)))).collect();
    if picked.is_empty() {
        let words: Vec<&str> = all.iter().flat_map(|g| g.words()).collect();
        anyhow::bail!("bench: --filter {:?} matches no knob (expected part of one of: {})", filter.unwrap_or(""), words.join(", "));
    }
    Ok(picked)
}

pub fn bench_cmd(a: BenchArgs) -> Result<()> {
    let groups = selected(a.filter.as_deref())?;
    crate::commands::out_dir_flag(&a.out, "--out")?;
    let ctx = Context::new(&ContextDesc::from_env(a.device.clone()))?;
    if a.frame {
        let result = frame::frame_cmd(&ctx, &a.out, (a.width, a.height), a.runs);
        // Timings taken while validation complained are not results.
        crate::commands::finish_validated(ctx)?;
        return result;
    }
    // Whether this device's timestamps measure passes decides what the plot's x axis is.
    let stamps = whiteout_engine::timestamp_check::check(&ctx, 3)?;
    let setup = Setup { ctx: &ctx, width: a.width, height: a.height, runs: a.runs, stamps_trusted: stamps_line(&stamps).1 };
    let result = run_groups(&groups, &setup);
    // Timings taken while validation complained are not results: fail, write nothing.
    crate::commands::finish_validated(ctx)?;
    let out = result?;
    write_outputs(&a, &stamps, &out.rows, &out.notes)
}

/// Runs `groups` in order under a progress bar, stopping at the first that fails.
fn run_groups(groups: &[Entry], setup: &Setup) -> Result<Output> {
    let mut all = Output::default();
    let bar = crate::progress::bar(groups.len(), "knob groups");
    let mut result = Ok(());
    for g in groups {
        bar.set_message(g.name());
        match g.run(setup) {
            Ok(out) => {
                all.rows.extend(out.rows);
                all.notes.extend(out.notes);
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    result.map(|()| all)
}

/// The knob's technique and reference, from the group that lists it; none: an error.
fn classify(knob: &str) -> Result<Knob> {
    match entries().iter().flat_map(|g| g.knobs()).find(|k| k.name == knob) {
        Some(k) => Ok(k),
        None => anyhow::bail!("bench: knob {knob:?} has no technique and reference (no group's `knobs` lists it)"),
    }
}

/// The CSV's columns, in order (README's `whiteout bench` section).
const COLUMNS: [&str; 10] = ["technique", "knob", "value", "error", "error_metric", "reference", "gpu_ms_median", "gpu_ms_p90", "wall_ms_median", "device"];

fn write_outputs(a: &BenchArgs, stamps: &TimestampCheck, rows: &[Row], notes: &[String]) -> Result<()> {
    let (w, h) = (a.width, a.height);
    let device = stamps.device.as_str();
    let (stamps_line, trusted) = stamps_line(stamps);
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}: cannot create", a.out.display()))?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(COLUMNS)?;
    let mut md = format!(
        "# whiteout bench ({w}x{h}, {} runs a row, {device})\n\n{}\n\n{stamps_line}\n\nGPU ms: the row's passes, median and 90th percentile over the runs (timestamp queries); wall ms: the whole graph run that holds them (median). `*`: the engine's default.\n\n| technique | knob | value | error | metric | reference | GPU ms | GPU ms p90 | wall ms | device |\n|---|---|---|---|---|---|---|---|---|---|\n",
        a.runs,
        whiteout_engine::stats::pass_time_note(device)
    );
    for r in rows {
        let Knob { technique, reference, .. } = classify(r.knob)?;
        let t = &r.time;
        let f = |v: f64| format!("{v:.4}");
        csv.write_record([technique, r.knob, &r.value, &format!("{:.6e}", r.error), &r.metric, reference, &f(t.gpu_median), &f(t.gpu_p90), &f(t.wall_median), device])?;
        let star = if r.default { " *" } else { "" };
        writeln!(md, "| {technique} | {} | {}{star} | {:.3e} | {} | {reference} | {:.3} | {:.3} | {:.2} | {} |", r.knob, r.value, r.error, r.metric.replace('|', "\\|"), t.gpu_median, t.gpu_p90, t.wall_median, device).unwrap();
    }
    if !notes.is_empty() {
        md.push('\n');
        for n in notes {
            writeln!(md, "- {n}").unwrap();
        }
    }
    let csv = String::from_utf8(csv.into_inner()?)?;
    for (name, text) in [("bench.csv", &csv), ("bench.md", &md)] {
        let path = a.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let points = rows
        .iter()
        .map(|r| {
            let ms = if trusted { r.time.gpu_median } else { r.time.wall_median };
            Ok(plot::Point { technique: classify(r.knob)?.technique, knob: r.knob, value: &r.value, error: r.error, ms, default: r.default })
        })
        .collect::<Result<Vec<_>>>()?;
    let x_axis = if trusted { "GPU ms (median, timestamps)" } else { "wall ms (median; this device's timestamps do not measure passes)" };
    plot::plot(&a.out.join("bench.png"), &format!("whiteout bench, {w}x{h}, {device}"), x_axis, &points)?;
    eprint!("{md}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::entries;

    /// `--filter`, the progress bar and `classify` find a group or a knob by name: two of
    /// one name would make the second unreachable.
    #[test]
    fn groups_and_knobs_have_distinct_names() {
        let mut groups: Vec<&str> = entries().iter().map(|g| g.name()).collect();
        let mut knobs: Vec<&str> = entries().iter().flat_map(|g| g.knobs()).map(|k| k.name).collect();
        let (ng, nk) = (groups.len(), knobs.len());
        groups.sort();
        groups.dedup();
        knobs.sort();
        knobs.dedup();
        assert_eq!((groups.len(), knobs.len()), (ng, nk), "a group or knob name repeats in bench::GROUPS");
    }
}
