//! The bench's plot: one panel per technique, error (y, log) over median milliseconds (x, log:
//! GPU time where the device's timestamps measure passes, else each run's wall time); in each panel one line per knob, joining its values in the order measured, each point
//! labelled with its value, the engine's default ringed and labelled "(default)". plotters draws
//! it; its text uses Debian's DejaVu Sans (fonts-dejavu-core, installed by ci/setup.sh).
use anyhow::{anyhow, Context as _, Result};
use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;
use std::path::Path;

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
/// Errors of exactly 0 are drawn here (a log axis has no 0); the markdown has the real value.
const ZERO_FLOOR: f64 = 1e-9;

/// One measured point.
pub struct Point<'a> {
    pub technique: &'a str,
    pub knob: &'a str,
    pub value: &'a str,
    pub error: f64,
    pub ms: f64,
    pub default: bool,
}

/// Panels a row of the image holds, and each panel's size in pixels.
pub const COLUMNS: usize = 4;
pub const PANEL: (u32, u32) = (520, 420);

/// The image's size for `panels` panels.
pub fn size(panels: usize) -> (u32, u32) {
    let panels = panels.max(1);
    let (cols, rows) = (panels.min(COLUMNS), panels.div_ceil(COLUMNS));
    (PANEL.0 * cols as u32, PANEL.1 * rows as u32)
}

/// `items` without repeats, in order of first appearance.
fn distinct<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for i in items {
        if !out.contains(&i) {
            out.push(i);
        }
    }
    out
}

fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = std::fs::read(FONT).map_err(|e| format!("{FONT}: {e} (install fonts-dejavu-core)"))?;
        plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice())).map_err(|_| format!("{FONT}: not a usable font"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Writes the plot of `points` (a panel per technique, in order of first appearance) to `path`.
pub fn plot(path: &Path, title: &str, x_axis: &str, points: &[Point]) -> Result<()> {
    register_font()?;
    let techniques = distinct(points.iter().map(|p| p.technique));
    let (cols, rows) = (techniques.len().clamp(1, COLUMNS), techniques.len().max(1).div_ceil(COLUMNS));
    let root = BitMapBackend::new(path, size(techniques.len())).into_drawing_area();
    let draw = |e: &dyn std::fmt::Display| anyhow!("{}: cannot draw the plot: {e}", path.display());
    root.fill(&WHITE).map_err(|e| draw(&e))?;
    let root = root.titled(title, ("sans-serif", 16)).map_err(|e| draw(&e))?;
    for (area, technique) in root.split_evenly((rows, cols)).iter().zip(&techniques) {
        let mine: Vec<&Point> = points.iter().filter(|p| p.technique == *technique).collect();
        panel(area, technique, x_axis, &mine).map_err(|e| draw(&e))?;
    }
    root.present().map_err(|e| draw(&e)).with_context(|| format!("{}", path.display()))
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    // A decade of margin each side keeps single points and labels inside the panel.
    (lo / 3.0)..(hi * 3.0)
}

fn panel(area: &DrawingArea<BitMapBackend, plotters::coord::Shift>, technique: &str, x_axis: &str, points: &[&Point]) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let y = |p: &Point| p.error.max(ZERO_FLOOR);
    let x = |p: &Point| p.ms.max(1e-4);
    let mut chart = ChartBuilder::on(area)
        .caption(technique, ("sans-serif", 14))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(range(points.iter().map(|p| x(p))).log_scale(), range(points.iter().map(|p| y(p))).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_axis)
        .y_desc("error (each knob's metric: bench.md)")
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 11))
        .draw()?;
    for (k, knob) in distinct(points.iter().map(|p| p.knob)).into_iter().enumerate() {
        let colour = Palette99::pick(k).to_rgba();
        let mine: Vec<&&Point> = points.iter().filter(|p| p.knob == knob).collect();
        chart
            .draw_series(LineSeries::new(mine.iter().map(|p| (x(p), y(p))), colour.stroke_width(2)))?
            .label(knob)
            .legend(move |(lx, ly)| PathElement::new(vec![(lx, ly), (lx + 16, ly)], colour.stroke_width(2)));
        // A dot, and the value just above and to the right of it; the default also ringed.
        chart.draw_series(mine.iter().map(|p| {
            let label = if p.default { format!("{} (default)", p.value) } else { p.value.to_string() };
            EmptyElement::at((x(p), y(p))) + Circle::new((0, 0), 4, colour.filled()) + Text::new(label, (6, -14), ("sans-serif", 11).into_font())
        }))?;
        chart.draw_series(mine.iter().filter(|p| p.default).map(|p| Circle::new((x(p), y(p)), 8, BLACK.stroke_width(2))))?;
    }
    chart.configure_series_labels().position(SeriesLabelPosition::LowerLeft).background_style(WHITE.mix(0.8)).border_style(BLACK).label_font(("sans-serif", 11)).draw()?;
    Ok(())
}
