//! The bench's plot: one panel per knob, error against the f64 twin (y, log) over median GPU
//! milliseconds (x, log), each point labelled with the knob's value. plotters draws it; its
//! text uses Debian's DejaVu Sans (fonts-dejavu-core, installed by ci/setup.sh).
use anyhow::{anyhow, Context as _, Result};
use plotters::coord::combinators::IntoLogRange;
use plotters::prelude::*;
use std::path::Path;

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
/// Errors of exactly 0 are drawn here (a log axis has no 0); the markdown has the real value.
const ZERO_FLOOR: f64 = 1e-9;

/// One measured point.
pub struct Point<'a> {
    pub knob: &'a str,
    pub value: &'a str,
    pub error: f64,
    pub metric: &'a str,
    pub ms: f64,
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

/// Writes the plot of `points` (grouped by knob, in order of first appearance) to `path`.
pub fn plot(path: &Path, title: &str, points: &[Point]) -> Result<()> {
    register_font()?;
    let mut knobs: Vec<&str> = Vec::new();
    for p in points {
        if !knobs.contains(&p.knob) {
            knobs.push(p.knob);
        }
    }
    let panels = knobs.len().max(1);
    let root = BitMapBackend::new(path, (420 * panels as u32, 420)).into_drawing_area();
    let draw = |e: &dyn std::fmt::Display| anyhow!("{}: cannot draw the plot: {e}", path.display());
    root.fill(&WHITE).map_err(|e| draw(&e))?;
    let root = root.titled(title, ("sans-serif", 16)).map_err(|e| draw(&e))?;
    for (area, knob) in root.split_evenly((1, panels)).iter().zip(&knobs) {
        let mine: Vec<&Point> = points.iter().filter(|p| p.knob == *knob).collect();
        panel(area, knob, &mine).map_err(|e| draw(&e))?;
    }
    root.present().map_err(|e| draw(&e)).with_context(|| format!("{}", path.display()))
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    // A decade of margin each side keeps single points and labels inside the panel.
    (lo / 3.0)..(hi * 3.0)
}

fn panel(area: &DrawingArea<BitMapBackend, plotters::coord::Shift>, knob: &str, points: &[&Point]) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let y = |p: &Point| p.error.max(ZERO_FLOOR);
    let x = |p: &Point| p.ms.max(1e-4);
    let metric = points.first().map_or("", |p| p.metric);
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{knob}: {metric}"), ("sans-serif", 13))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(range(points.iter().map(|p| x(p))).log_scale(), range(points.iter().map(|p| y(p))).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("GPU ms (median)")
        .y_desc("error")
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 11))
        .draw()?;
    chart.draw_series(LineSeries::new(points.iter().map(|p| (x(p), y(p))), &BLUE))?;
    // A dot, and the knob's value just above and to the right of it.
    chart.draw_series(points.iter().map(|p| {
        EmptyElement::at((x(p), y(p))) + Circle::new((0, 0), 4, BLUE.filled()) + Text::new(p.value.to_string(), (6, -14), ("sans-serif", 11).into_font())
    }))?;
    Ok(())
}
