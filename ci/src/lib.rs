//! Frame-capture comparer: a capture against `ci/golden/<scene>.png`.
//!
//! Two regimes, chosen by the build that recorded the goldens (`ci/golden/MESA_VERSION`: the
//! driver's `driverInfo` and the device name, as `stats.json` reports them):
//!
//! - **The same build**: lavapipe's output is byte-identical across runs and thread counts
//!   (shared/notes/toolchain.md), so a capture must equal its golden pixel for pixel (RGBA8).
//!   One code value in one pixel fails.
//! - **Another build** (another Mesa or LLVM, another vector width, another device): rounding
//!   may move code values, so the frames are compared with NVIDIA FLIP per pixel and no pixel
//!   may score above [`VISIBLE_FLIP`] ([`MAX_VISIBLE_PIXELS`] = 0). Why 0.05: one rounding
//!   step ([`ROUNDING_CODES`], one code value) in every channel of every pixel scores at most
//!   0.044 on a colour ramp and a synthetic frame, and one code value in a single pixel 0.016
//!   (two code values of noise score 0.077: `rounding_stays_below_the_visible_limit`
//!   measures it). Why no pixel: the smallest thing a golden keeps is one pixel wide (a hair
//!   tip, the overlay's curve, a far particle), and losing such a line scores above 0.05 down
//!   to 8 code values of contrast (`a_lost_one_pixel_line_is_visible`), so one visible pixel
//!   may already be a lost feature.
//!
//! A capture that fails, or has no golden, is written under the report folder (the cargo
//! target directory's `golden-report/`), with a difference image when there is a golden. Only
//! an update (`WHITEOUT_UPDATE_GOLDENS=1`, what `ci/update-goldens.sh` sets) writes into
//! `ci/golden`, and then also records the build.
#![deny(unsafe_code)]
use std::path::{Path, PathBuf};

/// Per-pixel FLIP above which a difference counts as visible (see the module's comment).
pub const VISIBLE_FLIP: f32 = 0.05;
/// Pixels allowed above [`VISIBLE_FLIP`] on another build.
pub const MAX_VISIBLE_PIXELS: usize = 0;
/// The code-value change per channel that [`VISIBLE_FLIP`] is shown to tolerate: one
/// rounding step of the 8-bit encode (what the known differences between builds are).
pub const ROUNDING_CODES: u8 = 1;
/// The file beside the goldens that records the build they were made with.
pub const BUILD_FILE: &str = "MESA_VERSION";
/// Mean and 99th percentile limits for [`FlipReport::passes`], the loose comparison left to
/// frames that are not goldens (a replay against its live frame). A one-pixel shift of the
/// whole frame scores about 0.026 (`one_pixel_shift_fails`).
pub const MEAN_LIMIT: f32 = 0.01;
pub const P99_LIMIT: f32 = 0.1;

/// The build a frame was rendered with: the Vulkan driver's `driverInfo` (Mesa's version and
/// its LLVM) and the device's name (llvmpipe's names its vector width).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Build {
    pub driver: String,
    pub device: String,
}

impl Build {
    /// The record's text: `driver: …` and `device: …` lines.
    pub fn record(&self) -> String {
        format!("driver: {}\ndevice: {}\n", self.driver, self.device)
    }

    /// Reads a record written by [`Build::record`]; `None` when the file is missing.
    pub fn read(path: &Path) -> Result<Option<Build>, String> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(format!("{}: {e}", path.display())),
        };
        let field = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_string()))
                .ok_or_else(|| format!("{}: expected a line `{key} …` (the file is written by ci/update-goldens.sh)", path.display()))
        };
        Ok(Some(Build { driver: field("driver:")?, device: field("device:")? }))
    }
}

impl std::fmt::Display for Build {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} on {}", self.driver, self.device)
    }
}

/// An 8-bit RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgb {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

/// The colour channels of a PNG (a capture's alpha is not part of the frame; some goldens
/// were stored without it).
pub fn load_png(path: &Path) -> Result<Rgb, String> {
    let img = image::open(path).map_err(|e| format!("{}: cannot read PNG: {e}", path.display()))?.to_rgb8();
    Ok(Rgb { width: img.width(), height: img.height(), data: img.into_raw() })
}

pub fn save_png(path: &Path, img: &Rgb) -> Result<(), String> {
    image::save_buffer(path, &img.data, img.width, img.height, image::ExtendedColorType::Rgb8)
        .map_err(|e| format!("{}: cannot write PNG: {e}", path.display()))
}

/// FLIP's summary of a whole frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FlipReport {
    pub mean: f32,
    pub p99: f32,
    /// Pixels scoring above [`VISIBLE_FLIP`].
    pub visible: usize,
    /// The largest per-pixel score.
    pub worst: f32,
    pub width: u32,
    pub height: u32,
}

impl FlipReport {
    /// The loose mean/p99 test for frames that are not goldens.
    pub fn passes(&self) -> bool {
        self.mean <= MEAN_LIMIT && self.p99 <= P99_LIMIT
    }
}

fn same_size(reference: &Rgb, test: &Rgb) -> Result<(), String> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(format!(
            "size mismatch: golden is {}x{}, capture is {}x{}",
            reference.width, reference.height, test.width, test.height
        ));
    }
    Ok(())
}

/// FLIP (unweighted) of `test` against `reference`: the summary and the colour-mapped error
/// image.
pub fn flip(reference: &Rgb, test: &Rgb) -> Result<(FlipReport, Rgb), String> {
    same_size(reference, test)?;
    let r = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &reference.data);
    let t = nv_flip::FlipImageRgb8::with_data(test.width, test.height, &test.data);
    let error = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let values = error.to_vec();
    let mut pool = nv_flip::FlipPool::from_image(&error);
    let report = FlipReport {
        mean: pool.mean(),
        p99: pool.get_percentile(0.99, false),
        visible: values.iter().filter(|&&v| v > VISIBLE_FLIP).count(),
        worst: values.iter().copied().fold(0.0, f32::max),
        width: test.width,
        height: test.height,
    };
    let diff = error.apply_color_lut(&nv_flip::magma_lut());
    Ok((report, Rgb { width: test.width, height: test.height, data: diff.to_vec() }))
}

/// How a capture compares with its golden.
#[derive(Clone, Debug, PartialEq)]
pub struct GoldenReport {
    /// Whether the capture's build is the one recorded beside the goldens.
    pub same_build: bool,
    /// Pixels whose colour differs in any channel, and the largest difference in code values.
    pub differing_pixels: usize,
    pub max_code_difference: u8,
    pub flip: FlipReport,
}

impl GoldenReport {
    /// Exact on the recorded build; no visible pixel on another.
    pub fn passes(&self) -> bool {
        if self.same_build {
            self.differing_pixels == 0
        } else {
            self.flip.visible <= MAX_VISIBLE_PIXELS
        }
    }
}

impl std::fmt::Display for GoldenReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let rule = if self.same_build { "same build: must be exact" } else { "another build: no pixel above FLIP 0.05" };
        write!(
            f,
            "{} of {}x{} pixels differ (by up to {} code values), {} above FLIP {VISIBLE_FLIP} (worst {:.4}, mean {:.5}) [{rule}]",
            self.differing_pixels, self.flip.width, self.flip.height, self.max_code_difference, self.flip.visible, self.flip.worst, self.flip.mean
        )
    }
}

/// Compares `test` with `golden`; `same_build` picks the rule. The difference image marks
/// the differing pixels in magenta over the golden at a quarter of its brightness (on the
/// same build, where differences are often one code value), or is FLIP's error map.
pub fn compare(golden: &Rgb, test: &Rgb, same_build: bool) -> Result<(GoldenReport, Rgb), String> {
    let (flip_report, flip_map) = flip(golden, test)?;
    let mut marks = Vec::with_capacity(golden.data.len());
    let (mut differing, mut max_code) = (0, 0u8);
    for (g, t) in golden.data.chunks_exact(3).zip(test.data.chunks_exact(3)) {
        let d = g.iter().zip(t).map(|(a, b)| a.abs_diff(*b)).max().unwrap_or(0);
        max_code = max_code.max(d);
        if d > 0 {
            differing += 1;
            marks.extend_from_slice(&[255, 0, 255]);
        } else {
            marks.extend(g.iter().map(|c| c / 4));
        }
    }
    let report = GoldenReport { same_build, differing_pixels: differing, max_code_difference: max_code, flip: flip_report };
    let diff = if same_build { Rgb { width: golden.width, height: golden.height, data: marks } } else { flip_map };
    Ok((report, diff))
}

/// The outcome of checking one scene.
#[derive(Debug)]
pub enum Outcome {
    Pass(GoldenReport),
    Fail { report: GoldenReport, golden_build: Build, actual: PathBuf, difference: PathBuf },
    /// No golden: the capture is written to `actual` for review, and the check fails.
    MissingGolden { actual: PathBuf },
    /// An update was asked for and the golden (re)written; `before` is how the old one
    /// compared, if there was one.
    Updated { golden: PathBuf, before: Option<GoldenReport> },
}

impl Outcome {
    pub fn passes(&self) -> bool {
        matches!(self, Outcome::Pass(_) | Outcome::Updated { .. })
    }
}

/// Whether this run may (re)write `scene`'s goldens: `WHITEOUT_UPDATE_GOLDENS=1`, which only
/// `ci/update-goldens.sh` sets, and `scene` among `WHITEOUT_GOLDEN_SCENES` (the script's
/// scenes, space-separated; unset or empty: every scene).
pub fn update_requested(scene: &str) -> bool {
    let scenes = std::env::var("WHITEOUT_GOLDEN_SCENES").unwrap_or_default();
    std::env::var("WHITEOUT_UPDATE_GOLDENS").as_deref() == Ok("1") && (scenes.trim().is_empty() || scenes.split_whitespace().any(|s| s == scene))
}

/// Whether RADV's ICD (`icd`: the engine's `context::compile_only::RADV_ICD`) is installed, for
/// the tests that need it: under `CI=1` a missing one fails the test (nothing skips silently
/// there); elsewhere the test says it skipped and passes.
pub fn radv_present(icd: &str) -> bool {
    if Path::new(icd).is_file() {
        return true;
    }
    assert!(std::env::var_os("CI").is_none(), "CI=1 but RADV's ICD {icd} is missing (ci/setup.sh installs mesa-vulkan-drivers)");
    eprintln!("skipped: no RADV driver ({icd})");
    false
}

/// Where failing and missing goldens are written for review: `golden-report/` in the cargo
/// target directory (`CARGO_TARGET_DIR`, else the parent of a test's `CARGO_TARGET_TMPDIR`).
pub fn report_dir(target_tmpdir: &Path) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| target_tmpdir.parent().unwrap_or(target_tmpdir).to_path_buf());
    target.join("golden-report")
}

/// Checks the capture `actual` against `golden_dir/<scene>.png`, rendered by `running`.
/// Without `update`, a failure writes `<scene>-actual.png` and `<scene>-difference.png` into
/// `report_dir`, and a missing golden writes the actual image there: both fail. With
/// `update`, a golden that is missing or not equal is replaced by the capture and the build
/// recorded; goldens recorded on another build are refused (update every scene instead).
pub fn check(scene: &str, actual: &Path, golden_dir: &Path, report_dir: &Path, running: &Build, update: bool) -> Result<Outcome, String> {
    let test = load_png(actual)?;
    let golden_path = golden_dir.join(format!("{scene}.png"));
    let record_path = golden_dir.join(BUILD_FILE);
    let recorded = Build::read(&record_path)?;
    let golden = if golden_path.exists() { Some(load_png(&golden_path)?) } else { None };
    if update {
        return update_golden(&golden_path, &record_path, recorded.as_ref(), golden.as_ref(), &test, running);
    }
    let mkdir = || std::fs::create_dir_all(report_dir).map_err(|e| format!("{}: {e}", report_dir.display()));
    let actual_out = report_dir.join(format!("{scene}-actual.png"));
    let Some(golden) = golden else {
        mkdir()?;
        save_png(&actual_out, &test)?;
        return Ok(Outcome::MissingGolden { actual: actual_out });
    };
    let recorded = recorded.ok_or_else(|| format!("{}: missing; it records the build the goldens were made with (ci/update-goldens.sh writes it)", record_path.display()))?;
    let (report, diff) = compare(&golden, &test, &recorded == running)?;
    if report.passes() {
        return Ok(Outcome::Pass(report));
    }
    mkdir()?;
    let diff_out = report_dir.join(format!("{scene}-difference.png"));
    save_png(&actual_out, &test)?;
    save_png(&diff_out, &diff)?;
    Ok(Outcome::Fail { report, golden_build: recorded, actual: actual_out, difference: diff_out })
}

fn update_golden(golden_path: &Path, record_path: &Path, recorded: Option<&Build>, golden: Option<&Rgb>, test: &Rgb, running: &Build) -> Result<Outcome, String> {
    if let Some(r) = recorded.filter(|r| *r != running) {
        return Err(format!(
            "{}: the goldens were recorded with {r}, this is {running}; update every scene at once (ci/update-goldens.sh with no scene), which records this build",
            record_path.display()
        ));
    }
    let before = match golden {
        Some(g) if g == test => return Ok(Outcome::Pass(compare(g, test, true)?.0)),
        Some(g) => Some(compare(g, test, true)?.0),
        None => None,
    };
    save_png(golden_path, test)?;
    if recorded.is_none() {
        std::fs::write(record_path, running.record()).map_err(|e| format!("{}: {e}", record_path.display()))?;
    }
    Ok(Outcome::Updated { golden: golden_path.to_path_buf(), before })
}

#[cfg(test)]
mod tests;
