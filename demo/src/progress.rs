//! The progress bar of the long commands (batch `tonemap`, `bench`), on stderr; hidden for
//! fewer than two steps, and when stderr is not a terminal (indicatif draws only to one).
use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `n` steps of `unit` (“images”, “knob groups”), with the current step's message.
pub fn bar(n: usize, unit: &str) -> ProgressBar {
    let bar = if n > 1 { ProgressBar::new(n as u64) } else { ProgressBar::hidden() };
    if let Ok(style) = ProgressStyle::with_template(&format!("{{bar:30}} {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}}) {{msg}}")) {
        bar.set_style(style);
    }
    bar
}
