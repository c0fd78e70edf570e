//! Frame timing for `run`: the wall time between presented frames, the median of the last
//! [`WINDOW`] frames for the window title, every frame's time for `run --stats`, and the GPU
//! passes' timestamp times.
#![deny(unsafe_code)]
use std::collections::BTreeMap;
use std::time::Instant;

/// Frames the title's median is taken over.
pub const WINDOW: usize = 60;

#[derive(Clone, Debug, Default)]
pub struct FrameClock {
    last: Option<Instant>,
    recent: Vec<f64>,
    next: usize,
    /// Every frame interval of the run, ms.
    pub all_ms: Vec<f64>,
    /// Per pass, every frame's GPU time read back from its timestamps, ms.
    pub pass_ms: BTreeMap<String, Vec<f64>>,
}

impl FrameClock {
    /// A frame was presented now: records the interval since the previous one.
    pub fn tick(&mut self, now: Instant) {
        if let Some(prev) = self.last.replace(now) {
            self.record((now - prev).as_secs_f64() * 1e3);
        }
    }

    /// Records one frame interval of `ms`.
    pub fn record(&mut self, ms: f64) {
        self.all_ms.push(ms);
        if self.recent.len() < WINDOW {
            self.recent.push(ms);
        } else {
            self.recent[self.next] = ms;
        }
        self.next = (self.next + 1) % WINDOW;
    }

    /// The median of the last [`WINDOW`] intervals (ms), once there is one.
    pub fn recent_median_ms(&self) -> Option<f64> {
        (!self.recent.is_empty()).then(|| crate::stats::median(&self.recent))
    }

    /// "Whiteout — scene — 16.7 ms (60 fps)": the window title.
    pub fn title(&self, scene: &str) -> String {
        match self.recent_median_ms() {
            Some(ms) if ms > 0.0 => format!("Whiteout — {scene} — {ms:.1} ms ({:.0} fps)", 1e3 / ms),
            _ => format!("Whiteout — {scene}"),
        }
    }

    /// The passes' GPU times of one completed frame (names in execution order).
    pub fn record_passes(&mut self, names: &[String], ms: &[f64]) {
        for (n, t) in names.iter().zip(ms) {
            match self.pass_ms.get_mut(n) {
                Some(v) => v.push(*t),
                None => {
                    self.pass_ms.insert(n.clone(), vec![*t]);
                }
            }
        }
    }
}

pub use crate::stats::quantile;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_title_shows_the_median_of_the_last_sixty_frames() {
        let mut c = FrameClock::default();
        assert_eq!(c.title("s"), "Whiteout — s");
        // 60 slow frames, then 60 fast ones: only the fast ones are in the window.
        (0..WINDOW).for_each(|_| c.record(100.0));
        (0..WINDOW).for_each(|_| c.record(20.0));
        assert_eq!(c.recent_median_ms(), Some(20.0));
        assert_eq!(c.title("s"), "Whiteout — s — 20.0 ms (50 fps)");
        assert_eq!(c.all_ms.len(), 2 * WINDOW);
        c.record(40.0);
        c.record(40.0);
        // 58 of 20 and 2 of 40: the median stays 20.
        assert_eq!(c.recent_median_ms(), Some(20.0));
    }
}
