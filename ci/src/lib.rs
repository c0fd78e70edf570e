//! Frame-capture comparer: a capture against `ci/golden/<scene>.png` with NVIDIA FLIP.
//!
//! Thresholds. Lavapipe's output is byte-identical across runs and thread counts
//! (shared/notes/toolchain.md), so a correct capture scores a FLIP mean of exactly 0. The
//! smallest real regression we want caught, the whole frame shifted by one pixel, scores a mean
//! of about 0.026 (measured; `one_pixel_shift_fails` below re-measures it on a synthetic frame).
//! A mean limit of 0.01 sits well below that, and a 99th-percentile limit of 0.1 catches a
//! local change covering more than 1 % of the pixels even when the mean stays low. These are
//! tighter than wgpu's (mean 0.02–0.065, p99 ≤ 0.37) because our reference device is
//! deterministic.
#![deny(unsafe_code)]
use std::path::{Path, PathBuf};

pub const MEAN_LIMIT: f32 = 0.01;
pub const P99_LIMIT: f32 = 0.1;

#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    pub mean: f32,
    pub p99: f32,
    pub width: u32,
    pub height: u32,
}

impl Report {
    pub fn passes(&self) -> bool {
        self.mean <= MEAN_LIMIT && self.p99 <= P99_LIMIT
    }
}

/// An 8-bit RGB image.
#[derive(Clone, Debug)]
pub struct Rgb {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

pub fn load_png(path: &Path) -> Result<Rgb, String> {
    let img = image::open(path).map_err(|e| format!("{}: cannot read PNG: {e}", path.display()))?.to_rgb8();
    Ok(Rgb { width: img.width(), height: img.height(), data: img.into_raw() })
}

fn save_png(path: &Path, img: &Rgb) -> Result<(), String> {
    image::save_buffer(path, &img.data, img.width, img.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| format!("{}: cannot write PNG: {e}", path.display()))
}

/// FLIP mean and 99th percentile (unweighted) of `test` against `reference`, plus the
/// colour-mapped error image.
pub fn flip(reference: &Rgb, test: &Rgb) -> Result<(Report, Rgb), String> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(format!(
            "size mismatch: golden is {}x{}, capture is {}x{}",
            reference.width, reference.height, test.width, test.height
        ));
    }
    let r = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &reference.data);
    let t = nv_flip::FlipImageRgb8::with_data(test.width, test.height, &test.data);
    let error = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mut pool = nv_flip::FlipPool::from_image(&error);
    let report = Report { mean: pool.mean(), p99: pool.get_percentile(0.99, false), width: test.width, height: test.height };
    let diff = error.apply_color_lut(&nv_flip::magma_lut());
    Ok((report, Rgb { width: test.width, height: test.height, data: diff.to_vec() }))
}

/// The outcome of checking one scene.
#[derive(Debug)]
pub enum Outcome {
    Pass(Report),
    Fail { report: Report, actual: PathBuf, difference: PathBuf },
    MissingGolden { actual: PathBuf },
}

/// Checks `actual` against `golden_dir/<scene>.png`. On failure writes `<scene>-actual.png`
/// and `<scene>-difference.png` into `report_dir`; a missing golden writes the actual image
/// so it can be reviewed and committed.
pub fn check(scene: &str, actual: &Path, golden_dir: &Path, report_dir: &Path) -> Result<Outcome, String> {
    let test = load_png(actual)?;
    let golden_path = golden_dir.join(format!("{scene}.png"));
    std::fs::create_dir_all(report_dir).map_err(|e| format!("{}: {e}", report_dir.display()))?;
    let actual_out = report_dir.join(format!("{scene}-actual.png"));
    if !golden_path.exists() {
        save_png(&actual_out, &test)?;
        return Ok(Outcome::MissingGolden { actual: actual_out });
    }
    let golden = load_png(&golden_path)?;
    let (report, diff) = flip(&golden, &test)?;
    if report.passes() {
        return Ok(Outcome::Pass(report));
    }
    let diff_out = report_dir.join(format!("{scene}-difference.png"));
    save_png(&actual_out, &test)?;
    save_png(&diff_out, &diff)?;
    Ok(Outcome::Fail { report, actual: actual_out, difference: diff_out })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth synthetic frame with edges: a shaded disc on a gradient.
    fn frame(w: u32, h: u32, shift: i32) -> Rgb {
        let mut data = Vec::with_capacity((w * h * 3) as usize);
        for y in 0..h {
            for x in 0..w {
                let xs = x as i32 - shift;
                let (dx, dy) = (xs as f32 - w as f32 / 2.0, y as f32 - h as f32 / 2.0);
                let inside = dx * dx + dy * dy < (h as f32 / 3.0).powi(2);
                let g = (y * 255 / h) as u8;
                let px = if inside { [230, (xs.rem_euclid(7) * 30) as u8, 40] } else { [g / 4, g / 3, g / 2] };
                data.extend_from_slice(&px);
            }
        }
        Rgb { width: w, height: h, data }
    }

    #[test]
    fn identical_frames_score_zero() {
        let (r, _) = flip(&frame(128, 96, 0), &frame(128, 96, 0)).unwrap();
        assert_eq!(r.mean, 0.0);
        assert!(r.passes());
    }

    #[test]
    fn one_pixel_shift_fails() {
        let (r, _) = flip(&frame(128, 96, 0), &frame(128, 96, 1)).unwrap();
        assert!(r.mean > MEAN_LIMIT || r.p99 > P99_LIMIT, "a 1-pixel shift must fail: {r:?}");
    }

    #[test]
    fn size_mismatch_is_an_error_not_a_panic() {
        let e = flip(&frame(64, 48, 0), &frame(32, 48, 0)).unwrap_err();
        assert!(e.contains("size mismatch"), "{e}");
    }

    #[test]
    fn missing_golden_writes_the_actual_image() {
        let dir = std::env::temp_dir().join(format!("flipcheck-{}", std::process::id()));
        let actual = dir.join("in.png");
        std::fs::create_dir_all(&dir).unwrap();
        save_png(&actual, &frame(16, 16, 0)).unwrap();
        let out = check("nosuch", &actual, &dir.join("golden"), &dir.join("report")).unwrap();
        match out {
            Outcome::MissingGolden { actual } => assert!(actual.exists()),
            other => panic!("expected MissingGolden, got {other:?}"),
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn failing_check_writes_actual_and_difference() {
        let dir = std::env::temp_dir().join(format!("flipcheck-fail-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("golden")).unwrap();
        save_png(&dir.join("golden/s.png"), &frame(64, 48, 0)).unwrap();
        save_png(&dir.join("s.png"), &frame(64, 48, 3)).unwrap();
        let out = check("s", &dir.join("s.png"), &dir.join("golden"), &dir.join("report")).unwrap();
        match out {
            Outcome::Fail { actual, difference, .. } => assert!(actual.exists() && difference.exists()),
            other => panic!("expected Fail, got {other:?}"),
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
